// Start-of-walk calibration with quality verdicts (issue 5, pns-method.md §2,
// §10, §11, §14). Pure C++17 + Eigen, no Qt.
//
// A Calibrator takes samples one at a time (live link) or all at once (a
// recording), refits the compass model every `refitEvery` samples or on
// demand, and reports with every result the quality an operator needs to
// trust it: residual of the calibrated norm, azimuth (or sphere) coverage,
// field strength and dip, the heading error the residual implies, the
// condition of the fit, and a good / marginal / bad verdict with reasons that
// does not flicker while data streams in (hysteresis). The same walk gives the
// starting gyro bias and its standard error (§11-12) and the reference norm
// and dip for the disturbance tests (§10).
//
// Frames (§2): sensor frame as recorded; level frame: z up, x the horizontal
// projection of the walk's reference axis (sensor x, or sensor y when x is near the
// vertical: levelReferenceAxis), y = z × x. R_level_sensor maps sensor
// vectors into the level frame. Azimuth ψ of that reference axis: clockwise from
// magnetic north, ψ = atan2(h_y, h_x) with h the levelled field (y left).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "pednav/calibration/compass_fit.hpp"
#include "pednav/core/recording.hpp"

namespace pednav::calibration {

/// One time step of the calibration walk. Absent values are NaN.
struct ImuSample {
    double time_s = 0.0;
    Eigen::Vector3d acc_mps2 = Eigen::Vector3d::Constant(NAN);  ///< specific force, sensor frame
    /// Angular rate, sensor frame [rad/s]. For a single vertical gyro put its rate in z
    /// and set gyroVerticalOnly.
    Eigen::Vector3d gyro_rps = Eigen::Vector3d::Constant(NAN);
    bool gyroVerticalOnly = false;
    Eigen::Vector3d mag = Eigen::Vector3d::Constant(NAN);  ///< magnetic field, sensor frame (µT)
};

enum class Verdict { Good, Marginal, Bad };
const char* verdictName(Verdict v);  ///< "good", "marginal", "bad"
std::optional<Verdict> verdictFromName(const std::string& name);

/// How the 2-D models level the field samples (pns-method.md §2, §14).
enum class Levelling {
    /// One tilt for the whole recording: a unit worn on the trunk has a constant tilt, and
    /// the stand-still or mean tilt is free of the step accelerations.
    Walk,
    /// Each sample by its own gravity, low-passed at eachSampleLowPass_hz: a unit turned by
    /// hand, whose tilt wanders.
    EachSample,
    /// calibrateRecording() fits both and keeps the one whose residual (beyond the sway when
    /// there is a 3-axis gyro) is lower; the incremental Calibrator levels as Walk. 2-D models
    /// only (the ellipsoid levels as Walk).
    Auto,
};
const char* levellingName(Levelling l);  ///< "walk", "each-sample", "auto"
std::optional<Levelling> levellingFromName(const std::string& name);

struct CalibrationSettings {
    CompassModel model = CompassModel::Ellipse2DRotated;  ///< (default) rotated ellipse
    FitSettings fit;
    bool magUnitIsMicroTesla = true;  ///< the plausible-norm test applies only in µT (default true)

    // Levelling (§2).
    double gravityLowPass_hz = 0.1;  ///< low-pass of the accelerometer for gravity (default 0.1 Hz)
    /// Take the tilt from the stand-still periods when there are at least this many
    /// seconds of them (their mean acceleration is gravity, free of the centripetal
    /// acceleration of a walked circle); otherwise the low-passed gravity (default 1 s).
    double minStillForTilt_s = 1.0;

