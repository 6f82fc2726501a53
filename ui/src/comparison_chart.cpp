#include "comparison_chart.h"

#include <QFileInfo>
#include <QImage>
#include <QPainter>
#include <QSvgGenerator>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cotilt::ui {

namespace {
const QColor kHumanAgent(0xe0, 0x7b, 0x24);
const QColor kHumanHuman(0x2a, 0xa1, 0x98);
constexpr double kMaxScore = 200.0;
} // namespace

ComparisonChart::ComparisonChart(QWidget* parent)
    : QWidget(parent) {
    setMinimumSize(minimumSizeHint());
}

void ComparisonChart::setComparisons(std::vector<app::SubjectComparison> comparisons) {
    m_rows = std::move(comparisons);
    update();
}

QString ComparisonChart::formatP(double p) {
    if (!std::isfinite(p))
        return QStringLiteral("p n/a");
    if (p < 0.001)
        return QStringLiteral("p < 0.001");
    return QStringLiteral("p = %1").arg(p, 0, 'f', 3);
}

void ComparisonChart::paintEvent(QPaintEvent*) {
    QPainter painter(this);
    painter.fillRect(rect(), palette().base());
    paint(painter, rect());
}

void ComparisonChart::paint(QPainter& painter, const QRectF& rect) const {
    painter.save();
    painter.setRenderHint(QPainter::Antialiasing);
    const QColor text = palette().color(QPalette::Text);
    const QColor grid = palette().color(QPalette::Mid);
    QFont font = painter.font();
    const double unit = std::clamp(rect.height() / 40.0, 7.0, 14.0);
    font.setPointSizeF(unit);
    painter.setFont(font);
    const QFontMetricsF fm(font);

    const QRectF title(rect.left(), rect.top() + 4, rect.width(), fm.height() * 1.4);
    QFont bold = font;
    bold.setBold(true);
    painter.setFont(bold);
    painter.setPen(text);
    painter.drawText(title, Qt::AlignCenter,
                     tr("Test score per subject: human–agent vs human–human (mean ± SEM)"));
    painter.setFont(font);

    const double left = rect.left() + fm.horizontalAdvance("200") + fm.height() * 2;
    const double right = rect.right() - 10;
    const double top = title.bottom() + fm.height() * 2.2;   // room for p-values
    const double bottom = rect.bottom() - fm.height() * 3.2; // labels and legend
    const QRectF plot(QPointF(left, top), QPointF(right, bottom));
    if (plot.width() < 20 || plot.height() < 20) {
        painter.restore();
        return;
    }
    auto yOf = [&](double score) {
        return plot.bottom() - std::clamp(score, 0.0, kMaxScore) / kMaxScore * plot.height();
    };

    // Axis and grid.
    for (int s = 0; s <= 200; s += 50) {
        const double y = yOf(s);
        painter.setPen(QPen(grid, 0.5, s == 0 ? Qt::SolidLine : Qt::DotLine));
        painter.drawLine(QPointF(plot.left(), y), QPointF(plot.right(), y));
        painter.setPen(text);
        painter.drawText(QRectF(plot.left() - fm.horizontalAdvance("200") - 6, y - fm.height() / 2,
                                fm.horizontalAdvance("200"), fm.height()),
                         Qt::AlignRight | Qt::AlignVCenter, QString::number(s));
    }
    painter.save();
    painter.translate(rect.left() + fm.height() * 0.2, plot.center().y());
    painter.rotate(-90);
    painter.drawText(QRectF(-plot.height() / 2, 0, plot.height(), fm.height()), Qt::AlignCenter,
                     tr("test score (0–200)"));
    painter.restore();

    if (m_rows.empty()) {
        painter.setPen(text);
        painter.drawText(plot, Qt::AlignCenter | Qt::TextWordWrap,
                         tr("No completed session with human–human trials yet.\nRun a protocol "
                            "such as exp2 to the end to compare the two conditions."));
        painter.restore();
        return;
    }

    const double slot = plot.width() / static_cast<double>(m_rows.size());
    const double barW = std::min(slot * 0.32, 60.0);
    auto drawBar = [&](double cx, const app::Summary& s, const QColor& colour) {
        if (s.n == 0 || !std::isfinite(s.mean))
            return -1.0;
        const QRectF bar(QPointF(cx - barW / 2, yOf(s.mean)),
                         QPointF(cx + barW / 2, plot.bottom()));
        painter.fillRect(bar, colour);
        double topY = bar.top();
        if (std::isfinite(s.sem)) {
            const double y0 = yOf(s.mean - s.sem), y1 = yOf(s.mean + s.sem);
            painter.setPen(QPen(text, 1.4));
            painter.drawLine(QPointF(cx, y0), QPointF(cx, y1));
            painter.drawLine(QPointF(cx - barW / 5, y0), QPointF(cx + barW / 5, y0));
            painter.drawLine(QPointF(cx - barW / 5, y1), QPointF(cx + barW / 5, y1));
            topY = std::min(topY, y1);
        }
        return topY;
    };
    for (std::size_t i = 0; i < m_rows.size(); ++i) {
        const app::SubjectComparison& c = m_rows[i];
        const double cx = plot.left() + slot * (static_cast<double>(i) + 0.5);
        const double a = drawBar(cx - barW * 0.55, c.humanAgent, kHumanAgent);
        const double b = drawBar(cx + barW * 0.55, c.humanHuman, kHumanHuman);
        double pairTop = std::min(a < 0 ? plot.bottom() : a, b < 0 ? plot.bottom() : b);
        painter.setPen(text);
        if (c.test.valid) {
            const double y = pairTop - fm.height() * 0.6;
            painter.drawLine(QPointF(cx - barW * 0.55, y), QPointF(cx + barW * 0.55, y));
            painter.drawText(QRectF(cx - slot / 2, y - fm.height() * 1.2, slot, fm.height()),
                             Qt::AlignCenter, formatP(c.test.p));
        }
        painter.drawText(QRectF(cx - slot / 2, plot.bottom() + 3, slot, fm.height()),
                         Qt::AlignCenter, c.subjectCode);
    }

    // Legend.
    const double ly = rect.bottom() - fm.height() * 1.4;
    double lx = plot.left();
    for (const auto& [colour, label] :
         {std::pair{kHumanAgent, tr("human–agent (last block's tests)")},
          std::pair{kHumanHuman, tr("human–human (expert partner)")}}) {
        painter.fillRect(QRectF(lx, ly + fm.height() * 0.2, fm.height() * 0.8, fm.height() * 0.8),
                         colour);
        painter.setPen(text);
        painter.drawText(QPointF(lx + fm.height(), ly + fm.ascent()), label);
        lx += fm.height() * 1.6 + fm.horizontalAdvance(label);
    }
    painter.restore();
}

