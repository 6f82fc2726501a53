// cotilt-twin's second person (issue 11): the expert's hand tray, a second
// rigid body moved by a simulated expert about x, as the rig's tracker reads
// it from the NatNet frames; its occlusion flagged as the subject's is; and
// the rig's x axis tele-operated from it.

#include "cotilt/robot/mocap_tracker.h"
#include "cotilt/robot/natnet_client.h"
#include "test_twin_support.h"

#include <QtTest>

#include <cmath>
#include <stdexcept>

using namespace cotilt;

namespace {

struct Seen {
    std::int32_t frame = 0;
    bool expertTracked = false;
    bool handTracked = false;
    double expertTiltX = 0.0;
    std::string expertProblem;
};

QString startError(const twin::TwinSettings& s) {
    try {
        testing::InProcessTwin twin(s);
    } catch (const std::exception& e) {
        return QString::fromStdString(e.what());
    }
    return {};
}

// A twin with the subject (intermediate) on y and the simulated expert on the
// expert's tray (rigid body 3) on x, no marker noise.
twin::TwinSettings expertTwin() {
    twin::TwinSettings s;
    s.layout = testing::paperLayout();
    s.markerNoiseM = 0.0;
    s.calibration.mocap.expertHandTrayRigidBodyId = 3;
    s.expertPartner = "expert";
    return s;
}

} // namespace

class TestTwinExpert : public QObject {
    Q_OBJECT

private slots:
    void anExpertPartnerNeedsItsTrayInTheCalibration() {
        twin::TwinSettings s;
        s.layout = testing::paperLayout();
        s.expertPartner = "expert";
        QString error = startError(s);
        QVERIFY2(error.contains("--expert-partner expert: the calibration names no expert's hand "
                                "tray (mocap.expertHandTrayRigidBodyId)"),
                 qPrintable(error));
        s.calibration.mocap.expertHandTrayRigidBodyId = 3;
        s.expertPartner = "grandmaster";
        error = startError(s);
        QVERIFY2(error.startsWith("--expert-partner grandmaster: ") && error.endsWith("; or none"),
                 qPrintable(error));
        s.expertPartner = "none"; // a calibration with the tray, and no second person: fine
        QCOMPARE(startError(s), QString());
    }

    void theExpertsTrayIsTrackedAsTheSimulatedExpertMovesIt() {
        twin::TwinSettings s;
        s.layout = testing::paperLayout();
        s.calibration.mocap.expertHandTrayRigidBodyId = 3;
        s.calibration.mocap.expertHandTrayLevelQuat = {0.0, 0.0, 0.0, 1.0};
        s.expertPartner = "expert";
        QString why;
        const auto occlusion = twin::parseTwinFault("expert-occlusion@1.2+0.4", &why);
        QVERIFY2(occlusion.has_value(), qPrintable(why));
        s.faults.push_back(*occlusion);
        testing::InProcessTwin twin(s);

        robot::MocapTracker tracker(s.calibration.mocap);
        std::vector<Seen> seen;
        robot::NatNetClient client;
        QObject::connect(&client, &robot::NatNetClient::frameReceived,
                         [&](const robot::NatNetFrameSample& f) {
                             const robot::MocapSample m = tracker.update(f.frame, f.receivedAtS);
                             seen.push_back({f.frame.frameNumber, m.expertTracked, m.handTracked,
                                             m.expertTilt.xRad, m.expertProblem});
                         });
        robot::NatNetClientSettings c;
        c.server = QHostAddress::LocalHost;
        c.commandPort = twin.server().natnetPort();
        c.localAddress = QHostAddress::LocalHost;
        c.dataPort = 0;
        c.connectRetryMs = 100;
        QVERIFY2(client.start(c, &why), qPrintable(why));
        QTRY_VERIFY_WITH_TIMEOUT(
            twin.server().faultStartedAt(twin::TwinFault::Kind::ExpertOcclusion) >= 0 &&
                twin.server().nowS() > 2.2,
            20000);
        client.stop();

        int tracked = 0, occluded = 0;
        double maxError = 0.0, maxTilt = 0.0;
        for (const Seen& k : seen) {
            const auto truth = twin.server().truth(k.frame);
            QVERIFY(truth.has_value());
            QVERIFY(k.handTracked); // the subject's tray is not affected
            QCOMPARE(k.expertTracked, truth->expertTracked);
            if (k.expertTracked) {
                ++tracked;
                QVERIFY(k.expertProblem.empty());
                maxError = std::max(maxError, std::abs(k.expertTiltX - truth->expertTiltX));
                maxTilt = std::max(maxTilt, std::abs(truth->expertTiltX));
            } else {
                ++occluded;
                QCOMPARE(k.expertProblem,
                         std::string("expert's hand tray rigid body 3 is not tracked"));
            }
        }
        qInfo("frames %zu: expert tracked %d, occluded %d; max |tilt| %.4f rad, max error %.2e rad",
              seen.size(), tracked, occluded, maxTilt, maxError);
        QVERIFY(tracked > 20 && occluded > 2);
        QVERIFY2(maxError < 1e-5, qPrintable(QString::number(maxError))); // float quaternions
        QVERIFY2(maxTilt > 0.005, "the simulated expert never moved its tray");
        QVERIFY(seen.back().expertTracked); // tracked again after the occlusion
    }

