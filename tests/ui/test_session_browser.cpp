// The session browser and episode replay (GL, under xvfb-run): the browser lists
// the sessions of a seeded study, filters and sorts them, and shows the selected
// one's episodes and events; replaying an episode puts the ball, at each step,
// exactly where the stored transition says (the floats as stored); the slider,
// single steps and speeds work; an interrupted attempt's episode is marked;
// a damaged or newer-schema study is
// refused by the browser; and replaying while a real-time session runs leaves
// the loop's own timing reports as they were without it.

#include "gui_test_support.h"
#include "seeded_study.h"

#include "chart_widget.h"
#include "episode_replay.h"
#include "session_browser.h"
#include "tray_view.h"

#include <QComboBox>
#include <QLabel>
#include <QSlider>
#include <QSortFilterProxyModel>
#include <QSqlQuery>
#include <QTableView>
#include <QTableWidget>

using namespace cotilt;
using namespace cotilt::ui;

class TestSessionBrowser : public QObject {
    Q_OBJECT
private slots:
    void initTestCase();
    void browserListsFiltersAndSortsTheSessions();
    void selectingShowsEpisodesEventsAndCurves();
    void replayShowsTheStoredStateAtEveryStep();
    void sliderStepsAndSpeeds();
    void interruptedAttemptsEpisodeIsMarked();
    void refusedStudies();
    void replayDuringARealTimeSessionLeavesLoopTimingAsItWas();

private:
    QTemporaryDir m_dir;
    cotilt::test::SeededStudy m_study;
    std::unique_ptr<MainWindow> m_window;
};

void TestSessionBrowser::initTestCase() {
    ui::test::prepareApplication();
    QString why;
    if (!MainWindow::openGlWidgetsAvailable(&why)) {
        if (qEnvironmentVariableIsSet("CI") || qEnvironmentVariableIsSet("DISPLAY"))
            QFAIL(qPrintable("OpenGL widgets are required here: " + why));
        QSKIP(qPrintable("no OpenGL widgets on this platform: " + why));
    }
    m_study = cotilt::test::writeSeededStudy(m_dir.filePath("study.db"), 4);
    m_window = std::make_unique<MainWindow>(QStringLiteral(COTILT_RESOURCES_DIR));
    m_window->resize(1280, 960);
    m_window->show();
    QVERIFY(QTest::qWaitForWindowExposed(m_window.get()));
    QVERIFY2(m_window->openStudy(m_study.path, false, &why), qPrintable(why));
}

void TestSessionBrowser::browserListsFiltersAndSortsTheSessions() {
    SessionBrowser* b = m_window->sessionBrowser();
    QCOMPARE(b->studyPath(), QFileInfo(m_study.path).absoluteFilePath());
    // 4 completed, S01's superseded one, S02's interrupted one, S03's running one.
    QCOMPARE(b->sessionCount(), 7);
    QCOMPARE(b->proxy()->rowCount(), 7);
    auto cell = [&](int row, int column) { return b->proxy()->index(row, column).data(); };
    b->filterEdit()->setText("interrupted");
    QCOMPARE(b->proxy()->rowCount(), 1);
    QCOMPARE(cell(0, SessionBrowser::SessionColumn).toLongLong(), m_study.interrupted);
    QCOMPARE(cell(0, SessionBrowser::SubjectColumn).toString(), QStringLiteral("S02"));
    b->filterEdit()->setText("S01");
    QCOMPARE(b->proxy()->rowCount(), 2);
    b->filterEdit()->clear();
    QCOMPARE(b->proxy()->rowCount(), 7);
    // Sorting by the final test mean: numbers in order, the sessions without one ("—") apart.
    b->sessionTable()->sortByColumn(SessionBrowser::FinalMeanColumn, Qt::DescendingOrder);
    double previous = 1e9;
    int numbers = 0;
    for (int r = 0; r < b->proxy()->rowCount(); ++r) {
        const QVariant v = cell(r, SessionBrowser::FinalMeanColumn);
        bool ok = false;
        const double x = v.toDouble(&ok);
        if (ok && v.typeId() == QMetaType::Double) {
            QVERIFY2(x <= previous, qPrintable(QStringLiteral("%1 after %2").arg(x).arg(previous)));
            previous = x;
            ++numbers;
        }
    }
    QCOMPARE(numbers, 5); // the completed sessions
    b->sessionTable()->sortByColumn(SessionBrowser::SessionColumn, Qt::AscendingOrder);
    QCOMPARE(cell(0, SessionBrowser::SessionColumn).toLongLong(), 1);
}

