// Clocks and memory for the benchmarks (per-process CPU, wall clock, resident set).
#pragma once

#include <ctime>
#include <fstream>
#include <string>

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

}  // namespace pednav::test
