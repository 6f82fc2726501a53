#include "cotilt/robot/teleoperation_controller.h"

#include <algorithm>
#include <cmath>

namespace cotilt::robot {

std::string TeleoperationConfig::validate() const {
    if (!std::isfinite(kp) || !std::isfinite(kd)) {
        return "tele-operation gains kp and kd must be finite";
    }
    if (!std::isfinite(maxCommand) || maxCommand <= 0.0 || maxCommand > 1.0) {
        return "tele-operation maxCommand must be in (0, 1]";
    }
    if (!std::isfinite(extraDelayS) || extraDelayS < 0.0 || extraDelayS > 5.0) {
        return "tele-operation extraDelayS must be between 0 and 5 s";
    }
    return {};
}

TeleoperationController::TeleoperationController(const TeleoperationConfig& config)
    : m_config(config.validate().empty() ? config : TeleoperationConfig{}) {}

bool TeleoperationController::addHandSample(double timeS, double handTiltRad) {
    if (!std::isfinite(timeS) || !std::isfinite(handTiltRad)) {
        return false;
    }
    if (!m_samples.empty() && timeS < m_samples.back().timeS) {
        return false; // out of order
    }
    m_samples.push_back({timeS, handTiltRad});
    // Keep the newest sample older than the delay window, and everything after it.
    const double cutoff = timeS - m_config.extraDelayS;
    while (m_samples.size() > 1 && m_samples[1].timeS <= cutoff) {
        m_samples.pop_front();
    }
    constexpr std::size_t kMaxSamples = 4096; // 5 s at 500 Hz + slack
    while (m_samples.size() > kMaxSamples) {
        m_samples.pop_front();
    }
    return true;
}

TeleoperationCommand TeleoperationController::command(double nowS, double trayTiltRad) {
    TeleoperationCommand out;
    if (!std::isfinite(nowS) || !std::isfinite(trayTiltRad)) {
        out.error = "tele-operation: non-finite time or tray tilt";
        return out;
    }
    // The hand as it was extraDelayS ago: the newest sample at or before then.
    const double wanted = nowS - m_config.extraDelayS;
    const Sample* hand = nullptr;
    for (const Sample& s : m_samples) {
        if (s.timeS <= wanted) {
            hand = &s;
        }
    }
    if (hand == nullptr) {
        out.error = m_samples.empty() ? "tele-operation: no hand tilt yet"
                                      : "tele-operation: no hand tilt old enough for the delay";
        return out;
    }
    const double error = hand->tilt - trayTiltRad;
    double derivative = 0.0;
    if (m_havePrevious && nowS > m_previousTimeS) {
        derivative = (error - m_previousError) / (nowS - m_previousTimeS);
    }
    m_havePrevious = true;
    m_previousTimeS = nowS;
    m_previousError = error;
    const double raw = m_config.kp * error + m_config.kd * derivative;
    out.command = std::clamp(raw, -m_config.maxCommand, m_config.maxCommand);
    out.valid = true;
    return out;
}

void TeleoperationController::reset() {
    m_samples.clear();
    m_havePrevious = false;
}

} // namespace cotilt::robot
