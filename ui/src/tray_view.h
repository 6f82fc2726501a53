#pragma once
// The live tray: a thin QOpenGLWidget around TrayRenderer. It keeps the latest
// snapshot from the control loop and a short trail of ball positions, and
// redraws on its own timer (at most 60 Hz, only when something changed), never
// per snapshot. Labels and the participant's score are painted over the GL
// image with QPainter.

#include "tray_renderer.h"

#include "cotilt/app/control_loop.h"
#include "cotilt/sim/layout.h"

#include <QElapsedTimer>
#include <QOpenGLWidget>
#include <QTimer>

#include <deque>

namespace cotilt::ui {

class TrayView : public QOpenGLWidget {
    Q_OBJECT
public:
    enum class Mode {
        Experimenter, // tray, gauges and their labels
        Participant,  // tray and a large score only
    };
    explicit TrayView(Mode mode = Mode::Experimenter, QWidget* parent = nullptr);
    ~TrayView() override;

    void setLayout(const sim::Layout& layout);
    const sim::Layout& trayLayout() const { return m_renderer.layout(); }
    // Shown at the top in participant mode ("Score 182", "Get ready").
    void setCaption(const QString& caption);

    // Frames drawn in the last full second.
    double framesPerSecond() const { return m_fps; }
    qint64 framesDrawn() const { return m_framesDrawn; }
    // The reason the GL renderer could not start, or empty.
    QString renderError() const { return m_renderError; }
    TrayFrame currentFrame() const { return m_frame; }
    // Ball positions kept for the trail.
    static constexpr int kTrailLength = 24;

    QSize sizeHint() const override { return {560, 560}; }
    QSize minimumSizeHint() const override { return {240, 240}; }

public slots:
    void showSnapshot(const cotilt::app::TraySnapshot& snapshot);
    // Back to a level tray with the ball at the start (no session).
    void clear();

signals:
    void framesPerSecondChanged(double fps);
    void renderFailed(const QString& reason);

protected:
    void initializeGL() override;
    void paintGL() override;

private:
    void drawLabels(QPainter& painter, const TrayGeometry& g);
    void releaseGl();

    Mode m_mode;
    TrayRenderer m_renderer;
    TrayFrame m_frame;
    std::deque<sim::Vec2> m_trail;
    int m_lastEpisodeKey = -1; // block·phase·episode of the last snapshot
    int m_lastEpisodeStep = 0;
    bool m_dirty = true;
    QString m_caption;
    QString m_renderError;

    QTimer m_redrawTimer; // ≤ 60 Hz, redraws when m_dirty
    QElapsedTimer m_fpsClock;
    int m_framesThisSecond = 0;
    double m_fps = 0.0;
    qint64 m_framesDrawn = 0;
};

} // namespace cotilt::ui
