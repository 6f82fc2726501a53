#include "cotilt/robot/tray_geometry.h"

#include <algorithm>
#include <cmath>

namespace cotilt::robot {

Mat3 identity3() {
    return {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
}

Mat3 multiply(const Mat3& a, const Mat3& b) {
    Mat3 r{};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    return r;
}

Vec3 multiply(const Mat3& m, const Vec3& v) {
    return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
}

Mat3 transpose(const Mat3& m) {
    Mat3 r{};
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            r[i][j] = m[j][i];
        }
    }
    return r;
}

Vec3 cross(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

double dot(const Vec3& a, const Vec3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

double norm(const Vec3& v) {
    return std::sqrt(dot(v, v));
}

Mat3 rotationX(double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
}

Mat3 rotationY(double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
}

Mat3 rotationZ(double a) {
    const double c = std::cos(a), s = std::sin(a);
    return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

Mat3 rotationFromVector(const Vec3& rv) {
    const double angle = norm(rv);
    if (angle < 1e-12) {
        // First order: I + [rv]x keeps tiny rotations exact to ~1e-24.
        return {{{1, -rv[2], rv[1]}, {rv[2], 1, -rv[0]}, {-rv[1], rv[0], 1}}};
    }
    const double x = rv[0] / angle, y = rv[1] / angle, z = rv[2] / angle;
    const double c = std::cos(angle), s = std::sin(angle), t = 1.0 - c;
    return {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
             {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
             {t * x * z - s * y, t * y * z + s * x, t * z * z + c}}};
}

std::array<double, 4> quaternionFromRotation(const Mat3& m) {
    // Shepperd's method: divide by the largest of the four candidates.
    const double trace = m[0][0] + m[1][1] + m[2][2];
    double qx, qy, qz, qw;
    if (trace > 0) {
        const double s = 2.0 * std::sqrt(1.0 + trace);
        qw = 0.25 * s;
        qx = (m[2][1] - m[1][2]) / s;
        qy = (m[0][2] - m[2][0]) / s;
        qz = (m[1][0] - m[0][1]) / s;
    } else if (m[0][0] > m[1][1] && m[0][0] > m[2][2]) {
        const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[0][0] - m[1][1] - m[2][2]));
        qw = (m[2][1] - m[1][2]) / s;
        qx = 0.25 * s;
        qy = (m[0][1] + m[1][0]) / s;
        qz = (m[0][2] + m[2][0]) / s;
    } else if (m[1][1] > m[2][2]) {
        const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[1][1] - m[0][0] - m[2][2]));
        qw = (m[0][2] - m[2][0]) / s;
        qx = (m[0][1] + m[1][0]) / s;
        qy = 0.25 * s;
        qz = (m[1][2] + m[2][1]) / s;
    } else {
        const double s = 2.0 * std::sqrt(std::max(0.0, 1.0 + m[2][2] - m[0][0] - m[1][1]));
        qw = (m[1][0] - m[0][1]) / s;
        qx = (m[0][2] + m[2][0]) / s;
        qy = (m[1][2] + m[2][1]) / s;
        qz = 0.25 * s;
    }
    if (qw < 0) {
        qx = -qx, qy = -qy, qz = -qz, qw = -qw;
    }
    return {qx, qy, qz, qw};
}

Vec3 rotationToVector(const Mat3& m) {
    const auto q = quaternionFromRotation(m);
    const double sinHalf = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    if (sinHalf < 1e-12) {
        return {q[0] * 2.0, q[1] * 2.0, q[2] * 2.0};
    }
    const double angle = 2.0 * std::atan2(sinHalf, q[3]);
    return {q[0] / sinHalf * angle, q[1] / sinHalf * angle, q[2] / sinHalf * angle};
}

Mat3 rotationFromQuaternion(const std::array<double, 4>& q) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 1e-12) || !std::isfinite(n)) {
        return identity3();
    }
    const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
    return {{{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
             {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
             {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}}};
}

TrayTilt tiltFromRotation(const Mat3& r) {
    // The normal is the third column.
    const double nx = r[0][2], ny = r[1][2], nz = r[2][2];
    return {std::atan2(-ny, nz), std::asin(std::clamp(nx, -1.0, 1.0))};
}

Mat3 rotationFromTilt(const TrayTilt& tilt) {
    return multiply(rotationX(tilt.xRad), rotationY(tilt.yRad));
}

Vec3 angularVelocityForTiltRates(double rateX, double rateY, double tiltX) {
    // Rx(tiltX)·ey = (0, cos, sin)
    return {rateX, rateY * std::cos(tiltX), rateY * std::sin(tiltX)};
}

} // namespace cotilt::robot
