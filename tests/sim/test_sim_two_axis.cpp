// Issue 2, point 5: on paper.json the task needs both axes. No single-axis
// controller — bang-bang or proportional-derivative over a grid of gains, or
// the path follower with one axis held — reaches the goal within 200 periods
// from the start region; the scripted two-axis path follower (PathTracker +
// pathFollowingCommands, the code the simulated partner uses) reaches it
// within 60 periods from every point of a 5×5 grid over the start region.

#include "cotilt/sim/path.h"
#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;
using cotilt::sim::testing::startGrid;

namespace {

// One axis's command from the observation; the other axis is held at zero.
using AxisController = std::function<double(const Observation&, PathTracker&)>;

struct Outcome {
    int reachedAt = 0;          // 1-based period, 0 = not reached
    double closestM = INFINITY; // closest approach of the ball centre to the goal centre
    double travelledM = 0.0;    // path length of the ball
};

// axis 0: only the x-axis command (moves the ball along y); axis 1: only y (along x).
Outcome runSingleAxis(const Layout& layout, Vec2 start, int axis, const AxisController& control) {
    TrayWorld world(layout, 1);
    PathTracker tracker(layout);
    Observation o = world.resetAt(start);
    Outcome out;
    Vec2 last = start;
    world.setSubstepObserver([&](const SubstepState& s) {
        out.closestM = std::min(out.closestM, std::hypot(s.ballPosition.x - layout.goal.centre.x,
                                                         s.ballPosition.y - layout.goal.centre.y));
        out.travelledM += std::hypot(s.ballPosition.x - last.x, s.ballPosition.y - last.y);
        last = s.ballPosition;
    });
    for (int k = 1; k <= 200; ++k) {
        const double u = control(o, tracker);
        const StepResult r = axis == 0 ? world.step(u, 0.0) : world.step(0.0, u);
        o = r.observation;
        if (r.goalReached) {
            out.reachedAt = k;
            break;
        }
    }
    return out;
}

int runTwoAxis(const Layout& layout, Vec2 start, int maxPeriods) {
    TrayWorld world(layout, 1);
    PathTracker tracker(layout);
    Observation o = world.resetAt(start);
    for (int k = 1; k <= maxPeriods; ++k) {
        const Vec2 target = tracker.update({o.ballX, o.ballY});
        const AxisCommands c = pathFollowingCommands(o, target, layout);
        const StepResult r = world.step(c.rateCommandX, c.rateCommandY);
        o = r.observation;
        if (r.goalReached)
            return k;
    }
    return 0;
}

// The error along the ball axis that `axis` moves, with the sign that makes a
// positive command move the ball towards the goal (ballAcceleration's signs).
double towardGoal(const Observation& o, int axis, Vec2 target) {
    return axis == 0 ? -(target.y - o.ballY) : (target.x - o.ballX);
}
double speedAlong(const Observation& o, int axis) {
    return axis == 0 ? -o.ballVy : o.ballVx;
}

} // namespace

class TestSimTwoAxis : public QObject {
    Q_OBJECT

private slots:
    void pathTrackerAdvancesAlongTheLegs() {
        PathTracker t({{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}}, 0.02);
        QCOMPARE(t.update({-0.1, 0.05}).x, 0.0); // far from everything: first waypoint
        QCOMPARE(t.targetIndex(), std::size_t(0));
        QCOMPARE(t.update({0.05, 0.01}).x, 0.1); // on the first leg: aim at the second waypoint
        QCOMPARE(t.targetIndex(), std::size_t(1));
        QCOMPARE(t.update({-0.1, 0.05}).x, 0.1); // never goes back
        t.update({0.11, 0.05});                  // on the second leg
        QVERIFY(t.onLastWaypoint());
        t.update({0.5, 0.5});
        QCOMPARE(t.targetIndex(), std::size_t(2)); // stays on the last
        t.reset();
        QCOMPARE(t.targetIndex(), std::size_t(0));
        QVERIFY_THROWS_EXCEPTION(std::invalid_argument, PathTracker({}, 0.02));
    }

