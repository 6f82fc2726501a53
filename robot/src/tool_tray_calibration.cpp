#include "cotilt/robot/tool_tray_calibration.h"

namespace cotilt::robot {

namespace {
Mat3 toolInBase(const std::array<double, 6>& toolVector) {
    return rotationFromVector({toolVector[3], toolVector[4], toolVector[5]});
}
} // namespace

Mat3 ToolTrayCalibration::trayInBase(const std::array<double, 6>& toolVector) const {
    return multiply(toolInBase(toolVector), rotationFromVector(trayRotationInTool));
}

TrayTilt ToolTrayCalibration::tiltFromToolVector(const std::array<double, 6>& toolVector) const {
    const Mat3 level = rotationFromVector(levelTrayInBase);
    return tiltFromRotation(multiply(transpose(level), trayInBase(toolVector)));
}

void ToolTrayCalibration::captureLevel(const std::array<double, 6>& toolVector) {
    levelTrayInBase = rotationToVector(trayInBase(toolVector));
}

std::array<double, 6>
ToolTrayCalibration::baseTwistForTiltRates(double rateX, double rateY,
                                           const std::array<double, 6>& toolVector) const {
    const TrayTilt tilt = tiltFromToolVector(toolVector);
    const Vec3 omegaLevel = angularVelocityForTiltRates(rateX, rateY, tilt.xRad);
    const Vec3 omega = multiply(rotationFromVector(levelTrayInBase), omegaLevel);
    // Rotating about the tray centre c: the TCP p moves at ω × (p − c), and
    // p − c = −R_tool·origin, so v = (R_tool·origin) × ω.
    const Vec3 centreFromTcp = multiply(toolInBase(toolVector), trayOriginInToolM);
    const Vec3 v = cross(centreFromTcp, omega);
    return {v[0], v[1], v[2], omega[0], omega[1], omega[2]};
}

} // namespace cotilt::robot
