#pragma once
// The subject's window: the tray and the score only, nothing to distract. Goes
// full screen on a second monitor when there is one (F11 toggles, Esc leaves
// full screen).

#include "cotilt/app/control_loop.h"
#include "cotilt/app/records.h"

#include <QWidget>

namespace cotilt::ui {

class TrayView;

class ParticipantWindow : public QWidget {
    Q_OBJECT
public:
    explicit ParticipantWindow(QWidget* parent = nullptr);
    TrayView* trayView() const { return m_tray; }
    // Shows the window, full screen on the second screen if there is one.
    void present();

public slots:
    void showSnapshot(const cotilt::app::TraySnapshot& snapshot);
    void showEpisode(const cotilt::app::EpisodeRecord& episode);
    void sessionEnded();

protected:
    void keyPressEvent(QKeyEvent* event) override;

private:
    TrayView* m_tray;
    int m_lastScore = -1;
};

} // namespace cotilt::ui
