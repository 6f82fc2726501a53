// The tray renderer drawn through OSMesa (no X, no widget): the default layout's
// goal, ball, floor, background and gauges land where TrayGeometry says, in the
// palette's colours.

#include "tray_renderer.h"

#include "cotilt/sim/layout.h"

#include <GL/osmesa.h>

#include <QImage>
#include <QtTest>

#include <vector>

using cotilt::ui::TrayFrame;
using cotilt::ui::TrayRenderer;

namespace {

// An OSMesa core-profile context with its own RGBA buffer.
class OsMesaTarget {
public:
    OsMesaTarget(int width, int height)
        : m_width(width)
        , m_height(height) {
        const int attribs[] = {OSMESA_FORMAT,
                               OSMESA_RGBA,
                               OSMESA_DEPTH_BITS,
                               0,
                               OSMESA_PROFILE,
                               OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION,
                               3,
                               OSMESA_CONTEXT_MINOR_VERSION,
                               3,
                               0};
        m_context = OSMesaCreateContextAttribs(attribs, nullptr);
        m_buffer.assign(static_cast<std::size_t>(width * height * 4), 0);
        if (m_context)
            m_current =
                OSMesaMakeCurrent(m_context, m_buffer.data(), GL_UNSIGNED_BYTE, width, height);
    }
    ~OsMesaTarget() {
        if (m_context)
            OSMesaDestroyContext(m_context);
    }
    bool ok() const { return m_context && m_current; }
    QImage image() const {
        glFinish();
        // OSMesa's rows run bottom up.
        QImage img(m_buffer.data(), m_width, m_height, QImage::Format_RGBA8888);
        return img.mirrored(false, true);
    }

private:
    int m_width, m_height;
    OSMesaContext m_context = nullptr;
    bool m_current = false;
    std::vector<unsigned char> m_buffer;
};

bool near(QColor a, QColor b, int tolerance = 3) {
    return std::abs(a.red() - b.red()) <= tolerance &&
           std::abs(a.green() - b.green()) <= tolerance &&
           std::abs(a.blue() - b.blue()) <= tolerance;
}

QString describe(QColor c) {
    return QStringLiteral("rgb(%1, %2, %3)").arg(c.red()).arg(c.green()).arg(c.blue());
}

} // namespace

class TestTrayRendererOsMesa : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void defaultLayoutPixels();
    void gaugesShowTiltAndCommand();
    void goalReachedAndTrail();
    void participantModeHasNoGauges();
    void cleanupTestCase();

private:
    QImage render(const TrayFrame& frame, bool gauges = true);
    QColor at(const QImage& image, QPointF p) const {
        return image.pixelColor(qRound(p.x() - 0.5), qRound(p.y() - 0.5));
    }

    std::unique_ptr<OsMesaTarget> m_target;
    TrayRenderer m_renderer;
    cotilt::sim::Layout m_layout;
    const QSize m_size{640, 560};
};

void TestTrayRendererOsMesa::initTestCase() {
    m_layout = cotilt::sim::loadShippedLayout("paper", COTILT_RESOURCES_DIR);
    m_target = std::make_unique<OsMesaTarget>(m_size.width(), m_size.height());
    if (!m_target->ok()) {
        // OSMesa is linked in, so a missing context is a broken install: fail
        // under CI or an X server, skip only on a bare developer machine.
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL("OSMesaCreateContextAttribs (core 3.3) failed: is libosmesa6 installed?");
        QSKIP("no OSMesa core 3.3 context on this machine (OSMesaCreateContextAttribs failed)");
    }
    m_renderer.setLayout(m_layout);
    QString error;
    QVERIFY2(m_renderer.initialize(&error), qPrintable(error));
}

void TestTrayRendererOsMesa::cleanupTestCase() {
    if (m_target && m_target->ok())
        m_renderer.release();
    m_target.reset();
}

