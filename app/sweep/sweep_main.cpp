// cotilt-sweep: plan, run, submit to SLURM, status and merge parameter sweeps
// of simulated studies. docs/sweeps.md and `cotilt-sweep --help`.

#include "sweep.h"

#include "cotilt/base/resources.h"
#include "cotilt/base/version.h"

#include <QCoreApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QStandardPaths>

#include <cstdio>
#include <set>
#include <stdexcept>
#include <unistd.h>

using namespace cotilt::sweep;

namespace {

enum ExitCode {
    kExitOk = 0,
    kExitNotCompleted = 1, // a job did not complete (or some were left undone)
    kExitBadArguments = 2,
    kExitBadInput = 3, // the spec, the manifest, an input file, the merge output
    kExitSignal = 6,
};

const char* kUsage =
    "usage: cotilt-sweep COMMAND ...\n"
    "Parameter sweeps of simulated studies (docs/sweeps.md).\n\n"
    "  plan SPEC.json -o DIR     check the spec and write DIR: the manifest (one row per job),\n"
    "                            the spec and every protocol and layout it uses\n"
    "  run DIR [-j N]            run the jobs here, N at a time [1]; completed jobs are skipped\n"
    "      [--resume]            also continue jobs that failed or were interrupted (each from\n"
    "                            its last completed block)\n"
    "      [--restart]           run failed or interrupted jobs again from the start (their\n"
    "                            files are deleted)\n"
    "      [--jobs ID,...]       only these jobs\n"
    "  submit DIR --slurm        write a job-array script (one task per job, one CPU each) and\n"
    "                            sbatch it; sends only jobs missing or failed and not queued\n"
    "      [--partition P] [--time T] [--mem M] [--max-parallel K] (the array's %K)\n"
    "      [--array-limit L]     at most L tasks per array (the cluster's MaxArraySize) [1000]\n"
    "      [--setup 'CMD']       a shell line run before each task (module load ...); repeatable\n"
    "      [--dry-run]           write the script only\n"
    "  status DIR [--all]        jobs completed, running, queued (squeue), failed (with their\n"
    "                            log's last lines), pending; --all: one line per job\n"
    "  merge DIR -o FILE         one study database with every completed job's sessions, and\n"
    "                            summary.csv (per grid cell) and jobs.csv beside it; again\n"
    "                            later merges only what is new\n"
    "  exec DIR --jobs-file F --task I   run task I of a submitted array (the sbatch script)\n\n"
    "  --cotilt-run PATH         the cotilt-run to run [beside cotilt-sweep]\n"
    "  --version                 the version and git revision\n\n"
    "exit codes: 0 done, 1 a job did not complete, 2 bad arguments, 3 bad spec, manifest,\n"
    "input file or merge output (nothing was run or merged), 6 stopped by a signal\n";

int fail(int code, const QString& message) {
    std::fprintf(stderr, "cotilt-sweep: %s\n", qPrintable(message));
    return code;
}

// The shipped layouts and protocols (base/resources.h); throws, listing where it looked.
QString resourcesDir() {
    const cotilt::base::ResourceLocation located = cotilt::base::locateResources();
    if (!located.found())
        throw std::runtime_error(located.error().toStdString());
    return located.dir;
}

QString defaultCotiltRun() {
    const QString beside = QDir(QCoreApplication::applicationDirPath()).filePath("cotilt-run");
    if (QFileInfo(beside).isExecutable())
        return beside;
    const QString found = QStandardPaths::findExecutable("cotilt-run");
    return found.isEmpty() ? beside : found;
}

struct Args {
    QString command;
    QStringList positional;
    std::map<QString, QStringList> values; // option -> values (repeatable)
    std::set<QString> flags;
    QString error;
};

Args parse(const QStringList& argv) {
    static const std::set<QString> valued = {
        "-o",      "-j",          "--jobs",         "--partition",
        "--time",  "--mem",       "--max-parallel", "--array-limit",
        "--setup", "--jobs-file", "--task",         "--cotilt-run"};
    static const std::set<QString> flags = {"--resume", "--restart", "--slurm", "--dry-run",
                                            "--all",    "--help",    "-h",      "--version"};
    Args a;
    for (int i = 0; i < argv.size(); ++i) {
        const QString& s = argv[i];
        if (valued.count(s)) {
            if (i + 1 >= argv.size()) {
                a.error = QStringLiteral("%1 needs a value (see --help)").arg(s);
                return a;
            }
            a.values[s] << argv[++i];
        } else if (flags.count(s)) {
            a.flags.insert(s);
        } else if (s.startsWith('-')) {
            a.error = QStringLiteral("unknown option '%1' (see --help)").arg(s);
            return a;
        } else if (a.command.isEmpty()) {
            a.command = s;
        } else {
            a.positional << s;
        }
    }
    return a;
}

QString value(const Args& a, const QString& key, const QString& fallback = {}) {
    const auto it = a.values.find(key);
    return it == a.values.end() ? fallback : it->second.last();
}

bool positiveInt(const QString& text, int* out) {
    bool ok = false;
    *out = text.toInt(&ok);
    return ok && *out >= 1;
}

std::vector<const Job*> selected(const Manifest& m, const Args& a, QString* error) {
    std::vector<const Job*> out;
    if (!a.values.count("--jobs")) {
        for (const Job& j : m.jobs)
            out.push_back(&j);
        return out;
    }
    for (const QString& list : a.values.at("--jobs"))
        for (const QString& id : list.split(',', Qt::SkipEmptyParts)) {
            const Job* j = m.job(id.trimmed());
            if (!j) {
                *error = QStringLiteral("--jobs: no job '%1' in the manifest").arg(id);
                return {};
            }
            out.push_back(j);
        }
    return out;
}

int cmdPlan(const Args& a) {
    if (a.positional.size() != 1 || !a.values.count("-o"))
        return fail(kExitBadArguments, "usage: cotilt-sweep plan SPEC.json -o DIR");
    bool already = false;
    const Manifest m = planSweep(a.positional[0], value(a, "-o"), resourcesDir(), &already);
    std::printf("sweep '%s': %zu jobs in %zu cells, spec sha256 %s%s\n", qPrintable(m.name),
                m.jobs.size(), m.cells.size(), qPrintable(m.specSha256),
                already ? " (already planned; nothing changed)" : "");
    std::printf("folder: %s\n", qPrintable(QDir(value(a, "-o")).absolutePath()));
    return kExitOk;
}

int cmdRun(const Args& a) {
    if (a.positional.size() != 1)
        return fail(kExitBadArguments, "usage: cotilt-sweep run DIR [-j N] [--resume]");
    const QString dir = a.positional[0];
    RunOptions o;
    if (!positiveInt(value(a, "-j", "1"), &o.parallel) || o.parallel > 256)
        return fail(
            kExitBadArguments,
            QStringLiteral("-j '%1': give a whole number from 1 to 256").arg(value(a, "-j")));
    if (a.flags.count("--resume") && a.flags.count("--restart"))
        return fail(kExitBadArguments, "--resume and --restart exclude each other");
    o.cotiltRun = value(a, "--cotilt-run", defaultCotiltRun());
    o.tty = isatty(fileno(stderr));
    const Manifest m = Manifest::load(dir);
    QString why;
    const auto candidates = selected(m, a, &why);
    if (!why.isEmpty())
        return fail(kExitBadArguments, why);
    std::vector<const Job*> jobs;
    int completed = 0, left = 0, running = 0;
    for (const Job* j : candidates) {
        const JobStatus s = jobStatus(dir, *j);
        if (s.state == JobState::Completed) {
            ++completed;
        } else if (s.state == JobState::Running) {
            ++running;
            std::fprintf(stderr, "cotilt-sweep: job %s is running (%s): skipped\n",
                         qPrintable(j->id), qPrintable(s.runningOn));
        } else if (s.state == JobState::Pending || a.flags.count("--resume")) {
            jobs.push_back(j);
        } else if (a.flags.count("--restart")) {
            QDir(jobPaths(dir, j->id).dir).removeRecursively();
            jobs.push_back(j);
        } else {
            ++left;
        }
    }
    if (completed)
        std::fprintf(stderr, "cotilt-sweep: %d job(s) completed before: skipped\n", completed);
    if (left)
        std::fprintf(stderr,
                     "cotilt-sweep: %d job(s) failed or were interrupted earlier (cotilt-sweep "
                     "status %s): --resume continues them, --restart runs them from the start\n",
                     left, qPrintable(dir));
    const RunSummary s = runJobs(dir, m, jobs, o);
    if (s.stoppedBySignal)
        return kExitSignal;
    return s.failed + s.interrupted + s.skipped + left + running == 0 ? kExitOk : kExitNotCompleted;
}

int cmdExec(const Args& a) {
    if (a.positional.size() != 1 || !a.values.count("--jobs-file") || !a.values.count("--task"))
        return fail(kExitBadArguments, "usage: cotilt-sweep exec DIR --jobs-file FILE --task I");
    const QString dir = a.positional[0];
    bool ok = false;
    const int task = value(a, "--task").toInt(&ok);
    if (!ok || task < 0)
        return fail(kExitBadArguments,
                    QStringLiteral("--task '%1': give the array task id").arg(value(a, "--task")));
    const Manifest m = Manifest::load(dir);
    const QString id = jobOfTask(value(a, "--jobs-file"), task);
    const Job* j = m.job(id);
    if (!j)
        return fail(
            kExitBadInput,
            QStringLiteral("task %1: no job '%2' in %3").arg(task).arg(id, manifestPath(dir)));
    if (jobStatus(dir, *j).state == JobState::Completed) {
        std::fprintf(stderr, "cotilt-sweep: job %s is completed already\n", qPrintable(id));
        return kExitOk;
    }
    RunOptions o;
    o.cotiltRun = value(a, "--cotilt-run", defaultCotiltRun());
    const RunSummary s = runJobs(dir, m, {j}, o);
    if (s.stoppedBySignal)
        return kExitSignal;
    return s.completed == 1 ? kExitOk : kExitNotCompleted;
}

int cmdSubmit(const Args& a) {
    if (a.positional.size() != 1 || !a.flags.count("--slurm"))
        return fail(kExitBadArguments, "usage: cotilt-sweep submit DIR --slurm [options]");
    const QString dir = QDir(a.positional[0]).absolutePath();
    SlurmOptions o;
    o.partition = value(a, "--partition");
    o.time = value(a, "--time");
    o.mem = value(a, "--mem");
    if (a.values.count("--max-parallel") &&
        !positiveInt(value(a, "--max-parallel"), &o.maxParallel))
        return fail(kExitBadArguments,
                    QStringLiteral("--max-parallel '%1': give a whole number ≥ 1")
                        .arg(value(a, "--max-parallel")));
    if (a.values.count("--array-limit") && !positiveInt(value(a, "--array-limit"), &o.arrayLimit))
        return fail(kExitBadArguments, QStringLiteral("--array-limit '%1': give a whole number ≥ 1")
                                           .arg(value(a, "--array-limit")));
    if (a.values.count("--setup"))
        o.setup = a.values.at("--setup");
    o.dryRun = a.flags.count("--dry-run") > 0;
    o.sweepBinary = QCoreApplication::applicationFilePath();
    o.cotiltRun = QFileInfo(value(a, "--cotilt-run", defaultCotiltRun())).absoluteFilePath();
    const Manifest m = Manifest::load(dir);
    QString why;
    std::vector<const Job*> jobs = jobsToSubmit(dir, m);
    if (a.values.count("--jobs")) {
        const auto only = selected(m, a, &why);
        if (!why.isEmpty())
            return fail(kExitBadArguments, why);
        std::set<const Job*> keep(only.begin(), only.end());
        std::erase_if(jobs, [&](const Job* j) { return !keep.count(j); });
    }
    if (jobs.empty()) {
        std::printf("nothing to submit: every job is completed, queued or running\n");
        return kExitOk;
    }
    const auto subs = submitSlurm(dir, m, jobs, o);
    for (const Submission& s : subs)
        std::printf("%s %s: %d task(s)%s\n", o.dryRun ? "wrote" : "submitted", qPrintable(s.script),
                    s.tasks,
                    s.arrayJobId.isEmpty()
                        ? ""
                        : qPrintable(QStringLiteral(" as SLURM job %1").arg(s.arrayJobId)));
    return kExitOk;
}

int cmdStatus(const Args& a) {
    if (a.positional.size() != 1)
        return fail(kExitBadArguments, "usage: cotilt-sweep status DIR [--all]");
    const QString dir = a.positional[0];
    const Manifest m = Manifest::load(dir);
    const auto queue = slurmQueue(dir);
    std::map<JobState, int> counts;
    int queued = 0;
    QStringList details;
    for (const Job& j : m.jobs) {
        const JobStatus s = jobStatus(dir, j);
        const auto q = queue.find(j.id);
        QString state = jobStateName(s.state);
        if (q != queue.end() && s.state != JobState::Completed && s.state != JobState::Running) {
            ++queued;
            state = QStringLiteral("queued");
        } else {
            ++counts[s.state];
        }
        QString line = QStringLiteral("%1 %2 %3").arg(j.id, -12).arg(m.cellOf(j).id, -6).arg(state);
        if (q != queue.end())
            line += QStringLiteral(" (SLURM %1)").arg(q->second);
        if (s.state == JobState::Running)
            line += QStringLiteral(" on %1").arg(s.runningOn);
        if (s.result && !s.result->completed && s.state != JobState::Running)
            line += QStringLiteral(": %1 (exit %2, run %3)")
                        .arg(s.result->message)
                        .arg(s.result->exitCode)
                        .arg(s.result->runs);
        const bool bad = s.state == JobState::Failed || s.state == JobState::Interrupted;
        if (bad && q == queue.end())
            for (const QString& l : lastLogLines(dir, j.id, 4))
                line += QStringLiteral("\n    ") + l;
        if (a.flags.count("--all") || bad)
            details << line;
    }
    std::printf("sweep '%s' (spec sha256 %s): %zu jobs in %zu cells\n", qPrintable(m.name),
                qPrintable(m.specSha256.left(12)), m.jobs.size(), m.cells.size());
    std::printf("completed %d, running %d, queued %d, failed %d, interrupted %d, pending %d\n",
                counts[JobState::Completed], counts[JobState::Running], queued,
                counts[JobState::Failed], counts[JobState::Interrupted], counts[JobState::Pending]);
    for (const QString& l : details)
        std::printf("%s\n", qPrintable(l));
    return counts[JobState::Completed] == static_cast<int>(m.jobs.size()) ? kExitOk
                                                                          : kExitNotCompleted;
}

int cmdMerge(const Args& a) {
    if (a.positional.size() != 1 || !a.values.count("-o"))
        return fail(kExitBadArguments, "usage: cotilt-sweep merge DIR -o FILE");
    const QString dir = a.positional[0];
    const Manifest m = Manifest::load(dir);
    const MergeSummary s = mergeSweep(dir, m, value(a, "-o"));
    std::printf("merged %d job(s) into %s (%d already there, %d not completed: not merged); "
                "%d session(s)\n",
                s.jobsMerged, qPrintable(QFileInfo(value(a, "-o")).absoluteFilePath()),
                s.jobsAlreadyMerged, s.jobsNotCompleted, s.sessions);
    std::printf("wrote %s and %s\n", qPrintable(s.summaryCsv), qPrintable(s.jobsCsv));
    return s.jobsNotCompleted == 0 ? kExitOk : kExitNotCompleted;
}

} // namespace

