#pragma once
// A gamepad (SDL2) as the person's input: the left stick's horizontal axis is
// polled on a timer in the GUI thread and written to a KeyboardPartner, which
// the control loop reads atomically each period. A dead zone keeps a resting
// stick at zero.

#include <QObject>
#include <QString>
#include <QTimer>

#include <memory>

namespace cotilt::app {
class KeyboardPartner;
}

namespace cotilt::ui {

class GamepadInput : public QObject {
    Q_OBJECT
public:
    explicit GamepadInput(std::shared_ptr<app::KeyboardPartner> partner, QObject* parent = nullptr);
    ~GamepadInput() override;

    // Opens the first gamepad (or joystick) from device index `first` on (1:
    // a second gamepad, when the first is someone else's). False, with the
    // reason for the experimenter in *error, if SDL cannot start or none is connected.
    bool open(QString* error, int first = 0);
    QString deviceName() const { return m_name; }
    static constexpr double kDeadZone = 0.08;

signals:
    void disconnected(const QString& message);

private:
    void poll();
    void close();

    std::shared_ptr<app::KeyboardPartner> m_partner;
    QTimer m_timer;
    void* m_controller = nullptr; // SDL_GameController*
    void* m_joystick = nullptr;   // SDL_Joystick* when not a known game controller
    bool m_sdlStarted = false;
    QString m_name;
};

} // namespace cotilt::ui
