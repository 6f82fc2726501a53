// The session plan (app/session_plan.h), without threads or an event loop:
// the stage order of exp1- and exp2-like protocols and of the concurrent
// schedule, a resume's plan, the seeds of every part (reproducible, distinct
// per stage), and the ETA's figures.

#include "cotilt/app/protocol.h"
#include "cotilt/app/session_plan.h"

#include "support/protocol_support.h"

#include <QSet>
#include <QtTest>

using namespace cotilt::app;

namespace {

using cotilt::testing::block;
using cotilt::testing::exp1Like;

// exp2's shape: probe trials with the fixed partner, human–human trials at the end.
Protocol exp2Like() {
    Protocol p = exp1Like();
    p.name = "exp2-like";
    p.blocks[0].probeTrials = 5;
    p.blocks[2].probeTrials = 5;
    p.humanHumanTrials = 4;
    return p;
}

using K = PlannedStage;

QString describe(const PlannedStage& s) {
    static const char* kinds[] = {"segment", "burst", "concurrent", "checkpoint"};
    QString d = QStringLiteral("%1 b%2").arg(kinds[s.kind]).arg(s.block);
    if (s.kind == K::Segment || s.kind == K::ConcurrentTrain)
        d += QStringLiteral(" %1 %2").arg(phaseName(s.phase), agentModeName(s.mode));
    if (s.episodes)
        d += QStringLiteral(" x%1").arg(s.episodes);
    if (s.steps)
        d += QStringLiteral(" %1 steps").arg(s.steps);
    if (s.updates)
        d += QStringLiteral(" %1 updates").arg(s.updates);
    if (s.updatesPerStep > 0)
        d += QStringLiteral(" %1/step").arg(s.updatesPerStep);
    return d;
}

QStringList describe(const SessionPlan& plan) {
    QStringList out;
    for (const PlannedStage& s : plan.stages())
        out << describe(s);
    return out;
}

} // namespace

class TestSessionPlan : public QObject {
    Q_OBJECT
private slots:
    void exp1LikeStagesInOrder() {
        const SessionPlan plan(exp1Like(), 1);
        const QStringList expected = {
            "segment b0 test random x10",
            "checkpoint b0",
            "segment b1 train random 500 steps",
            "burst b1 20000 updates",
            "segment b1 test mean x10",
            "checkpoint b1",
            "segment b2 train stochastic 500 steps",
            "burst b2 20000 updates",
            "segment b2 test mean x10",
            "checkpoint b2",
        };
        QCOMPARE(describe(plan), expected);
    }

    void exp2LikeProbesAndHumanHumanTrials() {
        const SessionPlan plan(exp2Like(), 1);
        const QStringList expected = {
            "segment b0 test random x10",
            "segment b0 probe random x5",
            "checkpoint b0",
            "segment b1 train random 500 steps",
            "burst b1 20000 updates",
            "segment b1 test mean x10",
            "checkpoint b1",
            "segment b2 train stochastic 500 steps",
            "burst b2 20000 updates",
            "segment b2 test mean x10",
            "segment b2 probe mean x5",
            "checkpoint b2",
            // After the last block, numbered as the block after it.
            "segment b3 human-human expert x4",
        };
        QCOMPARE(describe(plan), expected);
    }

    // A study design's pre/post placement: before learning the trials are
    // recorded in block 0 ahead of its tests; "both" runs them again after.
    void humanHumanTrialsBeforeAndAfterLearning() {
        Protocol p = exp2Like();
        p.humanHumanPlacement = HumanHumanPlacement::Before;
        QStringList plan = describe(SessionPlan(p, 1));
        QCOMPARE(plan.first(), QString("segment b0 human-human expert x4"));
        QCOMPARE(plan.at(1), QString("segment b0 test random x10"));
        QCOMPARE(plan.count("segment b0 human-human expert x4"), 1);
        QVERIFY(!plan.contains("segment b3 human-human expert x4"));

        p.humanHumanPlacement = HumanHumanPlacement::Both;
        plan = describe(SessionPlan(p, 1));
        QCOMPARE(plan.first(), QString("segment b0 human-human expert x4"));
        QCOMPARE(plan.last(), QString("segment b3 human-human expert x4"));
        // A resume from block 1 has the pre-test behind it.
        plan = describe(SessionPlan(p, 1, 1));
        QCOMPARE(plan.first(), QString("segment b1 train random 500 steps"));
        QCOMPARE(plan.last(), QString("segment b3 human-human expert x4"));
    }

