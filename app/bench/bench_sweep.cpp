// cotilt-bench sweep: cotilt-sweep's figures (docs/sweeps.md).
//   --mode plan   plan a 10,000-job spec (target ≤ 1 s), median of --repeat
//   --mode merge  merge 1,000 job databases (target ≤ 60 s). The job databases
//                 are made once and cached in --cache: 4 real smoke jobs, each
//                 copied to 250 job folders.
//   --mode run    the throughput of `run -j 2` against `-j 1` on --jobs jobs of
//                 --protocol (smoke, the default, lasts a fraction of a second, so its
//                 figure is the sweep's own overhead; exp1, seconds, is a pilot's job)
//                 (target ≥ 1.8×), median ratio of --repeat pairs, with the
//                 load average before each.
// One JSON line per figure on stdout.

#include "bench_options.h"
#include "bench_registry.h"

#include "sweep.h"

#include <QCoreApplication>
#include <QDir>
#include <QFile>
#include <QFileInfo>
#include <QTemporaryDir>
#include <QThread>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

namespace cotilt::bench {

namespace {

using namespace cotilt::sweep;

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n == 0 ? 0 : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

QString loadAverage() {
    QFile f("/proc/loadavg");
    if (!f.open(QIODevice::ReadOnly))
        return "?";
    return QString::fromLatin1(f.readAll()).section(' ', 0, 2);
}

QByteArray spec(const char* name, int seeds, const char* partners,
                const QString& protocol = QStringLiteral("smoke")) {
    return QStringLiteral(R"({"name": "%1", "grid": {"protocols": ["%4"], "layouts": ["paper"],
 "partners": [%2], "seeds": {"first": 1, "count": %3}}})")
        .arg(name)
        .arg(partners)
        .arg(seeds)
        .arg(protocol)
        .toUtf8();
}

QString writeSpec(const QString& dir, const QByteArray& text) {
    const QString path = QDir(dir).filePath("spec.json");
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly) || f.write(text) != text.size())
        throw std::runtime_error("cannot write " + path.toStdString());
    return path;
}

QString cotiltRunBeside() {
    return QDir(QCoreApplication::applicationDirPath()).filePath("cotilt-run");
}

void printHelp() {
    std::printf("usage: cotilt-bench sweep [--mode plan|merge|run] [options]\n"
                "  --repeat N   plan: runs (default 5); merge: merges (default 1); run: pairs "
                "(default 3)\n"
                "  --jobs N     run: jobs per run (default 8)\n"
                "  --protocol P run: the jobs' shipped protocol (default smoke)\n"
                "  --cache DIR  merge: where the 1,000 job databases are kept (default\n"
                "               <build>/bench-cache/sweep-merge-1000)\n");
}

