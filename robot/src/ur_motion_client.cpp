#include "cotilt/robot/ur_motion_client.h"

#include <cmath>

namespace cotilt::robot {

namespace {
QByteArray number(double v) {
    if (v == 0.0) {
        v = 0.0; // no "-0.000000"
    }
    QByteArray s = QByteArray::number(v, 'f', 6);
    return s == "-0.000000" ? QByteArray("0.000000") : s;
}
} // namespace

UrMotionClient::UrMotionClient(QObject* parent)
    : QObject(parent) {}

UrMotionClient::~UrMotionClient() {
    if (m_socket) {
        m_socket->disconnect(this);
        m_socket->abort();
    }
}

void UrMotionClient::setAccelerationRadPerS2(double a) {
    if (std::isfinite(a) && a > 0.0) {
        m_acceleration = a;
    }
}

void UrMotionClient::setCommandHoldS(double seconds) {
    if (std::isfinite(seconds) && seconds > 0.0) {
        m_holdS = seconds;
    }
}

void UrMotionClient::connectToRobot(const QString& host, quint16 port) {
    disconnectFromRobot();
    m_host = host;
    m_port = port;
    m_lostReported = false;
    m_socket = new QTcpSocket(this);
    m_socket->setSocketOption(QAbstractSocket::LowDelayOption, 1);
    connect(m_socket, &QTcpSocket::connected, this, &UrMotionClient::connected);
    connect(m_socket, &QTcpSocket::errorOccurred, this, [this] {
        reportLost(QStringLiteral("UR motion connection to %1:%2: %3")
                       .arg(m_host)
                       .arg(m_port)
                       .arg(m_socket->errorString()));
    });
    connect(m_socket, &QTcpSocket::disconnected, this, [this] {
        reportLost(QStringLiteral("UR motion connection to %1:%2 closed by the robot")
                       .arg(m_host)
                       .arg(m_port));
    });
    // The controller sends state on its script ports too; it is not needed here.
    connect(m_socket, &QTcpSocket::readyRead, this, [this] { m_socket->readAll(); });
    m_socket->connectToHost(host, port);
}

void UrMotionClient::disconnectFromRobot() {
    if (m_socket) {
        m_socket->disconnect(this);
        // A stopl written just before must reach the robot: close gracefully.
        if (m_socket->state() == QAbstractSocket::ConnectedState) {
            m_socket->flush();
            if (m_socket->bytesToWrite() > 0) {
                m_socket->waitForBytesWritten(100);
            }
            m_socket->disconnectFromHost();
        } else {
            m_socket->abort();
        }
        m_socket->deleteLater();
        m_socket = nullptr;
    }
}

void UrMotionClient::reconnect() {
    if (m_host.isEmpty()) {
        emit connectionLost(QStringLiteral("UR motion: reconnect requested but no robot address "
                                           "was ever given"));
        return;
    }
    connectToRobot(m_host, m_port);
}

bool UrMotionClient::isConnected() const {
    return m_socket && m_socket->state() == QAbstractSocket::ConnectedState;
}

void UrMotionClient::reportLost(const QString& reason) {
    if (m_lostReported) {
        return;
    }
    m_lostReported = true;
    emit connectionLost(reason);
}

QByteArray UrMotionClient::speedlLine(const std::array<double, 6>& twist, double acceleration,
                                      double holdS) {
    QByteArray line = "speedl([";
    for (std::size_t i = 0; i < 6; ++i) {
        line += number(twist[i]);
        line += i < 5 ? "," : "],";
    }
    line += number(acceleration) + "," + number(holdS) + ")\n";
    return line;
}

QByteArray UrMotionClient::stoplLine(double acceleration) {
    return "stopl(" + number(acceleration) + ")\n";
}

bool UrMotionClient::write(const QByteArray& line, QString* error) {
    if (!isConnected()) {
        if (error) {
            *error = QStringLiteral("UR motion: not connected to %1:%2")
                         .arg(m_host.isEmpty() ? QStringLiteral("(no robot)") : m_host)
                         .arg(m_port);
        }
        return false;
    }
    if (m_socket->write(line) != line.size()) {
        if (error) {
            *error = QStringLiteral("UR motion: write failed: %1").arg(m_socket->errorString());
        }
        return false;
    }
    m_socket->flush();
    ++m_linesSent;
    return true;
}

bool UrMotionClient::sendTiltRates(double rateX, double rateY,
                                   const std::array<double, 6>& toolVector, QString* error) {
    bool finite = std::isfinite(rateX) && std::isfinite(rateY);
    for (double v : toolVector) {
        finite = finite && std::isfinite(v);
    }
    if (!finite) {
        if (error) {
            *error = QStringLiteral("UR motion: refused a non-finite rate or tool pose "
                                    "(rates %1, %2); nothing sent")
                         .arg(rateX)
                         .arg(rateY);
        }
        return false;
    }
    const auto twist = m_calibration.baseTwistForTiltRates(rateX, rateY, toolVector);
    return write(speedlLine(twist, m_acceleration, m_holdS), error);
}

bool UrMotionClient::sendStop(QString* error) {
    return write(stoplLine(m_acceleration), error);
}

} // namespace cotilt::robot