    /// Levelling of the 2-D fit and its metrics (default Auto: the walk's one tilt or each
    /// sample's own, whichever leaves the lower residual; measured in
    /// docs/validation-calibration.md). The profile always stores the walk's levelling.
    Levelling levelling = Levelling::Auto;
    /// Low-pass of the accelerometer for each sample's own gravity (Levelling::EachSample;
    /// default 1 Hz: the wobble of a hand-turned unit, not its turning).
    double eachSampleLowPass_hz = 1.0;
    /// 2-D models with a 3-axis gyro: the trunk's sway at each step tilts the unit by
    /// 1-2° about the one levelling of the walk, which moves that much of the vertical
    /// field into the levelled horizontal field. The gyro measures the sway (its rotation
    /// about the horizontal axes, minus its centred mean over this window); the part of
    /// the fit's residual it explains is removed before the verdict
    /// (CalibrationResult::swayFreeResidualPct). 0: off [s] (default 2 s).
    double swayWindow_s = 2.0;
    /// The sway's regression coefficient is the vertical field; above this × the horizontal
    /// norm (a dip of 80.5° for 6) it is not one, and the verdict reads the whole residual
    /// (default 6).
    double swayMaxVerticalRatio = 6.0;

    // Axis check (a 3-axis gyro against the calibrated field; gyroFieldAgreement).
    /// The check needs the field to have turned this far in the sensor frame
    /// (GyroFieldAgreement::rotationSeen_deg; default 120°: a turn about the vertical turns
    /// a field 27° from the vertical by 0.45 of the turn, one walked circle by 146-172°).
    double agreementMinRotation_deg = 120.0;
    /// Warn when the gyro with some axes reversed agrees at least this well with the field's
    /// rotation (correlation; default 0.8) ...
    double agreementReversedAtLeast = 0.8;
    /// ... and at least this much better than the gyro as given (default 0.3).
    double agreementMargin = 0.3;
    /// Accelerometer check (ellipsoid model): needs this many quasi-static samples (default
    /// 200, counted after a stride beyond 20000 samples) whose "up" spreads at least
    /// agreementMinAttitude_deg from its mean (default 60°), and warns when the dip as given
    /// spreads by more than agreementDipWarnStd_deg (default 10°) and some reversal brings it
    /// below agreementDipRatio (default 0.4) of that (latched in live use: cleared below half
    /// of the spread limit or above 1.5 × the ratio).
    std::size_t agreementMinStillSamples = 200;
    double agreementMinAttitude_deg = 60.0;
    double agreementDipWarnStd_deg = 10.0;
    double agreementDipRatio = 0.4;
    /// Low-pass of the field and the rate before the comparison (default 0.3 Hz: below a
    /// walker's sway, which the 2-D check does not model; a walked circle then agrees at
    /// 0.92-0.97, 0.55-0.75 at 2 Hz).
    double agreementLowPass_hz = 0.3;

    // Incremental use.
    std::size_t refitEvery =
        50;  ///< samples between automatic refits, 0: on demand only (default 50)
    /// ... and at least this fraction of the samples received (default 0.01, clamped to
    /// [0, 0.5]: a refit costs O(samples), so a long live feed refits less often, every 6 s
    /// after 10 minutes at 100 Hz, and costs O(n / fraction) in all instead of O(n²)).
    double refitGrowthFraction = 0.01;
    std::size_t maxFitSamples =
        6000;  ///< larger sets are thinned evenly for the fit (default 6000)

    // Coverage.
    double sectorWidth_deg = 10.0;  ///< azimuth sector width for the 2-D coverage (default 10°)
    int sphereBands = 8;       ///< equal-area latitude bands for the sphere coverage (default 8)
    int sphereSectors = 16;    ///< longitude sectors per band (default 16: 128 bins)
    int minSamplesPerBin = 2;  ///< a bin counts as visited with this many inliers (default 2)

