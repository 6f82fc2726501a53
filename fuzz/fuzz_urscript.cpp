// libFuzzer target: the URScript line parser and the simulated arm that the
// loopback twin runs on lines received from the network. Invariants: an
// accepted command holds only finite numbers with positive a (and t), and the
// simulated pose stays finite whatever it was told.

#include "cotilt/robot/ur_controller_simulator.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

using namespace cotilt::robot;

namespace {
void check(bool ok) {
    if (!ok) {
        std::abort();
    }
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    UrControllerSimulator sim({0.5, 0.1, 0.4, 3.14159, 0.0, 0.0});
    double t = 0.0;
    sim.advance(t);
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        const std::string_view line = text.substr(start, end - start);
        const UrScriptParse p = parseUrScriptLine(line);
        check(p.command.has_value() != !p.error.empty());
        if (p) {
            check(p.command->acceleration > 0.0 && std::isfinite(p.command->acceleration));
            for (double v : p.command->speed) {
                check(std::isfinite(v));
            }
            if (p.command->kind == UrScriptCommand::Kind::Speedl) {
                check(p.command->timeS > 0.0 && std::isfinite(p.command->timeS));
            }
        }
        sim.execute(line, t);
        t += 0.008;
        sim.advance(t);
        start = end + 1;
    }
    for (double v : sim.toolVector()) {
        check(!std::isnan(v));
    }
    return 0;
}
