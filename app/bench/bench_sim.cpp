// cotilt-bench sim: the Box2D tray's speed, in control periods (200 ms of tray
// time each on the default layout) simulated per second on one core, running
// episodes of 200 periods of random commands. With --mode check it instead
// checks a layout: it loads and validates it, then drives the scripted
// two-axis path follower from a 5×5 grid over the start region and reports
// how many reach the goal and how fast, then single-axis controllers (the task
// must need both axes; sim::checkLayout).

#include "bench_json.h"
#include "bench_options.h"
#include "bench_registry.h"

#include "cotilt/sim/layout.h"
#include "cotilt/sim/layout_generator.h"
#include "cotilt/sim/path.h"
#include "cotilt/sim/tray_world.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <string>
#include <time.h>

namespace cotilt::bench {

namespace {

using Clock = std::chrono::steady_clock;

// This thread's CPU time, s: on a machine shared with other jobs the wall-clock
// rate understates what one core does, so both are reported.
double threadCpuSeconds() {
    timespec t{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void printSimHelp() {
    std::printf("usage: cotilt-bench sim [--seconds T] [--layout NAME|FILE] [--mode speed|check]\n"
                "  --seconds T   wall time to run (default 3)\n"
                "  --layout L    a shipped layout name or a layout file (default paper)\n"
                "  --mode M      speed: periods simulated per second (default);\n"
                "                check: validate the layout and run the scripted two-axis\n"
                "                path follower from a 5x5 grid over the start region\n");
}

int runSpeed(const sim::Layout& layout, double seconds) {
    sim::TrayWorld world(layout, 1);
    std::mt19937_64 commands(5);
    const auto uniform = [&] { return static_cast<double>(commands() >> 11) * 0x1.0p-52 - 1.0; };
    long long periods = 0;
    const auto t0 = Clock::now();
    const double cpu0 = threadCpuSeconds();
    double elapsed = 0.0;
    while (elapsed < seconds) {
        world.reset();
        for (int k = 0; k < 200; ++k)
            world.step(uniform(), uniform());
        periods += 200;
        elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    }
    const double cpu = threadCpuSeconds() - cpu0;
    std::printf("{\"bench\":\"sim\",\"layout\":%s,\"periods_per_s\":%.0f,\"substep_hz\":%.0f,"
                "\"substeps_per_period\":%d,\"us_per_period\":%.2f,\"periods\":%lld,"
                "\"seconds\":%.3f,\"cpu_periods_per_s\":%.0f,\"cpu_us_per_period\":%.2f}\n",
                jsonString(layout.name).c_str(), periods / elapsed, layout.substepHz,
                layout.substepsPerPeriod(), 1e6 * elapsed / periods, periods, elapsed,
                periods / cpu, 1e6 * cpu / periods);
    return 0;
}

int runCheck(const sim::Layout& layout) {
    const sim::LayoutCheck c = sim::checkLayout(layout);
    std::printf("{\"bench\":\"sim-check\",\"layout\":%s,\"valid\":true,\"obstacles\":%zu,"
                "\"waypoints\":%zu,\"path_follower_reached\":%d,\"starts\":%d,"
                "\"path_follower_worst_periods\":%d,\"single_axis_episodes\":%d,"
                "\"single_axis_solver\":%s}\n",
                jsonString(layout.name).c_str(), layout.obstacles.size(), layout.path.size(),
                c.followerReached, c.starts, c.followerWorstPeriods, c.singleAxisEpisodes,
                c.needsBothAxes() ? "null" : jsonString(c.singleAxisSolver).c_str());
    if (!c.needsBothAxes())
        std::fprintf(stderr, "cotilt-bench sim: %s: one axis alone reaches the goal (%s)\n",
                     layout.name.c_str(), c.singleAxisSolver.c_str());
    return c.passes() ? 0 : 1;
}

} // namespace

int benchSim(const Args& args) {
    try {
        const BenchOptions opt(args, {{"seconds", "3"}, {"layout", "paper"}, {"mode", "speed"}});
        const double seconds = opt.real("seconds");
        if (!(seconds > 0.0))
            throw std::invalid_argument("option '--seconds' must be > 0");
        const std::string mode = opt.str("mode");
        if (mode != "speed" && mode != "check")
            throw std::invalid_argument("option '--mode' must be speed or check, got '" + mode +
                                        "'");
        const sim::Layout layout =
            sim::resolveLayout(opt.str("layout"), resourcesDir().toStdString());
        return mode == "check" ? runCheck(layout) : runSpeed(layout, seconds);
    } catch (const BenchOptions::HelpRequested&) {
        printSimHelp();
        return 0;
    } catch (const sim::LayoutError& e) {
        std::fprintf(stderr, "cotilt-bench sim: %s\n", e.what());
        return 1;
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "cotilt-bench sim: %s\n", e.what());
        printSimHelp();
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "cotilt-bench sim: %s\n", e.what());
        return 1;
    }
}

} // namespace cotilt::bench
