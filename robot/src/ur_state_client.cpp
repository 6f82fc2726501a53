#include "cotilt/robot/ur_state_client.h"

#include <QElapsedTimer>
#include <QMutexLocker>

#include <memory>

namespace cotilt::robot {

UrStateClient::UrStateClient(QObject* parent)
    : QObject(parent) {
    auto timer = std::make_shared<QElapsedTimer>();
    timer->start();
    m_clock = [timer] { return static_cast<double>(timer->nsecsElapsed()) * 1e-9; };
    m_stallTimer.setInterval(m_stallTimeoutMs / 4);
    connect(&m_stallTimer, &QTimer::timeout, this, &UrStateClient::onStallCheck);
}

UrStateClient::~UrStateClient() {
    if (m_socket) {
        m_socket->disconnect(this);
        m_socket->abort();
    }
}

void UrStateClient::setClock(Clock clock) {
    if (clock) {
        m_clock = std::move(clock);
    }
}

void UrStateClient::setStallTimeoutMs(int ms) {
    m_stallTimeoutMs = std::max(1, ms);
    m_stallTimer.setInterval(std::max(1, m_stallTimeoutMs / 4));
}

void UrStateClient::connectToRobot(const QString& host, quint16 port) {
    disconnectFromRobot();
    m_host = host;
    m_port = port;
    m_framer.clear();
    m_resyncsSeen = 0;
    m_lostReported = false;
    m_stallReported = false;
    {
        QMutexLocker lock(&m_mutex);
        m_latest.reset();
        m_messages = 0;
    }
    m_socket = new QTcpSocket(this);
    m_socket->setSocketOption(QAbstractSocket::LowDelayOption, 1);
    connect(m_socket, &QTcpSocket::readyRead, this, &UrStateClient::onReadyRead);
    connect(m_socket, &QTcpSocket::errorOccurred, this, &UrStateClient::onSocketError);
    connect(m_socket, &QTcpSocket::disconnected, this, &UrStateClient::onDisconnected);
    connect(m_socket, &QTcpSocket::connected, this, [this] {
        m_lastMessageS = m_clock();
        m_stallTimer.start();
        emit connected();
    });
    m_socket->connectToHost(host, port);
}

void UrStateClient::disconnectFromRobot() {
    m_stallTimer.stop();
    if (m_socket) {
        m_socket->disconnect(this);
        m_socket->abort();
        m_socket->deleteLater();
        m_socket = nullptr;
    }
}

void UrStateClient::reconnect() {
    if (m_host.isEmpty()) {
        emit connectionLost(QStringLiteral("UR state: reconnect requested but no robot address "
                                           "was ever given"));
        return;
    }
    connectToRobot(m_host, m_port);
}

bool UrStateClient::isConnected() const {
    return m_socket && m_socket->state() == QAbstractSocket::ConnectedState;
}

std::optional<UrStateSample> UrStateClient::latest() const {
    QMutexLocker lock(&m_mutex);
    return m_latest;
}

quint64 UrStateClient::messagesReceived() const {
    QMutexLocker lock(&m_mutex);
    return m_messages;
}

quint64 UrStateClient::parseErrors() const {
    QMutexLocker lock(&m_mutex);
    return m_parseErrors;
}

void UrStateClient::onReadyRead() {
    const QByteArray bytes = m_socket->readAll();
    m_framer.feed(std::span(reinterpret_cast<const std::uint8_t*>(bytes.constData()),
                            static_cast<std::size_t>(bytes.size())));
    if (m_framer.resyncCount() != m_resyncsSeen) {
        m_resyncsSeen = m_framer.resyncCount();
        {
            QMutexLocker lock(&m_mutex);
            ++m_parseErrors;
        }
        emit parseError(QStringLiteral("%1 (from %2:%3); skipping to the next message")
                            .arg(QString::fromStdString(m_framer.lastError()), m_host)
                            .arg(m_port));
    }
    std::vector<std::uint8_t> message;
    while (m_framer.next(message)) {
        const UrStateParse parsed = parseUrState(message);
        if (!parsed) {
            {
                QMutexLocker lock(&m_mutex);
                ++m_parseErrors;
            }
            emit parseError(QString::fromStdString(parsed.error));
            continue;
        }
        UrStateSample sample;
        sample.state = *parsed.state;
        sample.receivedAtS = m_clock();
        {
            QMutexLocker lock(&m_mutex);
            sample.sequence = ++m_messages;
            m_latest = sample;
        }
        m_lastMessageS = sample.receivedAtS;
        m_stallReported = false;
        emit stateReceived(sample);
    }
}

void UrStateClient::reportLost(const QString& reason) {
    m_stallTimer.stop();
    if (m_lostReported) {
        return;
    }
    m_lostReported = true;
    emit connectionLost(reason);
}

void UrStateClient::onSocketError() {
    if (!m_socket) {
        return;
    }
    reportLost(QStringLiteral("UR state connection to %1:%2: %3")
                   .arg(m_host)
                   .arg(m_port)
                   .arg(m_socket->errorString()));
}

void UrStateClient::onDisconnected() {
    reportLost(
        QStringLiteral("UR state connection to %1:%2 closed by the robot").arg(m_host).arg(m_port));
}

void UrStateClient::onStallCheck() {
    if (!isConnected()) {
        return;
    }
    const double silent = m_clock() - m_lastMessageS;
    if (!m_stallReported && silent * 1000.0 >= m_stallTimeoutMs) {
        m_stallReported = true;
        emit streamStalled(silent);
    }
}

} // namespace cotilt::robot
