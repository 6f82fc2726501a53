#pragma once
// Helpers shared by the tray tests: the shipped layouts and start-region grids.

#include "cotilt/sim/layout.h"

#include <vector>

namespace cotilt::sim::testing {

inline Layout shipped(const char* name) {
    return loadShippedLayout(name, COTILT_RESOURCES_DIR);
}

// An n×n grid over the start region, corners included.
inline std::vector<Vec2> startGrid(const Layout& layout, int n) {
    std::vector<Vec2> points;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const double u = n == 1 ? 0.0 : 2.0 * i / (n - 1) - 1.0;
            const double v = n == 1 ? 0.0 : 2.0 * j / (n - 1) - 1.0;
            points.push_back({layout.start.centre.x + u * layout.start.halfExtents.x,
                              layout.start.centre.y + v * layout.start.halfExtents.y});
        }
    return points;
}

} // namespace cotilt::sim::testing
