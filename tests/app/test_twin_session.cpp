// Rig sessions through the whole engine (ExperimentController, the recorder,
// the study database) against an in-process cotilt-twin, in real time:
//  - the safety supervisor's interventions (a tilt-limit clamp, a short mocap
//    occlusion bridged by the grace period) end up as event rows of the study
//    database with the episode they happened in, edge-triggered (a handful
//    of rows, not one per 8 ms tick);
//  - the experimenter's e-stop from the controller's thread (the GUI's Space
//    key) with the threaded controller reaches the twin as stopl within one
//    control period, is recorded, marks the episode aborted, and loses
//    nothing recorded before it.

#include "test_twin_session_support.h"

#include <QJsonDocument>
#include <QJsonObject>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <thread>

using namespace cotilt;
using namespace cotilt::app;
using namespace cotilt::testing;

class TestTwinSession : public QObject {
    Q_OBJECT

private slots:
    void safetyInterventionsAreEventRowsWithTheirEpisode() {
        auto twin = makeTwin();
        Study study;
        auto person = std::make_shared<ScriptedPartner>();
        // Episode 0 (calls 0..7): full tilt about y for 4 steps (0.8 s at
        // 0.2 rad/s would pass the 0.1 rad limit: the supervisor brakes at
        // 0.095 rad), then back. Episode 1 (calls 8..15): level, and a 0.1 s
        // occlusion of the ball (the grace period is 0.25 s: bridged).
        person->commandAt = [](int call, int) { return call < 4 ? 1.0 : (call < 8 ? -1.0 : 0.0); };
        person->onCall = [&](int call) {
            if (call == 10)
                twin->server().inject({twin::TwinFault::Kind::Occlusion, 0.0, 0.1});
        };
        ExperimentController controller(study.path);
        const qint64 id = controller.prepareSession(
            study.subject, rigSetup(*twin, tinyProtocol(2, 2, 0, 0, 8), person));
        const SessionOutcome out = controller.run();
        QVERIFY2(out.completed, qPrintable(out.message));

        StudyDatabase db(study.path);
        const auto episodes = db.episodes(id);
        QCOMPARE(episodes.size(), 3); // block 0's two tests, block 1's training
        const qint64 first = episodes[0].seq;
        const qint64 second = episodes[1].seq;
        int rigRows = 0;
        bool clamp = false, clampEnd = false, dropout = false, dropoutEnd = false, config = false;
        for (const EventRecord& e : db.events(id)) {
            qInfo("event %-18s seq %2lld  %s", qPrintable(e.type),
                  static_cast<long long>(e.episodeSeq), qPrintable(e.detail));
            if (e.type.startsWith("safety-") || e.type.startsWith("mocap-") ||
                e.type == "link-lost")
                ++rigRows;
            clamp |= e.type == "safety-clamp" && e.detail.startsWith("tilt_limit") &&
                     e.episodeSeq == first;
            clampEnd |= e.type == "safety-clamp-end" && e.detail.startsWith("tilt_limit y");
            dropout |= e.type == "mocap-dropout" && e.episodeSeq == second;
            dropoutEnd |= e.type == "mocap-dropout-end" && e.detail.contains("bridged");
            config |= e.type == "backend-config" && e.detail.contains("calibrationSha256");
        }
        QVERIFY(clamp);
        QVERIFY(clampEnd);
        QVERIFY(dropout);
        QVERIFY(dropoutEnd);
        QVERIFY(config);
        // Edge-triggered and coalesced: two interventions are a few rows, not
        // 125 a second (the session ran for seconds).
        qInfo("%d rig event rows over %.1f s", rigRows, out.wallSeconds);
        QVERIFY2(rigRows <= 12, qPrintable(QString::number(rigRows)));
    }

    void flickeringTrackingIsCoalescedIntoOneDropout() {
        // Tracking that comes and goes every 60 ms for a second (a marker at
        // the edge of a camera's view): the supervisor reports each onset,
        // the study gets one dropout with its count, not one row per flicker.
        auto twin = makeTwin();
        robot::RigEnvironment rig(twin->rigSettings(false), 3);
        int raw = 0;
        rig.setEventListener([&](const robot::SafetyEvent& e) {
            raw += e.type == robot::SafetyEventType::MocapDropout ? 1 : 0;
        });
        rig.reset();
        (void)rig.takeEvents();
        std::thread flicker([&] {
            for (int k = 0; k < 16; ++k) {
                twin->server().inject({twin::TwinFault::Kind::Occlusion, 0.0, 0.03});
                std::this_thread::sleep_for(std::chrono::milliseconds(60));
            }
        });
        std::vector<sim::WorldEvent> rows;
        for (int i = 0; i < 9; ++i) { // 1.8 s: the flicker and 0.8 s after it
            const sim::StepResult r = rig.step(0.0, 0.0);
            QVERIFY2(!r.fault, r.faultReason.c_str());
            for (auto& w : rig.takeEvents())
                rows.push_back(w);
        }
        flicker.join();
        for (auto& w : rig.takeEvents())
            rows.push_back(w);
        int begins = 0, ends = 0;
        for (const auto& w : rows) {
            qInfo("row %-18s %s", w.type.c_str(), w.detail.c_str());
            begins += w.type == "mocap-dropout" ? 1 : 0;
            ends += w.type == "mocap-dropout-end" ? 1 : 0;
        }
        qInfo("%d dropout onsets from the supervisor, %zu rows for the study", raw, rows.size());
        QVERIFY2(raw >= 8, qPrintable(QString::number(raw))); // the flicker was real
        QCOMPARE(begins, 1);
        QCOMPARE(ends, 1);
        const auto end = std::find_if(rows.begin(), rows.end(),
                                      [](const auto& w) { return w.type == "mocap-dropout-end"; });
        QVERIFY2(QString::fromStdString(end->detail).contains(QString("%1 onsets").arg(raw)),
                 end->detail.c_str());
    }