int runSweepBench(const Args& args) {
    int argc = 1;
    char name[] = "cotilt-bench";
    char* argv[] = {name, nullptr};
    QCoreApplication app(argc, argv);
    BenchOptions opt(
        args,
        {{"mode", "plan"}, {"repeat", ""}, {"jobs", "8"}, {"cache", ""}, {"protocol", "smoke"}});
    const std::string mode = opt.str("mode");
    const QString resources = resourcesDir();

    if (mode == "plan") {
        const int repeat = opt.given("repeat") ? int(opt.integer("repeat")) : 5;
        std::vector<double> times;
        size_t jobs = 0;
        for (int r = 0; r < repeat; ++r) {
            QTemporaryDir tmp;
            const QString path =
                writeSpec(tmp.path(), spec("plan-bench", 2500, R"("novice", "intermediate",
                 "expert", "random")"));
            const auto t0 = std::chrono::steady_clock::now();
            const Manifest m = planSweep(path, tmp.filePath("sw"), resources);
            times.push_back(seconds(t0));
            jobs = m.jobs.size();
        }
        std::printf("{\"figure\":\"sweep_plan_s\",\"jobs\":%zu,\"value\":%.3f,\"min\":%.3f,"
                    "\"runs\":%d,\"target_max\":1}\n",
                    jobs, median(times), *std::min_element(times.begin(), times.end()), repeat);
        return median(times) <= 1.0 ? 0 : 1;
    }
    if (mode == "merge") {
        const int repeat = opt.given("repeat") ? int(opt.integer("repeat")) : 1;
        const QString cache = opt.given("cache")
                                  ? QString::fromStdString(opt.str("cache"))
                                  : QDir(QCoreApplication::applicationDirPath())
                                        .absoluteFilePath("../bench-cache/sweep-merge-1000");
        const QString dir = QDir(cache).filePath("sw");
        if (!QFileInfo::exists(QDir(cache).filePath("ready"))) {
            std::fprintf(stderr, "cotilt-bench sweep: making 1,000 job databases in %s\n",
                         qPrintable(cache));
            QDir(cache).removeRecursively();
            QDir().mkpath(cache);
            const Manifest m = planSweep(writeSpec(cache, spec("merge-bench", 1000, "\"expert\"")),
                                         dir, resources);
            std::vector<const Job*> first;
            for (int i = 0; i < 4; ++i)
                first.push_back(&m.jobs[size_t(i)]);
            RunOptions ro;
            ro.parallel = 2;
            ro.cotiltRun = cotiltRunBeside();
            if (runJobs(dir, m, first, ro).completed != 4)
                throw std::runtime_error("the 4 seed jobs did not complete");
            for (size_t i = 4; i < m.jobs.size(); ++i) {
                const JobPaths from = jobPaths(dir, m.jobs[i % 4].id);
                const JobPaths to = jobPaths(dir, m.jobs[i].id);
                QDir().mkpath(to.dir);
                if (!QFile::copy(from.db, to.db) || !QFile::copy(from.result, to.result))
                    throw std::runtime_error("cannot copy a job database");
            }
            QFile ready(QDir(cache).filePath("ready"));
            ready.open(QIODevice::WriteOnly);
        }
        const Manifest m = Manifest::load(dir);
        std::vector<double> times;
        int sessions = 0;
        for (int r = 0; r < repeat; ++r) {
            QTemporaryDir out;
            const auto t0 = std::chrono::steady_clock::now();
            const MergeSummary s = mergeSweep(dir, m, out.filePath("study.sqlite"));
            times.push_back(seconds(t0));
            sessions = s.sessions;
        }
        std::printf("{\"figure\":\"sweep_merge_s\",\"jobs\":%zu,\"sessions\":%d,\"value\":%.2f,"
                    "\"runs\":%d,\"target_max\":60,\"load_average\":\"%s\"}\n",
                    m.jobs.size(), sessions, median(times), repeat, qPrintable(loadAverage()));
        return median(times) <= 60.0 ? 0 : 1;
    }
    if (mode == "run") {
        const int repeat = opt.given("repeat") ? int(opt.integer("repeat")) : 3;
        const int jobs = int(opt.integer("jobs"));
        const QString protocolName = QString::fromStdString(opt.str("protocol"));
        std::vector<double> ratios;
        for (int r = 0; r < repeat; ++r) {
            double wall[2] = {0, 0};
            QString load[2];
            for (int p = 1; p <= 2; ++p) {
                QTemporaryDir tmp;
                const Manifest m =
                    planSweep(writeSpec(tmp.path(),
                                        spec("run-bench", jobs, "\"intermediate\"", protocolName)),
                              tmp.filePath("sw"), resources);
                std::vector<const Job*> all;
                for (const Job& j : m.jobs)
                    all.push_back(&j);
                RunOptions ro;
                ro.parallel = p;
                ro.cotiltRun = cotiltRunBeside();
                load[p - 1] = loadAverage();
                const auto t0 = std::chrono::steady_clock::now();
                const RunSummary s = runJobs(tmp.filePath("sw"), m, all, ro);
                wall[p - 1] = seconds(t0);
                if (s.completed != jobs)
                    throw std::runtime_error("a job did not complete");
            }
            ratios.push_back(wall[0] / wall[1]);
            std::printf("{\"figure\":\"sweep_run_pair\",\"protocol\":\"%s\",\"jobs\":%d,"
                        "\"j1_s\":%.2f,\"j2_s\":%.2f,"
                        "\"ratio\":%.2f,\"load_average_before_j1\":\"%s\","
                        "\"load_average_before_j2\":\"%s\"}\n",
                        qPrintable(protocolName), jobs, wall[0], wall[1], wall[0] / wall[1],
                        qPrintable(load[0]), qPrintable(load[1]));
            std::fflush(stdout);
        }
        std::printf("{\"figure\":\"sweep_run_j2_over_j1\",\"value\":%.2f,\"pairs\":%d,"
                    "\"target_min\":1.8,\"cpus\":%d}\n",
                    median(ratios), repeat, QThread::idealThreadCount());
        return median(ratios) >= 1.8 ? 0 : 1;
    }
    throw std::invalid_argument("--mode must be plan, merge or run");
}

} // namespace

int benchSweep(const Args& args) {
    try {
        return runSweepBench(args);
    } catch (const BenchOptions::HelpRequested&) {
        printHelp();
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-bench sweep: %s\n", e.what());
        return 2;
    }
}

} // namespace cotilt::bench
