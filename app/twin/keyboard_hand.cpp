#include "keyboard_hand.h"

#include <algorithm>
#include <cmath>

namespace cotilt::twin {

namespace {

constexpr char kEsc = 0x1b;

struct SingleByteKey {
    char byte;
    HandKey key;
};
constexpr SingleByteKey kSingleByteKeys[] = {
    {'a', HandKey::TiltLeft},
    {'A', HandKey::TiltLeft},
    {'d', HandKey::TiltRight},
    {'D', HandKey::TiltRight},
    {' ', HandKey::Level},
    {'+', HandKey::StepUp},
    {'=', HandKey::StepUp},
    {'-', HandKey::StepDown},
    {'_', HandKey::StepDown},
    {'q', HandKey::Quit},
    {'Q', HandKey::Quit},
    {0x03, HandKey::Quit}, // Ctrl-C (the terminal's ISIG is off in raw mode)
    {0x04, HandKey::Quit}, // Ctrl-D
};

// An arrow's final byte (CSI or SS3): C is →, D is ←; A and B (↑, ↓) and the
// rest are no key of ours.
void arrow(char finalByte, std::vector<HandKey>& out) {
    if (finalByte == 'C') {
        out.push_back(HandKey::TiltRight);
    } else if (finalByte == 'D') {
        out.push_back(HandKey::TiltLeft);
    }
}

} // namespace

void KeyDecoder::reset() {
    m_state = State::Ground;
    m_csiBytes = 0;
}

std::vector<HandKey> KeyDecoder::feed(std::string_view bytes) {
    std::vector<HandKey> out;
    for (const char c : bytes) {
        switch (m_state) {
        case State::Escape:
            if (c == '[') {
                m_state = State::Csi;
                m_csiBytes = 0;
                continue;
            }
            if (c == 'O') {
                m_state = State::Ss3;
                continue;
            }
            // A lone ESC (the Escape key, or garbage): dropped; the byte after
            // it is read as itself.
            m_state = State::Ground;
            break;
        case State::Csi: {
            const auto u = static_cast<unsigned char>(c);
            if (u >= 0x40 && u <= 0x7e) { // the final byte
                if (m_csiBytes <= kMaxCsiBytes) {
                    arrow(c, out);
                }
                m_state = State::Ground;
            } else if (u >= 0x20 && u <= 0x3f) { // a parameter or intermediate byte
                m_csiBytes = std::min(m_csiBytes + 1, kMaxCsiBytes + 1);
            } else if (u < 0x20) {
                // A control byte breaks the sequence off and is read anew
                // (ESC begins another, Ctrl-C quits).
                m_state = State::Ground;
                break;
            }
            continue; // bytes above 0x7e inside a sequence: ignored
        }
        case State::Ss3:
            arrow(c, out);
            m_state = State::Ground;
            continue;
        case State::Ground:
            break;
        }
        if (c == kEsc) {
            m_state = State::Escape;
            continue;
        }
        for (const auto& [byte, key] : kSingleByteKeys) {
            if (c == byte) {
                out.push_back(key);
                break;
            }
        }
        // anything else is ignored
    }
    return out;
}

KeyboardHand::KeyboardHand(double limitRad, double rateRadPerS)
    : m_limitRad(std::abs(limitRad))
    , m_rateRadPerS(std::abs(rateRadPerS)) {}

double KeyboardHand::stepRad() const {
    return m_limitRad * kStepFractions[static_cast<std::size_t>(m_step)];
}

void KeyboardHand::press(HandKey key) {
    switch (key) {
    case HandKey::TiltLeft:
        m_targetRad = std::max(m_targetRad - stepRad(), -m_limitRad);
        break;
    case HandKey::TiltRight:
        m_targetRad = std::min(m_targetRad + stepRad(), m_limitRad);
        break;
    case HandKey::Level:
        m_targetRad = 0.0;
        break;
    case HandKey::StepUp:
        m_step = std::min(m_step + 1, static_cast<int>(kStepFractions.size()) - 1);
        break;
    case HandKey::StepDown:
        m_step = std::max(m_step - 1, 0);
        break;
    case HandKey::Quit:
        break;
    }
}

double KeyboardHand::follow(double handRad, double dtS) const {
    const double maxTurn = m_rateRadPerS * std::max(dtS, 0.0);
    const double moved = handRad + std::clamp(m_targetRad - handRad, -maxTurn, maxTurn);
    return std::clamp(moved, -m_limitRad, m_limitRad);
}

} // namespace cotilt::twin
