#include "cotilt/agent/observation_normalizer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cotilt::agent {

ObservationNormalizer::ObservationNormalizer(int dim, float clip)
    : m_clip(clip)
    , m_mean(dim, 0.0)
    , m_m2(dim, 0.0)
    , m_meanF(dim, 0.0f)
    , m_invStdF(dim, 1.0f) {}

void ObservationNormalizer::update(const float* obs) {
    ++m_count;
    for (std::size_t i = 0; i < m_mean.size(); ++i) {
        const double x = obs[i];
        const double delta = x - m_mean[i];
        m_mean[i] += delta / double(m_count);
        m_m2[i] += delta * (x - m_mean[i]);
    }
    refresh();
}

void ObservationNormalizer::refresh() {
    for (std::size_t i = 0; i < m_mean.size(); ++i) {
        const double var = m_count > 0 ? m_m2[i] / double(m_count) : 1.0;
        m_meanF[i] = float(m_mean[i]);
        m_invStdF[i] = m_count > 0 ? float(1.0 / std::sqrt(var + 1e-8)) : 1.0f;
    }
}

void ObservationNormalizer::apply(const float* in, float* out) const {
    for (std::size_t i = 0; i < m_mean.size(); ++i)
        out[i] = std::clamp((in[i] - m_meanF[i]) * m_invStdF[i], -m_clip, m_clip);
}

void ObservationNormalizer::restore(std::uint64_t count, std::vector<double> mean,
                                    std::vector<double> m2) {
    if (mean.size() != m_mean.size() || m2.size() != m_mean.size())
        throw std::invalid_argument("observation normaliser: dimension mismatch");
    m_count = count;
    m_mean = std::move(mean);
    m_m2 = std::move(m2);
    refresh();
}

} // namespace cotilt::agent
