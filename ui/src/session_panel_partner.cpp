// The Session panel's human–human partner: who holds the agent's axis in the
// human–human trials (the simulated expert, an expert at this computer's keys
// A / D or a gamepad, or on the rig the expert's own hand tray).

#include "session_panel.h"

#include <QComboBox>
#include <QFrame>
#include <QLabel>
#include <QPushButton>
#include <QStandardItemModel>
#include <QVBoxLayout>

namespace cotilt::ui {

QLayout* SessionPanel::buildHhPartnerRow() {
    m_hhPartner = new QComboBox;
    for (app::HhPartner p : app::hhPartners())
        m_hhPartner->addItem(hhPartnerLabel(p), app::hhPartnerName(p));
    m_hhPartner->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    m_hhPartner->setMinimumContentsLength(14);
    m_hhPartner->setToolTip(
        tr("Who holds the agent's axis (about x) in the human–human trials. A person or the "
           "expert's hand tray: the session stops before and after those trials until you press "
           "Continue, so that the axis can be handed over."));
    m_hhPartnerNote = new QLabel;
    m_hhPartnerNote->setWordWrap(true);
    m_hhPartnerNote->setStyleSheet("color: palette(mid);");
    connect(m_hhPartner, &QComboBox::currentIndexChanged, this, &SessionPanel::updateHhPartner);
    auto* box = new QVBoxLayout;
    box->setSpacing(1);
    box->addWidget(m_hhPartner);
    box->addWidget(m_hhPartnerNote);
    return box;
}

void SessionPanel::updateHhPartner() {
    const bool rig = m_backend->currentData().toString() == app::backendName(app::Backend::Rig);
    const QString mocap = app::hhPartnerName(app::HhPartner::MocapExpert);
    if (auto* model = qobject_cast<QStandardItemModel*>(m_hhPartner->model())) {
        QStandardItem* item = model->item(m_hhPartner->findData(mocap));
        item->setEnabled(rig);
        item->setToolTip(rig ? QString() : tr("Only on the rig: choose the Rig backend first."));
    }
    if (!rig && m_hhPartner->currentData().toString() == mocap)
        selectData(m_hhPartner, app::hhPartnerName(app::HhPartner::SimulatedExpert));
    const auto hh = app::hhPartnerFromName(m_hhPartner->currentData().toString())
                        .value_or(app::HhPartner::SimulatedExpert);
    const bool subjectGamepad = m_partner->currentData().toString() == QLatin1String("gamepad");
    QString note;
    switch (hh) {
    case app::HhPartner::SimulatedExpert:
        break;
    case app::HhPartner::KeyboardAd:
        note = tr("The expert sits at this keyboard: A / D tilt x (the subject keeps ← →).");
        break;
    case app::HhPartner::Gamepad:
        note = subjectGamepad ? tr("The expert needs a second gamepad (the subject has the "
                                   "first).")
                              : tr("The expert uses the first gamepad (left stick).");
        break;
    case app::HhPartner::MocapExpert:
        note = tr("The expert holds the expert's hand tray (its rigid body in the calibration: "
                  "mocap.expertHandTrayRigidBodyId); the arm's x axis follows it.");
        break;
    }
    if (app::hhPartnerNeedsHandover(hh))
        note += tr(" Before and after the human–human trials the session waits for Continue.");
    m_hhPartnerNote->setText(note.trimmed());
    m_hhPartnerNote->setVisible(!note.isEmpty());
}

QWidget* SessionPanel::buildHandoverBox() {
    auto* frame = new QFrame;
    frame->setObjectName("handover");
    frame->setStyleSheet("#handover { border: 2px solid #e0a000; border-radius: 4px; }");
    m_handoverLabel = new QLabel;
    m_handoverLabel->setWordWrap(true);
    QFont bold = m_handoverLabel->font();
    bold.setBold(true);
    m_handoverLabel->setFont(bold);
    m_continue = new QPushButton(tr("Continue"));
    m_continue->setObjectName("continueAfterHandover");
    m_continue->setToolTip(tr("The axis is handed over: start the next trials (recorded as a "
                              "'continue' event)."));
    m_continue->setFocusPolicy(Qt::NoFocus); // the keys stay the partners'
    connect(m_continue, &QPushButton::clicked, this, &SessionPanel::continueRequested);
    auto* layout = new QVBoxLayout(frame);
    layout->addWidget(m_handoverLabel);
    layout->addWidget(m_continue);
    m_handoverBox = frame;
    frame->hide();
    return frame;
}

void SessionPanel::showHandover(const QString& prompt) {
    m_handoverLabel->setText(prompt);
    m_handoverBox->show();
}

void SessionPanel::hideHandover() {
    m_handoverBox->hide();
}

} // namespace cotilt::ui
