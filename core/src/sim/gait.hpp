// Internal to the simulator: the gait model of one walking bout (pns-method.md §4-§6).
//
// A bout is a run of steps without a stop. Its gait signals are built per step
// from periodic unit waveforms of the step's local phase x in [0, 1) (x = 0 at
// the step start), blended across step boundaries with a smooth partition of
// unity and an amplitude envelope at the start and the end of the bout. The
// global phase φ(t) is a C1 cubic Hermite interpolation through the knots
// (start of step k, k), so the signals are smooth even where the step duration,
// the amplitude or the step type changes. The mean path of the trunk is a C2
// quintic Hermite through the step positions (zero velocity at both ends).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "pednav/core/recording.hpp"
#include "pednav/core/sim.hpp"

namespace pednav::sim::detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// One planned step.
struct PlannedStep {
    double start_s = 0.0;     ///< nominal start (double support, phase knot)
    double duration_s = 0.0;  ///< until the next double support
    StepType type = StepType::Forward;
    double length_m = 0.0;  ///< displacement of the mean path over the step
    double ampH = 1.0;      ///< amplitude factor, horizontal axes and trunk angles
    double ampV = 1.0;      ///< amplitude factor, vertical axis
    int segment = -1;       ///< index into ScenarioSettings::segments
};

/// Walking-frame gait signals at one instant: accelerations [m/s²] (frontal,
/// lateral positive left, up) and trunk oscillation angles [rad].
struct GaitSample {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< smooth gait part, no heel strike
    Eigen::Vector3d heel = Eigen::Vector3d::Zero();  ///< heel-strike transients
    double pitch = 0.0, roll = 0.0, yaw = 0.0;
};

/// Direction of motion of a step type relative to the body azimuth [rad].
double motionOffset(StepType type);

/// True when the direction of motion changes by more than 45° between two step
/// types (the mean path then stops at the double support between them).
bool isDirectionChange(StepType a, StepType b);

/// Unit waveforms (exposed for tests of the shapes). skewWave has its minimum −1
/// at x = 0 and its maximum +1 at x = peak, a half cosine on each side; zero mean.
double skewWave(double x, double peak);

class Bout {
  public:
    std::vector<PlannedStep> steps;
    double swaySign = 1.0;  ///< which foot leads (sign of the stride-frequency sway)

    /// Computes the phase and path knots; `startPos` is the mean-path position at
    /// the bout start, `azimuthAt` the body azimuth [rad] at a time.
    template <class AzimuthFn>
    void finalize(const Eigen::Vector2d& startPos, AzimuthFn azimuthAt);

    double start() const { return steps.front().start_s; }
    double end() const { return steps.back().start_s + steps.back().duration_s; }
    /// Interval outside which the bout's gait signals vanish.
    double influenceStart() const { return start() - 0.6 * steps.front().duration_s; }
    double influenceEnd() const { return end() + 0.6 * steps.back().duration_s; }
    int stepCount() const { return static_cast<int>(steps.size()); }

    /// Global phase: k at the start of step k, N at the bout end; linear outside.
    double phase(double t) const;
    /// Mean path (ENU horizontal): position, velocity, acceleration.
    void meanPath(double t, Eigen::Vector2d& p, Eigen::Vector2d& v, Eigen::Vector2d& a) const;
    /// Displacement of the mean path from the bout's start position, its velocity and its
    /// acceleration, when each step's mean velocity (its length over its duration) is
    /// smoothed by a raised-cosine kernel of half-width h (GaitSettings::pathSmoothing_s):
    /// the walker starts moving h before the first step and comes to rest h after the last.
    void smoothDisplacement(double t, double h, Eigen::Vector2d& d, Eigen::Vector2d& v,
                            Eigen::Vector2d& a) const;
    /// Gait signals at t (zero far from the bout).
    GaitSample gait(double t, const GaitSettings& g, double rate_hz) const;
    const Eigen::Vector2d& knotPosition(int k) const { return knotP_[static_cast<std::size_t>(k)]; }

  private:
    void finalizeKnots(const Eigen::Vector2d& startPos, const std::vector<double>& directions);
    double envelope(double phi) const;

    std::vector<double> knotT_;                   // N+1 knot times
    std::vector<double> slope_;                   // N+1 phase rates [1/s]
    std::vector<Eigen::Vector2d> knotP_, knotV_;  // N+1 mean-path positions and velocities
};

template <class AzimuthFn>
void Bout::finalize(const Eigen::Vector2d& startPos, AzimuthFn azimuthAt) {
    std::vector<double> directions;
    directions.reserve(steps.size());
    for (const auto& s : steps)
        directions.push_back(azimuthAt(s.start_s + 0.5 * s.duration_s) + motionOffset(s.type));
    finalizeKnots(startPos, directions);
}

}  // namespace pednav::sim::detail