void TestSessionBrowser::selectingShowsEpisodesEventsAndCurves() {
    SessionBrowser* b = m_window->sessionBrowser();
    const qint64 s2 = m_study.completed[1];
    b->selectSession(s2);
    QCOMPARE(b->selectedSession(), s2);
    const app::StudyDatabase db = app::StudyDatabase::openReadOnly(m_study.path);
    QCOMPARE(b->episodesTable()->rowCount(), db.episodes(s2).size());
    QCOMPARE(b->eventsTable()->rowCount(), db.events(s2).size());
    bool fault = false;
    for (int r = 0; r < b->eventsTable()->rowCount(); ++r)
        fault = fault || b->eventsTable()->item(r, 2)->text() == QLatin1String("fault");
    QVERIFY(fault);
    // Test points of blocks 0 and 6 in the learning curve.
    int points = 0;
    for (const report::Series& s : b->curveChart()->spec().series)
        points += s.markers ? s.points.size() : 0;
    QCOMPARE(points, 2);
    QVERIFY(b->summary()->text().contains(QStringLiteral("Session %1").arg(s2)));
}

void TestSessionBrowser::replayShowsTheStoredStateAtEveryStep() {
    SessionBrowser* b = m_window->sessionBrowser();
    QString why;
    // As a double-click in the episodes table does.
    b->selectSession(m_study.replaySession);
    int row = -1;
    for (int r = 0; r < b->episodesTable()->rowCount(); ++r) {
        if (b->episodesTable()->item(r, 1)->text().toLongLong() == m_study.replaySeq)
            row = r;
    }
    QVERIFY(row >= 0);
    emit b->episodesTable()->cellDoubleClicked(row, 0);
    ReplayWindow* w = b->replayWindow();
    QVERIFY(w);
    QVERIFY(QTest::qWaitForWindowExposed(w));
    QVERIFY(w->trayView());
    const app::StudyDatabase db = app::StudyDatabase::openReadOnly(m_study.path);
    const QVector<app::TransitionRecord> stored =
        db.transitions(m_study.replaySession, m_study.replayAttempt, m_study.replaySeq);
    QCOMPARE(stored.size(), m_study.replaySteps);
    ReplayController* c = w->controller();
    QCOMPARE(c->frameCount(), stored.size() + 1);
    for (int i = 0; i <= stored.size(); ++i) {
        w->slider()->setValue(i);
        QCOMPARE(c->position(), i);
        const std::array<float, 6>& s =
            i < stored.size() ? stored[i].state : stored.last().nextState;
        const TrayFrame f = w->trayView()->currentFrame();
        // Exactly the stored floats.
        QCOMPARE(f.ball.x, double(s[0]));
        QCOMPARE(f.ball.y, double(s[1]));
        QCOMPARE(f.tiltXRad, double(s[4]));
        QCOMPARE(f.tiltYRad, double(s[5]));
        QCOMPARE(f.commandX, double(stored[std::min<int>(i, stored.size() - 1)].agentAction));
        QCOMPARE(f.path.size(), std::size_t(stored.size() + 1));
        QCOMPARE(f.goalReached, c->goalFrame() >= 0 && i >= c->goalFrame());
        if (i % 25 == 0 || i == stored.size()) {
            // And the GL view draws that frame.
            QTRY_COMPARE(w->trayView()->lastDrawnFrame().ball.x, double(s[0]));
            QTRY_COMPARE(w->trayView()->lastDrawnFrame().ball.y, double(s[1]));
        }
    }
    // The cursor of both time series follows.
    QCOMPARE(w->commandsChart()->spec().cursorX.value_or(-1), double(stored.size()));
    QCOMPARE(w->tiltsChart()->spec().cursorX.value_or(-1), double(stored.size()));
    if (c->goalFrame() >= 0)
        QCOMPARE(w->commandsChart()->spec().xMarks.size(), std::size_t(1));
}

