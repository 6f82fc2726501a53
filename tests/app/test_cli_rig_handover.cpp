// cotilt-run's hand-over on the rig, through the two programs as an
// experimenter runs them: a cotilt-twin process (a loopback address of its
// own, the rig's fixed ports) whose simulated expert moves the expert's hand
// tray, and cotilt-run --backend rig --hh-partner mocap-expert with its
// standard input a pipe. Enter after the prompt continues the session into the
// human-human trials; a closed input stops it, interrupted and resumable,
// before any human-human step (docs/running.md, "The human-human partner").

#include "cotilt/app/study_database.h"
#include "cotilt/robot/rig_calibration.h"
#include "support/run_program.h"
#include "support/session_support.h"

#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>

#include <unistd.h>

using namespace cotilt;
using namespace cotilt::app;

namespace {

// Block 0: one test; block 1: 5 random training steps; then two human-human
// trials; episodes of 10 steps (2 s).
const char* const kProtocol = R"({"name": "rig-handover", "schedule": "offline",
    "episodeStepCap": 10,
    "blocks": [{"interactionSteps": 0, "offlineUpdates": 0, "testTrials": 1,
                "probeTrials": 0, "randomAgent": true},
               {"interactionSteps": 5, "offlineUpdates": 0, "testTrials": 0,
                "probeTrials": 0, "randomAgent": true}],
    "humanHumanTrials": 2, "probePartner": "intermediate"})";

// A loopback address of this process's own (Linux answers on all of
// 127.0.0.0/8), so that the rig's fixed ports do not meet another test's.
QString ownLoopback() {
    const int pid = int(::getpid());
    return QStringLiteral("127.%1.%2.1").arg(10 + (pid / 250) % 200).arg(1 + pid % 250);
}

class TwinProcess {
public:
    TwinProcess(const QString& host, const QString& calibration) {
        m_process.setProcessChannelMode(QProcess::SeparateChannels);
        m_process.start(COTILT_TWIN_BINARY,
                        {"--host", host, "--calibration", calibration, "--partner", "intermediate",
                         "--expert-partner", "expert", "--noise", "0"});
    }
    ~TwinProcess() {
        m_process.kill();
        m_process.waitForFinished(5000);
    }
    // Its startup line: the ports are open.
    bool ready() {
        return QTest::qWaitFor(
                   [&] {
                       m_err += m_process.readAllStandardError();
                       return m_err.contains("command port") ||
                              m_process.state() == QProcess::NotRunning;
                   },
                   10000) &&
               m_err.contains("command port");
    }
    QByteArray err() const { return m_err; }

private:
    QProcess m_process;
    QByteArray m_err;
};

struct Outcome {
    int exitCode = -1;
    QString err;
    qint64 session = 0;
};

// cotilt-run against the twin; `answer`: write Enter after the prompt, or
// else close the input at once.
Outcome runSession(const QString& dir, bool answer) {
    QString error;
    robot::RigCalibration calibration;
    calibration.mocap.expertHandTrayRigidBodyId = 3;
    const QString calibrationFile = dir + "/calibration.json";
    if (!calibration.save(calibrationFile, &error))
        qFatal("%s", qPrintable(error));
    const QString protocol = dir + "/protocol.json";
    if (!testing::writeTextFile(protocol, kProtocol))
        qFatal("cannot write %s", qPrintable(protocol));

    const QString host = ownLoopback();
    TwinProcess twin(host, calibrationFile);
    Outcome o;
    if (!twin.ready()) {
        o.err = "the twin did not start: " + QString::fromUtf8(twin.err());
        return o;
    }
    QProcess run;
    run.start(COTILT_RUN_BINARY,
              {"--backend", "rig", "--robot", host, "--mocap", host, "--calibration",
               calibrationFile, "--partner", "mocap", "--hh-partner", "mocap-expert", "--protocol",
               protocol, "--db", dir + "/study.sqlite"});
    if (!run.waitForStarted(10000)) {
        o.err = "cotilt-run did not start";
        return o;
    }
    if (!answer)
        run.closeWriteChannel(); // a script's input at its end
    QByteArray err;
    const bool prompted = QTest::qWaitFor(
        [&] {
            err += run.readAllStandardError();
            return err.contains("press Enter here") || run.state() == QProcess::NotRunning;
        },
        60000);
    if (answer && prompted && err.contains("press Enter here")) {
        run.write("\n");
        run.waitForBytesWritten(5000);
    }
    // waitForFinished() is false for a process that has already finished.
    if (run.state() != QProcess::NotRunning && !run.waitForFinished(60000)) {
        run.kill();
        run.waitForFinished(5000);
        o.err = "cotilt-run did not finish: " + QString::fromUtf8(err);
        return o;
    }
    err += run.readAllStandardError();
    o.exitCode = run.exitStatus() == QProcess::NormalExit ? run.exitCode() : -2;
    o.err = QString::fromUtf8(err);
    const auto sessions = StudyDatabase(dir + "/study.sqlite").sessions();
    if (!sessions.isEmpty())
        o.session = sessions.last().id;
    return o;
}

} // namespace

class TestCliRigHandover : public QObject {
    Q_OBJECT

private slots:
    void enterContinuesIntoTheHumanHumanTrials() {
        QTemporaryDir dir;
        const Outcome o = runSession(dir.path(), true);
        qInfo("%s", qPrintable(o.err.trimmed()));
        QCOMPARE(o.exitCode, 0);
        QVERIFY2(o.err.contains("Hand over the x axis"), qPrintable(o.err));
        // The progress line names the trials, not a block past the protocol's last.
        QVERIFY2(!o.err.contains("block 2/1"), qPrintable(o.err));
        const QString db = dir.filePath("study.sqlite");
        const QStringList types = testing::eventTypes(db, o.session);
        QCOMPARE(types.count("handover"), 1);
        QCOMPARE(types.count("continue"), 1);
        StudyDatabase d(db);
        QCOMPARE(d.session(o.session)->status, SessionStatus::Completed);
        QCOMPARE(d.session(o.session)->hhPartner, QStringLiteral("mocap-expert"));
        int hh = 0;
        for (const EpisodeRecord& e : d.episodes(o.session)) {
            if (e.phase != Phase::HumanHuman)
                continue;
            ++hh;
            QCOMPARE(e.xPartner, QStringLiteral("mocap-expert"));
            QVERIFY(e.steps >= 1 && e.steps <= 10); // they ran, capped at 10 steps
        }
        QCOMPARE(hh, 2);
    }

    void aClosedInputStopsBeforeTheTrialsResumably() {
        QTemporaryDir dir;
        const Outcome o = runSession(dir.path(), false);
        qInfo("%s", qPrintable(o.err.trimmed()));
        QCOMPARE(o.exitCode, 1); // a session did not complete
        QVERIFY2(o.err.contains("standard input is closed") && o.err.contains("--resume"),
                 qPrintable(o.err));
        const QString db = dir.filePath("study.sqlite");
        const QStringList types = testing::eventTypes(db, o.session);
        QCOMPARE(types.count("handover"), 1);
        QCOMPARE(types.count("continue"), 0);
        StudyDatabase d(db);
        QCOMPARE(d.session(o.session)->status, SessionStatus::Interrupted);
        for (const EpisodeRecord& e : d.episodes(o.session))
            QVERIFY(e.phase != Phase::HumanHuman);
    }
};

QTEST_GUILESS_MAIN(TestCliRigHandover)
#include "test_cli_rig_handover.moc"
