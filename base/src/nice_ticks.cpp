#include "cotilt/base/nice_ticks.h"

#include <algorithm>
#include <cmath>

namespace cotilt::base {

std::vector<double> niceTicks(double low, double high, int count) {
    std::vector<double> ticks;
    if (!std::isfinite(low) || !std::isfinite(high))
        return ticks;
    if (high < low)
        std::swap(low, high);
    if (high == low) {
        const double pad = low == 0 ? 1.0 : std::fabs(low) * 0.1;
        low -= pad;
        high += pad;
    }
    const double raw = (high - low) / std::max(1, count);
    const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
    double step = magnitude;
    for (double m : {1.0, 2.0, 2.5, 5.0, 10.0}) {
        step = m * magnitude;
        if (step >= raw * (1 - 1e-9))
            break;
    }
    // Ticks as multiples of the step (k * step, not repeated additions), so
    // they print as round numbers.
    const double first = std::floor(low / step + 1e-9);
    for (double k = first;; k += 1) {
        const double t = k * step;
        ticks.push_back(std::fabs(t) < step * 1e-9 ? 0.0 : t);
        if (t >= high - step * 1e-9 || ticks.size() > 50)
            break;
    }
    return ticks;
}

} // namespace cotilt::base
