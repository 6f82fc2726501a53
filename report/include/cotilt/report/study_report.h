#pragma once
// The study report (cotilt-report, File ▸ Export report…): one document built
// from app::analyzeStudy and written as a PDF (QPdfWriter; figures as vector
// drawings) or as one self-contained HTML file (figures as inline SVG, no
// external files). Contents: title, date, cotilt version and revision; a
// methods paragraph generated from what was run; per protocol figure (a),
// figure (b), each subject's curve and the statistics tables; the sessions
// left out and why; the events per session; provenance (database sha256,
// schema version, seeds, checkpoint hashes); the protocol and layout JSON.
// What cannot be computed (one subject, no test trials, no human–human
// trials) is said in place of the figure or the test.

#include "cotilt/app/study_analysis.h"

#include <QDateTime>
#include <QRectF>
#include <QString>
#include <QStringList>
#include <QVector>

#include <functional>
#include <stdexcept>
#include <vector>

class QPainter;

namespace cotilt::report {

class ReportError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error; // names the file
};

// The version and source revision written into the report.
QString cotiltVersion();
QString gitRevision();

// One element of the document; the PDF and HTML writers render the same list.
struct ReportBlock {
    enum class Kind { Heading, Paragraph, Note, Table, Figure, Code };
    Kind kind = Kind::Paragraph;
    int level = 1;      // Heading
    QString text;       // Heading, Paragraph, Note (plain text), Code
    QString id;         // Table / Figure: a stable name ("group-curve-exp2"), for tests
    QStringList header; // Table
    QVector<QStringList> rows;
    QString caption;                                     // Table, Figure
    double aspect = 0.6;                                 // Figure: height / width
    std::function<void(QPainter&, const QRectF&)> paint; // Figure
};

struct ReportOptions {
    QString title; // default: "cotilt study report: <file name>"
    QDateTime generated = QDateTime::currentDateTimeUtc();
};

class StudyReport {
public:
    explicit StudyReport(app::StudyAnalysis analysis, ReportOptions options = {});

    const app::StudyAnalysis& analysis() const { return m_analysis; }
    const std::vector<ReportBlock>& blocks() const { return m_blocks; }
    QString title() const { return m_title; }

    // By the suffix of `path`: .pdf or .html/.htm. Written to a temporary file
    // and renamed into place. Throws ReportError naming the file.
    void write(const QString& path) const;
    void writePdf(const QString& path) const;
    void writeHtml(const QString& path) const;
    QByteArray html() const;
    // Pages the last writePdf produced, and where its figures went (page 1-based,
    // millimetres from the page's top left corner).
    int pageCount() const { return m_pages; }
    struct FigurePlacement {
        QString id;
        int page = 0;
        QRectF mm;
    };
    const std::vector<FigurePlacement>& figurePlacements() const { return m_placements; }

    // Number formats shared by the report's tables (and the tests comparing them to CSV).
    static QString fixed(double value, int decimals); // "—" for NaN
    static QString pValue(double p);                  // "0.0123", "< 0.001", "—"

private:
    void build();
    app::StudyAnalysis m_analysis;
    ReportOptions m_options;
    QString m_title;
    std::vector<ReportBlock> m_blocks;
    mutable int m_pages = 0;
    mutable std::vector<FigurePlacement> m_placements;
};

// The learner of a session's recorded preset (a name or "name+field=value,..."),
// for the Methods: its networks and every setting that differs from SAC's
// defaults. "preset unknown to this build: ..." if it does not parse.
QString presetDescription(const QString& spec);

} // namespace cotilt::report
