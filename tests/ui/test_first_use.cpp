// The window as a new user meets it (issue 16): the Session panel's subject
// after the first subject is added and when a study with subjects is opened,
// round ticks on the plots' y axes, what the idle progress bars say, labels
// that fit at 1280 x 800, and the tab order through the Subjects form and the
// Session panel. Widgets, offscreen.

#include "gui_test_support.h"
#include "session_panel_transfer.h"

#include "plots_panel.h"

#include "cotilt/app/sac_spec.h"
#include "cotilt/base/nice_ticks.h"

#include <QPlainTextEdit>
#include <QValueAxis>

#include <cmath>

using namespace cotilt;
using namespace cotilt::ui;

namespace {

// The tick values a QValueAxis shows (TicksFixed: count ticks from min to max).
std::vector<double> axisTicks(const QValueAxis* axis) {
    std::vector<double> ticks;
    const int n = axis->tickCount();
    for (int i = 0; i < n; ++i)
        ticks.push_back(axis->min() + (axis->max() - axis->min()) * i / (n - 1));
    return ticks;
}

// The same ticks, to rounding (the axis computes them from min, max and count).
bool sameTicks(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size())
        return false;
    for (std::size_t i = 0; i < a.size(); ++i)
        if (std::fabs(a[i] - b[i]) > 1e-9 * std::max(1.0, std::fabs(b[i])))
            return false;
    return true;
}

// Evenly spaced by 1, 2, 2.5 or 5 times a power of ten, each a whole multiple of the step.
bool roundTicks(const std::vector<double>& t) {
    if (t.size() < 2)
        return false;
    const double step = t[1] - t[0];
    const double magnitude = std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    const double m = step / magnitude;
    if (std::fabs(m - 1) > 1e-6 && std::fabs(m - 2) > 1e-6 && std::fabs(m - 2.5) > 1e-6 &&
        std::fabs(m - 5) > 1e-6)
        return false;
    for (std::size_t i = 0; i < t.size(); ++i) {
        const double k = t[i] / step;
        if (std::fabs(k - std::round(k)) > 1e-6 || std::fabs(t[i] - t[0] - step * i) > step * 1e-6)
            return false;
    }
    return true;
}

QString text(const std::vector<double>& v) {
    QStringList parts;
    for (double x : v)
        parts << QString::number(x);
    return parts.join(", ");
}

app::EpisodeRecord trainingEpisode(double episodeReturn) {
    app::EpisodeRecord e;
    e.phase = app::Phase::Train;
    e.status = app::EpisodeStatus::Completed;
    e.episodeReturn = episodeReturn;
    return e;
}

// Presses Tab `presses` times from `start`; the widgets that had the focus.
QList<QWidget*> tabChain(QWidget* start, int presses) {
    start->setFocus(Qt::TabFocusReason);
    QList<QWidget*> chain{QApplication::focusWidget()};
    for (int i = 0; i < presses; ++i) {
        QTest::keyClick(QApplication::focusWidget(), Qt::Key_Tab);
        chain << QApplication::focusWidget();
    }
    return chain;
}

// `w` itself or its inner editor (an editable combo box's line edit) has the focus.
bool holds(QWidget* w, QWidget* focus) {
    return focus && (w == focus || w->isAncestorOf(focus) || focus->focusProxy() == w);
}

} // namespace

class TestFirstUse : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void subjectSelectedAfterAdding();
    void subjectSelectedWhenAStudyIsOpened();
    void yAxisTicksAreRound();
    void idleProgressBarsSaySomething();
    void labelsFitAt1280x800();
    void tabOrderThroughSubjectsAndSession();

private:
    QTemporaryDir m_dir;
};

void TestFirstUse::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
}

void TestFirstUse::subjectSelectedAfterAdding() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800);
    window.show();
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("new.db"), true, &why), qPrintable(why));
    QComboBox* subject = window.sessionPanel()->subjectBox();
    // No subject yet: the placeholder says what to do.
    QCOMPARE(subject->count(), 0);
    QCOMPARE(subject->currentIndex(), -1);
    QCOMPARE(subject->placeholderText(), QStringLiteral("add a subject first"));

    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);
    QCOMPARE(subject->count(), 1);
    QCOMPARE(subject->currentText(), QStringLiteral("S01"));
    QVERIFY(window.sessionPanel()->request().subjectId > 0);
    // The next one added is the one selected (the session is usually for them).
    test::addSubjectThroughForm(window.subjectManager(), "S00", 31);
    QCOMPARE(subject->count(), 2);
    QCOMPARE(subject->currentText(), QStringLiteral("S00"));
}

