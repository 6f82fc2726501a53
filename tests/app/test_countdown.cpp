// The countdown before each episode when a person plays in real time
// (ControlLoopConfig::countdownSeconds): its signals come in order before the
// episode begins, the first step waits for it, nothing of it is recorded (the
// episodes and transitions are those of a run without it), and an abort or a
// pause during it is handled at once. Against the Box2D tray, 50 ms periods;
// and the engine counts down for a person at this computer only.

#include "cotilt/app/control_loop.h"
#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/protocol.h"
#include "cotilt/sim/layout.h"
#include "cotilt/sim/tray_world.h"
#include "support/session_support.h"

#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <chrono>
#include <cmath>
#include <thread>

using namespace cotilt;
using namespace cotilt::app;

namespace {

using Clock = std::chrono::steady_clock;

struct Run {
    QStringList log; // "countdown 1", "started 0", "step 0", "finished 0", in order
    QVector<EpisodeRecord> episodes;
    QVector<TransitionRecord> transitions;
    QVector<EventRecord> events;
    std::vector<double> firstStepAfterCountdownS; // per episode, from its countdown's first signal
    SegmentResult result;
};

struct Loop {
    std::shared_ptr<testing::ScriptedPartner> person = std::make_shared<testing::ScriptedPartner>();
    std::unique_ptr<ControlLoop> loop;
    Run run;
    Clock::time_point countdownBegan{};
    bool counting = false;

    explicit Loop(int countdownSeconds, bool realTime = true, bool keepsTime = false) {
        ControlLoopConfig c;
        c.realTime = realTime;
        c.environmentKeepsTime = keepsTime;
        c.countdownSeconds = countdownSeconds;
        sim::Layout layout = sim::loadShippedLayout("paper", COTILT_RESOURCES_DIR "");
        layout.periodS = 0.05;
        loop = std::make_unique<ControlLoop>(nullptr, std::make_shared<PolicySlot>(), c);
        loop->setEnvironmentFactory([layout](quint64 seed) -> std::unique_ptr<sim::Environment> {
            return std::make_unique<sim::TrayWorld>(layout, seed);
        });
        person->commandAt = [this](int call, int step) {
            if (step == 0) {
                run.log << QStringLiteral("step 0");
                if (countdownBegan != Clock::time_point{})
                    run.firstStepAfterCountdownS.push_back(
                        std::chrono::duration<double>(Clock::now() - countdownBegan).count());
                countdownBegan = {};
            }
            return std::sin(0.3 * call); // a person who moves
        };
        QObject::connect(loop.get(), &ControlLoop::countdown, [this](int left) {
            run.log << QStringLiteral("countdown %1").arg(left);
            if (!counting) {
                counting = true;
                countdownBegan = Clock::now();
            }
            if (left == 0)
                counting = false;
        });
        QObject::connect(loop.get(), &ControlLoop::traySnapshot, [this](const TraySnapshot& s) {
            if (s.episodeStep == 0) // the ball shown at its start before the countdown
                run.log << QStringLiteral("start shown %1").arg(s.episodeIndex);
        });
        QObject::connect(loop.get(), &ControlLoop::episodeStarted, [this](const EpisodeRecord& e) {
            run.log << QStringLiteral("started %1").arg(e.index);
        });
        QObject::connect(loop.get(), &ControlLoop::episodeFinished, [this](const EpisodeRecord& e) {
            run.log << QStringLiteral("finished %1").arg(e.index);
            run.episodes << e;
        });
        QObject::connect(loop.get(), &ControlLoop::transitionsReady,
                         [this](const QVector<TransitionRecord>& t) { run.transitions << t; });
        QObject::connect(loop.get(), &ControlLoop::eventOccurred, [this](const EventRecord& e) {
            if (e.type != QLatin1String("realtime"))
                run.events << e;
        });
    }
    SegmentPlan plan(int episodes) const {
        SegmentPlan p;
        p.block = 1;
        p.phase = Phase::Test;
        p.agentMode = AgentMode::Random;
        p.episodes = episodes;
        p.episodeStepCap = 8;
        p.person = person;
        p.rngSeed = 11;
        p.environmentSeed = 5;
        return p;
    }
    Run& segment(int episodes) {
        run.result = loop->runSegment(plan(episodes));
        return run;
    }
};

bool sameTransition(const TransitionRecord& a, const TransitionRecord& b) {
    return a.episodeSeq == b.episodeSeq && a.t == b.t && a.state == b.state &&
           a.agentAction == b.agentAction && a.humanCommand == b.humanCommand &&
           a.reward == b.reward && a.nextState == b.nextState && a.done == b.done;
}

bool sameEpisode(const EpisodeRecord& a, const EpisodeRecord& b) {
    return a.seq == b.seq && a.block == b.block && a.phase == b.phase && a.index == b.index &&
           a.steps == b.steps && a.reached == b.reached && a.score == b.score &&
           a.episodeReturn == b.episodeReturn && a.status == b.status;
}

} // namespace

