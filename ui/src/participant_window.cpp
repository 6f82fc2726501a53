#include "participant_window.h"

#include "tray_view.h"

#include <QGuiApplication>
#include <QKeyEvent>
#include <QScreen>
#include <QVBoxLayout>

namespace cotilt::ui {

ParticipantWindow::ParticipantWindow(QWidget* parent)
    : QWidget(parent, Qt::Window) {
    setWindowTitle(tr("cotilt — tray"));
    m_tray = new TrayView(TrayView::Mode::Participant);
    m_tray->setCaption(tr("Get ready"));
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->addWidget(m_tray);
    resize(720, 760);
}

void ParticipantWindow::present() {
    const auto screens = QGuiApplication::screens();
    if (screens.size() > 1) {
        setScreen(screens.at(1));
        setGeometry(screens.at(1)->geometry());
        showFullScreen();
    } else {
        show();
    }
    raise();
}

void ParticipantWindow::showSnapshot(const app::TraySnapshot& snapshot) {
    m_tray->showSnapshot(snapshot);
    if (snapshot.phase == app::Phase::Train && m_lastScore < 0)
        m_tray->setCaption(tr("Practice"));
}

void ParticipantWindow::showEpisode(const app::EpisodeRecord& episode) {
    if (episode.status != app::EpisodeStatus::Completed)
        return;
    if (episode.phase == app::Phase::Test || episode.phase == app::Phase::HumanHuman) {
        m_lastScore = episode.score;
        m_tray->setCaption(tr("Score %1").arg(episode.score));
    } else if (episode.phase == app::Phase::Train) {
        m_tray->setCaption(episode.reached ? tr("Goal!") : tr("Practice"));
    }
}

void ParticipantWindow::sessionEnded() {
    m_tray->setCaption(m_lastScore >= 0 ? tr("Thank you — last score %1").arg(m_lastScore)
                                        : tr("Thank you"));
}

void ParticipantWindow::keyPressEvent(QKeyEvent* event) {
    if (event->key() == Qt::Key_F11)
        isFullScreen() ? showNormal() : showFullScreen();
    else if (event->key() == Qt::Key_Escape && isFullScreen())
        showNormal();
    else
        QWidget::keyPressEvent(event);
}

} // namespace cotilt::ui
