// SafetyEventCoalescer: SafetyEvents in, the study's rows out, with made-up
// events and times (no rig, no clock).

#include "cotilt/robot/safety_event_coalescer.h"

#include <QtTest>

#include <algorithm>
#include <string>
#include <vector>

using namespace cotilt::robot;

namespace {

SafetyEvent clamp(double t, SafetyAxis axis, const std::string& detail = "at the limit") {
    return {SafetyEventType::TiltLimit, t, detail, axis, CommandSource::None};
}
SafetyEvent cleared(double t, SafetyAxis axis, const std::string& detail = "no longer reduced") {
    return {SafetyEventType::TiltLimitCleared, t, detail, axis, CommandSource::None};
}
SafetyEvent safetyEvent(SafetyEventType type, double t, const std::string& detail = "d",
                        CommandSource source = CommandSource::None) {
    return {type, t, detail, SafetyAxis::None, source};
}

QStringList types(const std::vector<cotilt::sim::WorldEvent>& rows) {
    QStringList out;
    for (const auto& r : rows) {
        out.push_back(QString::fromStdString(r.type));
    }
    return out;
}

QString qs(const std::string& s) {
    return QString::fromStdString(s);
}

// A coalescer past the start-up halts (motion allowed once).
SafetyEventCoalescer started() {
    SafetyEventCoalescer c;
    c.add(safetyEvent(SafetyEventType::MotionResumed, 0.0));
    return c;
}

} // namespace

class TestSafetyEventCoalescer : public QObject {
    Q_OBJECT

private slots:
    // The one list of rules that end an episode, pinned, and the coalescer
    // halting on exactly those (a lost link has its own "link-lost" row).
    void theRulesThatEndAnEpisodeAreOneListAndTheCoalescerHaltsOnThem() {
        using T = SafetyEventType;
        const std::vector<T> ending{T::AgentStale,       T::PersonStale,     T::MocapStale,
                                    T::MocapDropoutStop, T::RobotStateStale, T::RobotNotRunning,
                                    T::RobotSafetyStop,  T::EmergencyStop,   T::TiltImplausible,
                                    T::ConnectionLost};
        for (int i = 0; i <= int(T::MocapTrackingRestored); ++i) {
            const T t = T(i);
            const bool expected = std::find(ending.begin(), ending.end(), t) != ending.end();
            QVERIFY2(safetyEventEndsEpisode(t) == expected, safetyEventName(t).c_str());

            SafetyEventCoalescer c;
            c.add(safetyEvent(T::MotionResumed, 0.0)); // motion seen: halts count
            c.take();
            c.add(safetyEvent(t, 1.0));
            c.flush(1.0, false);
            const QStringList rows = types(c.take());
            const bool halted = rows.contains("safety-halt");
            QVERIFY2(halted == (expected && t != T::ConnectionLost), safetyEventName(t).c_str());
            if (t == T::ConnectionLost) {
                QCOMPARE(rows, QStringList{"link-lost"});
            }
        }
    }

    void aClampIsARowWhenItBeginsAndWhenItHasStayedOff() {
        SafetyEventCoalescer c;
        c.add(clamp(1.0, SafetyAxis::X, "tilt about x at 0.0950 rad"));
        auto rows = c.take();
        QCOMPARE(rows.size(), std::size_t(1));
        QCOMPARE(qs(rows[0].type), QString("safety-clamp"));
        QCOMPARE(qs(rows[0].detail),
                 QString("tilt_limit: tilt about x at 0.0950 rad [rig t=1.000 s]"));
        QCOMPARE(rows[0].timeS, 1.0);

        c.add(cleared(1.25, SafetyAxis::X, "tilt about x: no longer reduced"));
        c.flush(1.5, false); // off for 0.25 s: still within the window
        QVERIFY(c.take().empty());
        QCOMPARE(c.openCount(), std::size_t(1));
        c.flush(1.75, false); // off for exactly the window
        rows = c.take();
        QCOMPARE(rows.size(), std::size_t(1));
        QCOMPARE(qs(rows[0].type), QString("safety-clamp-end"));
        QCOMPARE(qs(rows[0].detail), QString("tilt_limit x: tilt about x: no longer reduced "
                                             "(1 onset in 0.250 s) [rig t=1.250 s]"));
        QCOMPARE(rows[0].timeS, 1.25); // when it ended, not when it was flushed
        QCOMPARE(c.openCount(), std::size_t(0));
    }

