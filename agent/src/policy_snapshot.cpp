#include "cotilt/agent/policy_snapshot.h"

#include "policy_act.h"

#include <stdexcept>

namespace cotilt::agent {

void randomAction(Rng& rng, float* action, int actDim) {
    for (int i = 0; i < actDim; ++i)
        action[i] = rng.uniform(-1.0f, 1.0f);
}

PolicySnapshot::PolicySnapshot(Mlp<float> actor, Normalizer normalizer, int actDim, float logStdMin,
                               float logStdMax, bool actsRandomly, std::uint64_t updateCount,
                               std::optional<Mlp<float>> testActor)
    : m_actor(std::move(actor))
    , m_testActor(std::move(testActor))
    , m_norm(std::move(normalizer))
    , m_actDim(actDim)
    , m_logStdMin(logStdMin)
    , m_logStdMax(logStdMax)
    , m_actsRandomly(actsRandomly)
    , m_updateCount(updateCount) {
    if (m_actor.outputSize() != 2 * actDim)
        throw std::invalid_argument("PolicySnapshot: actor output must be 2·actDim");
    if (m_testActor && m_testActor->paramCount() != m_actor.paramCount())
        throw std::invalid_argument(
            "PolicySnapshot: the test actor's size differs from the actor's");
    if (m_norm.enabled && (int(m_norm.mean.size()) != m_actor.inputSize() ||
                           int(m_norm.invStd.size()) != m_actor.inputSize()))
        throw std::invalid_argument("PolicySnapshot: normaliser size differs from the actor input");
}

void PolicySnapshot::act(const float* obs, float* action, bool deterministic, Rng& rng) const {
    if (m_actsRandomly) {
        randomAction(action, rng);
        return;
    }
    // One scratch buffer per thread: act() stays const, lock-free and allocation-free
    // after a thread's first call.
    thread_local std::vector<float> scratch;
    const std::size_t need = detail::policyScratchSize(m_actor);
    if (scratch.size() < need)
        scratch.resize(need);
    detail::policyAct(deterministic ? testActor() : m_actor, m_norm, m_actDim, m_logStdMin,
                      m_logStdMax, obs, action, deterministic, rng, scratch.data());
}

void PolicySnapshot::randomAction(float* action, Rng& rng) const {
    cotilt::agent::randomAction(rng, action, m_actDim);
}

} // namespace cotilt::agent
