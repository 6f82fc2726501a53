// The session plan: the protocol's blocks as stages, and each stage's segment.

#include "experiment_internal.h"

#include "cotilt/agent/sac_agent.h"
#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/learner_worker.h"
#include "cotilt/app/mocap_hand_partner.h"
#include "cotilt/app/random_partner.h"
#include "cotilt/app/recorder.h"
#include "cotilt/app/sac_spec.h"
#include "cotilt/app/study_database.h"
#include "cotilt/sim/tray_world.h"

#include <QCryptographicHash>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSaveFile>
#include <QThread>

#include <algorithm>
#include <cmath>
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif
#include <exception>

namespace cotilt::app {

using namespace detail;

void ExperimentController::buildStages(int fromBlock) {
    m_stages.clear();
    m_stage = 0;
    const Protocol& p = m_setup.protocol;
    const int n = static_cast<int>(p.blocks.size());
    for (int b = std::max(fromBlock, 0); b < n; ++b) {
        const ProtocolBlock& blk = p.blocks[static_cast<std::size_t>(b)];
        if (b == 0 && p.humanHumanBefore()) {
            // Before any learning: recorded in block 0, so that a resume
            // redoes an interrupted pre-test like the rest of block 0.
            Stage s;
            s.block = 0;
            s.phase = Phase::HumanHuman;
            s.mode = AgentMode::Partner;
            s.episodes = p.humanHumanTrials;
            m_stages.push_back(s);
        }
        if (blk.interactionSteps > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Train;
            s.mode = blk.randomAgent ? AgentMode::Random : AgentMode::Stochastic;
            s.steps = blk.interactionSteps;
            if (p.schedule == Schedule::Concurrent) {
                s.kind = Stage::ConcurrentTrain;
                s.updatesPerStep = p.updatesPerStep;
            }
            m_stages.push_back(s);
        }
        if (p.schedule == Schedule::Offline && blk.offlineUpdates > 0) {
            Stage s;
            s.kind = Stage::Burst;
            s.block = b;
            s.updates = blk.offlineUpdates;
            m_stages.push_back(s);
        }
        // Before any learning the agent has no policy: it acts at random.
        const AgentMode testMode = b == 0 ? AgentMode::Random : AgentMode::Mean;
        if (blk.testTrials > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Test;
            s.mode = testMode;
            s.episodes = blk.testTrials;
            m_stages.push_back(s);
        }
        if (blk.probeTrials > 0) {
            Stage s;
            s.block = b;
            s.phase = Phase::Probe;
            s.mode = testMode;
            s.episodes = blk.probeTrials;
            m_stages.push_back(s);
        }
        Stage ck;
        ck.kind = Stage::Checkpoint;
        ck.block = b;
        m_stages.push_back(ck);
    }
    if (p.humanHumanAfter() && n > 0) {
        // Numbered as a block after the last, so that a resume marks an
        // interrupted human–human phase like any unfinished block.
        Stage s;
        s.block = n;
        s.phase = Phase::HumanHuman;
        s.mode = AgentMode::Partner;
        s.episodes = p.humanHumanTrials;
        m_stages.push_back(s);
    }
}

SegmentPlan ExperimentController::planFor(const Stage& stage) {
    SegmentPlan plan;
    plan.block = stage.block;
    plan.phase = stage.phase;
    plan.agentMode = stage.mode;
    plan.episodes = stage.episodes;
    plan.stepBudget = stage.steps;
    plan.episodeStepCap = m_setup.protocol.episodeStepCap;
    plan.firstIndex = 0;
    plan.feedLearner = stage.phase == Phase::Train;
    const quint64 seed = m_session.seed;
    plan.rngSeed = mixSeed(seed, kTagActions,
                           static_cast<quint64>(stage.block * 8 + phaseNumber(stage.phase)));
    plan.environmentSeed =
        mixSeed(seed, kTagTray, static_cast<quint64>(stage.block * 8 + phaseNumber(stage.phase)));
    if (stage.phase == Phase::Probe) {
        // A fixed partner: the same profile, unpractised, the same noise each time.
        // parseProtocol refused a probe partner that is not one.
        QString why;
        PersonProfile probe =
            PersonProfile::parse(m_setup.protocol.probePartner, &why).value_or(PersonProfile{});
        plan.person = std::make_shared<SimulatedPerson>(probe, m_setup.layout, TrayAxis::Y,
                                                        mixSeed(seed, kTagProbe));
    } else {
        plan.person = m_person;
    }
    if (stage.mode == AgentMode::Partner)
        plan.agentAxisPartner = m_expert;
    return plan;
}

} // namespace cotilt::app
