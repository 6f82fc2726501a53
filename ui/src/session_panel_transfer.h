#pragma once
// The Session panel's "Agent" choice (docs/transfer.md): from scratch, from one
// of the study's completed sessions at one of its blocks, or from a checkpoint
// file; and whether the source's replay buffer is carried over.

#include "cotilt/app/agent_init.h"

#include <QWidget>

class QCheckBox;
class QComboBox;

namespace cotilt::app {
class StudyDatabase;
}

namespace cotilt::ui {

class AgentInitForm : public QWidget {
    Q_OBJECT
public:
    explicit AgentInitForm(QWidget* parent = nullptr);

    // The study whose completed sessions are offered; reloads.
    void setDatabase(app::StudyDatabase* db);
    // "From scratch", then each completed session's blocks ("session 3 (S02),
    // block 4"), then "From file…"; the choice kept if it is still there.
    void reload();
    // What the form says: the source, and the replay choice.
    app::AgentInitChoice choice() const;
    // Chooses a checkpoint file (what "From file…" asks for).
    void setCheckpointFile(const QString& path);
    // Selects "session N, block B"; false if it is not offered.
    bool selectSession(qint64 sessionId, int block);

    QComboBox* sourceBox() const { return m_source; }
    QCheckBox* replayBox() const { return m_replay; }

private:
    void sourceChosen(int index);

    app::StudyDatabase* m_db = nullptr;
    QComboBox* m_source;
    QCheckBox* m_replay;
    QString m_file;     // the chosen checkpoint file
    int m_previous = 0; // the entry chosen before "From file…" (kept when it is cancelled)
};

} // namespace cotilt::ui
