// cotilt-bench loop: the control loop in real time (200 ms periods, a person in
// the loop) while the learner runs update bursts flat out on the other core and
// the recorder writes every transition to a study database. Reports how far
// each step's start is from its schedule: p50, p99 and max (target p99 ≤ 2 ms),
// and the overruns.

#include "bench_options.h"
#include "bench_registry.h"
#include "bench_session.h"

#include "cotilt/app/control_loop.h"
#include "cotilt/app/learner_worker.h"
#include "cotilt/app/recorder.h"
#include "cotilt/app/simulated_person.h"
#include "cotilt/sim/tray_world.h"

#include <QCoreApplication>
#include <QTemporaryDir>
#include <QThread>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <vector>

namespace cotilt::bench {

namespace {

using namespace cotilt::app;

double percentile(std::vector<double> v, double q) {
    if (v.empty())
        return 0.0;
    std::sort(v.begin(), v.end());
    const std::size_t i = std::min(
        v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5));
    return v[i];
}

int runLoop(const Args& args) {
    int argc = 1;
    char name[] = "cotilt-bench";
    char* argv[] = {name, nullptr};
    QCoreApplication app(argc, argv);
    BenchOptions opt(
        args, {{"seconds", "20"}, {"preset", "paper"}, {"layout", "paper"}, {"period-ms", "200"}});
    const double seconds = opt.real("seconds");
    const double periodMs = opt.real("period-ms");
    sim::Layout layout = sim::resolveLayout(opt.str("layout"), resourcesDir().toStdString());
    layout.periodS = periodMs / 1000.0;
    const int steps = std::max(1, static_cast<int>(seconds * 1000.0 / periodMs));
    registerRecordMetaTypes();

    QTemporaryDir tmp;
    auto slot = std::make_shared<PolicySlot>();
    agent::SacConfig sac = agent::SacConfig::preset(opt.str("preset"));
    withoutRandomPhase(sac); // the policy network runs at every step
    LearnerConfig lc;
    lc.synchronous = false;
    auto* learner = new LearnerWorker(sac, slot, lc);

    // Fill the replay buffer with a few random episodes, as fast as possible.
    auto person = std::make_shared<SimulatedPerson>(*PersonProfile::named("intermediate"), layout,
                                                    TrayAxis::Y, 1);
    {
        ControlLoop fill(std::make_unique<sim::TrayWorld>(layout, 2), slot, {});
        QObject::connect(&fill, &ControlLoop::learningTransitions, learner,
                         &LearnerWorker::addTransitions);
        SegmentPlan p;
        p.phase = Phase::Train;
        p.agentMode = AgentMode::Random;
        p.stepBudget = 1000;
        p.person = person;
        p.feedLearner = true;
        fill.runSegment(p);
    }

    auto* recorder = new Recorder(tmp.filePath("loop.sqlite"));
    QThread recorderThread;
    recorder->moveToThread(&recorderThread);
    recorderThread.start();

    // The learner: bursts of 500 updates (each publishes a snapshot) until told to stop.
    std::atomic<bool> stop{false};
    std::atomic<long long> updates{0};
    QThread* learnerThread = QThread::create([&] {
        while (!stop.load()) {
            learner->runBurst(1, 500);
            updates.fetch_add(500);
        }
        delete learner;
    });
    learner->moveToThread(learnerThread);
    learnerThread->start(QThread::LowPriority);

    ControlLoopConfig cc;
    cc.realTime = true;
    cc.keepPeriodErrors = true;
    cc.transitionBatchSteps = 5;
    ControlLoop loop(std::make_unique<sim::TrayWorld>(layout, 3), slot, cc);
    QObject::connect(&loop, &ControlLoop::transitionsReady, recorder, &Recorder::recordTransitions,
                     Qt::QueuedConnection);
    QObject::connect(&loop, &ControlLoop::episodeStarted, recorder, &Recorder::recordEpisodeStarted,
                     Qt::QueuedConnection);
    QObject::connect(&loop, &ControlLoop::episodeFinished, recorder,
                     &Recorder::recordEpisodeFinished, Qt::QueuedConnection);
    SegmentPlan plan;
    plan.phase = Phase::Train;
    plan.agentMode = AgentMode::Stochastic;
    plan.stepBudget = steps;
    plan.person = person;
    QThread loopThread; // the loop runs in its own high-priority thread, as in a session
    loop.moveToThread(&loopThread);
    SegmentResult result;
    QObject::connect(
        &loop, &ControlLoop::segmentFinished, &app,
        [&](const SegmentResult& r) {
            result = r;
            app.quit();
        },
        Qt::QueuedConnection);
    loopThread.start(QThread::TimeCriticalPriority);
    QMetaObject::invokeMethod(
        &loop, [&] { loop.startSegment(plan); }, Qt::QueuedConnection);
    app.exec();
    loopThread.quit();
    loopThread.wait();

    stop.store(true);
    learnerThread->wait();
    delete learnerThread;
    QMetaObject::invokeMethod(recorder, "flushAndStop", Qt::BlockingQueuedConnection);
    recorderThread.quit();
    recorderThread.wait();
    delete recorder;

    const LoopTiming t = loop.timing();
    const double p50 = percentile(t.startErrorsUs, 0.50);
    const double p99 = percentile(t.startErrorsUs, 0.99);
    const double mx = t.startErrorsUs.empty()
                          ? 0.0
                          : *std::max_element(t.startErrorsUs.begin(), t.startErrorsUs.end());
    const double work99 = percentile(t.stepWorkUs, 0.99);
    std::printf("{\"figure\":\"loop_period_error_us\",\"period_ms\":%.0f,\"periods\":%lld,\"p50\":%"
                ".1f,\"p99\":%.1f,"
                "\"max\":%.1f,\"target_p99_max\":2000,\"overruns\":%lld,\"step_work_p99_us\":%.1f,"
                "\"learner_updates_meanwhile\":%lld,\"sched_fifo\":%s,\"completed\":%s}\n",
                periodMs, static_cast<long long>(t.periods), p50, p99, mx,
                static_cast<long long>(t.overruns), work99, updates.load(),
                t.realTimeScheduling ? "true" : "false", result.completed ? "true" : "false");
    return p99 <= 2000.0 && result.completed ? 0 : 1;
}

} // namespace

int benchLoop(const Args& args) {
    try {
        return runLoop(args);
    } catch (const BenchOptions::HelpRequested&) {
        std::printf(
            "usage: cotilt-bench loop [--seconds 20] [--period-ms 200] [--preset paper] [--layout "
            "paper]\n"
            "The control loop in real time with the learner running bursts on the other core\n"
            "and the recorder writing; prints the p50/p99/max error of each step's start, µs.\n");
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-bench loop: %s\n", e.what());
        return 2;
    }
}

} // namespace cotilt::bench
