// The NatNet client against an in-test "Motive" on 127.0.0.1, the tracker
// that turns frames into the ball and hand tray in the tray frame, the
// calibration file, and the tele-operation controller.

#include "cotilt/robot/mocap_tracker.h"
#include "cotilt/robot/natnet_client.h"
#include "cotilt/robot/rig_calibration.h"
#include "cotilt/robot/teleoperation_controller.h"

#include <QJsonDocument>
#include <QNetworkDatagram>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QUdpSocket>
#include <QtTest>

#include <cmath>

using namespace cotilt::robot;

namespace {

QByteArray bytes(const std::vector<std::uint8_t>& v) {
    return QByteArray(reinterpret_cast<const char*>(v.data()), static_cast<qsizetype>(v.size()));
}

NatNetFrame frameWithBall(int number, float x, float y, float z, bool ballValid = true) {
    NatNetFrame f;
    f.frameNumber = number;
    NatNetRigidBody ball;
    ball.id = 1;
    ball.position = {x, y, z};
    ball.params = ballValid ? 1 : 0;
    f.rigidBodies.push_back(ball);
    NatNetRigidBody hand;
    hand.id = 2;
    hand.params = 1;
    f.rigidBodies.push_back(hand);
    f.timestampS = number / 120.0;
    return f;
}

// A stand-in for Motive's command port.
struct Motive {
    QUdpSocket socket;
    QHostAddress clientAddress;
    quint16 clientPort = 0;
    Motive() { socket.bind(QHostAddress::LocalHost, 0); }
    quint16 port() const { return socket.localPort(); }
    // Waits for one request from the client; returns its message id.
    int receive() {
        if (!socket.hasPendingDatagrams()) {
            QSignalSpy ready(&socket, &QUdpSocket::readyRead);
            if (!ready.wait(5000)) { // runs the event loop, so client timers fire
                return -1;
            }
        }
        const QNetworkDatagram d = socket.receiveDatagram();
        clientAddress = d.senderAddress();
        clientPort = static_cast<quint16>(d.senderPort());
        const QByteArray data = d.data();
        return data.size() >= 2 ? static_cast<unsigned char>(data[0]) | (data[1] << 8) : -1;
    }
    void reply(const QByteArray& datagram) {
        socket.writeDatagram(datagram, clientAddress, clientPort);
    }
    void sendTo(quint16 port, const QByteArray& datagram) {
        socket.writeDatagram(datagram, QHostAddress::LocalHost, port);
    }
};

NatNetClientSettings loopbackSettings(quint16 motivePort) {
    NatNetClientSettings s;
    s.server = QHostAddress::LocalHost;
    s.commandPort = motivePort;
    s.dataPort = 0;
    s.localAddress = QHostAddress::LocalHost;
    s.connectRetryMs = 50;
    s.keepAliveMs = 0;
    return s;
}

} // namespace

class TestMocap : public QObject {
    Q_OBJECT

private slots:
    void handshakePicksTheVersionThenReceivesFrames() {
        Motive motive;
        NatNetClient client;
        client.setClock([] { return 42.0; });
        QSignalSpy info(&client, &NatNetClient::serverInfoReceived);
        QSignalSpy frames(&client, &NatNetClient::frameReceived);
        QString error;
        QVERIFY2(client.start(loopbackSettings(motive.port()), &error), qPrintable(error));
        QCOMPARE(motive.receive(), int(natnet_message::connect));

        // A frame before SERVERINFO cannot be parsed: ignored, not misread.
        const NatNetVersion v41{4, 1, 0, 0};
        motive.sendTo(client.boundDataPort(),
                      bytes(encodeNatNetPacket(natnet_message::frameOfData,
                                               encodeNatNetFrame(frameWithBall(1, 0, 0, 0), v41))));
        QTRY_COMPARE_WITH_TIMEOUT(client.framesIgnoredBeforeVersion(), quint64(1), 5000);
        NatNetServerInfo si;
        si.appName = "Motive";
        si.natnetVersion = v41;
        motive.reply(
            bytes(encodeNatNetPacket(natnet_message::serverInfo, encodeNatNetServerInfo(si))));
        QVERIFY(info.wait(5000));
        QCOMPARE(info.at(0).at(1).toString(), QString("4.1.0.0"));
        QCOMPARE(client.version()->minor, 1);
        QCOMPARE(frames.count(), 0);

        // Frames on the data port and (unicast) on the command socket.
        motive.sendTo(
            client.boundDataPort(),
            bytes(encodeNatNetPacket(natnet_message::frameOfData,
                                     encodeNatNetFrame(frameWithBall(2, 0.1f, 0, 0), v41))));
        QVERIFY(frames.wait(5000));
        motive.reply(bytes(encodeNatNetPacket(
            natnet_message::frameOfData, encodeNatNetFrame(frameWithBall(3, 0.2f, 0, 0), v41))));
        QVERIFY(frames.count() == 2 || frames.wait(5000));
        const auto latest = client.latest();
        QVERIFY(latest.has_value());
        QCOMPARE(latest->frame.frameNumber, 3);
        QCOMPARE(latest->frame.rigidBody(1)->position.x, 0.2f);
        QCOMPARE(latest->receivedAtS, 42.0);
        QCOMPARE(client.framesReceived(), quint64(2));
    }

