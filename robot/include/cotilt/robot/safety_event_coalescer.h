#pragma once
// Turns the safety supervisor's SafetyEvents into the study's event rows
// (sim::WorldEvent), coalescing repeats. Pure: no clock, no timer, no socket;
// time comes only from the events' timeS and the nowS given to flush(), so
// tests drive it with made-up events. RigEnvironment owns one and feeds it
// every SafetyEvent it collects from the RigController.
//
// Input -> output:
//
//   add(e)   e.type                          row queued at once (type: detail)
//            tilt_limit (axis a)             safety-clamp "tilt_limit: <detail>",
//                                            opens "tilt_limit a"
//            tilt_limit_cleared (axis a)     closes "tilt_limit a" (no row yet)
//            command_clipped, non_finite_command (source s)
//                                            safety-clamp "<rule>: <detail>",
//                                            opens "<rule> s" (one-shot)
//            mocap_dropout                   mocap-dropout, opens "mocap_dropout"
//            mocap_tracking_restored         closes "mocap_dropout" (no row yet)
//            connection_lost                 link-lost, opens "connection_lost"
//                                            (one-shot)
//            bad_input                       safety-input, opens "bad_input"
//                                            (one-shot)
//            emergency_stop_released, robot_fault_acknowledged
//                                            safety-release
//            a halting rule (agent_stale, person_stale, mocap_stale,
//            mocap_dropout_stop, robot_state_stale, robot_not_running,
//            robot_safety_stop, emergency_stop, tilt_implausible)
//                                            safety-halt, but only once motion
//                                            has been allowed for the first time
//                                            (the start-up halts are not rows)
//            motion_resumed                  safety-resume "... after S s halted"
//                                            if a halt row came before it;
//                                            the first one marks the start-up over
//
//   An onset whose key is still open (not yet flushed) is not a new row: it
//   counts one more onset of the open intervention (the axis and the command
//   source are fields of the SafetyEvent, so a clamp about x and one about y
//   are different keys, as are the agent's and the person's commands).
//
//   flush(nowS, force) closes every open intervention that is not active and
//   has been off for at least kWindowS by nowS (force: whatever is not
//   active), queueing
//     - for tilt_limit and mocap_dropout, the end row (safety-clamp-end,
//       mocap-dropout-end) "<key>: <detail of the event that ended it>
//       (N onset(s) in S s)" at the time it last ended, S from the first
//       onset to that time;
//     - for a one-shot rule with more than one onset, a summary row of the
//       onset's type "<key>: repeated, N onsets in S s (coalesced)" at the
//       last onset, S from the first onset to the last; one onset: nothing
//       more (its row went out at add()).
//   The window is judged only at flush(): an onset that comes before the
//   flush that would have closed its key joins it.
//
//   Every row's detail ends with the rig clock of its time ("[rig t=12.345 s]").
//   take() returns the rows since the previous take(), oldest first; at most
//   kMaxRows are kept (a caller that never takes them loses the oldest).

#include "cotilt/robot/safety_supervisor.h"
#include "cotilt/sim/environment.h"

#include <cstddef>
#include <string>
#include <vector>

namespace cotilt::robot {

class SafetyEventCoalescer {
public:
    // Clamps and dropouts that end and begin again within this count as one.
    static constexpr double kWindowS = 0.5;
    static constexpr std::size_t kMaxRows = 10000;

    void add(const SafetyEvent& e);
    void flush(double nowS, bool force);
    std::vector<sim::WorldEvent> take();

    // Interventions not yet closed by flush() (active or within the window).
    std::size_t openCount() const { return m_open.size(); }
    // Motion has been allowed once: halts are rows from now on.
    bool motionSeen() const { return m_motionSeen; }

    // The key an onset coalesces under: "tilt_limit x", "command_clipped
    // agent", "mocap_dropout", "connection_lost", "bad_input"; empty for
    // rules that are not coalesced.
    static std::string keyOf(const SafetyEvent& e);

private:
    struct Open {
        std::string key;     // keyOf() of its onsets
        std::string endType; // the row when it ends ("" for one-shot rules)
        std::string type;    // the row it began with
        double sinceS = 0.0;
        double offAtS = 0.0; // when it last ended (one-shot: its last onset)
        bool active = false;
        int onsets = 0;
        std::string endDetail;
    };
    void queue(const std::string& type, const std::string& text, double timeS);
    void begin(const std::string& type, const std::string& endType, const SafetyEvent& e,
               bool oneShot);
    void end(const SafetyEvent& e);
    void halt(const SafetyEvent& e);
    void resume(const SafetyEvent& e);

    std::vector<sim::WorldEvent> m_rows; // not yet taken
    std::vector<Open> m_open;
    bool m_motionSeen = false; // motion allowed once (before: the start-up halts)
    bool m_halted = false;
    double m_haltedSinceS = 0.0;
};

} // namespace cotilt::robot