    void concurrentScheduleLearnsDuringInteraction() {
        Protocol p = exp1Like();
        p.schedule = Schedule::Concurrent;
        p.updatesPerStep = 40;
        for (ProtocolBlock& b : p.blocks)
            b.offlineUpdates = 0;
        const SessionPlan plan(p, 1);
        const QStringList expected = {
            "segment b0 test random x10",
            "checkpoint b0",
            "concurrent b1 train random 500 steps 40/step",
            "segment b1 test mean x10",
            "checkpoint b1",
            "concurrent b2 train stochastic 500 steps 40/step",
            "segment b2 test mean x10",
            "checkpoint b2",
        };
        QCOMPARE(describe(plan), expected);
        // An offline burst in a concurrent protocol is not run.
        p.blocks[1].offlineUpdates = 100;
        QCOMPARE(describe(SessionPlan(p, 1)), expected);
    }

    void aResumeStartsAtTheInterruptedBlock() {
        const SessionPlan whole(exp2Like(), 3);
        const SessionPlan resumed(exp2Like(), 3, 2);
        QCOMPARE(resumed.size(), std::size_t(6));
        // The same stages as the whole plan's from block 2 on.
        const std::vector<PlannedStage> tail(whole.stages().end() - 6, whole.stages().end());
        QVERIFY(resumed.stages() == tail);
        QCOMPARE(resumed[0].block, 2);
        QCOMPARE(resumed[0].phase, Phase::Train);
        // From the human–human "block": only those trials.
        const SessionPlan last(exp2Like(), 3, 3);
        QCOMPARE(describe(last), QStringList{"segment b3 human-human expert x4"});
        // An empty protocol plans nothing.
        QCOMPARE(SessionPlan(Protocol{}, 1).size(), std::size_t(0));
    }

    void seedsAreReproduciblePerStage() {
        const SessionSeeds a(42), b(42), other(43);
        QCOMPARE(a.agent(), b.agent());
        QCOMPARE(a.person(), b.person());
        QCOMPARE(a.expert(), b.expert());
        QCOMPARE(a.probePartner(), b.probePartner());
        QCOMPARE(a.tray(2, Phase::Test), b.tray(2, Phase::Test));
        QCOMPARE(a.actions(2, Phase::Test), b.actions(2, Phase::Test));
        QVERIFY(a.agent() != other.agent());
        QVERIFY(a.tray(2, Phase::Test) != other.tray(2, Phase::Test));
        // Every part and every (block, phase) its own stream; none is 0.
        QSet<quint64> seen = {a.agent(), a.person(), a.expert(), a.probePartner()};
        for (int blk = 0; blk < 10; ++blk)
            for (Phase ph : {Phase::Train, Phase::Test, Phase::Probe, Phase::HumanHuman}) {
                seen.insert(a.tray(blk, ph));
                seen.insert(a.actions(blk, ph));
            }
        QCOMPARE(seen.size(), 4 + 10 * 4 * 2);
        QVERIFY(!seen.contains(0));
        // A resumed plan's seeds are the whole plan's.
        QCOMPARE(SessionPlan(exp1Like(), 42, 2).seeds().tray(2, Phase::Test),
                 SessionPlan(exp1Like(), 42).seeds().tray(2, Phase::Test));
        QCOMPARE(SessionPlan(exp1Like(), 42).seeds().session(), quint64(42));
    }

    // The seeds as the sessions recorded so far drew them (splitmix64 of
    // the seed and a tag): changing them would change every replayed session.
    void seedsAreTheRecordedOnes() {
        QCOMPARE(SessionSeeds(1).agent(), Q_UINT64_C(17190259764134245991));
        QCOMPARE(SessionSeeds(1).tray(1, Phase::Test), Q_UINT64_C(1562882558866105108));
        QCOMPARE(SessionSeeds(7).actions(2, Phase::Train), Q_UINT64_C(5407108305275874437));
    }

