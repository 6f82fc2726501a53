#include "cotilt/robot/safety_supervisor.h"

#include "cotilt/robot/ur_state.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cotilt::robot {

namespace {

enum ConditionBit : std::uint32_t {
    kEstop = 1u << 0,
    kRobotStale = 1u << 1,
    kRobotNotRunning = 1u << 2,
    kRobotFault = 1u << 3,
    kTiltImplausible = 1u << 11,
    kAgentStale = 1u << 4,
    kPersonStale = 1u << 5,
    kMocapStale = 1u << 6,
    kMocapDropout = 1u << 7,
    kMocapDropoutStop = 1u << 8,
};

std::string seconds(double s) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f s", s);
    return buf;
}

std::string radians(double r) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4f rad", r);
    return buf;
}

} // namespace

std::string SafetyConfig::validate() const {
    auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (!positive(tiltLimitRad)) {
        return "tiltLimitRad must be a positive number of radians";
    }
    if (!std::isfinite(tiltMarginRad) || tiltMarginRad < 0.0 || tiltMarginRad >= tiltLimitRad) {
        return "tiltMarginRad must be at least 0 and smaller than tiltLimitRad";
    }
    if (!std::isfinite(implausibleTiltRad) || implausibleTiltRad <= tiltLimitRad) {
        return "implausibleTiltRad must be larger than tiltLimitRad";
    }
    if (!positive(maxRateRadPerS)) {
        return "maxRateRadPerS must be positive";
    }
    if (!positive(maxAccelRadPerS2)) {
        return "maxAccelRadPerS2 must be positive";
    }
    if (!std::isfinite(lowPassTimeConstantS) || lowPassTimeConstantS < 0.0) {
        return "lowPassTimeConstantS must be 0 (off) or positive";
    }
    if (!positive(commandHoldS)) {
        return "commandHoldS (the speedl t) must be positive";
    }
    if (!positive(agentTimeoutS) || !positive(personTimeoutS) || !positive(mocapTimeoutS) ||
        !positive(robotStateTimeoutS)) {
        return "every input timeout must be positive";
    }
    if (!std::isfinite(mocapDropoutGraceS) || mocapDropoutGraceS < 0.0) {
        return "mocapDropoutGraceS must be 0 or positive";
    }
    return {};
}

bool safetyEventEndsEpisode(SafetyEventType type) {
    switch (type) {
    case SafetyEventType::AgentStale:
    case SafetyEventType::PersonStale:
    case SafetyEventType::MocapStale:
    case SafetyEventType::MocapDropoutStop:
    case SafetyEventType::RobotStateStale:
    case SafetyEventType::RobotNotRunning:
    case SafetyEventType::RobotSafetyStop:
    case SafetyEventType::EmergencyStop:
    case SafetyEventType::TiltImplausible:
    case SafetyEventType::ConnectionLost:
        return true;
    default:
        return false;
    }
}

std::string safetyEventName(SafetyEventType type) {
    switch (type) {
    case SafetyEventType::NonFiniteCommand:
        return "non_finite_command";
    case SafetyEventType::CommandClipped:
        return "command_clipped";
    case SafetyEventType::TiltLimit:
        return "tilt_limit";
    case SafetyEventType::AgentStale:
        return "agent_stale";
    case SafetyEventType::PersonStale:
        return "person_stale";
    case SafetyEventType::MocapStale:
        return "mocap_stale";
    case SafetyEventType::MocapDropout:
        return "mocap_dropout";
    case SafetyEventType::MocapDropoutStop:
        return "mocap_dropout_stop";
    case SafetyEventType::RobotStateStale:
        return "robot_state_stale";
    case SafetyEventType::RobotNotRunning:
        return "robot_not_running";
    case SafetyEventType::RobotSafetyStop:
        return "robot_safety_stop";
    case SafetyEventType::EmergencyStop:
        return "emergency_stop";
    case SafetyEventType::EmergencyStopReleased:
        return "emergency_stop_released";
    case SafetyEventType::RobotFaultAcknowledged:
        return "robot_fault_acknowledged";
    case SafetyEventType::MotionResumed:
        return "motion_resumed";
    case SafetyEventType::BadInput:
        return "bad_input";
    case SafetyEventType::TiltImplausible:
        return "tilt_implausible";
    case SafetyEventType::ConnectionLost:
        return "connection_lost";
    case SafetyEventType::TiltLimitCleared:
        return "tilt_limit_cleared";
    case SafetyEventType::MocapTrackingRestored:
        return "mocap_tracking_restored";
    }
    return "unknown";
}

