// Acceptance 3 of issue 4: a headless study killed with SIGKILL at 20 random
// (seeded) moments and resumed with --resume each time ends as one completed
// protocol, and the database holds every committed transition exactly once:
// the episodes that count form the protocol exactly, each with all its steps,
// and the interrupted attempts' rows are kept, marked, never doubled.

#include "cotilt/agent/rng.h"
#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/study_database.h"
#include "support/session_support.h"

#include <QElapsedTimer>
#include <QProcess>
#include <QSqlQuery>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <map>
#include <set>
#include <signal.h>

using namespace cotilt;
using namespace cotilt::app;

namespace {

// Short enough for CI (a few seconds uninterrupted), with many short blocks so
// that the kills, each about one block's time apart, land in every phase
// (training, updates, tests, checkpoints) across the protocol: block 0, then
// 24 blocks of training, updates and a test, then human–human trials.
constexpr int kTrainingBlocks = 24;

QByteArray resumeProtocolJson() {
    QByteArray blocks = R"({"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 2,
                            "probeTrials": 0, "randomAgent": true})";
    for (int b = 1; b <= kTrainingBlocks; ++b)
        blocks += QByteArray(R"(, {"interactionSteps": 100, "offlineUpdates": 1500,
                            "testTrials": 1, "probeTrials": )") +
                  (b == 1 ? "1" : "0") + R"(, "randomAgent": )" + (b == 1 ? "true" : "false") + "}";
    return R"({"name": "resume-ci",
               "description": "test_resume: many short blocks, so that kills land mid-run",
               "schedule": "offline", "episodeStepCap": 120, "blocks": [)" +
           blocks + R"(], "humanHumanTrials": 2, "probePartner": "intermediate"})";
}

qint64 scalar(QSqlDatabase db, const QString& sql) {
    QSqlQuery q(db);
    if (!q.exec(sql) || !q.next())
        return -1;
    return q.value(0).toLongLong();
}

// A new study at `path` with one subject, S01; returns its id.
qint64 addSubjectS01(const QString& path) {
    StudyDatabase db(path);
    SubjectRecord r;
    r.code = "S01";
    return db.addSubject(r).id;
}

// The shipped smoke protocol on the paper layout (the seed is the caller's).
SessionSetup smokeSetup() {
    SessionSetup setup;
    setup.protocol = loadProtocol("smoke", COTILT_RESOURCES_DIR);
    setup.layout = testing::paperLayout();
    return setup;
}

} // namespace

