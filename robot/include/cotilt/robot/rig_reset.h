#pragma once
// The rig's reset procedure (what the lab code did), as a pure unit: it is
// handed one sample of the rig per poll and answers with the two rate
// commands to send. It never sleeps, reads a clock or touches the rig, so
// tests drive it with a simulated tray or scripted samples; RigEnvironment
// runs it (polling, collecting the safety events and checking for faults,
// which end a reset before the procedure is asked again).
//
// The steps, in order:
//   1. Placing: tilt the tray (within ±tiltRad) to roll the ball back along
//      the layout's path, run from the goal to a seeded random target point
//      of the start region (drawTarget()); each poll aims at the last point
//      of that route the ball can reach in a straight line clear of the
//      obstacles. Placed: the ball is in the start region (within
//      startToleranceM) and slower than settleSpeedMPerS, judged over a full
//      velocity window (0.1 s of tracked frames: marker noise over a frame or
//      two looks like motion).
//   2. Tilting: bring the tray to the requested start tilts (a proportional
//      command, clamped to ±1).
//   3. Done: both tilts within startTiltToleranceRad; the commands are zero.
// Failure: a sample later than timeoutS after the start, before Done, ends
// the procedure (TimedOut, failure() says where the ball and the target
// were); the commands of that poll are still returned.
//
// The observation (observation()) is the last sample's ball position and
// tilts, with the ball's velocity over the velocity window (until two frames
// are in it, the velocity of the observation it started from).

#include "cotilt/sim/environment.h"
#include "cotilt/sim/layout.h"

#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

namespace cotilt::robot {

struct RigResetSettings {
    double tiltRad = 0.095;               // largest tilt a reset uses
    double timeoutS = 20.0;               // not Done by then: TimedOut
    double startToleranceM = 0.004;       // the ball may be this far outside the start region
    double settleSpeedMPerS = 0.02;       // and no faster, to count as placed
    double startTiltToleranceRad = 0.004; // the requested start tilt is reached within this
};

// One poll of the rig, as the procedure sees it.
struct RigResetSample {
    double timeS = 0.0;           // when the sample was taken (the rig's clock)
    std::int32_t frameNumber = 0; // the mocap frame of the ball position
    bool ballTracked = false;     // in that frame
    double ballTimeS = 0.0;       // when that frame arrived
    double ballX = 0.0;           // m, tray frame
    double ballY = 0.0;
    double tiltXRad = 0.0; // measured
    double tiltYRad = 0.0;
};

class RigResetProcedure {
public:
    enum class Phase { Placing, Tilting, Done, TimedOut };
    struct Commands {
        double agent = 0.0;  // about x, a fraction of the layout's max tilt rate
        double person = 0.0; // about y
    };

    // Throws std::invalid_argument unless both start tilts are finite and
    // within ±limitRad.
    static void checkStartTilts(const sim::ResetOptions& options, double limitRad);
    // A uniform random point of the layout's start region (two draws).
    static sim::Vec2 drawTarget(const sim::Layout& layout, std::mt19937_64& rng);

    // startS: the rig's time when the reset began; from: the observation
    // before it. Checks the start tilts (checkStartTilts).
    RigResetProcedure(const sim::Layout& layout, const RigResetSettings& settings, sim::Vec2 target,
                      const sim::ResetOptions& options, double startS,
                      const sim::Observation& from);

    // One poll: the commands to send now. After Done or TimedOut, zero
    // commands and nothing changes.
    Commands update(const RigResetSample& sample);

    Phase phase() const { return m_phase; }
    bool finished() const { return m_phase == Phase::Done || m_phase == Phase::TimedOut; }
    const std::string& failure() const { return m_failure; } // TimedOut: why
    const sim::Observation& observation() const { return m_obs; }
    sim::Vec2 target() const { return m_target; }
    // The path from the goal back to the target, in the order it is driven.
    const std::vector<sim::Vec2>& route() const { return m_route; }

    static std::string phaseName(Phase phase);

private:
    struct Sample {
        double t, x, y;
    };
    void observe(const RigResetSample& s);
    Commands place();
    Commands tilt();
    bool windowFull() const;

    sim::Layout m_layout;
    sim::Layout m_guide; // the layout as the path follower sees it during a reset
    RigResetSettings m_settings;
    sim::Vec2 m_target;
    sim::ResetOptions m_options;
    double m_startS = 0.0;
    std::vector<sim::Vec2> m_route;
    std::deque<Sample> m_samples; // the ball over the velocity window
    std::int32_t m_lastFrame = -1;
    sim::Observation m_obs;
    Phase m_phase = Phase::Placing;
    std::string m_failure;
};

} // namespace cotilt::robot
