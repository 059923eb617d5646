// Dead-reckoned trajectories per step (pns-method.md §9).
//
// Direction of a step = azimuth of the body (mean over the step) + the offset
// of its type: forward 0°, backward 180°, left −90°, right +90°. Position:
// east += L·sin(direction), north += L·cos(direction), once per step, in
// metres from the start. Three trajectories are built from the same steps:
// fused, compass-only and gyro-only azimuths.
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"

namespace pednav {

/// §9 offset of a step type [°]: forward 0, backward 180, left −90, right +90, unknown 0.
double stepDirectionOffset_deg(StepType t);

/// Which azimuth a trajectory uses.
enum class AzimuthSource { Fused = 0, Compass = 1, Gyro = 2 };
constexpr int kAzimuthSources = 3;

/// One dead-reckoned step. Azimuths and positions are NaN for a source that
/// cannot be computed (no magnetometer, no gyro).
struct StepPose {
    double start_s = 0.0, end_s = 0.0;
    double length_m = 0.0;
    double offset_deg = 0.0;
    StepType type = StepType::Unknown;
    double azimuth_deg[kAzimuthSources] = {0.0, 0.0,
                                           0.0};       ///< body azimuth over the step, [0, 360)
    double east_m[kAzimuthSources] = {0.0, 0.0, 0.0};  ///< position after the step
    double north_m[kAzimuthSources] = {0.0, 0.0, 0.0};
};

/// Streaming trajectory builder: azimuths come sample by sample, steps come
/// (late, §8) once final. Keeps a bounded history of `history_s` seconds of
/// cumulative sums of the unwrapped azimuths (a ring buffer, no allocation per
/// sample once it has grown to the history, no trigonometry per sample), so the
/// mean azimuth over any recent step is O(log n). The mean of the unwrapped
/// angle equals the circular mean to within 10⁻⁴° for the spread of one step.
class TrajectoryBuilder {
  public:
    explicit TrajectoryBuilder(double history_s = 30.0);
    void reset();
    /// Sizes the history ring for `samples` entries up front (the samples in history_s at
    /// the input rate), so that it never grows during the walk. Only before the first sample.
    void reserve(std::size_t samples);
    /// One sample of the three azimuths [rad]; NaN when unavailable.
    void addAzimuths(double time_s, double fused_rad, double compass_rad, double gyro_rad);
    /// Adds a step: its direction from the mean azimuths over [start, end].
    StepPose addStep(double start_s, double end_s, double length_m, StepType type);
    StepPose addStep(const Step& s) { return addStep(s.start_s, s.end_s, s.length_m, s.type); }
    double east_m(AzimuthSource s) const { return east_[static_cast<int>(s)]; }
    double north_m(AzimuthSource s) const { return north_[static_cast<int>(s)]; }
    std::size_t historySize() const { return size_; }

  private:
    struct Entry {
        double t;
        double u[kAzimuthSources];     ///< cumulative sums of the unwrapped azimuths
        double n[kAzimuthSources];     ///< cumulative counts
        double last[kAzimuthSources];  ///< this sample's azimuth (NaN: none)
    };
    /// Logical entry i (0: oldest); the capacity is a power of two.
    const Entry& at(std::size_t i) const { return ring_[(head_ + i) & (ring_.size() - 1)]; }
    double meanAzimuth(int src, double start_s, double end_s) const;
    double history_s_;
    std::vector<Entry> ring_;  ///< ring buffer: size_ entries from head_
    std::size_t head_ = 0, size_ = 0;
    double unwrapped_[kAzimuthSources] = {0, 0, 0}, lastValid_[kAzimuthSources] = {NAN, NAN, NAN};
    double cum_u_[kAzimuthSources] = {0, 0, 0}, cum_n_[kAzimuthSources] = {0, 0, 0};
    double east_[kAzimuthSources] = {0, 0, 0}, north_[kAzimuthSources] = {0, 0, 0};
};

}  // namespace pednav
