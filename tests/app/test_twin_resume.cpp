// Rig sessions are resumable (issue 6), against an in-process cotilt-twin in
// real time: a tiny two-block protocol on the rig backend is aborted
// mid-block, refused without the rig (naming cotilt-run's flags) and with
// another calibration, then resumed with a factory and completed; the
// episodes that count are exactly the protocol's, the interrupted attempt's
// rows kept and marked. And a sim session is never continued on the rig.

#include "test_twin_session_support.h"

#include <QJsonDocument>
#include <QJsonObject>
#include <QtTest>

#include <map>

using namespace cotilt;
using namespace cotilt::app;
using namespace cotilt::testing;

class TestTwinResume : public QObject {
    Q_OBJECT

private slots:
    void rigSessionAbortedMidBlockResumesAndCompletes() {
        auto twin = makeTwin();
        Study study;
        const Protocol protocol = tinyProtocol(2, 8, 50, 2, 4);
        const auto rig = twin->rigSettings(false);
        auto person = std::make_shared<ScriptedPartner>();
        person->commandAt = [](int call, int) { return call % 2 == 0 ? 0.3 : -0.3; };
        qint64 id = 0;
        {
            ExperimentController first(study.path);
            // Block 0: calls 0..7; block 1's training: 8..15. Stop in its second episode.
            person->onCall = [&](int call) {
                if (call == 13)
                    first.abort();
            };
            id = first.prepareSession(study.subject, rigSetup(*twin, protocol, person));
            const SessionOutcome out = first.run();
            QVERIFY(!out.completed);
            QCOMPARE(out.status, SessionStatus::Interrupted);
        }
        person->onCall = {};
        {
            // Without the rig: refused, naming what to pass.
            ExperimentController c(study.path);
            try {
                c.prepareResume(id, person);
                QFAIL("a rig session resumed without a factory");
            } catch (const SessionError& e) {
                const QString m = QString::fromUtf8(e.what());
                QVERIFY2(m.contains("--backend rig") && m.contains("--robot") &&
                             m.contains("--mocap"),
                         e.what());
            }
        }
        {
            // With another calibration: refused, and nothing written.
            QJsonObject other =
                QJsonDocument::fromJson(robot::rigDescription(rig, {}).toUtf8()).object();
            other["calibration"] = "/elsewhere/rig-calibration.json";
            other["calibrationSha256"] = QString(64, 'a');
            ExperimentController c(study.path);
            c.setResumeBackendConfig(
                QString::fromUtf8(QJsonDocument(other).toJson(QJsonDocument::Compact)));
            try {
                c.prepareResume(id, person, robot::rigEnvironmentFactory(rig));
                QFAIL("a rig session resumed with another calibration");
            } catch (const SessionError& e) {
                QVERIFY2(QString::fromUtf8(e.what()).contains("calibration"), e.what());
            }
            QCOMPARE(StudyDatabase(study.path).session(id)->attempt, 0);
        }
        ExperimentController second(study.path);
        second.setResumeBackendConfig(robot::rigDescription(rig, {}));
        QCOMPARE(second.prepareResume(id, person, robot::rigEnvironmentFactory(rig)), id);
        QCOMPARE(second.attempt(), 1);
        const SessionOutcome out = second.run();
        QVERIFY2(out.completed, qPrintable(out.message));
        qInfo("rig session: resumed at attempt 1 and completed in %.1f s", out.wallSeconds);

        StudyDatabase db(study.path);
        QCOMPARE(db.session(id)->status, SessionStatus::Completed);
        EpisodeQuery counted;
        counted.includeInterrupted = false;
        counted.completedOnly = true;
        std::map<std::pair<int, Phase>, int> count;
        int trainSteps = 0;
        for (const EpisodeRecord& e : db.episodes(id, counted)) {
            ++count[{e.block, e.phase}];
            if (e.phase == Phase::Train)
                trainSteps += e.steps;
            QCOMPARE(db.transitions(id, e.attempt, e.seq).size(), e.steps);
            // Block 0 ran once (attempt 0); block 1 again, whole, in attempt 1.
            QCOMPARE(e.attempt, e.block == 0 ? 0 : 1);
        }
        QCOMPARE(count[std::make_pair(0, Phase::Test)], 2);
        QCOMPARE(trainSteps, 8);
        QCOMPARE(count[std::make_pair(1, Phase::Test)], 2);
        int marked = 0, aborted = 0;
        for (const EpisodeRecord& e : db.episodes(id)) {
            if (e.attempt == 0 && e.block == 1) {
                QVERIFY(e.interrupted); // kept, marked
                ++marked;
                aborted += e.status == EpisodeStatus::Aborted ? 1 : 0;
            }
        }
        QCOMPARE(marked, 2); // the training episode that completed and the one stopped
        QCOMPARE(aborted, 1);
        int configs = 0;
        for (const EventRecord& e : db.events(id))
            configs += e.type == "backend-config" ? 1 : 0;
        QCOMPARE(configs, 2); // one per attempt
    }

    void simSessionIsNotResumedOnTheRig() {
        Study study;
        SessionSetup setup;
        setup.protocol = tinyProtocol(1, 2, 0, 0, 2);
        setup.layout = paperLayout();
        qint64 id = 0;
        {
            ExperimentController c(study.path);
            id = c.prepareSession(study.subject, setup);
        }
        ExperimentController c(study.path);
        ControlLoop::EnvironmentFactory factory = [](quint64) -> std::unique_ptr<sim::Environment> {
            return nullptr;
        };
        try {
            c.prepareResume(id, nullptr, factory);
            QFAIL("a sim session resumed on the rig");
        } catch (const SessionError& e) {
            QVERIFY2(QString::fromUtf8(e.what()).contains("simulated"), e.what());
        }
        QCOMPARE(StudyDatabase(study.path).session(id)->attempt, 0);
    }

    void recordedBackendConfigIsTheNewestDescription() {
        Study study;
        StudyDatabase db(study.path);
        SessionRecord s;
        s.subjectId = study.subject;
        s.backend = "rig";
        s = db.createSession(s);
        RecordBatch batch;
        auto event = [&](int attempt, const QString& detail, int second) {
            EventRecord e;
            e.sessionId = s.id;
            e.attempt = attempt;
            e.time = QDateTime(QDate(2026, 12, 14), QTime(20, 0, second), Qt::UTC);
            e.type = "backend-config";
            e.detail = detail;
            batch.events.push_back(e);
        };
        event(0, R"({"calibration":"/a.json","calibrationSha256":"aaa"})", 1);
        event(1, R"({"calibration":"/b.json","calibrationSha256":"bbb"})", 2);
        // A resume without a description (the calibration unchecked) is no description.
        event(2, R"({"unchecked":"resumed without a description of the rig"})", 3);
        db.writeBatch(batch);
        const QJsonObject o = ExperimentController::recordedBackendConfig(db, s.id);
        QCOMPARE(o.value("calibrationSha256").toString(), QString("bbb"));
        QVERIFY(ExperimentController::recordedBackendConfig(db, s.id + 1).isEmpty());
    }
};

QTEST_GUILESS_MAIN(TestTwinResume)
#include "test_twin_resume.moc"
