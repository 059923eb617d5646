// Dead-reckoned trajectories per step (pns-method.md §9).
#include "pednav/core/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "pednav/core/fusion.hpp"

namespace pednav {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

double stepDirectionOffset_deg(StepType t) {
    switch (t) {
        case StepType::Backward: return 180.0;
        case StepType::Left: return -90.0;
        case StepType::Right: return 90.0;
        default: return 0.0;
    }
}

TrajectoryBuilder::TrajectoryBuilder(double history_s) : history_s_(std::max(history_s, 1.0)) {}

void TrajectoryBuilder::reset() {
    hist_.clear();
    for (int k = 0; k < kAzimuthSources; ++k) {
        cum_c_[k] = cum_s_[k] = cum_n_[k] = 0.0;
        east_[k] = north_[k] = 0.0;
    }
}

void TrajectoryBuilder::addAzimuths(double t, double fused, double compass, double gyro) {
    const double a[kAzimuthSources] = {fused, compass, gyro};
    Entry e;
    e.t = t;
    for (int k = 0; k < kAzimuthSources; ++k) {
        if (std::isfinite(a[k])) {
            cum_c_[k] += std::cos(a[k]);
            cum_s_[k] += std::sin(a[k]);
            cum_n_[k] += 1.0;
        }
        e.c[k] = cum_c_[k];
        e.s[k] = cum_s_[k];
        e.n[k] = cum_n_[k];
        e.last[k] = a[k];
    }
    hist_.push_back(e);
    while (hist_.size() > 2 && hist_.front().t < t - history_s_) hist_.pop_front();
}

double TrajectoryBuilder::meanAzimuth(int k, double start_s, double end_s) const {
    if (hist_.empty()) return NAN;
    auto cmp = [](const Entry& e, double t) { return e.t < t; };
    // Samples with start < t <= end: cumulative sums at end minus at start.
    auto lo = std::lower_bound(hist_.begin(), hist_.end(), start_s, cmp);
    auto hi = std::lower_bound(hist_.begin(), hist_.end(), end_s, cmp);
    if (hi == hist_.end()) --hi;
    if (lo != hist_.begin()) --lo;
    const double dn = hi->n[k] - lo->n[k];
    if (dn >= 1.0) return std::atan2(hi->s[k] - lo->s[k], hi->c[k] - lo->c[k]);
    return hi->last[k];  // step shorter than a sample (or outside the history): nearest value
}

StepPose TrajectoryBuilder::addStep(double start_s, double end_s, double length_m, StepType type) {
    StepPose p;
    p.start_s = start_s;
    p.end_s = end_s;
    p.length_m = length_m;
    p.type = type;
    p.offset_deg = stepDirectionOffset_deg(type);
    for (int k = 0; k < kAzimuthSources; ++k) {
        const double az = meanAzimuth(k, start_s, end_s);
        if (std::isfinite(az)) {
            const double dir = az + p.offset_deg * kDeg;
            east_[k] += length_m * std::sin(dir);
            north_[k] += length_m * std::cos(dir);
            p.azimuth_deg[k] = azimuthDeg(az);
            p.east_m[k] = east_[k];
            p.north_m[k] = north_[k];
        } else {
            p.azimuth_deg[k] = p.east_m[k] = p.north_m[k] = NAN;
        }
    }
    return p;
}

}  // namespace pednav
