// The UR state and motion clients against a tiny in-test TCP server on
// 127.0.0.1: chunked and corrupted streams, connection drops, stalls, and the
// URScript lines the arm would receive.

#include "cotilt/robot/ur_motion_client.h"
#include "cotilt/robot/ur_state_client.h"

#include <QRegularExpression>
#include <QSignalSpy>
#include <QTcpServer>
#include <QTcpSocket>
#include <QtTest>

#include <cmath>
#include <numbers>
#include <random>

using namespace cotilt::robot;

namespace {

QByteArray message(double timeS, std::size_t length = urLength5_9, int safetyMode = 1) {
    UrState s;
    s.timeSeconds = timeS;
    s.robotMode = 7;
    s.safetyMode = safetyMode;
    s.toolVectorActual = {0.4, 0.0, 0.3, 0.0, 0.0, 0.0};
    const auto bytes = encodeUrState(s, length);
    return QByteArray(reinterpret_cast<const char*>(bytes.data()),
                      static_cast<qsizetype>(bytes.size()));
}

// Accepts one client at a time on an ephemeral loopback port.
struct Server {
    QTcpServer server;
    QTcpSocket* peer = nullptr;
    Server() { server.listen(QHostAddress::LocalHost, 0); }
    quint16 port() const { return server.serverPort(); }
    bool accept() {
        if (!server.hasPendingConnections() && !server.waitForNewConnection(5000)) {
            return false;
        }
        peer = server.nextPendingConnection();
        return peer != nullptr;
    }
};

} // namespace

class TestUrClients : public QObject {
    Q_OBJECT

private slots:
    void reassemblesAChunkedStream() {
        Server srv;
        UrStateClient client;
        double fakeNow = 10.0;
        client.setClock([&] { return fakeNow; });
        QSignalSpy states(&client, &UrStateClient::stateReceived);
        client.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());

