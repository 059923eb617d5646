// Heading: compass, gyro and fused azimuths, disturbance flags and the
// dead-reckoned trajectories (pns-method.md §9-13). Pure C++17 + Eigen.
//
// Frames (§2): sensor frame as recorded; the levelled frame has z up (the up
// vector up_sensor is the gravity direction, tracked by the 3-axis gyro when
// there is one, else the 0.1 Hz low-pass of the acceleration); the walking
// frame's x axis is the frontal axis projected on the horizontal, y = z × x
// (left). The azimuth of the body is the azimuth of the frontal axis,
// clockwise from north: ψ = atan2(B·y, B·x) + declination for the compass,
// ψ̇ = −ω·up for the gyro. Degrees at the interfaces, radians inside.
//
// HeadingEstimator is the streaming pipeline (one sample at a time, bounded
// memory); computeHeading() runs it over a recording with its steps (batch).
#pragma once

#include <functional>
#include <stdexcept>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "pednav/core/disturbance.hpp"
#include "pednav/core/fusion.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"
#include "pednav/core/trajectory.hpp"

namespace pednav {

/// All heading settings (docs/heading.md). Defaults are PedNav choices.
struct HeadingSettings {
    FusionMethod fusion = FusionMethod::Exponential;  ///< §12 (default) or §13
    double declination_deg = 0.0;                     ///< true = magnetic + declination [°]
    /// Frontal axis in the sensor frame (mounting, §2); the CLI passes the
    /// step detector's (possibly learnt) axis.
    Eigen::Vector3d frontal_sensor = Eigen::Vector3d::UnitX();

    // §14 compass calibration: calibrated = magMatrix · (raw − magOffset), sensor frame.
    Eigen::Vector3d magOffset = Eigen::Vector3d::Zero();
    Eigen::Matrix3d magMatrix = Eigen::Matrix3d::Identity();

    // §10 references: from calibration when given, else from the first still seconds.
    double referenceNorm = 0.0;              ///< field unit; ≤ 0: from the still seconds
    double referenceDip_deg = std::nan("");  ///< NaN: from the still seconds
    std::optional<double> gyroBias_dps;      ///< vertical bias at the start; none: still seconds
    /// The reference (still) period at the start lasts until motion, at most this [s].
    double referenceWindow_s = 10.0;
    double minReference_s = 0.5;  ///< the reference period lasts at least this [s]
    double stillAccTolerance_ms2 =
        0.8;  ///< motion ends the reference period: ||a| − g| above this [m/s²]
    /// (addition) motion also ends it when the angular rate differs from its mean so far by
    /// more than this (norm of the 3 axes, or the single gyro); ≤ 0: off [°/s]
    double stillGyroTolerance_dps = 20.0;
    /// (addition) when motion ends the reference period, its last this many seconds are left
    /// out of it: a walker's trunk starts to turn and lean before its acceleration shows the
    /// first step. Kept only when at least minReference_s remains; 0: off [s]
    double referenceMotionMargin_s = 0.5;
    /// (addition) within the first referenceSearch_s of a recording, motion that ends a still
    /// stretch shorter than this (its margin left out) starts the reference period again:
    /// a unit still being put on, a walker settling, are not its reference [s]
    double referenceMinStill_s = 1.0;
    double referenceSearch_s = 5.0;  ///< [s] 0: the first stretch is the reference
    /// bridgeGap(): the standard deviation of the turn a silence may hide; the filters take
    /// the next agreeing compass for the azimuth, not for bias [°] (default 30)
    double bridgeTurnSigma_deg = 30.0;

    // levelling (§2)
    double gravityCutoff_hz = 0.1;  ///< low-pass giving the up vector without a 3-axis gyro [Hz]
    bool gyroLevelling = true;      ///< 3-axis gyro: track the up vector with the gyro
    double tiltCorrection_s = 5.0;  ///< time constant pulling the gyro up vector to gravity [s]
    /// The pull to gravity pauses while the 0.5 s mean azimuth rate exceeds this: in
    /// turns the centripetal acceleration tilts the accelerometer's vertical, and
    /// with a dip of 60-70° each degree of tilt error costs ~2° of compass [°/s].
    double tiltTurnGate_dps = 15.0;
    /// Time constant of the smoothed turn rate that tiltTurnGate_dps is
    /// compared with [s] (default 0.5 s).
    double turnRateSmoothing_s = 0.5;

