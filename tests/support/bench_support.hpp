// Clocks and memory for the benchmarks (per-process CPU, wall clock, resident set).
#pragma once

#include <algorithm>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

namespace pednav::test {

/// CPU time of the whole process (all threads) [s].
inline double cpuSeconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Monotonic wall clock [s].
inline double wallSeconds() {
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Resident set size from /proc/self/status [KiB] (0 when unavailable).
inline long rssKiB() {
    std::ifstream in("/proc/self/status");
    std::string key;
    long v = 0;
    while (in >> key) {
        if (key == "VmRSS:") {
            in >> v;
            return v;
        }
        in.ignore(1 << 16, '\n');
    }
    return 0;
}

/// Quantiles of a sample: sorted once, q in [0, 1] (the nearest rank at or below q·n).
struct Quantiles {
    explicit Quantiles(std::vector<double> v) : sorted(std::move(v)) {
        std::sort(sorted.begin(), sorted.end());
    }
    double operator()(double q) const {
        if (sorted.empty()) return 0.0;
        return sorted[std::min(sorted.size() - 1, std::size_t(q * double(sorted.size())))];
    }
    double max() const { return sorted.empty() ? 0.0 : sorted.back(); }
    std::vector<double> sorted;
};

}  // namespace pednav::test
