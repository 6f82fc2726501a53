#pragma once
// Protocols the engine's pure tests build in code (no files): one block from
// its numbers, and exp1's shape shortened. Header-only; needs cotilt_app.

#include "cotilt/app/protocol.h"

namespace cotilt::testing {

inline app::ProtocolBlock block(int steps, int updates, int tests, int probes = 0,
                                bool random = false) {
    app::ProtocolBlock b;
    b.interactionSteps = steps;
    b.offlineUpdates = updates;
    b.testTrials = tests;
    b.probeTrials = probes;
    b.randomAgent = random;
    return b;
}

// exp1's shape, shortened: block 0 (10 test games, random agent), then two
// blocks of 500 interaction steps, 20,000 offline updates and 10 test games;
// the first training block random.
inline app::Protocol exp1Like() {
    app::Protocol p;
    p.name = "exp1-like";
    p.episodeStepCap = 200;
    p.blocks = {block(0, 0, 10, 0, true), block(500, 20000, 10, 0, true), block(500, 20000, 10)};
    return p;
}

} // namespace cotilt::testing