    void badDatagramsAreReportedAndSkipped() {
        Motive motive;
        NatNetClient client;
        auto settings = loopbackSettings(motive.port());
        settings.forcedVersion = NatNetVersion{3, 0, 0, 0};
        QSignalSpy frames(&client, &NatNetClient::frameReceived);
        QSignalSpy errors(&client, &NatNetClient::parseError);
        QVERIFY(client.start(settings));
        const quint16 port = client.boundDataPort();
        motive.sendTo(port, QByteArray("\x07\x00", 2)); // short header
        auto frame = encodeNatNetFrame(frameWithBall(5, 0, 0, 0), *settings.forcedVersion);
        frame.resize(frame.size() / 2); // truncated frame, honest header
        motive.sendTo(port, bytes(encodeNatNetPacket(natnet_message::frameOfData, frame)));
        motive.sendTo(port, bytes(encodeNatNetPacket(natnet_message::frameOfData,
                                                     encodeNatNetFrame(frameWithBall(6, 0, 0, 0),
                                                                       *settings.forcedVersion))));
        QVERIFY(frames.wait(5000));
        QCOMPARE(frames.at(0).at(0).value<NatNetFrameSample>().frame.frameNumber, 6);
        QCOMPARE(errors.count(), 2);
        QVERIFY2(errors.at(1).at(0).toString().contains("NatNet frame"),
                 qPrintable(errors.at(1).at(0).toString()));
    }

    void rejectsAnUnsupportedServerVersion() {
        Motive motive;
        NatNetClient client;
        QSignalSpy errors(&client, &NatNetClient::parseError);
        QVERIFY(client.start(loopbackSettings(motive.port())));
        QCOMPARE(motive.receive(), int(natnet_message::connect));
        NatNetServerInfo si;
        si.natnetVersion = {2, 9, 0, 0};
        motive.reply(
            bytes(encodeNatNetPacket(natnet_message::serverInfo, encodeNatNetServerInfo(si))));
        QVERIFY(errors.wait(5000));
        QVERIFY(errors.at(0).at(0).toString().contains("2.9.0.0"));
        QVERIFY(!client.version().has_value());
        // It keeps asking, so a Motive switched to 3.x/4.x is picked up.
        QCOMPARE(motive.receive(), int(natnet_message::connect));
    }

