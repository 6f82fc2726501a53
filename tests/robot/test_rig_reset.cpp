// RigResetProcedure: the rig's reset as a pure unit, driven here by the
// Box2D tray (sim::TrayWorld) standing in for the arm and mocap, and by
// scripted samples for each step and failure on its own.

#include "cotilt/robot/rig_reset.h"
#include "cotilt/sim/tray_world.h"

#include <QtTest>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

using namespace cotilt;
using namespace cotilt::robot;
using Phase = RigResetProcedure::Phase;

namespace {

sim::Layout paper() {
    return sim::loadShippedLayout("paper", COTILT_RESOURCES_DIR);
}

// A ball that does not move, at p, seen in a new frame every `dt` from t0.
struct StillBall {
    sim::Vec2 p;
    double tiltX = 0.0;
    double tiltY = 0.0;
    double t = 0.0;
    std::int32_t frame = 0;

    RigResetSample next(double dt) {
        t += dt;
        RigResetSample s;
        s.timeS = t;
        s.frameNumber = ++frame;
        s.ballTracked = true;
        s.ballTimeS = t;
        s.ballX = p.x;
        s.ballY = p.y;
        s.tiltXRad = tiltX;
        s.tiltYRad = tiltY;
        return s;
    }
};

QString name(Phase p) {
    return QString::fromStdString(RigResetProcedure::phaseName(p));
}

} // namespace

class TestRigReset : public QObject {
    Q_OBJECT

private slots:
    // The steps in order on a simulated tray: from the goal, the ball is
    // rolled back to the start region, then the tray goes to the start tilts.
    void placesTheBallThenTiltsThenIsDone() {
        sim::Layout layout = paper();
        layout.periodS = 0.0125; // one poll per world step (3 sub-steps at 240 Hz)
        sim::TrayWorld world(layout, 7);
        world.resetAt(layout.goal.centre);
        std::mt19937_64 rng(42);
        const sim::Vec2 target = RigResetProcedure::drawTarget(layout, rng);
        const sim::ResetOptions start{0.02, -0.01};
        RigResetSettings settings;
        RigResetProcedure reset(layout, settings, target, start, 0.0, world.lastObservation());

        QStringList phases{name(reset.phase())};
        RigResetProcedure::Commands last;
        double worstTilt = 0.0;
        double t = 0.0;
        for (int i = 0; i < 4000 && !reset.finished(); ++i) {
            RigResetSample s;
            s.timeS = t;
            s.frameNumber = i;
            s.ballTracked = true;
            s.ballTimeS = t;
            s.ballX = world.ballPosition().x;
            s.ballY = world.ballPosition().y;
            s.tiltXRad = world.tiltXRad();
            s.tiltYRad = world.tiltYRad();
            last = reset.update(s);
            if (name(reset.phase()) != phases.back()) {
                phases.push_back(name(reset.phase()));
            }
            world.step(last.agent, last.person);
            worstTilt =
                std::max({worstTilt, std::abs(world.tiltXRad()), std::abs(world.tiltYRad())});
            t += layout.periodS;
        }
        qInfo("reset took %.2f s of tray time, largest tilt %.4f rad", t, worstTilt);
        QCOMPARE(phases, (QStringList{"placing", "tilting", "done"}));
        QVERIFY(reset.failure().empty());
        QCOMPARE(last.agent, 0.0); // Done: the commands are zero
        QCOMPARE(last.person, 0.0);
        const sim::Observation& o = reset.observation();
        QVERIFY(std::abs(o.ballX - layout.start.centre.x) <=
                layout.start.halfExtents.x + settings.startToleranceM);
        QVERIFY(std::abs(o.ballY - layout.start.centre.y) <=
                layout.start.halfExtents.y + settings.startToleranceM);
        QVERIFY(std::abs(o.tiltX - start.tiltXRad) <= settings.startTiltToleranceRad);
        QVERIFY(std::abs(o.tiltY - start.tiltYRad) <= settings.startTiltToleranceRad);
        // The reset never tilts the tray past its own limit.
        QVERIFY(worstTilt <= settings.tiltRad + 0.002);
    }

