#include "cotilt/robot/safety_event_coalescer.h"

#include <cstdio>

namespace cotilt::robot {

namespace {

// "rule qualifier", or the rule alone when there is no qualifier.
std::string qualified(const std::string& rule, const std::string& qualifier) {
    return qualifier.empty() ? rule : rule + " " + qualifier;
}

} // namespace

std::string SafetyEventCoalescer::keyOf(const SafetyEvent& e) {
    switch (e.type) {
    case SafetyEventType::TiltLimit:
    case SafetyEventType::TiltLimitCleared:
        return qualified(safetyEventName(SafetyEventType::TiltLimit), safetyAxisName(e.axis));
    case SafetyEventType::CommandClipped:
    case SafetyEventType::NonFiniteCommand:
        return qualified(e.rule(), commandSourceName(e.source));
    case SafetyEventType::MocapDropout:
    case SafetyEventType::MocapTrackingRestored:
        return safetyEventName(SafetyEventType::MocapDropout);
    case SafetyEventType::ConnectionLost:
    case SafetyEventType::BadInput:
        return e.rule();
    default:
        return {};
    }
}

void SafetyEventCoalescer::add(const SafetyEvent& e) {
    switch (e.type) {
    case SafetyEventType::TiltLimit:
        begin("safety-clamp", "safety-clamp-end", e, false);
        break;
    case SafetyEventType::CommandClipped:
    case SafetyEventType::NonFiniteCommand:
        begin("safety-clamp", {}, e, true);
        break;
    case SafetyEventType::MocapDropout:
        begin("mocap-dropout", "mocap-dropout-end", e, false);
        break;
    case SafetyEventType::ConnectionLost:
        begin("link-lost", {}, e, true);
        break;
    case SafetyEventType::BadInput:
        begin("safety-input", {}, e, true);
        break;
    case SafetyEventType::TiltLimitCleared:
    case SafetyEventType::MocapTrackingRestored:
        end(e);
        break;
    case SafetyEventType::EmergencyStopReleased:
    case SafetyEventType::RobotFaultAcknowledged:
        queue("safety-release", e.rule() + ": " + e.detail, e.timeS);
        break;
    case SafetyEventType::MotionResumed:
        resume(e);
        break;
    default:
        // The rest of the rules that end an episode (a lost link is one too,
        // but has its own interval above).
        if (safetyEventEndsEpisode(e.type)) {
            halt(e);
        }
        break;
    }
}

void SafetyEventCoalescer::halt(const SafetyEvent& e) {
    if (!m_motionSeen) {
        return; // a new environment's state before anything moved
    }
    if (!m_halted) {
        m_halted = true;
        m_haltedSinceS = e.timeS;
    }
    queue("safety-halt", e.rule() + ": " + e.detail, e.timeS);
}

void SafetyEventCoalescer::resume(const SafetyEvent& e) {
    if (!m_motionSeen) {
        m_motionSeen = true; // the start-up halts are over
    } else if (m_halted) {
        char held[64];
        std::snprintf(held, sizeof held, " after %.3f s halted", e.timeS - m_haltedSinceS);
        queue("safety-resume", e.rule() + ": " + e.detail + held, e.timeS);
    }
    m_halted = false;
}

void SafetyEventCoalescer::queue(const std::string& type, const std::string& text, double timeS) {
    if (m_rows.size() >= kMaxRows) {
        m_rows.erase(m_rows.begin());
    }
    char clock[48];
    std::snprintf(clock, sizeof clock, " [rig t=%.3f s]", timeS);
    m_rows.push_back({type, text + clock, timeS});
}

void SafetyEventCoalescer::begin(const std::string& type, const std::string& endType,
                                 const SafetyEvent& e, bool oneShot) {
    const std::string key = keyOf(e);
    for (Open& o : m_open) {
        if (o.key == key) {
            // Again before the window closed it: one intervention, counted.
            ++o.onsets;
            o.active = !oneShot;
            if (oneShot) {
                o.offAtS = e.timeS;
            }
            return;
        }
    }
    queue(type, e.rule() + ": " + e.detail, e.timeS);
    Open o;
    o.key = key;
    o.type = type;
    o.endType = endType;
    o.sinceS = e.timeS;
    o.offAtS = e.timeS;
    o.active = !oneShot;
    o.onsets = 1;
    m_open.push_back(std::move(o));
}

void SafetyEventCoalescer::end(const SafetyEvent& e) {
    const std::string key = keyOf(e);
    for (Open& o : m_open) {
        if (o.key == key && o.active) {
            o.active = false;
            o.offAtS = e.timeS;
            o.endDetail = e.detail;
        }
    }
}

void SafetyEventCoalescer::flush(double nowS, bool force) {
    for (auto it = m_open.begin(); it != m_open.end();) {
        if (it->active || (!force && nowS - it->offAtS < kWindowS)) {
            ++it;
            continue;
        }
        char span[96];
        std::snprintf(span, sizeof span, "%d onset%s in %.3f s", it->onsets,
                      it->onsets == 1 ? "" : "s", it->offAtS - it->sinceS);
        if (!it->endType.empty()) {
            queue(it->endType, it->key + ": " + it->endDetail + " (" + span + ")", it->offAtS);
        } else if (it->onsets > 1) {
            queue(it->type, it->key + ": repeated, " + span + " (coalesced)", it->offAtS);
        }
        it = m_open.erase(it);
    }
}

std::vector<sim::WorldEvent> SafetyEventCoalescer::take() {
    std::vector<sim::WorldEvent> out;
    out.swap(m_rows);
    return out;
}

} // namespace cotilt::robot
