// cotilt-run: runs whole protocols headless with simulated partners, writes
// the study database and CSVs, prints progress (with an ETA) on stderr and a
// summary table on stdout. Options and exit codes: docs/running.md and
// `cotilt-run --help`.

#include "cotilt/agent/sac_config.h"
#include "cotilt/app/csv_export.h"
#include "cotilt/app/duration.h"
#include "cotilt/app/experiment_controller.h"
#include "cotilt/app/mocap_hand_partner.h"
#include "cotilt/app/protocol.h"
#include "cotilt/app/sac_spec.h"
#include "cotilt/app/statistics.h"
#include "cotilt/app/study_database.h"
#include "cotilt/base/resources.h"
#include "cotilt/base/version.h"
#include "cotilt/robot/rig_environment.h"
#include "cotilt/robot/rig_setup.h"
#include "cotilt/sim/layout.h"

#include <QCoreApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFileInfo>
#include <QJsonObject>
#include <QStandardPaths>
#include <QTimer>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <optional>
#include <unistd.h>

using namespace cotilt;
using namespace cotilt::app;

namespace {

enum ExitCode {
    kExitCompleted = 0,    // every session of the run completed
    kExitNotCompleted = 1, // a session stopped on an error (resumable with --resume)
    kExitBadArguments = 2,
    kExitBadFiles = 3, // a protocol or layout that cannot be read or is invalid
    kExitDatabase = 4, // the database cannot be created, opened or written
    kExitCsv = 5,      // the CSV folder cannot be written
    kExitSignal = 6,   // stopped by SIGINT/SIGTERM (resumable with --resume)
};

const char* kUsage =
    "usage: cotilt-run [options]\n"
    "Runs a protocol headless with simulated partners and records it.\n\n"
    "  --protocol NAME|FILE  a shipped protocol (exp1, exp2, concurrent, smoke) or a JSON file "
    "[exp1]\n"
    "  --layout NAME|FILE    a shipped layout (paper, open, maze) or a JSON file [paper]\n"
    "  --partner SPEC        novice | intermediate | expert | random, optionally with parameters,\n"
    "                        e.g. intermediate:delay=2,noise=0.03 (keys: delay noise corr kp vmax\n"
    "                        kv teleop skill learn) [intermediate; with --subjects N > 1: a\n"
    "                        spread from novice to expert]\n"
    "  --preset NAME         agent hyper-parameters: paper | sb3 [paper]\n"
    "  --sac F=V,...         SacConfig fields on top of the preset, e.g. lr=0.0003,batchSize=64\n"
    "                        (lr alphaLr alphaMin initialAlpha learnAlpha targetEntropy batchSize\n"
    "                        gamma tau normalizeObservations obsClip obsScale=5:5:4:4:10:10\n"
    "                        randomUntilFirstReward variant=twinq|value activation=tanh|relu\n"
    "                        hidden=64x64); recorded as the session's preset \"paper+F=V,...\"\n"
    "  --subjects N          a simulated study of N subjects [1]\n"
    "  --seed S              seed of everything random; subject k (0-based) uses S + k [1]\n"
    "  --db FILE             the study database [<data dir>/cotilt/study.sqlite]\n"
    "  --csv-dir DIR         export every table as CSV there at the end\n"
    "  --commit-interval-ms N  the recorder commits at least every N ms (10..1000) [1000]\n"
    "  --backend sim|rig     the Box2D tray, or the UR arm and Motive (docs/rig.md) [sim]\n"
    "  --robot HOST          rig: the UR controller (state 30003, URScript 30002) [127.0.0.1]\n"
    "  --mocap HOST          rig: the Motive machine (NatNet command port 1510) [127.0.0.1]\n"
    "  --calibration FILE    rig: the study's rig calibration JSON [defaults]\n"
    "  --partner mocap       rig: the person's hand tray, seen by mocap, drives the y axis\n"
    "  --resume              continue the study in --db: resume its interrupted sessions from\n"
    "                        their last completed block, then run the subjects still missing\n"
    "                        (a rig session needs --backend rig --robot --mocap [--calibration])\n"
    "  --accept-calibration-change  rig resume: continue although the calibration file differs\n"
    "                        from the one the session ran with (recorded as an event)\n"
    "  --version             the version and git revision\n"
    "  --help                this text\n\n"
    "shipped protocols and layouts: $COTILT_RESOURCES, else <bin>/../share/cotilt, else the\n"
    "source tree (docs/install.md)\n\n"
    "exit codes: 0 completed, 1 a session did not complete, 2 bad arguments, 3 bad protocol or\n"
    "layout file, 4 database cannot be created/opened/written (or has a newer schema), 5 CSV\n"
    "folder cannot be written, 6 stopped by a signal (resume with --resume)\n";

std::atomic<int> g_signal{0};
void onSignal(int sig) {
    g_signal.store(sig);
}

struct Options {
    QString protocol = "exp1";
    QString layout = "paper";
    QString partner = "intermediate";
    bool partnerGiven = false;
    QString preset = "paper";
    QString sac; // SacConfig overrides, "field=value,..."
    int subjects = 1;
    quint64 seed = 1;
    QString db;
    QString csvDir;
    bool resume = false;
    QString backend = "sim";
    QString robotHost = "127.0.0.1";
    QString mocapHost = "127.0.0.1";
    QString calibration;
    bool acceptCalibrationChange = false;
    int commitIntervalMs = 1000;
};

int fail(int code, const QString& message) {
    std::fprintf(stderr, "cotilt-run: %s\n", qPrintable(message));
    return code;
}

QString fmt(double v, int decimals = 1) {
    return std::isfinite(v) ? QString::number(v, 'f', decimals) : QStringLiteral("—");
}

// Subject k's partner when the run simulates a study.
QString subjectPartner(const Options& o, int k) {
    if (o.partnerGiven || o.subjects <= 1)
        return o.partner;
    return PersonProfile::studySubjectSpec(k, o.subjects);
}

// The rig's settings from the command line, checked by the same function as
// the GUI's rig form (robot/rig_setup.h); a refusal names the option.
std::optional<robot::RigEnvironmentSettings> rigSettings(const Options& o,
                                                         const sim::Layout& layout, QString* why) {
    robot::RigConnection c;
    c.robotHost = o.robotHost;
    c.mocapServer = o.mocapHost;
    c.calibrationPath = o.calibration;
    c.defaultCalibration = o.calibration.isEmpty();
    c.personFromMocap = o.partner == "mocap";
    robot::RigSetupError error;
    auto s = robot::rigEnvironmentSettings(c, layout, &error);
    if (!s) {
        QString option;
        switch (error.field) {
        case robot::RigField::RobotHost:
            option = QStringLiteral("--robot");
            break;
        case robot::RigField::MocapServer:
            option = QStringLiteral("--mocap");
            break;
        case robot::RigField::Calibration:
            option = QStringLiteral("--calibration");
            break;
        default: // ports and the mocap network: cotilt-run uses their defaults
            option = QStringLiteral("rig");
            break;
        }
        *why = QStringLiteral("%1: %2").arg(option, error.message);
    }
    return s;
}

} // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    QCoreApplication::setApplicationName("cotilt");
    Options o;
    const QStringList args = app.arguments().mid(1);
    for (int i = 0; i < args.size(); ++i) {
        const QString& a = args[i];
        auto value = [&](QString* out) -> bool {
            if (i + 1 >= args.size() || args[i + 1].startsWith("--"))
                return false;
            *out = args[++i];
            return true;
        };
        QString v;
        if (a == "--help" || a == "-h") {
            std::fputs(kUsage, stdout);
            return kExitCompleted;
        } else if (a == "--version") {
            std::printf("%s\n", qPrintable(base::versionLine("cotilt-run")));
            return kExitCompleted;
        } else if (a == "--resume") {
            o.resume = true;
        } else if (a == "--accept-calibration-change") {
            o.acceptCalibrationChange = true;
        } else if (a == "--protocol" || a == "--layout" || a == "--partner" || a == "--preset" ||
                   a == "--sac" || a == "--db" || a == "--csv-dir" || a == "--subjects" ||
                   a == "--seed" || a == "--commit-interval-ms" || a == "--backend" ||
                   a == "--robot" || a == "--mocap" || a == "--calibration") {
            if (!value(&v))
                return fail(kExitBadArguments,
                            QStringLiteral("%1 needs a value (see --help)").arg(a));
            if (a == "--protocol")
                o.protocol = v;
            else if (a == "--layout")
                o.layout = v;
            else if (a == "--partner") {
                o.partner = v;
                o.partnerGiven = true;
            } else if (a == "--preset")
                o.preset = v;
            else if (a == "--sac")
                o.sac = v;
            else if (a == "--db")
                o.db = v;
            else if (a == "--backend")
                o.backend = v;
            else if (a == "--robot")
                o.robotHost = v;
            else if (a == "--mocap")
                o.mocapHost = v;
            else if (a == "--calibration")
                o.calibration = v;
            else if (a == "--csv-dir")
                o.csvDir = v;
            else if (a == "--subjects") {
                bool ok = false;
                o.subjects = v.toInt(&ok);
                if (!ok || o.subjects < 1 || o.subjects > 1000)
                    return fail(
                        kExitBadArguments,
                        QStringLiteral("--subjects '%1': give a whole number from 1 to 1000")
                            .arg(v));
            } else if (a == "--commit-interval-ms") {
                bool ok = false;
                o.commitIntervalMs = v.toInt(&ok);
                if (!ok || o.commitIntervalMs < 10 || o.commitIntervalMs > 1000)
                    return fail(kExitBadArguments,
                                QStringLiteral("--commit-interval-ms '%1': give a whole number "
                                               "of milliseconds from 10 to 1000")
                                    .arg(v));
            } else {
                bool ok = false;
                o.seed = v.toULongLong(&ok);
                if (!ok)
                    return fail(
                        kExitBadArguments,
                        QStringLiteral("--seed '%1': give a non-negative whole number").arg(v));
            }
        } else {
            return fail(kExitBadArguments,
                        QStringLiteral("unknown argument '%1' (see --help)").arg(a));
        }
    }

    // Everything that can be wrong with the arguments and files is checked
    // before the database is touched, so a bad run writes nothing.
    QString why;
    if (o.partner != "random" && o.partner != "mocap" && !PersonProfile::parse(o.partner, &why))
        return fail(kExitBadArguments, QStringLiteral("--partner: %1").arg(why));
    try {
        (void)agent::SacConfig::preset(o.preset.section('+', 0, 0).toStdString());
    } catch (const std::exception& e) {
        return fail(kExitBadArguments,
                    QStringLiteral("--preset: %1 (known: paper, sb3)").arg(e.what()));
    }
    try {
        (void)sacConfigFromPresetSpec(presetSpec(o.preset, o.sac));
    } catch (const std::exception& e) {
        return fail(kExitBadArguments, QStringLiteral("--sac: %1").arg(e.what()));
    }
    // Shipped names need the resources; files given by path do not.
    const auto isFile = [](const QString& v) {
        return v.contains('/') || v.endsWith(".json") || QFileInfo::exists(v);
    };
    const base::ResourceLocation located = base::locateResources();
    if (!located.found() && (!isFile(o.protocol) || !isFile(o.layout)))
        return fail(kExitBadFiles, located.error());
    const QString resources = located.dir;
    Protocol protocol;
    sim::Layout layout;
    try {
        protocol = loadProtocol(o.protocol, resources);
    } catch (const std::exception& e) {
        return fail(kExitBadFiles, QStringLiteral("protocol: %1").arg(e.what()));
    }
    if (o.backend != "sim" && o.backend != "rig")
        return fail(kExitBadArguments,
                    QStringLiteral("--backend '%1': give sim or rig").arg(o.backend));
    if (o.partner == "mocap" && o.backend != "rig")
        return fail(kExitBadArguments, QStringLiteral("--partner mocap needs --backend rig"));
    try {
        layout = sim::resolveLayout(o.layout.toStdString(), resources.toStdString());
    } catch (const std::exception& e) {
        return fail(kExitBadFiles, QStringLiteral("layout: %1").arg(e.what()));
    }
    if (o.db.isEmpty()) {
        const QString dir =
            QStandardPaths::writableLocation(QStandardPaths::GenericDataLocation) + "/cotilt";
        o.db = dir + "/study.sqlite";
    }
    o.db = QFileInfo(o.db).absoluteFilePath();

    std::unique_ptr<StudyDatabase> db;
    try {
        db = std::make_unique<StudyDatabase>(o.db);
    } catch (const std::exception& e) {
        return fail(kExitDatabase, QString::fromUtf8(e.what()));
    }

    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    const bool tty = isatty(fileno(stderr));

    // Which sessions to run: (subject, resume session id or 0 for a new one).
    struct Job {
        qint64 subjectId = 0;
        QString code;
        qint64 resumeSessionId = 0;
        int k = 0;
    };
    std::vector<Job> jobs;
    std::vector<qint64> reportSessions;
    try {
        int k = 0;
        int number = 1;
        while (k < o.subjects) {
            const QString code = QStringLiteral("S%1").arg(number++, 2, 10, QChar('0'));
            auto subject = db->subjectByCode(code);
            if (subject) {
                const auto sessions = db->sessionsForSubject(subject->id);
                if (!o.resume) {
                    if (!sessions.isEmpty())
                        continue; // a fresh run takes the next free codes
                } else {
                    bool done = false;
                    qint64 resumable = 0;
                    for (const SessionRecord& s : sessions) {
                        if (s.status == SessionStatus::Completed) {
                            done = true;
                            reportSessions.push_back(s.id);
                        } else if (s.status != SessionStatus::Aborted) {
                            resumable = s.id;
                        }
                    }
                    if (done) {
                        ++k;
                        continue;
                    }
                    jobs.push_back({subject->id, code, resumable, k});
                    ++k;
                    continue;
                }
            } else {
                SubjectRecord r;
                r.code = code;
                r.notes = QStringLiteral("simulated: %1").arg(subjectPartner(o, k));
                subject = db->addSubject(r);
            }
            jobs.push_back({subject->id, code, 0, k});
            ++k;
        }
    } catch (const std::exception& e) {
        return fail(kExitDatabase, QString::fromUtf8(e.what()));
    }

    int exitCode = kExitCompleted;
    // A resumed session runs its own protocol, whatever --protocol says.
    QString protocolName = protocol.name;
    QElapsedTimer total;
    total.start();
    for (const Job& job : jobs) {
        protocolName = protocol.name;
        ExperimentController controller(o.db);
        controller.setRecorderCommitIntervalMs(o.commitIntervalMs);
        try {
            if (job.resumeSessionId != 0) {
                const auto rec = db->session(job.resumeSessionId);
                if (!rec)
                    return fail(kExitDatabase, QStringLiteral("session %1 vanished from %2")
                                                   .arg(job.resumeSessionId)
                                                   .arg(o.db));
                ControlLoop::EnvironmentFactory factory;
                if (rec->backend == "rig" && o.backend != "rig") {
                    // Say exactly what to pass: the links the session last ran with.
                    const QJsonObject was =
                        ExperimentController::recordedBackendConfig(*db, job.resumeSessionId);
                    const QString robot = was.value("robot").toString().section(':', 0, 0);
                    const QString mocap = was.value("mocap").toString().section(':', 0, 0);
                    const QString calibration = was.value("calibration").toString();
                    return fail(
                        kExitBadArguments,
                        QStringLiteral(
                            "%1: session %2 ran on the rig; resume it on the rig: cotilt-run "
                            "--db %3 --resume --backend rig --robot %4 --mocap %5%6")
                            .arg(job.code)
                            .arg(job.resumeSessionId)
                            .arg(o.db, robot.isEmpty() ? QStringLiteral("HOST") : robot,
                                 mocap.isEmpty() || mocap == "none" ? QStringLiteral("HOST")
                                                                    : mocap,
                                 calibration.isEmpty()
                                     ? QStringLiteral(" [--calibration FILE]")
                                     : QStringLiteral(" --calibration ") + calibration));
                }
                if (rec->backend != "rig" && o.backend == "rig")
                    return fail(kExitBadArguments,
                                QStringLiteral("%1: session %2 ran on the simulated tray "
                                               "(backend '%3'); it cannot continue on the rig: "
                                               "resume it without --backend rig")
                                    .arg(job.code)
                                    .arg(job.resumeSessionId)
                                    .arg(rec->backend));
                if (rec->backend == "rig") {
                    sim::Layout sessionLayout;
                    try {
                        sessionLayout =
                            sim::parseLayout(rec->layoutJson.toStdString(), "session layout");
                    } catch (const std::exception& e) {
                        return fail(kExitNotCompleted, QStringLiteral("session %1's layout: %2")
                                                           .arg(job.resumeSessionId)
                                                           .arg(e.what()));
                    }
                    Options ro = o;
                    ro.partner = rec->partner; // the session's person, not --partner
                    QString why;
                    const auto rig = rigSettings(ro, sessionLayout, &why);
                    if (!rig)
                        return fail(kExitBadArguments, why);
                    factory = robot::rigEnvironmentFactory(*rig);
                    controller.setResumeBackendConfig(robot::rigDescription(*rig, o.calibration),
                                                      o.acceptCalibrationChange);
                }
                controller.prepareResume(job.resumeSessionId, nullptr, factory);
                try {
                    protocolName = parseProtocol(rec->protocolJson.toUtf8(), "session").name;
                } catch (const std::exception&) {
                    // prepareResume parsed it already; keep --protocol's name
                }
                std::fprintf(stderr, "cotilt-run: %s: resuming session %lld (attempt %d)\n",
                             qPrintable(job.code), static_cast<long long>(job.resumeSessionId),
                             controller.attempt());
            } else {
                SessionSetup setup;
                setup.protocol = protocol;
                setup.layout = layout;
                setup.partnerSpec = subjectPartner(o, job.k);
                setup.preset = presetSpec(o.preset, o.sac);
                setup.seed = o.seed + static_cast<quint64>(job.k);
                if (o.backend == "rig") {
                    QString why;
                    const auto rig = rigSettings(o, layout, &why);
                    if (!rig)
                        return fail(kExitBadArguments, why);
                    setup.backend = "rig";
                    setup.environmentFactory = robot::rigEnvironmentFactory(*rig);
                    setup.backendConfig = robot::rigDescription(*rig, o.calibration);
                    if (o.partner == "mocap")
                        setup.person = std::make_shared<MocapHandPartner>();
                }
                controller.prepareSession(job.subjectId, setup);
            }
        } catch (const StorageError& e) {
            return fail(kExitDatabase, QString::fromUtf8(e.what()));
        } catch (const std::exception& e) {
            return fail(kExitNotCompleted, QString::fromUtf8(e.what()));
        }

        QEventLoop loop;
        SessionOutcome outcome;
        QElapsedTimer lastPrint;
        lastPrint.start();
        bool printedLine = false;
        QObject::connect(
            &controller, &ExperimentController::progress, &app, [&](const SessionProgress& p) {
                if (lastPrint.elapsed() < (tty ? 250 : 5000))
                    return;
                lastPrint.restart();
                QString what =
                    p.activity == "updates"
                        ? QStringLiteral("updates %1/%2").arg(p.updates).arg(p.updatesPlanned)
                        : QStringLiteral("%1 step %2/%3, updates %4/%5")
                              .arg(p.activity)
                              .arg(p.step)
                              .arg(p.stepsPlanned)
                              .arg(p.updates)
                              .arg(p.updatesPlanned);
                const QString line = QStringLiteral("[%1 %2] block %3/%4 %5, ETA %6")
                                         .arg(protocolName, job.code)
                                         .arg(p.block)
                                         .arg(p.blocks - 1)
                                         .arg(what, formatDuration(p.etaSeconds));
                if (tty) {
                    std::fprintf(stderr, "\r%-100s", qPrintable(line));
                    printedLine = true;
                } else {
                    std::fprintf(stderr, "%s\n", qPrintable(line));
                }
            });
        QObject::connect(&controller, &ExperimentController::error, &app, [&](const QString& m) {
            std::fprintf(stderr, "%scotilt-run: %s: %s\n", printedLine ? "\n" : "",
                         qPrintable(job.code), qPrintable(m));
            printedLine = false;
        });
        QObject::connect(&controller, &ExperimentController::sessionFinished, &loop,
                         [&](const SessionOutcome& out) {
                             outcome = out;
                             loop.quit();
                         });
        QTimer signalPoll;
        bool stopRequested = false;
        QObject::connect(&signalPoll, &QTimer::timeout, &controller, [&] {
            if (g_signal.load() == 0 || stopRequested)
                return;
            stopRequested = true;
            // On the arm a signal is an emergency stop: stopl now, not after the step.
            if (o.backend == "rig") {
                std::fprintf(stderr, "%scotilt-run: %s: signal %d: emergency stop\n",
                             printedLine ? "\n" : "", qPrintable(job.code), g_signal.load());
                printedLine = false;
                controller.emergencyStop();
            } else {
                controller.abort();
            }
        });
        signalPoll.start(o.backend == "rig" ? 10 : 100); // on the arm a signal is an e-stop
        QTimer::singleShot(0, &controller, &ExperimentController::start);
        loop.exec();
        signalPoll.stop();
        if (printedLine)
            std::fprintf(stderr, "\n");
        if (outcome.completed) {
            std::fprintf(stderr, "cotilt-run: %s: session %lld completed in %s\n",
                         qPrintable(job.code), static_cast<long long>(outcome.sessionId),
                         qPrintable(formatDuration(outcome.wallSeconds)));
            reportSessions.push_back(outcome.sessionId);
        } else {
            std::fprintf(
                stderr,
                "cotilt-run: %s: session %lld did not complete: %s (continue with --resume)\n",
                qPrintable(job.code), static_cast<long long>(outcome.sessionId),
                qPrintable(outcome.message));
            exitCode = g_signal.load() ? kExitSignal : kExitNotCompleted;
            break;
        }
    }

    // Summary: the learning curve of a single subject; the comparison table of a study.
    try {
        db = std::make_unique<StudyDatabase>(o.db); // a fresh read after the recorder's commits
        if (exitCode == kExitCompleted) {
            if (!reportSessions.empty()) // the sessions' own protocol (a resume's)
                if (const auto first = db->session(reportSessions.front()))
                    protocolName = parseProtocol(first->protocolJson.toUtf8(), "session").name;
            std::printf("study %s: %zu session(s), protocol %s, wall time %s\n", qPrintable(o.db),
                        reportSessions.size(), qPrintable(protocolName),
                        qPrintable(formatDuration(total.nsecsElapsed() * 1e-9)));
            for (qint64 id : reportSessions) {
                const auto s = db->session(id);
                const Protocol sp = parseProtocol(s->protocolJson.toUtf8(), "session");
                const auto curve = learningCurve(db->scoresByBlock(id, Phase::Test), sp);
                if (curve.size() < 2 || reportSessions.size() > 1)
                    continue;
                std::printf("\nlearning curve (session %lld, partner %s)\n",
                            static_cast<long long>(id), qPrintable(s->partner));
                std::printf("%6s %8s %8s %8s %8s\n", "block", "steps", "mean", "std", "sem");
                for (const auto& p : curve)
                    std::printf("%6d %8d %8s %8s %8s\n", p.block, p.interactionSteps,
                                qPrintable(fmt(p.test.mean)), qPrintable(fmt(p.test.std)),
                                qPrintable(fmt(p.test.sem)));
                const double first = curve.front().test.mean;
                const double last = curve.back().test.mean;
                if (first > 0)
                    std::printf("last block / block 0 = %s / %s = %s\n", qPrintable(fmt(last)),
                                qPrintable(fmt(first)), qPrintable(fmt(last / first, 2)));
                else
                    std::printf("last block / block 0: no ratio (block 0's test mean is 0; the "
                                "last block's is %s)\n",
                                qPrintable(fmt(last)));
            }
            int comparable = 0;
            int compared = 0;
            int untestable = 0; // fewer than 2 trials in a condition: no test, not counted
            bool header = false;
            for (qint64 id : reportSessions) {
                const SubjectComparison c = compareSession(*db, id);
                if (c.humanHuman.n == 0)
                    continue;
                if (!header) {
                    std::printf("\n%-8s %-12s %18s %18s %8s %7s %9s %6s\n", "subject", "partner",
                                "human-agent", "human-human", "t", "df", "p", "goals1");
                    header = true;
                }
                const auto s = db->session(id);
                const bool same = c.test.valid && !(c.test.p < 0.05);
                if (c.test.valid) {
                    ++compared;
                    comparable += same ? 1 : 0;
                } else {
                    ++untestable;
                }
                std::printf("%-8s %-12s %9s ± %6s %9s ± %6s %8s %7s %9s %6d %s\n",
                            qPrintable(c.subjectCode), qPrintable(s->partner),
                            qPrintable(fmt(c.humanAgent.mean)), qPrintable(fmt(c.humanAgent.sem)),
                            qPrintable(fmt(c.humanHuman.mean)), qPrintable(fmt(c.humanHuman.sem)),
                            qPrintable(fmt(c.test.t, 2)), qPrintable(fmt(c.test.df, 1)),
                            qPrintable(fmt(c.test.p, 4)), c.firstBlockGoals,
                            !c.test.valid ? "too few trials"
                            : same        ? "n.s."
                                          : "differ");
            }
            if (compared > 0)
                std::printf("no significant difference (p >= 0.05): %d of %d subjects\n",
                            comparable, compared);
            if (untestable > 0)
                std::printf("not tested: %d subject(s) with fewer than 2 trials in a condition\n",
                            untestable);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-run: summary: %s\n", e.what());
    }

    if (!o.csvDir.isEmpty()) {
        try {
            const QStringList files = CsvExport(*db).exportAll(o.csvDir);
            std::fprintf(stderr, "cotilt-run: wrote %lld CSV files to %s\n",
                         static_cast<long long>(files.size()),
                         qPrintable(QDir(o.csvDir).absolutePath()));
        } catch (const std::exception& e) {
            std::fprintf(stderr, "cotilt-run: CSV export: %s\n", e.what());
            if (exitCode == kExitCompleted)
                exitCode = kExitCsv;
        }
    }
    std::fprintf(stderr, "cotilt-run: database: %s\n", qPrintable(o.db));
    return exitCode;
}