    void emergencyStopFromTheControllersThreadStopsTheArmAtOnce() {
        auto twin = makeTwin();
        Study study;
        auto person = std::make_shared<ScriptedPartner>();
        person->commandAt = [](int call, int) { return call % 2 == 0 ? 0.5 : -0.5; };
        ExperimentController controller(study.path);
        controller.setRecorderCommitIntervalMs(50);
        const qint64 id = controller.prepareSession(
            study.subject, rigSetup(*twin, tinyProtocol(3, 2, 0, 0, 6), person));
        double t0 = -1.0;
        qint64 finishedBefore = 0;
        // The GUI's Space key: in the controller's thread, mid-episode 1.
        connect(&controller, &ExperimentController::traySnapshot, this, [&](const TraySnapshot& s) {
            if (t0 < 0 && s.episodeIndex == 1 && s.episodeStep >= 2) {
                t0 = twin->server().nowS();
                controller.emergencyStop();
            }
        });
        connect(&controller, &ExperimentController::episodeFinished, this,
                [&](const EpisodeRecord& e) {
                    if (e.status == EpisodeStatus::Completed)
                        ++finishedBefore;
                });
        QSignalSpy finished(&controller, &ExperimentController::sessionFinished);
        QSignalSpy timing(&controller, &ExperimentController::loopTiming);
        controller.start();
        QVERIFY(finished.wait(30000));
        const auto outcome = finished.at(0).at(0).value<SessionOutcome>();
        QVERIFY(!outcome.completed);
        QCOMPARE(outcome.status, SessionStatus::Interrupted);
        QVERIFY(t0 >= 0);

        // The loop measured its own timing while the rig kept the time.
        QVERIFY(timing.size() >= 1);
        const auto last = timing.last().at(0).value<LoopTimingReport>();
        qInfo("loop timing on the rig: %lld intervals, last %.1f ms (period %.0f ms), error %.2f "
              "ms, window max %.2f ms, %lld overruns",
              static_cast<long long>(last.periods), last.lastIntervalUs * 1e-3, last.periodS * 1e3,
              last.lastErrorUs * 1e-3, last.windowMaxErrorUs * 1e-3,
              static_cast<long long>(last.overruns));
        QVERIFY(!last.loopKeepsTime);
        QCOMPARE(last.periodS, paperLayout().periodS);
        QVERIFY(last.periods >= 1);
        // Generous: a step of the rig lasts one period on its own schedule.
        QVERIFY2(std::abs(last.lastIntervalUs * 1e-6 - last.periodS) < 0.1,
                 qPrintable(QString::number(last.lastIntervalUs)));

        double stop = -1.0;
        for (const auto& l : twin->server().scriptLinesSince(t0)) {
            if (l.stopl) {
                stop = l.timeS;
                break;
            }
        }
        QVERIFY(stop >= 0);
        qInfo("e-stop from the controller's thread: the twin received stopl %.1f ms later",
              (stop - t0) * 1e3);
        QVERIFY2(stop - t0 <= 0.2, qPrintable(QString::number(stop - t0)));

        StudyDatabase db(study.path);
        const auto episodes = db.episodes(id);
        QCOMPARE(episodes.size(), 2);
        QCOMPARE(episodes[0].status, EpisodeStatus::Completed);
        QCOMPARE(episodes[1].status, EpisodeStatus::Aborted);
        QCOMPARE(finishedBefore, 1);
        // Every row before the stop is there.
        QCOMPARE(db.transitions(id, 0, episodes[0].seq).size(), episodes[0].steps);
        const auto partial = db.transitions(id, 0, episodes[1].seq);
        QVERIFY(partial.size() >= 2);
        for (int t = 0; t < partial.size(); ++t)
            QCOMPARE(partial[t].t, t);
        bool estop = false, halt = false;
        for (const EventRecord& e : db.events(id)) {
            estop |= e.type == "e-stop" && e.episodeSeq == episodes[1].seq;
            halt |= e.type == "safety-halt" && e.detail.startsWith("emergency_stop") &&
                    e.detail.contains("experimenter");
        }
        QVERIFY(estop);
        QVERIFY(halt);
        QCOMPARE(db.session(id)->status, SessionStatus::Interrupted);
    }
};

QTEST_GUILESS_MAIN(TestTwinSession)
#include "test_twin_session.moc"
