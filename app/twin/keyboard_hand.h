#pragma once
// cotilt-twin --partner keyboard: the hand tray moved from a terminal.
//
//  - KeyDecoder turns the bytes a terminal (or a pipe) sends into keys:
//    ← and → (CSI or SS3 escape sequences, with or without modifier
//    parameters), a/d, space, +/-, q, Ctrl-C and Ctrl-D. An escape sequence
//    cut by the end of one read is finished by the next; every other byte
//    (other keys, other escape sequences, UTF-8) is ignored.
//  - KeyboardHand is the model: a terminal sends no key-up events, so a key
//    does not hold a rate. Each ← or → nudges a target tilt by one step (a
//    fraction of the layout's tilt limit, changed with +/-), space sets the
//    target level, the target never passes the limit, and the hand tray turns
//    towards the target no faster than the layout's maximum tilt rate, as a
//    hand would (the tray behind it follows through the tele-operation
//    P-controller). Holding a key (auto-repeat) walks the target to the
//    limit in a few steps.
// No Qt here; the twin's thread owns both.

#include <array>
#include <string_view>
#include <vector>

namespace cotilt::twin {

enum class HandKey {
    TiltLeft,  // ←, a: the hand tray's tilt about y down a step (the ball rolls to −x)
    TiltRight, // →, d: up a step (the ball rolls to +x)
    Level,     // space: target level
    StepUp,    // +, =: a larger step
    StepDown,  // -, _: a smaller step
    Quit,      // q, Ctrl-C, Ctrl-D
};

class KeyDecoder {
public:
    // The keys in `bytes`, in order. An unfinished escape sequence at the end
    // is kept and completed by the next call.
    std::vector<HandKey> feed(std::string_view bytes);
    // True while an escape sequence is unfinished.
    bool pending() const { return m_state != State::Ground; }
    void reset();

private:
    enum class State { Ground, Escape, Csi, Ss3 };
    // A CSI sequence with more parameter bytes than this is garbage: read to
    // its final byte and dropped.
    static constexpr int kMaxCsiBytes = 16;
    State m_state = State::Ground;
    int m_csiBytes = 0;
};

class KeyboardHand {
public:
    // Steps as fractions of the tilt limit; +/- move along this ladder.
    static constexpr std::array<double, 5> kStepFractions{1.0 / 40, 1.0 / 20, 1.0 / 10, 1.0 / 5,
                                                          1.0 / 2};
    static constexpr int kDefaultStep = 3; // limit / 5: five presses from level to the limit

    // limitRad: |target| never passes it; rateRadPerS: the hand's fastest turn.
    KeyboardHand(double limitRad, double rateRadPerS);

    void press(HandKey key); // Quit is the caller's business and ignored here
    // The hand's tilt after dtS seconds of turning from handRad towards the
    // target (clamped to the limit as well).
    double follow(double handRad, double dtS) const;

    double targetRad() const { return m_targetRad; }
    double stepRad() const;
    double limitRad() const { return m_limitRad; }
    double rateRadPerS() const { return m_rateRadPerS; }

private:
    double m_limitRad;
    double m_rateRadPerS;
    double m_targetRad = 0.0;
    int m_step = kDefaultStep;
};

} // namespace cotilt::twin
