// cotilt-sweep run / exec: jobs as cotilt-run processes, their state on disk.

#include "sweep.h"

#include "cotilt/app/duration.h"
#include "cotilt/app/study_database.h"

#include <QCoreApplication>
#include <QDateTime>
#include <QDir>
#include <QElapsedTimer>
#include <QEventLoop>
#include <QFile>
#include <QFileInfo>
#include <QJsonDocument>
#include <QLockFile>
#include <QProcess>
#include <QSaveFile>
#include <QStandardPaths>
#include <QSysInfo>
#include <QTimer>

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <memory>
#include <set>

#include <signal.h>

namespace cotilt::sweep {

using app::formatDuration;

namespace {

std::atomic<int> g_signal{0};
void onSignal(int sig) {
    g_signal.store(sig);
}

std::optional<JobResult> readResult(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly))
        return std::nullopt;
    const QJsonObject o = QJsonDocument::fromJson(f.readAll()).object();
    if (o.isEmpty())
        return std::nullopt;
    JobResult r;
    r.exitCode = o.value("exitCode").toInt(-1);
    r.completed = o.value("completed").toBool();
    r.message = o.value("message").toString();
    r.started = o.value("started").toString();
    r.ended = o.value("ended").toString();
    r.host = o.value("host").toString();
    r.wallSeconds = o.value("wallSeconds").toDouble();
    r.slurmJob = o.value("slurmJob").toString();
    r.runs = o.value("runs").toInt();
    return r;
}

void writeResult(const QString& path, const JobResult& r) {
    QJsonObject o;
    o.insert("exitCode", r.exitCode);
    o.insert("completed", r.completed);
    o.insert("message", r.message);
    o.insert("started", r.started);
    o.insert("ended", r.ended);
    o.insert("host", r.host);
    o.insert("wallSeconds", r.wallSeconds);
    o.insert("slurmJob", r.slurmJob);
    o.insert("runs", r.runs);
    QSaveFile f(path);
    const QByteArray bytes = QJsonDocument(o).toJson(QJsonDocument::Indented);
    if (!f.open(QIODevice::WriteOnly) || f.write(bytes) != bytes.size() || !f.commit())
        std::fprintf(stderr, "cotilt-sweep: %s: cannot write: %s\n", qPrintable(path),
                     qPrintable(f.errorString()));
}

QString slurmJobName() {
    const QByteArray array = qgetenv("SLURM_ARRAY_JOB_ID");
    const QByteArray task = qgetenv("SLURM_ARRAY_TASK_ID");
    if (!array.isEmpty())
        return QString::fromLatin1(array + "_" + task);
    return QString::fromLatin1(qgetenv("SLURM_JOB_ID"));
}

QString describeExit(int code) {
    switch (code) {
    case 1:
        return QStringLiteral("the session did not complete");
    case 2:
        return QStringLiteral("bad arguments");
    case 3:
        return QStringLiteral("a bad protocol or layout file");
    case 4:
        return QStringLiteral("the database cannot be created, opened or written");
    case 6:
        return QStringLiteral("stopped by a signal (resumable)");
    default:
        return QStringLiteral("exit code %1").arg(code);
    }
}

// The outputs, not only the exit code: one session, completed.
QString checkCompleted(const QString& db) {
    try {
        app::StudyDatabase study(db);
        const auto sessions = study.sessions();
        if (sessions.isEmpty())
            return QStringLiteral("cotilt-run exited 0 but %1 has no session").arg(db);
        for (const auto& s : sessions)
            if (s.status != app::SessionStatus::Completed)
                return QStringLiteral("cotilt-run exited 0 but session %1 in %2 is %3")
                    .arg(s.id)
                    .arg(db, app::sessionStatusName(s.status));
    } catch (const std::exception& e) {
        return QString::fromUtf8(e.what());
    }
    return QString();
}

// A lock left by a SLURM task on another node that SLURM no longer runs.
bool lockIsStale(const QString& sweepDir, const JobPaths& p) {
    qint64 pid = 0;
    QString host, app;
    QLockFile probe(p.lock);
    if (!probe.getLockInfo(&pid, &host, &app))
        return false;
    if (host == QSysInfo::machineHostName())
        return ::kill(static_cast<pid_t>(pid), 0) != 0;
    QFile owner(QDir(p.dir).filePath("slurm-task"));
    if (!owner.open(QIODevice::ReadOnly))
        return false;
    const QString slurmJob = QString::fromUtf8(owner.readAll()).trimmed();
    if (slurmJob.isEmpty() || QStandardPaths::findExecutable("squeue").isEmpty())
        return false;
    const auto queue = slurmQueue(sweepDir);
    for (const auto& [job, state] : queue)
        if (state.startsWith(slurmJob + QLatin1Char(' ')))
            return false;
    return true;
}