std::string safetyAxisName(SafetyAxis axis) {
    switch (axis) {
    case SafetyAxis::X:
        return "x";
    case SafetyAxis::Y:
        return "y";
    case SafetyAxis::None:
        break;
    }
    return {};
}

std::string commandSourceName(CommandSource source) {
    switch (source) {
    case CommandSource::Agent:
        return "agent";
    case CommandSource::Person:
        return "person";
    case CommandSource::None:
        break;
    }
    return {};
}

SafetySupervisor::SafetySupervisor(const SafetyConfig& config)
    : m_config(config) {
    if (std::string why = m_config.validate(); !why.empty()) {
        // A bad configuration must not make the arm move: fall back to the
        // defaults and say so in the first event.
        m_config = SafetyConfig{};
        record(SafetyEventType::BadInput, 0.0,
               "safety configuration rejected (" + why + "); using the defaults");
    }
}

void SafetySupervisor::record(SafetyEventType type, double timeS, std::string detail,
                              SafetyAxis axis, CommandSource source) {
    // Bounded: a caller that never drains keeps the newest events.
    constexpr std::size_t kMaxEvents = 10000;
    if (m_events.size() >= kMaxEvents) {
        m_events.erase(m_events.begin());
    }
    m_events.push_back({type, timeS, std::move(detail), axis, source});
}

std::vector<SafetyEvent> SafetySupervisor::takeEvents() {
    std::vector<SafetyEvent> out;
    out.swap(m_events);
    return out;
}

void SafetySupervisor::acceptCommand(Command& cmd, double command, double timeS,
                                     CommandSource source) {
    const std::string name = commandSourceName(source);
    if (!std::isfinite(timeS)) {
        record(SafetyEventType::BadInput, m_lastTickS,
               name + " command with a non-finite timestamp ignored", SafetyAxis::None, source);
        return;
    }
    const bool nonFinite = !std::isfinite(command);
    if (nonFinite && !cmd.nonFinite) {
        record(SafetyEventType::NonFiniteCommand, timeS,
               name + " command is " + (std::isnan(command) ? "NaN" : "infinite") +
                   "; treated as zero",
               SafetyAxis::None, source);
    }
    const double finite = nonFinite ? 0.0 : command;
    const bool clipped = std::abs(finite) > 1.0;
    if (clipped && !cmd.clipped) {
        record(SafetyEventType::CommandClipped, timeS,
               name + " command " + std::to_string(finite) +
                   " is outside [-1, 1]; clipped to the maximum rate",
               SafetyAxis::None, source);
    }
    cmd.value = std::clamp(finite, -1.0, 1.0);
    cmd.timeS = timeS;
    cmd.received = true;
    cmd.nonFinite = nonFinite;
    cmd.clipped = clipped;
}

void SafetySupervisor::setAgentCommand(double command, double timeS) {
    acceptCommand(m_agent, command, timeS, CommandSource::Agent);
}

void SafetySupervisor::setPersonCommand(double command, double timeS) {
    acceptCommand(m_person, command, timeS, CommandSource::Person);
}

void SafetySupervisor::setRobotState(double timeS, int robotMode, int safetyMode,
                                     const TrayTilt& measured) {
    if (!std::isfinite(timeS) || !std::isfinite(measured.xRad) || !std::isfinite(measured.yRad)) {
        record(SafetyEventType::BadInput, m_lastTickS,
               "robot state with a non-finite time or tilt ignored");
        return;
    }
    if (m_haveRobotState && timeS < m_robotTimeS) {
        return; // out of order: keep the newer sample
    }
    m_haveRobotState = true;
    m_robotTimeS = timeS;
    m_robotMode = robotMode;
    m_safetyMode = safetyMode;
    m_x.tilt = measured.xRad;
    m_y.tilt = measured.yRad;
    m_measuredTilt = measured;
    m_tiltImplausible = std::abs(measured.xRad) > m_config.implausibleTiltRad ||
                        std::abs(measured.yRad) > m_config.implausibleTiltRad;
    m_anchorTimeS = timeS;
}

