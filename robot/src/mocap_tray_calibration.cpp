#include "cotilt/robot/mocap_tray_calibration.h"

#include <cmath>

namespace cotilt::robot {

bool MocapTrayCalibration::trayAxes(Mat3& axes) const {
    const double nx = norm(trayXAxis);
    if (!std::isfinite(nx) || nx < 1e-9 || !std::isfinite(norm(trayYAxis))) {
        return false;
    }
    const Vec3 x{trayXAxis[0] / nx, trayXAxis[1] / nx, trayXAxis[2] / nx};
    Vec3 z = cross(x, trayYAxis);
    const double nz = norm(z);
    if (nz < 1e-9 * norm(trayYAxis) || nz < 1e-12) {
        return false;
    }
    z = {z[0] / nz, z[1] / nz, z[2] / nz};
    const Vec3 y = cross(z, x);
    axes = {{{x[0], y[0], z[0]}, {x[1], y[1], z[1]}, {x[2], y[2], z[2]}}};
    return true;
}

Vec3 MocapTrayCalibration::pointInTray(const Vec3& worldM, const TrayTilt& trayTilt) const {
    Mat3 axes = identity3();
    trayAxes(axes);
    const Vec3 d{worldM[0] - trayOriginM[0], worldM[1] - trayOriginM[1],
                 worldM[2] - trayOriginM[2]};
    const Vec3 level = multiply(transpose(axes), d);
    return multiply(transpose(rotationFromTilt(trayTilt)), level);
}

TrayTilt MocapTrayCalibration::handTilt(const std::array<double, 4>& handQuat) const {
    return tiltFromLevel(handQuat, handTrayLevelQuat);
}

TrayTilt MocapTrayCalibration::expertHandTilt(const std::array<double, 4>& handQuat) const {
    return tiltFromLevel(handQuat, expertHandTrayLevelQuat);
}

TrayTilt MocapTrayCalibration::tiltFromLevel(const std::array<double, 4>& handQuat,
                                             const std::array<double, 4>& levelQuat) const {
    Mat3 axes = identity3();
    trayAxes(axes);
    const Mat3 now = rotationFromQuaternion(handQuat);
    const Mat3 level = rotationFromQuaternion(levelQuat);
    // World-frame rotation from the level pose to now, seen in the tray's axes.
    const Mat3 worldDelta = multiply(now, transpose(level));
    return tiltFromRotation(multiply(transpose(axes), multiply(worldDelta, axes)));
}

} // namespace cotilt::robot
