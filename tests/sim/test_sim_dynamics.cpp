// Issue 2, point 1: the ball rolls like a rolling sphere (5/7·g·sin θ), and
// the other physical settings of a layout do what they say (rolling
// resistance, wall restitution, sensor noise and finite-difference velocity).

#include "cotilt/sim/tray_world.h"
#include "sim_test_support.h"

#include <QtTest>

#include <cmath>
#include <vector>

using namespace cotilt::sim;
using cotilt::sim::testing::shipped;

class TestSimDynamics : public QObject {
    Q_OBJECT

private:
    static Layout idealOpen() {
        Layout l = shipped("open");
        l.rollingResistance = 0.0;
        l.positionNoiseStdM = 0.0;
        return l;
    }

private slots:
    void accelerationIsFiveSeventhsGSinTilt_data() {
        QTest::addColumn<double>("tiltX");
        QTest::addColumn<double>("tiltY");
        QTest::newRow("about y +0.05") << 0.0 << 0.05;
        QTest::newRow("about y -0.1") << 0.0 << -0.1;
        QTest::newRow("about x +0.03") << 0.03 << 0.0;
        QTest::newRow("about x -0.08") << -0.08 << 0.0;
        QTest::newRow("both 0.06/-0.04") << 0.06 << -0.04;
    }

    void accelerationIsFiveSeventhsGSinTilt() {
        QFETCH(double, tiltX);
        QFETCH(double, tiltY);
        const Layout layout = idealOpen();
        TrayWorld world(layout, 1);
        world.resetAt({0.0, 0.0}, ResetOptions{tiltX, tiltY});

        // Least-squares fit of s = ½·a·t² per axis over the sub-steps before
        // the ball comes near a wall (it starts at rest at the centre).
        const double dt = 1.0 / layout.substepHz;
        const double wallGap = layout.traySize.x / 2 - 3 * layout.ballRadiusM;
        double sumT4 = 0, sumXT2 = 0, sumYT2 = 0;
        int samples = 0;
        bool nearWall = false;
        world.setSubstepObserver([&](const SubstepState& s) {
            if (nearWall || std::abs(s.ballPosition.x) > wallGap ||
                std::abs(s.ballPosition.y) > wallGap) {
                nearWall = true;
                return;
            }
            const double t = s.substep * dt;
            const double halfT2 = 0.5 * t * t;
            sumT4 += halfT2 * halfT2;
            sumXT2 += s.ballPosition.x * halfT2;
            sumYT2 += s.ballPosition.y * halfT2;
            ++samples;
            QCOMPARE(s.tiltXRad, tiltX); // a zero command holds the tilt
            QCOMPARE(s.tiltYRad, tiltY);
        });
        for (int k = 0; k < 10 && !nearWall; ++k)
            world.step(0.0, 0.0);
        QVERIFY2(samples > 100, "too few samples before the wall");

        const double k = 5.0 / 7.0 * 9.81;
        const double ax = sumXT2 / sumT4, ay = sumYT2 / sumT4;
        const double wantX = k * std::sin(tiltY), wantY = -k * std::sin(tiltX);
        qInfo("tilt (%.3f, %.3f): measured a = (%.4f, %.4f) m/s², expected (%.4f, %.4f)", tiltX,
              tiltY, ax, ay, wantX, wantY);
        const auto within3 = [](double got, double want) {
            return want == 0.0 ? std::abs(got) < 1e-6
                               : std::abs(got - want) <= 0.03 * std::abs(want);
        };
        QVERIFY2(within3(ax, wantX), qPrintable(QString("a_x %1 vs %2").arg(ax).arg(wantX)));
        QVERIFY2(within3(ay, wantY), qPrintable(QString("a_y %1 vs %2").arg(ay).arg(wantY)));
        // The library's own formula agrees with the physics.
        const Vec2 formula = ballAcceleration(tiltX, tiltY);
        QCOMPARE(formula.x, wantX);
        QCOMPARE(formula.y, wantY);
    }

