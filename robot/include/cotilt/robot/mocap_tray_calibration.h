#pragma once
// The tray frame as the motion-capture system sees it: origin and axes of the
// robot's tray when level (Motive world coordinates), which markers or rigid
// bodies are the ball and the person's hand tray, and the hand tray's level
// orientation. No Qt here.

#include "cotilt/robot/tray_geometry.h"

#include <array>
#include <cstdint>

namespace cotilt::robot {

struct MocapTrayCalibration {
    Vec3 trayOriginM{0, 0, 0}; // tray centre, level, Motive world (m)
    Vec3 trayXAxis{1, 0, 0};   // tray +x in Motive world (need not be unit)
    Vec3 trayYAxis{0, 0, -1};  // tray +y; Motive is y-up, so the default tray plane is x–z
    // The ball: a one-marker rigid body (ballRigidBodyId ≥ 0) or a labeled marker.
    std::int32_t ballRigidBodyId = 1;
    std::int32_t ballMarkerId = -1;
    std::int32_t handTrayRigidBodyId = 2;
    // The hand tray's orientation (qx qy qz qw, Motive world) when held level.
    std::array<double, 4> handTrayLevelQuat{0, 0, 0, 1};
    // A second hand tray, the expert's, who holds the agent's axis in the
    // human-human trials (< 0: the rig has none), and its level orientation.
    std::int32_t expertHandTrayRigidBodyId = -1;
    std::array<double, 4> expertHandTrayLevelQuat{0, 0, 0, 1};

    // Columns: the tray's x, y, z axes in Motive world, orthonormalised
    // (x kept, y made perpendicular, z = x × y). False if the axes are
    // degenerate (zero, parallel or not finite).
    bool trayAxes(Mat3& axes) const;

    // A world point in the tray frame, given the tray's current tilt (the
    // tray rotates about its centre).
    Vec3 pointInTray(const Vec3& worldM, const TrayTilt& trayTilt = {}) const;
    // The hand tray's tilt about the (robot) tray's x and y axes.
    TrayTilt handTilt(const std::array<double, 4>& handQuat) const;
    // The same for the expert's hand tray (its own level orientation).
    TrayTilt expertHandTilt(const std::array<double, 4>& handQuat) const;
    // A hand tray's tilt given the orientation it has when held level.
    TrayTilt tiltFromLevel(const std::array<double, 4>& handQuat,
                           const std::array<double, 4>& levelQuat) const;
};

} // namespace cotilt::robot
