// Step-length factors and mounting from the calibration walk (issue 5,
// pns-method.md §2, §9). Pure C++17 + Eigen, no Qt.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"

namespace pednav::calibration {

/// One detected step: its type and the range of the vertical acceleration
/// over the step, a_max − a_min [m/s²] (§9).
struct StepAmplitude {
    StepType type = StepType::Forward;
    double verticalRange_mps2 = 0.0;
    /// the detector's factor on this step's length besides K (StepEvidence::lengthWeight:
    /// the bout-edge and turn factors; else 1)
    double lengthWeight = 1.0;
};

/// L = K_type · (a_max − a_min)^(1/4) (§9), K in m / (m/s²)^(1/4).
struct StepLengthFactors {
    double forwardK = 0.0;
    double backwardK = 0.0;
    double lateralK = 0.0;
    std::string source;  ///< "walk", "walks", "height"
    double factor(StepType t) const;
    double length_m(const StepAmplitude& s) const;
};

struct StepLengthSettings {
    /// Backward and lateral factors relative to the forward one when they are not
    /// separately observable (§9: shorter than forward). Defaults 0.75 and 0.6.
    double backwardRatio = 0.75;
    double lateralRatio = 0.6;
    /// Forward step length as a share of the walker's height (default 0.415, the
    /// usual anthropometric rule "step length ≈ 0.415 × height").
    double heightRatio = 0.415;
    /// Vertical acceleration range of a normal-pace forward step used with the
    /// height rule when no amplitude is known (default 5 m/s²).
    double referenceRange_mps2 = 5.0;
};

/// A walk of known length and the steps detected on it.
struct KnownWalk {
    std::vector<StepAmplitude> steps;
    double length_m = 0.0;
};

/// K from one walk of known length: L = K·Σ ratio(type_i)·range_i^(1/4).
/// Throws std::invalid_argument for no steps or a non-positive length.
StepLengthFactors fitStepFactors(const KnownWalk& walk, const StepLengthSettings& s = {});
/// Per-type factors from several walks (least squares on the per-type sums) when
/// the walks separate the types (design well conditioned), else the ratio model
/// on all walks together.
StepLengthFactors fitStepFactors(const std::vector<KnownWalk>& walks,
                                 const StepLengthSettings& s = {});
/// From the walker's height: K = heightRatio·h / range^(1/4), range the median
/// forward-step range of the walk when given (> 0), else referenceRange_mps2.
StepLengthFactors factorsFromHeight(double height_m, double medianRange_mps2 = 0.0,
                                    const StepLengthSettings& s = {});

/// The frontal axis from the calibration walk (§2): principal direction of the
/// horizontal (levelled, mean-removed) acceleration. The principal direction
/// has a sign ambiguity of 180°; the sign is chosen so that the frontal
/// acceleration leads the vertical one (§6: for forward steps the frontal
/// maximum comes just before the vertical maximum): the antisymmetric part of
/// their cross-correlation over lags of ±lagMax_s. signConfidence in [0, 1]
/// (near 0: undecided, check the mounting by hand).
struct MountingEstimate {
    bool ok = false;
    double frontalAngle_deg = 0.0;  ///< in the level frame, from level x towards level y
    Eigen::Vector3d frontal_sensor = Eigen::Vector3d::UnitX();  ///< unit vector, sensor frame
    Mounting nearestAxis = Mounting::PlusX;
    double angleToAxis_deg = 0.0;  ///< between frontal_sensor and nearestAxis
    double anisotropy = 1.0;       ///< λ_max / λ_min of the horizontal covariance
    double signConfidence = 0.0;
};
MountingEstimate estimateMounting(const std::vector<double>& time_s,
                                  const std::vector<Eigen::Vector3d>& acc_mps2,
                                  const Eigen::Matrix3d& R_level_sensor, double lagMax_s = 0.25);

}  // namespace pednav::calibration
