#include "results_view.h"

#include "comparison_chart.h"

#include "cotilt/app/agent_init.h"
#include "cotilt/app/csv_export.h"
#include "cotilt/app/study_database.h"

#include <QDir>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMessageBox>
#include <QPushButton>
#include <QSplitter>
#include <QStandardPaths>
#include <QTableWidget>
#include <QVBoxLayout>

#include <cmath>
#include <map>

namespace cotilt::ui {

namespace {

QString meanSem(const app::Summary& s) {
    if (s.n == 0 || !std::isfinite(s.mean))
        return QStringLiteral("—");
    if (!std::isfinite(s.sem))
        return QStringLiteral("%1 (n = %2)").arg(s.mean, 0, 'f', 1).arg(s.n);
    return QStringLiteral("%1 ± %2 (n = %3)").arg(s.mean, 0, 'f', 1).arg(s.sem, 0, 'f', 1).arg(s.n);
}

QString number(double v, int decimals) {
    return std::isfinite(v) ? QString::number(v, 'f', decimals) : QStringLiteral("—");
}

// "3", or "3 (agent from session 1, block 4 (study.sqlite))" for a transferred agent.
QString sessionCell(const app::StudyDatabase& db, qint64 sessionId) {
    const app::AgentInit init = db.agentInit(sessionId);
    if (init.fromScratch())
        return QString::number(sessionId);
    return QObject::tr("%1 (agent %2)").arg(sessionId).arg(app::describeAgentInit(init));
}

} // namespace

ResultsView::ResultsView(QWidget* parent)
    : QWidget(parent) {
    m_chart = new ComparisonChart;
    m_table = new QTableWidget(0, 10);
    m_table->setHorizontalHeaderLabels(
        {tr("Subject"), tr("Session"), tr("Human–agent"), tr("Human–human"), tr("t"), tr("df"),
         tr("p"), tr("Goals, first block"), tr("Order"), tr("Human–human partner")});
    m_table->verticalHeader()->hide();
    m_table->setEditTriggers(QAbstractItemView::NoEditTriggers);
    m_table->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    m_table->horizontalHeader()->setStretchLastSection(true);
    m_note = new QLabel;
    m_note->setWordWrap(true);
    m_refresh = new QPushButton(tr("Refresh"));
    m_exportCsv = new QPushButton(tr("Export CSV…"));
    m_exportCsv->setToolTip(tr("Every table of the study (subjects, sessions, episodes, "
                               "transitions, updates, events, learning curve, comparison)"));
    m_exportChart = new QPushButton(tr("Export chart…"));
    m_exportChart->setToolTip(tr("The chart as PNG or SVG"));

    auto* splitter = new QSplitter(Qt::Horizontal);
    splitter->addWidget(m_chart);
    splitter->addWidget(m_table);
    splitter->setStretchFactor(0, 3);
    splitter->setStretchFactor(1, 2);
    auto* buttons = new QHBoxLayout;
    buttons->addWidget(m_note, 1);
    buttons->addWidget(m_refresh);
    buttons->addWidget(m_exportChart);
    buttons->addWidget(m_exportCsv);
    auto* layout = new QVBoxLayout(this);
    layout->addWidget(splitter, 1);
    layout->addLayout(buttons);

    connect(m_refresh, &QPushButton::clicked, this, &ResultsView::reload);
    connect(m_exportCsv, &QPushButton::clicked, this, &ResultsView::chooseAndExportCsv);
    connect(m_exportChart, &QPushButton::clicked, this, &ResultsView::chooseAndExportChart);
    setDatabase(nullptr);
}

void ResultsView::setDatabase(app::StudyDatabase* db) {
    m_db = db;
    m_exportCsv->setEnabled(db);
    m_exportChart->setEnabled(db);
    m_refresh->setEnabled(db);
    reload();
}

void ResultsView::reload() {
    std::vector<app::SubjectComparison> rows;
    QStringList problems;
    if (m_db) {
        try {
            // Per subject, the latest completed session that has human–human trials.
            std::map<QString, app::SubjectComparison> latest;
            for (const app::SessionRecord& s : m_db->sessions()) {
                if (s.status != app::SessionStatus::Completed)
                    continue;
                try {
                    app::SubjectComparison c = app::compareSession(*m_db, s.id);
                    if (c.humanHuman.n == 0)
                        continue;
                    latest[c.subjectCode] = c;
                } catch (const std::exception& e) {
                    problems << tr("session %1: %2").arg(s.id).arg(e.what());
                }
            }
            for (auto& [code, c] : latest)
                rows.push_back(c);
        } catch (const std::exception& e) {
            problems << QString::fromUtf8(e.what());
        }
    }
    m_table->setRowCount(static_cast<int>(rows.size()));
    for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
        const app::SubjectComparison& c = rows[static_cast<std::size_t>(r)];
        const QStringList cells = {c.subjectCode,
                                   sessionCell(*m_db, c.sessionId),
                                   meanSem(c.humanAgent),
                                   meanSem(c.humanHuman),
                                   number(c.test.t, 2),
                                   number(c.test.df, 1),
                                   c.test.valid ? ComparisonChart::formatP(c.test.p).mid(2) : "—",
                                   QString::number(c.firstBlockGoals),
                                   c.order,
                                   tr("human-human (%1)").arg(c.hhPartner)};
        for (int col = 0; col < cells.size(); ++col)
            m_table->setItem(r, col, new QTableWidgetItem(cells[col]));
    }
    m_chart->setComparisons(rows);
    if (!m_db)
        m_note->setText(tr("Open a study to see its results."));
    else if (!problems.isEmpty())
        m_note->setText(tr("Some sessions could not be compared: %1").arg(problems.join("; ")));
    else if (rows.empty())
        m_note->setText(tr("No session with human–human trials has completed yet. Run one from "
                           "the Session panel (exp2 and smoke end with them); its human–agent "
                           "and human–human scores are compared here."));
    else
        m_note->setText(
            tr("%n subject(s) with a completed session. Human–agent: the test trials "
               "of the last block; human–human: the session's human–human partner on the "
               "agent's axis (last column); p: "
               "Welch's t-test.",
               nullptr, static_cast<int>(rows.size())));
}

