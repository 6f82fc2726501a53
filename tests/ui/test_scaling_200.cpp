// The window at 200 % (QT_SCALE_FACTOR=2, as on a 2560 x 1600 laptop screen):
// a smoke session on the simulated tray runs to its end, then every visible
// label, button, bar and group title fits, and the window is saved as the
// README's 200 % screenshot: build/tests/screenshots/main-window-200.png, or in
// $COTILT_SCREENSHOT_DIR (copied by hand to docs/screenshots/). GL, under X.

#include "gui_test_support.h"

#include "plots_panel.h"
#include "tray_view.h"

#include <QDir>
#include <QImage>
#include <QPainter>
#include <QValueAxis>

using namespace cotilt;
using namespace cotilt::ui;

class TestScaling200 : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void labelsFitAndScreenshot();

private:
    QTemporaryDir m_dir;
};

void TestScaling200::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
    QCOMPARE(qApp->devicePixelRatio(), 2.0);
    QString why;
    if (!MainWindow::openGlWidgetsAvailable(&why)) {
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL(qPrintable("OpenGL widgets are required here: " + why));
        QSKIP(qPrintable("no OpenGL widgets on this platform: " + why));
    }
}

void TestScaling200::labelsFitAndScreenshot() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800); // device-independent pixels: 2560 x 1600 on the screen
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("pilot-study.db"), true, &why), qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S02", 24);
    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);

    bool finished = false;
    app::SessionOutcome outcome;
    connect(window.sessionHost(), &SessionHost::sessionFinished, this,
            [&](const app::SessionOutcome& o) {
                outcome = o;
                finished = true;
            });
    test::startFromPanel(window.sessionPanel(), "S01", "smoke", "intermediate", "paper", 3);
    QVERIFY(QTest::qWaitFor([&] { return finished; }, 90000));
    QVERIFY2(outcome.completed, qPrintable(outcome.message));
    QTest::qWait(2 * PlotsPanel::kRedrawIntervalMs + 100); // the plots' last redraw

    int checked = 0;
    const QStringList unfit = test::unfitWidgets(&window, &checked);
    QVERIFY2(unfit.isEmpty(), qPrintable(unfit.join('\n')));
    QVERIFY2(checked >= 30, qPrintable(QString::number(checked)));

    // Every value axis shows its labels whole (Qt Charts elides them to "…" when crowded).
    const PlotsPanel* plots = window.plotsPanel();
    for (const QValueAxis* axis : {plots->learningCurveAxisY(), plots->returnAxisY(),
                                   plots->lossAxisY(), plots->periodAxisY()})
        QVERIFY2(!axis->labelsTruncated(), qPrintable(QStringLiteral("%1: %2 … %3, %4 ticks, %5")
                                                          .arg(axis->titleText())
                                                          .arg(axis->min())
                                                          .arg(axis->max())
                                                          .arg(axis->tickCount())
                                                          .arg(axis->labelFormat())));
    // The tray is a native OpenGL window inside the main one, which grab() leaves
    // out: its framebuffer goes where it sits.
    QImage shot = window.grab().toImage();
    {
        TrayView* tray = window.trayView();
        const QImage frame = tray->grabFramebuffer();
        QVERIFY(!frame.isNull());
        QPainter painter(&shot);
        painter.drawImage(QRect(tray->mapTo(&window, QPoint(0, 0)), tray->size()), frame);
    }
    QCOMPARE(shot.size(), QSize(2560, 1600));
    QString dir = qEnvironmentVariable("COTILT_SCREENSHOT_DIR");
    if (dir.isEmpty())
        dir = QCoreApplication::applicationDirPath() + "/screenshots";
    QVERIFY(QDir().mkpath(dir));
    const QString path = dir + "/main-window-200.png";
    QVERIFY2(shot.save(path), qPrintable(path));
    qInfo("wrote %s (%dx%d)", qPrintable(path), shot.width(), shot.height());
}

int main(int argc, char** argv) {
    qputenv("QT_SCALE_FACTOR", "2"); // before the application reads it
    QApplication app(argc, argv);
    TestScaling200 test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}

#include "test_scaling_200.moc"
