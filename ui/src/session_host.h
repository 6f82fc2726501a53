#pragma once
// Runs one session at a time for the GUI: builds the SessionSetup from what the
// experimenter picked, owns the ExperimentController (threaded: loop, learner
// and recorder get their own threads; the controller and this object stay in
// the GUI thread), the person's input at this computer (keyboard, gamepad) and
// the Space-key emergency stop, and passes the controller's values on. No
// widgets here; the main window connects its signals to the views.

#include "cotilt/app/control_loop.h"
#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/protocol.h"
#include "cotilt/sim/layout.h"

#include <QElapsedTimer>
#include <QObject>
#include <QPointer>
#include <QString>

#include <memory>

namespace cotilt::app {
class KeyboardPartner;
}

namespace cotilt::ui {

class GamepadInput;

// What the session panel asks for.
struct SessionRequest {
    qint64 subjectId = 0;
    QString protocol = "exp2"; // shipped name or a file
    QString layout = "paper";  // shipped name or a file
    QString backend = "sim";   // "sim"; "rig" once robot/ provides it
    // "novice", "intermediate", "expert" (simulated), "keyboard" or "gamepad" (a person here)
    QString partner = "intermediate";
    QString preset = "paper";
    quint64 seed = 1;
};

class SessionHost : public QObject {
    Q_OBJECT
public:
    enum class State { Idle, Running, Paused, Stopping };
    Q_ENUM(State)

    explicit SessionHost(QString resourcesDir, QObject* parent = nullptr);
    ~SessionHost() override;

    void setStudyPath(const QString& path); // only while idle
    QString studyPath() const { return m_studyPath; }
    QString resourcesDir() const { return m_resourcesDir; }
    State state() const { return m_state; }
    bool isActive() const { return m_state != State::Idle; }
    qint64 sessionId() const { return m_sessionId; }
    const sim::Layout& layout() const { return m_layout; }
    const app::Protocol& protocol() const { return m_protocol; }
    bool realTime() const { return m_realTime; }
    // The person's partner when one sits at this computer (keyboard or gamepad).
    std::shared_ptr<app::KeyboardPartner> personInput() const { return m_keyboard; }

    // Start a new session / continue an interrupted one. On failure returns
    // false with the reason for the experimenter in *error (nothing runs).
    bool start(const SessionRequest& request, QString* error);
    bool resumeSession(qint64 sessionId, QString* error);

    // Ends the session in flight (the episode in flight is marked aborted, the
    // session is left resumable) and returns once the loop has stopped and the
    // recorder has flushed, or after timeoutMs (false then).
    bool stopAndWait(int timeoutMs);

    // Space bar: emergency stop while a session runs; arrows (or A/D): the
    // keyboard partner. Installed on the application.
    bool eventFilter(QObject* watched, QEvent* event) override;

public slots:
    void pause();
    void resume();
    void abort();
    void emergencyStop();

signals:
    void stateChanged(cotilt::ui::SessionHost::State state);
    // A session began (new or resumed): what to draw and plot.
    void sessionStarted(qint64 sessionId, const cotilt::sim::Layout& layout,
                        const cotilt::app::Protocol& protocol, bool resumed);
    void progress(const cotilt::app::SessionProgress& progress);
    void episodeFinished(const cotilt::app::EpisodeRecord& episode);
    void learningCurveUpdated(const std::vector<cotilt::app::LearningCurvePoint>& curve);
    void updateMetrics(const QVector<cotilt::app::UpdateRecord>& updates);
    void traySnapshot(const cotilt::app::TraySnapshot& snapshot);
    // Real time only: the largest deviation of a step's start from its 200 ms
    // schedule over the last second, as the GUI receives the steps.
    void periodError(double secondsSinceStart, double maxErrorMs);
    void sessionFinished(const cotilt::app::SessionOutcome& outcome);
    void emergencyStopped(qint64 sessionId);
    void error(const QString& message);

private:
    bool launch(std::unique_ptr<app::ExperimentController> controller, bool resumed,
                QString* error);
    void onFinished(const app::SessionOutcome& outcome);
    void onSnapshot(const app::TraySnapshot& snapshot);
    void setState(State state);
    void recordEmergencyStopIfMissing();

    QString m_resourcesDir;
    QString m_studyPath;
    State m_state = State::Idle;
    std::unique_ptr<app::ExperimentController> m_controller;
    qint64 m_sessionId = 0;
    int m_attempt = 0;
    sim::Layout m_layout;
    app::Protocol m_protocol;
    bool m_realTime = false;
    bool m_estopPressed = false;
    std::shared_ptr<app::KeyboardPartner> m_keyboard;
    std::unique_ptr<GamepadInput> m_gamepad;
    bool m_leftHeld = false, m_rightHeld = false;

    // Period error as received (real time only).
    QElapsedTimer m_sessionClock;
    qint64 m_lastSnapshotNs = -1;
    int m_lastStep = -1;
    double m_windowMaxMs = 0.0;
    qint64 m_windowStartNs = 0;
};

} // namespace cotilt::ui

Q_DECLARE_METATYPE(cotilt::ui::SessionHost::State)
