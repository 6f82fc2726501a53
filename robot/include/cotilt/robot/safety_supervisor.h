#pragma once
// The safety supervisor sits between every command source and the arm. It is
// pure logic: the caller hands it inputs with their timestamps and asks, once
// per motion tick, for the tray-axis rates to send. It never sleeps, reads a
// clock or touches a socket, so tests drive it with a stepped clock.
//
// Rules (docs/rig.md, "Safety"):
//  - Commands are fractions of the maximum rate; NaN/inf count as zero,
//    anything beyond ±1 is clipped (both reported).
//  - The rate changes by at most maxAccel·dt per tick (the ramp between the
//    200 ms agent steps); an optional low-pass smooths the target first.
//  - Tilt limits with margin: the rate toward a limit is capped so that the
//    tray can still brake at maxAccel before limit − margin, even if the next
//    tick comes only when the arm's dead-man timer (commandHoldS) runs out.
//  - Stale agent or person command, stale or dropped-out mocap (after a grace
//    period): both axes ramp to zero until fresh input returns.
//  - Robot state stale, robot mode not RUNNING, safety mode not NORMAL, or an
//    emergency stop: hard stop (stopl). Protective/safety stops and the
//    e-stop latch until the experimenter releases them.
//  - A hold (setHold, the engine's pause): both axes ramp to zero and stay
//    there whatever the commands say; the agent and person commands are not
//    expected while held, so they do not go stale. Every other rule stays
//    active. On release the commands count as zero and fresh, and mocap
//    conditions still present are reported again (a dropout gets a new
//    grace period), as if they had begun then.
// Every intervention becomes a SafetyEvent when it starts (and when motion
// resumes; a tilt-limit clamp and a mocap dropout also when they end), for
// the engine to record and the GUI to show. Events are edge-triggered: one
// per onset of a rule, never one per tick.

#include "cotilt/robot/tray_geometry.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cotilt::robot {

struct SafetyConfig {
    double tiltLimitRad = 0.1;    // |θx|, |θy| limit (docs/task.md)
    double tiltMarginRad = 0.005; // commands brake this far inside the limit
    // A measured tilt beyond this cannot be the tray near level: the
    // calibration or the tool pose is wrong, so nothing moves (hard stop).
    double implausibleTiltRad = 0.35;
    double maxRateRadPerS = 0.3;     // full-scale command and the rate clamp
    double maxAccelRadPerS2 = 4.0;   // ramp: a full reversal takes 0.15 s
    double lowPassTimeConstantS = 0; // first-order smoothing of the target; 0 = off
    double commandHoldS = 0.012;     // speedl t: the arm stops by itself after this
    double agentTimeoutS = 0.5;      // SenseAct's 0.5 s; agent steps are 0.2 s
    double personTimeoutS = 0.5;
    double mocapTimeoutS = 0.1;      // MoveIt Servo's default
    double robotStateTimeoutS = 0.1; // 12 samples at 125 Hz
    double mocapDropoutGraceS = 0.25;
    bool requireMocap = true;  // the ball (and the hand tray) come from mocap
    bool requirePerson = true; // a person command drives the y axis

    // Empty if usable, else which field is wrong.
    std::string validate() const;
};

enum class SafetyEventType {
    NonFiniteCommand, // a NaN/inf command was treated as zero
    CommandClipped,   // a command beyond ±1 was clipped to the rate clamp
    TiltLimit,        // the rate toward a tilt limit was reduced
    AgentStale,
    PersonStale,
    MocapStale,
    MocapDropout,     // tracking lost; holding the last good values (grace period)
    MocapDropoutStop, // grace period over: halted, episode should be flagged
    RobotStateStale,
    RobotNotRunning,
    RobotSafetyStop, // safety mode left NORMAL (protective stop, e-stop on the pendant, …)
    EmergencyStop,
    EmergencyStopReleased,
    RobotFaultAcknowledged,
    MotionResumed,         // every rule satisfied again (also the first time)
    BadInput,              // an input with a non-finite time or tilt was ignored
    TiltImplausible,       // measured tilt beyond implausibleTiltRad: check the calibration
    ConnectionLost,        // a link to the robot or the mocap system went down (RigController)
    TiltLimitCleared,      // the rate toward a tilt limit is no longer reduced (per axis)
    MocapTrackingRestored, // ball and hand tray tracked again after a dropout
};

// The rule's stable name ("tilt_limit", "agent_stale", ...).
std::string safetyEventName(SafetyEventType type);

// Whether a rule halts the arm or means an input the step depends on went
// stale, so that the episode running then cannot count: the stale inputs, a
// mocap dropout past its grace period, the robot stopped or not running, an
// implausible tilt, a lost link. The one list of them (the environment ends
// the episode on these; the event coalescer closes open intervals on them).
bool safetyEventEndsEpisode(SafetyEventType type);

// The tray axis a rule acted on: TiltLimit and TiltLimitCleared name one.
enum class SafetyAxis { None, X, Y };
// "x", "y" ("" for None).
std::string safetyAxisName(SafetyAxis axis);

// The command a rule acted on: NonFiniteCommand and CommandClipped name one
// (as does BadInput for a command with a non-finite timestamp).
enum class CommandSource { None, Agent, Person };
// "agent", "person" ("" for None).
std::string commandSourceName(CommandSource source);

