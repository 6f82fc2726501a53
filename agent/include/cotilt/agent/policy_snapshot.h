#pragma once
// An immutable copy of the actor (and of the observation normaliser) that the
// control loop uses while the learner keeps updating. All methods are const and
// safe to call from any number of threads at once; each caller brings its Rng.

#include "cotilt/agent/mlp.h"
#include "cotilt/agent/rng.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace cotilt::agent {

// Uniformly random action in [−1, 1]^actDim (the first block of a study).
void randomAction(Rng& rng, float* action, int actDim);

class PolicySnapshot {
public:
    struct Normalizer {
        bool enabled = false;
        float clip = 10.0f;
        std::vector<float> mean;   // obsDim
        std::vector<float> invStd; // obsDim
    };

    // testActor (SacConfig::testActorTau > 0): the averaged actor whose mean
    // gives the deterministic actions; none: the actor's.
    PolicySnapshot(Mlp<float> actor, Normalizer normalizer, int actDim, float logStdMin,
                   float logStdMax, bool actsRandomly, std::uint64_t updateCount,
                   std::optional<Mlp<float>> testActor = std::nullopt);

    // action: actDim values in [−1, 1]. deterministic: tanh of the test actor's
    // mean; otherwise a tanh-Gaussian sample of the actor drawn with rng. If
    // the learner had not yet seen its first reward
    // (SacConfig::randomUntilFirstReward), uniform.
    void act(const float* obs, float* action, bool deterministic, Rng& rng) const;
    void randomAction(float* action, Rng& rng) const;

    int obsDim() const { return m_actor.inputSize(); }
    int actDim() const { return m_actDim; }
    bool actsRandomly() const { return m_actsRandomly; }
    std::uint64_t updateCount() const { return m_updateCount; } // of the learner when taken
    const Mlp<float>& actor() const { return m_actor; }         // the training actions' network
    const Mlp<float>& testActor() const { return m_testActor ? *m_testActor : m_actor; }

private:
    Mlp<float> m_actor;
    std::optional<Mlp<float>> m_testActor;
    Normalizer m_norm;
    int m_actDim;
    float m_logStdMin, m_logStdMax;
    bool m_actsRandomly;
    std::uint64_t m_updateCount;
};

} // namespace cotilt::agent
