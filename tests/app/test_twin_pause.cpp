// Pausing a rig session, against an in-process cotilt-twin in real time:
//  - through the whole engine: a session paused for 1.5 s (three times the
//    0.5 s agent timeout) mid-episode and resumed completes; the twin's arm
//    was at rest while held, with zero-speed speedl and no stopl; no fault;
//    the paused episode is aborted with the pause event and replaced by one
//    with the same index, so the episodes that count (and the training
//    steps) are exactly the protocol's;
//  - RigEnvironment::hold directly: a mocap dropout past its grace period
//    while held is recorded but is no fault, and the rig carries on after
//    the release; a protective stop while held is a fault, reported at once.

#include "test_twin_session_support.h"

#include <QtTest>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

using namespace cotilt;
using namespace cotilt::app;
using namespace cotilt::testing;

namespace {

void sleepS(double s) {
    std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

struct ArmWindow {
    int frames = 0;
    double maxSpeed = 0.0;
    double tiltSpread = 0.0; // largest change of either tilt over the window
};

// The twin's truth between two of its times.
ArmWindow armBetween(twin::TwinServer& server, double fromS, double toS) {
    ArmWindow w;
    double x0 = 0, y0 = 0;
    for (const twin::TwinTruth& f : server.truthSince(fromS)) {
        if (f.timeS > toS)
            break;
        if (w.frames++ == 0) {
            x0 = f.tiltX;
            y0 = f.tiltY;
        }
        w.maxSpeed = std::max(w.maxSpeed, f.armSpeed);
        w.tiltSpread = std::max({w.tiltSpread, std::abs(f.tiltX - x0), std::abs(f.tiltY - y0)});
    }
    return w;
}

} // namespace

class TestTwinPause : public QObject {
    Q_OBJECT

private slots:
    void rigSessionPausedLongerThanTheAgentTimeoutCompletes() {
        auto twin = makeTwin();
        Study study;
        auto person = std::make_shared<ScriptedPartner>();
        person->commandAt = [](int call, int) { return call % 2 == 0 ? 0.6 : -0.6; };
        // Block 0: one test; block 1: 12 training steps in episodes of 6, one test.
        const Protocol protocol = tinyProtocol(1, 12, 0, 1, 6);
        ExperimentController controller(study.path);
        const qint64 id =
            controller.prepareSession(study.subject, rigSetup(*twin, protocol, person));

        double tAsked = -1, tHeld = -1;
        std::atomic<double> tResumed{-1.0};
        bool asked = false;
        std::thread gui;
        // The experimenter's Pause, three steps into a training episode.
        connect(&controller, &ExperimentController::traySnapshot, this, [&](const TraySnapshot& s) {
            if (!asked && s.phase == Phase::Train && s.episodeStep == 3 && !s.goalReached) {
                asked = true;
                tAsked = twin->server().nowS();
                controller.pause();
            }
        });
        // Resume 1.5 s after the loop held the rig (its "pause" event).
        connect(&controller, &ExperimentController::eventOccurred, this, [&](const EventRecord& e) {
            if (e.type != "pause" || tHeld >= 0)
                return;
            tHeld = twin->server().nowS();
            gui = std::thread([&] {
                sleepS(1.5);
                tResumed = twin->server().nowS();
                controller.resume();
            });
        });
        const SessionOutcome out = controller.run();
        if (gui.joinable())
            gui.join();
        QVERIFY2(out.completed, qPrintable(out.message));
        QVERIFY(tHeld >= 0 && tResumed >= 0);
        qInfo("paused %.3f s after the request, held %.3f s, session %.1f s", tHeld - tAsked,
              tResumed - tHeld, out.wallSeconds);
        QVERIFY(tResumed - tHeld >= 1.5);

        // The arm moved before the pause and was at rest while held (after
        // the ramp to zero, 75 ms at 4 rad/s², with a generous margin).
        const ArmWindow before = armBetween(twin->server(), tAsked - 0.5, tAsked);
        const ArmWindow held = armBetween(twin->server(), tHeld + 0.3, tResumed - 0.02);
        qInfo("twin arm: max speed %.4f before the pause, %.6f while held (%d frames, tilts "
              "changed by %.6f rad)",
              before.maxSpeed, held.maxSpeed, held.frames, held.tiltSpread);
        QVERIFY2(before.maxSpeed > 0.005, qPrintable(QString::number(before.maxSpeed)));
        QVERIFY2(held.frames >= 100, qPrintable(QString::number(held.frames)));
        QVERIFY2(held.maxSpeed < 1e-4, qPrintable(QString::number(held.maxSpeed)));
        QVERIFY2(held.tiltSpread < 1e-4, qPrintable(QString::number(held.tiltSpread)));
        // Held by zero-speed speedl, not stopped (no stopl: nothing faulted).
        int zeroSpeedl = 0;
        for (const auto& l : twin->server().scriptLinesSince(tHeld + 0.3)) {
            if (l.timeS > tResumed - 0.02)
                break;
            QVERIFY(!l.stopl);
            QVERIFY(l.stop);
            ++zeroSpeedl;
        }
        QVERIFY2(zeroSpeedl >= 100, qPrintable(QString::number(zeroSpeedl)));

        StudyDatabase db(study.path);
        const auto episodes = db.episodes(id);
        const EpisodeRecord* aborted = nullptr;
        std::map<std::pair<int, int>, int> completed; // (block, phase) → completed episodes
        int trainSteps = 0;
        QVector<int> trainIndices;
        for (const EpisodeRecord& e : episodes) {
            qInfo("episode seq %lld block %d %-5s index %d: %-9s %d steps", (long long)e.seq,
                  e.block, qPrintable(phaseName(e.phase)), e.index,
                  qPrintable(episodeStatusName(e.status)), e.steps);
            if (e.status == EpisodeStatus::Aborted) {
                QVERIFY(!aborted); // one only
                aborted = &e;
            } else {
                QCOMPARE(e.status, EpisodeStatus::Completed);
                ++completed[{e.block, static_cast<int>(e.phase)}];
            }
            if (e.phase == Phase::Train) {
                trainSteps += e.steps;
                if (e.status == EpisodeStatus::Completed)
                    trainIndices << e.index;
            }
        }
        QVERIFY(aborted);
        QCOMPARE(aborted->phase, Phase::Train);
        QCOMPARE(aborted->steps, 3);
        // The counted episodes are the protocol's: one test in each block,
        // training episodes numbered 0, 1, ... with the aborted one's index
        // taken by its replacement, and the training steps are the budget
        // (the aborted episode's three included: the learner has them).
        const auto tests = [&](int block) {
            return completed[std::make_pair(block, static_cast<int>(Phase::Test))];
        };
        QCOMPARE(tests(0), 1);
        QCOMPARE(tests(1), 1);
        QCOMPARE(trainSteps, 12);
        QVERIFY(trainIndices.contains(aborted->index));
        for (int i = 0; i < trainIndices.size(); ++i)
            QCOMPARE(trainIndices[i], i);
        QCOMPARE(db.transitions(id, 0, aborted->seq).size(), 3);

        bool pause = false, resume = false;
        for (const EventRecord& e : db.events(id)) {
            if (e.type == "pause" || e.type == "resume" || e.type == "fault" ||
                e.type.startsWith("safety-"))
                qInfo("event %-12s seq %2lld  %s", qPrintable(e.type), (long long)e.episodeSeq,
                      qPrintable(e.detail));
            pause |= e.type == "pause" && e.episodeSeq == aborted->seq;
            resume |= e.type == "resume";
            QVERIFY2(e.type != "fault", qPrintable(e.detail));
            QVERIFY2(!e.detail.startsWith("agent_stale") && !e.detail.startsWith("person_stale"),
                     qPrintable(e.detail));
        }
        QVERIFY(pause);
        QVERIFY(resume);
        QCOMPARE(db.session(id)->status, SessionStatus::Completed);
    }

