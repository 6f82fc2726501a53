#pragma once
// The single-state action computation shared by SacAgent::act and
// PolicySnapshot::act (private to agent/).

#include "cotilt/agent/policy_snapshot.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace cotilt::agent::detail {

inline std::size_t policyScratchSize(const Mlp<float>& actor) {
    return std::size_t(actor.inputSize()) + 2 * std::size_t(actor.maxWidth()) +
           std::size_t(actor.outputSize());
}

// scratch: policyScratchSize(actor) floats.
inline void policyAct(const Mlp<float>& actor, const PolicySnapshot::Normalizer& norm, int actDim,
                      float logStdMin, float logStdMax, const float* obs, float* action,
                      bool deterministic, Rng& rng, float* scratch) {
    const int in = actor.inputSize();
    float* x = scratch;
    float* raw = scratch + in;
    float* layers = raw + actor.outputSize();
    const float* input = obs;
    if (norm.enabled) {
        for (int i = 0; i < in; ++i)
            x[i] = std::clamp((obs[i] - norm.mean[i]) * norm.invStd[i], -norm.clip, norm.clip);
        input = x;
    }
    actor.forwardSingle(input, raw, layers);
    for (int i = 0; i < actDim; ++i) {
        float u = raw[i];
        if (!deterministic) {
            const float logStd = std::clamp(raw[actDim + i], logStdMin, logStdMax);
            u += std::exp(logStd) * float(rng.normal());
        }
        action[i] = std::tanh(u);
    }
}

} // namespace cotilt::agent::detail