void TestSessionBrowser::sliderStepsAndSpeeds() {
    ReplayWindow* w = m_window->sessionBrowser()->replayWindow();
    QVERIFY(w);
    ReplayController* c = w->controller();
    const int last = c->frameCount() - 1;
    w->slider()->setValue(10);
    QCOMPARE(c->position(), 10);
    QVERIFY(w->stepLabel()->text().startsWith("step 10 /"));
    QTest::mouseClick(w->stepForwardButton(), Qt::LeftButton);
    QCOMPARE(c->position(), 11);
    QCOMPARE(w->slider()->value(), 11);
    QTest::mouseClick(w->stepBackButton(), Qt::LeftButton);
    QTest::mouseClick(w->stepBackButton(), Qt::LeftButton);
    QCOMPARE(c->position(), 9);
    w->slider()->setValue(0);
    QTest::mouseClick(w->stepBackButton(), Qt::LeftButton);
    QCOMPARE(c->position(), 0); // not before the first step
    // Every speed is offered; 8× plays the episode through to its end and stops.
    QCOMPARE(w->speedBox()->count(), 6);
    QCOMPARE(w->speedBox()->itemData(0).toDouble(), 0.25);
    QCOMPARE(w->speedBox()->itemData(5).toDouble(), 8.0);
    w->speedBox()->setCurrentIndex(5);
    QCOMPARE(c->speed(), 8.0);
    QVector<int> seen;
    auto conn = connect(c, &ReplayController::positionChanged, this, [&](int p) { seen << p; });
    QTest::mouseClick(w->playButton(), Qt::LeftButton);
    QVERIFY(c->isPlaying());
    QCOMPARE(w->playButton()->text(), QStringLiteral("Pause"));
    // At 8× and 200 ms per step, 8 steps take 0.2 s; the whole episode a few seconds.
    QTRY_VERIFY_WITH_TIMEOUT(!c->isPlaying(), 20000);
    disconnect(conn);
    QCOMPARE(c->position(), last);
    QVERIFY(std::is_sorted(seen.begin(), seen.end()));
    QCOMPARE(w->playButton()->text(), QStringLiteral("Play"));
    // 0.25×: playing from the start moves forward, and Space pauses it where it is.
    w->speedBox()->setCurrentIndex(0);
    QCOMPARE(c->speed(), 0.25);
    w->slider()->setValue(0);
    w->activateWindow();
    QTest::keyClick(w, Qt::Key_Space);
    QVERIFY(c->isPlaying());
    QTRY_VERIFY_WITH_TIMEOUT(c->position() >= 1, 5000);
    QTest::keyClick(w, Qt::Key_Space);
    QVERIFY(!c->isPlaying());
    const int held = c->position();
    QTest::qWait(300);
    QCOMPARE(c->position(), held);
    QTest::keyClick(w, Qt::Key_Right);
    QCOMPARE(c->position(), held + 1);
}

void TestSessionBrowser::interruptedAttemptsEpisodeIsMarked() {
    SessionBrowser* b = m_window->sessionBrowser();
    QString why;
    QVERIFY2(b->replayEpisode(m_study.interrupted, 0, m_study.interruptedReplaySeq, &why),
             qPrintable(why));
    QVERIFY(b->replayWindow()->header()->text().contains("interrupted attempt"));
    QCOMPARE(b->replayWindow()->controller()->frameCount(), 13);
    // An episode without transitions: refused, saying so.
    QVERIFY(!b->replayEpisode(m_study.completed[0], 0, 0, &why));
    QVERIFY2(why.contains("no stored transitions"), qPrintable(why));
    QVERIFY(!b->replayEpisode(m_study.completed[0], 0, 99999, &why));
    QVERIFY2(why.contains("no episode 99999"), qPrintable(why));
}

