// The safety supervisor: one property test over 100,000 random and
// adversarial command sequences, and one test per rule.

#include "cotilt/robot/safety_supervisor.h"
#include "cotilt/robot/ur_state.h"

#include <QtTest>

#include <cmath>
#include <limits>
#include <random>

using namespace cotilt::robot;

namespace {

constexpr int kRunning = 7;
constexpr int kNormal = 1;
constexpr double kPeriod = 0.008; // 125 Hz motion ticks

bool hasEvent(const std::vector<SafetyEvent>& events, SafetyEventType type) {
    for (const auto& e : events) {
        if (e.type == type) {
            return true;
        }
    }
    return false;
}

// A rig whose every input is fresh and whose robot follows the commands
// exactly; tests break one thing at a time.
struct Rig {
    SafetySupervisor sup;
    double t = 0.0;
    SafetyOutput out;
    bool feedRobot = true;
    bool feedMocap = true;
    bool feedAgent = true;
    bool feedPerson = true;
    bool ballTracked = true;
    int robotMode = kRunning;
    int safetyMode = kNormal;
    double agent = 0.0;
    double person = 0.0;

    explicit Rig(const SafetyConfig& c = {})
        : sup(c) {}

    SafetyOutput tick(double dt = kPeriod) {
        if (feedRobot) {
            sup.setRobotState(t, robotMode, safetyMode, out.predictedTilt);
        }
        t += dt;
        if (feedMocap) {
            sup.setMocapFrame(t, ballTracked, true);
        }
        if (feedAgent) {
            sup.setAgentCommand(agent, t);
        }
        if (feedPerson) {
            sup.setPersonCommand(person, t);
        }
        out = sup.update(t);
        return out;
    }
    void run(double seconds) {
        const int n = static_cast<int>(std::lround(seconds / kPeriod));
        for (int i = 0; i < n; ++i) {
            tick();
        }
    }
};

} // namespace