    /// Heading epoch rate (docs/heading.md §Heading epochs): every round(rate /
    /// compassRate_hz)-th sample the pull of the up vector to gravity (with the mean
    /// specific force since the last epoch), the filter prediction over that interval and
    /// the magnetometer side (levelled field, compass azimuth, disturbance tests, fusion
    /// decision) run; at every sample the gyro propagates the up vector and the azimuth
    /// rate is integrated. Between two epochs the flags and filter states are held and the
    /// three azimuths follow the integrated gyro from their last value. ≤ 0 or above the
    /// sample rate: every sample [Hz] (default 25: the PNS method was tuned at 30 Hz,
    /// magnetometers often run at 10-75 Hz).
    double compassRate_hz = 25.0;

    DisturbanceSettings disturbance;
    ExponentialFusionSettings exponential;
    KalmanFusionSettings kalman;

    // batch
    double processingRate_hz = 100.0;  ///< non-uniform input is resampled to this rate [Hz]
    double maxGap_s = 0.1;             ///< resampling: longer source intervals are gaps [s]
    double trackRate_hz = 10.0;        ///< rows of the track per second
    double stepHistory_s = 30.0;       ///< azimuth history kept for late steps [s]
    /// Evaluation against truth disturbances only: truth-clean samples closer than
    /// this to a truth disturbance interval count neither as detections nor as false
    /// alarms (the 1 s windows, the 0.25 s means and the 0.5 s hold straddle the
    /// edges, and a field just under the truth threshold still deflects the compass) [s].
    double evaluationMargin_s = 1.0;
};

/// One sample in.
struct HeadingInput {
    double time_s = 0.0;
    Eigen::Vector3d acc_sensor = Eigen::Vector3d::Zero();  ///< specific force [m/s²]
    int gyroAxes = 0;  ///< 0: none, 1: vertical gyro about sensor z (gyro_sensor.z()), 3: 3-axis
    Eigen::Vector3d gyro_sensor = Eigen::Vector3d::Zero();  ///< [rad/s]
    bool hasMag = false;
    Eigen::Vector3d mag_sensor = Eigen::Vector3d::Zero();  ///< raw field (any unit)
};

/// One sample out: the three azimuths, the flags and the internal states.
struct HeadingSample {
    double time_s = 0.0;
    bool initialised = false;  ///< the reference period has ended
    /// Tilt-compensated compass azimuth (NaN: no magnetometer). Between two heading
    /// updates (HeadingSettings::compassRate_hz): the last one plus the gyro turn since.
    double compass_rad = NAN;
    double gyro_rad = NAN;   ///< gyro-only azimuth: integrated from the start, initial bias only
    double fused_rad = NAN;  ///< fused azimuth (compass alone without gyro, gyro alone without mag)
    bool compassUpdated = false;  ///< the magnetometer side ran at this sample (compassRate_hz)
    /// A heading epoch ran at this sample (every compassRate_hz; every sample before the
    /// reference period ends): the states are new, not extrapolated from the last epoch.
    bool epoch = false;
    DisturbanceFlags flags;  ///< held between two heading updates
    bool disturbed = false;  ///< any flag
    FusionOutput fusion;
    DisturbanceState disturbance;
    Eigen::Vector3d up_sensor = Eigen::Vector3d::UnitZ();
};

/// The reference period as it ended (docs/heading.md, "Reference period").
struct HeadingReference {
    bool ended = false;       ///< false: the input ended first
    bool motionSeen = false;  ///< the motion tests fired during the period (ended or not)
    /// A still stretch; false: motion ended it, once the search was over, with less than
    /// minReference_s before its margin and no longer stretch given up by the search.
    /// Meaningful when `ended`.
    bool still = false;
    double start_s = NAN, end_s = NAN;  ///< first and last sample it averaged
    double gyroBias_dps = NAN;  ///< vertical gyro bias the heading starts with (NaN: no gyro)
};

/// The streaming heading pipeline.
class HeadingEstimator {
  public:
    explicit HeadingEstimator(const HeadingSettings& settings = {});
    ~HeadingEstimator();
    HeadingEstimator(HeadingEstimator&&) noexcept;
    HeadingEstimator& operator=(HeadingEstimator&&) noexcept;
    void reset();
    /// The input stopped and resumes with the next sample (a live link's silence): nothing is
    /// integrated over the silence, the azimuths and the gyro bias are held, the filter's
    /// uncertainty grows over it and the disturbance tests' windows start again. Before the
    /// reference period has ended: reset().
    void bridgeGap();
    /// One sample (any rate; dt from the time stamps): advance() then extrapolate().
    const HeadingSample& update(const HeadingInput& in);
    /// One sample without the azimuths between two epochs: at an epoch (sample().epoch)
    /// the sample is complete; between two epochs its flags and filter states are
    /// complete but its three azimuths are still those of the last epoch until
    /// extrapolate() is called. For callers that need the azimuths only at some samples
    /// (the batch: at the epochs and the track rows).
    const HeadingSample& advance(const HeadingInput& in);
    /// Brings the last sample's azimuths from the last epoch to that sample along the
    /// integrated gyro (docs/heading.md §Heading epochs); no-op at an epoch or when done.
    const HeadingSample& extrapolate();
    const HeadingSample& sample() const;
    const HeadingSettings& settings() const;
    const AzimuthFilter* filter() const;
    double referenceNorm() const;
    double referenceDip_deg() const;
    const HeadingReference& reference() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> d_;
};

/// A row of the track (one per 1/trackRate_hz).
struct TrackPoint {
    double time_s = 0.0;
    double azimuth_deg[kAzimuthSources] = {NAN, NAN, NAN};  ///< fused, compass, gyro, [0, 360)
    double east_m[kAzimuthSources] = {NAN, NAN, NAN};
    double north_m[kAzimuthSources] = {NAN, NAN, NAN};
    double sigma_deg = NAN;
    DisturbanceFlags flags;
    bool disturbed = false;
    FusionCell cell = FusionCell::Initialising;
    bool warning = false;
};

/// Scores against ground truth (simulator: truth positions and disturbances).
struct HeadingEvaluation {
    bool hasPositions = false;
    double distance_m = 0.0;  ///< truth path length
    double endError_m[kAzimuthSources] = {NAN, NAN, NAN};
    double meanError_m[kAzimuthSources] = {NAN, NAN, NAN};  ///< at step ends
    bool hasDisturbances = false;
    double detected_pct = NAN;    ///< disturbed truth time flagged
    double falseAlarm_pct = NAN;  ///< undisturbed truth time (beyond evaluationMargin_s) flagged
    double azimuthRms_deg[kAzimuthSources] = {NAN, NAN, NAN};  ///< vs truth azimuths
};

struct HeadingResult {
    FusionMethod fusion = FusionMethod::Exponential;
    bool hasCompass = false, hasGyro = false;
    double rate_hz = 0.0;
    bool resampled = false;
    std::vector<TrackPoint> track;
    std::vector<StepPose> steps;  ///< same order as the input steps
    double end_east_m[kAzimuthSources] = {0, 0, 0};
    double end_north_m[kAzimuthSources] = {0, 0, 0};
    double distance_m = 0.0;         ///< sum of step lengths
    double disturbedFraction = 0.0;  ///< samples flagged after the reference period
    std::size_t updates = 0, warnings = 0;
    std::size_t cellCount[8] = {0, 0, 0, 0, 0, 0, 0, 0};  ///< samples per FusionCell
    double referenceNorm = 0.0, referenceDip_deg = NAN;
    HeadingReference reference;
    HeadingEvaluation evaluation;
};

/// Batch: resamples when the time base is not uniform, runs HeadingEstimator
/// sample by sample and builds the three trajectories from `steps` (each step
/// enters once the estimator has passed its end, as it would live).
/// Called with every processed sample (its index in the processed, uniform
/// recording, its time and the estimator's output); return false to cancel.
using HeadingObserver =
    std::function<bool(std::size_t index, double time_s, const HeadingSample& sample)>;

/// Thrown by computeHeading when its observer asks to cancel.
class HeadingCancelled : public std::runtime_error {
  public:
    HeadingCancelled() : std::runtime_error("heading computation cancelled") {}
};

HeadingResult computeHeading(const Recording& rec, const std::vector<Step>& steps,
                             const HeadingSettings& settings = {},
                             const HeadingObserver& observer = {});

/// The track CSV (docs/heading.md): header then one row per track point;
/// empty cells where a quantity cannot be computed.
std::string formatTrackCsv(const HeadingResult& r);

/// The summary.json members of the heading (without the outer braces):
/// "heading_fusion", "end_fused", "end_compass", "end_gyro", "disturbed_fraction", ...
/// and, with ground truth, "heading_errors".
std::string headingSummaryJsonMembers(const HeadingResult& r, const std::string& indent = "  ");

/// What to know before trusting the heading's start, or "": no still second before the walk
/// (HeadingReference::still false), or no reference period at all (a still input shorter
/// than referenceWindow_s). Needs a gyro or a magnetometer.
std::string headingReferenceWarning(const HeadingResult& r,
                                    const HeadingSettings& settings = HeadingSettings{});

/// Settings from a recording's metadata where known (simulator: declination).
/// Throws std::invalid_argument naming the header key when a hint is malformed.
/// `magnetometer` false: a calibration profile is in charge of the field
/// correction, so the simulator's hard iron and scale are not applied.
void applyRecordingHints(const Recording& rec, HeadingSettings& s, bool magnetometer = true);

}  // namespace pednav
