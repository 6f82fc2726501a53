#pragma once
// Running mean and variance of observations (Welford, in double), used to
// standardise the networks' inputs when SacConfig::normalizeObservations is on.

#include <cstdint>
#include <vector>

namespace cotilt::agent {

class ObservationNormalizer {
public:
    explicit ObservationNormalizer(int dim, float clip = 10.0f);

    void update(const float* obs);
    // (x − mean) / √(var + 1e-8), clipped to ±clip. With no data: x, clipped.
    void apply(const float* in, float* out) const;

    int dim() const { return static_cast<int>(m_mean.size()); }
    float clip() const { return m_clip; }
    std::uint64_t count() const { return m_count; }
    // Float mean and 1/std, kept current by update().
    const std::vector<float>& meanF() const { return m_meanF; }
    const std::vector<float>& invStdF() const { return m_invStdF; }

    const std::vector<double>& mean() const { return m_mean; }
    const std::vector<double>& sumSquares() const { return m_m2; }
    void restore(std::uint64_t count, std::vector<double> mean, std::vector<double> m2);

private:
    void refresh();
    float m_clip;
    std::uint64_t m_count = 0;
    std::vector<double> m_mean, m_m2;
    std::vector<float> m_meanF, m_invStdF;
};

} // namespace cotilt::agent