class TestCountdown : public QObject {
    Q_OBJECT
private slots:
    void countdownPrecedesEachEpisodeAndChangesNoRecord() {
        Loop with(1);
        const Run& a = with.segment(2);
        QVERIFY(a.result.completed);
        const QStringList expected = {
            "start shown 0", "countdown 1", "countdown 0", "started 0", "step 0", "finished 0",
            "start shown 1", "countdown 1", "countdown 0", "started 1", "step 0", "finished 1"};
        QCOMPARE(a.log, expected);
        QCOMPARE(a.firstStepAfterCountdownS.size(), std::size_t(2));
        for (double s : a.firstStepAfterCountdownS)
            QVERIFY2(s >= 1.0, qPrintable(QString::number(s))); // a lower bound only
        QVERIFY(a.events.isEmpty()); // the countdown itself records nothing

        Loop without(0);
        const Run& b = without.segment(2);
        QVERIFY(b.result.completed);
        QCOMPARE(b.log, (QStringList{"started 0", "step 0", "finished 0", "started 1", "step 0",
                                     "finished 1"}));
        QCOMPARE(a.episodes.size(), b.episodes.size());
        for (int i = 0; i < a.episodes.size(); ++i)
            QVERIFY(sameEpisode(a.episodes[i], b.episodes[i]));
        QCOMPARE(a.transitions.size(), b.transitions.size());
        QVERIFY(!a.transitions.isEmpty());
        for (int i = 0; i < a.transitions.size(); ++i)
            QVERIFY2(sameTransition(a.transitions[i], b.transitions[i]),
                     qPrintable(QString::number(i)));
        QCOMPARE(a.result.scores, b.result.scores);
        QCOMPARE(a.result.steps, b.result.steps);
    }

    void abortDuringTheCountdownEndsAtOnceWithNoEpisode() {
        Loop l(3);
        QObject::connect(l.loop.get(), &ControlLoop::countdown, [&](int left) {
            if (left == 3)
                l.loop->requestAbort(); // in the loop's thread: the wait must not begin
        });
        const auto began = Clock::now();
        const Run& r = l.segment(2);
        const double took = std::chrono::duration<double>(Clock::now() - began).count();
        QVERIFY(!r.result.completed);
        QCOMPARE(r.result.error, QString("aborted"));
        QCOMPARE(r.log, (QStringList{"start shown 0", "countdown 3"}));
        QVERIFY(r.episodes.isEmpty());
        QVERIFY(r.transitions.isEmpty());
        QCOMPARE(r.result.steps, 0);
        qInfo("aborted in the countdown: the segment ended after %.3f s", took);
    }

    void abortFromAnotherThreadEndsTheWait() {
        Loop l(3);
        std::thread aborter;
        QObject::connect(l.loop.get(), &ControlLoop::countdown, [&](int left) {
            if (left == 2)
                aborter = std::thread([&] {
                    std::this_thread::sleep_for(std::chrono::milliseconds(50));
                    l.loop->emergencyStop(QStringLiteral("test"));
                });
        });
        const Run& r = l.segment(2);
        if (aborter.joinable())
            aborter.join();
        QVERIFY(!r.result.completed);
        QCOMPARE(r.result.error, QString("emergency stop"));
        QVERIFY(r.log.mid(0, 2) == (QStringList{"start shown 0", "countdown 3"}));
        QVERIFY(!r.log.contains("countdown 0"));
        QVERIFY(!r.log.contains("started 0"));
        QVERIFY(r.episodes.isEmpty());
        QVERIFY(r.transitions.isEmpty());
        QCOMPARE(r.events.size(), 1);
        QCOMPARE(r.events[0].type, QString("e-stop"));
        QCOMPARE(r.events[0].episodeSeq, qint64(-1));
    }

