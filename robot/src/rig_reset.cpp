#include "cotilt/robot/rig_reset.h"

#include "cotilt/sim/path.h"
#include "cotilt/sim/tray_world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace cotilt::robot {

namespace {

// The ball's velocity is measured over this much of its track.
constexpr double kVelocityWindowS = 0.1;
// Tilting to the start tilts: rad/s of command per rad of error.
constexpr double kTiltGainPerS = 4.0;

// The segment a–b keeps the ball a radius clear of every obstacle.
bool clearPath(const sim::Layout& L, sim::Vec2 a, sim::Vec2 b) {
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    const int n = std::max(1, static_cast<int>(std::ceil(length / 0.004)));
    for (int i = 0; i <= n; ++i) {
        const double f = static_cast<double>(i) / n;
        const sim::Vec2 p{a.x + f * (b.x - a.x), a.y + f * (b.y - a.y)};
        for (const auto& o : L.obstacles) {
            if (sim::signedDistance(o, p) < L.ballRadiusM * 0.95) {
                return false;
            }
        }
    }
    return true;
}

} // namespace

void RigResetProcedure::checkStartTilts(const sim::ResetOptions& options, double limit) {
    if (!std::isfinite(options.tiltXRad) || !std::isfinite(options.tiltYRad) ||
        std::abs(options.tiltXRad) > limit || std::abs(options.tiltYRad) > limit) {
        throw std::invalid_argument("rig reset: start tilts must be finite and within ±" +
                                    std::to_string(limit) + " rad");
    }
}

sim::Vec2 RigResetProcedure::drawTarget(const sim::Layout& L, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> ux(-1.0, 1.0);
    // Two statements: the x draw comes first.
    const double x = L.start.centre.x + ux(rng) * L.start.halfExtents.x;
    const double y = L.start.centre.y + ux(rng) * L.start.halfExtents.y;
    return {x, y};
}

std::string RigResetProcedure::phaseName(Phase phase) {
    switch (phase) {
    case Phase::Placing:
        return "placing";
    case Phase::Tilting:
        return "tilting";
    case Phase::Done:
        return "done";
    case Phase::TimedOut:
        return "timed out";
    }
    return "unknown";
}

RigResetProcedure::RigResetProcedure(const sim::Layout& layout, const RigResetSettings& settings,
                                     sim::Vec2 target, const sim::ResetOptions& options,
                                     double startS, const sim::Observation& from)
    : m_layout(layout)
    , m_guide(layout)
    , m_settings(settings)
    , m_target(target)
    , m_options(options)
    , m_startS(startS)
    , m_route(layout.path.rbegin(), layout.path.rend())
    , m_obs(from) {
    checkStartTilts(options, settings.tiltRad);
    // The path run backwards from the goal, ending at the target.
    m_route.push_back(target);
    m_guide.tiltLimitRad = settings.tiltRad;
    m_guide.periodS = kVelocityWindowS;
}

void RigResetProcedure::observe(const RigResetSample& s) {
    if (s.frameNumber != m_lastFrame && s.ballTracked) {
        m_lastFrame = s.frameNumber;
        m_samples.push_back({s.ballTimeS, s.ballX, s.ballY});
        while (m_samples.size() > 2 && m_samples.front().t < s.ballTimeS - kVelocityWindowS) {
            m_samples.pop_front();
        }
    }
    m_obs.ballX = s.ballX;
    m_obs.ballY = s.ballY;
    m_obs.tiltX = s.tiltXRad;
    m_obs.tiltY = s.tiltYRad;
    if (m_samples.size() >= 2 && m_samples.back().t - m_samples.front().t > 1e-3) {
        const double dt = m_samples.back().t - m_samples.front().t;
        m_obs.ballVx = (m_samples.back().x - m_samples.front().x) / dt;
        m_obs.ballVy = (m_samples.back().y - m_samples.front().y) / dt;
    }
}

bool RigResetProcedure::windowFull() const {
    return m_samples.size() >= 2 &&
           m_samples.back().t - m_samples.front().t >= 0.8 * kVelocityWindowS;
}

RigResetProcedure::Commands RigResetProcedure::place() {
    const sim::Layout& L = m_layout;
    const sim::Vec2 ball{m_obs.ballX, m_obs.ballY};
    std::size_t aim = 0;
    for (std::size_t i = m_route.size(); i-- > 0;) {
        if (clearPath(L, ball, m_route[i])) {
            aim = i;
            break;
        }
    }
    const auto c = sim::pathFollowingCommands(m_obs, m_route[aim], m_guide);
    const double slack = m_settings.startToleranceM;
    const bool inStart =
        std::abs(m_obs.ballX - L.start.centre.x) <= L.start.halfExtents.x + slack &&
        std::abs(m_obs.ballY - L.start.centre.y) <= L.start.halfExtents.y + slack;
    if (inStart && windowFull() &&
        std::hypot(m_obs.ballVx, m_obs.ballVy) < m_settings.settleSpeedMPerS) {
        m_phase = Phase::Tilting;
    }
    return {c.rateCommandX, c.rateCommandY};
}

RigResetProcedure::Commands RigResetProcedure::tilt() {
    const double ex = m_options.tiltXRad - m_obs.tiltX;
    const double ey = m_options.tiltYRad - m_obs.tiltY;
    if (std::abs(ex) <= m_settings.startTiltToleranceRad &&
        std::abs(ey) <= m_settings.startTiltToleranceRad) {
        m_phase = Phase::Done;
        return {};
    }
    const double maxRate = m_layout.maxTiltRateRadPerS;
    return {std::clamp(kTiltGainPerS * ex / maxRate, -1.0, 1.0),
            std::clamp(kTiltGainPerS * ey / maxRate, -1.0, 1.0)};
}

RigResetProcedure::Commands RigResetProcedure::update(const RigResetSample& s) {
    if (finished()) {
        return {};
    }
    observe(s);
    Commands c;
    if (m_phase == Phase::Placing) {
        c = place();
    }
    if (m_phase == Phase::Tilting) {
        c = tilt(); // also on the poll that placed the ball
        if (m_phase == Phase::Done) {
            return c;
        }
    }
    if (s.timeS - m_startS > m_settings.timeoutS) {
        char where[96];
        std::snprintf(where, sizeof where, "ball at (%.3f, %.3f) m, target (%.3f, %.3f) m",
                      m_obs.ballX, m_obs.ballY, m_target.x, m_target.y);
        m_failure = std::string("reset: the ball could not be placed in the start region within ") +
                    std::to_string(m_settings.timeoutS) + " s (" + where + ")";
        m_phase = Phase::TimedOut;
    }
    return c;
}

} // namespace cotilt::robot