class TestResume : public QObject {
    Q_OBJECT
private slots:
    void killedTwentyTimesThenResumedGivesOneCompleteProtocol() {
        QTemporaryDir dir;
        const QString protocolPath = dir.filePath("resume-ci.json");
        {
            QFile f(protocolPath);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(resumeProtocolJson());
        }
        const Protocol protocol = loadProtocolFile(protocolPath);
        const QString dbPath = dir.filePath("study.sqlite");
        const QStringList base = {"--protocol", protocolPath, "--partner", "intermediate", "--seed",
                                  "3", "--db", dbPath,
                                  // Commits land inside blocks, so kills find
                                  // committed rows of unfinished blocks to keep.
                                  "--commit-interval-ms", "50"};

        // The kill moments scale with an uninterrupted run of the same protocol
        // on this machine, measured first, so that they land mid-run on a fast
        // machine and a slow one alike: each run is killed after 0.4–1.6 of a
        // block's mean time, so it finishes about one block at most (the
        // block in flight runs again on resume) and 20 kills spread over the
        // protocol without reaching its end.
        qint64 wholeRunMs = 0;
        {
            QProcess reference;
            reference.setStandardOutputFile(QProcess::nullDevice());
            reference.setStandardErrorFile(QProcess::nullDevice());
            QStringList args = base;
            args[args.indexOf("--db") + 1] = dir.filePath("reference.sqlite");
            QElapsedTimer clock;
            clock.start();
            reference.start(COTILT_RUN_BINARY, args);
            QVERIFY(reference.waitForFinished(120000));
            QCOMPARE(reference.exitCode(), 0);
            wholeRunMs = clock.elapsed();
        }

        agent::Rng rng(20261214); // the kill moments are seeded
        int killed = 0;
        int finishedEarly = 0;
        for (int i = 0; i < 20; ++i) {
            QProcess child;
            child.setStandardOutputFile(QProcess::nullDevice());
            child.setStandardErrorFile(QProcess::nullDevice());
            child.start(COTILT_RUN_BINARY, i == 0 ? base : base + QStringList{"--resume"});
            QVERIFY2(child.waitForStarted(10000), qPrintable(child.errorString()));
            const double blockMs = static_cast<double>(wholeRunMs) / (kTrainingBlocks + 2);
            const double fraction = 0.4 + 1.2 * (static_cast<double>(rng.below(1000)) / 1000.0);
            const int delayMs = std::max(20, static_cast<int>(fraction * blockMs));
            if (child.waitForFinished(delayMs)) {
                // It got to the end before this kill: the next run just finds
                // nothing left to do.
                QCOMPARE(child.exitCode(), 0);
                ++finishedEarly;
                continue;
            }
            ::kill(static_cast<pid_t>(child.processId()), SIGKILL);
            QVERIFY(child.waitForFinished(10000));
            QCOMPARE(child.exitStatus(), QProcess::CrashExit);
            ++killed;
        }
        qInfo("uninterrupted run %lld ms; %d of 20 kills landed mid-run", wholeRunMs, killed);
        QVERIFY2(killed >= 18,
                 qPrintable(QString("only %1 of 20 kills landed mid-run").arg(killed)));

        QProcess last;
        last.setProcessChannelMode(QProcess::ForwardedErrorChannel);
        last.setStandardOutputFile(QProcess::nullDevice());
        last.start(COTILT_RUN_BINARY, base + QStringList{"--resume"});
        QVERIFY(last.waitForFinished(120000));
        QCOMPARE(last.exitStatus(), QProcess::NormalExit);
        QCOMPARE(last.exitCode(), 0);

        StudyDatabase db(dbPath);
        const auto sessions = db.sessions();
        QCOMPARE(sessions.size(), 1); // resumed every time, never started afresh
        const SessionRecord s = sessions.front();
        QCOMPARE(s.status, SessionStatus::Completed);
        QCOMPARE(s.lastCompletedBlock, kTrainingBlocks);
        qInfo("%d kills mid-run, %d runs finished before their kill, %d attempts", killed,
              finishedEarly, s.attempt + 1);
        QVERIFY(s.attempt >= 1);

        // The episodes that count (completed, not interrupted) are the protocol, exactly.
        EpisodeQuery valid;
        valid.includeInterrupted = false;
        valid.completedOnly = true;
        const auto episodes = db.episodes(s.id, valid);
        std::map<std::pair<int, Phase>, int> count;
        std::map<int, int> trainSteps;
        for (const EpisodeRecord& e : episodes) {
            ++count[{e.block, e.phase}];
            if (e.phase == Phase::Train)
                trainSteps[e.block] += e.steps;
        }
        for (int b = 0; b < static_cast<int>(protocol.blocks.size()); ++b) {
            const ProtocolBlock& blk = protocol.blocks[static_cast<std::size_t>(b)];
            QCOMPARE(trainSteps[b], blk.interactionSteps);
            QCOMPARE(count[std::make_pair(b, Phase::Test)], blk.testTrials);
            QCOMPARE(count[std::make_pair(b, Phase::Probe)], blk.probeTrials);
        }
        QCOMPARE(count[std::make_pair(kTrainingBlocks + 1, Phase::HumanHuman)],
                 protocol.humanHumanTrials); // one block after the last
        // Each block's counted episodes come from one attempt (the block ran
        // again whole after a kill, never stitched together).
        std::map<std::pair<int, Phase>, std::set<int>> attemptsOf;
        for (const EpisodeRecord& e : episodes)
            attemptsOf[{e.block, e.phase}].insert(e.attempt);
        for (const auto& [key, attempts] : attemptsOf)
            QVERIFY2(attempts.size() == 1,
                     qPrintable(QString("block %1 mixes attempts").arg(key.first)));

        // Every committed transition exactly once: each counted episode has
        // each of its steps once; no transition belongs to no episode.
        qint64 counted = 0;
        for (const EpisodeRecord& e : episodes) {
            const auto tr = db.transitions(s.id, e.attempt, e.seq);
            QCOMPARE(tr.size(), e.steps);
            for (int t = 0; t < tr.size(); ++t)
                QCOMPARE(tr[t].t, t);
            counted += e.steps;
        }
        QCOMPARE(
            counted, static_cast<qint64>(protocol.totalInteractionSteps()) + [&] {
                qint64 n = 0;
                for (const auto& e : episodes)
                    n += e.phase == Phase::Train ? 0 : e.steps;
                return n;
            }());
        QSqlDatabase c = db.connection();
        QCOMPARE(
            scalar(c,
                   "SELECT COUNT(*) FROM transitions t WHERE NOT EXISTS (SELECT 1 FROM episodes e "
                   "WHERE e.session_id = t.session_id AND e.attempt = t.attempt AND e.seq = "
                   "t.episode_seq)"),
            0);
        // Rows of interrupted episodes are kept (marked), and their
        // transitions are still there.
        EpisodeQuery all;
        qint64 allSteps = 0;
        int interrupted = 0;
        for (const EpisodeRecord& e : db.episodes(s.id, all)) {
            interrupted += e.interrupted ? 1 : 0;
            allSteps += db.transitions(s.id, e.attempt, e.seq).size();
        }
        QCOMPARE(db.transitionCount(s.id), allSteps);
        qInfo("%d episodes of interrupted attempts kept and marked", interrupted);

        // The learner's updates that count are 1..total, each once: every
        // resume continued from its checkpoint's update count.
        std::set<qint64> indices;
        for (const UpdateRecord& u : db.updates(s.id, false))
            QVERIFY2(indices.insert(u.updateIndex).second, "an update index counted twice");
        QCOMPARE(static_cast<long long>(indices.size()), protocol.totalUpdates());
        QCOMPARE(*indices.begin(), 1);
        QCOMPARE(*indices.rbegin(), protocol.totalUpdates());
    }