    void pauseDuringTheCountdownStartsItAgain() {
        Loop l(2);
        std::thread resumer;
        bool paused = false;
        QObject::connect(l.loop.get(), &ControlLoop::countdown, [&](int left) {
            if (left == 1 && !paused) {
                paused = true;
                l.loop->requestPause();
                resumer = std::thread([&] {
                    std::this_thread::sleep_for(std::chrono::milliseconds(100));
                    l.loop->requestResume();
                });
            }
        });
        const Run& r = l.segment(1);
        if (resumer.joinable())
            resumer.join();
        QVERIFY(r.result.completed);
        QCOMPARE(r.log,
                 (QStringList{"start shown 0", "countdown 2", "countdown 1", "countdown 2",
                              "countdown 1", "countdown 0", "started 0", "step 0", "finished 0"}));
        QCOMPARE(r.events.size(), 2);
        QCOMPARE(r.events[0].type, QString("pause"));
        QVERIFY(r.events[0].detail.contains("countdown before episode 0"));
        QCOMPARE(r.events[0].episodeSeq, qint64(-1));
        QCOMPARE(r.events[1].type, QString("resume"));
        QCOMPARE(r.episodes.size(), 1);
    }

    void noCountdownWhenTheLoopDoesNotKeepRealTime() {
        Loop fast(3, false);
        QVERIFY(fast.segment(2).result.completed);
        QVERIFY(!fast.run.log.join(' ').contains("countdown"));
        Loop worldKeepsTime(3, false, true); // the rig: the loop does not count down
        QVERIFY(worldKeepsTime.segment(1).result.completed);
        QVERIFY(!worldKeepsTime.run.log.join(' ').contains("countdown"));
    }

    void theEngineCountsDownForAPersonHereOnly() {
        // One block of one 3-step test game, in real time (200 ms steps) both times:
        // a person at this computer (the keyboard) gets the countdown, a simulated
        // one does not, and the stage's progress comes before the countdown.
        QTemporaryDir dir;
        Protocol protocol;
        protocol.name = "countdown";
        protocol.episodeStepCap = 3;
        ProtocolBlock b;
        b.testTrials = 1;
        b.randomAgent = true;
        protocol.blocks = {b};
        auto runWith = [&](std::shared_ptr<Partner> person, const QString& db) {
            SessionSetup s;
            s.protocol = protocol;
            s.layout = testing::paperLayout();
            s.partner = PartnerChoice::parse(person ? "keyboard" : "intermediate");
            s.person = person;
            s.realTime = true;
            ExperimentController c(dir.filePath(db));
            c.setCountdownSeconds(1);
            QStringList log;
            QObject::connect(&c, &ExperimentController::countdown,
                             [&](int left) { log << QStringLiteral("countdown %1").arg(left); });
            QObject::connect(&c, &ExperimentController::progress, [&](const SessionProgress& p) {
                const QString line = QStringLiteral("stage %1 %2").arg(p.stage).arg(p.activity);
                if (log.isEmpty() || log.last() != line)
                    log << line;
            });
            c.prepareSession(testing::addSubject(dir.filePath(db)), s);
            const SessionOutcome o = c.run();
            log << (o.completed ? QStringLiteral("completed") : o.message);
            return log;
        };
        const QStringList person = runWith(std::make_shared<KeyboardPartner>(), "person.db");
        QCOMPARE(person, (QStringList{"stage 0 test", "countdown 1", "countdown 0", "stage 0 test",
                                      "stage 1 checkpoint", "completed"}));
        const QStringList simulated = runWith(nullptr, "simulated.db");
        QCOMPARE(simulated, (QStringList{"stage 0 test", "stage 1 checkpoint", "completed"}));
    }
};

QTEST_GUILESS_MAIN(TestCountdown)
#include "test_countdown.moc"