    void trackerGivesBallAndHandInTheTrayFrame() {
        // Motive is y-up; the tray lies in the x–z plane, tray +y along world −z.
        MocapTrayCalibration cal;
        cal.trayOriginM = {1.0, 0.8, 2.0};
        cal.trayXAxis = {1, 0, 0};
        cal.trayYAxis = {0, 0, -1};
        cal.ballRigidBodyId = 1;
        cal.handTrayRigidBodyId = 2;
        MocapTracker tracker(cal);

        // Ball 0.1 m along tray x and 0.05 m along tray y, moving at 0.12 m/s along tray x.
        NatNetFrame f = frameWithBall(0, 1.1f, 0.8f, 1.95f);
        f.rigidBodies[1].orientation = {
            0.f, 0.f, static_cast<float>(-std::sin(0.025)),
            static_cast<float>(std::cos(0.025))}; // hand tilted 0.05 about tray y
        MocapSample s = tracker.update(f, 0.0);
        QVERIFY(s.ballTracked);
        QVERIFY(std::abs(s.ballX - 0.1) < 1e-6);
        QVERIFY(std::abs(s.ballY - 0.05) < 1e-6);
        QVERIFY(s.handTracked);
        QVERIFY2(std::abs(s.handTilt.yRad - 0.05) < 1e-6,
                 qPrintable(QString::number(s.handTilt.yRad)));
        QVERIFY(std::abs(s.handTilt.xRad) < 1e-6);

        f = frameWithBall(12, 1.1f + 0.012f, 0.8f, 1.95f); // 12 frames (0.1 s) later
        s = tracker.update(f, 0.1);
        QVERIFY2(std::abs(s.ballVx - 0.12) < 1e-4, qPrintable(QString::number(s.ballVx)));
        QVERIFY(std::abs(s.ballVy) < 1e-4);

        // Occluded: flagged, last good values held.
        s = tracker.update(frameWithBall(13, 9.f, 9.f, 9.f, false), 0.11);
        QVERIFY(!s.ballTracked);
        QVERIFY(std::abs(s.ballX - 0.112) < 1e-6);
        QCOMPARE(s.ballProblem, std::string("ball rigid body 1 is not tracked"));
        QVERIFY(s.handProblem.empty());

        // A corrupt hand quaternion and a missing ball are named, not used.
        NatNetFrame good = frameWithBall(14, 1.1f, 0.8f, 1.95f);
        good.rigidBodies[1].orientation = {0.f, 0.f, static_cast<float>(-std::sin(0.025)),
                                           static_cast<float>(std::cos(0.025))};
        s = tracker.update(good, 0.115);
        NatNetFrame bad = frameWithBall(15, 0.f, 0.f, 0.f);
        bad.rigidBodies.erase(bad.rigidBodies.begin());
        bad.rigidBodies[0].orientation = {0.f, 0.f, 0.f, 0.f};
        const TrayTilt lastGoodHand = s.handTilt;
        s = tracker.update(bad, 0.12);
        QVERIFY(!s.ballTracked && !s.handTracked);
        QCOMPARE(s.ballProblem, std::string("ball rigid body 1 is not in the frame"));
        QVERIFY2(s.handProblem.find("unit quaternion") != std::string::npos, s.handProblem.c_str());
        QCOMPARE(s.handTilt.yRad, lastGoodHand.yRad); // last good value held
        QVERIFY(std::abs(lastGoodHand.yRad - 0.05) < 1e-6);

        // A tilted robot tray: the ball is expressed in the tilted frame.
        const TrayTilt tilt{0.05, -0.02};
        const Vec3 inTray{0.1, -0.05, 0.0};
        const Vec3 level = multiply(rotationFromTilt(tilt), inTray);
        Mat3 axes;
        QVERIFY(cal.trayAxes(axes));
        const Vec3 w = multiply(axes, level);
        const Vec3 p = cal.pointInTray(
            {cal.trayOriginM[0] + w[0], cal.trayOriginM[1] + w[1], cal.trayOriginM[2] + w[2]},
            tilt);
        QVERIFY(std::abs(p[0] - 0.1) < 1e-12 && std::abs(p[1] + 0.05) < 1e-12 &&
                std::abs(p[2]) < 1e-12);
    }

    void calibrationSavesAndLoads() {
        QTemporaryDir dir;
        RigCalibration c;
        c.study = "pilot";
        c.robot.levelTrayInBase = {3.14, 0.01, -0.02};
        c.robot.trayOriginInToolM = {0, 0, 0.12};
        c.mocap = mocapCalibrationFromPoints({1, 0.75, 2}, {1.25, 0.75, 2}, {1, 0.75, 1.75});
        c.mocap.ballMarkerId = 7;
        c.mocap.ballRigidBodyId = -1;
        c.mocap.handTrayLevelQuat = {0, 0.1, 0, 0.995};
        const QString path = dir.filePath("calibration.json");
        QString error;
        QVERIFY2(c.save(path, &error), qPrintable(error));
        const auto back = RigCalibration::load(path, &error);
        QVERIFY2(back.has_value(), qPrintable(error));
        QCOMPARE(back->study, QString("pilot"));
        QCOMPARE(back->robot.levelTrayInBase, c.robot.levelTrayInBase);
        QCOMPARE(back->robot.trayOriginInToolM, c.robot.trayOriginInToolM);
        QCOMPARE(back->mocap.trayYAxis, (Vec3{0, 0, -0.25}));
        QCOMPARE(back->mocap.ballMarkerId, 7);
        QCOMPARE(back->mocap.handTrayLevelQuat, c.mocap.handTrayLevelQuat);
        QVERIFY(!back->created.isEmpty());
    }

