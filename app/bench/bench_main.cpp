// cotilt-bench: benchmarks, one JSON line per figure on stdout.
// Usage: cotilt-bench <subcommand> [options]; cotilt-bench --help lists them.

#include "bench_registry.h"

#include "cotilt/base/resources.h"
#include "cotilt/base/version.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace cotilt::bench {
// Each subcommand is defined in its own bench_<name>.cpp and listed here.
int benchSac(const Args& args);
int benchLearnPendulum(const Args& args);
int benchSim(const Args& args);
int benchStudy(const Args& args);
int benchLoop(const Args& args);
int benchSweep(const Args& args);
int benchLayouts(const Args& args);
int benchRobustness(const Args& args);
int benchStudyDb(const Args& args);
int benchTransfer(const Args& args);
QString resourcesDir() {
    const base::ResourceLocation located = base::locateResources();
    if (!located.found()) {
        std::fprintf(stderr, "cotilt-bench: %s\n", qPrintable(located.error()));
        std::exit(3);
    }
    return located.dir;
}

} // namespace cotilt::bench

namespace {

using cotilt::bench::Subcommand;

const std::vector<Subcommand>& subcommands() {
    static const std::vector<Subcommand> all = {
        {"sac", "SAC learner: updates/s, inference µs, matrix-product bound",
         cotilt::bench::benchSac},
        {"learn-pendulum", "SAC learner on Pendulum: mean evaluation return",
         cotilt::bench::benchLearnPendulum},
        {"sim", "Box2D tray: control periods simulated per second; --mode check tests a layout",
         cotilt::bench::benchSim},
        {"study", "whole protocols: wall time, learning curves and calibration, exp2 comparison",
         cotilt::bench::benchStudy},
        {"layouts", "procedurally generated trays: --generate N --seed S --out DIR",
         cotilt::bench::benchLayouts},
        {"robustness", "the learner over generated layouts x partners x seeds (exp1, HH baseline)",
         cotilt::bench::benchRobustness},
        {"transfer", "agents started from the previous subject's checkpoint vs from scratch",
         cotilt::bench::benchTransfer},
        {"studydb", "a big study database: browser list, replay start, report (--db, --build)",
         cotilt::bench::benchStudyDb},
        {"loop", "control loop at 200 ms with the learner busy: p50/p99/max period error",
         cotilt::bench::benchLoop},
        {"sweep", "cotilt-sweep: plan 10,000 jobs, merge 1,000 job databases, run -j 2 vs -j 1",
         cotilt::bench::benchSweep},
    };
    return all;
}

void printUsage(FILE* out) {
    std::fprintf(out, "usage: cotilt-bench <subcommand> [options]\n\nsubcommands:\n");
    for (const auto& s : subcommands())
        std::fprintf(out, "  %-16s %s\n", s.name, s.summary);
    std::fprintf(out, "\n'cotilt-bench <subcommand> --help' shows its options; "
                      "'cotilt-bench --version' the version.\n");
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
        printUsage(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!std::strcmp(argv[1], "--version")) {
        std::printf("%s\n", qPrintable(cotilt::base::versionLine("cotilt-bench")));
        return 0;
    }
    const std::vector<std::string> args(argv + 2, argv + argc);
    // On stderr, so that stdout stays one JSON record per figure.
    std::fprintf(stderr, "cotilt-bench: built for instruction set %s\n", COTILT_ISA_BUILD);
    for (const auto& s : subcommands())
        if (std::strcmp(argv[1], s.name) == 0)
            return s.run(args);
    std::fprintf(stderr, "cotilt-bench: unknown subcommand '%s'\n\n", argv[1]);
    printUsage(stderr);
    return 2;
}
