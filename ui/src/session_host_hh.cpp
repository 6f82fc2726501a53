// The human–human partner at this computer (keys A / D, or a gamepad) and the
// hand-over of the x axis between the human–agent and the human–human trials.

#include "gamepad_input.h"
#include "session_host.h"

#include "cotilt/app/keyboard_partner.h"

namespace cotilt::ui {

QString hhPartnerLabel(app::HhPartner partner) {
    switch (partner) {
    case app::HhPartner::SimulatedExpert:
        return QObject::tr("Simulated expert");
    case app::HhPartner::KeyboardAd:
        return QObject::tr("Expert on keys A / D");
    case app::HhPartner::Gamepad:
        return QObject::tr("Expert with a gamepad");
    case app::HhPartner::MocapExpert:
        return QObject::tr("Expert's hand tray (rig)");
    }
    return app::hhPartnerName(partner);
}

void SessionHost::closeInputs() {
    m_gamepad.reset();
    m_keyboard.reset();
    m_hhGamepad.reset();
    m_hhKeyboard.reset();
}

bool SessionHost::openHhInput(app::HhPartner partner, QString* error) {
    m_hhGamepad.reset();
    m_hhKeyboard.reset();
    m_aHeld = m_dHeld = false;
    m_hhPartner = partner;
    if (!app::hhPartnerIsPersonHere(partner))
        return true;
    m_hhKeyboard =
        std::make_shared<app::KeyboardPartner>(app::TrayAxis::X, app::hhPartnerName(partner));
    if (partner == app::HhPartner::Gamepad) {
        // The subject's gamepad is the first one: the expert's is the next.
        const int first = m_gamepad ? 1 : 0;
        m_hhGamepad = std::make_unique<GamepadInput>(m_hhKeyboard);
        QString why;
        if (!m_hhGamepad->open(&why, first)) {
            closeInputs();
            if (error)
                *error = first > 0 ? tr("The subject uses the first gamepad and no second one "
                                        "is connected for the expert: %1")
                                         .arg(why)
                                   : tr("The expert's gamepad: %1").arg(why);
            return false;
        }
        connect(m_hhGamepad.get(), &GamepadInput::disconnected, this, [this](const QString& m) {
            pause();
            emit this->error(tr("The expert's gamepad: %1").arg(m));
        });
    }
    return true;
}

bool SessionHost::hhKey(int key, bool press) {
    if (!m_hhKeyboard || m_hhGamepad)
        return false;
    if (key == Qt::Key_A)
        m_aHeld = press;
    else if (key == Qt::Key_D)
        m_dHeld = press;
    else
        return false;
    m_hhKeyboard->setKeys(m_aHeld, m_dHeld);
    return true;
}

void SessionHost::continueAfterHandover() {
    if (!m_waitingForHandover || !m_controller)
        return;
    m_waitingForHandover = false;
    emit handoverDone();
    m_controller->continueAfterHandover();
}

} // namespace cotilt::ui
