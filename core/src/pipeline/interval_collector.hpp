// Raised intervals of a per-sample flag (internal to the pipelines: batch and live).
#pragma once

#include <vector>

#include "pednav/core/pipeline.hpp"

namespace pednav::detail {

/// Collects the closed intervals [first raised sample, last raised sample] of a flag.
struct IntervalCollector {
    bool on = false;
    double start = 0.0, last = 0.0;
    void push(bool flag, double t, DisturbanceTest test, std::vector<FlagInterval>& out) {
        if (flag) {
            if (!on) start = t;
            on = true;
            last = t;
        } else if (on) {
            out.push_back({test, start, last});
            on = false;
        }
    }
    void finish(DisturbanceTest test, std::vector<FlagInterval>& out) {
        if (on) out.push_back({test, start, last});
        on = false;
    }
};

}  // namespace pednav::detail
