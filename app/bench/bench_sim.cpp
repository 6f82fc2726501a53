// cotilt-bench sim: the Box2D tray's speed, in control periods (200 ms of tray
// time each on the default layout) simulated per second on one core, running
// episodes of 200 periods of random commands. With --mode check it instead
// checks a layout: it loads and validates it, then drives the scripted
// two-axis path follower from a 5×5 grid over the start region and reports
// how many reach the goal and how fast.

#include "bench_options.h"

#include "cotilt/sim/layout.h"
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

std::string jsonString(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\')
            out += '\\';
        if (static_cast<unsigned char>(c) >= 0x20)
            out += c;
    }
    return out + "\"";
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
    int reached = 0, worst = 0, total = 0;
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 5; ++j) {
            const sim::Vec2 p{layout.start.centre.x + (i / 2.0 - 1.0) * layout.start.halfExtents.x,
                              layout.start.centre.y + (j / 2.0 - 1.0) * layout.start.halfExtents.y};
            sim::TrayWorld world(layout, 1);
            sim::PathTracker tracker(layout);
            sim::Observation o = world.resetAt(p);
            ++total;
            for (int k = 1; k <= 200; ++k) {
                const sim::AxisCommands c =
                    sim::pathFollowingCommands(o, tracker.update({o.ballX, o.ballY}), layout);
                const sim::StepResult r = world.step(c.rateCommandX, c.rateCommandY);
                o = r.observation;
                if (r.goalReached) {
                    ++reached;
                    worst = std::max(worst, k);
                    break;
                }
            }
        }
    std::printf("{\"bench\":\"sim-check\",\"layout\":%s,\"valid\":true,\"obstacles\":%zu,"
                "\"waypoints\":%zu,\"path_follower_reached\":%d,\"starts\":%d,"
                "\"path_follower_worst_periods\":%d}\n",
                jsonString(layout.name).c_str(), layout.obstacles.size(), layout.path.size(),
                reached, total, worst);
    return reached == total ? 0 : 1;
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
        const sim::Layout layout = sim::resolveLayout(opt.str("layout"), COTILT_RESOURCES_DIR);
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
    }
}

} // namespace cotilt::bench