    void twoAxisPathFollowerReachesGoalWithin60FromEveryStartPoint() {
        const Layout layout = shipped("paper");
        int worst = 0;
        for (const Vec2& p : startGrid(layout, 5)) {
            const int k = runTwoAxis(layout, p, 60);
            QVERIFY2(k > 0,
                     qPrintable(
                         QString("not reached within 60 periods from (%1, %2)").arg(p.x).arg(p.y)));
            worst = std::max(worst, k);
        }
        qInfo("two-axis path follower: goal reached from all 25 start points, worst %d periods",
              worst);
    }

    void noSingleAxisControllerReachesGoal() {
        const Layout layout = shipped("paper");
        struct Candidate {
            std::string name;
            AxisController control;
            bool mustMove = true; // false: one half of a two-axis controller may sit still
        };
        std::vector<Candidate> candidates;
        for (double c : {1.0, -1.0})
            candidates.push_back({"constant " + std::to_string(c),
                                  [c](const Observation&, PathTracker&) { return c; }});
        const auto goal = layout.goal.centre;
        // The axis is bound when run; the controllers below read it from here.
        int axis = 0;
        candidates.push_back({"bang-bang to goal", [&](const Observation& o, PathTracker&) {
                                  return towardGoal(o, axis, goal) >= 0 ? 1.0 : -1.0;
                              }});
        candidates.push_back({"bang-bang to waypoint", [&](const Observation& o, PathTracker& t) {
                                  const Vec2 target = t.update({o.ballX, o.ballY});
                                  return towardGoal(o, axis, target) >= 0 ? 1.0 : -1.0;
                              }});
        for (double kp : {0.5, 1.0, 2.0, 5.0, 10.0, 30.0})
            for (double kd : {0.0, 1.0, 5.0})
                candidates.push_back({"PD kp " + std::to_string(kp) + " kd " + std::to_string(kd),
                                      [&, kp, kd](const Observation& o, PathTracker&) {
                                          const double e = towardGoal(o, axis, goal);
                                          return std::clamp(kp * e - kd * speedAlong(o, axis), -1.0,
                                                            1.0);
                                      }});
        const AxisController halfFollower = [&](const Observation& o, PathTracker& t) {
            const AxisCommands c = pathFollowingCommands(o, t.update({o.ballX, o.ballY}), layout);
            return axis == 0 ? c.rateCommandX : c.rateCommandY;
        };
        candidates.push_back({"path follower, one axis", halfFollower, false});

        double closest = INFINITY;
        int episodes = 0;
        for (axis = 0; axis < 2; ++axis) {
            for (const Candidate& c : candidates) {
                double moved = 0.0;
                for (const Vec2& p : startGrid(layout, 3)) {
                    const Outcome out = runSingleAxis(layout, p, axis, c.control);
                    ++episodes;
                    QVERIFY2(out.reachedAt == 0,
                             qPrintable(QString("%1 on axis %2 alone reached the goal at period "
                                                "%3 from (%4, %5)")
                                            .arg(QString::fromStdString(c.name))
                                            .arg(axis == 0 ? "x" : "y")
                                            .arg(out.reachedAt)
                                            .arg(p.x)
                                            .arg(p.y)));
                    closest = std::min(closest, out.closestM);
                    moved = std::max(moved, out.travelledM);
                }
                // Each controller really drives the ball (by a ball radius at least); it
                // just cannot get there.
                QVERIFY2(!c.mustMove || moved > 0.02,
                         qPrintable(QString::fromStdString(c.name) + " never moved"));
            }
        }
        qInfo("%d single-axis episodes of 200 periods: none reached the goal; closest approach "
              "%.3f m (goal radius %.3f m)",
              episodes, closest, layout.goal.radius);
        QVERIFY(closest > layout.goal.radius);
    }
};

QTEST_GUILESS_MAIN(TestSimTwoAxis)
#include "test_sim_two_axis.moc"
