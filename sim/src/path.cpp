#include "cotilt/sim/path.h"

#include "cotilt/sim/tray_world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cotilt::sim {

PathTracker::PathTracker(std::vector<Vec2> waypoints, double captureRadiusM)
    : m_waypoints(std::move(waypoints))
    , m_captureRadiusM(captureRadiusM) {
    if (m_waypoints.empty())
        throw std::invalid_argument("PathTracker: the path has no waypoints");
    if (!(captureRadiusM > 0.0))
        throw std::invalid_argument("PathTracker: the capture radius must be > 0");
}

PathTracker::PathTracker(const Layout& layout)
    : PathTracker(layout.path, layout.pathCaptureRadiusM) {}

void PathTracker::reset() {
    m_index = 0;
}

Vec2 PathTracker::update(Vec2 ball) {
    while (m_index + 1 < m_waypoints.size()) {
        const Vec2 w = m_waypoints[m_index];
        const Vec2 next = m_waypoints[m_index + 1];
        const bool atWaypoint = std::hypot(ball.x - w.x, ball.y - w.y) <= m_captureRadiusM;
        const bool onNextLeg = distanceToSegment(ball, w, next) <= m_captureRadiusM;
        if (!atWaypoint && !onNextLeg)
            break;
        ++m_index;
    }
    return target();
}

Vec2 PathTracker::target() const {
    return m_waypoints[m_index];
}
std::size_t PathTracker::targetIndex() const {
    return m_index;
}
bool PathTracker::onLastWaypoint() const {
    return m_index + 1 == m_waypoints.size();
}

AxisCommands pathFollowingCommands(const Observation& o, Vec2 target, const Layout& L,
                                   const PathFollowerGains& g) {
    // Desired ball velocity towards the target, capped in speed (not per axis,
    // so a diagonal leg is not taken faster than a straight one).
    Vec2 vd{g.positionGainPerS * (target.x - o.ballX), g.positionGainPerS * (target.y - o.ballY)};
    const double speed = std::hypot(vd.x, vd.y);
    if (speed > g.maxSpeedMPerS) {
        vd.x *= g.maxSpeedMPerS / speed;
        vd.y *= g.maxSpeedMPerS / speed;
    }
    // The observed velocity is the mean over the last period, half a period
    // old: bring it up to date with the acceleration the current tilt gives.
    const Vec2 drive = ballAcceleration(o.tiltX, o.tiltY, L.gravityMPerS2);
    const Vec2 v{o.ballVx + drive.x * L.periodS / 2, o.ballVy + drive.y * L.periodS / 2};
    Vec2 ad{g.velocityGainPerS * (vd.x - v.x), g.velocityGainPerS * (vd.y - v.y)};
    // Feed forward the rolling resistance along the desired motion, or the
    // ball stalls short of the target when the wanted acceleration is small.
    const double wanted = std::hypot(vd.x, vd.y);
    if (wanted > 1e-9) {
        const double resistance = L.rollingResistance * L.gravityMPerS2;
        ad.x += resistance * vd.x / wanted;
        ad.y += resistance * vd.y / wanted;
    }
    // Invert ballAcceleration(): a_x = k·sin θy, a_y = −k·sin θx.
    const double k = 5.0 / 7.0 * L.gravityMPerS2;
    const double sMax = std::sin(L.tiltLimitRad);
    const double tiltYWanted = std::asin(std::clamp(ad.x / k, -sMax, sMax));
    const double tiltXWanted = -std::asin(std::clamp(ad.y / k, -sMax, sMax));
    AxisCommands c;
    c.rateCommandX =
        std::clamp(g.tiltGainPerS * (tiltXWanted - o.tiltX) / L.maxTiltRateRadPerS, -1.0, 1.0);
    c.rateCommandY =
        std::clamp(g.tiltGainPerS * (tiltYWanted - o.tiltY) / L.maxTiltRateRadPerS, -1.0, 1.0);
    return c;
}

} // namespace cotilt::sim
