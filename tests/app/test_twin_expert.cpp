// cotilt-twin's second person (issue 11): the expert's hand tray, a second
// rigid body moved by a simulated expert about x, as the rig's tracker reads
// it from the NatNet frames; its occlusion flagged as the subject's is.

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
};

QTEST_GUILESS_MAIN(TestTwinExpert)
#include "test_twin_expert.moc"