void TestFirstUse::subjectSelectedWhenAStudyIsOpened() {
    const QString path = m_dir.filePath("ten.db");
    {
        app::StudyDatabase db(path);
        for (int i = 1; i <= 10; ++i) {
            app::SubjectRecord s;
            s.code = QStringLiteral("S%1").arg(i, 2, 10, QLatin1Char('0'));
            db.addSubject(s);
        }
    }
    MainWindow window(COTILT_RESOURCES_DIR);
    window.show();
    QString why;
    QVERIFY2(window.openStudy(path, false, &why), qPrintable(why));
    QComboBox* subject = window.sessionPanel()->subjectBox();
    QCOMPARE(subject->count(), 10);
    QCOMPARE(subject->currentIndex(), 0);
    QCOMPARE(subject->currentText(), QStringLiteral("S01"));
}

void TestFirstUse::yAxisTicksAreRound() {
    PlotsPanel plots;
    // Before any session (the window as it opens): every y axis has round ticks.
    for (const QValueAxis* axis : {plots.learningCurveAxisY(), plots.returnAxisY(),
                                   plots.lossAxisY(), plots.periodAxisY()}) {
        const std::vector<double> ticks = axisTicks(axis);
        QVERIFY2(sameTicks(ticks, base::niceTicks(ticks.front(), ticks.back(), 4)),
                 qPrintable(axis->titleText() + ": " + text(ticks)));
        QVERIFY2(roundTicks(ticks), qPrintable(axis->titleText() + ": " + text(ticks)));
    }
    plots.reset(1000);
    // The returns axis: -216 … 18 had ticks at 10, -42, -95, -147, -200.
    plots.addEpisode(trainingEpisode(-216));
    plots.addEpisode(trainingEpisode(18));
    plots.redrawNow();
    const std::vector<double> returns = axisTicks(plots.returnAxisY());
    QVERIFY2(returns.front() <= -216 && returns.back() >= 18,
             qPrintable(QStringLiteral("%1 … %2").arg(returns.front()).arg(returns.back())));
    for (double t : returns)
        QVERIFY2(std::fabs(t / 50 - std::round(t / 50)) < 1e-6, qPrintable(QString::number(t)));
    QVERIFY2(sameTicks(returns, base::niceTicks(-216 - 0.08 * 234, 18 + 0.08 * 234, 4)),
             qPrintable(text(returns)));

    // Losses of 6.05 … -0.148 (ticks had read 6.05, 2.95, -0.148): whole numbers now.
    QVector<app::UpdateRecord> updates(2);
    updates[0].updateIndex = 1;
    updates[0].criticLoss = 6.05f;
    updates[0].actorLoss = -0.148f;
    updates[0].alpha = 0.5f;
    updates[1] = updates[0];
    updates[1].updateIndex = 2;
    plots.addUpdates(updates);
    plots.redrawNow();
    const std::vector<double> losses = axisTicks(plots.lossAxisY());
    QVERIFY(losses.size() >= 3);
    const double step = losses[1] - losses[0];
    QVERIFY2(step == 1 || step == 2 || step == 2.5 || step == 5, qPrintable(QString::number(step)));
    for (double t : losses)
        QVERIFY2(std::fabs(t / step - std::round(t / step)) < 1e-6, qPrintable(QString::number(t)));
    QCOMPARE(plots.lossAxisY()->labelFormat(),
             step == 2.5 ? QStringLiteral("%.1f") : QStringLiteral("%.0f"));
    // The score axis of the learning curve: 0, 50, … 200.
    QVERIFY2(sameTicks(axisTicks(plots.learningCurveAxisY()), {0, 50, 100, 150, 200}),
             qPrintable(text(axisTicks(plots.learningCurveAxisY()))));
}