void TestSessionBrowser::refusedStudies() {
    SessionBrowser browser;
    QString why;
    const QString newer = m_dir.filePath("newer.db");
    {
        app::StudyDatabase db(newer);
        QSqlQuery q(db.connection());
        QVERIFY(q.exec("UPDATE meta SET value = '999' WHERE key = 'schema_version'"));
    }
    QVERIFY(!browser.setStudyPath(newer, &why));
    QVERIFY2(why.contains("newer") && why.contains(newer), qPrintable(why));
    QVERIFY(browser.summary()->text().contains("cannot be browsed"));
    QCOMPARE(browser.sessionCount(), 0);
    const QString garbage = m_dir.filePath("garbage.db");
    {
        QFile f(garbage);
        QVERIFY(f.open(QIODevice::WriteOnly));
        f.write(QByteArray(8192, 'x'));
    }
    QVERIFY(!browser.setStudyPath(garbage, &why));
    QVERIFY2(why.contains("not an SQLite database"), qPrintable(why));
}

void TestSessionBrowser::replayDuringARealTimeSessionLeavesLoopTimingAsItWas() {
    // A keyboard session runs in real time (200 ms steps, the loop's own timer). The loop
    // reports its timing about twice a second; compare the reports while the replay plays
    // at 8× (a frame and two charts redrawn per step, reads from its own connection) with
    // the reports just before it.
    const QString protocol = ui::test::writeProtocol(m_dir.path(), "rt", 1, 60, 0, 0, 0);
    SessionHost* host = m_window->sessionHost();
    QVector<app::LoopTimingReport> before, during;
    bool replaying = false;
    connect(host, &SessionHost::loopTiming, this,
            [&](const app::LoopTimingReport& r) { (replaying ? during : before) << r; });
    ui::test::startFromPanel(m_window->sessionPanel(), "S04", protocol, "keyboard", "paper", 3);
    QTRY_VERIFY_WITH_TIMEOUT(before.size() >= 4, 15000);
    QString why;
    QVERIFY2(m_window->sessionBrowser()->replayEpisode(m_study.replaySession, m_study.replayAttempt,
                                                       m_study.replaySeq, &why),
             qPrintable(why));
    ReplayWindow* w = m_window->sessionBrowser()->replayWindow();
    w->speedBox()->setCurrentIndex(5);
    w->slider()->setValue(0);
    replaying = true;
    w->controller()->play();
    QTRY_VERIFY_WITH_TIMEOUT(during.size() >= 4, 15000);
    w->controller()->pause();
    replaying = false;
    host->abort(); // enough measured; the session stays resumable
    QTRY_VERIFY_WITH_TIMEOUT(host->state() == SessionHost::State::Idle, 30000);
    auto overrunsIn = [](const QVector<app::LoopTimingReport>& reports) {
        return reports.last().overruns - reports.first().overruns;
    };
    auto maxError = [](const QVector<app::LoopTimingReport>& reports) {
        double m = 0;
        for (const auto& r : reports)
            m = std::max(m, r.windowMaxErrorUs);
        return m;
    };
    const double period = before.last().periodS * 1e6;
    qInfo("loop timing: before the replay %lld overruns, max error %.0f us; during %lld overruns, "
          "max error %.0f us (period %.0f us)",
          static_cast<long long>(overrunsIn(before)), maxError(before),
          static_cast<long long>(overrunsIn(during)), maxError(during), period);
    QVERIFY(before.last().loopKeepsTime);
    // As before: no overrun that was not there already, and the error well inside a period,
    // or (on a machine busy with other work, where the loop's wake-ups are late before the
    // replay too) no worse than half as much again as it was before.
    QVERIFY(overrunsIn(during) <= overrunsIn(before));
    QVERIFY(maxError(during) < std::max(0.25 * period, 1.5 * maxError(before)));
}

QTEST_MAIN(TestSessionBrowser)
#include "test_session_browser.moc"
