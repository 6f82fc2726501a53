// Takes the README's screenshot of the main window during a session:
//     xvfb-run -a -s "-screen 0 1280x1024x24" build/release/tests/cotilt-ui-screenshot
//     docs/screenshots/main-window.png
// A fresh study in a temporary folder with three subjects; S01 runs the exp1
// protocol on the simulated tray with the intermediate simulated partner and
// the default preset; the screen is grabbed during block 3's training, with
// the tray, the learning curve and the learner's plots live.

#include "gui_test_support.h"

#include "plots_panel.h"

#include <QGuiApplication>
#include <QScreen>

using namespace cotilt;
using namespace cotilt::ui;

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    test::prepareApplication();
    const QString out =
        argc > 1 ? QString::fromLocal8Bit(argv[1]) : QStringLiteral("main-window.png");
    QTemporaryDir dir;
    MainWindow window(COTILT_RESOURCES_DIR);
    window.setGeometry(0, 0, 1280, 1024);
    window.show();
    QString why;
    if (!window.openStudy(dir.filePath("pilot-study.db"), true, &why))
        qFatal("%s", qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S03", 31);
    test::addSubjectThroughForm(window.subjectManager(), "S02", 24);
    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);

    bool ready = false;
    QObject::connect(window.sessionHost(), &SessionHost::progress,
                     [&](const app::SessionProgress& p) {
                         if (p.block >= 3 && p.activity == QLatin1String("train") && p.step > 250)
                             ready = true;
                     });
    test::startFromPanel(window.sessionPanel(), "S01", "exp1", "intermediate",
                         app::defaultPresetName(), 11);
    if (!QTest::qWaitFor([&] { return ready; }, 600000))
        qFatal("the session did not reach block 3");
    QTest::qWait(2 * PlotsPanel::kRedrawIntervalMs + 100); // let the plots and the tray catch up
    const QPixmap shot = window.screen()->grabWindow(0);
    if (!shot.save(out))
        qFatal("cannot write %s", qPrintable(out));
    qInfo("wrote %s (%dx%d)", qPrintable(out), shot.width(), shot.height());
    window.sessionHost()->stopAndWait(30000);
    return 0;
}
