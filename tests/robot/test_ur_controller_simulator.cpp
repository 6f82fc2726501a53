// The kinematic UR stand-in, and through it the whole motion chain: tray
// rates → base twist (calibration) → speedl line → simulated arm → realtime
// state bytes → parsed tool pose → tray tilt.

#include "cotilt/robot/tool_tray_calibration.h"
#include "cotilt/robot/ur_controller_simulator.h"
#include "cotilt/robot/ur_motion_client.h"

#include <QtTest>

#include <cmath>
#include <numbers>

using namespace cotilt::robot;

namespace {

// The tool pointing down, the tray on the flange with its centre 0.1 m out.
const std::array<double, 6> kLevelPose{0.5, 0.1, 0.4, std::numbers::pi, 0.0, 0.0};

ToolTrayCalibration calibration() {
    ToolTrayCalibration cal;
    cal.trayRotationInTool = {0, 0, 0.3}; // tray turned on the flange
    cal.trayOriginInToolM = {0, 0, 0.1};
    cal.captureLevel(kLevelPose);
    return cal;
}

// The tilt as the PC would see it: through the realtime interface's bytes.
TrayTilt measuredTilt(const UrControllerSimulator& sim, const ToolTrayCalibration& cal) {
    const auto bytes = encodeUrState(sim.state(), urLength5_9);
    const UrStateParse p = parseUrState(bytes);
    return cal.tiltFromToolVector(p.state->toolVectorActual);
}

Vec3 trayCentre(const std::array<double, 6>& tool, const ToolTrayCalibration& cal) {
    const Vec3 o = multiply(rotationFromVector({tool[3], tool[4], tool[5]}), cal.trayOriginInToolM);
    return {tool[0] + o[0], tool[1] + o[1], tool[2] + o[2]};
}

} // namespace

class TestUrControllerSimulator : public QObject {
    Q_OBJECT

private slots:
    void speedlChainTiltsTheTrayAtTheCommandedRates() {
        const ToolTrayCalibration cal = calibration();
        UrControllerSimulator sim(kLevelPose);
        const Vec3 centre0 = trayCentre(sim.toolVector(), cal);
        double t = 0.0;
        sim.advance(t);
        // 1 s at 0.1 rad/s about tray x and −0.05 rad/s about tray y, 125 Hz.
        for (int i = 0; i < 125; ++i) {
            const auto twist = cal.baseTwistForTiltRates(0.1, -0.05, sim.toolVector());
            std::string error;
            QVERIFY2(
                sim.execute(UrMotionClient::speedlLine(twist, 4.0, 0.012).toStdString(), t, &error),
                error.c_str());
            t += 0.008;
            sim.advance(t);
        }
        const TrayTilt tilt = measuredTilt(sim, cal);
        // The ramp (4 rad/s²) costs about half its duration's travel: ≤ 2 mrad.
        QVERIFY2(std::abs(tilt.xRad - 0.1) < 0.002, qPrintable(QString::number(tilt.xRad)));
        QVERIFY2(std::abs(tilt.yRad + 0.05) < 0.002, qPrintable(QString::number(tilt.yRad)));
        // The tray turned about its own centre: the centre stayed put.
        const Vec3 centre = trayCentre(sim.toolVector(), cal);
        for (int k = 0; k < 3; ++k) {
            QVERIFY2(std::abs(centre[k] - centre0[k]) < 1e-4,
                     qPrintable(QString::number(centre[k] - centre0[k])));
        }
    }

    void deadManStopsTheArmWhenThePcFallsSilent() {
        UrControllerSimulator sim(kLevelPose);
        sim.advance(0.0);
        QVERIFY(sim.execute("speedl([0,0,0,0.2,0,0],4.0,0.012)\n", 0.0));
        sim.advance(0.005);
        QVERIFY(sim.toolSpeed()[3] > 0.0);
        sim.advance(0.2); // nothing more sent
        QCOMPARE(sim.toolSpeed()[3], 0.0);
        QCOMPARE(sim.state().programState.value(), 1.0);
    }

    void stoplDeceleratesAtItsAcceleration() {
        UrControllerSimulator sim(kLevelPose);
        sim.advance(0.0);
        for (int i = 0; i < 50; ++i) {
            QVERIFY(sim.execute("speedl([0,0,0,0.3,0,0],4.0,0.012)", i * 0.008));
            sim.advance((i + 1) * 0.008);
        }
        QVERIFY(std::abs(sim.toolSpeed()[3] - 0.3) < 1e-9);
        QVERIFY(sim.execute("stopl(2.0)", 0.4));
        sim.advance(0.45);
        QVERIFY(std::abs(sim.toolSpeed()[3] - (0.3 - 2.0 * 0.05)) < 1e-9);
        sim.advance(1.0);
        QCOMPARE(sim.toolSpeed()[3], 0.0);
    }

    void protectiveStopHaltsAndRefusesMotion() {
        UrControllerSimulator sim(kLevelPose);
        sim.advance(0.0);
        QVERIFY(sim.execute("speedl([0,0,0,0.3,0,0],4.0,1.0)", 0.0));
        sim.advance(0.1);
        sim.setSafetyMode(3);
        QCOMPARE(sim.toolSpeed()[3], 0.0);
        std::string error;
        QVERIFY(!sim.execute("speedl([0,0,0,0.3,0,0],4.0,1.0)", 0.1, &error));
        QVERIFY2(error.find("PROTECTIVE_STOP") != std::string::npos, error.c_str());
        QCOMPARE(sim.state().safetyMode, 3);
    }

    void rejectsMalformedScript() {
        struct Case {
            const char* line;
            const char* expect;
        };
        for (const Case& c :
             {Case{"movej([0,0,0,0,0,0])", "not supported"},
              Case{"speedl([0,0,0,0,0],1,1)", "6 speeds"},
              Case{"speedl([0,0,0,0,0,nan],1,1)", "speed 5"},
              Case{"speedl([0,0,0,0,0,0],-1,1)", "acceleration"},
              Case{"speedl([0,0,0,0,0,0],1,0)", "time t"},
              Case{"speedl([0,0,0,0,0,0],1)", "3 arguments"}, Case{"stopl()", "stopl needs"},
              Case{"garbage", "not a function call"}, Case{"", "not a function call"}}) {
            const UrScriptParse p = parseUrScriptLine(c.line);
            QVERIFY2(!p, c.line);
            QVERIFY2(p.error.find(c.expect) != std::string::npos, p.error.c_str());
        }
        UrControllerSimulator sim(kLevelPose);
        std::string error;
        QVERIFY(!sim.execute("speedl([0,0,0,1e300,0,0],4,1)", 0.0, &error));
        QVERIFY2(error.find("limits") != std::string::npos, error.c_str());
        const UrScriptParse ok = parseUrScriptLine(
            UrMotionClient::speedlLine({0.001, -0.002, 0, 0.1, -0.05, 0}, 4.0, 0.012)
                .toStdString());
        QVERIFY2(ok, ok.error.c_str());
        QCOMPARE(ok.command->speed[4], -0.05);
        QCOMPARE(ok.command->timeS, 0.012);
    }
};

QTEST_GUILESS_MAIN(TestUrControllerSimulator)
#include "test_ur_controller_simulator.moc"