    void resumeMarksTheInterruptedBlockAndRunsItAgain() {
        // In one process, deterministic: stop after block 1's training (its
        // rows are committed on the way out), resume, finish.
        QTemporaryDir dir;
        const QString path = dir.filePath("study.sqlite");
        const qint64 subject = addSubjectS01(path);
        SessionSetup setup = smokeSetup();
        setup.seed = 5;
        qint64 id = 0;
        {
            ExperimentController first(path);
            id = first.prepareSession(subject, setup);
            first.setSegmentHook([&](int segments) {
                if (segments == 2)
                    first.abort();
            });
            QVERIFY(!first.run().completed);
        }
        {
            StudyDatabase db(path);
            EpisodeQuery train;
            train.phase = Phase::Train;
            QVERIFY(!db.episodes(id, train).isEmpty()); // committed before the stop
        }
        ExperimentController second(path);
        QCOMPARE(second.prepareResume(id), id);
        QCOMPARE(second.attempt(), 1);
        QCOMPARE(second.learningCurve().size(),
                 std::size_t(1)); // block 0's point, from the database
        const SessionOutcome out = second.run();
        QVERIFY2(out.completed, qPrintable(out.message));
        QCOMPARE(out.learningCurve.size(), std::size_t(2));

        StudyDatabase db(path);
        EpisodeQuery train;
        train.phase = Phase::Train;
        int marked = 0, counted = 0;
        for (const EpisodeRecord& e : db.episodes(id, train)) {
            if (e.attempt == 0) {
                QVERIFY(e.interrupted); // kept, marked
                ++marked;
            } else {
                QVERIFY(!e.interrupted);
                counted += e.steps;
            }
        }
        QVERIFY(marked > 0);
        QCOMPARE(counted, 50);
        // Block 0 ran once, in attempt 0, and still counts.
        const auto tests = db.scoresByBlock(id, Phase::Test);
        QCOMPARE(tests.size(), 2);
        QCOMPARE(tests[0].scores.size(), 2);
        EpisodeQuery block0;
        block0.block = 0;
        for (const EpisodeRecord& e : db.episodes(id, block0))
            QCOMPARE(e.attempt, 0);
        // A completed session cannot be resumed again.
        ExperimentController third(path);
        QVERIFY_THROWS_EXCEPTION(SessionError, third.prepareResume(id));
    }

    void emergencyStopBetweenSegmentsIsRecordedAndResumable() {
        // The e-stop comes after block 1's training, before its update burst:
        // no segment is in flight to record it, so the controller does.
        QTemporaryDir dir;
        const QString path = dir.filePath("study.sqlite");
        const qint64 subject = addSubjectS01(path);
        SessionSetup setup = smokeSetup();
        setup.seed = 6;
        qint64 id = 0;
        {
            ExperimentController c(path);
            id = c.prepareSession(subject, setup);
            c.setSegmentHook([&](int segments) {
                if (segments == 2)
                    c.emergencyStop();
            });
            const SessionOutcome out = c.run();
            QVERIFY(!out.completed);
            QCOMPARE(out.status, SessionStatus::Interrupted);
        }
        StudyDatabase db(path);
        int estops = 0;
        for (const EventRecord& e : db.events(id))
            estops += e.type == "e-stop" ? 1 : 0;
        QCOMPARE(estops, 1);
        ExperimentController again(path);
        QCOMPARE(again.prepareResume(id), id);
        QVERIFY(again.run().completed);
    }
};

QTEST_GUILESS_MAIN(TestResume)
#include "test_resume.moc"
