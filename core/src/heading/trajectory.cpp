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
        case StepType::Backward:
            return 180.0;
        case StepType::Left:
            return -90.0;
        case StepType::Right:
            return 90.0;
        default:
            return 0.0;
    }
}

TrajectoryBuilder::TrajectoryBuilder(double history_s) : history_s_(std::max(history_s, 1.0)) {}

void TrajectoryBuilder::reset() {
    ring_.clear();
    head_ = size_ = 0;
    for (int k = 0; k < kAzimuthSources; ++k) {
        unwrapped_[k] = cum_u_[k] = cum_n_[k] = 0.0;
        lastValid_[k] = NAN;
        east_[k] = north_[k] = 0.0;
    }
}

void TrajectoryBuilder::reserve(std::size_t samples) {
    if (size_ != 0) return;
    std::size_t cap = 64;
    while (cap < samples + 2) cap *= 2;
    if (cap > ring_.size()) {
        ring_.assign(cap, Entry{});
        head_ = 0;
    }
}

void TrajectoryBuilder::addAzimuths(double t, double fused, double compass, double gyro) {
    const double a[kAzimuthSources] = {fused, compass, gyro};
    // Drop what left the history; grow the ring (doubling) only while it spans less.
    const double oldest = t - history_s_;
    std::size_t mask = ring_.size() - 1;
    while (size_ > 2 && ring_[head_].t < oldest) {
        head_ = (head_ + 1) & mask;
        --size_;
    }
    if (size_ == ring_.size()) {
        std::vector<Entry> grown(std::max<std::size_t>(64, 2 * ring_.size()));
        for (std::size_t i = 0; i < size_; ++i) grown[i] = at(i);
        ring_.swap(grown);
        head_ = 0;
        mask = ring_.size() - 1;
    }
    Entry& e = ring_[(head_ + size_) & mask];
    ++size_;
    e.t = t;
    for (int k = 0; k < kAzimuthSources; ++k) {
        // Locals: the stores into the ring may alias the members (all doubles).
        double u = unwrapped_[k], cu = cum_u_[k], cn = cum_n_[k];
        const double last = lastValid_[k], ak = a[k];
        if (std::isfinite(ak)) {
            u = std::isfinite(last) ? u + wrapPi(ak - last) : ak;
            lastValid_[k] = ak;
            cu += u;
            cn += 1.0;
            unwrapped_[k] = u;
            cum_u_[k] = cu;
            cum_n_[k] = cn;
        }
        e.u[k] = cu;
        e.n[k] = cn;
        e.last[k] = ak;
    }
}

double TrajectoryBuilder::meanAzimuth(int k, double start_s, double end_s) const {
    if (size_ == 0) return NAN;
    // First logical index with time >= t.
    auto lowerBound = [&](double t) {
        std::size_t lo = 0, hi = size_;
        while (lo < hi) {
            const std::size_t mid = (lo + hi) / 2;
            if (at(mid).t < t)
                lo = mid + 1;
            else
                hi = mid;
        }
        return lo;
    };
    // First logical index with time > t.
    auto upperBound = [&](double t) {
        std::size_t lo = 0, hi = size_;
        while (lo < hi) {
            const std::size_t mid = (lo + hi) / 2;
            if (at(mid).t <= t)
                lo = mid + 1;
            else
                hi = mid;
        }
        return lo;
    };
    // Samples with start <= t <= end: cumulative sums at the last one minus at the one
    // before the first. Only entries up to the step's end count, however many came after
    // it (the batch adds a step at its end, the live processor when it is final).
    const std::size_t afterEnd = upperBound(end_s);
    if (afterEnd == 0) return at(0).last[k];  // the whole history is after the step
    const std::size_t hi = afterEnd - 1;
    std::size_t lo = lowerBound(start_s);
    if (lo != 0) --lo;
    if (lo > hi) lo = hi;
    const Entry& H = at(hi);
    const Entry& L = at(lo);
    const double dn = H.n[k] - L.n[k];
    if (dn >= 1.0) return wrapTwoPi((H.u[k] - L.u[k]) / dn);
    return H.last[k];  // step shorter than a sample (or outside the history): nearest value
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