    void dropoutWhileHeldIsRecordedButNoFault() {
        auto twin = makeTwin();
        robot::RigEnvironment rig(twin->rigSettings(false), 5);
        rig.reset();
        for (int i = 0; i < 3; ++i)
            QVERIFY(!rig.step(0.5, -0.5).fault);
        (void)rig.takeEvents();
        std::string why;
        QVERIFY(rig.hold(true, &why));
        QVERIFY(rig.held());
        sleepS(0.2);
        // The ball occluded for 0.4 s (the grace period is 0.25 s), while held.
        twin->server().inject({twin::TwinFault::Kind::Occlusion, 0.0, 0.4});
        std::vector<sim::WorldEvent> rows;
        for (int i = 0; i < 10; ++i) { // 1.0 s, as the loop polls
            sleepS(0.1);
            QVERIFY2(rig.hold(true, &why), why.c_str());
            for (auto& w : rig.takeEvents())
                rows.push_back(w);
        }
        const robot::RigSnapshot snap = rig.snapshot();
        QVERIFY(snap.safety.halted);
        QVERIFY(!snap.safety.hardStop);
        QVERIFY2(rig.hold(false, &why), why.c_str());
        for (auto& w : rig.takeEvents())
            rows.push_back(w);
        bool dropout = false, dropoutStop = false;
        for (const auto& w : rows) {
            qInfo("row %-18s %s", w.type.c_str(), w.detail.c_str());
            dropout |= w.type == "mocap-dropout";
            dropoutStop |= w.type == "safety-halt" && w.detail.rfind("mocap_dropout_stop", 0) == 0;
            QVERIFY2(w.detail.rfind("agent_stale", 0) != 0 &&
                         w.detail.rfind("person_stale", 0) != 0,
                     w.detail.c_str());
        }
        QVERIFY(dropout);
        QVERIFY(dropoutStop);
        QVERIFY(!rig.faulted());
        // After the release: a reset and steps, as before the pause.
        rig.reset();
        for (int i = 0; i < 3; ++i) {
            const sim::StepResult r = rig.step(0.3, -0.3);
            QVERIFY2(!r.fault, r.faultReason.c_str());
        }
    }

    void protectiveStopWhileHeldIsAFault() {
        auto twin = makeTwin();
        robot::RigEnvironment rig(twin->rigSettings(false), 6);
        rig.reset();
        QVERIFY(!rig.step(0.2, 0.2).fault);
        std::string why;
        QVERIFY(rig.hold(true, &why));
        sleepS(0.7); // longer than the agent timeout: still no fault
        QVERIFY2(rig.hold(true, &why), why.c_str());
        const double t0 = twin->server().nowS();
        twin->server().inject({twin::TwinFault::Kind::ProtectiveStop});
        double seen = -1;
        while (twin->server().nowS() - t0 < 2.0) {
            sleepS(0.02);
            if (!rig.hold(true, &why)) {
                seen = twin->server().nowS();
                break;
            }
        }
        qInfo("protective stop while held: reported %.3f s after it was injected (%s)", seen - t0,
              why.c_str());
        QVERIFY(seen >= 0);
        QVERIFY2(why.find("robot_safety_stop") != std::string::npos ||
                     why.find("PROTECTIVE_STOP") != std::string::npos,
                 why.c_str());
        QVERIFY(!rig.hold(false, &why));
        const sim::StepResult r = rig.step(0.0, 0.0);
        QVERIFY(r.fault);
    }
};

QTEST_GUILESS_MAIN(TestTwinPause)
#include "test_twin_pause.moc"
