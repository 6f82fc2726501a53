#include "cotilt/robot/ur_state.h"

#include "byte_reader.h"

#include <cmath>
#include <cstring>

namespace cotilt::robot {

namespace {

constexpr std::endian kUrOrder = std::endian::big;

bool readDouble(std::span<const std::uint8_t> data, std::size_t offset, double& out) {
    return detail::readAt(data, offset, kUrOrder, out);
}

bool readVector6(std::span<const std::uint8_t> data, std::size_t offset,
                 std::array<double, 6>& out) {
    for (std::size_t i = 0; i < 6; ++i) {
        if (!readDouble(data, offset + 8 * i, out[i])) {
            return false;
        }
    }
    return true;
}

std::string nonFinite(const char* field, std::size_t offset) {
    return std::string("UR state: field '") + field + "' at byte " + std::to_string(offset) +
           " is not a finite number";
}

// Modes travel as doubles; anything but a small whole number is corruption.
bool modeFromDouble(double value, int& out) {
    if (!std::isfinite(value) || value < -1000.0 || value > 1000.0 || std::floor(value) != value) {
        return false;
    }
    out = static_cast<int>(value);
    return true;
}

} // namespace

std::string robotModeName(int mode) {
    switch (mode) {
    case -1:
        return "NO_CONTROLLER";
    case 0:
        return "DISCONNECTED";
    case 1:
        return "CONFIRM_SAFETY";
    case 2:
        return "BOOTING";
    case 3:
        return "POWER_OFF";
    case 4:
        return "POWER_ON";
    case 5:
        return "IDLE";
    case 6:
        return "BACKDRIVE";
    case 7:
        return "RUNNING";
    case 8:
        return "UPDATING_FIRMWARE";
    default:
        return "code " + std::to_string(mode);
    }
}

std::string safetyModeName(int mode) {
    switch (mode) {
    case 1:
        return "NORMAL";
    case 2:
        return "REDUCED";
    case 3:
        return "PROTECTIVE_STOP";
    case 4:
        return "RECOVERY";
    case 5:
        return "SAFEGUARD_STOP";
    case 6:
        return "SYSTEM_EMERGENCY_STOP";
    case 7:
        return "ROBOT_EMERGENCY_STOP";
    case 8:
        return "VIOLATION";
    case 9:
        return "FAULT";
    case 10:
        return "VALIDATE_JOINT_ID";
    case 11:
        return "UNDEFINED_SAFETY_MODE";
    case 12:
        return "AUTOMATIC_MODE_SAFEGUARD_STOP";
    case 13:
        return "SYSTEM_THREE_POSITION_ENABLING_STOP";
    default:
        return "code " + std::to_string(mode);
    }
}

bool isPlausibleUrMessageLength(std::int64_t lengthField) {
    return lengthField >= static_cast<std::int64_t>(urMinMessageBytes) &&
           lengthField <= static_cast<std::int64_t>(urMaxMessageBytes) &&
           (lengthField - 4) % 8 == 0;
}

std::string checkUrMessageLength(std::int64_t lengthField) {
    if (lengthField < static_cast<std::int64_t>(urMinMessageBytes)) {
        return "UR state: length field " + std::to_string(lengthField) +
               " is shorter than the shortest known message (" + std::to_string(urMinMessageBytes) +
               " bytes, software 3.0)";
    }
    if (lengthField > static_cast<std::int64_t>(urMaxMessageBytes)) {
        return "UR state: length field " + std::to_string(lengthField) + " exceeds " +
               std::to_string(urMaxMessageBytes) + " bytes; not a realtime-interface message";
    }
    if ((lengthField - 4) % 8 != 0) {
        return "UR state: length field " + std::to_string(lengthField) +
               " is not 4 + a whole number of doubles";
    }
    return {};
}

UrStateParse parseUrState(std::span<const std::uint8_t> data) {
    UrStateParse result;
    std::int32_t length = 0;
    if (!detail::readAt(data, ur_offset::messageSize, kUrOrder, length)) {
        result.error = "UR state: " + std::to_string(data.size()) +
                       " bytes received, too short for the length field";
        return result;
    }
    if (std::string why = checkUrMessageLength(length); !why.empty()) {
        result.error = std::move(why);
        return result;
    }
    if (static_cast<std::size_t>(length) != data.size()) {
        result.error = "UR state: length field says " + std::to_string(length) + " bytes but " +
                       std::to_string(data.size()) + " were given";
        return result;
    }

    UrState s;
    s.messageBytes = data.size();
    // Every offset below lies inside the minimum length, so these reads fit.
    readDouble(data, ur_offset::time, s.timeSeconds);
    readVector6(data, ur_offset::qActual, s.qActual);
    readVector6(data, ur_offset::qdActual, s.qdActual);
    readVector6(data, ur_offset::toolVectorActual, s.toolVectorActual);
    readVector6(data, ur_offset::tcpSpeedActual, s.tcpSpeedActual);
    double robotMode = 0.0;
    double safetyMode = 0.0;
    readDouble(data, ur_offset::robotMode, robotMode);
    readDouble(data, ur_offset::safetyMode, safetyMode);
    readDouble(data, ur_offset::speedScaling, s.speedScaling);
    double programState = 0.0;
    if (readDouble(data, ur_offset::programState, programState)) {
        s.programState = programState;
    }

    if (!std::isfinite(s.timeSeconds)) {
        result.error = nonFinite("time", ur_offset::time);
        return result;
    }
    struct Named {
        const char* name;
        std::size_t offset;
        const std::array<double, 6>& values;
    };
    for (const Named& v :
         {Named{"q_actual", ur_offset::qActual, s.qActual},
          Named{"qd_actual", ur_offset::qdActual, s.qdActual},
          Named{"tool_vector_actual", ur_offset::toolVectorActual, s.toolVectorActual},
          Named{"tcp_speed_actual", ur_offset::tcpSpeedActual, s.tcpSpeedActual}}) {
        for (std::size_t i = 0; i < 6; ++i) {
            if (!std::isfinite(v.values[i])) {
                result.error = nonFinite(v.name, v.offset + 8 * i);
                return result;
            }
        }
    }
    if (!modeFromDouble(robotMode, s.robotMode)) {
        result.error = "UR state: robot mode at byte 756 is " + std::to_string(robotMode) +
                       ", not a mode code";
        return result;
    }
    if (!modeFromDouble(safetyMode, s.safetyMode)) {
        result.error = "UR state: safety mode at byte 812 is " + std::to_string(safetyMode) +
                       ", not a mode code";
        return result;
    }
    if (!std::isfinite(s.speedScaling)) {
        result.error = nonFinite("speed_scaling", ur_offset::speedScaling);
        return result;
    }
    if (s.programState && !std::isfinite(*s.programState)) {
        result.error = nonFinite("program_state", ur_offset::programState);
        return result;
    }
    result.state = s;
    return result;
}

std::vector<std::uint8_t> encodeUrState(const UrState& state, std::size_t lengthBytes) {
    std::vector<std::uint8_t> out(lengthBytes, 0);
    auto put = [&](std::size_t offset, auto value) {
        if (offset + sizeof(value) > out.size()) {
            return;
        }
        if constexpr (std::endian::native != kUrOrder) {
            value = detail::byteSwapped(value);
        }
        std::memcpy(out.data() + offset, &value, sizeof(value));
    };
    auto put6 = [&](std::size_t offset, const std::array<double, 6>& values) {
        for (std::size_t i = 0; i < 6; ++i) {
            put(offset + 8 * i, values[i]);
        }
    };
    put(ur_offset::messageSize, static_cast<std::int32_t>(lengthBytes));
    put(ur_offset::time, state.timeSeconds);
    put6(ur_offset::qActual, state.qActual);
    put6(ur_offset::qdActual, state.qdActual);
    put6(ur_offset::toolVectorActual, state.toolVectorActual);
    put6(ur_offset::tcpSpeedActual, state.tcpSpeedActual);
    put(ur_offset::robotMode, static_cast<double>(state.robotMode));
    put(ur_offset::safetyMode, static_cast<double>(state.safetyMode));
    put(ur_offset::speedScaling, state.speedScaling);
    if (state.programState) {
        put(ur_offset::programState, *state.programState);
    }
    return out;
}

} // namespace cotilt::robot