    void calibrationErrorsNameTheField() {
        QTemporaryDir dir;
        RigCalibration c;
        QJsonObject good = c.toJson();
        QString error;
        QVERIFY2(RigCalibration::fromJson(good, &error).has_value(), qPrintable(error));

        struct Case {
            const char* section;
            const char* key;
            QJsonValue value;
            const char* expect;
        };
        const Case cases[] = {
            {"mocap", "trayXAxis", QJsonArray{1, 0}, "mocap.trayXAxis"},
            {"robot", "levelTrayInBase", QJsonArray{1, "x", 0}, "robot.levelTrayInBase\"[1]"},
            {"mocap", "trayYAxis", QJsonArray{2, 0, 0}, "not parallel"},
            {"mocap", "handTrayRigidBodyId", 1.5, "mocap.handTrayRigidBodyId"},
            {"mocap", "handTrayLevelQuat", QJsonArray{0, 0, 0, 0}, "handTrayLevelQuat"},
        };
        for (const Case& k : cases) {
            QJsonObject o = good;
            QJsonObject section = o[k.section].toObject();
            section[k.key] = k.value;
            o[k.section] = section;
            QVERIFY(!RigCalibration::fromJson(o, &error).has_value());
            QVERIFY2(error.contains(k.expect), qPrintable(error));
        }
        QJsonObject wrong = good;
        wrong["format"] = "something-else";
        QVERIFY(!RigCalibration::fromJson(wrong, &error));
        QVERIFY(error.contains("format"));

        const QString path = dir.filePath("broken.json");
        QFile f(path);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write("{ \"format\": ");
        f.close();
        QVERIFY(!RigCalibration::load(path, &error));
        QVERIFY2(error.contains("broken.json"), qPrintable(error));
        QVERIFY(!RigCalibration::load(dir.filePath("missing.json"), &error));
        QVERIFY(error.contains("missing.json"));

        // A key written twice: QJsonDocument would keep the second silently.
        QByteArray text = QJsonDocument(good).toJson(QJsonDocument::Indented);
        const int at = text.indexOf("\"ballMarkerId\"");
        QVERIFY(at > 0);
        text.insert(at, "\"ballMarkerId\": 99,\n        ");
        const QString twice = dir.filePath("twice.json");
        QFile t(twice);
        QVERIFY(t.open(QIODevice::WriteOnly));
        t.write(text);
        t.close();
        QVERIFY(QJsonDocument::fromJson(text).isObject()); // valid JSON, one value lost
        QVERIFY(!RigCalibration::load(twice, &error));
        QVERIFY2(error.contains("twice.json") && error.contains("mocap.ballMarkerId") &&
                     error.contains("appears twice"),
                 qPrintable(error));
    }

    // The expert's hand tray (the human-human trials' second person): optional
    // in the calibration file, read like the subject's, its dropouts named.
    void expertHandTrayIsOptionalAndTrackedLikeTheSubjects() {
        QTemporaryDir dir;
        RigCalibration c;
        QString error;
        QVERIFY(!c.toJson()["mocap"].toObject().contains("expertHandTrayRigidBodyId"));
        c.mocap.expertHandTrayRigidBodyId = 3;
        c.mocap.expertHandTrayLevelQuat = {0.1, 0, 0, 0.995};
        const QString path = dir.filePath("two-trays.json");
        QVERIFY2(c.save(path, &error), qPrintable(error));
        const auto back = RigCalibration::load(path, &error);
        QVERIFY2(back.has_value(), qPrintable(error));
        QCOMPARE(back->mocap.expertHandTrayRigidBodyId, 3);
        QCOMPARE(back->mocap.expertHandTrayLevelQuat, c.mocap.expertHandTrayLevelQuat);
        const auto none = RigCalibration::fromJson(RigCalibration{}.toJson(), &error);
        QVERIFY(none.has_value());
        QCOMPARE(none->mocap.expertHandTrayRigidBodyId, -1);

        const QJsonObject good = c.toJson();
        struct Case {
            const char* key;
            QJsonValue value; // undefined: the key removed
            const char* expect;
        };
        const Case cases[] = {
            {"expertHandTrayLevelQuat", QJsonValue::Undefined, "give both or neither"},
            {"expertHandTrayRigidBodyId", 2, "of its own (the subject's hand tray is 2"},
            {"expertHandTrayRigidBodyId", -1, "expertHandTrayRigidBodyId\" -1 must be"},
            {"expertHandTrayRigidBodyId", 2.5, "mocap.expertHandTrayRigidBodyId"},
            {"expertHandTrayLevelQuat", QJsonArray{0, 0, 0, 0},
             "expertHandTrayLevelQuat\" is zero"},
            {"expertHandTrayLevelQuat", QJsonArray{0, 1}, "mocap.expertHandTrayLevelQuat"},
        };
        for (const Case& k : cases) {
            QJsonObject o = good;
            QJsonObject m = o["mocap"].toObject();
            if (k.value.isUndefined())
                m.remove(k.key);
            else
                m[k.key] = k.value;
            o["mocap"] = m;
            QVERIFY2(!RigCalibration::fromJson(o, &error).has_value(), k.expect);
            QVERIFY2(error.contains(k.expect), qPrintable(error));
        }

        // Tracked: the expert tilts about tray x; the subject's tray stays level.
        MocapTrayCalibration cal;
        cal.trayXAxis = {1, 0, 0};
        cal.trayYAxis = {0, 0, -1};
        MocapTracker plain(cal);
        NatNetFrame f = frameWithBall(0, 0.f, 0.f, 0.f);
        MocapSample s = plain.update(f, 0.0);
        QVERIFY(!s.expertTracked && !s.haveExpert && s.expertProblem.empty());

        cal.expertHandTrayRigidBodyId = 3;
        MocapTracker tracker(cal);
        s = tracker.update(f, 0.0); // no body 3 in the frame
        QVERIFY(s.handTracked && !s.expertTracked && !s.haveExpert);
        QCOMPARE(s.expertProblem,
                 std::string("expert's hand tray rigid body 3 is not in the frame"));
        NatNetRigidBody expert;
        expert.id = 3;
        expert.params = 1;
        expert.orientation = {static_cast<float>(std::sin(0.04)), 0.f, 0.f,
                              static_cast<float>(std::cos(0.04))}; // 0.08 about world x = tray x
        f.rigidBodies.push_back(expert);
        s = tracker.update(f, 0.01);
        QVERIFY(s.expertTracked && s.haveExpert && s.expertProblem.empty());
        QVERIFY2(std::abs(s.expertTilt.xRad - 0.08) < 1e-6,
                 qPrintable(QString::number(s.expertTilt.xRad)));
        QVERIFY(std::abs(s.expertTilt.yRad) < 1e-6);
        QVERIFY(std::abs(s.handTilt.xRad) < 1e-6 && std::abs(s.handTilt.yRad) < 1e-6);
        f.rigidBodies.back().params = 0; // occluded: flagged, last good tilt held
        s = tracker.update(f, 0.02);
        QVERIFY(!s.expertTracked && s.handTracked);
        QCOMPARE(s.expertProblem, std::string("expert's hand tray rigid body 3 is not tracked"));
        QVERIFY(std::abs(s.expertTilt.xRad - 0.08) < 1e-6);
    }

