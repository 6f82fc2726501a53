#include "cotilt/app/control_loop.h"

#include <QDateTime>

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <exception>
#include <thread>

namespace cotilt::app {

using Clock = std::chrono::steady_clock;

QString agentModeName(AgentMode mode) {
    switch (mode) {
    case AgentMode::Random:
        return QStringLiteral("random");
    case AgentMode::Stochastic:
        return QStringLiteral("stochastic");
    case AgentMode::Mean:
        return QStringLiteral("mean");
    case AgentMode::Partner:
        return QStringLiteral("expert");
    }
    return {};
}

int episodeScore(bool reached, int stepsTaken) {
    return reached ? 201 - stepsTaken : 0;
}

namespace {

std::array<float, 6> toFloats(const sim::Observation& o) {
    const auto a = o.toArray();
    std::array<float, 6> f{};
    for (std::size_t i = 0; i < a.size(); ++i)
        f[i] = static_cast<float>(a[i]);
    return f;
}

} // namespace

ControlLoop::ControlLoop(std::unique_ptr<sim::Environment> environment,
                         std::shared_ptr<PolicySlot> policy, ControlLoopConfig config,
                         QObject* parent)
    : QObject(parent)
    , m_env(std::move(environment))
    , m_policy(std::move(policy))
    , m_config(std::move(config)) {
    registerRecordMetaTypes();
    qRegisterMetaType<SegmentPlan>();
    qRegisterMetaType<SegmentResult>();
    qRegisterMetaType<TraySnapshot>();
    qRegisterMetaType<LoopTimingReport>();
}

ControlLoop::~ControlLoop() = default;

void ControlLoop::setEnvironment(std::unique_ptr<sim::Environment> environment) {
    installEnvironment(std::move(environment));
}

void ControlLoop::installEnvironment(std::unique_ptr<sim::Environment> environment) {
    std::unique_ptr<sim::Environment> old;
    {
        std::lock_guard lock(m_envMutex);
        old = std::move(m_env);
    }
    // The old world goes before the new one is made (the rig: stopl, links
    // closed), outside the lock, so an e-stop never waits for it.
    old.reset();
    if (!environment)
        return;
    std::lock_guard lock(m_envMutex);
    m_env = std::move(environment);
    if (m_estop.load())
        m_env->emergencyStop("emergency stop (requested while the environment was being made)");
}

void ControlLoop::requestPause() {
    m_paused.store(true);
}

void ControlLoop::requestResume() {
    {
        std::lock_guard lock(m_pauseMutex);
        m_paused.store(false);
    }
    m_pauseCv.notify_all();
}

void ControlLoop::requestAbort() {
    {
        std::lock_guard lock(m_pauseMutex);
        m_abort.store(true);
    }
    m_pauseCv.notify_all();
}

void ControlLoop::emergencyStop(const QString& reason) {
    m_estop.store(true);
    {
        // At once, from this thread: the rig sends stopl now, whatever the
        // loop's thread is doing (a step in flight, a reset).
        std::lock_guard lock(m_envMutex);
        if (m_env)
            m_env->emergencyStop(reason.isEmpty() ? std::string("emergency stop (experimenter)")
                                                  : reason.toStdString());
    }
    requestAbort();
}

LoopTiming ControlLoop::timing() const {
    std::lock_guard lock(m_timingMutex);
    return m_timing;
}

void ControlLoop::startSegment(cotilt::app::SegmentPlan plan) {
    const SegmentResult result = runSegment(plan);
    emit segmentFinished(result);
}

namespace {

// Real-time priority for the thread of a real-time segment, where the system
// grants it, and wake-ups exactly when asked (the default timer slack is
// 50 µs), so a busy learner or a compile on the other core cannot delay a
// step. The thread's scheduling is restored when the segment ends.
class RealTimeScope {
public:
    explicit RealTimeScope(bool enable) {
        if (!enable)
            return;
        m_active = true;
        pthread_getschedparam(pthread_self(), &m_oldPolicy, &m_oldParam);
        m_oldSlack = prctl(PR_GET_TIMERSLACK, 0UL, 0UL, 0UL, 0UL);
        prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
        sched_param param{};
        param.sched_priority = std::min(20, sched_get_priority_max(SCHED_FIFO));
        m_rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
        m_priority = param.sched_priority;
    }
    ~RealTimeScope() {
        if (!m_active)
            return;
        if (m_rc == 0)
            pthread_setschedparam(pthread_self(), m_oldPolicy, &m_oldParam);
        if (m_oldSlack > 0)
            prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(m_oldSlack), 0UL, 0UL, 0UL);
    }
    bool granted() const { return m_active && m_rc == 0; }
    QString describe() const {
        return m_rc == 0
                   ? QStringLiteral("loop thread scheduled SCHED_FIFO %1").arg(m_priority)
                   : QStringLiteral("loop thread on normal scheduling (SCHED_FIFO refused: %1)")
                         .arg(QString::fromLocal8Bit(strerror(m_rc)));
    }

private:
    bool m_active = false;
    int m_rc = -1;
    int m_priority = 0;
    int m_oldPolicy = SCHED_OTHER;
    sched_param m_oldParam{};
    int m_oldSlack = 0;
};

} // namespace