    // Verdict thresholds: good if every metric passes its good limit, bad if any
    // fails its bad limit, marginal otherwise.
    double goodCoverage_pct = 90.0;        ///< 2-D: share of sectors (default 90 %)
    double badCoverage_pct = 60.0;         ///< 2-D (default 60 %)
    double goodSphereCoverage_pct = 60.0;  ///< ellipsoid: share of sphere bins (default 60 %)
    double badSphereCoverage_pct = 30.0;   ///< ellipsoid (default 30 %)
    /// Std/mean of the calibrated norm (defaults 4 % and 8 %). On a walked circle the
    /// trunk sways by 1-2° at every step, which moves about sin(1.5°)·tan(63°) ≈ 5 % of
    /// the vertical field into the horizontal norm: a few percent are normal while
    /// walking; turning on the spot gives about 1-2 %.
    double goodResidual_pct = 4.0;
    double badResidual_pct = 8.0;
    /// Per-sample heading error implied by the residual (defaults 2.5° and 5°). The
    /// error of the calibration itself is far smaller (averaged over the samples).
    double goodHeadingError_deg = 2.5;
    double badHeadingError_deg = 5.0;
    double minFieldNorm_uT = 20.0;  ///< plausible Earth field (default 20 µT)
    double maxFieldNorm_uT = 70.0;  ///< (default 70 µT)
    /// 2-D models cannot observe the vertical hard iron, so their total norm is not a
    /// field strength: they test the horizontal norm instead (defaults 5-60 µT: 0-40 µT
    /// on Earth, times the unknown overall scale 0.7-1.3 of the sensor, plus margin).
    double minHorizontalNorm_uT = 5.0;
    double maxHorizontalNorm_uT = 60.0;
    double goodCondition = 100.0;  ///< condition of the normalised Jacobian (default 100)
    double badCondition = 1000.0;  ///< (default 1000)
    /// Hysteresis: an established verdict is only downgraded when a metric fails
    /// its limit relaxed by this fraction, and only upgraded after the better
    /// verdict held for `upgradeRefits` consecutive refits (defaults 0.1, 3).
    double hysteresisMargin = 0.1;
    int upgradeRefits = 3;