QStringList ResultsView::exportCsv(const QString& directory) const {
    if (!m_db)
        throw std::runtime_error("no study is open");
    return app::CsvExport(*m_db).exportAll(directory);
}

void ResultsView::exportChart(const QString& path) const {
    m_chart->exportTo(path);
}

void ResultsView::chooseAndExportCsv() {
    if (!m_db)
        return;
    const QString start = QFileInfo(m_db->path()).absolutePath();
    const QString dir =
        QFileDialog::getExistingDirectory(this, tr("Export the study's CSV tables to"), start);
    if (dir.isEmpty())
        return;
    try {
        const QStringList files = exportCsv(dir);
        QMessageBox::information(this, tr("CSV export"),
                                 tr("Wrote %n file(s) to %1.", nullptr, files.size()).arg(dir));
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("CSV export failed"),
                             tr("The tables were not exported: %1\nChoose another folder, or free "
                                "some disk space, and try again.")
                                 .arg(e.what()));
    }
}

void ResultsView::chooseAndExportChart() {
    if (!m_db)
        return;
    const QString start = QFileInfo(m_db->path()).absolutePath() + "/comparison.png";
    const QString path = QFileDialog::getSaveFileName(this, tr("Export the chart"), start,
                                                      tr("PNG image (*.png);;SVG drawing (*.svg)"));
    if (path.isEmpty())
        return;
    try {
        exportChart(path);
    } catch (const std::exception& e) {
        QMessageBox::warning(this, tr("Chart export failed"), QString::fromUtf8(e.what()));
    }
}

} // namespace cotilt::ui
