#pragma once
// The study's results: per subject, the human–agent against the human–human
// test scores (mean ± SEM, Welch's t, df, p, goals in the first block) as a
// chart and a table; export of the study's CSV tables and of the chart.

#include "cotilt/app/statistics.h"

#include <QWidget>

class QLabel;
class QPushButton;
class QTableWidget;

namespace cotilt::app {
class StudyDatabase;
}

namespace cotilt::ui {

class ComparisonChart;

class ResultsView : public QWidget {
    Q_OBJECT
public:
    explicit ResultsView(QWidget* parent = nullptr);

    void setDatabase(app::StudyDatabase* db);
    QTableWidget* table() const { return m_table; }
    ComparisonChart* chart() const { return m_chart; }
    QPushButton* exportCsvButton() const { return m_exportCsv; }
    QPushButton* exportChartButton() const { return m_exportChart; }

    // Each throws (CsvError, std::runtime_error) with a message naming the path.
    QStringList exportCsv(const QString& directory) const;
    void exportChart(const QString& path) const;

public slots:
    void reload();
    // Ask for a folder / a file and export, reporting in a message box.
    void chooseAndExportCsv();
    void chooseAndExportChart();

private:
    app::StudyDatabase* m_db = nullptr;
    ComparisonChart* m_chart;
    QTableWidget* m_table;
    QLabel* m_note;
    QPushButton* m_refresh;
    QPushButton* m_exportCsv;
    QPushButton* m_exportChart;
};

} // namespace cotilt::ui
