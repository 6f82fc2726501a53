#pragma once
// The session's events as a table (time, type, detail, episode): pauses,
// overruns, faults, e-stops and the rig's safety interventions, live as the
// loop records them (SessionHost::eventOccurred), or any past session of the
// study read from its database. Faults and e-stops are red, safety
// interventions amber, each with an icon; a fault or an e-stop of the live
// session also raises the AlertBanner, which stays until acknowledged.

#include "cotilt/app/records.h"

#include <QFrame>
#include <QHash>
#include <QWidget>

class QCheckBox;
class QComboBox;
class QLabel;
class QPushButton;
class QTableWidget;

namespace cotilt::app {
class StudyDatabase;
}

namespace cotilt::ui {

class EventLogPanel : public QWidget {
    Q_OBJECT
public:
    enum class Severity { Info, Warning, Safety, Critical };
    // Critical: e-stop, fault, hard stops and lost links; Safety: the rig's
    // other interventions (clamps, limits, stale inputs, dropouts); Warning:
    // overruns; Info: pause, resume, motion resumed, the end of an
    // intervention ("…-end"), the rig's configuration.
    static Severity severityOf(const QString& type);
    enum Column { TimeColumn, TypeColumn, EpisodeColumn, DetailColumn, ColumnCount };

    explicit EventLogPanel(QWidget* parent = nullptr);

    void setDatabase(app::StudyDatabase* db);
    QTableWidget* table() const { return m_table; }
    QComboBox* sessionBox() const { return m_session; }
    QCheckBox* onlyNotableBox() const { return m_onlyNotable; }
    QLabel* summaryLabel() const { return m_summary; }
    qint64 shownSessionId() const { return m_shown; }
    // Rows whose type is `type` (shown or filtered out).
    int countOfType(const QString& type) const;

public slots:
    // A session began: the log shows it, live.
    void sessionStarted(qint64 sessionId);
    void sessionFinished();
    void addEvent(const cotilt::app::EventRecord& event);
    // Labels the events of this episode with its block, phase and index.
    void noteEpisode(const cotilt::app::EpisodeRecord& episode);
    // Shows a session's events from the database.
    void showSession(qint64 sessionId);
    void reloadSessions();

signals:
    // A fault or an e-stop of the live session.
    void alertRaised(const cotilt::app::EventRecord& event);

private:
    void appendRow(const app::EventRecord& event);
    void applyFilter();
    void updateSummary();
    QString episodeLabel(int attempt, qint64 seq) const;
    static qint64 episodeKey(int attempt, qint64 seq) { return (qint64(attempt) << 40) | seq; }

    app::StudyDatabase* m_db = nullptr;
    qint64 m_live = 0;                  // the session running now (0: none)
    qint64 m_shown = 0;                 // the session in the table
    QVector<app::EventRecord> m_events; // of the shown session, as in the table
    QHash<qint64, QString> m_episodes;  // episodeKey → "block 1 · train 0"
    QComboBox* m_session;
    QCheckBox* m_onlyNotable;
    QTableWidget* m_table;
    QLabel* m_summary;
};

// A red bar across the top of the window for a fault or an e-stop; stays until
// the experimenter acknowledges it (a later alert replaces the text and counts).
class AlertBanner : public QFrame {
    Q_OBJECT
public:
    explicit AlertBanner(QWidget* parent = nullptr);
    QLabel* textLabel() const { return m_text; }
    QPushButton* acknowledgeButton() const { return m_acknowledge; }
    int unacknowledged() const { return m_count; }

public slots:
    void raiseAlert(const cotilt::app::EventRecord& event);
    void acknowledge();

signals:
    void acknowledged();

private:
    QLabel* m_icon;
    QLabel* m_text;
    QPushButton* m_acknowledge;
    int m_count = 0;
};

} // namespace cotilt::ui
