#include "cotilt/agent/pendulum.h"

#include <algorithm>
#include <cmath>

namespace cotilt::agent {

namespace {
double angleNormalize(double x) {
    return std::fmod(std::fmod(x + M_PI, 2 * M_PI) + 2 * M_PI, 2 * M_PI) - M_PI;
}
} // namespace

void Pendulum::reset(float* obs) {
    m_theta = (2 * m_rng.uniform01() - 1) * M_PI;
    m_thetaDot = 2 * m_rng.uniform01() - 1;
    m_steps = 0;
    observe(obs);
}

void Pendulum::setState(double theta, double thetaDot) {
    m_theta = theta;
    m_thetaDot = thetaDot;
}

float Pendulum::step(const float* action, float* obs) {
    // Gym Pendulum-v1 (m = l = 1).
    const double u = kMaxTorque * std::clamp(double(action[0]), -1.0, 1.0);
    const double th = angleNormalize(m_theta);
    const double cost = th * th + 0.1 * m_thetaDot * m_thetaDot + 0.001 * u * u;
    double newThetaDot = m_thetaDot + (3 * kG / 2 * std::sin(m_theta) + 3.0 * u) * kDt;
    newThetaDot = std::clamp(newThetaDot, -kMaxSpeed, kMaxSpeed);
    m_theta += newThetaDot * kDt;
    m_thetaDot = newThetaDot;
    ++m_steps;
    observe(obs);
    return float(-cost);
}

void Pendulum::observe(float* obs) const {
    obs[0] = float(std::cos(m_theta));
    obs[1] = float(std::sin(m_theta));
    obs[2] = float(m_thetaDot);
}

} // namespace cotilt::agent
