// The walk part of the start-of-walk calibration (issue 5, pns-method.md §2, §9, §14):
// the frontal axis and the step-length factors, from the same calibration walk
// as the compass, written into the unit's profile.
#pragma once

#include <optional>
#include <string>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/calibration/step_length.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"

namespace pednav::calibration {

struct WalkCalibrationSettings {
    /// Length of the calibration walk [m] when the operator knows it; otherwise
    /// the recording's ground-truth track is used when it has one, else the
    /// walker's height.
    std::optional<double> knownLength_m;
    /// Walker height [m] for the height rule; default: the recording's subject
    /// height, else 1.75 m (documented default).
    std::optional<double> height_m;
    double defaultHeight_m = 1.75;
    /// The mounting found on the walk is written only when its sign confidence
    /// reaches this (0..1, default 0.3) and it lies within maxAngleToAxis_deg
    /// of a sensor axis (default 30°).
    double minSignConfidence = 0.3;
    double maxAngleToAxis_deg = 30.0;
    StepLengthSettings stepLength;
    StepSettings steps;  ///< detector settings (mounting: the one found, or the recording's)
};

struct WalkCalibration {
    MountingEstimate mounting;
    bool mountingAccepted = false;  ///< confident enough to go into the profile
    StepLengthFactors factors;
    std::size_t steps = 0;     ///< steps detected on the walk
    double length_m = 0.0;     ///< known length used (0 for the height rule)
    std::string lengthSource;  ///< "option", "truth", "height"
};

/// Detects the steps of the calibration walk and derives the mounting and the
/// step-length factors. `compass` gives the levelling (R_level_sensor).
WalkCalibration calibrateWalk(const Recording& rec, const CalibrationResult& compass,
                              const WalkCalibrationSettings& settings = {});

/// Writes the walk calibration into `profile` (step_k and per-type factors;
/// mounting when accepted).
void applyWalkCalibration(const WalkCalibration& walk, Profile& profile);

/// Length of the ground-truth track of `rec` [m] (0 without local positions).
double truthTrackLength_m(const Recording& rec);

}  // namespace pednav::calibration
