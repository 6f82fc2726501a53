#include "cotilt/app/random_partner.h"

#include <algorithm>

namespace cotilt::app {

RandomPartner::RandomPartner(TrayAxis axis, std::uint64_t seed, int holdSteps)
    : m_axis(axis)
    , m_rng(seed)
    , m_holdSteps(std::max(holdSteps, 1)) {}

double RandomPartner::command(const sim::Observation& observation, int step) {
    (void)observation;
    if (step % m_holdSteps == 0)
        m_current = m_rng.uniform(-1.0f, 1.0f);
    return m_current;
}

} // namespace cotilt::app
