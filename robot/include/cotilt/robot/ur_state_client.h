#pragma once
// Client of the UR controller's realtime interface (TCP 30003, or 30013
// read-only): frames and parses the stream, keeps the newest state with the
// time it arrived (a latest-value buffer any thread may read), and reports
// connection loss, a stalled stream and bad packets as signals. It reconnects
// only when asked: a robot that dropped the link may have stopped for a
// reason the experimenter must see.

#include "cotilt/robot/ur_state.h"
#include "cotilt/robot/ur_stream_framer.h"

#include <QMutex>
#include <QObject>
#include <QString>
#include <QTcpSocket>
#include <QTimer>

#include <functional>
#include <optional>

namespace cotilt::robot {

struct UrStateSample {
    UrState state;
    double receivedAtS = 0.0; // the client's clock when the message was complete
    quint64 sequence = 0;     // 1 for the first message after connecting
};

class UrStateClient : public QObject {
    Q_OBJECT

public:
    // Monotonic seconds; defaults to a QElapsedTimer started at construction.
    using Clock = std::function<double()>;

    static constexpr quint16 defaultPort = 30003;

    explicit UrStateClient(QObject* parent = nullptr);
    ~UrStateClient() override;

    void setClock(Clock clock);
    // No message for this long while connected → streamStalled (once per stall).
    void setStallTimeoutMs(int ms);

    void connectToRobot(const QString& host, quint16 port = defaultPort);
    void disconnectFromRobot();
    // Drops the current connection (if any) and connects again to the last host.
    void reconnect();
    bool isConnected() const;
    QString host() const { return m_host; }
    quint16 port() const { return m_port; }

    // The newest state; thread-safe.
    std::optional<UrStateSample> latest() const;
    quint64 messagesReceived() const;
    quint64 parseErrors() const;

signals:
    void connected();
    void stateReceived(const cotilt::robot::UrStateSample& sample);
    // The link went away (closed by the robot, network error, or the connection
    // attempt failed). Emitted once per connection attempt.
    void connectionLost(const QString& reason);
    // Connected, but no message for silentForS seconds.
    void streamStalled(double silentForS);
    // A packet was rejected or the stream had to be resynchronised.
    void parseError(const QString& what);

private:
    void onReadyRead();
    void onSocketError();
    void onDisconnected();
    void onStallCheck();
    void reportLost(const QString& reason);

    QTcpSocket* m_socket = nullptr;
    QTimer m_stallTimer;
    Clock m_clock;
    QString m_host;
    quint16 m_port = defaultPort;
    int m_stallTimeoutMs = 100;
    bool m_lostReported = false;
    bool m_stallReported = false;
    double m_lastMessageS = 0.0;
    UrStreamFramer m_framer;
    quint64 m_resyncsSeen = 0;

    mutable QMutex m_mutex; // guards m_latest, m_messages, m_parseErrors
    std::optional<UrStateSample> m_latest;
    quint64 m_messages = 0;
    quint64 m_parseErrors = 0;
};

} // namespace cotilt::robot

Q_DECLARE_METATYPE(cotilt::robot::UrStateSample)
