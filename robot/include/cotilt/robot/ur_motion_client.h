#pragma once
// Sends motion to the UR controller as URScript lines over TCP (the primary
// interface 30002 by default; 30003 also accepts script): `speedl` with the
// tray-axis rates rotated into the base frame, resent every motion tick with
// t ≈ 1.5 ticks so the arm stops by itself if the PC falls silent (dead-man),
// and `stopl` to stop. e-Series controllers need Remote Control enabled.

#include "cotilt/robot/tool_tray_calibration.h"

#include <QByteArray>
#include <QObject>
#include <QString>
#include <QTcpSocket>

#include <array>

namespace cotilt::robot {

class UrMotionClient : public QObject {
    Q_OBJECT

public:
    static constexpr quint16 defaultPort = 30002;

    explicit UrMotionClient(QObject* parent = nullptr);
    ~UrMotionClient() override;

    void setCalibration(const ToolTrayCalibration& calibration) { m_calibration = calibration; }
    const ToolTrayCalibration& calibration() const { return m_calibration; }
    // speedl/stopl acceleration (rad/s² for the rotation, m/s² for the linear part).
    void setAccelerationRadPerS2(double a);
    // The speedl t: how long the arm keeps a command before stopping by itself.
    // Use about 1.5 motion ticks (0.012 s at 125 Hz).
    void setCommandHoldS(double seconds);
    double accelerationRadPerS2() const { return m_acceleration; }
    double commandHoldS() const { return m_holdS; }

    void connectToRobot(const QString& host, quint16 port = defaultPort);
    void disconnectFromRobot();
    void reconnect();
    bool isConnected() const;

    // Tilts the tray at these rates (rad/s) about its own x and y axes, given
    // the tool pose just measured. False, with a reason, if not connected or
    // a value is not finite (nothing is sent then).
    bool sendTiltRates(double rateXRadPerS, double rateYRadPerS,
                       const std::array<double, 6>& toolVector, QString* error = nullptr);
    // Decelerates the arm to rest at the configured acceleration.
    bool sendStop(QString* error = nullptr);

    // The URScript lines, ASCII, '\n'-terminated, C-locale numbers.
    static QByteArray speedlLine(const std::array<double, 6>& twist, double acceleration,
                                 double holdS);
    static QByteArray stoplLine(double acceleration);

    quint64 linesSent() const { return m_linesSent; }

signals:
    void connected();
    void connectionLost(const QString& reason);

private:
    bool write(const QByteArray& line, QString* error);
    void reportLost(const QString& reason);

    QTcpSocket* m_socket = nullptr;
    QString m_host;
    quint16 m_port = defaultPort;
    bool m_lostReported = false;
    ToolTrayCalibration m_calibration;
    double m_acceleration = 4.0;
    double m_holdS = 0.012;
    quint64 m_linesSent = 0;
};

} // namespace cotilt::robot