    void repeatedClampsOnOneAxisWithinTheWindowCoalesce() {
        SafetyEventCoalescer c;
        c.add(clamp(2.0, SafetyAxis::Y));
        c.add(cleared(2.1, SafetyAxis::Y));
        c.flush(2.2, false);
        c.add(clamp(2.3, SafetyAxis::Y));
        c.add(cleared(2.4, SafetyAxis::Y));
        c.add(clamp(2.5, SafetyAxis::Y));
        c.flush(2.6, false); // active again: stays open
        c.add(cleared(3.0, SafetyAxis::Y, "last"));
        c.flush(3.4, false);
        QCOMPARE(types(c.take()), (QStringList{"safety-clamp"})); // one begin row
        c.flush(3.5, false);
        const auto rows = c.take();
        QCOMPARE(rows.size(), std::size_t(1));
        QCOMPARE(qs(rows[0].type), QString("safety-clamp-end"));
        // First onset 2.0, last end 3.0.
        QCOMPARE(qs(rows[0].detail),
                 QString("tilt_limit y: last (3 onsets in 1.000 s) [rig t=3.000 s]"));
        QCOMPARE(rows[0].timeS, 3.0);
    }

    void clampsOnDifferentAxesDoNotCoalesce() {
        SafetyEventCoalescer c;
        c.add(clamp(1.0, SafetyAxis::X));
        c.add(clamp(1.1, SafetyAxis::Y));
        QCOMPARE(c.openCount(), std::size_t(2));
        c.add(cleared(1.2, SafetyAxis::Y));
        c.add(cleared(1.3, SafetyAxis::X));
        c.flush(2.0, false);
        const auto rows = c.take();
        QCOMPARE(types(rows), (QStringList{"safety-clamp", "safety-clamp", "safety-clamp-end",
                                           "safety-clamp-end"}));
        QVERIFY(QString::fromStdString(rows[2].detail).startsWith("tilt_limit x: "));
        QVERIFY(QString::fromStdString(rows[2].detail).contains("(1 onset in 0.300 s)"));
        QVERIFY(QString::fromStdString(rows[3].detail).startsWith("tilt_limit y: "));
        QVERIFY(QString::fromStdString(rows[3].detail).contains("(1 onset in 0.100 s)"));
    }

    // The key comes from the event's axis field, not from its words.
    void theAxisFieldDecidesNotTheDetail() {
        SafetyEventCoalescer c;
        c.add(clamp(1.0, SafetyAxis::X, "tilt about y, reworded"));
        c.add(clamp(1.1, SafetyAxis::Y, "tilt about y, reworded"));
        QCOMPARE(c.openCount(), std::size_t(2));
        QCOMPARE(qs(SafetyEventCoalescer::keyOf(clamp(0, SafetyAxis::X, "anything"))),
                 QString("tilt_limit x"));
        QCOMPARE(qs(SafetyEventCoalescer::keyOf(cleared(0, SafetyAxis::Y, "anything"))),
                 QString("tilt_limit y"));
    }

    void aClampStillActiveIsNeverFlushed() {
        SafetyEventCoalescer c;
        c.add(clamp(1.0, SafetyAxis::X));
        c.flush(100.0, true);
        QCOMPARE(types(c.take()), (QStringList{"safety-clamp"}));
        QCOMPARE(c.openCount(), std::size_t(1));
    }

    void aForcedFlushReportsWhatHasEndedAtOnce() {
        SafetyEventCoalescer c;
        c.add(clamp(1.0, SafetyAxis::X));
        c.add(cleared(1.1, SafetyAxis::X));
        c.flush(1.2, true);
        QCOMPARE(types(c.take()), (QStringList{"safety-clamp", "safety-clamp-end"}));
    }

    void oneShotRepeatsBecomeOneSummaryRowPerSource() {
        SafetyEventCoalescer c;
        const auto clipped = [](double t, CommandSource s) {
            return safetyEvent(SafetyEventType::CommandClipped, t, "command 3 clipped", s);
        };
        c.add(clipped(1.0, CommandSource::Agent));
        c.add(clipped(1.1, CommandSource::Person));
        c.add(clipped(1.2, CommandSource::Agent));
        c.add(clipped(1.4, CommandSource::Agent));
        c.flush(1.5, false); // the agent's last onset 0.1 s ago; the person's 0.4 s
        auto rows = c.take();
        QCOMPARE(types(rows), (QStringList{"safety-clamp", "safety-clamp"}));
        QCOMPARE(qs(rows[0].detail), QString("command_clipped: command 3 clipped [rig t=1.000 s]"));
        c.flush(1.6, false); // the person's: one onset, nothing more
        QVERIFY(c.take().empty());
        QCOMPARE(c.openCount(), std::size_t(1));
        c.flush(1.9, false);
        rows = c.take();
        QCOMPARE(rows.size(), std::size_t(1));
        QCOMPARE(qs(rows[0].type), QString("safety-clamp"));
        QCOMPARE(qs(rows[0].detail), QString("command_clipped agent: repeated, 3 onsets in 0.400 s "
                                             "(coalesced) [rig t=1.400 s]"));
        QCOMPARE(rows[0].timeS, 1.4);
        QCOMPARE(qs(SafetyEventCoalescer::keyOf(safetyEvent(SafetyEventType::NonFiniteCommand, 0,
                                                            "x", CommandSource::Person))),
                 QString("non_finite_command person"));
    }

