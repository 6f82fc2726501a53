#include "session_host.h"

#include "gamepad_input.h"

#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/study_database.h"

#include <QCoreApplication>
#include <QDateTime>
#include <QEventLoop>
#include <QKeyEvent>
#include <QTimer>

namespace cotilt::ui {

SessionHost::SessionHost(QString resourcesDir, QObject* parent)
    : QObject(parent)
    , m_resourcesDir(std::move(resourcesDir)) {
    qRegisterMetaType<cotilt::ui::SessionHost::State>();
    if (QCoreApplication::instance())
        QCoreApplication::instance()->installEventFilter(this);
}

SessionHost::~SessionHost() {
    if (isActive())
        stopAndWait(10000);
}

void SessionHost::setStudyPath(const QString& path) {
    if (!isActive())
        m_studyPath = path;
}

void SessionHost::setState(State state) {
    if (state == m_state)
        return;
    m_state = state;
    emit stateChanged(state);
}

bool SessionHost::start(const SessionRequest& request, QString* error) {
    auto fail = [error](const QString& why) {
        if (error)
            *error = why;
        return false;
    };
    if (isActive())
        return fail(tr("A session is already running; stop it first."));
    if (m_studyPath.isEmpty())
        return fail(tr("No study is open: create or open one from the File menu."));
    if (request.subjectId <= 0)
        return fail(tr("Pick a subject for the session (add one under Subjects first)."));
    if (request.backend != QLatin1String("sim"))
        return fail(tr("The rig backend is not in the GUI yet: run on the simulated tray here, "
                       "or run rig sessions with cotilt-run --backend rig."));

    app::SessionSetup setup;
    try {
        setup.protocol = app::loadProtocol(request.protocol, m_resourcesDir);
    } catch (const std::exception& e) {
        return fail(tr("The protocol could not be read: %1").arg(e.what()));
    }
    try {
        setup.layout =
            sim::resolveLayout(request.layout.toStdString(), m_resourcesDir.toStdString());
    } catch (const std::exception& e) {
        return fail(tr("The layout could not be read: %1").arg(e.what()));
    }
    setup.preset = request.preset;
    setup.seed = request.seed;
    setup.backend = request.backend;

    m_keyboard.reset();
    m_gamepad.reset();
    if (request.partner == QLatin1String("keyboard") ||
        request.partner == QLatin1String("gamepad")) {
        m_keyboard = std::make_shared<app::KeyboardPartner>(app::TrayAxis::Y, request.partner);
        if (request.partner == QLatin1String("gamepad")) {
            m_gamepad = std::make_unique<GamepadInput>(m_keyboard);
            QString why;
            if (!m_gamepad->open(&why)) {
                m_gamepad.reset();
                m_keyboard.reset();
                return fail(why);
            }
            connect(m_gamepad.get(), &GamepadInput::disconnected, this, [this](const QString& m) {
                pause();
                emit this->error(m);
            });
        }
        setup.person = m_keyboard;
        setup.partnerSpec = request.partner;
        setup.realTime = true; // a person in the loop: 200 ms periods
    } else {
        setup.partnerSpec = request.partner;
    }

    auto controller = std::make_unique<app::ExperimentController>(m_studyPath);
    try {
        m_sessionId = controller->prepareSession(request.subjectId, setup);
    } catch (const std::exception& e) {
        m_keyboard.reset();
        m_gamepad.reset();
        return fail(tr("The session could not be prepared: %1").arg(e.what()));
    }
    m_layout = setup.layout;
    m_protocol = setup.protocol;
    m_realTime = setup.realTime;
    return launch(std::move(controller), false, error);
}

bool SessionHost::resumeSession(qint64 sessionId, QString* error) {
    if (isActive()) {
        if (error)
            *error = tr("A session is already running; stop it first.");
        return false;
    }
    auto controller = std::make_unique<app::ExperimentController>(m_studyPath);
    try {
        // Read what the session ran with before the controller marks anything.
        app::StudyDatabase db(m_studyPath);
        const auto rec = db.session(sessionId);
        if (!rec)
            throw app::SessionError(
                tr("there is no session %1 in this study").arg(sessionId).toStdString());
        // A person at this computer takes the same input again.
        m_keyboard.reset();
        m_gamepad.reset();
        if (rec->partner == QLatin1String("keyboard") || rec->partner == QLatin1String("gamepad")) {
            m_keyboard = std::make_shared<app::KeyboardPartner>(app::TrayAxis::Y, rec->partner);
            if (rec->partner == QLatin1String("gamepad")) {
                m_gamepad = std::make_unique<GamepadInput>(m_keyboard);
                QString why;
                if (!m_gamepad->open(&why))
                    throw app::SessionError(why.toStdString());
                connect(m_gamepad.get(), &GamepadInput::disconnected, this,
                        [this](const QString& m) {
                            pause();
                            emit this->error(m);
                        });
            }
        }
        m_protocol =
            app::parseProtocol(rec->protocolJson.toUtf8(), tr("session %1").arg(sessionId));
        m_layout = sim::parseLayout(rec->layoutJson.toStdString(), "session layout");
        m_sessionId = controller->prepareResume(sessionId, m_keyboard);
    } catch (const std::exception& e) {
        m_gamepad.reset();
        m_keyboard.reset();
        if (error)
            *error = tr("Session %1 cannot be resumed: %2").arg(sessionId).arg(e.what());
        return false;
    }
    m_realTime = m_keyboard != nullptr; // a person in the loop: real time
    return launch(std::move(controller), true, error);
}

bool SessionHost::launch(std::unique_ptr<app::ExperimentController> controller, bool resumed,
                         QString*) {
    m_controller = std::move(controller);
    m_attempt = m_controller->attempt();
    m_estopPressed = false;
    m_lastSnapshotNs = -1;
    m_lastStep = -1;
    m_windowMaxMs = 0.0;
    m_windowStartNs = 0;
    m_sessionClock.start();
    app::ExperimentController* c = m_controller.get();
    connect(c, &app::ExperimentController::progress, this, &SessionHost::progress);
    connect(c, &app::ExperimentController::episodeFinished, this, &SessionHost::episodeFinished);
    connect(c, &app::ExperimentController::learningCurveUpdated, this,
            &SessionHost::learningCurveUpdated);
    connect(c, &app::ExperimentController::updateMetrics, this, &SessionHost::updateMetrics);
    connect(c, &app::ExperimentController::traySnapshot, this, &SessionHost::onSnapshot);
    connect(c, &app::ExperimentController::error, this, &SessionHost::error);
    connect(c, &app::ExperimentController::sessionFinished, this, &SessionHost::onFinished);
    setState(State::Running);
    emit sessionStarted(m_sessionId, m_layout, m_protocol, resumed);
    c->start();
    return true;
}

void SessionHost::onSnapshot(const app::TraySnapshot& snapshot) {
    emit traySnapshot(snapshot);
    if (!m_realTime || m_state != State::Running)
        return;
    // In real time every step reaches us (5 Hz < the 60 Hz snapshot cap): the
    // deviation of the gap between consecutive steps from the period.
    const qint64 now = m_sessionClock.nsecsElapsed();
    const bool consecutive = snapshot.episodeStep == m_lastStep + 1 && m_lastSnapshotNs >= 0;
    if (consecutive) {
        const double periodMs = m_layout.periodS * 1000.0;
        const double errorMs = std::abs((now - m_lastSnapshotNs) * 1e-6 - periodMs);
        m_windowMaxMs = std::max(m_windowMaxMs, errorMs);
    }
    m_lastSnapshotNs = now;
    m_lastStep = snapshot.episodeStep;
    if (now - m_windowStartNs >= 1'000'000'000LL) {
        emit periodError(now * 1e-9, m_windowMaxMs);
        m_windowMaxMs = 0.0;
        m_windowStartNs = now;
    }
}

void SessionHost::pause() {
    if (m_state != State::Running || !m_controller)
        return;
    m_controller->pause();
    m_lastSnapshotNs = -1;
    setState(State::Paused);
}

void SessionHost::resume() {
    if (m_state != State::Paused || !m_controller)
        return;
    m_controller->resume();
    setState(State::Running);
}

void SessionHost::abort() {
    if (!m_controller || (m_state != State::Running && m_state != State::Paused))
        return;
    const bool paused = m_state == State::Paused;
    m_controller->abort();
    if (paused)
        m_controller->resume(); // the loop wakes, sees the abort and ends the episode
    setState(State::Stopping);
}

void SessionHost::emergencyStop() {
    if (!m_controller || m_state == State::Idle)
        return;
    if (m_keyboard)
        m_keyboard->setCommand(0.0);
    m_estopPressed = true;
    m_controller->emergencyStop();
    if (m_state == State::Paused)
        m_controller->resume();
    setState(State::Stopping);
    emit emergencyStopped(m_sessionId);
}

bool SessionHost::stopAndWait(int timeoutMs) {
    if (!isActive())
        return true;
    if (m_state != State::Stopping)
        abort();
    QEventLoop loop;
    QTimer timeout;
    timeout.setSingleShot(true);
    connect(&timeout, &QTimer::timeout, &loop, &QEventLoop::quit);
    connect(this, &SessionHost::sessionFinished, &loop, &QEventLoop::quit);
    timeout.start(timeoutMs);
    if (isActive())
        loop.exec();
    return !isActive();
}

void SessionHost::recordEmergencyStopIfMissing() {
    // The loop records the e-stop when it stops a segment; pressed during an
    // update burst there is no segment to stop, so it is recorded here.
    try {
        app::StudyDatabase db(m_studyPath);
        for (const app::EventRecord& e : db.events(m_sessionId))
            if (e.attempt == m_attempt && e.type == QLatin1String("e-stop"))
                return;
        app::RecordBatch batch;
        app::EventRecord e;
        e.sessionId = m_sessionId;
        e.attempt = m_attempt;
        e.time = QDateTime::currentDateTimeUtc();
        e.type = QStringLiteral("e-stop");
        e.detail = QStringLiteral("emergency stop pressed in the GUI between segments");
        batch.events.append(e);
        db.writeBatch(batch);
    } catch (const std::exception& e) {
        emit error(
            tr("The emergency stop could not be recorded in %1: %2").arg(m_studyPath, e.what()));
    }
}

void SessionHost::onFinished(const app::SessionOutcome& outcome) {
    if (m_estopPressed)
        recordEmergencyStopIfMissing();
    m_gamepad.reset();
    if (m_keyboard)
        m_keyboard->setCommand(0.0);
    setState(State::Idle);
    emit sessionFinished(outcome);
    // The controller emitted from inside itself: delete it later.
    if (m_controller)
        m_controller.release()->deleteLater();
}

bool SessionHost::eventFilter(QObject* watched, QEvent* event) {
    const auto type = event->type();
    if ((type == QEvent::KeyPress || type == QEvent::KeyRelease) && isActive()) {
        auto* key = static_cast<QKeyEvent*>(event);
        if (key->key() == Qt::Key_Space) {
            if (type == QEvent::KeyPress && !key->isAutoRepeat())
                emergencyStop();
            return true; // never a button click during a session
        }
        if (m_keyboard && !m_gamepad) {
            const bool press = type == QEvent::KeyPress;
            switch (key->key()) {
            case Qt::Key_Left:
            case Qt::Key_A:
                m_leftHeld = press;
                break;
            case Qt::Key_Right:
            case Qt::Key_D:
                m_rightHeld = press;
                break;
            default:
                return QObject::eventFilter(watched, event);
            }
            m_keyboard->setKeys(m_leftHeld, m_rightHeld);
            return true;
        }
    }
    return QObject::eventFilter(watched, event);
}

} // namespace cotilt::ui
