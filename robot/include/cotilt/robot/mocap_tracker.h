#pragma once
// Turns NatNet frames into what the task needs, in the tray frame: the ball's
// position and velocity and the hand tray's tilt, each with a tracked flag.
// During a dropout the last good values are held (the safety supervisor
// decides how long that may last). Pure logic; no Qt.

#include "cotilt/robot/mocap_tray_calibration.h"
#include "cotilt/robot/natnet.h"

#include <string>

namespace cotilt::robot {

struct MocapSample {
    double timeS = 0.0; // when the frame arrived (client clock)
    std::int32_t frameNumber = 0;
    bool ballTracked = false; // false: position/velocity are the last good ones
    double ballX = 0.0;       // m, tray frame
    double ballY = 0.0;
    double ballVx = 0.0; // m/s, tray frame
    double ballVy = 0.0;
    bool handTracked = false; // false: handTilt is the last good one
    TrayTilt handTilt;        // rad, about the robot tray's axes
    bool haveBall = false;    // a good ball position was ever seen
    bool haveHand = false;
    std::string ballProblem; // why the ball is not tracked in this frame (empty when it is)
    std::string handProblem; // likewise for the hand tray
    // The expert's hand tray, when the calibration names one
    // (expertHandTrayRigidBodyId >= 0); otherwise never tracked and no problem.
    bool expertTracked = false; // false: expertTilt is the last good one
    TrayTilt expertTilt;        // rad, about the robot tray's axes
    bool haveExpert = false;
    std::string expertProblem;
};

class MocapTracker {
public:
    explicit MocapTracker(const MocapTrayCalibration& calibration = {});
    void setCalibration(const MocapTrayCalibration& calibration);
    const MocapTrayCalibration& calibration() const { return m_calibration; }
    // 0 = raw finite differences; up to <1 = heavier exponential smoothing.
    void setVelocitySmoothing(double alpha);

    // One frame; trayTilt is the robot tray's current tilt (from the arm) so
    // the ball is expressed in the tilted tray's frame.
    MocapSample update(const NatNetFrame& frame, double receivedAtS, const TrayTilt& trayTilt = {});
    const MocapSample& last() const { return m_last; }
    void reset();

private:
    // One hand tray's tilt into `tilt`; false with `problem` set when the
    // frame lacks it, it is not tracked or its orientation is not a rotation.
    bool readHandTray(const NatNetFrame& frame, std::int32_t id,
                      const std::array<double, 4>& levelQuat, const char* what, TrayTilt& tilt,
                      std::string& problem) const;

    MocapTrayCalibration m_calibration;
    double m_smoothing = 0.0;
    MocapSample m_last;
    bool m_havePrevBall = false;
    double m_prevBallStampS = 0.0;
};

} // namespace cotilt::robot
