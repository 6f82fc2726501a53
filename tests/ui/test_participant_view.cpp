// The participant view during a short session with a person at the keyboard
// (real time, a 2 s countdown): it tells the subject what comes next, the
// block counts, the time the robot has been learning, the countdown numbers
// and the end, shows a message the experimenter raises, and holds no
// experimenter widget. It saves the view during a countdown as
// build/tests/screenshots/participant-view.png, or in $COTILT_SCREENSHOT_DIR
// (copied by hand to docs/screenshots/). GL, under X.

#include "gui_test_support.h"

#include "participant_window.h"
#include "tray_view.h"

#include <QAbstractScrollArea>
#include <QAbstractSlider>
#include <QDir>
#include <QImage>
#include <QPainter>

using namespace cotilt;
using namespace cotilt::ui;

namespace {

// Block 0: one test game (random agent); block 1: 10 training steps, an
// offline burst and one test game; then one game with the expert. 10-step games.
QString writeShortProtocol(const QString& dir) {
    const QString path = dir + "/participant.json";
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly))
        qFatal("cannot write %s", qPrintable(path));
    f.write(R"({"name": "participant", "description": "participant view test",
        "schedule": "offline", "episodeStepCap": 10, "blocks": [
        {"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 1, "probeTrials": 0, "randomAgent": true},
        {"interactionSteps": 10, "offlineUpdates": 3000, "testTrials": 1, "probeTrials": 0, "randomAgent": true}],
        "humanHumanTrials": 1, "probePartner": "intermediate"})");
    return path;
}

} // namespace

class TestParticipantView : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void guidesTheSubjectThroughAShortSession();

private:
    QTemporaryDir m_dir;
};

void TestParticipantView::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
    QString why;
    if (!MainWindow::openGlWidgetsAvailable(&why)) {
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL(qPrintable("OpenGL widgets are required here: " + why));
        QSKIP(qPrintable("no OpenGL widgets on this platform: " + why));
    }
}

void TestParticipantView::guidesTheSubjectThroughAShortSession() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800);
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("participant.db"), true, &why), qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);
    window.setParticipantViewVisible(true);
    ParticipantWindow* view = window.participantWindow();
    QVERIFY(view);
    view->resize(720, 860);
    QVERIFY(QTest::qWaitForWindowExposed(view));

    // What the subject reads, sampled as it changes (the learning timer ticks by itself).
    QStringList prompts; // "prompt | next"
    QStringList countdowns;
    QImage shot;
    auto grabView = [&] {
        QImage image = view->grab().toImage();
        TrayView* tray = view->trayView();
        const QImage frame = tray->grabFramebuffer();
        // The tray is a native OpenGL window inside, which grab() leaves out.
        QPainter painter(&image);
        painter.drawImage(QRect(tray->mapTo(view, QPoint(0, 0)), tray->size()), frame);
        return image;
    };
    QTimer sampler;
    sampler.setInterval(40);
    connect(&sampler, &QTimer::timeout, this, [&] {
        const QString p = view->promptLabel()->text() + " | " + view->nextLabel()->text();
        if (prompts.isEmpty() || prompts.last() != p)
            prompts << p;
        const QString c = view->countdownText();
        if (!c.isEmpty() && (countdowns.isEmpty() || countdowns.last() != c))
            countdowns << c;
        if (shot.isNull() && c == "2" && p.startsWith("Test games — block 1 of 1"))
            shot = grabView(); // the countdown before the test game, with its "Next:"
    });
    sampler.start();

    bool finished = false;
    app::SessionOutcome outcome;
    connect(window.sessionHost(), &SessionHost::sessionFinished, this,
            [&](const app::SessionOutcome& o) {
                outcome = o;
                finished = true;
            });
    window.sessionHost()->setCountdownSeconds(2);
    test::startFromPanel(window.sessionPanel(), "S01", writeShortProtocol(m_dir.path()), "keyboard",
                         "paper", 4);
    QVERIFY2(QTest::qWaitFor([&] { return finished; }, 90000), qPrintable(prompts.join('\n')));
    QTest::qWait(100);
    sampler.stop();
    QVERIFY2(outcome.completed, qPrintable(outcome.message));
    const QString seen = prompts.join('\n');
    qInfo("the participant view said:\n%s\ncountdown: %s", qPrintable(seen),
          qPrintable(countdowns.join(' ')));

    // The stages in order, each with the next one named before it starts.
    const QStringList inOrder = {
        "Test games — before training | Next: training with the robot — block 1 of 1",
        "Training with the robot — block 1 of 1 | Next: the robot learns from your games",
        "The robot is learning — 0:0",
        "Test games — block 1 of 1 | Next: 1 game with the expert",
        "Games with the expert | This is the last part of the session",
        "Thank you — the session is over | ",
    };
    int at = -1;
    for (const QString& expected : inOrder) {
        int found = -1;
        for (int i = at + 1; i < prompts.size() && found < 0; ++i)
            if (prompts[i].startsWith(expected))
                found = i;
        QVERIFY2(
            found >= 0,
            qPrintable(
                QStringLiteral("not seen after line %1: '%2'\n%3").arg(at).arg(expected, seen)));
        at = found;
    }
    // The learning timer counts while the burst runs, with the time left once measured.
    QVERIFY2(prompts.filter(QRegularExpression("^The robot is learning — 0:0\\d \\(about "
                                               "\\d+:\\d\\d left\\)"))
                     .size() >= 1,
             qPrintable(seen));
    // Four games, each counted down 2, 1, then "Go!".
    QCOMPARE(countdowns.join(' '), QString("2 1 Go! 2 1 Go! 2 1 Go! 2 1 Go!"));
    QVERIFY(view->countdownText().isEmpty());

    // A message from the experimenter's side, in place of the prompts, then back.
    view->showWaiting("Please wait — the experimenter is handing over the controller");
    QCOMPARE(view->promptLabel()->text(),
             QString("Please wait — the experimenter is handing over the controller"));
    QVERIFY(view->nextLabel()->text().isEmpty());
    view->clearWaiting();
    QCOMPARE(view->promptLabel()->text(), QString("Thank you — the session is over"));

    // Nothing for the experimenter: no controls, charts, tables or numbers of the agent.
    QVERIFY(view->findChildren<QAbstractButton*>().isEmpty());
    QVERIFY(view->findChildren<QComboBox*>().isEmpty());
    QVERIFY(view->findChildren<QLineEdit*>().isEmpty());
    QVERIFY(view->findChildren<QAbstractSpinBox*>().isEmpty());
    QVERIFY(view->findChildren<QAbstractSlider*>().isEmpty());
    QVERIFY(view->findChildren<QProgressBar*>().isEmpty());
    QVERIFY(view->findChildren<QAbstractScrollArea*>().isEmpty()); // charts, tables, logs
    for (const char* word : {"loss", "alpha", "entropy", "update", "seed", "reward"})
        QVERIFY2(!seen.contains(QLatin1String(word), Qt::CaseInsensitive), word);

    QVERIFY2(!shot.isNull(), "no countdown before the test game of block 1 was seen");
    QString dir = qEnvironmentVariable("COTILT_SCREENSHOT_DIR");
    if (dir.isEmpty())
        dir = QCoreApplication::applicationDirPath() + "/screenshots";
    QVERIFY(QDir().mkpath(dir));
    const QString path = dir + "/participant-view.png";
    QVERIFY2(shot.save(path), qPrintable(path));
    qInfo("wrote %s (%dx%d)", qPrintable(path), shot.width(), shot.height());
    view->close();
}

QTEST_MAIN(TestParticipantView)
#include "test_participant_view.moc"