void SafetySupervisor::setMocapFrame(double timeS, bool ballTracked, bool handTracked) {
    if (!std::isfinite(timeS)) {
        record(SafetyEventType::BadInput, m_lastTickS,
               "mocap frame with a non-finite time ignored");
        return;
    }
    m_haveMocap = true;
    m_mocapTimeS = std::max(m_mocapTimeS, timeS);
    const bool dropout = !ballTracked || !handTracked;
    if (dropout && !m_inDropout) {
        m_dropoutSinceS = timeS;
    }
    m_inDropout = dropout;
}

void SafetySupervisor::emergencyStop(double timeS, const std::string& reason) {
    if (!m_estopLatched) {
        record(SafetyEventType::EmergencyStop, timeS, reason.empty() ? "emergency stop" : reason);
    }
    m_estopLatched = true;
    m_active |= kEstop;
    m_estopReason = reason.empty() ? "emergency stop" : reason;
}

void SafetySupervisor::releaseEmergencyStop(double timeS) {
    if (m_estopLatched) {
        record(SafetyEventType::EmergencyStopReleased, timeS, "emergency stop released");
    }
    m_estopLatched = false;
    m_active &= ~kEstop;
}

bool SafetySupervisor::acknowledgeRobotFault(double timeS, std::string* why) {
    if (m_haveRobotState && m_safetyMode != static_cast<int>(UrSafetyMode::Normal)) {
        if (why) {
            *why = "the robot still reports safety mode " + safetyModeName(m_safetyMode) +
                   "; clear it on the teach pendant first";
        }
        return false;
    }
    if (m_robotFaultLatched) {
        record(SafetyEventType::RobotFaultAcknowledged, timeS,
               "robot safety stop acknowledged (" + m_robotFaultDetail + ")");
    }
    m_robotFaultLatched = false;
    m_active &= ~kRobotFault;
    return true;
}

void SafetySupervisor::setHold(bool held, double timeS) {
    if (held == m_held) {
        return;
    }
    m_held = held;
    if (held || !std::isfinite(timeS)) {
        return;
    }
    // Released: nothing was expected while held, so the commands start again
    // from zero now, and their timeouts count from here.
    for (Command* c : {&m_agent, &m_person}) {
        c->value = 0.0;
        c->timeS = timeS;
        c->received = true;
        c->nonFinite = false;
        c->clipped = false;
    }
    // Mocap trouble that outlived the hold is reported again, and a dropout
    // gets its grace period from now, as if it had begun at the release.
    if (m_inDropout) {
        m_dropoutSinceS = timeS;
    }
    m_active &= ~(kMocapStale | kMocapDropout | kMocapDropoutStop);
}

double SafetySupervisor::stepAxis(Axis& axis, double target, bool hardStop, double dt,
                                  double heldDt, double nowS, SafetyAxis which) {
    const double accel = m_config.maxAccelRadPerS2;
    const double hold = m_config.commandHoldS;
    const double limit = m_config.tiltLimitRad - m_config.tiltMarginRad;

    // The arm carried out the previous command for heldDt (then its dead-man
    // timer stopped it if the tick came late).
    axis.tilt += axis.rate * heldDt;
    double previous = dt > hold ? 0.0 : axis.rate;
    const double step = accel * std::min(dt, hold);

    if (hardStop) {
        axis.filtered = 0.0;
        target = 0.0;
    } else if (m_config.lowPassTimeConstantS > 0.0) {
        axis.filtered +=
            (target - axis.filtered) * (1.0 - std::exp(-dt / m_config.lowPassTimeConstantS));
        target = axis.filtered;
    } else {
        axis.filtered = target;
    }

    double rate = std::clamp(target, previous - step, previous + step);

    // Toward a limit, go no faster than lets the tray brake at `accel` before
    // it, allowing for a full hold before the next tick:
    // θ + v·hold + v²/(2a) ≤ L.
    auto brakingRate = [&](double room) {
        if (room <= 0.0) {
            return 0.0;
        }
        return accel * (-hold + std::sqrt(hold * hold + 2.0 * room / accel));
    };
    const double maxUp = brakingRate(limit - axis.tilt);
    const double maxDown = -brakingRate(limit + axis.tilt);
    const double wanted = rate;
    rate = std::clamp(rate, maxDown, std::max(maxDown, maxUp));
    // The acceleration clamp wins over the tilt cap only when a measurement
    // put the tray beyond what the cap allows: brake as hard as allowed.
    rate = std::clamp(rate, previous - step, previous + step);
    rate = std::clamp(rate, -m_config.maxRateRadPerS, m_config.maxRateRadPerS);

    const bool limiting = std::abs(rate - wanted) > 1e-12 && std::abs(wanted) > std::abs(rate);
    if (limiting && !axis.limiting) {
        axis.limitingSinceS = nowS;
        record(SafetyEventType::TiltLimit, nowS,
               "tilt about " + safetyAxisName(which) + " at " + radians(axis.tilt) +
                   ": rate toward the limit ±" + radians(m_config.tiltLimitRad) + " (margin " +
                   radians(m_config.tiltMarginRad) + ") reduced",
               which);
    } else if (!limiting && axis.limiting) {
        record(SafetyEventType::TiltLimitCleared, nowS,
               "tilt about " + safetyAxisName(which) + " at " + radians(axis.tilt) +
                   ": rate no longer reduced after " + seconds(nowS - axis.limitingSinceS),
               which);
    }
    axis.limiting = limiting;
    axis.rate = rate;
    return rate;
}

