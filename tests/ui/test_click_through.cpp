// The experimenter's path through the GUI: create a study, add a subject, have
// a duplicate code rejected with the reason at the field, run the smoke
// protocol on the simulated tray with a simulated partner (threaded engine),
// watch the learning curve grow, export the CSV tables and the results chart,
// and find the rows in the files. Built twice: offscreen (widgets only) and,
// with COTILT_UI_TEST_GL, under an X server with the live tray view.

#include "gui_test_support.h"

#include "plots_panel.h"
#include "results_view.h"
#include "tray_renderer.h"
#include "tray_view.h"

#include "cotilt/app/csv_export.h"

#include <QLabel>
#include <QSqlDatabase>
#include <QSqlQuery>
#include <QTableWidget>

using namespace cotilt;
using namespace cotilt::ui;

class TestClickThrough : public QObject {
    Q_OBJECT

private slots:
    void initTestCase();
    void studySubjectsSessionExport();

private:
    QTemporaryDir m_dir;
};

void TestClickThrough::initTestCase() {
    test::prepareApplication();
    QVERIFY(m_dir.isValid());
#ifdef COTILT_UI_TEST_GL
    QString why;
    if (!MainWindow::openGlWidgetsAvailable(&why)) {
        // Under xvfb-run or CI the GL variant must run; elsewhere say why not.
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL(qPrintable("OpenGL widgets are required here: " + why));
        QSKIP(qPrintable("no OpenGL widgets on this platform: " + why));
    }
#endif
}

void TestClickThrough::studySubjectsSessionExport() {
    MainWindow window(COTILT_RESOURCES_DIR);
    window.resize(1280, 960);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));

    // 1. A new study.
    const QString studyPath = m_dir.filePath("pilot.db");
    QString why;
    QVERIFY2(window.openStudy(studyPath, true, &why), qPrintable(why));
    QVERIFY(QFileInfo::exists(studyPath));
    QCOMPARE(window.recentStudies().value(0), QFileInfo(studyPath).absoluteFilePath());
    // Creating it again is refused with the reason.
    QVERIFY(!window.openStudy(studyPath, true, &why));
    QVERIFY2(why.contains("already exists"), qPrintable(why));
    // A damaged study (4 KiB overwritten mid-file) is not opened for writing:
    // the experimenter is told, with the way to salvage it (issue 15, case 4).
    {
        const QString damaged = m_dir.filePath("damaged.db");
        {
            app::StudyDatabase d(damaged);
            for (int i = 0; i < 200; ++i) {
                app::SubjectRecord r;
                r.code = QStringLiteral("D%1").arg(i);
                r.notes = QString(200, QChar('x'));
                d.addSubject(r);
            }
        }
        {
            QSqlDatabase c = QSqlDatabase::addDatabase("QSQLITE", "vacuum");
            c.setDatabaseName(damaged);
            QVERIFY(c.open());
            QVERIFY(QSqlQuery(c).exec("VACUUM"));
            c.close();
        }
        QSqlDatabase::removeDatabase("vacuum");
        QFile f(damaged);
        QVERIFY(f.open(QIODevice::ReadWrite));
        const qint64 middle = (f.size() / 2) & ~qint64(4095);
        QVERIFY(middle > 0 && f.seek(middle));
        QByteArray junk(4096, '\0');
        for (int i = 0; i < junk.size(); ++i)
            junk[i] = static_cast<char>((i * 131 + 7) & 0xff);
        QCOMPARE(f.write(junk), junk.size());
        f.close();
        const QString stillOpen = window.recentStudies().value(0);
        QVERIFY(!window.openStudy(damaged, false, &why));
        QVERIFY2(why.contains("damaged") && why.contains("--salvage-csv"), qPrintable(why));
        QCOMPARE(window.recentStudies().value(0), stillOpen);
    }

    // 2. A subject, then a duplicate code.
    SubjectManager* subjects = window.subjectManager();
    test::addSubjectThroughForm(subjects, "S01", 27);
    QCOMPARE(subjects->visibleSubjectCount(), 1);
    QVERIFY(!subjects->codeError()->isVisible());
    test::addSubjectThroughForm(subjects, "S01", 31);
    QCOMPARE(subjects->visibleSubjectCount(), 1);
    QTRY_VERIFY(subjects->codeError()->isVisible());
    QVERIFY2(subjects->codeError()->text().contains("already used"),
             qPrintable(subjects->codeError()->text()));
    QVERIFY(subjects->codeError()->text().contains("S01"));
    // An empty code and an impossible age are rejected at their fields too.
    subjects->newButton()->click();
    subjects->ageEdit()->setValue(2);
    QTest::mouseClick(subjects->addButton(), Qt::LeftButton);
    QVERIFY(subjects->codeError()->isVisible());
    QVERIFY(subjects->ageError()->isVisible());
    QCOMPARE(subjects->visibleSubjectCount(), 1);
    QCOMPARE(window.sessionPanel()->subjectBox()->count(), 1);

    // 3. The smoke protocol, simulated tray, simulated partner.
    SessionHost* host = window.sessionHost();
    PlotsPanel* plots = window.plotsPanel();
    QSignalSpy finished(host, &SessionHost::sessionFinished);
    QSignalSpy curve(host, &SessionHost::learningCurveUpdated);
    QVector<int> curveSizes; // the series as redrawn, over time
    QTimer sampler;
    connect(&sampler, &QTimer::timeout, [&] {
        if (curveSizes.isEmpty() || curveSizes.back() != plots->learningCurvePoints())
            curveSizes.append(plots->learningCurvePoints());
    });
    sampler.start(20);
    test::startFromPanel(window.sessionPanel(), "S01", "smoke", "intermediate", "paper", 7);
    QVERIFY2(window.sessionPanel()->messageLabel()->text().isEmpty() ||
                 !window.sessionPanel()->messageLabel()->isVisible(),
             qPrintable(window.sessionPanel()->messageLabel()->text()));
    QCOMPARE(host->state(), SessionHost::State::Running);
    QVERIFY(!window.sessionPanel()->startButton()->isEnabled());
    QVERIFY(window.sessionPanel()->emergencyStopButton()->isEnabled());
    QVERIFY(finished.wait(60000));
    const auto outcome = finished.first().first().value<app::SessionOutcome>();
    QVERIFY2(outcome.completed, qPrintable(outcome.message));
    QCOMPARE(host->state(), SessionHost::State::Idle);
    // The curve: block 0 and block 1, one point after the other.
    QVERIFY(curve.count() >= 2);
    QTRY_COMPARE(plots->learningCurvePoints(), 2);
    sampler.stop();
    curveSizes.append(plots->learningCurvePoints());
    // The engine sent the curve with 1, then 2 points; the plot (redrawn at 5 Hz,
    // so it may merge the two) only ever grew.
    QCOMPARE(curve.first().first().value<std::vector<app::LearningCurvePoint>>().size(), 1u);
    QCOMPARE(curve.last().first().value<std::vector<app::LearningCurvePoint>>().size(), 2u);
    QVERIFY(std::is_sorted(curveSizes.begin(), curveSizes.end()));
    QCOMPARE(curveSizes.back(), 2);
    QVERIFY(plots->trainingReturnPoints() > 0);
    QVERIFY(plots->lossPoints() > 0);
    QVERIFY(window.sessionPanel()->phaseLabel()->text().contains("completed"));

    // 4. Results: one subject, both conditions.
    ResultsView* results = window.resultsView();
    QTRY_COMPARE(results->table()->rowCount(), 1);
    QCOMPARE(results->table()->item(0, 0)->text(), QString("S01"));
    QVERIFY(results->table()->item(0, 2)->text().contains("n = 2"));
    QVERIFY(results->table()->item(0, 3)->text().contains("n = 2"));
    QCOMPARE(results->table()->item(0, 8)->text(), QString("HA-HH")); // the protocol's order

    // 5. Export: CSV tables and the chart.
    const QString csvDir = m_dir.filePath("export");
    const QStringList files = results->exportCsv(csvDir);
    QCOMPARE(files.size(), app::CsvExport::fileNames().size());
    auto table = [&](const QString& name) {
        QFile f(csvDir + "/" + name);
        if (!f.open(QIODevice::ReadOnly))
            return QVector<QStringList>{};
        return app::CsvExport::parse(f.readAll(), name);
    };
    const auto subjectRows = table("subjects.csv");
    QCOMPARE(subjectRows.size(), 2); // header + S01
    QVERIFY(subjectRows[1].contains("S01"));
    const auto episodes = table("episodes.csv");
    // smoke: 2 + 2 tests, the 50 training steps, 2 human–human trials.
    QVERIFY2(episodes.size() >= 1 + 2 + 1 + 2 + 2, qPrintable(QString::number(episodes.size())));
    const int sessionCol = episodes[0].indexOf("session_id") >= 0
                               ? episodes[0].indexOf("session_id")
                               : episodes[0].indexOf("session");
    QVERIFY2(sessionCol >= 0, qPrintable(episodes[0].join(',')));
    for (int r = 1; r < episodes.size(); ++r)
        QCOMPARE(episodes[r][sessionCol], QString::number(outcome.sessionId));
    const auto learning = table("learning_curve.csv");
    QCOMPARE(learning.size(), 1 + 2);
    QVERIFY(table("transitions.csv").size() > 50);
    const QString png = m_dir.filePath("comparison.png");
    const QString svg = m_dir.filePath("comparison.svg");
    results->exportChart(png);
    results->exportChart(svg);
    QVERIFY(QImage(png).width() > 0);
    QFile svgFile(svg);
    QVERIFY(svgFile.open(QIODevice::ReadOnly));
    QVERIFY(svgFile.readAll().contains("<svg"));

