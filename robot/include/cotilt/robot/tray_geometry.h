#pragma once
// Small rotation maths for the tray: rotation vectors (UR), quaternions
// (Motive), and the tray's tilt about its own x and y axes. No Qt here.
//
// Tilt convention (matches the Box2D tray): relative to its level pose the
// tray is rotated by R = Rx(tiltX) · Ry(tiltY) · Rz(yaw); yaw about the tray
// normal does not tilt anything and is ignored. The tray normal n = R·ez then
// gives tiltX = atan2(−n_y, n_z), tiltY = asin(n_x).

#include <array>

namespace cotilt::robot {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<std::array<double, 3>, 3>; // row-major: m[row][col]

struct TrayTilt {
    double xRad = 0.0;
    double yRad = 0.0;
};

Mat3 identity3();
Mat3 multiply(const Mat3& a, const Mat3& b);
Vec3 multiply(const Mat3& m, const Vec3& v);
Mat3 transpose(const Mat3& m);
Vec3 cross(const Vec3& a, const Vec3& b);
double dot(const Vec3& a, const Vec3& b);
double norm(const Vec3& v);

Mat3 rotationX(double angleRad);
Mat3 rotationY(double angleRad);
Mat3 rotationZ(double angleRad);

// Rodrigues: axis·angle (rad) → matrix, and back (angle in [0, π]).
Mat3 rotationFromVector(const Vec3& rotationVector);
Vec3 rotationToVector(const Mat3& rotation);
// Unit quaternion (qx, qy, qz, qw) → matrix; normalises first, identity if zero.
Mat3 rotationFromQuaternion(const std::array<double, 4>& q);
std::array<double, 4> quaternionFromRotation(const Mat3& rotation);

// The tilt of a rotation expressed in the tray's level frame.
TrayTilt tiltFromRotation(const Mat3& trayRelativeToLevel);
// The rotation with exactly this tilt and no yaw: Rx(x)·Ry(y).
Mat3 rotationFromTilt(const TrayTilt& tilt);

// Angular velocity (level tray frame, rad/s) that changes tiltX at rateX and
// tiltY at rateY from the current tiltX: ω = ẋ·ex + ẏ·Rx(tiltX)·ey.
Vec3 angularVelocityForTiltRates(double rateXRadPerS, double rateYRadPerS, double tiltXRad);

} // namespace cotilt::robot