    void workLeftAfterEachStage() {
        const SessionPlan plan(exp1Like(), 1);
        // After the last stage: nothing.
        QCOMPARE(plan.workAfter(plan.size() - 1).steps, 0);
        QCOMPARE(plan.workAfter(plan.size() - 1).updates, 0);
        // After block 0's tests: its checkpoint, then 2 x (500 steps, 20000
        // updates, 10 tests at half the 200-step cap).
        const SessionPlan::Work w = plan.workAfter(0);
        QCOMPARE(w.steps, 2 * (500 + 10 * 100));
        QCOMPARE(w.updates, 2 * 20000);
        // A concurrent stage's updates: its ratio times its steps.
        Protocol p = exp1Like();
        p.schedule = Schedule::Concurrent;
        p.updatesPerStep = 2.5;
        QCOMPARE(SessionPlan(p, 1).workAfter(0).updates, 2 * 1250);
    }

    void etaFromTheMeasuredRates() {
        const SessionPlan plan(exp1Like(), 1);
        RateEstimate guess;
        QCOMPARE(guess.stepSeconds(), 2e-4); // before any measurement
        QCOMPARE(guess.updateSeconds(), 4e-4);
        QCOMPARE(RateEstimate(true).stepSeconds(), 0.2);      // a person or the rig: 200 ms periods
        QCOMPARE(RateEstimate(true, 0.1).stepSeconds(), 0.1); // the layout's own period
        // During block 0's tests, 300 steps and no updates left in it.
        QCOMPARE(plan.etaSeconds(0, 300, 0, guess), (300 + 3000) * 2e-4 + 40000 * 4e-4);

        RateEstimate r;
        r.stepsTaken(100, 1.0); // 10 ms a step
        QCOMPARE(r.stepSeconds(), 0.01);
        r.stepsTaken(100, 2.0); // 20 ms: blended 0.8 / 0.2
        QCOMPARE(r.stepSeconds(), 0.8 * 0.01 + 0.2 * 0.02);
        r.stepsTaken(0, 5.0); // nothing taken: no rate
        QCOMPARE(r.stepSeconds(), 0.8 * 0.01 + 0.2 * 0.02);
        r.updatesDone(1000, 2.0);
        QCOMPARE(r.updateSeconds(), 2e-3);
        r.updatesDone(0, 1.0);
        QCOMPARE(r.updateSeconds(), 2e-3);
        // In block 1's burst with 5000 updates left.
        const double step = r.stepSeconds();
        QCOMPARE(plan.etaSeconds(3, 0, 5000, r),
                 5000 * 2e-3 + (1000 + 500 + 1000) * step + 20000 * 2e-3);
        QCOMPARE(plan.etaSeconds(plan.size() - 1, 0, 0, r), 0.0);
    }

    void realTimeHumanHumanStagesCountAtThePeriod() {
        // A keyboard expert on x in a simulated session: the human-human
        // trials take 0.2 s a step however fast the rest ran.
        Protocol p = exp1Like();
        p.humanHumanTrials = 4;
        const SessionPlan plan(p, 1);
        std::size_t hh = plan.size();
        for (std::size_t i = 0; i < plan.size(); ++i)
            if (plan[i].phase == Phase::HumanHuman)
                hh = i;
        QVERIFY(hh < plan.size());
        QCOMPARE(plan.workAfter(0, true).realTimeSteps, 4 * 100);
        QCOMPARE(plan.workAfter(0, true).steps + plan.workAfter(0, true).realTimeSteps,
                 plan.workAfter(0).steps);
        RateEstimate r;
        r.stepsTaken(100, 0.1); // 1 ms a step
        const double fast = plan.etaSeconds(0, 0, 0, r);
        r.setHumanHumanRealTime(true);
        QCOMPARE(plan.etaSeconds(0, 0, 0, r), fast - 400 * 1e-3 + 400 * 0.2);
        // In the human-human stage itself, its steps left at the period.
        QCOMPARE(plan.etaSeconds(hh, 150, 0, r), 150 * 0.2 + plan.workAfter(hh, true).steps * 1e-3 +
                                                     plan.workAfter(hh, true).realTimeSteps * 0.2 +
                                                     plan.workAfter(hh, true).updates * 4e-4);
    }
};

QTEST_GUILESS_MAIN(TestSessionPlan)
#include "test_session_plan.moc"
