// Magnetic disturbance detection in real time (pns-method.md §10).
//
// Six tests run side by side, each with its own flag and its own documented
// threshold (docs/heading.md):
//   1. norm      — |B| against the reference norm;
//   2. norm_std  — moving standard deviation of |B| (1 s);
//   3. hnorm_std — moving standard deviation of the horizontal norm (catches
//                  directional disturbances that leave |B| unchanged);
//   4. azimuth   — compass vs gyro azimuth change since the last update,
//                  against a threshold that grows with the propagated gyro
//                  azimuth error (so with the time since the last update);
//   5. rate      — the derivatives of the two azimuths disagree;
//   6. dip       — the angle between B and the vertical against the reference dip.
// Field thresholds are relative to the reference norm, so they hold for µT as
// well as for normalised units (XSens ≈ 0.85). All windows are in seconds.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Dense>

namespace pednav {

/// Thresholds of the six tests (defaults: PedNav choices, pns-method.md §10 **(default)**).
struct DisturbanceSettings {
    double normTolerance_pct = 2.0;  ///< 1. flag when ||B| − ref| > this % of the reference norm
    double stdWindow_s = 1.0;  ///< 2./3. moving window of the standard deviations [s] (§10: 1 s)
    double normStdThreshold_pct = 1.2;  ///< 2. flag when std(|B|) > this % of the reference norm
    double hnormStdThreshold_pct =
        2.5;  ///< 3. flag when std(|B_h|) > this % of the reference horizontal norm
    double azimuthBase_deg = 4.0;     ///< 4. threshold = base + factor·σ_gyro [°]
    double azimuthSigmaFactor = 3.0;  ///< 4. factor on the propagated gyro azimuth std
    double rateWindow_s = 1.1;        ///< 5. derivative over this window [s]
    double rateThreshold_dps = 4.5;   ///< 5. flag when |ψ̇_compass − ψ̇_gyro| > this [°/s]
    double dipTolerance_deg = 2.5;    ///< 6. flag when |dip − ref dip| > this [°]
    /// The overall "disturbed" output stays raised this long after the last flag [s]
    /// (the individual flags are never held).
    double holdAfter_s = 0.5;
    /// Tests 1, 4 and 6 compare an exponential mean of this time constant
    /// (not the raw sample): white sensor noise must not flicker the flags [s].
    double averaging_s = 0.25;
};

/// One flag per test (§10: "show them separately").
struct DisturbanceFlags {
    bool norm = false, normStd = false, hnormStd = false, azimuth = false, rate = false,
         dip = false;
    /// The tests on the field alone (1, 2, 3, 6): no gyro involved.
    bool field() const { return norm || normStd || hnormStd || dip; }
    bool any() const { return field() || azimuth || rate; }
};

/// The tested quantities and their thresholds at the last sample (for plots).
struct DisturbanceState {
    double norm = 0.0, normStd = 0.0, hnorm = 0.0, hnormStd = 0.0;  ///< field unit (norm: averaged)
    double sinDip = 0.0;  ///< sine of the inclination (positive downward), averaged
    /// Averaged inclination, positive downward [°] (computed on demand: no trigonometry per
    /// sample).
    double dip_deg() const;
    double azimuthDiff_deg = 0.0;       ///< test 4 quantity (compass − gyro change) [°]
    double azimuthThreshold_deg = 0.0;  ///< test 4 threshold, grows with σ_gyro [°]
    double rateDiff_dps = 0.0;          ///< test 5 quantity [°/s]
    double referenceNorm = 0.0;         ///< field unit
    double referenceDip_deg = 0.0;
    bool hasReference = false;
};

/// The streaming detector. Memory: two ring buffers of stdWindow_s and two of
/// rateWindow_s at the sample rate (bounded).
class DisturbanceDetector {
  public:
    DisturbanceDetector(double rate_hz, const DisturbanceSettings& settings = {});
    void reset();
    /// Reference norm (field unit) and dip [°] (calibration, or the first still seconds).
    void setReference(double norm, double dip_deg);

    /// One sample. `field_level`: calibrated field in a levelled frame (x, y
    /// horizontal, z up). `compass_rad`: compass azimuth; `gyroIncrement_rad`:
    /// bias-corrected gyro azimuth increment of this sample (for test 5);
    /// `azimuthDiff_rad`: (compass − gyro) change since the last update and
    /// `gyroSigma_rad` its propagated gyro std (test 4, from the fusion).
    const DisturbanceFlags& update(const Eigen::Vector3d& field_level, double compass_rad,
                                   double gyroIncrement_rad, double azimuthDiff_rad,
                                   double gyroSigma_rad);
    /// Field tests only (no gyro): tests 4 and 5 stay false.
    const DisturbanceFlags& updateFieldOnly(const Eigen::Vector3d& field_level);
    /// The same two, from what the field tests use: `horizontal2`, the squared norm of the
    /// calibrated field's horizontal part [field unit²] (a slightly negative value from
    /// rounding counts as 0), and `vertical`, its component along up [field unit] (the
    /// dip is positive downwards: −vertical / |b|). The heading passes |b|² − (b·up)² and b·up
    /// without normalising its frontal axis.
    const DisturbanceFlags& update(double horizontal2, double vertical, double compass_rad,
                                   double gyroIncrement_rad, double azimuthDiff_rad,
                                   double gyroSigma_rad);
    const DisturbanceFlags& updateFieldOnly(double horizontal2, double vertical);

    const DisturbanceFlags& flags() const { return flags_; }
    const DisturbanceState& state() const { return state_; }
    const DisturbanceSettings& settings() const { return settings_; }

  private:
    /// Moving mean and std over a fixed number of samples.
    class MovingStd {
      public:
        explicit MovingStd(std::size_t n = 1) : buf_(n < 1 ? 1 : n, 0.0) {}
        void reset();
        void push(double x);
        double stddev() const;
        bool full() const { return count_ >= buf_.size(); }

      private:
        std::vector<double> buf_;
        std::size_t head_ = 0, count_ = 0;
        double sum_ = 0.0, sumSq_ = 0.0;
    };
    void fieldTests(double horizontal2, double vertical);

    DisturbanceSettings settings_;
    double rate_hz_;
    MovingStd normStd_, hnormStd_;
    std::vector<double> compassHist_, gyroHist_;  ///< unwrapped compass and integrated gyro
    std::size_t rateHead_ = 0, rateCount_ = 0;
    double compassUnwrapped_ = 0.0, gyroIntegrated_ = 0.0, lastCompass_ = 0.0;
    double normAvg_ = 0.0, dipAvg_ = 0.0, azAvg_ = 0.0;  ///< dipAvg_: sine of the dip
    double avgGain_ = 1.0;       ///< gain of the averaging_s exponential means per sample
    double rateWindow_s_ = 1.0;  ///< test 5 window actually used [s]
    // Thresholds from the reference (setReference), in the field unit / as sines.
    double normTol_ = 0.0, normStdThr_ = 0.0, hnormStdThr_ = 0.0;
    double sinDipLow_ = -2.0, sinDipHigh_ = 2.0;
    bool dipTest_ = false;
    bool avgStarted_ = false, azStarted_ = false;
    bool haveCompass_ = false;
    DisturbanceFlags flags_;
    DisturbanceState state_;
};

}  // namespace pednav
