// Issue 2, point 3: the tilt never exceeds the limit under any command
// sequence, NaN and ±inf included (treated as zero and counted); and the
// actuation does what the layout says (rate × max rate through the lag; a
// command pushing past the limit is zeroed).

#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <cmath>
#include <limits>
#include <random>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;

class TestSimTiltLimit : public QObject {
    Q_OBJECT

private slots:
    void tiltNeverExceedsLimitUnderHostileCommands() {
        const Layout layout = shipped("paper");
        const double lim = layout.tiltLimitRad;
        TrayWorld world(layout, 3);
        double worst = 0.0;
        world.setSubstepObserver([&](const SubstepState& s) {
            worst = std::max({worst, std::abs(s.tiltXRad), std::abs(s.tiltYRad)});
        });

        const double nan = std::numeric_limits<double>::quiet_NaN();
        const double inf = std::numeric_limits<double>::infinity();
        const double hostile[] = {nan, inf, -inf, 1e300, -1e300, 1.0, -1.0, 0.0, 5.0, -0.3};
        std::mt19937_64 pick(11);
        long long injected = 0;
        for (int episode = 0; episode < 20; ++episode) {
            world.reset();
            for (int k = 0; k < 200; ++k) {
                // Runs of the same command, so the tray is driven into the limits.
                const double cx = hostile[(pick() >> 8) % 10];
                const double cy = hostile[(pick() >> 8) % 10];
                const int run = 1 + static_cast<int>(pick() % 8);
                for (int j = 0; j < run; ++j) {
                    const StepResult r = world.step(cx, cy);
                    const int expect = (std::isfinite(cx) ? 0 : 1) + (std::isfinite(cy) ? 0 : 1);
                    QCOMPARE(r.nonFiniteCommands, expect);
                    injected += expect;
                    QVERIFY(std::isfinite(r.observation.ballX) &&
                            std::isfinite(r.observation.tiltY));
                }
            }
        }
        qInfo("deepest tilt %.6f rad (limit %.3f), %lld non-finite commands counted", worst, lim,
              world.nonFiniteCommandsTotal());
        QVERIFY(worst <= lim);
        QVERIFY(worst > lim - 1e-9); // the limits were reached
        QVERIFY(injected > 1000);
        QCOMPARE(world.nonFiniteCommandsTotal(), injected);
        QVERIFY(world.limitHitsTotal() > 100);
    }

    void nonFiniteCommandActsAsZero() {
        const Layout layout = shipped("paper");
        TrayWorld a(layout, 4), b(layout, 4);
        a.reset(ResetOptions{0.05, -0.05});
        b.reset(ResetOptions{0.05, -0.05});
        a.step(1.0, -1.0); // get the lagged rates moving
        b.step(1.0, -1.0);
        const double nan = std::numeric_limits<double>::quiet_NaN();
        for (double bad : {nan, std::numeric_limits<double>::infinity(), -nan}) {
            const StepResult ra = a.step(bad, bad);
            const StepResult rb = b.step(0.0, 0.0);
            QCOMPARE(ra.nonFiniteCommands, 2);
            QCOMPARE(rb.nonFiniteCommands, 0);
            QCOMPARE(a.tiltXRad(), b.tiltXRad());
            QCOMPARE(a.tiltYRad(), b.tiltYRad());
            QCOMPARE(a.ballPosition().x, b.ballPosition().x);
            QCOMPARE(a.ballPosition().y, b.ballPosition().y);
            QCOMPARE(a.rateCommandX(), 0.0);
        }
        QCOMPARE(a.nonFiniteCommandsTotal(), 6LL);
    }

    void rateCommandThroughFirstOrderLag() {
        const Layout layout = shipped("paper"); // max rate 0.2 rad/s, lag 0.05 s
        TrayWorld world(layout, 1);
        world.resetAt(layout.start.centre);
        world.step(0.5, -1.0);
        // tilt(T) = c·R·(T − τ(1 − e^(−T/τ))) for a step command c from rest.
        const double R = layout.maxTiltRateRadPerS, tau = layout.actuationLagS, T = layout.periodS;
        const double ideal = R * (T - tau * (1 - std::exp(-T / tau)));
        qInfo("after one period: tilt (%.5f, %.5f), continuous-time lag model %.5f",
              world.tiltXRad(), world.tiltYRad(), ideal);
        QVERIFY(std::abs(world.tiltXRad() - 0.5 * ideal) < 0.02 * 0.5 * ideal);
        QVERIFY(std::abs(world.tiltYRad() + ideal) < 0.02 * ideal);
        QVERIFY(std::abs(world.tiltRateYRadPerS() + R) < 0.03 * R); // the rate has nearly caught up
        // A command beyond ±1 asks for no more than the maximum rate.
        TrayWorld clamped(layout, 1);
        clamped.resetAt(layout.start.centre);
        clamped.step(0.0, -40.0);
        QCOMPARE(clamped.tiltYRad(), world.tiltYRad());
    }

    void commandPushingPastLimitIsZeroedAndReversible() {
        const Layout layout = shipped("paper");
        TrayWorld world(layout, 1);
        world.resetAt(layout.start.centre);
        bool flagged = false;
        for (int k = 0; k < 10; ++k)
            flagged = world.step(1.0, 0.0).limitX || flagged;
        QVERIFY(flagged);
        QCOMPARE(world.tiltXRad(), layout.tiltLimitRad);
        QCOMPARE(world.tiltRateXRadPerS(), 0.0);
        const StepResult held = world.step(1.0, 0.0);
        QVERIFY(held.limitX);
        QVERIFY(!held.limitY);
        // Commanding away from the limit is obeyed at once, and is not a limit event.
        const StepResult back = world.step(-1.0, 0.0);
        QVERIFY(!back.limitX);
        QVERIFY(world.tiltXRad() < layout.tiltLimitRad - 0.02);
    }

    void resetRefusesTiltsBeyondLimit() {
        const Layout layout = shipped("paper");
        TrayWorld world(layout, 1);
        QVERIFY_THROWS_EXCEPTION(std::invalid_argument, world.reset(ResetOptions{0.2, 0.0}));
        QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                                 world.reset(ResetOptions{0.0, std::nan("")}));
        const Observation o = world.reset(ResetOptions{-0.1, 0.1});
        QCOMPARE(o.tiltX, -0.1);
        QCOMPARE(o.tiltY, 0.1);
    }
};

QTEST_GUILESS_MAIN(TestSimTiltLimit)
#include "test_sim_tilt_limit.moc"
