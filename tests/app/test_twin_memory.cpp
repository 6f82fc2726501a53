// Issue 15, case 8: cotilt-twin's memory stays bounded. A state client that
// never reads used to make the twin queue the 500 Hz stream for it without
// end (266 MB in 50 s); a NatNet client that vanished without DISCONNECT was
// sent frames for ever. Now the first is disconnected once it is far behind,
// the second forgotten once silent for 10 s; clients that read, or keep
// saying KEEPALIVE, stay.

#include "cotilt/robot/natnet.h"
#include "test_twin_support.h"

#include <QElapsedTimer>
#include <QHostAddress>
#include <QNetworkDatagram>
#include <QUdpSocket>
#include <QtTest>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

using namespace cotilt;

namespace {

// A TCP client on 127.0.0.1:port with a small receive buffer; -1 on failure.
int connectSmall(quint16 port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd < 0)
        return -1;
    int size = 4096;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &size, sizeof size);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
        ::close(fd);
        return -1;
    }
    ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
    return fd;
}

// Reads what is there; false once the peer has closed the connection.
bool drain(int fd) {
    char buffer[65536];
    for (;;) {
        const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
        if (n > 0)
            continue;
        return n < 0; // 0: closed; -1 (EAGAIN): nothing more now
    }
}

QByteArray natnetCommand(std::uint16_t id) {
    const auto p = robot::encodeNatNetPacket(id, {});
    return QByteArray(reinterpret_cast<const char*>(p.data()), static_cast<qsizetype>(p.size()));
}

twin::TwinSettings settings() {
    twin::TwinSettings s;
    s.layout = testing::paperLayout();
    s.urRateHz = 500; // the e-Series rate: the most bytes per second
    return s;
}

} // namespace

class TestTwinMemory : public QObject {
    Q_OBJECT
private slots:
    void aStateClientThatNeverReadsIsDisconnected() {
        testing::InProcessTwin twin(settings());
        const int reader = connectSmall(twin.server().urPort());
        const int stalled = connectSmall(twin.server().urPort());
        QVERIFY(reader >= 0 && stalled >= 0);
        QTRY_COMPARE_WITH_TIMEOUT(twin.server().status().stateClients, 2, 5000);
        // About 0.56 MB/s for the stalled one; the limit is 1 MiB behind.
        QElapsedTimer clock;
        clock.start();
        bool readerOpen = true;
        while (clock.elapsed() < 60000 && twin.server().status().stateClients == 2) {
            readerOpen = drain(reader) && readerOpen;
            QTest::qWait(20);
        }
        qInfo("the stalled client was dropped after %lld ms", clock.elapsed());
        QCOMPARE(twin.server().status().stateClients, 1);
        // The reader is still served.
        for (int i = 0; i < 25; ++i) {
            readerOpen = drain(reader) && readerOpen;
            QTest::qWait(20);
        }
        QVERIFY(readerOpen);
        QCOMPARE(twin.server().status().stateClients, 1);
        ::close(reader);
        ::close(stalled);
    }

    void aNatNetClientThatVanishesIsForgotten() {
        testing::InProcessTwin twin(settings());
        QUdpSocket vanishing, staying;
        QVERIFY(vanishing.bind(QHostAddress::LocalHost, 0));
        QVERIFY(staying.bind(QHostAddress::LocalHost, 0));
        const QHostAddress server = QHostAddress::LocalHost;
        const quint16 port = twin.server().natnetPort();
        vanishing.writeDatagram(natnetCommand(robot::natnet_message::connect), server, port);
        staying.writeDatagram(natnetCommand(robot::natnet_message::connect), server, port);
        QTRY_COMPARE_WITH_TIMEOUT(twin.server().status().mocapClients, 2, 5000);
        vanishing.close(); // gone, without DISCONNECT
        QElapsedTimer clock;
        clock.start();
        while (clock.elapsed() < 30000 && twin.server().status().mocapClients == 2) {
            // Every second, as cotilt's NatNet client does in unicast.
            staying.writeDatagram(natnetCommand(robot::natnet_message::keepAlive), server, port);
            QTest::qWait(1000);
        }
        qInfo("the vanished client was forgotten after %lld ms", clock.elapsed());
        QCOMPARE(twin.server().status().mocapClients, 1);
        // The one that stayed still gets frames.
        while (staying.hasPendingDatagrams())
            staying.receiveDatagram();
        QTRY_VERIFY_WITH_TIMEOUT(staying.hasPendingDatagrams(), 2000);
    }
};

QTEST_GUILESS_MAIN(TestTwinMemory)
#include "test_twin_memory.moc"