// One intervention. The rule (type), the axis and the command source are
// fields, so nothing needs to read them back out of the detail text, which is
// for people and may be reworded.
struct SafetyEvent {
    SafetyEventType type; // the rule that fired
    double timeS = 0.0;
    std::string detail; // what happened, for the experimenter
    SafetyAxis axis = SafetyAxis::None;
    CommandSource source = CommandSource::None;

    std::string rule() const { return safetyEventName(type); }
};

struct SafetyOutput {
    double rateXRadPerS = 0.0; // tray-frame rates to command this tick
    double rateYRadPerS = 0.0;
    bool hardStop = false;  // send stopl: robot fault, stale robot state or e-stop
    bool halted = false;    // any halting rule active (ramping to zero or stopped)
    std::string haltReason; // first active rule, empty when moving freely
    TrayTilt predictedTilt; // the supervisor's estimate of the commanded tilt
};

class SafetySupervisor {
public:
    explicit SafetySupervisor(const SafetyConfig& config = {});

    const SafetyConfig& config() const { return m_config; }

    // Rate commands as fractions of maxRateRadPerS, stamped with when they were made.
    void setAgentCommand(double command, double timeS);
    void setPersonCommand(double command, double timeS);
    // A robot state sample: modes and the measured tray tilt.
    void setRobotState(double timeS, int robotMode, int safetyMode, const TrayTilt& measured);
    // A mocap frame arrived; whether the ball and hand tray were tracked in it.
    void setMocapFrame(double timeS, bool ballTracked, bool handTracked);

    void emergencyStop(double timeS, const std::string& reason);
    // Releases the e-stop latch. Motion still needs every other rule satisfied.
    void releaseEmergencyStop(double timeS);
    // Clears a latched robot safety stop; false (and a reason) while the robot
    // still reports a mode other than NORMAL.
    bool acknowledgeRobotFault(double timeS, std::string* why = nullptr);
    bool emergencyStopLatched() const { return m_estopLatched; }
    bool robotFaultLatched() const { return m_robotFaultLatched; }

    // Holds the arm still (true) or lets the commands drive it again (false);
    // see the rules above. Not an intervention: no event of its own.
    void setHold(bool held, double timeS);
    bool held() const { return m_held; }

    // One motion tick at nowS. Call at the send period (e.g. 125 Hz).
    SafetyOutput update(double nowS);

    // Events since the last call, oldest first.
    std::vector<SafetyEvent> takeEvents();
    std::size_t pendingEvents() const { return m_events.size(); }

private:
    struct Axis {
        double rate = 0.0;     // last commanded rate, rad/s
        double filtered = 0.0; // low-pass state of the target
        double tilt = 0.0;     // predicted commanded tilt, rad
        bool limiting = false; // TiltLimit active (edge-triggered event)
        double limitingSinceS = 0.0;
    };
    struct Command {
        double value = 0.0;
        double timeS = 0.0;
        bool received = false;
        bool nonFinite = false;
        bool clipped = false;
    };

    void acceptCommand(Command& cmd, double command, double timeS, CommandSource source);
    void record(SafetyEventType type, double timeS, std::string detail,
                SafetyAxis axis = SafetyAxis::None, CommandSource source = CommandSource::None);
    // Edge-triggered: emits when `active` turns on.
    // `detail` is only called (to build the text) when the event fires.
    template <typename DetailFn>
    void condition(std::uint32_t bit, bool active, SafetyEventType type, double timeS,
                   DetailFn&& detail) {
        if (active && (m_active & bit) == 0) {
            record(type, timeS, detail());
        }
        m_active = active ? (m_active | bit) : (m_active & ~bit);
    }
    // Which rules hold this tick (besides the latched ones in the members).
    struct ActiveRules {
        bool badClock = false;
        bool robotStale = false;
        bool notRunning = false;
        bool agentStale = false;
        bool personStale = false;
        bool mocapStale = false;
        bool dropoutStop = false;
    };
    // The parts of update(), in its order.
    // False (and a BadInput event) if nowS is not finite or went backwards;
    // then nowS becomes the last tick's time and dt is 0.
    bool advanceClock(double& nowS, double& dt);
    void checkHardStopRules(double nowS, ActiveRules& a); // robot, e-stop, tilt
    void checkInputRules(double nowS, ActiveRules& a);    // commands and mocap
    std::string haltReason(const ActiveRules& a) const;   // the first active rule
    double stepAxis(Axis& axis, double target, bool hardStop, double dt, double heldDt, double nowS,
                    SafetyAxis which);

    SafetyConfig m_config;
    Command m_agent;
    Command m_person;

    bool m_haveRobotState = false;
    double m_robotTimeS = 0.0;
    int m_robotMode = 0;
    int m_safetyMode = 0;
    bool m_robotFaultLatched = false;
    bool m_tiltImplausible = false;
    TrayTilt m_measuredTilt;
    std::string m_robotFaultDetail;

    bool m_haveMocap = false;
    double m_mocapTimeS = 0.0;
    bool m_inDropout = false;
    double m_dropoutSinceS = 0.0;

    bool m_estopLatched = false;
    std::string m_estopReason;

    bool m_held = false;

    bool m_started = false;
    double m_lastTickS = 0.0;
    double m_anchorTimeS = 0.0; // time the predicted tilts were last set from a measurement
    Axis m_x;
    Axis m_y;

    std::uint32_t m_active = 0; // bit set of active conditions (for edge-triggered events)
    bool m_wasHalted = true;    // so the first moment motion is allowed is recorded
    std::vector<SafetyEvent> m_events;
};

} // namespace cotilt::robot