void ComparisonChart::exportTo(const QString& path, QSize size) const {
    const QString suffix = QFileInfo(path).suffix().toLower();
    if (suffix == QLatin1String("svg")) {
        QSvgGenerator svg;
        svg.setFileName(path);
        svg.setSize(size);
        svg.setViewBox(QRect(QPoint(0, 0), size));
        svg.setTitle(tr("cotilt: human–agent vs human–human"));
        QPainter painter;
        if (!painter.begin(&svg))
            throw std::runtime_error(
                QStringLiteral("%1: cannot be written (check the folder exists "
                               "and is writable)")
                    .arg(path)
                    .toStdString());
        painter.fillRect(QRect(QPoint(0, 0), size), Qt::white);
        paint(painter, QRectF(QPointF(0, 0), size));
        painter.end();
        if (!QFileInfo::exists(path))
            throw std::runtime_error(
                QStringLiteral("%1: the SVG was not written").arg(path).toStdString());
        return;
    }
    if (suffix != QLatin1String("png"))
        throw std::runtime_error(QStringLiteral("%1: choose a file name ending in .png or .svg")
                                     .arg(path)
                                     .toStdString());
    QImage image(size, QImage::Format_ARGB32_Premultiplied);
    image.fill(Qt::white);
    QPainter painter(&image);
    paint(painter, QRectF(QPointF(0, 0), size));
    painter.end();
    if (!image.save(path, "PNG"))
        throw std::runtime_error(
            QStringLiteral("%1: cannot be written (check the folder exists and "
                           "is writable)")
                .arg(path)
                .toStdString());
}

} // namespace cotilt::ui
