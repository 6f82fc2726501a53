#include "gamepad_input.h"

#include "cotilt/app/keyboard_partner.h"

#include <SDL2/SDL.h>

#include <cmath>

namespace cotilt::ui {

GamepadInput::GamepadInput(std::shared_ptr<app::KeyboardPartner> partner, QObject* parent)
    : QObject(parent)
    , m_partner(std::move(partner)) {
    m_timer.setInterval(10); // 100 Hz: finer than the 200 ms control period
    connect(&m_timer, &QTimer::timeout, this, &GamepadInput::poll);
}

GamepadInput::~GamepadInput() {
    close();
}

bool GamepadInput::open(QString* error, int first) {
    SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
    if (SDL_InitSubSystem(SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK) != 0) {
        if (error)
            *error = tr("The gamepad driver (SDL2) could not start: %1. Choose the keyboard as "
                        "the partner input instead.")
                         .arg(QString::fromUtf8(SDL_GetError()));
        return false;
    }
    m_sdlStarted = true;
    const int count = SDL_NumJoysticks();
    for (int i = first; i < count && !m_controller && !m_joystick; ++i) {
        if (SDL_IsGameController(i)) {
            m_controller = SDL_GameControllerOpen(i);
            if (m_controller)
                m_name = QString::fromUtf8(
                    SDL_GameControllerName(static_cast<SDL_GameController*>(m_controller)));
        } else {
            m_joystick = SDL_JoystickOpen(i);
            if (m_joystick)
                m_name =
                    QString::fromUtf8(SDL_JoystickName(static_cast<SDL_Joystick*>(m_joystick)));
        }
    }
    if (!m_controller && !m_joystick) {
        close();
        if (error)
            *error = tr("No gamepad is connected. Connect one (USB or Bluetooth) and press Start "
                        "again, or choose the keyboard as the partner input.");
        return false;
    }
    m_timer.start();
    return true;
}

void GamepadInput::close() {
    m_timer.stop();
    if (m_controller)
        SDL_GameControllerClose(static_cast<SDL_GameController*>(m_controller));
    if (m_joystick)
        SDL_JoystickClose(static_cast<SDL_Joystick*>(m_joystick));
    m_controller = m_joystick = nullptr;
    if (m_sdlStarted)
        SDL_QuitSubSystem(SDL_INIT_GAMECONTROLLER | SDL_INIT_JOYSTICK);
    m_sdlStarted = false;
}

void GamepadInput::poll() {
    SDL_GameControllerUpdate();
    SDL_JoystickUpdate();
    bool attached = false;
    int raw = 0;
    if (m_controller) {
        auto* gc = static_cast<SDL_GameController*>(m_controller);
        attached = SDL_GameControllerGetAttached(gc);
        raw = SDL_GameControllerGetAxis(gc, SDL_CONTROLLER_AXIS_LEFTX);
    } else if (m_joystick) {
        auto* js = static_cast<SDL_Joystick*>(m_joystick);
        attached = SDL_JoystickGetAttached(js);
        raw = SDL_JoystickGetAxis(js, 0);
    }
    if (!attached) {
        m_partner->setCommand(0.0);
        const QString name = m_name;
        close();
        emit disconnected(tr("The gamepad '%1' was disconnected: the person's axis is held level. "
                             "Reconnect it and resume, or abort the session.")
                              .arg(name));
        return;
    }
    double value = raw / 32767.0;
    value = std::abs(value) < kDeadZone
                ? 0.0
                : std::copysign((std::abs(value) - kDeadZone) / (1 - kDeadZone), value);
    m_partner->setCommand(value);
}

} // namespace cotilt::ui
