#pragma once
// Following a layout's path of waypoints around the obstacles: PathTracker
// says which waypoint to aim at; it is shared by the engine's simulated person
// (one axis) and the scripted two-axis controller below (tests, layout checks).
// No Qt here.

#include "cotilt/sim/environment.h"
#include "cotilt/sim/layout.h"

#include <cstddef>
#include <vector>

namespace cotilt::sim {

class PathTracker {
public:
    // waypoints must not be empty (std::invalid_argument otherwise).
    PathTracker(std::vector<Vec2> waypoints, double captureRadiusM);
    explicit PathTracker(const Layout& layout); // the layout's path and capture radius

    // Back to the first waypoint (at the start of an episode).
    void reset();
    // Advances past every waypoint the ball has reached — its centre within the
    // capture radius of the waypoint, or of the leg from it to the next one —
    // and returns the waypoint to aim at now. Never goes back; stays on the last.
    Vec2 update(Vec2 ballPosition);

    Vec2 target() const;
    std::size_t targetIndex() const;
    bool onLastWaypoint() const;
    const std::vector<Vec2>& waypoints() const { return m_waypoints; }
    double captureRadiusM() const { return m_captureRadiusM; }

private:
    std::vector<Vec2> m_waypoints;
    double m_captureRadiusM;
    std::size_t m_index = 0;
};

// Gains of the scripted controller: a cascade per axis, waypoint -> desired
// ball velocity -> desired acceleration -> desired tilt -> rate command. The
// defaults are deliberately gentle: the tray's tilt rate limit (a full reversal
// takes ~1 s at 0.2 rad/s) makes stiffer gains orbit the goal.
struct PathFollowerGains {
    double positionGainPerS = 2.0; // desired speed per metre of error, 1/s
    double maxSpeedMPerS = 0.15;   // cap on the desired speed
    double velocityGainPerS = 2.0; // desired acceleration per m/s of speed error, 1/s
    double tiltGainPerS = 4.0;     // rate asked per rad of tilt error, 1/s
};

// The rate commands ([-1, 1] each) that steer the ball towards the target,
// from an observation; both axes, or one when the other is a person's.
struct AxisCommands {
    double rateCommandX = 0.0;
    double rateCommandY = 0.0;
};
AxisCommands pathFollowingCommands(const Observation& observation, Vec2 target,
                                   const Layout& layout, const PathFollowerGains& gains = {});

} // namespace cotilt::sim