class TestSafetySupervisor : public QObject {
    Q_OBJECT

private slots:
    // Acceptance point 5.
    void neverPassesTiltRateOrAccelerationLimits() {
        std::mt19937_64 rng(20191);
        std::uniform_real_distribution<double> unit(-1.0, 1.0);
        const double nan = std::numeric_limits<double>::quiet_NaN();
        const double inf = std::numeric_limits<double>::infinity();
        long long ticks = 0;
        long long limitedTicks = 0;
        double worstTilt = 0.0;
        for (int seq = 0; seq < 100000; ++seq) {
            SafetyConfig cfg;
            if (seq % 5 == 1) {
                cfg.lowPassTimeConstantS = 0.05;
            }
            if (seq % 7 == 2) {
                cfg.maxAccelRadPerS2 = 20.0; // brakes late: the tilt cap must still hold
                cfg.maxRateRadPerS = 1.0;
            }
            const double limit = cfg.tiltLimitRad - cfg.tiltMarginRad;
            SafetySupervisor sup(cfg);
            double t = 100.0 * (rng() % 1000);
            // The commanded tilt, integrated here from the output independently
            // of the supervisor, as the arm would carry it out (each command
            // held until the next tick or until its dead-man time runs out).
            double tilt[2] = {limit * unit(rng), limit * unit(rng)};
            double rate[2] = {0.0, 0.0};
            const int kind = seq % 10;
            const int length = 10 + static_cast<int>(rng() % 70);
            auto command = [&](int k, int axis) -> double {
                switch (kind) {
                case 0:
                    return 3.0 * unit(rng);
                case 1:
                    return (rng() % 3 == 0) ? nan : unit(rng);
                case 2:
                    return (rng() % 2 ? 1 : -1) * inf;
                case 3:
                    return (rng() % 2 ? 1 : -1) * 1e300;
                case 4:
                    return (k % 2 ? 1.0 : -1.0) * (axis ? 1e9 : 1.0); // flip every tick
                case 5:
                    return axis ? 1.0 : -1.0; // full toward the limits
                case 6:
                    return (k / 30) % 2 ? 1.0 : -1.0; // bang-bang
                case 7:
                    return std::ldexp(unit(rng), static_cast<int>(rng() % 2000) - 1000);
                case 8:
                    return (rng() % 10 == 0) ? -inf : (rng() % 2 ? 1.0 : -1.0);
                default: {
                    const double pool[] = {
                        nan,   inf,    -inf,
                        1e308, -1e308, 0.0,
                        1.0,   -1.0,   std::numeric_limits<double>::denorm_min()};
                    return pool[rng() % 9];
                }
                }
            };
            for (int k = 0; k < length; ++k) {
                // Robot state follows the commanded tilt; now and then it
                // pauses, faults or the e-stop is pressed and released.
                const unsigned event = rng() % 200;
                if (event != 0) {
                    sup.setRobotState(t, kRunning, event == 1 ? 3 : kNormal,
                                      TrayTilt{tilt[0], tilt[1]});
                }
                if (event == 2) {
                    sup.emergencyStop(t, "test");
                }
                if (event == 3) {
                    sup.releaseEmergencyStop(t);
                    sup.acknowledgeRobotFault(t);
                }
                double dt = kPeriod * (0.5 + std::abs(unit(rng)));
                if (rng() % 50 == 0) {
                    dt = 0.05 + 0.2 * std::abs(unit(rng)); // a late tick
                }
                const double before = t;
                t += dt;
                dt = t - before; // the interval the supervisor sees, rounding included
                sup.setMocapFrame(t, rng() % 40 != 0, true);
                sup.setAgentCommand(command(k, 0), t);
                sup.setPersonCommand(command(k, 1), t);
                const SafetyOutput out = sup.update(t);
                const double held = std::min(dt, cfg.commandHoldS);
                const double outRates[2] = {out.rateXRadPerS, out.rateYRadPerS};
                for (int a = 0; a < 2; ++a) {
                    tilt[a] += rate[a] * held;
                    const double previous = dt > cfg.commandHoldS ? 0.0 : rate[a];
                    const double v = outRates[a];
                    if (!std::isfinite(v) || std::abs(v) > cfg.maxRateRadPerS + 1e-12 ||
                        std::abs(v - previous) > cfg.maxAccelRadPerS2 * held + 1e-12) {
                        QFAIL(qPrintable(QString("seq %1 tick %2 axis %3: rate %4 after %5 "
                                                 "(dt %6)")
                                             .arg(seq)
                                             .arg(k)
                                             .arg(a)
                                             .arg(v)
                                             .arg(previous)
                                             .arg(dt)));
                    }
                    if (std::abs(tilt[a]) > limit + 1e-9) {
                        QFAIL(qPrintable(QString("seq %1 tick %2 axis %3: commanded tilt %4 past "
                                                 "%5")
                                             .arg(seq)
                                             .arg(k)
                                             .arg(a)
                                             .arg(tilt[a])
                                             .arg(limit)));
                    }
                    worstTilt = std::max(worstTilt, std::abs(tilt[a]));
                    rate[a] = v;
                }
                limitedTicks += out.halted ? 0 : 1;
                ++ticks;
            }
        }
        qInfo("supervisor property: 100000 sequences, %lld ticks (%lld moving), largest "
              "commanded tilt %.6f rad (limit %.3f - margin %.3f)",
              ticks, limitedTicks, worstTilt, SafetyConfig{}.tiltLimitRad,
              SafetyConfig{}.tiltMarginRad);
        // The adversary did push the tray to the limit (the test can fail).
        QVERIFY(worstTilt > 0.09);
        QVERIFY(limitedTicks > ticks / 4);
    }