    // Stand-still detection (§11: gyro bias at rest).
    double stillWindow_s = 1.0;      ///< window of the stillness test (default 1 s)
    double stillAccStd_mps2 = 0.15;  ///< max std of |acc| over the window (default 0.15 m/s²)
    double stillGyroStd_rps =
        0.02;  ///< max std of each gyro axis over the window (default 0.02 rad/s)
    double stillGyroMax_rps = 0.1;  ///< max |mean rate| over the window (default 0.1 rad/s)
    /// Max std of each magnetometer axis over the window, relative to |m| (default 3 %):
    /// a slow, steady turn keeps the gyro and the accelerometer steady, not the field.
    double stillMagStdRel = 0.03;
    /// Samples with ||acc| − g| below this are quasi-static: used for the dip of a tumbled
    /// unit (default 0.5 m/s²).
    double quasiStatic_mps2 = 0.5;
};

/// How well a 3-axis gyro agrees with the rotation of the calibrated field in the sensor
/// frame: a field fixed in the world turns in the sensor frame as db/dt = −ω × b, so the
/// correlation of db/dt with −ω × b is near 1 when the gyro's axes and signs are the
/// magnetometer's, and far from it when a gyro axis is reversed (a mapping's sign wrong).
/// The correlation is computed for the gyro as given and for each pattern of reversed axes.
struct GyroFieldAgreement {
    bool valid = false;  ///< enough rotation and samples for the check
    /// How far the field turned in the sensor frame [°], counted in steps of 5° (so that the
    /// magnetometer's noise adds nothing; the gyro's bias would).
    double rotationSeen_deg = 0.0;
    /// Correlation per sign pattern; index bit 0: gyro x reversed, bit 1: y, bit 2: z.
    std::array<double, 8> correlation{};
    int best = 0;  ///< the pattern that agrees best
};
/// The pattern's name: "" (as given), "x", "y", "xy", ..., "xyz".
std::string reversedAxesName(int pattern);

/// How well the accelerometer agrees with the calibrated field (ellipsoid model): a tumbled
/// unit's quasi-static samples see the field at one dip whatever the attitude, when both
/// sensors share their axes; a reversed accelerometer axis makes the dip swing with the
/// attitude. The spread is computed for the accelerometer as given and with each pattern of
/// reversed axes (reversing all three only flips the dip's sign: patterns come in pairs).
struct AccFieldAgreement {
    bool valid = false;               ///< enough quasi-static samples, spread over enough attitudes
    std::size_t samples = 0;          ///< quasi-static samples used
    double attitudeSpread_deg = 0.0;  ///< largest angle of their "up" from its mean
    /// Standard deviation of the dip [°] per pattern; index bit 0: acc x reversed, 1: y, 2: z.
    std::array<double, 8> dipStd_deg{};
    /// The candidate with the smallest spread: 0 (as given) or a single reversed axis (1: x,
    /// 2: y, 4: z; reversing the other two as well gives the same spread); 0 within 0.5°.
    int best = 0;
    /// A single reversed axis other than best whose spread is within 0.5° of best's (the
    /// motion did not tell them apart), else 0.
    int alsoPossible = 0;
};

/// A gyro bias estimate [rad/s] about the vertical, with its standard error.
struct GyroBiasEstimate {
    bool valid = false;
    double bias_rps = 0.0;
    double sigma_rps = 0.0;
    double duration_s = 0.0;  ///< data used
};

struct CalibrationResult {
    bool valid = false;  ///< a fit exists
    CompassModel model = CompassModel::Ellipse2DRotated;
    NormFit fit;  ///< in the fit frame (level frame for 2-D models)
    Eigen::Matrix3d R_level_sensor = Eigen::Matrix3d::Identity();  ///< levelling used
    double tilt_deg = 0.0;       ///< angle between sensor z and the vertical
    bool tiltFromStill = false;  ///< tilt from stand-still periods (else low-passed gravity)
    Levelling levelling = Levelling::Walk;  ///< the levelling used (Walk or EachSample)
    /// With Levelling::Auto: the residual the other levelling left (the figure compared:
    /// beyond the sway when measured) [%]; NaN otherwise.
    double otherLevellingResidualPct = NAN;
    /// The calibration in the sensor frame (profile form): calibrated = matrix·(raw − offset).
    Eigen::Vector3d offset_sensor = Eigen::Vector3d::Zero();
    Eigen::Matrix3d matrix_sensor = Eigen::Matrix3d::Identity();

    // Quality (shown with every result).
    double fieldNorm = 0.0;       ///< mean |calibrated field| (reference norm, §10)
    double horizontalNorm = 0.0;  ///< mean horizontal norm
    double dip_deg = 0.0;         ///< inclination, positive down (reference dip, §10)
    double residualPct = 0.0;     ///< std/mean of the calibrated norm (horizontal for 2-D), inliers
    double residualAllPct = 0.0;  ///< the same over every sample
    /// residualPct without the part the gyro-measured sway explains (2-D models with a
    /// 3-axis gyro; NaN otherwise). The verdict and headingError_deg use it when finite.
    double swayFreeResidualPct = NAN;
    /// The regression coefficient of the residual on the sway: the vertical field the
    /// sway tilted into the horizontal plane (its magnitude should be near |B|·sin(dip))
    /// [field unit; NaN without the sway fit].
    double swayVerticalField = NAN;
    double coveragePct = 0.0;       ///< sectors (2-D) or sphere bins (ellipsoid) visited
    double headingError_deg = 0.0;  ///< heading error implied by the residual
    double condition = 0.0;
    std::size_t samples = 0, inliers = 0;
    std::vector<int> binCounts;         ///< inliers per sector (2-D: 36) or sphere bin
    Verdict verdict = Verdict::Bad;     ///< after hysteresis
    Verdict rawVerdict = Verdict::Bad;  ///< this refit alone
    std::vector<std::string> reasons;   ///< why not good (empty when good)