    void theRouteRunsFromTheGoalBackToTheTarget() {
        const sim::Layout layout = paper();
        std::mt19937_64 rng(3);
        std::mt19937_64 same(3);
        const sim::Vec2 target = RigResetProcedure::drawTarget(layout, rng);
        std::uniform_real_distribution<double> u(-1.0, 1.0);
        const double x = layout.start.centre.x + u(same) * layout.start.halfExtents.x;
        const double y = layout.start.centre.y + u(same) * layout.start.halfExtents.y;
        QCOMPARE(target.x, x); // x is drawn first, then y
        QCOMPARE(target.y, y);
        QCOMPARE(rng(), same()); // two draws, no more
        RigResetProcedure reset(layout, {}, target, {}, 0.0, {});
        const auto& route = reset.route();
        QCOMPARE(route.size(), layout.path.size() + 1);
        QCOMPARE(route.front().x, layout.path.back().x);
        QCOMPARE(route.front().y, layout.path.back().y);
        QCOMPARE(route.back().x, target.x);
        QCOMPARE(route.back().y, target.y);
        QCOMPARE(name(reset.phase()), name(Phase::Placing));
    }

    // A ball at rest in the start region is placed only once 0.08 s of its
    // track is in the velocity window; then, already at the start tilts, done.
    void placedOnlyOnAFullVelocityWindow() {
        const sim::Layout layout = paper();
        RigResetProcedure reset(layout, {}, layout.start.centre, {}, 0.0, {});
        StillBall ball{layout.start.centre};
        for (int i = 0; i < 3; ++i) { // frames at 0.03, 0.06, 0.09 s
            reset.update(ball.next(0.03));
            QCOMPARE(name(reset.phase()), name(Phase::Placing));
        }
        const auto c = reset.update(ball.next(0.03)); // 0.12 s: 0.09 s of track
        QCOMPARE(name(reset.phase()), name(Phase::Done));
        QCOMPARE(c.agent, 0.0);
        QCOMPARE(c.person, 0.0);
    }

    void repeatedOrUntrackedFramesAreNotTrack() {
        const sim::Layout layout = paper();
        RigResetProcedure reset(layout, {}, layout.start.centre, {}, 0.0, {});
        StillBall ball{layout.start.centre};
        RigResetSample s = ball.next(0.01);
        for (int i = 0; i < 50; ++i) { // the same frame, polled for 0.5 s
            s.timeS += 0.01;
            reset.update(s);
        }
        QCOMPARE(name(reset.phase()), name(Phase::Placing));
        for (int i = 0; i < 50; ++i) { // new frames, ball not tracked
            RigResetSample lost = ball.next(0.01);
            lost.ballTracked = false;
            reset.update(lost);
        }
        QCOMPARE(name(reset.phase()), name(Phase::Placing));
        // A second tracked frame, 0.55 s after the first: a full window.
        reset.update(ball.next(0.05));
        QCOMPARE(name(reset.phase()), name(Phase::Done));
    }

    void aRollingBallIsNotPlaced() {
        const sim::Layout layout = paper();
        RigResetProcedure reset(layout, {}, layout.start.centre, {}, 0.0, {});
        StillBall ball{{layout.start.centre.x - 0.02, layout.start.centre.y}};
        for (int i = 0; i < 100; ++i) {
            ball.p.x += 0.05 * 0.01; // 0.05 m/s, inside the start region throughout
            reset.update(ball.next(0.01));
        }
        QCOMPARE(name(reset.phase()), name(Phase::Placing));
        QVERIFY(std::abs(reset.observation().ballVx - 0.05) < 1e-6);
        QVERIFY(std::abs(reset.observation().ballVy) < 1e-9);
    }

