#pragma once
// Pendulum swing-up with the equations and reward of Gym's Pendulum-v1
// (g = 10, m = l = 1, dt = 0.05 s, max speed 8 rad/s, max torque 2 N·m,
// 200-step episodes). A small continuous-control task for testing the learner.

#include "cotilt/agent/rng.h"

#include <cstdint>

namespace cotilt::agent {

class Pendulum {
public:
    static constexpr int kObsDim = 3; // cos θ, sin θ, θ̇
    static constexpr int kActDim = 1; // torque / max torque, in [−1, 1]
    static constexpr int kEpisodeSteps = 200;
    static constexpr double kMaxSpeed = 8.0;
    static constexpr double kMaxTorque = 2.0;
    static constexpr double kDt = 0.05;
    static constexpr double kG = 10.0;

    explicit Pendulum(std::uint64_t seed)
        : m_rng(seed) {}

    // θ ~ U(−π, π), θ̇ ~ U(−1, 1); writes the first observation.
    void reset(float* obs);
    // Applies torque = kMaxTorque·clip(action, −1, 1) for one dt; writes the next
    // observation and returns the reward −(θ² + 0.1 θ̇² + 0.001 u²) of the state
    // before the step (θ normalised to [−π, π)).
    float step(const float* action, float* obs);
    bool episodeOver() const { return m_steps >= kEpisodeSteps; } // time limit, not terminal
    int steps() const { return m_steps; }

    double theta() const { return m_theta; }
    double thetaDot() const { return m_thetaDot; }
    void setState(double theta, double thetaDot);

private:
    void observe(float* obs) const;
    Rng m_rng;
    double m_theta = 0, m_thetaDot = 0;
    int m_steps = 0;
};

} // namespace cotilt::agent
