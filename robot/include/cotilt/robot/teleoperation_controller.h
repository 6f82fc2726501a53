#pragma once
// Tele-operation of the person's axis: the hand tray's tilt (seen by mocap)
// becomes a rate command for the robot tray through the lab code's
// controller, command = clip(Kp·(θ_hand − θ_tray) + Kd·d/dt(θ_hand − θ_tray),
// ±maxCommand), with an optional extra delay on the hand signal (the paper's
// "this control loop has a delay"). Pure logic with caller-supplied times.

#include <deque>
#include <string>

namespace cotilt::robot {

struct TeleoperationConfig {
    double kp = 5.0;          // per rad of error → fraction of the maximum rate (lab code)
    double kd = 0.0;          // per rad/s of error rate
    double maxCommand = 0.99; // lab code clip
    double extraDelayS = 0.0; // added delay on the hand tilt
    std::string validate() const;
};

struct TeleoperationCommand {
    double command = 0.0; // in [-maxCommand, maxCommand]
    bool valid = false;   // false: no usable hand sample (command is 0)
    std::string error;    // why not valid
};

class TeleoperationController {
public:
    explicit TeleoperationController(const TeleoperationConfig& config = {});
    const TeleoperationConfig& config() const { return m_config; }

    // A hand tilt (rad, about the tray's y axis) measured at timeS.
    // Non-finite values are rejected (returns false) and leave the last good one.
    bool addHandSample(double timeS, double handTiltRad);

    // The command at nowS for the current tray tilt (rad).
    TeleoperationCommand command(double nowS, double trayTiltRad);

    void reset();

private:
    struct Sample {
        double timeS;
        double tilt;
    };
    TeleoperationConfig m_config;
    std::deque<Sample> m_samples; // newest at the back; only what the delay needs
    bool m_havePrevious = false;
    double m_previousTimeS = 0.0;
    double m_previousError = 0.0;
};

} // namespace cotilt::robot
