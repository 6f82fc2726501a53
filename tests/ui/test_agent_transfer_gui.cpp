// The Session panel's agent choice (docs/transfer.md), offscreen: the combo
// lists the completed sessions' blocks; choosing one starts a session whose
// row holds the init columns; the Results tab names the source; a file that is
// not a checkpoint is refused naming the field, and no session is created.

#include "gui_test_support.h"

#include "session_panel_transfer.h"

#include "cotilt/app/agent_init.h"

#include <QCheckBox>
#include <QSignalSpy>

using namespace cotilt;
using namespace cotilt::ui;

class TestAgentTransferGui : public QObject {
    Q_OBJECT
    QTemporaryDir m_dir;

private slots:
    void initTestCase() {
        test::prepareApplication();
        QVERIFY(m_dir.isValid());
    }

    void chooseAnEarlierSessionsBlock() {
        MainWindow window(COTILT_RESOURCES_DIR);
        window.resize(1280, 960);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        const QString study = m_dir.filePath("transfer.db");
        QString why;
        QVERIFY2(window.openStudy(study, true, &why), qPrintable(why));
        {
            app::StudyDatabase db(study);
            for (const char* code : {"S01", "S02", "S03"}) {
                app::SubjectRecord s;
                s.code = code;
                db.addSubject(s);
            }
        }
        SessionPanel* panel = window.sessionPanel();
        panel->reloadSubjects();
        AgentInitForm* agent = panel->agentInitForm();
        QCOMPARE(agent->sourceBox()->count(), 2); // from scratch, from file…
        QVERIFY(!agent->replayBox()->isEnabled());

        SessionHost* host = window.sessionHost();
        QSignalSpy finished(host, &SessionHost::sessionFinished);
        test::startFromPanel(panel, "S01", "smoke", "intermediate", "paper", 3);
        QVERIFY(finished.wait(90000));
        const auto first = finished.takeFirst().first().value<app::SessionOutcome>();
        QVERIFY2(first.completed, qPrintable(first.message));

        // The completed session's blocks are offered, its last first (the
        // panel reloads the list when a session ends; again here, once the
        // recorder has surely committed the session's end).
        QTRY_COMPARE_WITH_TIMEOUT(app::StudyDatabase(study).session(first.sessionId)->status,
                                  app::SessionStatus::Completed, 5000);
        agent->reload();
        QStringList texts;
        for (int i = 0; i < agent->sourceBox()->count(); ++i)
            texts << agent->sourceBox()->itemText(i);
        QCOMPARE(
            texts,
            QStringList({"From scratch",
                         QString("From session %1 (S01), block 1, its last").arg(first.sessionId),
                         QString("From session %1 (S01), block 0").arg(first.sessionId),
                         "From file…"}));
        QVERIFY(agent->selectSession(first.sessionId, 1));
        QVERIFY(agent->replayBox()->isEnabled());
        agent->replayBox()->setChecked(true);
        test::startFromPanel(panel, "S02", "smoke", "intermediate", "paper", 4);
        QVERIFY(finished.wait(90000));
        const auto second = finished.takeFirst().first().value<app::SessionOutcome>();
        QVERIFY2(second.completed, qPrintable(second.message));
        app::AgentInit init;
        {
            app::StudyDatabase db(study);
            init = db.agentInit(second.sessionId);
            QCOMPARE(init.source, QFileInfo(study).absoluteFilePath());
            QCOMPARE(init.session, first.sessionId);
            QCOMPARE(init.block, 1);
            QCOMPARE(init.replay, true);
            QCOMPARE(init.sha256, db.checkpointForBlock(first.sessionId, 1)->sha256);
        }
        QCOMPARE(app::describeAgentInit(init),
                 QString("from session %1, block 1 (transfer.db), replay carried over")
                     .arg(first.sessionId));

        // A file that is not a checkpoint: refused, naming the field; no session.
        const QString bad = m_dir.filePath("not-a-checkpoint.ckpt");
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write("this is not an agent");
        }
        agent->setCheckpointFile(bad);
        QCOMPARE(agent->choice().file, bad);
        const int sessionsBefore = app::StudyDatabase(study).sessions().size();
        test::startFromPanel(panel, "S03", "smoke", "intermediate", "paper", 5);
        QTRY_VERIFY_WITH_TIMEOUT(panel->messageLabel()->text().contains("Agent: "), 5000);
        QVERIFY2(panel->messageLabel()->text().contains("not-a-checkpoint.ckpt"),
                 qPrintable(panel->messageLabel()->text()));
        QCOMPARE(host->state(), SessionHost::State::Idle);
        QCOMPARE(app::StudyDatabase(study).sessions().size(), sessionsBefore);
    }
};

QTEST_MAIN(TestAgentTransferGui)
#include "test_agent_transfer_gui.moc"