struct Running {
    const Job* job = nullptr;
    std::unique_ptr<QLockFile> lock;
    std::unique_ptr<QProcess> process;
    JobResult result;
    QElapsedTimer clock;
};

} // namespace

JobPaths jobPaths(const QString& sweepDir, const QString& jobId) {
    JobPaths p;
    p.dir = QDir(sweepDir).filePath(QStringLiteral("jobs/") + jobId);
    p.db = p.dir + QStringLiteral("/study.sqlite");
    p.log = p.dir + QStringLiteral("/log.txt");
    p.result = p.dir + QStringLiteral("/result.json");
    p.lock = p.dir + QStringLiteral("/lock");
    return p;
}

QString jobStateName(JobState state) {
    switch (state) {
    case JobState::Pending:
        return QStringLiteral("pending");
    case JobState::Running:
        return QStringLiteral("running");
    case JobState::Completed:
        return QStringLiteral("completed");
    case JobState::Failed:
        return QStringLiteral("failed");
    case JobState::Interrupted:
        return QStringLiteral("interrupted");
    }
    return QString();
}

JobStatus jobStatus(const QString& sweepDir, const Job& job) {
    const JobPaths p = jobPaths(sweepDir, job.id);
    JobStatus s;
    s.result = readResult(p.result);
    if (QFileInfo::exists(p.lock)) {
        qint64 pid = 0;
        QString host, app;
        QLockFile probe(p.lock);
        if (probe.getLockInfo(&pid, &host, &app) && !lockIsStale(sweepDir, p)) {
            s.state = JobState::Running;
            s.runningOn = QStringLiteral("%1 pid %2").arg(host).arg(pid);
            return s;
        }
    }
    if (s.result) {
        if (s.result->completed)
            s.state = JobState::Completed;
        else if (s.result->exitCode == 6 || s.result->exitCode < 0)
            s.state = JobState::Interrupted;
        else
            s.state = JobState::Failed;
    } else if (QFileInfo::exists(p.db) || QFileInfo::exists(p.log)) {
        s.state = JobState::Interrupted; // stopped without a result (killed)
    }
    return s;
}

QStringList lastLogLines(const QString& sweepDir, const QString& jobId, int n) {
    QFile f(jobPaths(sweepDir, jobId).log);
    if (!f.open(QIODevice::ReadOnly))
        return {};
    if (f.size() > 16384)
        f.seek(f.size() - 16384);
    QStringList lines = QString::fromUtf8(f.readAll()).split(QLatin1Char('\n'), Qt::SkipEmptyParts);
    // cotilt-run's progress line on a terminal uses \r; keep the last part.
    for (QString& l : lines)
        l = l.section(QLatin1Char('\r'), -1).trimmed();
    lines.removeAll(QString());
    return lines.mid(std::max<qsizetype>(0, lines.size() - n));
}

static QStringList absoluteArgs(const QString& sweepDir, const Job& job) {
    QStringList args = job.args;
    for (int i = 0; i + 1 < args.size(); ++i)
        if ((args[i] == "--protocol" || args[i] == "--layout") && QDir::isRelativePath(args[i + 1]))
            args[i + 1] = QDir(sweepDir).absoluteFilePath(args[i + 1]);
    return args;
}

void checkJobInputs(const QString& sweepDir, const Manifest& m,
                    const std::vector<const Job*>& jobs) {
    std::set<QString> checked;
    for (const Job* j : jobs) {
        const QStringList args = absoluteArgs(sweepDir, *j);
        for (int i = 0; i + 1 < args.size(); ++i) {
            if (args[i] != "--protocol" && args[i] != "--layout")
                continue;
            if (checked.count(args[i + 1]))
                continue;
            if (!QFileInfo(args[i + 1]).isFile())
                throw SweepError(QStringLiteral("job %1 (cell %2): %3 %4: the file is missing; "
                                                "nothing was run (plan the sweep again into a "
                                                "new folder)")
                                     .arg(j->id, m.cellOf(*j).id, args[i], args[i + 1])
                                     .toStdString());
            checked.insert(args[i + 1]);
        }
    }
}

