// Issue 2, point 2: at full speed the ball never passes through a wall or an
// obstacle. 300 seeded episodes of 200 random bang-bang periods on paper.json,
// checked after every physics sub-step.

#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <algorithm>
#include <cmath>
#include <random>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;

class TestSimTunnelling : public QObject {
    Q_OBJECT

private slots:
    // The checker below relies on signedDistance; make sure it measures.
    void signedDistanceOfRotatedRectangle() {
        const Obstacle o{
            {0.1, 0.0}, {0.05, 0.01}, 3.14159265358979323846 / 2};       // now 0.02 wide, 0.1 tall
        QVERIFY(std::abs(signedDistance(o, {0.1, 0.0}) + 0.01) < 1e-12); // centre: 1 cm inside
        QVERIFY(std::abs(signedDistance(o, {0.13, 0.0}) - 0.02) < 1e-12);
        QVERIFY(std::abs(signedDistance(o, {0.1, 0.08}) - 0.03) < 1e-12);
        QVERIFY(std::abs(signedDistance(o, {0.14, 0.08}) - std::hypot(0.03, 0.03)) < 1e-12);
    }

    void ballStaysInsideTrayAndOutsideObstacles() {
        const Layout layout = shipped("paper");
        QVERIFY(!layout.obstacles.empty());
        const double r = layout.ballRadiusM;
        const double hx = layout.traySize.x / 2 - r, hy = layout.traySize.y / 2 - r;
        // Box2D lets contacts overlap by its linear slop (0.005 units = 0.125 mm
        // at 40 units/m); anything deeper would be the start of a tunnel.
        const double tolerance = 0.0005;

        double worstPenetration = -1.0, topSpeed = 0.0;
        long long contacts = 0, substeps = 0;
        Vec2 worstAt{};
        TrayWorld world(layout, 2026);
        world.setSubstepObserver([&](const SubstepState& s) {
            ++substeps;
            const Vec2 p = s.ballPosition;
            double pen = std::max({std::abs(p.x) - hx, std::abs(p.y) - hy});
            for (const Obstacle& o : layout.obstacles)
                pen = std::max(pen, r - signedDistance(o, p));
            if (pen > worstPenetration) {
                worstPenetration = pen;
                worstAt = p;
            }
            if (pen > -0.001)
                ++contacts;
            topSpeed = std::max(topSpeed, std::hypot(s.ballVelocity.x, s.ballVelocity.y));
        });

        std::mt19937_64 commands(7);
        const auto bang = [&] { return (commands() & 1) ? 1.0 : -1.0; };
        for (int episode = 0; episode < 300; ++episode) {
            world.reset();
            for (int k = 0; k < 200; ++k)
                world.step(bang(), bang());
            QVERIFY2(worstPenetration <= tolerance,
                     qPrintable(QString("episode %1: the ball at (%2, %3) is %4 mm into a wall or "
                                        "obstacle")
                                    .arg(episode)
                                    .arg(worstAt.x)
                                    .arg(worstAt.y)
                                    .arg(worstPenetration * 1000)));
        }
        qInfo("%lld sub-steps, %lld in contact, top speed %.3f m/s, deepest overlap %.4f mm",
              substeps, contacts, topSpeed, std::max(worstPenetration, 0.0) * 1000);
        QCOMPARE(substeps, 300LL * 200 * layout.substepsPerPeriod());
        // The run must have tested something: fast, and often against the walls.
        QVERIFY(topSpeed > 0.4);
        QVERIFY(contacts > substeps / 20);
    }
};

QTEST_GUILESS_MAIN(TestSimTunnelling)
#include "test_sim_tunnelling.moc"