void TestFirstUse::idleProgressBarsSaySomething() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800);
    window.show();
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("idle.db"), true, &why), qPrintable(why));
    SessionPanel* panel = window.sessionPanel();
    QCOMPARE(panel->sessionProgressBar()->text(), QStringLiteral("not started"));
    QCOMPARE(panel->burstProgressBar()->text(), QStringLiteral("after each block"));
    // A burst's text (the longest the bar shows) fits inside the bar.
    QProgressBar* bar = panel->burstProgressBar();
    const QString burst = QStringLiteral("12,345/12,345 · 12:34 left");
    QVERIFY2(bar->fontMetrics().horizontalAdvance(burst) + 8 <= bar->width(),
             qPrintable(QStringLiteral("%1 px for '%2' in a bar of %3 px")
                            .arg(bar->fontMetrics().horizontalAdvance(burst))
                            .arg(burst)
                            .arg(bar->width())));
    QCOMPARE(bar->alignment() & Qt::AlignHorizontal_Mask, Qt::AlignHCenter);
}

void TestFirstUse::labelsFitAt1280x800() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("fit.db"), true, &why), qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);
    QCoreApplication::processEvents();
    int checked = 0;
    const QStringList unfit = test::unfitWidgets(&window, &checked);
    QVERIFY2(unfit.isEmpty(), qPrintable(unfit.join('\n')));
    QVERIFY2(checked >= 30, qPrintable(QString::number(checked))); // the window was looked at
    // The preset box opens on the default and says so first, where the closed
    // box shows it; its tooltip has the whole description.
    QComboBox* preset = window.sessionPanel()->presetBox();
    QCOMPARE(preset->currentData().toString(), app::defaultPresetName());
    QVERIFY2(preset->currentText().startsWith(app::defaultPresetName() + " (default; "),
             qPrintable(preset->currentText()));
    QCOMPARE(preset->toolTip(), preset->currentText());
    QVERIFY(SessionPanel::selectData(preset, "paper"));
    QVERIFY(!preset->currentText().contains("default"));
    QCOMPARE(preset->toolTip(), preset->currentText());
}

void TestFirstUse::tabOrderThroughSubjectsAndSession() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 800);
    window.show();
    window.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&window));
    QString why;
    QVERIFY2(window.openStudy(m_dir.filePath("tab.db"), true, &why), qPrintable(why));
    test::addSubjectThroughForm(window.subjectManager(), "S01", 27);
    SubjectManager* s = window.subjectManager();
    s->newButton()->click(); // an empty form: Save and Archive are off

    // The Subjects form in the order it is filled in, then Add.
    const QList<QWidget*> form{s->codeEdit(),  s->ageEdit(),   s->sexEdit(),  s->handednessEdit(),
                               s->notesEdit(), s->addButton(), s->newButton()};
    const QList<QWidget*> formChain = tabChain(s->codeEdit(), form.size() - 1);
    for (int i = 0; i < form.size(); ++i)
        QVERIFY2(holds(form[i], formChain[i]),
                 qPrintable(
                     QStringLiteral("Subjects form, Tab %1: expected %2, focus on %3")
                         .arg(i)
                         .arg(form[i]->metaObject()->className(),
                              formChain[i] ? formChain[i]->metaObject()->className() : "nothing")));

    // The Session panel top to bottom (simulated backend: no rig fields), then Start.
    SessionPanel* p = window.sessionPanel();
    QVERIFY(SessionPanel::selectData(p->backendBox(), "sim"));
    const QList<QWidget*> panel{p->subjectBox(), p->protocolBox(), p->layoutBox(),
                                p->backendBox(), p->partnerBox(),  p->hhPartnerBox(),
                                p->presetBox(),  p->seedBox(),     p->agentInitForm()->sourceBox(),
                                p->startButton()};
    const QList<QWidget*> panelChain = tabChain(p->subjectBox(), panel.size() - 1);
    for (int i = 0; i < panel.size(); ++i)
        QVERIFY2(holds(panel[i], panelChain[i]),
                 qPrintable(QStringLiteral("Session panel, Tab %1: expected %2, focus on %3")
                                .arg(i)
                                .arg(panel[i]->metaObject()->className(),
                                     panelChain[i] ? panelChain[i]->metaObject()->className()
                                                   : "nothing")));
}

QTEST_MAIN(TestFirstUse)
#include "test_first_use.moc"
