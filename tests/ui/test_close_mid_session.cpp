// Closing the window in the middle of a session asks first; "No" keeps it
// running, "Yes" stops the loop, flushes the recorder and leaves a session the
// next start can resume. The Space key is an emergency stop, recorded.

#include "gui_test_support.h"

#include "cotilt/app/experiment_controller.h"

#include <QLabel>

using namespace cotilt;
using namespace cotilt::ui;

class TestCloseMidSession : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void closeAsksStopsAndLeavesResumable();
    void spaceKeyIsARecordedEmergencyStop();

private:
    // A window on a fresh study with subject S01, running `protocol`, returned
    // once the session has passed block 0 (a checkpoint exists).
    std::unique_ptr<MainWindow> runningWindow(const QString& studyName);
    QTemporaryDir m_dir;
    QString m_protocol;
};

void TestCloseMidSession::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
    // Long enough to be caught in flight: 3 blocks of 2,000 steps and 3,000 updates.
    m_protocol = test::writeProtocol(m_dir.path(), "long", 3, 2000, 3000, 2, 2);
}

std::unique_ptr<MainWindow> TestCloseMidSession::runningWindow(const QString& studyName) {
    auto window = std::make_unique<MainWindow>(COTILT_RESOURCES_DIR);
    window->show();
    QString why;
    if (!window->openStudy(m_dir.filePath(studyName), true, &why))
        qFatal("%s", qPrintable(why));
    test::addSubjectThroughForm(window->subjectManager(), "S01", 30);
    auto pastBlockZero = std::make_shared<bool>(false);
    connect(window->sessionHost(), &SessionHost::progress, window.get(),
            [pastBlockZero](const app::SessionProgress& p) {
                if (p.block >= 1 && p.activity == QLatin1String("train") && p.step > 100)
                    *pastBlockZero = true;
            });
    test::startFromPanel(window->sessionPanel(), "S01", m_protocol, "intermediate", "paper", 3);
    if (!QTest::qWaitFor([&] { return *pastBlockZero; }, 30000))
        qFatal("the session did not reach block 1");
    return window;
}

void TestCloseMidSession::closeAsksStopsAndLeavesResumable() {
    auto window = runningWindow("close.db");
    SessionHost* host = window->sessionHost();
    const qint64 sessionId = host->sessionId();
    int episodesSeen = 0;
    connect(host, &SessionHost::episodeFinished, window.get(),
            [&](const app::EpisodeRecord&) { ++episodesSeen; });

    // "No": nothing happens, the session runs on.
    bool asked = false;
    test::answerNextMessageBox(QMessageBox::No, &asked);
    QVERIFY(!window->close());
    QVERIFY(asked);
    QVERIFY(window->isVisible());
    QCOMPARE(host->state(), SessionHost::State::Running);

    // "Yes": stops, flushes, closes.
    asked = false;
    test::answerNextMessageBox(QMessageBox::Yes, &asked);
    QVERIFY(window->close());
    QVERIFY(asked);
    QCOMPARE(host->state(), SessionHost::State::Idle);
    QVERIFY(!window->isVisible());

    {
        app::StudyDatabase db(m_dir.filePath("close.db"));
        const auto session = db.session(sessionId);
        QVERIFY(session);
        QCOMPARE(session->status, app::SessionStatus::Interrupted);
        QVERIFY(session->lastCompletedBlock >= 0);
        bool listed = false;
        for (const app::SessionRecord& s : db.findInterruptedSessions())
            listed = listed || s.id == sessionId;
        QVERIFY(listed);
        // The recorder was flushed: no episode left "running", every finished one on disk.
        const auto episodes = db.episodes(sessionId);
        int completed = 0;
        for (const app::EpisodeRecord& e : episodes) {
            QVERIFY2(e.status != app::EpisodeStatus::Running, "an episode was left running");
            completed += e.status == app::EpisodeStatus::Completed ? 1 : 0;
        }
        QVERIFY(completed > 0);
        QVERIFY(episodes.size() >= episodesSeen);
        QVERIFY(db.transitionCount(sessionId) > 0);
    }
    window.reset();

    // The next start offers to resume it, and resuming works.
    MainWindow again(COTILT_RESOURCES_DIR);
    again.show();
    QString why;
    QVERIFY2(again.openStudy(m_dir.filePath("close.db"), false, &why), qPrintable(why));
    SessionPanel* panel = again.sessionPanel();
    QVERIFY(panel->hasInterruptedSessions());
    QCOMPARE(panel->interruptedBox()->currentData().toLongLong(), sessionId);
    QVERIFY(panel->resumeSessionButton()->isEnabled());
    QSignalSpy started(again.sessionHost(), &SessionHost::sessionStarted);
    QTest::mouseClick(panel->resumeSessionButton(), Qt::LeftButton);
    QVERIFY2(started.count() == 1, qPrintable(panel->messageLabel()->text()));
    QCOMPARE(started.first().at(3).toBool(), true);
    QCOMPARE(again.sessionHost()->state(), SessionHost::State::Running);
    QVERIFY(again.sessionHost()->stopAndWait(30000));
    app::StudyDatabase db(m_dir.filePath("close.db"));
    QCOMPARE(db.session(sessionId)->attempt, 1);
}

void TestCloseMidSession::spaceKeyIsARecordedEmergencyStop() {
    auto window = runningWindow("estop.db");
    SessionHost* host = window->sessionHost();
    const qint64 sessionId = host->sessionId();
    QSignalSpy finished(host, &SessionHost::sessionFinished);
    // Space, wherever the focus is (here: the subject code field).
    window->subjectManager()->codeEdit()->setFocus();
    QTest::keyClick(window->subjectManager()->codeEdit(), Qt::Key_Space);
    QVERIFY(finished.count() == 1 || finished.wait(20000));
    QCOMPARE(host->state(), SessionHost::State::Idle);
    QVERIFY(!window->subjectManager()->codeEdit()->text().contains(' '));
    app::StudyDatabase db(m_dir.filePath("estop.db"));
    bool recorded = false;
    for (const app::EventRecord& e : db.events(sessionId))
        recorded = recorded || e.type == QLatin1String("e-stop");
    QVERIFY2(recorded, "no e-stop event in the study file");
    QCOMPARE(db.session(sessionId)->status, app::SessionStatus::Interrupted);
    window->close();
}

QTEST_MAIN(TestCloseMidSession)
#include "test_close_mid_session.moc"
