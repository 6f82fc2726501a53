// The session plan (SessionPlan) for this session, and each stage's segment.

#include "experiment_internal.h"

#include "cotilt/app/simulated_person.h"

namespace cotilt::app {

void ExperimentController::buildStages(int fromBlock) {
    m_plan = SessionPlan(m_setup.protocol, m_session.seed, fromBlock, !m_init.fromScratch());
    m_stage = 0;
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
    const SessionSeeds& seeds = m_plan.seeds();
    plan.rngSeed = seeds.actions(stage.block, stage.phase);
    plan.environmentSeed = seeds.tray(stage.block, stage.phase);
    if (stage.phase == Phase::Probe) {
        // A fixed partner: the same profile, unpractised, the same noise each time.
        // parseProtocol refused a probe partner that is not one.
        QString why;
        PersonProfile probe =
            PersonProfile::parse(m_setup.protocol.probePartner, &why).value_or(PersonProfile{});
        plan.person = std::make_shared<SimulatedPerson>(probe, m_setup.layout, TrayAxis::Y,
                                                        seeds.probePartner());
    } else {
        plan.person = m_person;
    }
    if (stage.mode == AgentMode::Partner)
        plan.agentAxisPartner = m_expert;
    return plan;
}

} // namespace cotilt::app
