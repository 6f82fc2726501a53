// The GUI thread stays responsive while the learner works: during 10 s of
// sb3-preset updates (2×256 ReLU, batch 256) with the tray view drawing at up
// to 60 Hz and the live plots redrawing, a 5 ms timer in the GUI thread never
// waits more than 50 ms. Also measures the tray view's frame rate (≥ 30 fps on
// Mesa's llvmpipe). Needs GL: runs under xvfb-run.

#include "gui_test_support.h"

#include "plots_panel.h"
#include "tray_view.h"

#include <QElapsedTimer>

#include <algorithm>
#include <cmath>

using namespace cotilt;
using namespace cotilt::ui;

class TestGuiResponsiveness : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void guiThreadNeverBlockedDuringSb3Updates();

private:
    QTemporaryDir m_dir;
};

void TestGuiResponsiveness::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
    QString why;
    if (!MainWindow::openGlWidgetsAvailable(&why)) {
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL(qPrintable("OpenGL widgets are required here: " + why));
        QSKIP(qPrintable("no OpenGL widgets on this platform: " + why));
    }
}

void TestGuiResponsiveness::guiThreadNeverBlockedDuringSb3Updates() {
    // One block of 300 random steps, then far more sb3 updates than 10 s hold.
    const QString protocol = test::writeProtocol(m_dir.path(), "burst", 1, 300, 200000, 1, 0);
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 960);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("load.db"), true, &why), qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S01", 30);

    SessionHost* host = window.sessionHost();
    bool inBurst = false;
    qint64 updatesAtStart = -1, updatesNow = 0; // update rows received (batches of 500)
    connect(host, &SessionHost::progress, this, [&](const app::SessionProgress& p) {
        if (p.activity == QLatin1String("updates"))
            inBurst = true;
    });
    connect(host, &SessionHost::updateMetrics, this,
            [&](const QVector<app::UpdateRecord>& u) { updatesNow += u.size(); });
    test::startFromPanel(window.sessionPanel(), "S01", protocol, "intermediate", "sb3", 5);
    QVERIFY(QTest::qWaitFor([&] { return inBurst; }, 30000));
    updatesAtStart = updatesNow;

    // The tray is still while the learner works; keep the view busy anyway
    // with a moving ball, as the snapshots of a concurrent schedule would.
    TrayView* tray = window.trayView();
    QVERIFY(tray);
    const auto& layout = tray->trayLayout();
    int tick = 0;
    QTimer feeder;
    connect(&feeder, &QTimer::timeout, [&] {
        app::TraySnapshot s;
        const double a = tick++ * 0.05;
        s.ballX = 0.12 * std::cos(a);
        s.ballY = 0.12 * std::sin(a);
        s.tiltXRad = layout.tiltLimitRad * std::sin(a);
        s.tiltYRad = layout.tiltLimitRad * std::cos(a);
        s.episodeStep = tick;
        tray->showSnapshot(s);
    });
    if (!qEnvironmentVariableIsSet("COTILT_TEST_NO_FEED"))
        feeder.start(16);

    const qint64 framesBefore = tray->framesDrawn();
    const qint64 redrawsBefore = window.plotsPanel()->redraws();
    const int lossPointsBefore = window.plotsPanel()->lossPoints();
    QElapsedTimer clock, sinceTick;
    double maxGapMs = 0.0;
    std::vector<double> gaps;
    QTimer probe;
    probe.setTimerType(Qt::PreciseTimer);
    connect(&probe, &QTimer::timeout, [&] {
        const double gap = sinceTick.nsecsElapsed() * 1e-6;
        sinceTick.restart();
        gaps.push_back(gap);
        maxGapMs = std::max(maxGapMs, gap);
    });
    clock.start();
    sinceTick.start();
    probe.start(5);
    QTest::qWait(10000);
    probe.stop();
    feeder.stop();
    const double seconds = clock.nsecsElapsed() * 1e-9;
    const bool stillInBurst = host->state() == SessionHost::State::Running;
    const qint64 frames = tray->framesDrawn() - framesBefore;
    const qint64 redraws = window.plotsPanel()->redraws() - redrawsBefore;
    const double fps = frames / seconds;
    std::sort(gaps.begin(), gaps.end());
    const double p99 = gaps.empty() ? 0 : gaps[static_cast<std::size_t>(gaps.size() * 0.99)];
    const qint64 updates = updatesNow - updatesAtStart;
    QFile loadavg("/proc/loadavg");
    const QByteArray load = loadavg.open(QIODevice::ReadOnly) ? loadavg.readAll().trimmed() : "?";
    qInfo("machine load (1, 5, 15 min, of %d cores): %s", QThread::idealThreadCount(),
          load.constData());
    qInfo("GUI thread during %.1f s of sb3 updates (%lld updates, %.0f/s): max gap %.1f ms, p99 "
          "%.1f ms over %zu ticks of a 5 ms timer; tray view %.1f fps (%lld frames); plot "
          "redraws %lld, loss points %d -> %d",
          seconds, updates, updates / seconds, maxGapMs, p99, gaps.size(), fps, frames, redraws,
          lossPointsBefore, window.plotsPanel()->lossPoints());

    qInfo("tray view: %.2f ms in the renderer, %.2f ms in the text overlay per frame (GUI thread)",
          tray->meanRenderMs(), tray->meanOverlayMs());
    QVERIFY2(stillInBurst, "the burst ended before the 10 s were up: give it more updates");
    QVERIFY2(maxGapMs <= 50.0, qPrintable(QStringLiteral("max gap %1 ms").arg(maxGapMs)));
    QVERIFY2(fps >= 30.0, qPrintable(QStringLiteral("tray view %1 fps").arg(fps)));
    QVERIFY(redraws > 0);
    // The learner reports its updates in rows of 500; on a loaded machine the
    // first row of the window can come after it (0 in 10 s with two other
    // processes on the 2 cores, 1,500 alone). The burst is running
    // (stillInBurst): wait for its rows rather than for a rate.
    if (updates == 0)
        qInfo("no update row in the window: waiting for the learner's first");
    QVERIFY2(QTest::qWaitFor([&] { return updatesNow > updatesAtStart; }, 60000),
             "the burst sent no update row in a minute");
    QVERIFY(QTest::qWaitFor([&] { return window.plotsPanel()->lossPoints() > lossPointsBefore; },
                            30000));

    QElapsedTimer stop;
    stop.start();
    QVERIFY(host->stopAndWait(30000));
    qInfo("stopping the session mid-burst took %lld ms", stop.elapsed());
    window.close();
}

QTEST_MAIN(TestGuiResponsiveness)
#include "test_gui_responsiveness.moc"