bool SafetySupervisor::advanceClock(double& nowS, double& dt) {
    bool badClock = !std::isfinite(nowS);
    dt = 0.0;
    if (!badClock) {
        if (!m_started) {
            m_started = true;
            m_lastTickS = nowS;
            m_anchorTimeS = std::min(m_anchorTimeS, nowS);
        }
        dt = nowS - m_lastTickS;
        if (dt < 0.0) {
            badClock = true;
        }
    }
    if (badClock) {
        record(SafetyEventType::BadInput, m_lastTickS,
               "motion tick with a clock that went backwards or is not finite");
        dt = 0.0;
        nowS = m_lastTickS;
    }
    return !badClock;
}

void SafetySupervisor::checkHardStopRules(double nowS, ActiveRules& a) {
    a.robotStale = !m_haveRobotState || nowS - m_robotTimeS > m_config.robotStateTimeoutS;
    a.notRunning = m_haveRobotState && m_robotMode != static_cast<int>(UrRobotMode::Running);
    if (m_haveRobotState && m_safetyMode != static_cast<int>(UrSafetyMode::Normal) &&
        !m_robotFaultLatched) {
        m_robotFaultLatched = true;
        m_robotFaultDetail = "safety mode " + safetyModeName(m_safetyMode);
    }
    condition(kEstop, m_estopLatched, SafetyEventType::EmergencyStop, nowS,
              [&] { return std::string(m_estopReason); });
    condition(kRobotStale, a.robotStale, SafetyEventType::RobotStateStale, nowS, [&] {
        return std::string(m_haveRobotState
                               ? "no robot state for " + seconds(nowS - m_robotTimeS) +
                                     " (timeout " + seconds(m_config.robotStateTimeoutS) + ")"
                               : "no robot state received yet");
    });
    condition(kRobotNotRunning, a.notRunning, SafetyEventType::RobotNotRunning, nowS, [&] {
        return std::string("robot mode is " + robotModeName(m_robotMode) + ", not RUNNING");
    });
    condition(kRobotFault, m_robotFaultLatched, SafetyEventType::RobotSafetyStop, nowS, [&] {
        return std::string(m_robotFaultDetail +
                           "; motion stays stopped until the fault is acknowledged");
    });

    condition(kTiltImplausible, m_tiltImplausible, SafetyEventType::TiltImplausible, nowS, [&] {
        return "measured tilt (" + radians(m_measuredTilt.xRad) + ", " +
               radians(m_measuredTilt.yRad) + ") is beyond " +
               radians(m_config.implausibleTiltRad) +
               ": the tray calibration or the tool pose is wrong; not moving";
    });
}