    // Placed away from the start tilts: proportional commands toward them,
    // zero once within the tolerance.
    void tiltsToTheRequestedStartTilts() {
        const sim::Layout layout = paper(); // max tilt rate 0.2 rad/s
        RigResetProcedure reset(layout, {}, layout.start.centre, {0.02, -0.01}, 0.0, {});
        StillBall ball{layout.start.centre};
        RigResetProcedure::Commands c;
        for (int i = 0; i < 10; ++i) {
            c = reset.update(ball.next(0.02));
        }
        QCOMPARE(name(reset.phase()), name(Phase::Tilting));
        QVERIFY(std::abs(c.agent - 4.0 * 0.02 / 0.2) < 1e-12);
        QVERIFY(std::abs(c.person - 4.0 * -0.01 / 0.2) < 1e-12);
        ball.tiltX = 0.5; // far off: clamped to full rate
        c = reset.update(ball.next(0.02));
        QCOMPARE(c.agent, -1.0);
        ball.tiltX = 0.018;
        ball.tiltY = -0.013;
        c = reset.update(ball.next(0.02));
        QCOMPARE(name(reset.phase()), name(Phase::Done));
        QCOMPARE(c.agent, 0.0);
        QCOMPARE(c.person, 0.0);
        c = reset.update(ball.next(0.02)); // finished: nothing more
        QCOMPARE(name(reset.phase()), name(Phase::Done));
        QCOMPARE(c.agent, 0.0);
    }

    void timesOutWhenTheBallCannotBePlaced() {
        const sim::Layout layout = paper();
        RigResetSettings settings;
        settings.timeoutS = 2.0;
        const sim::Vec2 target{-0.1, 0.12};
        RigResetProcedure reset(layout, settings, target, {}, 10.0, {});
        StillBall ball{layout.goal.centre, 0.0, 0.0, 10.0}; // stuck at the goal
        RigResetProcedure::Commands c;
        while (ball.t < 11.98) { // the last at about 11.99 s
            c = reset.update(ball.next(0.01));
            QCOMPARE(name(reset.phase()), name(Phase::Placing));
        }
        c = reset.update(ball.next(0.02)); // 12.01 s: 2.01 s after the start
        QCOMPARE(name(reset.phase()), name(Phase::TimedOut));
        QVERIFY(reset.finished());
        QVERIFY(c.agent != 0.0 || c.person != 0.0); // that poll's commands still go out
        QCOMPARE(QString::fromStdString(reset.failure()),
                 QString("reset: the ball could not be placed in the start region within "
                         "2.000000 s (ball at (0.100, -0.100) m, target (-0.100, 0.120) m)"));
        c = reset.update(ball.next(0.01));
        QCOMPARE(c.agent, 0.0);
        QCOMPARE(c.person, 0.0);
        QCOMPARE(name(reset.phase()), name(Phase::TimedOut));
    }

    void timesOutWhenTheStartTiltsAreNotReached() {
        const sim::Layout layout = paper();
        RigResetSettings settings;
        settings.timeoutS = 1.0;
        RigResetProcedure reset(layout, settings, layout.start.centre, {0.05, 0.0}, 0.0, {});
        StillBall ball{layout.start.centre}; // the tray never tilts
        while (!reset.finished() && ball.t < 5.0) {
            reset.update(ball.next(0.01));
        }
        QCOMPARE(name(reset.phase()), name(Phase::TimedOut));
        QVERIFY(ball.t > 1.0 && ball.t < 1.02);
        QVERIFY(QString::fromStdString(reset.failure()).startsWith("reset: "));
    }

    void rejectsBadStartTilts() {
        const sim::Layout layout = paper();
        const double nan = std::numeric_limits<double>::quiet_NaN();
        for (const sim::ResetOptions bad :
             {sim::ResetOptions{nan, 0.0}, sim::ResetOptions{0.0, 0.096},
              sim::ResetOptions{-0.2, 0.0}}) {
            QVERIFY_THROWS_EXCEPTION(std::invalid_argument,
                                     RigResetProcedure(layout, {}, {}, bad, 0.0, {}));
        }
        try {
            RigResetProcedure::checkStartTilts({0.1, 0.0}, 0.095);
            QFAIL("accepted a start tilt beyond the limit");
        } catch (const std::invalid_argument& e) {
            QCOMPARE(QString(e.what()),
                     QString("rig reset: start tilts must be finite and within ±0.095000 rad"));
        }
        RigResetProcedure::checkStartTilts({0.095, -0.095}, 0.095); // the limit itself is fine
    }

    void phasesHaveNames() {
        QCOMPARE(QString::fromStdString(RigResetProcedure::phaseName(Phase::Placing)),
                 QString("placing"));
        QCOMPARE(QString::fromStdString(RigResetProcedure::phaseName(Phase::TimedOut)),
                 QString("timed out"));
    }
};

QTEST_GUILESS_MAIN(TestRigReset)
#include "test_rig_reset.moc"