    // Gyro (§11-12).
    GyroBiasEstimate gyroWalk;   ///< gyro rate vs calibrated compass azimuth rate
    GyroBiasEstimate gyroStill;  ///< mean rate over stand-still periods
    GyroBiasEstimate gyroBias;   ///< inverse-variance combination of the two
    Eigen::Vector3d gyroStillXyz_rps = Eigen::Vector3d::Constant(NAN);  ///< 3-axis bias at rest
    double still_s = 0.0;  ///< total stand-still time found

    /// The gyro against the calibrated field (3-axis gyro only), and what it says.
    GyroFieldAgreement gyroAgreement;
    /// The accelerometer against the calibrated field (ellipsoid model).
    AccFieldAgreement accAgreement;
    /// Problems of the recording that do not change the verdict (e.g. a gyro axis that
    /// seems reversed), for the operator.
    std::vector<std::string> warnings;
};

class Calibrator {
  public:
    explicit Calibrator(CalibrationSettings settings = {});
    /// A calibrator fed `samples` in one batch and refitted once (refitEvery 0: no
    /// intermediate refits, no hysteresis history). With Levelling::Auto (2-D models) it is
    /// the one of the two levellings whose fit leaves the lower residual, the other's in
    /// result().otherLevellingResidualPct. calibrateSamples() returns its result; a view that
    /// goes on feeding samples keeps the calibrator.
    static Calibrator fitBatch(const std::vector<ImuSample>& samples,
                               const CalibrationSettings& settings);
    /// Whether `sinceRefit` new samples of `total` received call for a refit (refitEvery and
    /// refitGrowthFraction of `settings`).
    static bool refitDue(const CalibrationSettings& settings, std::size_t sinceRefit,
                         std::size_t total);

    /// Adds one sample; refits when `refitEvery` new samples arrived. Returns
    /// true when the result was refreshed.
    bool add(const ImuSample& sample);
    /// Adds many samples (one refit at the end at most per `refitEvery`).
    bool addBatch(const std::vector<ImuSample>& samples);
    /// Refits now on everything received.
    const CalibrationResult& refit();
    const CalibrationResult& result() const { return result_; }
    /// Incremented at every refit (for views polling the result).
    std::size_t revision() const { return revision_; }
    void reset();

    const CalibrationSettings& settings() const { return settings_; }
    std::size_t sampleCount() const { return samples_.size(); }
    const std::vector<ImuSample>& samples() const { return samples_; }
    /// The raw magnetometer samples rotated into the level frame of the last refit (each by
    /// levellingOfSample), those with a field only.
    std::vector<Eigen::Vector3d> levelledMag() const;
    /// The levelling of sample i in the last refit: the walk's (CalibrationResult::
    /// R_level_sensor) or, with Levelling::EachSample, the sample's own gravity's.
    Eigen::Matrix3d levellingOfSample(std::size_t i) const;

  private:
    /// levellingOfSample for a fit levelled `levelling` by the walk's `R_level_sensor`.
    Eigen::Matrix3d sampleLevelling(std::size_t i, Levelling levelling,
                                    const Eigen::Matrix3d& R_level_sensor) const;
    Verdict applyHysteresis(const CalibrationResult& r, std::vector<std::string>& reasons);