    void teleoperationIsTheLabPController() {
        TeleoperationController tele;           // Kp 5, clip ±0.99, no delay
        QVERIFY(!tele.command(0.0, 0.0).valid); // no hand yet
        QVERIFY(tele.addHandSample(0.0, 0.1));
        TeleoperationCommand c = tele.command(0.0, 0.04);
        QVERIFY(c.valid);
        QVERIFY(std::abs(c.command - 5.0 * 0.06) < 1e-12);
        QVERIFY(tele.addHandSample(0.01, 0.5));
        QCOMPARE(tele.command(0.01, 0.0).command, 0.99);
        QVERIFY(tele.addHandSample(0.02, -0.5));
        QCOMPARE(tele.command(0.02, 0.0).command, -0.99);
        QVERIFY(!tele.addHandSample(0.03, std::nan("")));
        QCOMPARE(tele.command(0.03, 0.0).command, -0.99); // last good sample kept
    }

    void teleoperationDelayAndDerivative() {
        TeleoperationConfig cfg;
        cfg.extraDelayS = 0.1;
        TeleoperationController tele(cfg);
        for (int i = 0; i <= 20; ++i) {
            tele.addHandSample(0.01 * i, 0.001 * i); // hand tilting at 0.1 rad/s
        }
        // At t = 0.2 the controller sees the hand of t = 0.1 (0.01 rad).
        const TeleoperationCommand c = tele.command(0.2, 0.0);
        QVERIFY(c.valid);
        QVERIFY2(std::abs(c.command - 5.0 * 0.01) < 1e-9, qPrintable(QString::number(c.command)));

        TeleoperationConfig pd;
        pd.kp = 0.0;
        pd.kd = 2.0;
        TeleoperationController d(pd);
        d.addHandSample(0.0, 0.0);
        d.command(0.0, 0.0);
        d.addHandSample(0.1, 0.01);
        // error rate 0.1 rad/s × Kd 2 = 0.2
        QVERIFY(std::abs(d.command(0.1, 0.0).command - 0.2) < 1e-9);

        TeleoperationConfig bad;
        bad.maxCommand = 3.0;
        QVERIFY(!bad.validate().empty());
        QCOMPARE(TeleoperationController(bad).config().maxCommand, 0.99);
    }
};

QTEST_GUILESS_MAIN(TestMocap)
#include "test_mocap.moc"
