#pragma once
// A small, fast, seedable random generator with a state that can be saved
// (xoshiro256++ seeded through splitmix64). Every random draw of the learner
// goes through one of these, so a seed fixes a run.

#include <array>
#include <cstddef>
#include <cstdint>

namespace cotilt::agent {

class Rng {
public:
    using State = std::array<std::uint64_t, 4>;

    explicit Rng(std::uint64_t seed = 0) { reseed(seed); }
    void reseed(std::uint64_t seed);

    std::uint64_t nextU64() {
        const std::uint64_t result = rotl(m_s[0] + m_s[3], 23) + m_s[0];
        const std::uint64_t t = m_s[1] << 17;
        m_s[2] ^= m_s[0];
        m_s[3] ^= m_s[1];
        m_s[1] ^= m_s[2];
        m_s[0] ^= m_s[3];
        m_s[2] ^= t;
        m_s[3] = rotl(m_s[3], 45);
        return result;
    }

    // Uniform in [0, 1).
    double uniform01() { return static_cast<double>(nextU64() >> 11) * 0x1.0p-53; }
    float uniform(float lo, float hi) {
        return lo + static_cast<float>(uniform01() * (static_cast<double>(hi) - lo));
    }
    // Uniform integer in [0, n), n > 0, without modulo bias (Lemire).
    std::uint64_t below(std::uint64_t n);
    // Standard normal (Box–Muller).
    double normal();
    // n standard normals, two per Box–Muller pair.
    void fillNormal(float* out, std::size_t n);
    void fillNormal(double* out, std::size_t n);

    State state() const { return m_s; }
    void setState(const State& s) { m_s = s; }
    bool operator==(const Rng& o) const { return m_s == o.m_s; }

private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    State m_s{};
};

} // namespace cotilt::agent