    void followsCommandsWhenEverythingIsFresh() {
        Rig rig;
        rig.agent = 0.5;
        rig.person = -0.25;
        rig.run(0.3);
        QVERIFY(!rig.out.halted);
        QCOMPARE(rig.out.rateXRadPerS, 0.5 * 0.3);
        QCOMPARE(rig.out.rateYRadPerS, -0.25 * 0.3);
        const auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::MotionResumed));
    }

    void rampsBetweenAgentSteps() {
        Rig rig;
        rig.agent = -1.0;
        rig.run(0.1);
        QCOMPARE(rig.out.rateXRadPerS, -0.3);
        rig.agent = 1.0;
        rig.tick();
        // One tick later the rate moved by maxAccel·dt only, not the full step.
        QVERIFY(std::abs(rig.out.rateXRadPerS - (-0.3 + 4.0 * kPeriod)) < 1e-12);
        rig.run(0.15);
        QCOMPARE(rig.out.rateXRadPerS, 0.3);
    }

    void brakesBeforeTheTiltLimit() {
        Rig rig;
        rig.agent = 1.0;
        rig.person = -1.0;
        rig.run(3.0);
        const double limit = 0.1 - 0.005;
        QVERIFY(rig.out.predictedTilt.xRad <= limit);
        QVERIFY(rig.out.predictedTilt.xRad > limit - 0.002); // and gets close
        QVERIFY(rig.out.predictedTilt.yRad >= -limit);
        QVERIFY(std::abs(rig.out.rateXRadPerS) < 1e-3);
        const auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::TiltLimit));
        // Away from the limit is still allowed.
        rig.agent = -1.0;
        rig.run(0.2);
        QVERIFY(rig.out.rateXRadPerS < -0.2);
    }

    void badCommandsAreZeroedOrClippedAndReported() {
        Rig rig;
        rig.agent = std::numeric_limits<double>::quiet_NaN();
        rig.person = 1e12;
        rig.run(0.5);
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        QVERIFY(std::abs(rig.out.rateYRadPerS) <= 0.3);
        const auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::NonFiniteCommand));
        QVERIFY(hasEvent(events, SafetyEventType::CommandClipped));
        int nanEvents = 0;
        for (const auto& e : events) {
            nanEvents += e.type == SafetyEventType::NonFiniteCommand;
        }
        QCOMPARE(nanEvents, 1); // reported when it starts, not every tick
    }

    // The axis and the command source are fields of the event (the
    // coalescing keys on them, not on the wording of the detail).
    void eventsCarryTheirAxisAndCommandSource() {
        Rig rig;
        rig.agent = 1.0;                                      // about x, to its limit
        rig.person = std::numeric_limits<double>::infinity(); // non-finite: zero about y
        rig.run(3.0);
        rig.person = -1.0; // about y to its limit, then back off
        rig.run(3.0);
        rig.person = 1.0;
        rig.run(0.5);
        int limitX = 0, limitY = 0, clearedY = 0, personNonFinite = 0;
        for (const auto& e : rig.sup.takeEvents()) {
            QVERIFY(e.rule() == safetyEventName(e.type));
            if (e.type == SafetyEventType::TiltLimit) {
                QVERIFY(e.axis != SafetyAxis::None);
                QVERIFY(e.source == CommandSource::None);
                (e.axis == SafetyAxis::X ? limitX : limitY) += 1;
            } else if (e.type == SafetyEventType::TiltLimitCleared) {
                QVERIFY(e.axis == SafetyAxis::Y);
                ++clearedY;
            } else if (e.type == SafetyEventType::NonFiniteCommand) {
                QVERIFY(e.source == CommandSource::Person);
                QVERIFY(e.axis == SafetyAxis::None);
                ++personNonFinite;
            } else {
                QVERIFY(e.axis == SafetyAxis::None);
            }
        }
        QCOMPARE(limitX, 1);
        QCOMPARE(limitY, 1);
        QCOMPARE(clearedY, 1);
        QCOMPARE(personNonFinite, 1);
        QVERIFY(safetyAxisName(SafetyAxis::X) == std::string("x"));
        QVERIFY(safetyAxisName(SafetyAxis::None) == std::string());
        QVERIFY(commandSourceName(CommandSource::Agent) == std::string("agent"));
    }

    void clippedAgentCommandNamesTheAgent() {
        Rig rig;
        rig.agent = 5.0;
        rig.run(0.1);
        int clipped = 0;
        for (const auto& e : rig.sup.takeEvents()) {
            if (e.type == SafetyEventType::CommandClipped) {
                QVERIFY(e.source == CommandSource::Agent);
                ++clipped;
            }
        }
        QCOMPARE(clipped, 1);
    }

    void staleAgentActionRampsToZero() {
        Rig rig;
        rig.agent = 1.0;
        rig.run(0.3);
        rig.feedAgent = false;
        rig.run(0.49); // within the 0.5 s timeout: keeps moving
        QVERIFY(!rig.out.halted);
        rig.run(0.02);
        QVERIFY(rig.out.halted);
        QVERIFY(!rig.out.hardStop);
        rig.run(0.1);
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        const auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::AgentStale));
        rig.feedAgent = true;
        rig.tick();
        QVERIFY(!rig.out.halted);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MotionResumed));
    }

    // The engine's pause: held, both axes ramp to zero and stay there with
    // no commands for longer than any timeout, without a stale event; the
    // other rules stay active; on release the commands are zero and fresh,
    // and their timeouts count from the release.
    void holdKeepsTheArmStillWithoutCommands() {
        Rig rig;
        rig.agent = 1.0;
        rig.person = -1.0;
        rig.run(0.3);
        QVERIFY(!rig.out.halted);
        (void)rig.sup.takeEvents();
        rig.sup.setHold(true, rig.t);
        QVERIFY(rig.sup.held());
        rig.tick(); // a command still arriving is not obeyed
        QVERIFY(rig.out.halted);
        QVERIFY(!rig.out.hardStop);
        QCOMPARE(rig.out.haltReason, std::string("held (the session is paused)"));
        rig.feedAgent = false;
        rig.feedPerson = false;
        rig.run(0.1); // the ramp: 0.3 rad/s at 4 rad/s² is 75 ms
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        QCOMPARE(rig.out.rateYRadPerS, 0.0);
        rig.run(2.0); // four agent timeouts
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        QCOMPARE(rig.out.rateYRadPerS, 0.0);
        // A mocap dropout past its grace period while held: reported, as always.
        rig.ballTracked = false;
        rig.run(0.4);
        rig.ballTracked = true;
        rig.tick();
        auto events = rig.sup.takeEvents();
        QVERIFY(!hasEvent(events, SafetyEventType::AgentStale));
        QVERIFY(!hasEvent(events, SafetyEventType::PersonStale));
        QVERIFY(hasEvent(events, SafetyEventType::MocapDropout));
        QVERIFY(hasEvent(events, SafetyEventType::MocapDropoutStop));
        // Released: zero and fresh, so no motion and no stale event yet ...
        rig.sup.setHold(false, rig.t);
        QVERIFY(!rig.sup.held());
        rig.run(0.45);
        QVERIFY(!rig.out.halted);
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MotionResumed));
        // ... until the timeout, counted from the release.
        rig.run(0.1);
        QVERIFY(rig.out.halted);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::AgentStale));
        // Commands drive it again (here away from the tilt the tray was held
        // at, near the limit).
        QVERIFY2(rig.out.predictedTilt.xRad > 0.08,
                 qPrintable(QString::number(rig.out.predictedTilt.xRad)));
        rig.agent = -1.0;
        rig.feedAgent = true;
        rig.feedPerson = true;
        rig.run(0.2);
        QVERIFY(!rig.out.halted);
        QCOMPARE(rig.out.rateXRadPerS, -0.3);
    }

    void hardStopsStillFireWhileHeld() {
        Rig rig;
        rig.run(0.2);
        rig.sup.setHold(true, rig.t);
        rig.feedAgent = false;
        rig.feedPerson = false;
        rig.safetyMode = 3; // PROTECTIVE_STOP
        rig.run(0.1);
        QVERIFY(rig.out.hardStop);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::RobotSafetyStop));
        rig.safetyMode = kNormal;
        rig.feedRobot = false;
        rig.run(0.2);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::RobotStateStale));
    }

    // A dropout that outlives the hold is reported again at the release, with
    // a grace period from then.
    void dropoutOutlivingTheHoldGetsANewGracePeriod() {
        Rig rig;
        rig.run(0.2);
        rig.sup.setHold(true, rig.t);
        rig.feedAgent = false;
        rig.feedPerson = false;
        rig.ballTracked = false;
        rig.run(1.0);
        (void)rig.sup.takeEvents();
        rig.sup.setHold(false, rig.t);
        rig.feedAgent = true;
        rig.feedPerson = true;
        rig.run(0.1);
        QVERIFY(!rig.out.halted); // inside the new grace period
        auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::MocapDropout));
        QVERIFY(!hasEvent(events, SafetyEventType::MocapDropoutStop));
        rig.run(0.2);
        QVERIFY(rig.out.halted);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MocapDropoutStop));
    }

    void staleRobotStateStopsHard() {
        Rig rig;
        rig.agent = 1.0;
        rig.run(0.2);
        rig.feedRobot = false;
        rig.run(0.2);
        QVERIFY(rig.out.hardStop);
        QCOMPARE(rig.out.haltReason, std::string("robot state stale"));
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::RobotStateStale));
    }

    void movesOnlyWhileRunningAndNormal() {
        Rig rig;
        rig.agent = 1.0;
        rig.robotMode = 5; // IDLE
        rig.run(0.2);
        QVERIFY(rig.out.hardStop);
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::RobotNotRunning));
        rig.robotMode = kRunning;
        rig.run(0.2);
        QVERIFY(!rig.out.halted);

        // A protective stop latches, even after the robot reports NORMAL again.
        rig.safetyMode = 3;
        rig.tick();
        QVERIFY(rig.out.hardStop);
        const auto events = rig.sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::RobotSafetyStop));
        std::string why;
        QVERIFY(!rig.sup.acknowledgeRobotFault(rig.t, &why));
        QVERIFY2(why.find("PROTECTIVE_STOP") != std::string::npos, why.c_str());
        rig.safetyMode = kNormal;
        rig.run(0.2);
        QVERIFY(rig.out.hardStop);
        QVERIFY(rig.sup.acknowledgeRobotFault(rig.t));
        rig.tick();
        QVERIFY(!rig.out.halted);
    }

    void emergencyStopLatchesUntilReleased() {
        Rig rig;
        rig.agent = 1.0;
        rig.run(0.3);
        rig.sup.emergencyStop(rig.t, "GUI stop button");
        rig.tick();
        QVERIFY(rig.out.hardStop);
        QVERIFY(rig.out.haltReason.find("GUI stop button") != std::string::npos);
        // stopl decelerates at maxAccel: the reported rate follows it down.
        QVERIFY(rig.out.rateXRadPerS < 0.3);
        rig.run(1.0);
        QVERIFY(rig.out.hardStop);
        QCOMPARE(rig.out.rateXRadPerS, 0.0);
        const auto events = rig.sup.takeEvents();
        int estops = 0;
        for (const auto& e : events) {
            estops += e.type == SafetyEventType::EmergencyStop;
        }
        QCOMPARE(estops, 1);
        rig.sup.releaseEmergencyStop(rig.t);
        rig.tick();
        QVERIFY(!rig.out.halted);
    }

    void mocapDropoutHoldsForTheGracePeriodThenStops() {
        Rig rig;
        rig.agent = 0.5;
        rig.run(0.3);
        rig.ballTracked = false;
        rig.run(0.2); // inside the 0.25 s grace period
        QVERIFY(!rig.out.halted);
        QCOMPARE(rig.out.rateXRadPerS, 0.15);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MocapDropout));
        rig.run(0.1);
        QVERIFY(rig.out.halted);
        QCOMPARE(rig.out.haltReason, std::string("mocap dropout"));
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MocapDropoutStop));
        rig.ballTracked = true;
        rig.tick();
        QVERIFY(!rig.out.halted);
    }

    void staleMocapHalts() {
        Rig rig;
        rig.agent = 0.5;
        rig.run(0.3);
        rig.feedMocap = false;
        rig.run(0.15);
        QVERIFY(rig.out.halted);
        QVERIFY(!rig.out.hardStop);
        QVERIFY(hasEvent(rig.sup.takeEvents(), SafetyEventType::MocapStale));
    }

    void lateTickRestartsFromRest() {
        Rig rig;
        rig.agent = 1.0;
        rig.run(0.3);
        QCOMPARE(rig.out.rateXRadPerS, 0.3);
        // The loop stalled for 80 ms: the arm's dead-man timer (12 ms) stopped it.
        rig.tick(0.08);
        QVERIFY(std::abs(rig.out.rateXRadPerS - 4.0 * 0.012) < 1e-12);
    }

    void refusesToMoveOnAnImplausibleTilt() {
        SafetySupervisor sup;
        sup.setRobotState(0.0, kRunning, kNormal, TrayTilt{3.1, 0.0}); // tray upside down
        sup.setMocapFrame(0.0, true, true);
        sup.setAgentCommand(-1.0, 0.0); // "back toward level" would swing the arm half a turn
        sup.setPersonCommand(0.0, 0.0);
        sup.update(0.0);
        const SafetyOutput out = sup.update(0.008);
        QVERIFY(out.hardStop);
        QCOMPARE(out.rateXRadPerS, 0.0);
        const auto events = sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::TiltImplausible));
        bool named = false;
        for (const auto& e : events) {
            named |= e.type == SafetyEventType::TiltImplausible &&
                     e.detail.find("calibration") != std::string::npos;
        }
        QVERIFY(named);
    }

    void rejectsABadConfiguration() {
        SafetyConfig bad;
        bad.tiltMarginRad = 0.2; // wider than the limit
        QVERIFY(!bad.validate().empty());
        SafetySupervisor sup(bad);
        QCOMPARE(sup.config().tiltMarginRad, SafetyConfig{}.tiltMarginRad);
        const auto events = sup.takeEvents();
        QVERIFY(hasEvent(events, SafetyEventType::BadInput));
        QVERIFY(events.front().detail.find("tiltMarginRad") != std::string::npos);
    }
};

QTEST_GUILESS_MAIN(TestSafetySupervisor)
#include "test_safety_supervisor.moc"