#ifdef COTILT_UI_TEST_GL
    // 6. The tray view drew the session with its GL renderer.
    TrayView* tray = window.trayView();
    QVERIFY(tray);
    QVERIFY2(tray->renderError().isEmpty(), qPrintable(tray->renderError()));
    QVERIFY(tray->framesDrawn() > 1);
    const QImage frame = tray->grabFramebuffer();
    const TrayFrame drawn = tray->lastDrawnFrame();
    const auto g = computeTrayGeometry(QSizeF(frame.size()) / tray->framebufferPixelRatio(),
                                       tray->trayLayout(), true);
    const QPointF goal = g.toPixel(tray->trayLayout().goal.centre) * tray->framebufferPixelRatio();
    const QColor atGoal = frame.pixelColor(goal.toPoint());
    const TrayPalette& pal = TrayRenderer::palette();
    const bool goalColoured = (std::abs(atGoal.green() - pal.goal.green()) < 12 &&
                               std::abs(atGoal.red() - pal.goal.red()) < 12) ||
                              (std::abs(atGoal.green() - pal.goalReached.green()) < 12);
    const QColor atBall = frame.pixelColor(g.toPixel(drawn.ball).toPoint());
    QVERIFY2(goalColoured || std::abs(atBall.blue() - pal.ball.blue()) < 12,
             qPrintable(QStringLiteral("goal pixel rgb(%1,%2,%3)")
                            .arg(atGoal.red())
                            .arg(atGoal.green())
                            .arg(atGoal.blue())));
    QVERIFY(std::abs(atBall.blue() - pal.ball.blue()) < 12 && atBall.red() < 80);
#endif
    window.close();
}

QTEST_MAIN(TestClickThrough)
#include "test_click_through.moc"