void SafetySupervisor::checkInputRules(double nowS, ActiveRules& a) {
    // While held no command is expected: the hold itself keeps the arm still.
    a.agentStale = !m_held && (!m_agent.received || nowS - m_agent.timeS > m_config.agentTimeoutS);
    a.personStale = !m_held && m_config.requirePerson &&
                    (!m_person.received || nowS - m_person.timeS > m_config.personTimeoutS);
    a.mocapStale =
        m_config.requireMocap && (!m_haveMocap || nowS - m_mocapTimeS > m_config.mocapTimeoutS);
    const bool dropout = m_config.requireMocap && m_inDropout;
    a.dropoutStop = dropout && nowS - m_dropoutSinceS > m_config.mocapDropoutGraceS;
    condition(kAgentStale, a.agentStale, SafetyEventType::AgentStale, nowS, [&] {
        return std::string(m_agent.received
                               ? "last agent action " + seconds(nowS - m_agent.timeS) +
                                     " old (timeout " + seconds(m_config.agentTimeoutS) + ")"
                               : "no agent action yet");
    });
    condition(kPersonStale, a.personStale, SafetyEventType::PersonStale, nowS, [&] {
        return std::string(m_person.received
                               ? "last person command " + seconds(nowS - m_person.timeS) +
                                     " old (timeout " + seconds(m_config.personTimeoutS) + ")"
                               : "no person command yet");
    });
    condition(kMocapStale, a.mocapStale, SafetyEventType::MocapStale, nowS, [&] {
        return std::string(m_haveMocap ? "no mocap frame for " + seconds(nowS - m_mocapTimeS) +
                                             " (timeout " + seconds(m_config.mocapTimeoutS) + ")"
                                       : "no mocap frame yet");
    });
    if (!dropout && (m_active & kMocapDropout) != 0) {
        const bool bridged = (m_active & kMocapDropoutStop) == 0;
        record(SafetyEventType::MocapTrackingRestored, nowS,
               "tracked again after " + seconds(nowS - m_dropoutSinceS) +
                   (bridged ? ", bridged by the grace period" : ", after the halt"));
    }
    condition(kMocapDropout, dropout, SafetyEventType::MocapDropout, nowS, [&] {
        return std::string(
            "ball or hand tray not tracked; holding the last good values for up to " +
            seconds(m_config.mocapDropoutGraceS));
    });
    condition(kMocapDropoutStop, a.dropoutStop, SafetyEventType::MocapDropoutStop, nowS, [&] {
        return std::string("tracking lost for longer than the grace period " +
                           seconds(m_config.mocapDropoutGraceS) + "; halted, episode flagged");
    });
}

std::string SafetySupervisor::haltReason(const ActiveRules& a) const {
    if (m_estopLatched) {
        return "emergency stop: " + m_estopReason;
    } else if (a.badClock) {
        return "motion clock not usable";
    } else if (m_robotFaultLatched) {
        return "robot " + m_robotFaultDetail;
    } else if (a.robotStale) {
        return "robot state stale";
    } else if (m_tiltImplausible) {
        return "measured tilt implausible (check the calibration)";
    } else if (a.notRunning) {
        return "robot mode " + robotModeName(m_robotMode);
    } else if (a.agentStale) {
        return "agent action stale";
    } else if (a.personStale) {
        return "person command stale";
    } else if (a.mocapStale) {
        return "mocap stale";
    } else if (a.dropoutStop) {
        return "mocap dropout";
    } else if (m_held) {
        return "held (the session is paused)";
    }
    return {};
}

SafetyOutput SafetySupervisor::update(double nowS) {
    ActiveRules a;
    double dt = 0.0;
    a.badClock = !advanceClock(nowS, dt);
    const double since = std::max(m_lastTickS, m_anchorTimeS);
    const double heldDt = std::clamp(nowS - since, 0.0, m_config.commandHoldS);

    checkHardStopRules(nowS, a); // stopl
    checkInputRules(nowS, a);    // ramp to zero

    SafetyOutput out;
    out.hardStop = m_estopLatched || a.robotStale || a.notRunning || m_robotFaultLatched ||
                   a.badClock || m_tiltImplausible;
    const bool softHalt = a.agentStale || a.personStale || a.mocapStale || a.dropoutStop;
    out.halted = out.hardStop || softHalt || m_held;
    out.haltReason = haltReason(a);

    const double targetX = out.halted ? 0.0 : m_agent.value * m_config.maxRateRadPerS;
    const double targetY =
        out.halted || !m_config.requirePerson ? 0.0 : m_person.value * m_config.maxRateRadPerS;
    out.rateXRadPerS = stepAxis(m_x, targetX, out.hardStop, dt, heldDt, nowS, SafetyAxis::X);
    out.rateYRadPerS = stepAxis(m_y, targetY, out.hardStop, dt, heldDt, nowS, SafetyAxis::Y);
    out.predictedTilt = {m_x.tilt, m_y.tilt};

    if (m_wasHalted && !out.halted) {
        record(SafetyEventType::MotionResumed, nowS, "all inputs fresh and the robot ready");
    }
    m_wasHalted = out.halted;
    m_lastTickS = nowS;
    m_anchorTimeS = nowS;
    return out;
}

} // namespace cotilt::robot
