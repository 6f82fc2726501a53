#pragma once
// The study's figures, painted with QPainter onto any paint device (a widget,
// a PNG, an SVG, a PDF page), so the screen, the exports and the report show
// one drawing. Sizes of text and lines are in points and scale with the
// device's resolution; geometry follows the rectangle given.
//
//  (a) paintGroupLearningCurve: every subject's test-score curve faint, the
//      group mean ± SEM bold with its band, x in interaction steps, probe
//      trials as a second series when the protocol has them.
//  (b) paintComparison: per subject, human–agent vs human–human mean ± SEM
//      bars with Welch's p.
//      paintSubjectCurves: each subject's curve in a small panel of a grid.
//      paintSeries: a generic line chart (losses, α, time series).

#include "cotilt/app/study_analysis.h"

#include <QColor>
#include <QPainter>
#include <QRectF>
#include <QString>
#include <QVector>

#include <functional>
#include <optional>
#include <stdexcept>

namespace cotilt::report {

struct FigureStyle {
    QColor background = Qt::white;
    QColor text{0x20, 0x20, 0x20};
    QColor grid{0xb8, 0xb8, 0xb8};
    QColor humanAgent{0xe0, 0x7b, 0x24}; // the agent's axis colour of the tray view
    QColor humanHuman{0x2a, 0xa1, 0x98}; // the person's axis colour
    QColor mean{0x1f, 0x5f, 0xc8};
    QColor probe{0x8e, 0x44, 0xad};
    double fontPt = 8.5; // base text size
};

void paintGroupLearningCurve(QPainter& painter, const QRectF& rect, const app::ProtocolGroup& group,
                             const FigureStyle& style = {});
void paintComparison(QPainter& painter, const QRectF& rect,
                     const std::vector<app::SubjectComparison>& rows,
                     const FigureStyle& style = {});
// The human–human bars' legend: who held the agent's axis in those trials, from
// the rows' hhPartner ("human–human (simulated-expert)"; several partners are
// listed in order of first appearance; none recorded: "human–human").
QString humanHumanLegend(const std::vector<app::SubjectComparison>& rows);
// A grid of small panels, one per subject (columns chosen from the rectangle's shape).
void paintSubjectCurves(QPainter& painter, const QRectF& rect, const app::ProtocolGroup& group,
                        const FigureStyle& style = {});

// One line of a generic chart.
struct Series {
    QString name;
    QColor colour;
    QVector<QPointF> points;
    bool markers = false;
    bool rightAxis = false; // drawn against the right-hand y axis
};
struct ChartSpec {
    QString title;
    QString xLabel, yLabel, rightLabel;
    std::optional<std::pair<double, double>> xRange, yRange, rightRange; // else from the data
    std::vector<Series> series;
    std::vector<double> xMarks;    // vertical dashed lines (e.g. the goal moment)
    std::optional<double> cursorX; // a vertical solid line (replay's cursor)
    QString emptyText;
};
// The plot area a chart used (inside its rect) and its x range, for hit-testing and cursors.
struct ChartArea {
    QRectF plot;
    double x0 = 0.0, x1 = 1.0;
    double xAt(double px) const { return x0 + (px - plot.left()) / plot.width() * (x1 - x0); }
    double pxAt(double x) const { return plot.left() + (x - x0) / (x1 - x0) * plot.width(); }
};
ChartArea paintChart(QPainter& painter, const QRectF& rect, const ChartSpec& spec,
                     const FigureStyle& style = {});

// "Nice" tick values covering [low, high] (about `count` of them): base::niceTicks,
// the same as the live plots' axes.
std::vector<double> niceTicks(double low, double high, int count = 5);

// Writes a figure to a file by its suffix: .png (at `dpi`), .svg or .pdf (vector).
// sizeMm is the figure's size on paper. Throws std::runtime_error naming the file.
using FigurePainter = std::function<void(QPainter&, const QRectF&)>;
void exportFigure(const FigurePainter& paint, const QString& path, QSizeF sizeMm = {170, 100},
                  int dpi = 300, const QString& title = QString());

} // namespace cotilt::report