        QByteArray stream;
        for (int i = 0; i < 60; ++i) {
            stream += message(0.008 * i, i % 2 ? urLength3_2 : urLength5_9);
        }
        std::mt19937 rng(5);
        for (qsizetype pos = 0; pos < stream.size();) {
            const qsizetype n = std::min<qsizetype>(1 + rng() % 700, stream.size() - pos);
            srv.peer->write(stream.mid(pos, n));
            srv.peer->flush();
            pos += n;
            QCoreApplication::processEvents(); // let the client see each piece
        }
        while (states.count() < 60) {
            QVERIFY(states.wait(5000));
        }
        QCOMPARE(states.count(), 60);
        for (int i = 0; i < 60; ++i) {
            const auto s = states.at(i).at(0).value<UrStateSample>();
            QCOMPARE(s.state.timeSeconds, 0.008 * i);
            QCOMPARE(s.sequence, quint64(i + 1));
        }
        const auto latest = client.latest();
        QVERIFY(latest.has_value());
        QCOMPARE(latest->state.timeSeconds, 0.008 * 59);
        QCOMPARE(latest->receivedAtS, 10.0); // stamped with the injected clock
        QCOMPARE(client.parseErrors(), quint64(0));
    }

    void reportsGarbageAndRecovers() {
        Server srv;
        UrStateClient client;
        QSignalSpy states(&client, &UrStateClient::stateReceived);
        QSignalSpy errors(&client, &UrStateClient::parseError);
        client.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());
        srv.peer->write(message(1.0) + QByteArray("\x7f\xff\xff\xffjunk", 8) + message(2.0));
        while (states.count() < 2) {
            QVERIFY(states.wait(5000));
        }
        QCOMPARE(states.at(1).at(0).value<UrStateSample>().state.timeSeconds, 2.0);
        QVERIFY(errors.count() >= 1);
        QVERIFY2(errors.at(0).at(0).toString().contains("2147483647"),
                 qPrintable(errors.at(0).at(0).toString()));
    }

    void detectsConnectionDropAndReconnectsOnRequest() {
        Server srv;
        UrStateClient client;
        QSignalSpy connectedSpy(&client, &UrStateClient::connected);
        QSignalSpy lost(&client, &UrStateClient::connectionLost);
        QSignalSpy states(&client, &UrStateClient::stateReceived);
        client.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());
        QVERIFY(connectedSpy.count() == 1 || connectedSpy.wait(5000));
        srv.peer->write(message(1.0));
        QVERIFY(states.wait(5000));
        srv.peer->close(); // the robot drops the link
        QVERIFY(lost.wait(5000));
        QCOMPARE(lost.count(), 1);
        QVERIFY2(lost.at(0).at(0).toString().contains(QString::number(srv.port())),
                 qPrintable(lost.at(0).at(0).toString()));
        QVERIFY(!client.isConnected());

        client.reconnect();
        QVERIFY(srv.accept());
        QVERIFY(connectedSpy.wait(5000));
        srv.peer->write(message(5.0));
        QVERIFY(states.wait(5000));
        QCOMPARE(client.latest()->state.timeSeconds, 5.0);
        QCOMPARE(client.latest()->sequence, quint64(1));
    }

    void reportsARefusedConnection() {
        quint16 port = 0;
        {
            Server closed; // take a free port, then close it
            port = closed.port();
        }
        UrStateClient client;
        QSignalSpy lost(&client, &UrStateClient::connectionLost);
        client.connectToRobot("127.0.0.1", port);
        QVERIFY(lost.wait(5000));
        QVERIFY(!client.latest().has_value());
    }

    void detectsAStalledStream() {
        Server srv;
        UrStateClient client;
        double fakeNow = 0.0;
        client.setClock([&] { return fakeNow; });
        client.setStallTimeoutMs(50);
        QSignalSpy stalled(&client, &UrStateClient::streamStalled);
        QSignalSpy states(&client, &UrStateClient::stateReceived);
        client.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());
        srv.peer->write(message(1.0));
        QVERIFY(states.wait(5000));
        QVERIFY(!stalled.wait(100)); // the clock has not moved: no stall
        fakeNow = 0.2;               // 200 ms of silence
        QVERIFY(stalled.wait(5000));
        QCOMPARE(stalled.count(), 1);
        QVERIFY(stalled.at(0).at(0).toDouble() >= 0.2);
        QVERIFY(client.isConnected()); // stalled, not disconnected
    }

    void sendsWellFormedSpeedlLines() {
        Server srv;
        UrMotionClient motion;
        motion.setAccelerationRadPerS2(4.0);
        motion.setCommandHoldS(0.012);
        // Tray turned 90° about the base z axis: tray x is base y.
        ToolTrayCalibration cal;
        cal.levelTrayInBase = {0, 0, std::numbers::pi / 2};
        cal.trayRotationInTool = {0, 0, std::numbers::pi / 2};
        motion.setCalibration(cal);
        QSignalSpy connectedSpy(&motion, &UrMotionClient::connected);
        motion.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());
        QVERIFY(connectedSpy.count() == 1 || connectedSpy.wait(5000));

        const std::array<double, 6> tool{0.4, 0.0, 0.3, 0.0, 0.0, 0.0};
        QString error;
        QVERIFY2(motion.sendTiltRates(0.1, -0.05, tool, &error), qPrintable(error));
        QVERIFY(motion.sendStop(&error));
        QByteArray received;
        while (received.count('\n') < 2) {
            QVERIFY(srv.peer->waitForReadyRead(5000));
            received += srv.peer->readAll();
        }
        const QList<QByteArray> lines = received.split('\n');
        const QRegularExpression speedl(
            R"(^speedl\(\[(-?\d+\.\d{6},){5}-?\d+\.\d{6}\],\d+\.\d{6},\d+\.\d{6}\)$)");
        QVERIFY2(speedl.match(QString::fromLatin1(lines[0])).hasMatch(), lines[0].constData());
        const QString inner = QString::fromLatin1(lines[0]).section('[', 1).section(']', 0, 0);
        const QStringList v = inner.split(',');
        QCOMPARE(v.size(), 6);
        // Rotation in the base frame: Rz(90°)·(0.1, −0.05, 0) = (0.05, 0.1, 0).
        QCOMPARE(v[3].toDouble(), 0.05);
        QCOMPARE(v[4].toDouble(), 0.1);
        QCOMPARE(v[5].toDouble(), 0.0);
        QVERIFY(lines[0].endsWith(",4.000000,0.012000)"));
        QCOMPARE(lines[1], QByteArray("stopl(4.000000)"));
    }

    void refusesNonFiniteRatesAndReportsDrops() {
        Server srv;
        UrMotionClient motion;
        QString error;
        QVERIFY(!motion.sendStop(&error)); // not connected yet
        QVERIFY(error.contains("not connected"));
        QSignalSpy connectedSpy(&motion, &UrMotionClient::connected);
        QSignalSpy lost(&motion, &UrMotionClient::connectionLost);
        motion.connectToRobot("127.0.0.1", srv.port());
        QVERIFY(srv.accept());
        QVERIFY(connectedSpy.count() == 1 || connectedSpy.wait(5000));
        QVERIFY(!motion.sendTiltRates(std::nan(""), 0.0, {}, &error));
        QVERIFY(error.contains("non-finite"));
        QCOMPARE(motion.linesSent(), quint64(0));
        srv.peer->close();
        QVERIFY(lost.wait(5000));
        QVERIFY(!motion.isConnected());
        QVERIFY(!motion.sendTiltRates(0.1, 0.0, {}, &error));
    }

    void tiltFromToolVectorAndTwistAboutTheTrayCentre() {
        // Tray mounted flat on the flange; level when the tool points down
        // (rotation π about base x).
        ToolTrayCalibration cal;
        const std::array<double, 6> levelPose{0.5, 0.1, 0.4, std::numbers::pi, 0.0, 0.0};
        cal.captureLevel(levelPose);
        TrayTilt t = cal.tiltFromToolVector(levelPose);
        QVERIFY(std::abs(t.xRad) < 1e-12 && std::abs(t.yRad) < 1e-12);
        // Tilt the tool by Rx(0.05)·Ry(-0.03) in the tray's level frame.
        const Mat3 level = rotationFromVector(cal.levelTrayInBase);
        const Mat3 tilted = multiply(level, rotationFromTilt({0.05, -0.03}));
        const Vec3 rv = rotationToVector(tilted);
        t = cal.tiltFromToolVector({0.5, 0.1, 0.4, rv[0], rv[1], rv[2]});
        QVERIFY(std::abs(t.xRad - 0.05) < 1e-12);
        QVERIFY(std::abs(t.yRad + 0.03) < 1e-12);
        // With the tray centre 0.1 m along the tool z axis, turning about it
        // moves the TCP: v = (R·o) × ω.
        cal.trayOriginInToolM = {0, 0, 0.1};
        const auto twist = cal.baseTwistForTiltRates(0.2, 0.0, levelPose);
        // Tool z points down (base −z): centre is 0.1 m below the TCP;
        // ω about tray x (= base x) → v = (0,0,−0.1) × (0.2,0,0) = (0, −0.02, 0).
        QVERIFY(std::abs(twist[3] - 0.2) < 1e-12);
        QVERIFY(std::abs(twist[0]) < 1e-12);
        QVERIFY(std::abs(twist[1] + 0.02) < 1e-12);
        QVERIFY(std::abs(twist[2]) < 1e-12);
    }
};

QTEST_GUILESS_MAIN(TestUrClients)
#include "test_ur_clients.moc"