QImage TestTrayRendererOsMesa::render(const TrayFrame& frame, bool gauges) {
    m_renderer.setShowGauges(gauges);
    m_renderer.render(frame, m_size);
    QImage img = m_target->image();
    // For a look at what the test saw: COTILT_TEST_OUTPUT_DIR=/tmp/x.
    const QString dir = qEnvironmentVariable("COTILT_TEST_OUTPUT_DIR");
    if (!dir.isEmpty())
        img.save(QStringLiteral("%1/%2.png").arg(dir, QTest::currentTestFunction()));
    return img;
}

void TestTrayRendererOsMesa::defaultLayoutPixels() {
    const auto& pal = TrayRenderer::palette();
    TrayFrame frame;
    frame.ball = m_layout.start.centre; // where a reset puts it, on average
    const QImage img = render(frame);
    const auto g = m_renderer.geometry(m_size);

    const QColor goal = at(img, g.toPixel(m_layout.goal.centre));
    QVERIFY2(near(goal, pal.goal), qPrintable("goal centre is " + describe(goal)));
    // Just inside the goal's edge too (the disc has the layout's radius).
    const QColor goalEdge = at(img, g.toPixel(m_layout.goal.centre.x + 0.8 * m_layout.goal.radius,
                                              m_layout.goal.centre.y));
    QVERIFY2(near(goalEdge, pal.goal), qPrintable("inside the goal's edge: " + describe(goalEdge)));

    const QColor ball = at(img, g.toPixel(frame.ball));
    QVERIFY2(near(ball, pal.ball), qPrintable("ball centre is " + describe(ball)));

    // The floor where nothing stands (upper right quadrant, level tray).
    const QColor floor = at(img, g.toPixel(0.15, 0.15));
    QVERIFY2(near(floor, pal.floor), qPrintable("free floor is " + describe(floor)));
    // An obstacle (the bar from the top wall) and a wall.
    const QColor bar = at(img, g.toPixel(m_layout.obstacles.at(0).centre));
    QVERIFY2(near(bar, pal.obstacle), qPrintable("the bar is " + describe(bar)));
    const QColor wall =
        at(img, g.toPixel(0.0, -(m_layout.traySize.y / 2 + m_layout.wallThicknessM / 2)));
    QVERIFY2(near(wall, pal.wall), qPrintable("the bottom wall is " + describe(wall)));
    // Background outside the tray: the corners of the viewport.
    for (QPointF p :
         {QPointF(2, 2), QPointF(m_size.width() - 3, 2), QPointF(2, m_size.height() - 3)}) {
        const QColor bg = at(img, p);
        QVERIFY2(near(bg, pal.background), qPrintable("viewport corner is " + describe(bg)));
    }
    // Nowhere else is goal-coloured: count pixels of the goal colour against the disc's area.
    const double goalPx = m_layout.goal.radius * g.pixelsPerMetre;
    int goalPixels = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            goalPixels += near(img.pixelColor(x, y), pal.goal) ? 1 : 0;
    const double area = 3.14159 * goalPx * goalPx;
    QVERIFY2(
        goalPixels > 0.8 * area && goalPixels < 1.25 * area,
        qPrintable(QStringLiteral("%1 goal pixels for a disc of %2").arg(goalPixels).arg(area)));
}

