#pragma once
// The paper's figure (b): per subject, the human–agent and the human–human
// test scores as mean ± SEM bars, with Welch's p above each pair. Painted with
// QPainter so the same drawing goes to the screen, a PNG and an SVG.

#include "cotilt/app/statistics.h"

#include <QWidget>

#include <vector>

namespace cotilt::ui {

class ComparisonChart : public QWidget {
    Q_OBJECT
public:
    explicit ComparisonChart(QWidget* parent = nullptr);

    void setComparisons(std::vector<app::SubjectComparison> comparisons);
    const std::vector<app::SubjectComparison>& comparisons() const { return m_rows; }
    // Draws the chart into `rect` of any paint device.
    void paint(QPainter& painter, const QRectF& rect) const;

    // Writes the chart; the format follows the suffix (.png or .svg). Throws
    // std::runtime_error naming the file when it cannot be written.
    void exportTo(const QString& path, QSize size = {1200, 700}) const;

    static QString formatP(double p);

    QSize sizeHint() const override { return {640, 320}; }
    QSize minimumSizeHint() const override { return {320, 200}; }

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    std::vector<app::SubjectComparison> m_rows;
};

} // namespace cotilt::ui
