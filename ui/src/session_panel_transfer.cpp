// The Session panel's "Agent" choice: from scratch, an earlier session's
// checkpoint, or a checkpoint file (docs/transfer.md).

#include "session_panel_transfer.h"

#include "cotilt/app/study_database.h"

#include <QCheckBox>
#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QVBoxLayout>

#include <map>

namespace cotilt::ui {

namespace {

// An entry's data: "" from scratch, "s:<session>:<block>", "file:<path>", or
// "pick" (the "From file…" entry that asks for one).
const QString kPick = QStringLiteral("pick");

} // namespace

AgentInitForm::AgentInitForm(QWidget* parent)
    : QWidget(parent) {
    m_source = new QComboBox;
    m_source->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    m_source->setMinimumContentsLength(14);
    m_source->setToolTip(tr("Where the agent starts: from scratch, or from the checkpoint an "
                            "earlier session saved at the end of a block (its networks, and "
                            "optionally its replay buffer), or from a checkpoint file."));
    m_replay = new QCheckBox(tr("Carry its replay buffer over"));
    m_replay->setToolTip(tr("Off: the agent keeps what it learned but starts this subject with "
                            "an empty replay buffer, so its updates use this subject's "
                            "interaction only."));
    m_replay->setEnabled(false);
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->setSpacing(1);
    layout->addWidget(m_source);
    layout->addWidget(m_replay);
    connect(m_source, &QComboBox::activated, this, &AgentInitForm::sourceChosen);
    connect(m_source, &QComboBox::currentIndexChanged, this,
            [this](int i) { m_replay->setEnabled(i > 0 && m_source->itemData(i) != kPick); });
    reload();
}

void AgentInitForm::setDatabase(app::StudyDatabase* db) {
    m_db = db;
    reload();
}

void AgentInitForm::reload() {
    const QString keep = m_source->currentData().toString();
    m_source->blockSignals(true);
    m_source->clear();
    m_source->addItem(tr("From scratch"), QString());
    if (m_db) {
        try {
            std::map<qint64, QString> codes;
            for (const app::SubjectRecord& s : m_db->subjects(true))
                codes[s.id] = s.code;
            for (const app::SessionRecord& s : m_db->sessions()) {
                if (s.status != app::SessionStatus::Completed)
                    continue;
                for (int b = s.lastCompletedBlock; b >= 0; --b)
                    m_source->addItem(
                        tr("From session %1 (%2), block %3%4")
                            .arg(s.id)
                            .arg(codes[s.subjectId])
                            .arg(b)
                            .arg(b == s.lastCompletedBlock ? tr(", its last") : QString()),
                        QStringLiteral("s:%1:%2").arg(s.id).arg(b));
            }
        } catch (const std::exception&) {
            // The list shows what could be read; a session is checked when started.
        }
    }
    if (!m_file.isEmpty())
        m_source->addItem(tr("From file %1").arg(QFileInfo(m_file).fileName()),
                          QStringLiteral("file:") + m_file);
    m_source->addItem(tr("From file…"), kPick);
    const int i = m_source->findData(keep);
    m_source->setCurrentIndex(i >= 0 && keep != kPick ? i : 0);
    m_source->blockSignals(false);
    m_replay->setEnabled(m_source->currentIndex() > 0);
    m_previous = m_source->currentIndex();
}

void AgentInitForm::sourceChosen(int index) {
    if (m_source->itemData(index) != kPick) {
        m_previous = index;
        return;
    }
    const QString path = QFileDialog::getOpenFileName(this, tr("An agent checkpoint"), QString(),
                                                      tr("Checkpoints (*.ckpt);;All files (*)"));
    if (path.isEmpty()) {
        m_source->setCurrentIndex(m_previous);
        return;
    }
    setCheckpointFile(path);
}

void AgentInitForm::setCheckpointFile(const QString& path) {
    m_file = path;
    reload();
    m_source->setCurrentIndex(m_source->findData(QStringLiteral("file:") + path));
    m_previous = m_source->currentIndex();
}

bool AgentInitForm::selectSession(qint64 sessionId, int block) {
    const int i = m_source->findData(QStringLiteral("s:%1:%2").arg(sessionId).arg(block));
    if (i < 0)
        return false;
    m_source->setCurrentIndex(i);
    m_previous = i;
    return true;
}

app::AgentInitChoice AgentInitForm::choice() const {
    app::AgentInitChoice c;
    const QString data = m_source->currentData().toString();
    if (data.startsWith(QLatin1String("s:")) && m_db) {
        c.database = m_db->path();
        c.session = data.section(':', 1, 1).toLongLong();
        c.block = data.section(':', 2, 2).toInt();
    } else if (data.startsWith(QLatin1String("file:"))) {
        c.file = data.mid(5);
    }
    c.replay = !c.fromScratch() && m_replay->isChecked();
    return c;
}

} // namespace cotilt::ui