RunSummary runJobs(const QString& sweepDir, const Manifest& m, const std::vector<const Job*>& jobs,
                   const RunOptions& options) {
    checkJobInputs(sweepDir, m, jobs);
    RunSummary summary;
    if (jobs.empty())
        return summary;
    if (!QFileInfo(options.cotiltRun).isExecutable())
        throw SweepError(QStringLiteral("cotilt-run not found at %1 (give --cotilt-run PATH)")
                             .arg(options.cotiltRun)
                             .toStdString());
    g_signal.store(0);
    auto oldInt = std::signal(SIGINT, onSignal);
    auto oldTerm = std::signal(SIGTERM, onSignal);

    const QString host = QSysInfo::machineHostName();
    const QString slurm = slurmJobName();
    const int parallel = std::max(1, options.parallel);
    size_t next = 0;
    std::vector<std::unique_ptr<Running>> running;
    int done = 0;
    double doneSeconds = 0;
    QElapsedTimer total;
    total.start();
    QEventLoop loop;
    bool stopping = false;
    QString lastLine;
    bool lineOpen = false;

    auto progress = [&](bool force) {
        const int finished = summary.completed + summary.failed + summary.interrupted;
        const int remaining = static_cast<int>(jobs.size()) - finished - summary.skipped;
        const double perJob = done > 0 ? doneSeconds / done : NAN;
        const double eta = perJob * std::max(0, remaining) / parallel;
        const QString line =
            QStringLiteral("cotilt-sweep: %1/%2 done, %3 running, %4 failed%5, "
                           "ETA %6")
                .arg(summary.completed)
                .arg(jobs.size())
                .arg(running.size())
                .arg(summary.failed + summary.interrupted)
                .arg(summary.skipped ? QStringLiteral(", %1 skipped").arg(summary.skipped)
                                     : QString())
                .arg(formatDuration(eta));
        if (options.tty) {
            std::fprintf(stderr, "\r%-90s", qPrintable(line));
            lineOpen = true;
        } else if (force || line != lastLine) {
            std::fprintf(stderr, "%s\n", qPrintable(line));
        }
        lastLine = line;
    };
    auto say = [&](const QString& text) {
        std::fprintf(stderr, "%s%s\n", lineOpen ? "\n" : "", qPrintable(text));
        lineOpen = false;
    };

    std::function<void()> fill;
    auto finish = [&](Running* r, int exitCode, QProcess::ExitStatus status) {
        const JobPaths p = jobPaths(sweepDir, r->job->id);
        r->result.ended = QDateTime::currentDateTimeUtc().toString(Qt::ISODateWithMs);
        r->result.wallSeconds = r->clock.nsecsElapsed() * 1e-9;
        if (status != QProcess::NormalExit) {
            r->result.exitCode = -1;
            r->result.message = QStringLiteral("cotilt-run crashed or was killed");
        } else {
            r->result.exitCode = exitCode;
            if (exitCode == 0) {
                const QString problem = checkCompleted(p.db);
                r->result.completed = problem.isEmpty();
                r->result.message = problem;
                if (!problem.isEmpty())
                    r->result.exitCode = 1;
            } else {
                r->result.message = describeExit(exitCode);
            }
        }
        writeResult(p.result, r->result);
        r->lock->unlock();
        if (r->result.completed) {
            ++summary.completed;
            ++done;
            doneSeconds += r->result.wallSeconds;
        } else {
            if (r->result.exitCode == 6 || r->result.exitCode == -1)
                ++summary.interrupted;
            else
                ++summary.failed;
            QString text = QStringLiteral("cotilt-sweep: job %1 (cell %2) %3: %4; last lines of "
                                          "%5:")
                               .arg(r->job->id, m.cellOf(*r->job).id,
                                    r->result.exitCode == 6 ? QStringLiteral("interrupted")
                                                            : QStringLiteral("failed"),
                                    r->result.message, p.log);
            for (const QString& l : lastLogLines(sweepDir, r->job->id, 6))
                text += QStringLiteral("\n    ") + l;
            say(text);
        }
        for (auto it = running.begin(); it != running.end(); ++it) {
            if (it->get() == r) {
                it->release()->process.release()->deleteLater();
                delete r;
                running.erase(it);
                break;
            }
        }
        fill();
        progress(false);
    };

    fill = [&] {
        while (!stopping && running.size() < static_cast<size_t>(parallel) && next < jobs.size()) {
            const Job* job = jobs[next++];
            const JobPaths p = jobPaths(sweepDir, job->id);
            QDir().mkpath(p.dir);
            auto r = std::make_unique<Running>();
            r->job = job;
            r->lock = std::make_unique<QLockFile>(p.lock);
            r->lock->setStaleLockTime(0); // a live holder on another node is never stale
            if (!r->lock->tryLock(0)) {
                if (lockIsStale(sweepDir, p) && r->lock->removeStaleLockFile() &&
                    r->lock->tryLock(0)) {
                    // taken over from a task SLURM no longer runs
                } else {
                    qint64 pid = 0;
                    QString lockHost, app;
                    r->lock->getLockInfo(&pid, &lockHost, &app);
                    say(QStringLiteral("cotilt-sweep: job %1 skipped: it is running (%2 pid %3)")
                            .arg(job->id, lockHost)
                            .arg(pid));
                    ++summary.skipped;
                    continue;
                }
            }
            if (!slurm.isEmpty()) {
                QSaveFile owner(QDir(p.dir).filePath("slurm-task"));
                if (owner.open(QIODevice::WriteOnly)) {
                    owner.write(slurm.toUtf8());
                    owner.commit();
                }
            } else {
                QFile::remove(QDir(p.dir).filePath("slurm-task"));
            }
            const auto previous = readResult(p.result);
            QFile::remove(p.result); // a result is the outcome of the latest run only
            r->result.runs = (previous ? previous->runs : 0) + 1;
            r->result.host = host;
            r->result.slurmJob = slurm;
            r->result.started = QDateTime::currentDateTimeUtc().toString(Qt::ISODateWithMs);
            // A job's first run starts its study; a later one continues it
            // (cotilt-run refuses --resume of a study that does not exist).
            QStringList args = absoluteArgs(sweepDir, *job) << "--db" << p.db;
            if (QFileInfo::exists(p.db))
                args << "--resume";
            {
                QFile log(p.log);
                if (log.open(QIODevice::Append)) {
                    log.write(
                        QStringLiteral("=== cotilt-sweep: job %1, run %2, %3 on %4%5: %6 %7\n")
                            .arg(job->id)
                            .arg(r->result.runs)
                            .arg(r->result.started, host,
                                 slurm.isEmpty() ? QString()
                                                 : QStringLiteral(" (SLURM %1)").arg(slurm),
                                 options.cotiltRun, args.join(' '))
                            .toUtf8());
                }
            }
            r->process = std::make_unique<QProcess>();
            r->process->setProgram(options.cotiltRun);
            r->process->setArguments(args);
            r->process->setProcessChannelMode(QProcess::MergedChannels);
            r->process->setStandardOutputFile(p.log, QIODevice::Append);
            Running* raw = r.get();
            QObject::connect(
                r->process.get(), &QProcess::finished, &loop,
                [&, raw](int code, QProcess::ExitStatus status) { finish(raw, code, status); });
            QObject::connect(r->process.get(), &QProcess::errorOccurred, &loop,
                             [&, raw](QProcess::ProcessError e) {
                                 if (e == QProcess::FailedToStart)
                                     finish(raw, 127, QProcess::NormalExit);
                             });
            r->clock.start();
            running.push_back(std::move(r));
            raw->process->start();
        }
        if (running.empty())
            loop.quit();
    };

    QTimer tick;
    QObject::connect(&tick, &QTimer::timeout, &loop, [&] {
        if (g_signal.load() != 0 && !stopping) {
            stopping = true;
            summary.stoppedBySignal = true;
            say(QStringLiteral("cotilt-sweep: signal %1: stopping %2 running job(s) (resumable)")
                    .arg(g_signal.load())
                    .arg(running.size()));
            for (auto& r : running)
                r->process->terminate();
            if (running.empty())
                loop.quit();
        }
        if (options.tty)
            progress(false);
    });
    tick.start(100);
    progress(true);
    QTimer::singleShot(0, &loop, [&] { fill(); });
    loop.exec();
    tick.stop();
    if (lineOpen)
        std::fprintf(stderr, "\n");
    std::fprintf(stderr,
                 "cotilt-sweep: %d completed, %d failed, %d interrupted, %d skipped in %s\n",
                 summary.completed, summary.failed, summary.interrupted, summary.skipped,
                 qPrintable(formatDuration(total.nsecsElapsed() * 1e-9)));
    std::signal(SIGINT, oldInt);
    std::signal(SIGTERM, oldTerm);
    return summary;
}

} // namespace cotilt::sweep