    CalibrationSettings settings_;
    std::vector<ImuSample> samples_;
    std::vector<Eigen::Vector3d> gravityLp_;  ///< low-passed acceleration per sample
    bool axisWarning_ = false;  ///< the gyro axis check's warning, latched across refits
    bool accWarning_ = false;   ///< the accelerometer axis check's, latched alike
    /// CalibrationSettings::swayWindow_s, kept as the samples arrive: the gyro's rotation
    /// since the first sample (trapezoid; a sample without a rate holds the last one), its
    /// prefix sums (one more entry), the samples without a rate, and whether any came from
    /// a single vertical gyro. The refit projects them on its horizontal plane.
    std::vector<Eigen::Vector3d> gyroAngle_, gyroAngleSum_{Eigen::Vector3d::Zero()};
    Eigen::Vector3d lastRate_ = Eigen::Vector3d::Zero();
    std::size_t gyroMissing_ = 0;
    bool gyroVerticalOnly_ = false;
    std::size_t sinceRefit_ = 0;
    std::size_t revision_ = 0;
    CalibrationResult result_;
    int upgradeCount_ = 0;
    bool haveVerdict_ = false;
};

/// How gyroFieldAgreement compares: the whole 3-D field (the ellipsoid model), or, with
/// R_level_sensor, only the field's horizontal part against the rate about the vertical (the
/// 2-D models, whose vertical component keeps the vertical hard iron they cannot observe).
struct AgreementFrame {
    std::optional<Eigen::Matrix3d> R_level_sensor;
    /// Gyro bias removed first [rad/s, sensor frame] (e.g. the stand-still one); NaN: none.
    Eigen::Vector3d gyroBias_rps = Eigen::Vector3d::Constant(NAN);
};

/// gyroFieldAgreement of `samples` (3-axis gyro, magnetometer) with the field calibrated as
/// matrix·(raw − offset): the correlation for each sign pattern, over the samples with both.
/// The best pattern is the one that reverses fewest axes among those within 0.03 of the top
/// correlation.
GyroFieldAgreement gyroFieldAgreement(const std::vector<ImuSample>& samples,
                                      const Eigen::Vector3d& offset, const Eigen::Matrix3d& matrix,
                                      const CalibrationSettings& settings,
                                      const AgreementFrame& frame = {});

/// accFieldAgreement of the quasi-static samples of `samples` (|acc| within
/// settings.quasiStatic_mps2 of g) with the field calibrated as matrix·(raw − offset).
AccFieldAgreement accFieldAgreement(const std::vector<ImuSample>& samples,
                                    const Eigen::Vector3d& offset, const Eigen::Matrix3d& matrix,
                                    const CalibrationSettings& settings);

/// Classifies quality metrics against the thresholds, relaxed by `relax` (0:
/// strict). Appends the reasons for anything short of good.
Verdict classify(const CalibrationResult& r, const CalibrationSettings& s, double relax,
                 std::vector<std::string>* reasons);

/// The samples of a recording (acc, gyro, mag channels; missing values NaN).
std::vector<ImuSample> samplesFromRecording(const Recording& rec);

/// Batch calibration of a whole recording (its samples, the magnetometer's unit).
CalibrationResult calibrateRecording(const Recording& rec, const CalibrationSettings& settings);
/// Batch calibration of samples; Levelling::Auto fits both levellings (2-D models).
CalibrationResult calibrateSamples(const std::vector<ImuSample>& samples,
                                   const CalibrationSettings& settings);

/// Rotation taking the sensor "up" direction (unit specific force at rest) to level z,
/// with no yaw: level x is the horizontal projection of `reference_sensor`, so that
/// axis stays in the vertical plane of level x (with the default, sensor x: roll about
/// sensor x, then pitch about y; an upside-down unit gets roll 180°). Continuous in
/// `up_sensor` except where it lies along `reference_sensor`: take the reference from
/// levelReferenceAxis() of the walk's up, and keep it for the walk's samples.
Eigen::Matrix3d levelRotation(const Eigen::Vector3d& up_sensor,
                              const Eigen::Vector3d& reference_sensor = Eigen::Vector3d::UnitX());
/// The sensor axis a walk whose unit points `up_sensor` up is levelled about: sensor x,
/// unless it lies within kReferenceMinFromVertical_deg (30°, calibrator.cpp) of the vertical
/// (a unit standing on its end, x up or down); then sensor y, which is then within that
/// angle of the horizontal plane.
Eigen::Vector3d levelReferenceAxis(const Eigen::Vector3d& up_sensor);

/// Magnetic azimuth [rad] of the sensor x axis from a levelled calibrated field:
/// atan2(h_y, h_x), clockwise from magnetic north with y to the left.
inline double azimuthFromLevel(const Eigen::Vector3d& h_level) {
    return std::atan2(h_level.y(), h_level.x());
}

}  // namespace pednav::calibration
