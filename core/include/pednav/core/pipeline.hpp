// The whole processing pipeline over a recording, as one call (issue 6).
//
// runPipeline() is what the review window shows and what a batch tool can
// write: the recording on a uniform time base (resampled once when needed),
// the walking-frame acceleration traces the step detector saw (filtered and
// raw), the steps with their evidence, and, when the recording has a
// magnetometer or a gyro, the heading traces (compass, gyro and fused
// azimuths, the field quantities of the disturbance tests, each test's flag
// as intervals, the bias-update instants) and the dead-reckoned trajectories.
//
// The steps are exactly detectSteps() over the same input and the heading is
// exactly computeHeading() over those steps (same trajectories, track and
// scores as `pednav-cli process`); the per-sample traces come from a second
// HeadingEstimator pass run on another thread. Pure C++17, no Qt.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "pednav/core/heading.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"

namespace pednav {

/// Everything runPipeline() needs besides the recording.
struct PipelineSettings {
    StepSettings steps;
    HeadingSettings heading;
    bool runHeading = true;  ///< false: steps only (no azimuths, no trajectories)
    /// Mounting from the recording's metadata (Auto when it states none), as
    /// `pednav-cli process` does; false: steps.mounting as given.
    bool mountingFromRecording = true;
    /// Walker height and declination from the recording's metadata when stated.
    bool useRecordingHints = true;
    /// The magnetometer correction comes from a calibration profile: the
    /// recording's own hints (simulator hard iron and scale) are not applied.
    bool calibrationFromProfile = false;
};

/// The six disturbance tests of pns-method.md §10, in lane order.
enum class DisturbanceTest { Norm = 0, NormStd, HnormStd, Azimuth, Rate, Dip };
constexpr int kDisturbanceTests = 6;
const char* disturbanceTestName(DisturbanceTest t);  ///< "norm", "norm_std", ...

/// One interval during which a test's flag was raised (closed: [start, end]).
struct FlagInterval {
    DisturbanceTest test = DisturbanceTest::Norm;
    double start_s = 0.0;
    double end_s = 0.0;
};

/// A point of a trajectory, metres from the start (east, north).
struct TrackXY {
    std::vector<double> east_m, north_m;
    std::size_t size() const { return east_m.size(); }
};

struct ProcessResult {
    // Input as processed.
    double rate_hz = 0.0;
    bool resampled = false;
    std::size_t samples = 0;
    double duration_s = 0.0;
    std::vector<double> time_s;  ///< processing time base (uniform), input clock

    // Walking frame (§2-3). The filtered traces are delayed by the low-pass;
    // filteredTime_s = time_s − filterDelay_s puts them on the step clock.
    std::vector<double> filteredTime_s;
    std::vector<double> frontal_ms2, lateral_ms2, vertical_ms2;           ///< filtered, dynamic
    std::vector<double> rawFrontal_ms2, rawLateral_ms2, rawVertical_ms2;  ///< unfiltered, dynamic
    double filterDelay_s = 0.0;
    Eigen::Vector3d frontal_sensor = Eigen::Vector3d::UnitX();
    Mounting mounting = Mounting::PlusX;  ///< as used (Auto: learnt)

    // Steps (§5-9), in time order.
    std::vector<Step> steps;
    std::array<std::size_t, 5> stepCounts{};  ///< per StepType
    double distance_m = 0.0;
    /// Steps dropped as the unit being handled, and the threshold in use
    /// (StepSettings::handlingTiltChange_deg)
    std::size_t handlingDropped = 0;
    double handlingTiltChange_deg = 0.0;
    /// The configured mounting against the walk's own frontal axis (not checked for Auto)
    MountingCheck mountingCheck;
    /// recordingWarnings() of the recording (a unit on a foot, a unit turned by hand), then
    /// headingReferenceWarning() (no still second before the walk)
    std::vector<std::string> recordingWarnings;

    // Heading (§10-13); empty when !hasHeading.
    bool hasHeading = false, hasCompass = false, hasGyro = false;
    FusionMethod fusion = FusionMethod::Exponential;
    /// Azimuths [°], unwrapped and continuous (display them modulo 360); the
    /// compass and gyro traces are put on the fused trace's turn. NaN before
    /// the reference period ends or when the source is missing.
    std::vector<double> fused_deg, compass_deg, gyro_deg;
    /// Field quantities of the tests (field unit; norm and dip averaged as the tests see them).
    std::vector<double> magNorm, magHnorm, magNormStd, magHnormStd;
    double referenceNorm = 0.0, referenceDip_deg = 0.0;
    double referenceHnorm = 0.0;  ///< horizontal norm of the reference field
    /// Thresholds of tests 2 and 3 in the field unit (for the plots).
    double normStdThreshold = 0.0, hnormStdThreshold = 0.0;
    std::vector<FlagInterval> flags;               ///< every test's raised intervals, by start time
    std::vector<FlagInterval> disturbedIntervals;  ///< the overall "disturbed" output (held)
    std::vector<double> biasUpdates_s;  ///< instants of a fusion update (cell C / D-reset)
    double initialised_s = 0.0;         ///< end of the reference period

    /// The authoritative heading result (computeHeading): per-step poses,
    /// the 10 Hz track with interpolated positions, scores against truth.
    HeadingResult heading;
    /// Trajectories, one point per step plus the origin first (size = steps + 1):
    /// [0] fused, [1] compass-only, [2] gyro-only (empty when unavailable).
    std::array<TrackXY, kAzimuthSources> trajectories;
    /// Ground truth positions as east/north [m] relative to the first one (empty without truth).
    TrackXY truthTrack;

    /// Position along the fused (or given) trajectory at time t, from the
    /// track (interpolated inside steps). False when there is none.
    bool positionAt(double t, AzimuthSource src, double& east_m, double& north_m) const;
    /// Index of the step containing t (or the nearest one within `slack_s`), or -1.
    int stepAt(double t, double slack_s = 0.0) const;
};

class PipelineCancelled : public std::runtime_error {
  public:
    PipelineCancelled() : std::runtime_error("processing cancelled") {}
};

/// Progress in [0, 1]; return false to cancel (runPipeline then throws PipelineCancelled).
using PipelineProgress = std::function<bool(double fraction)>;

/// Runs the whole pipeline. Throws std::invalid_argument for a recording it
/// cannot process (no 3-axis acceleration, fewer than two samples).
ProcessResult runPipeline(const Recording& rec, const PipelineSettings& settings = {},
                          const PipelineProgress& progress = {});

/// The settings runPipeline() actually uses after the recording's hints.
PipelineSettings effectiveSettings(const Recording& rec, const PipelineSettings& settings);

/// The steps CSV of `pednav-cli process` (docs/cli.md): the step, its evidence
/// and, from `heading` (same order as `steps`), the fused azimuth and position;
/// those three cells are empty without a heading or where it is undefined.
std::string formatStepsCsv(const std::vector<Step>& steps, const HeadingResult* heading = nullptr);

}  // namespace pednav
