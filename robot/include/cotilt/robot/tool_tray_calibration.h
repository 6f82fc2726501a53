#pragma once
// Where the tray sits on the arm: the tray frame relative to the tool flange
// (TCP) and the tray's level orientation in the robot base frame. With it the
// measured tool pose gives the tray's tilt, and tray-axis rates become a
// base-frame speedl twist. No Qt here.

#include "cotilt/robot/tray_geometry.h"

namespace cotilt::robot {

struct ToolTrayCalibration {
    // Rotation vector of the tray frame in the tool frame (tool → tray).
    Vec3 trayRotationInTool{0, 0, 0};
    // The tray centre in the tool frame (m); rotations are made about it.
    Vec3 trayOriginInToolM{0, 0, 0};
    // Rotation vector of the tray frame in the base frame when the tray is level.
    Vec3 levelTrayInBase{0, 0, 0};

    // The tray frame in the base frame for a measured tool vector (x y z rx ry rz).
    Mat3 trayInBase(const std::array<double, 6>& toolVector) const;
    // Tilt of the tray about its x and y axes, relative to level.
    TrayTilt tiltFromToolVector(const std::array<double, 6>& toolVector) const;
    // Records the current pose as level (the experimenter levelled the tray).
    void captureLevel(const std::array<double, 6>& toolVector);
    // speedl twist [vx vy vz wx wy wz] (base frame) that tilts the tray at
    // these rates about its own axes while its centre stays put.
    std::array<double, 6> baseTwistForTiltRates(double rateXRadPerS, double rateYRadPerS,
                                                const std::array<double, 6>& toolVector) const;
};

} // namespace cotilt::robot