void ControlLoop::waitWhilePaused() {
    std::unique_lock lock(m_pauseMutex);
    m_pauseCv.wait(lock, [this] { return !m_paused.load() || m_abort.load(); });
}

void ControlLoop::failOnHoldFault(SegmentResult& result, const QString& why, qint64 episodeSeq) {
    drainWorldEvents(episodeSeq);
    emitEvent(QStringLiteral("fault"), why, episodeSeq);
    result.error = QStringLiteral("the tray reported a fault: %1").arg(why);
    m_abort.store(true);
}

bool ControlLoop::holdWhilePaused(SegmentResult& result) {
    std::string why;
    bool ok = m_env->hold(true, &why);
    // Polled while paused, so what the world does meanwhile (a dropout, a
    // protective stop) is recorded as it happens, and a fault ends the
    // segment at once rather than at the resume.
    while (ok) {
        {
            std::unique_lock lock(m_pauseMutex);
            if (m_pauseCv.wait_for(lock, std::chrono::milliseconds(100),
                                   [this] { return !m_paused.load() || m_abort.load(); }))
                break;
        }
        ok = m_env->hold(true, &why);
        drainWorldEvents(-1);
    }
    if (ok) {
        ok = m_env->hold(false, &why);
    } else {
        std::string ignored;
        m_env->hold(false, &ignored);
    }
    drainWorldEvents(-1);
    if (!ok && !m_estop.load()) { // an e-stop has its own event
        failOnHoldFault(result, QString::fromStdString(why), -1);
        return false;
    }
    if (!ok || m_abort.load())
        return false;
    emitEvent(QStringLiteral("resume"), QStringLiteral("released from the hold; a reset follows"),
              -1);
    return true;
}

void ControlLoop::emitEvent(const QString& type, const QString& detail, qint64 episodeSeq) {
    EventRecord e;
    e.sessionId = m_config.sessionId;
    e.attempt = m_config.attempt;
    e.time = QDateTime::currentDateTimeUtc();
    e.type = type;
    e.detail = detail;
    e.episodeSeq = episodeSeq;
    emit eventOccurred(e);
}

void ControlLoop::drainWorldEvents(qint64 episodeSeq) {
    if (!m_env)
        return;
    for (const sim::WorldEvent& w : m_env->takeEvents())
        emitEvent(QString::fromStdString(w.type), QString::fromStdString(w.detail), episodeSeq);
}

void ControlLoop::noteStepInterval(double intervalS, double periodS) {
    const double errorUs = std::abs(intervalS - periodS) * 1e6;
    ++m_report.periods;
    m_report.lastErrorUs = errorUs;
    m_report.lastIntervalUs = intervalS * 1e6;
    m_report.periodS = periodS;
    m_report.loopKeepsTime = m_config.realTime;
    m_reportWindowMaxUs = std::max(m_reportWindowMaxUs, errorUs);
    if (!m_config.realTime && intervalS > 1.5 * periodS)
        ++m_report.overruns; // the loop's own count, below, when it keeps the time
    const auto now = Clock::now();
    if (m_reported && now - m_lastReport < std::chrono::milliseconds(500))
        return;
    m_reported = true;
    m_lastReport = now;
    {
        std::lock_guard lock(m_timingMutex);
        m_report.realTimeScheduling = m_timing.realTimeScheduling;
        if (m_config.realTime)
            m_report.overruns = m_timing.overruns;
    }
    LoopTimingReport r = m_report;
    r.windowMaxErrorUs = m_reportWindowMaxUs;
    m_reportWindowMaxUs = 0.0;
    emit loopTiming(r);
}