int main(int argc, char** argv) {
    QCoreApplication app(argc, argv);
    QCoreApplication::setApplicationName("cotilt-sweep");
    const Args a = parse(app.arguments().mid(1));
    if (a.flags.count("--help") || a.flags.count("-h") || a.command == "help") {
        std::fputs(kUsage, stdout);
        return kExitOk;
    }
    if (a.flags.count("--version")) {
        std::printf("%s\n", qPrintable(cotilt::base::versionLine("cotilt-sweep")));
        return kExitOk;
    }
    if (!a.error.isEmpty())
        return fail(kExitBadArguments, a.error);
    try {
        if (a.command == "plan")
            return cmdPlan(a);
        if (a.command == "run")
            return cmdRun(a);
        if (a.command == "exec")
            return cmdExec(a);
        if (a.command == "submit")
            return cmdSubmit(a);
        if (a.command == "status")
            return cmdStatus(a);
        if (a.command == "merge")
            return cmdMerge(a);
    } catch (const SweepError& e) {
        return fail(kExitBadInput, QString::fromUtf8(e.what()));
    } catch (const std::exception& e) {
        return fail(kExitBadInput, QString::fromUtf8(e.what()));
    }
    return fail(kExitBadArguments,
                a.command.isEmpty()
                    ? QStringLiteral("no command (plan, run, submit, status, merge; see --help)")
                    : QStringLiteral("unknown command '%1' (see --help)").arg(a.command));
}