    void aRigWithoutTheExpertsTrayIsRefused() {
        twin::TwinSettings s;
        s.layout = testing::paperLayout();
        testing::InProcessTwin twin(s);
        robot::RigEnvironmentSettings e = twin.rigSettings(true);
        e.rig.agentFromExpertMocap = true;
        try {
            robot::RigEnvironment rig(e, 5);
            QFAIL("a rig whose calibration names no expert's tray was built");
        } catch (const std::runtime_error& x) {
            QVERIFY2(QString(x.what()).contains("the calibration names no expert's hand tray "
                                                "(mocap.expertHandTrayRigidBodyId)"),
                     x.what());
        }
    }

    // The human-human trials with the expert's own tray: the arm's x axis is
    // tele-operated from it by the subject's P-controller; the agent's action
    // is ignored.
    void theArmsXAxisFollowsTheExpertsHandTray() {
        testing::InProcessTwin twin(expertTwin());
        robot::RigEnvironmentSettings e = twin.rigSettings(true);
        e.rig.agentFromExpertMocap = true;
        robot::RigEnvironment rig(e, 5);
        rig.reset();
        const double t0 = twin.server().nowS();
        for (int i = 0; i < 40; ++i) { // 8 s
            const sim::StepResult r = rig.step(0.9, 0.0);
            QVERIFY2(!r.fault, r.faultReason.c_str());
            if (r.goalReached)
                break;
        }
        std::vector<twin::TwinTruth> truth = twin.server().truthSince(t0);
        QVERIFY(truth.size() > 100);
        // Each axis of the arm against the hand that drives it, the arm shifted
        // back by a lag: x and the expert's tray, y and the subject's.
        const auto rms = [&](bool expert, std::size_t lagFrames) {
            double sum = 0.0;
            for (std::size_t i = 0; i + lagFrames < truth.size(); ++i) {
                const twin::TwinTruth& arm = truth[i + lagFrames];
                const double d =
                    expert ? arm.tiltX - truth[i].expertTiltX : arm.tiltY - truth[i].handTiltY;
                sum += d * d;
            }
            return std::sqrt(sum / double(truth.size() - lagFrames));
        };
        const auto bestLag = [&](bool expert) {
            std::size_t best = 0;
            for (std::size_t lag = 1; lag <= 120; ++lag) // up to 1 s at 120 Hz
                if (rms(expert, lag) < rms(expert, best))
                    best = lag;
            return best;
        };
        double level = 0.0;
        for (const auto& k : truth)
            level += k.expertTiltX * k.expertTiltX;
        level = std::sqrt(level / double(truth.size()));
        const std::size_t lagX = bestLag(true), lagY = bestLag(false);
        qInfo("%zu frames; the expert's hand RMS %.4f rad. Arm x - expert's hand: RMS %.4f rad at "
              "lag 0, %.4f at the best lag %.3f s. Arm y - subject's hand: %.4f, %.4f at %.3f s",
              truth.size(), level, rms(true, 0), rms(true, lagX), double(lagX) / 120.0,
              rms(false, 0), rms(false, lagY), double(lagY) / 120.0);
        QVERIFY2(level > 0.01, "the expert never moved");
        QVERIFY(rms(true, lagX) < 0.75 * level); // it follows: better than holding level
        // Within the tele-operation's lag: as well as the subject's own axis follows.
        QVERIFY(rms(true, lagX) < 1.5 * rms(false, lagY) + 0.01);
    }

    void aDropoutOfTheExpertsTrayIsHandledAsTheSubjects() {
        testing::InProcessTwin twin(expertTwin());
        robot::RigEnvironmentSettings e = twin.rigSettings(true);
        e.rig.agentFromExpertMocap = true;
        robot::RigEnvironment rig(e, 5);
        rig.reset();
        // Shorter than the grace period (0.25 s): bridged.
        twin.server().inject({twin::TwinFault::Kind::ExpertOcclusion, 0.0, 0.1});
        for (int i = 0; i < 3; ++i) {
            const sim::StepResult r = rig.step(0.0, 0.0);
            QVERIFY2(!r.fault, r.faultReason.c_str());
        }
        // Longer: the step ends with the subject's rule, naming the expert's tray.
        twin.server().inject({twin::TwinFault::Kind::ExpertOcclusion, 0.0, 2.0});
        sim::StepResult r;
        for (int i = 0; i < 10 && !r.fault; ++i)
            r = rig.step(0.0, 0.0);
        QVERIFY(r.fault);
        QCOMPARE(QString::fromStdString(r.faultReason),
                 QString("mocap_dropout_stop: the expert's hand tray is not tracked (expert's hand "
                         "tray rigid body 3 is not tracked)"));
    }
};

QTEST_GUILESS_MAIN(TestTwinExpert)
#include "test_twin_expert.moc"