    void rollingResistanceOpposesMotionWithMuG() {
        Layout layout = idealOpen();
        layout.rollingResistance = 0.02;
        TrayWorld world(layout, 1);
        const double tilt = 0.05;
        world.resetAt({-0.15, 0.0}, ResetOptions{0.0, tilt});
        double sumT4 = 0, sumXT2 = 0;
        world.setSubstepObserver([&](const SubstepState& s) {
            if (s.ballPosition.x > 0.1)
                return;
            const double t = s.substep / layout.substepHz;
            const double halfT2 = 0.5 * t * t;
            sumT4 += halfT2 * halfT2;
            sumXT2 += (s.ballPosition.x + 0.15) * halfT2;
        });
        for (int k = 0; k < 10; ++k)
            world.step(0.0, 0.0);
        const double a = sumXT2 / sumT4;
        const double want = 5.0 / 7.0 * 9.81 * std::sin(tilt) - 0.02 * 9.81;
        qInfo("tilt %.2f with rolling resistance 0.02: a = %.4f m/s², expected %.4f", tilt, a,
              want);
        QVERIFY(std::abs(a - want) < 0.03 * want);

        // At rest, a tilt below the threshold (5/7·g·sin θ < μ·g) does not start it.
        world.setSubstepObserver({});
        world.resetAt({0.0, 0.0}, ResetOptions{0.0, 0.02}); // 0.140 < 0.196 m/s²
        for (int k = 0; k < 10; ++k)
            world.step(0.0, 0.0);
        QCOMPARE(world.ballPosition().x, 0.0);
        world.resetAt({0.0, 0.0}, ResetOptions{0.0, 0.04}); // 0.280 > 0.196 m/s²
        world.step(0.0, 0.0);
        QVERIFY(world.ballPosition().x > 0.0);
    }

    void wallBounceKeepsRestitutionOfSpeed() {
        Layout layout = idealOpen();
        layout.wallRestitution = 0.6;
        TrayWorld world(layout, 1);
        world.resetAt({0.0, 0.0}, ResetOptions{0.0, 0.1});
        double before = 0, after = 0;
        bool bounced = false;
        Vec2 last{};
        world.setSubstepObserver([&](const SubstepState& s) {
            if (!bounced && s.ballVelocity.x < 0 && last.x > 0) {
                before = last.x;
                after = -s.ballVelocity.x;
                bounced = true;
            }
            last = s.ballVelocity;
        });
        for (int k = 0; k < 10 && !bounced; ++k)
            world.step(0.0, 0.0);
        QVERIFY2(bounced, "the ball never reached the +x wall");
        qInfo("bounce at %.3f m/s came back at %.3f m/s (restitution 0.6)", before, after);
        QVERIFY(std::abs(after / before - 0.6) < 0.05);
    }

    void noisyPositionsAndFiniteDifferenceVelocity() {
        Layout layout = shipped("open");
        layout.positionNoiseStdM = 0.002;
        TrayWorld world(layout, 5);
        world.resetAt({0.0, 0.0}); // level tray, at rest: the ball stays put
        Observation prev = world.lastObservation();
        double sum = 0, sumSq = 0;
        const int n = 2000;
        for (int k = 0; k < n; ++k) {
            const Observation o = world.step(0.0, 0.0).observation;
            QCOMPARE(world.ballPosition().x, 0.0); // the true ball has not moved
            sum += o.ballX;
            sumSq += o.ballX * o.ballX;
            // Velocity is what motion capture gives: the difference of noisy positions.
            QCOMPARE(o.ballVx, (o.ballX - prev.ballX) / layout.periodS);
            QCOMPARE(o.ballVy, (o.ballY - prev.ballY) / layout.periodS);
            prev = o;
        }
        const double mean = sum / n, sd = std::sqrt(sumSq / n - mean * mean);
        qInfo("observed position noise: mean %.5f m, std %.5f m (set 0.002)", mean, sd);
        QVERIFY(std::abs(mean) < 0.0002);
        QVERIFY(std::abs(sd - 0.002) < 0.0002);
    }
};

QTEST_GUILESS_MAIN(TestSimDynamics)
#include "test_sim_dynamics.moc"
