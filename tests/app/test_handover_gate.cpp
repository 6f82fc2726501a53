// The Continue gate without the GUI (handover_gate.h, as cotilt-run uses it):
// a session whose human–human trials need a hand-over waits for a line on a
// descriptor (here a pipe standing in for standard input); a line continues
// it, half a line does not, and a closed input stops it, interrupted, naming
// standard input.

#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/handover_gate.h"
#include "cotilt/app/keyboard_partner.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/study_database.h"
#include "support/session_support.h"

#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <cstdio>
#include <cstring>
#include <functional>
#include <unistd.h>

using namespace cotilt;
using namespace cotilt::app;

namespace {

// Block 0: 1 test; block 1: 20 random steps, 5 updates, 1 test; then 2
// human–human trials; episodes of 5 steps.
SessionSetup keyboardExpertSetup() {
    SessionSetup s;
    s.protocol = parseProtocol(R"({"name": "gate-test", "schedule": "offline", "episodeStepCap": 5,
        "blocks": [{"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 1,
                    "probeTrials": 0, "randomAgent": true},
                   {"interactionSteps": 20, "offlineUpdates": 5, "testTrials": 1,
                    "probeTrials": 0, "randomAgent": true}],
        "humanHumanTrials": 2, "probePartner": "intermediate"})",
                               "gate-test");
    s.layout = testing::paperLayout();
    s.seed = 5;
    s.hhPartner = HhPartner::KeyboardAd;
    s.hhPerson = std::make_shared<KeyboardPartner>(TrayAxis::X, "keyboard-ad");
    return s;
}

struct Pipe {
    int fd[2] = {-1, -1};
    Pipe() { QVERIFY(::pipe(fd) == 0); }
    ~Pipe() {
        for (int f : fd)
            if (f >= 0)
                ::close(f);
    }
    void write(const char* s) { QVERIFY(::write(fd[1], s, std::strlen(s)) > 0); }
    void closeWriteEnd() {
        ::close(fd[1]);
        fd[1] = -1;
    }
};

QString readAll(std::FILE* f) {
    std::rewind(f);
    QByteArray all;
    char buf[512];
    while (const std::size_t n = std::fread(buf, 1, sizeof buf, f))
        all.append(buf, static_cast<qsizetype>(n));
    return QString::fromUtf8(all);
}

struct GateRun {
    qint64 id = 0;
    bool completed = false;
    QString message, reason, printed;
    int handovers = 0;
};

// Runs the keyboard-expert session threaded with the gate reading `in`, calls
// `atGate` once the gate waits, then waits for the session's end.
void runWithGate(const QString& db, Pipe& in,
                 const std::function<void(ExperimentController&)>& atGate, GateRun& r) {
    const qint64 subject = testing::addSubject(db);
    std::FILE* out = std::tmpfile();
    QVERIFY(out);
    {
        ExperimentController c(db);
        r.id = c.prepareSession(subject, keyboardExpertSetup());
        HandoverGate gate(c, QStringLiteral("cotilt-run: S01"), in.fd[0], out);
        QSignalSpy waiting(&gate, &HandoverGate::waiting);
        QSignalSpy finished(&c, &ExperimentController::sessionFinished);
        c.start();
        QVERIFY(waiting.wait(30000));
        QVERIFY(c.isWaitingForHandover());
        atGate(c);
        QVERIFY(finished.wait(30000));
        const auto outcome = finished.at(0).at(0).value<SessionOutcome>();
        r.completed = outcome.completed;
        r.message = outcome.message;
        r.reason = gate.reason();
        r.handovers = gate.handovers();
    }
    r.printed = readAll(out);
    std::fclose(out);
}

} // namespace

class TestHandoverGate : public QObject {
    Q_OBJECT
private slots:
    void aLineContinuesHalfALineDoesNot() {
        QTemporaryDir dir;
        const QString db = dir.filePath("study.sqlite");
        Pipe in;
        GateRun r;
        runWithGate(
            db, in,
            [&](ExperimentController& c) {
                in.write("ok"); // no Enter yet: still waiting
                QTest::qWait(300);
                QVERIFY(c.isWaitingForHandover());
                in.write("\n");
            },
            r);
        QVERIFY(!QTest::currentTestFailed());
        QVERIFY2(r.completed, qPrintable(r.message));
        QCOMPARE(r.handovers, 1);
        QVERIFY(r.reason.isEmpty());
        QVERIFY2(r.printed.contains("cotilt-run: S01: Hand over the x axis") &&
                     r.printed.contains("press Enter"),
                 qPrintable(r.printed));
        const QStringList types = testing::eventTypes(db, r.id);
        QCOMPARE(types.count("handover"), 1);
        QCOMPARE(types.count("continue"), 1);
        QCOMPARE(StudyDatabase(db).session(r.id)->status, SessionStatus::Completed);
        int hh = 0;
        for (const EpisodeRecord& e : StudyDatabase(db).episodes(r.id))
            hh += e.phase == Phase::HumanHuman ? 1 : 0;
        QCOMPARE(hh, 2);
    }

    void aClosedInputStopsTheSessionResumably() {
        QTemporaryDir dir;
        const QString db = dir.filePath("study.sqlite");
        Pipe in;
        GateRun r;
        // A script's input at its end.
        runWithGate(
            db, in, [&](ExperimentController&) { in.closeWriteEnd(); }, r);
        QVERIFY(!QTest::currentTestFailed());
        QVERIFY(!r.completed);
        QVERIFY2(r.reason.contains("standard input is closed") && r.reason.contains("--resume"),
                 qPrintable(r.reason));
        QVERIFY2(r.printed.contains(r.reason), qPrintable(r.printed));
        const QStringList types = testing::eventTypes(db, r.id);
        QCOMPARE(types.count("handover"), 1);
        QCOMPARE(types.count("continue"), 0);
        QCOMPARE(StudyDatabase(db).session(r.id)->status, SessionStatus::Interrupted);
        for (const EpisodeRecord& e : StudyDatabase(db).episodes(r.id))
            QVERIFY(e.phase != Phase::HumanHuman); // nothing of the trials ran
    }
};

QTEST_GUILESS_MAIN(TestHandoverGate)
#include "test_handover_gate.moc"
