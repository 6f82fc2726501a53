#pragma once
// Round tick values for a plot's axis: steps of 1, 2, 2.5 or 5 times a power of
// ten, the first tick at or below `low` and the last at or above `high`, so an
// axis drawn from the first to the last tick holds the data. Used by the live
// plots (ui/) and the report's figures (report/). Plain C++.

#include <vector>

namespace cotilt::base {

// About `count` intervals over [low, high] (fewer when the step rounds up);
// empty for a non-finite range. A range of one value gets a little room.
std::vector<double> niceTicks(double low, double high, int count = 5);

} // namespace cotilt::base