void TestTrayRendererOsMesa::gaugesShowTiltAndCommand() {
    const auto& pal = TrayRenderer::palette();
    TrayFrame frame;
    frame.ball = m_layout.start.centre;
    frame.tiltXRad = 0.5 * m_layout.tiltLimitRad;  // agent's gauge: half way up
    frame.tiltYRad = -0.5 * m_layout.tiltLimitRad; // person's gauge: half way left
    frame.commandX = -1.0;
    frame.commandY = 1.0;
    const QImage img = render(frame);
    const auto g = m_renderer.geometry(m_size);

    const QRectF tx = g.tiltXTrack;
    QVERIFY(near(at(img, {tx.center().x(), tx.center().y() - tx.height() * 0.2}), pal.agentAxis));
    QVERIFY(near(at(img, {tx.center().x(), tx.center().y() - tx.height() * 0.3}), pal.gaugeTrack));
    QVERIFY(near(at(img, {tx.center().x(), tx.center().y() + tx.height() * 0.2}), pal.gaugeTrack));
    const QRectF ty = g.tiltYTrack;
    QVERIFY(near(at(img, {ty.center().x() - ty.width() * 0.2, ty.center().y()}), pal.personAxis));
    QVERIFY(near(at(img, {ty.center().x() + ty.width() * 0.2, ty.center().y()}), pal.gaugeTrack));
    // Full commands fill their bars to the end, on the commanded side.
    const QRectF cx = g.commandXTrack;
    QVERIFY(!near(at(img, {cx.center().x(), cx.bottom() - 3}), pal.gaugeTrack));
    QVERIFY(near(at(img, {cx.center().x(), cx.top() + 3}), pal.gaugeTrack));
    const QRectF cy = g.commandYTrack;
    QVERIFY(!near(at(img, {cy.right() - 3, cy.center().y()}), pal.gaugeTrack));
    QVERIFY(near(at(img, {cy.left() + 3, cy.center().y()}), pal.gaugeTrack));
}

void TestTrayRendererOsMesa::goalReachedAndTrail() {
    const auto& pal = TrayRenderer::palette();
    TrayFrame frame;
    frame.ball = m_layout.goal.centre;
    frame.goalReached = true;
    for (int i = 0; i < 12; ++i) // a trail running in from the left
        frame.trail.push_back({m_layout.goal.centre.x - 0.10 + 0.008 * i, m_layout.goal.centre.y});
    const QImage img = render(frame);
    const auto g = m_renderer.geometry(m_size);
    // The ball is drawn over the goal.
    QVERIFY(near(at(img, g.toPixel(frame.ball)), pal.ball));
    // The goal ring shows the reached colour (blended at 60% over the floor).
    const double ringR = m_layout.goal.radius * g.pixelsPerMetre * 1.25 + 1.5;
    const QColor ring = at(img, g.toPixel(m_layout.goal.centre) + QPointF(0, ringR));
    QVERIFY2(ring.green() > pal.floor.green() - 40 && ring.red() < pal.floor.red() - 40,
             qPrintable("goal ring is " + describe(ring)));
    // The newest trail point is tinted towards the ball colour, not plain floor.
    const QColor trail = at(img, g.toPixel(frame.trail.back()));
    QVERIFY2(!near(trail, pal.floor, 10) && trail.blue() > trail.red(),
             qPrintable("trail is " + describe(trail)));
}

void TestTrayRendererOsMesa::participantModeHasNoGauges() {
    const auto& pal = TrayRenderer::palette();
    TrayFrame frame;
    frame.ball = m_layout.start.centre;
    frame.tiltXRad = m_layout.tiltLimitRad;
    const QImage img = render(frame, false);
    const auto g = m_renderer.geometry(m_size);
    QVERIFY(g.tiltXTrack.isNull());
    // The tray fills more of the view, and right of it is background.
    QVERIFY(g.trayOuter.height() > 0.9 * m_size.height());
    QVERIFY(near(at(img, {g.trayOuter.right() + 5, g.trayOuter.center().y()}), pal.background));
    // Tilted fully about x: the +y half of the floor is lighter (higher) than the -y half.
    const QColor high = at(img, g.toPixel(0.15, 0.17));
    const QColor low = at(img, g.toPixel(0.15, -0.17));
    QVERIFY2(high.lightness() > low.lightness() + 10,
             qPrintable(describe(high) + " vs " + describe(low)));
}

QTEST_GUILESS_MAIN(TestTrayRendererOsMesa)
#include "test_tray_renderer_osmesa.moc"