void ControlLoop::flush(QVector<TransitionRecord>& pending, bool feedLearner) {
    if (pending.isEmpty())
        return;
    emit transitionsReady(pending);
    if (feedLearner)
        emit learningTransitions(pending);
    pending.clear();
}

SegmentResult ControlLoop::runSegment(const SegmentPlan& plan) {
    SegmentResult result;
    result.block = plan.block;
    result.phase = plan.phase;
    if (m_factory && plan.environmentSeed != 0) {
        installEnvironment(nullptr); // the previous segment's world goes first
        try {
            installEnvironment(m_factory(plan.environmentSeed));
        } catch (const std::exception& e) {
            result.error =
                QStringLiteral("control loop: the tray could not be built: %1").arg(e.what());
            return result;
        }
    }
    if (!m_env || !plan.person) {
        result.error = QStringLiteral("control loop: no environment or no partner for the y axis");
        return result;
    }
    if (plan.agentMode == AgentMode::Partner && !plan.agentAxisPartner) {
        result.error = QStringLiteral("control loop: agent mode 'expert' needs a partner for x");
        return result;
    }
    m_rng.reseed(plan.rngSeed);
    const RealTimeScope realTime(m_config.realTime);
    if (m_config.realTime) {
        {
            std::lock_guard lock(m_timingMutex);
            m_timing.realTimeScheduling = realTime.granted();
        }
        emitEvent(QStringLiteral("realtime"), realTime.describe(), -1);
    }

    const bool timed = m_config.realTime || m_config.environmentKeepsTime;
    const bool keepsTime = m_config.environmentKeepsTime; // a pause holds it and restarts
    QString holdFault;                                    // why hold(true) failed, if it did
    const bool budgeted = plan.phase == Phase::Train;
    const int cap = std::max(plan.episodeStepCap, 1);
    int planned = budgeted ? plan.stepBudget : plan.episodes * cap;
    const double periodS = m_env->periodSeconds();
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(periodS));
    const auto snapshotEvery = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(1.0 / std::max(m_config.snapshotMaxHz, 1.0)));
    auto lastSnapshot = Clock::now() - snapshotEvery;
    const int batch = std::max(m_config.transitionBatchSteps, 1);

    int segmentStep = 0;
    int index = plan.firstIndex;
    qint64 inFlight = -1; // the episode an e-stop interrupts
    QVector<TransitionRecord> pending;
    pending.reserve(batch);

    auto segmentDone = [&] {
        return budgeted ? segmentStep >= plan.stepBudget : result.episodes >= plan.episodes;
    };

    while (!segmentDone()) {
        if (m_abort.load())
            break;
        if (keepsTime && m_paused.load()) {
            // Between episodes (or before the first): hold the world until
            // the resume; the next episode's reset follows it.
            emitEvent(QStringLiteral("pause"),
                      QStringLiteral("the world keeps its own time: held still until the resume, "
                                     "then episode %1 begins with a reset")
                          .arg(index),
                      -1);
            if (!holdWhilePaused(result))
                break;
        }
        // Reset.
        sim::ResetOptions reset;
        if (m_config.tiltStart == TiltStart::Cycle && !m_config.startTiltsRad.empty()) {
            const auto& t = m_config.startTiltsRad[static_cast<std::size_t>(m_resetCount) %
                                                   m_config.startTiltsRad.size()];
            reset.tiltXRad = t.x;
            reset.tiltYRad = t.y;
        }
        ++m_resetCount;
        sim::Observation obs = m_env->reset(reset);
        if (keepsTime && m_paused.load() && !m_abort.load()) {
            // Paused during the reset (the rig's take seconds): no episode
            // began; hold, then reset again for it, with the same start tilt.
            --m_resetCount;
            emitEvent(QStringLiteral("pause"),
                      QStringLiteral("the world keeps its own time: paused during the reset, "
                                     "held still until the resume, then episode %1 begins with "
                                     "a reset again")
                          .arg(index),
                      -1);
            if (!holdWhilePaused(result))
                break;
            continue;
        }

        EpisodeRecord ep;
        ep.sessionId = m_config.sessionId;
        ep.attempt = m_config.attempt;
        ep.seq = m_nextSeq++;
        ep.block = plan.block;
        ep.phase = plan.phase;
        ep.index = index++;
        ep.status = EpisodeStatus::Running;
        ep.partner = plan.person->name();
        ep.agentMode = agentModeName(plan.agentMode);
        emit episodeStarted(ep);
        inFlight = ep.seq;
        drainWorldEvents(ep.seq); // what the reset did (the rig: clamps on the way back)

        plan.person->beginEpisode(obs);
        if (plan.agentMode == AgentMode::Partner)
            plan.agentAxisPartner->beginEpisode(obs);
        // The policy is fixed for the episode's first step and swapped in
        // between steps whenever the learner publishes a newer one.
        bool aborted = false;
        bool pausedOut = false; // ended by a pause on a world that keeps time
        bool reached = false;
        int t = 0;
        const int episodeCap = budgeted ? std::min(cap, plan.stepBudget - segmentStep) : cap;
        auto nextDeadline = Clock::now();
        bool havePreviousStart = false; // intervals are measured within an episode
        Clock::time_point previousStart{};
        while (t < episodeCap) {
            if (m_paused.load() && keepsTime && !m_abort.load()) {
                // The real ball does not wait: hold the arm, end the episode
                // as aborted, and replace it after the resume (below).
                emitEvent(QStringLiteral("pause"),
                          QStringLiteral("the world keeps its own time: held still, episode %1 "
                                         "ended as aborted after %2 steps; after the resume a "
                                         "reset and a fresh episode with the same index")
                              .arg(ep.index)
                              .arg(t),
                          ep.seq);
                std::string why;
                if (!m_env->hold(true, &why) && !m_estop.load())
                    holdFault = QString::fromStdString(why);
                pausedOut = true;
                aborted = true;
                break;
            }
            if (m_paused.load()) {
                emitEvent(QStringLiteral("pause"), {}, ep.seq);
                waitWhilePaused();
                if (!m_abort.load())
                    emitEvent(QStringLiteral("resume"), {}, ep.seq);
                nextDeadline = Clock::now(); // a new schedule after a pause
                havePreviousStart = false;
            }
            if (m_abort.load()) {
                aborted = true;
                break;
            }
            if (m_config.realTime) {
                // Sleep to just before the deadline, then spin the last bit: the
                // scheduler's wake-up latency is what p99 is made of.
                const auto now = Clock::now();
                if (nextDeadline - now > std::chrono::microseconds(600))
                    std::this_thread::sleep_until(nextDeadline - std::chrono::microseconds(500));
                while (Clock::now() < nextDeadline) {
                }
            }
            const auto stepStart = Clock::now();
            // The interval from the previous step's start.
            const double intervalS =
                havePreviousStart ? std::chrono::duration<double>(stepStart - previousStart).count()
                                  : -1.0;
            previousStart = stepStart;
            havePreviousStart = true;
            if (timed && intervalS >= 0.0)
                noteStepInterval(intervalS, periodS);

            float agentAction = 0.f;
            const std::array<float, 6> state = toFloats(obs);
            switch (plan.agentMode) {
            case AgentMode::Random:
                agent::randomAction(m_rng, &agentAction, 1);
                break;
            case AgentMode::Stochastic:
            case AgentMode::Mean: {
                const auto policy = m_policy ? m_policy->current() : nullptr;
                if (policy)
                    policy->act(state.data(), &agentAction, plan.agentMode == AgentMode::Mean,
                                m_rng);
                else
                    agent::randomAction(m_rng, &agentAction, 1);
                break;
            }
            case AgentMode::Partner:
                agentAction = static_cast<float>(plan.agentAxisPartner->command(obs, t));
                break;
            }
            const double human = std::clamp(plan.person->command(obs, t), -1.0, 1.0);
            agentAction = std::clamp(agentAction, -1.f, 1.f);

            const sim::StepResult step = m_env->step(agentAction, human);
            ++t;
            ++segmentStep;
            ++result.steps;
            drainWorldEvents(ep.seq);
            if (step.fault) {
                emitEvent(QStringLiteral("fault"), QString::fromStdString(step.faultReason),
                          ep.seq);
                result.error = QStringLiteral("the tray reported a fault: %1")
                                   .arg(QString::fromStdString(step.faultReason));
                m_abort.store(true);
                aborted = true;
                break;
            }
            reached = step.goalReached;
            const float reward = reached ? kGoalReward : kStepReward;
            ep.episodeReturn += reward;

            TransitionRecord tr;
            tr.sessionId = m_config.sessionId;
            tr.attempt = m_config.attempt;
            tr.episodeSeq = ep.seq;
            tr.t = t - 1;
            tr.state = state;
            tr.agentAction = agentAction;
            tr.humanCommand = static_cast<float>(human);
            tr.reward = reward;
            tr.nextState = toFloats(step.observation);
            tr.done = reached; // a step cap is not terminal: the learner bootstraps through it
            pending.push_back(tr);
            obs = step.observation;

            const bool last = reached || t >= episodeCap;
            const auto now = Clock::now();
            if (now - lastSnapshot >= snapshotEvery || last) {
                lastSnapshot = now;
                TraySnapshot s;
                s.ballX = obs.ballX;
                s.ballY = obs.ballY;
                s.ballVx = obs.ballVx;
                s.ballVy = obs.ballVy;
                s.tiltXRad = obs.tiltX;
                s.tiltYRad = obs.tiltY;
                s.commandX = agentAction;
                s.commandY = human;
                s.block = plan.block;
                s.phase = plan.phase;
                s.episodeIndex = ep.index;
                s.episodeStep = t;
                s.segmentStep = segmentStep;
                s.segmentSteps = planned;
                s.goalReached = reached;
                emit traySnapshot(s);
            }
            if (pending.size() >= batch)
                flush(pending, plan.feedLearner);

            if (m_config.realTime) {
                const auto end = Clock::now();
                nextDeadline += period;
                std::lock_guard lock(m_timingMutex);
                ++m_timing.periods;
                if (m_config.keepPeriodErrors) {
                    m_timing.startErrorsUs.push_back(
                        std::abs(std::chrono::duration<double, std::micro>(stepStart -
                                                                           (nextDeadline - period))
                                     .count()));
                    m_timing.stepWorkUs.push_back(
                        std::chrono::duration<double, std::micro>(end - stepStart).count());
                }
                if (end > nextDeadline) {
                    ++m_timing.overruns;
                    ++result.overruns;
                    const double lateMs =
                        std::chrono::duration<double, std::milli>(end - nextDeadline).count();
                    emitEvent(QStringLiteral("overrun"),
                              QStringLiteral("step %1 finished %2 ms after the next period began")
                                  .arg(t - 1)
                                  .arg(lateMs, 0, 'f', 2),
                              ep.seq);
                    // Skip the periods already missed rather than rushing to catch up.
                    while (nextDeadline < end)
                        nextDeadline += period;
                }
            }
            if (reached)
                break;
        }
        // An episode a pause cut off is real interaction, cut like a step cap
        // (not terminal): all of it goes to the learner, as its earlier
        // batches did. One that ends the segment (abort, e-stop, fault) keeps
        // its last batch from the learner, as before.
        flush(pending, plan.feedLearner && (!aborted || pausedOut));
        // A second drain with nothing stepped since the last: the world
        // reports what ended within the episode now, so it stays with it.
        drainWorldEvents(ep.seq);
        ep.steps = t;
        ep.reached = reached;
        ep.score = episodeScore(reached, t);
        ep.status = aborted ? EpisodeStatus::Aborted : EpisodeStatus::Completed;
        if (!aborted) {
            plan.person->endEpisode(reached);
            if (plan.agentMode == AgentMode::Partner)
                plan.agentAxisPartner->endEpisode(reached);
            ++result.episodes;
            result.goals += reached ? 1 : 0;
            result.scores.push_back(ep.score);
        }
        emit episodeFinished(ep);
        if (!aborted || pausedOut)
            inFlight = -1;
        if (pausedOut) {
            // Its steps stay spent (a training budget counts them: the learner
            // has them); a test phase plans the replacement's steps anew.
            if (!budgeted)
                planned += t;
            index = ep.index; // the replacement takes its place,
            --m_resetCount;   // with the same start tilt
            if (!holdFault.isEmpty()) {
                failOnHoldFault(result, holdFault, ep.seq);
                break;
            }
            if (!holdWhilePaused(result))
                break;
            continue;
        }
        if (aborted)
            break;
    }
    drainWorldEvents(-1); // what happened after the last step (and ended clamps)
    if (m_estop.exchange(false)) {
        emitEvent(QStringLiteral("e-stop"),
                  QStringLiteral("emergency stop: the environment was told to stop at once and "
                                 "the segment was ended"),
                  inFlight);
        if (result.error.isEmpty())
            result.error = QStringLiteral("emergency stop");
    }
    result.completed = !m_abort.load() && segmentDone();
    if (!result.completed && result.error.isEmpty())
        result.error = QStringLiteral("aborted");
    return result;
}

} // namespace cotilt::app