    void linksAndBadInputAreCoalescedByRule() {
        SafetyEventCoalescer c;
        c.add(safetyEvent(SafetyEventType::ConnectionLost, 1.0, "state stream"));
        c.add(safetyEvent(SafetyEventType::ConnectionLost, 1.1, "script port"));
        c.add(safetyEvent(SafetyEventType::BadInput, 1.2, "nan time"));
        c.flush(5.0, false);
        const auto rows = c.take();
        QCOMPARE(types(rows), (QStringList{"link-lost", "safety-input", "link-lost"}));
        QCOMPARE(qs(rows[2].detail), QString("connection_lost: repeated, 2 onsets in 0.100 s "
                                             "(coalesced) [rig t=1.100 s]"));
    }

    void aDropoutEndsWithItsRestoredDetail() {
        SafetyEventCoalescer c;
        c.add(safetyEvent(SafetyEventType::MocapDropout, 1.0, "ball not tracked"));
        c.add(safetyEvent(SafetyEventType::MocapTrackingRestored, 1.2, "tracked again, bridged"));
        c.flush(2.0, false);
        const auto rows = c.take();
        QCOMPARE(types(rows), (QStringList{"mocap-dropout", "mocap-dropout-end"}));
        QCOMPARE(qs(rows[0].detail), QString("mocap_dropout: ball not tracked [rig t=1.000 s]"));
        QCOMPARE(qs(rows[1].detail), QString("mocap_dropout: tracked again, bridged (1 onset in "
                                             "0.200 s) [rig t=1.200 s]"));
    }

    void startUpHaltsAreNotRows() {
        SafetyEventCoalescer c;
        c.add(safetyEvent(SafetyEventType::AgentStale, 0.1, "no agent action yet"));
        c.add(safetyEvent(SafetyEventType::MocapStale, 0.1, "no mocap frame yet"));
        QVERIFY(!c.motionSeen());
        c.add(safetyEvent(SafetyEventType::MotionResumed, 0.3, "all inputs fresh"));
        QVERIFY(c.motionSeen());
        QVERIFY(c.take().empty()); // the first resume marks the start-up over
    }

    void aHaltAndItsResumeAreRowsWithTheTimeHalted() {
        SafetyEventCoalescer c = started();
        c.add(safetyEvent(SafetyEventType::AgentStale, 2.0, "last agent action 0.6 s old"));
        c.add(safetyEvent(SafetyEventType::MocapStale, 2.5, "no mocap frame"));
        c.add(safetyEvent(SafetyEventType::MotionResumed, 3.25, "all inputs fresh"));
        c.add(safetyEvent(SafetyEventType::MotionResumed, 4.0, "again, with no halt before"));
        const auto rows = c.take();
        QCOMPARE(types(rows), (QStringList{"safety-halt", "safety-halt", "safety-resume"}));
        QCOMPARE(qs(rows[0].detail),
                 QString("agent_stale: last agent action 0.6 s old [rig t=2.000 s]"));
        QCOMPARE(qs(rows[2].detail), QString("motion_resumed: all inputs fresh after 1.250 s "
                                             "halted [rig t=3.250 s]"));
    }

    void releasesAreRowsAtOnce() {
        SafetyEventCoalescer c;
        c.add(safetyEvent(SafetyEventType::EmergencyStopReleased, 1.0, "emergency stop released"));
        c.add(safetyEvent(SafetyEventType::RobotFaultAcknowledged, 2.0, "acknowledged"));
        QCOMPARE(types(c.take()), (QStringList{"safety-release", "safety-release"}));
    }

    void takeDrainsAndKeepsOrder() {
        SafetyEventCoalescer c = started();
        c.add(clamp(1.0, SafetyAxis::X));
        c.add(safetyEvent(SafetyEventType::EmergencyStop, 1.5, "experimenter"));
        QCOMPARE(types(c.take()), (QStringList{"safety-clamp", "safety-halt"}));
        QVERIFY(c.take().empty());
    }

    void keepsTheNewestRowsWhenNeverTaken() {
        SafetyEventCoalescer c;
        const std::size_t n = SafetyEventCoalescer::kMaxRows + 5;
        for (std::size_t i = 0; i < n; ++i) {
            c.add(safetyEvent(SafetyEventType::EmergencyStopReleased, static_cast<double>(i)));
        }
        const auto rows = c.take();
        QCOMPARE(rows.size(), SafetyEventCoalescer::kMaxRows);
        QCOMPARE(rows.front().timeS, 5.0);
        QCOMPARE(rows.back().timeS, static_cast<double>(n - 1));
    }
};

QTEST_GUILESS_MAIN(TestSafetyEventCoalescer)
#include "test_safety_event_coalescer.moc"
