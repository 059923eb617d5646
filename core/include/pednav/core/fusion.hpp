// Gyro / compass azimuth fusion (pns-method.md §11-13).
//
// Both filters integrate the vertical gyro rate minus the current bias
// estimate (§11) and correct the gyro azimuth and bias with the compass
// azimuth when no disturbance is flagged:
//   - ExponentialFusion (§12, the retained method): the bias is updated from
//     the mean drift since the last update and filtered exponentially (α);
//     updates happen only when the propagated gyro azimuth std exceeds a
//     tolerance; the decision table of §12 picks one of four cells at every
//     epoch (docs/heading.md);
//   - KalmanFusion (§13): error-state Kalman filter on the increments of
//     [azimuth, bias], bias a Gauss–Markov process, compass observation with
//     innovation gating.
// Angles are radians and rates rad/s inside; azimuth clockwise from north.
// The rate passed in is the measured azimuth rate (clockwise positive), bias
// included: azimuth rate = measured − bias.
#pragma once

#include <cmath>
#include <memory>
#include <string>

#include "pednav/core/disturbance.hpp"

namespace pednav {

namespace detail {
constexpr double kWrapPi = 3.14159265358979323846;
double wrapPiSlow(double a_rad);     ///< more than one turn away (fmod)
double wrapTwoPiSlow(double a_rad);  ///< more than one turn away (fmod)
}  // namespace detail

/// Wraps an angle to (−π, π]. Inline fast path (one turn away at most: every
/// per-sample use), fmod otherwise.
inline double wrapPi(double a_rad) {
    constexpr double pi = detail::kWrapPi;
    if (a_rad > -pi && a_rad <= pi) return a_rad;
    if (a_rad > pi && a_rad <= 3.0 * pi) return a_rad - 2.0 * pi;
    if (a_rad <= -pi && a_rad > -3.0 * pi) return a_rad + 2.0 * pi;
    return detail::wrapPiSlow(a_rad);
}
/// Wraps an angle to [0, 2π) (inline fast path as wrapPi).
inline double wrapTwoPi(double a_rad) {
    constexpr double twoPi = 2.0 * detail::kWrapPi;
    if (a_rad >= 0.0 && a_rad < twoPi) return a_rad;
    if (a_rad < 0.0 && a_rad >= -twoPi) {
        a_rad += twoPi;
        return a_rad >= twoPi ? 0.0 : a_rad;
    }
    if (a_rad >= twoPi && a_rad < 2.0 * twoPi) return a_rad - twoPi;
    return detail::wrapTwoPiSlow(a_rad);
}
/// Degrees in [0, 360) of an angle in radians.
double azimuthDeg(double a_rad);

namespace detail {
/// atan(t) for |t| ≤ tan(π/8): its Taylor series to t²³ (truncation below 10⁻¹¹), the
/// terms grouped in pairs and powers of t² (Estrin) so that the chain is short.
inline double atanReduced(double t) {
    // 1/(2k+1), folded at compile time: multiplications, not divisions, at run time.
    constexpr double c3 = 1.0 / 3.0, c5 = 1.0 / 5.0, c7 = 1.0 / 7.0, c9 = 1.0 / 9.0,
                     c11 = 1.0 / 11.0, c13 = 1.0 / 13.0, c15 = 1.0 / 15.0, c17 = 1.0 / 17.0,
                     c19 = 1.0 / 19.0, c21 = 1.0 / 21.0, c23 = 1.0 / 23.0;
    const double z = t * t, z2 = z * z, z4 = z2 * z2, z8 = z4 * z4;
    const double p0 = 1.0 - c3 * z, p1 = c5 - c7 * z, p2 = c9 - c11 * z, p3 = c13 - c15 * z,
                 p4 = c17 - c19 * z, p5 = c21 - c23 * z;
    const double q0 = p0 + p1 * z2, q1 = p2 + p3 * z2, q2 = p4 + p5 * z2;
    return t * (q0 + q1 * z4 + q2 * z8);
}
}  // namespace detail

/// std::atan2(y, x) to within 10⁻¹¹ rad, about a third faster (one division, no table):
/// the compass azimuth at every heading epoch. |y|/|x| or its inverse in [0, 1] is
/// reduced to |t| ≤ tan(π/8) by atan(a) = π/4 + atan((a − 1)/(a + 1)). Zeros (with their
/// signs), infinities and NaN in either argument go to std::atan2.
inline double atan2Fast(double y, double x) {
    constexpr double pi = detail::kWrapPi;
    const double ax = x < 0.0 ? -x : x, ay = y < 0.0 ? -y : y;
    const bool swap = ay > ax;
    const double lo = swap ? ax : ay, hi = swap ? ay : ax;
    if (!(hi > 0.0) || hi > 1e300 || lo != lo) return std::atan2(y, x);
    const bool upper = lo > 0.41421356237309503 * hi;  // tan(π/8)
    double a = upper ? pi / 4.0 + detail::atanReduced((lo - hi) / (lo + hi))
                     : detail::atanReduced(lo / hi);
    if (swap) a = pi / 2.0 - a;
    if (x < 0.0) a = pi - a;
    return std::copysign(a, y);
}

enum class FusionMethod { Exponential, Kalman };
const char* fusionMethodName(FusionMethod m);  ///< "exponential", "kalman"
bool fusionMethodFromName(const std::string& name, FusionMethod& m);

/// Stochastic model of the gyro azimuth (§11-12): propagated std
/// σ²(τ) = σ0² + (σ_b·τ)² + (σ_ḃ·τ²/2)² + N²·τ, τ = time since the last update.
struct GyroErrorModel {
    double biasSigma_dps = 0.02;              ///< σ_b: std of the bias estimate [°/s]
    double biasDrift_dps2 = 0.001;            ///< σ_ḃ: bias drift [°/s²]
    double rateNoise_dps_per_sqrt_hz = 0.01;  ///< N: rate white noise density [°/s/√Hz]
    double initialSigma_deg = 1.0;            ///< σ0 at the start of the walk [°]
};

/// §12 settings.
struct ExponentialFusionSettings {
    double alpha = 0.3;  ///< exponential correlation α in [0, 1] (1: ignore the compass)
    double gyroErrorTolerance_deg = 0.4;  ///< update when the propagated gyro std exceeds this [°]
    double compassSigma_deg = 1.0;        ///< std of the smoothed compass azimuth [°] (weights)
    double compassSmoothing_s = 1.0;      ///< time constant of the compass − gyro smoothing [s]
    double minClean_s = 0.5;              ///< all flags clear for this long before an update [s]
    double resyncClean_s = 4.0;  ///< cell D: field clear this long before combination 3 [s]
    /// Cell C updates the azimuth but not the bias when the gyro azimuth turned by
    /// more than this since the last update: the compass errors left by tilt and
    /// calibration depend on the heading, so they do not cancel in Δ and would be
    /// read as bias [°].
    double maxTurnForBias_deg = 30.0;
    GyroErrorModel gyro;
};

/// §13 settings.
struct KalmanFusionSettings {
    double biasCorrelation_s = 600.0;  ///< Gauss–Markov correlation time of the bias [s]
    /// steady-state std of the Gauss–Markov bias [°/s]: with biasCorrelation_s 600 s a random
    /// walk of 0.06 · √(2/600) = 0.0035 °/s/√s, about a consumer MEMS gyro's (the simulator's:
    /// 0.005 per axis)
    double biasProcessSigma_dps = 0.06;
    double observationInterval_s = 0.5;  ///< one compass observation every this [s]
    /// observation std (smoothed compass) [°]: the compass's own error while walking is 1-3°,
    /// but it is correlated over seconds (tilt, sub-threshold fields), so observations every
    /// 0.5 s carry less than independent ones would; 4.5° weighs them as such
    double compassSigma_deg = 4.5;
    double compassSmoothing_s = 1.0;  ///< time constant of the compass − gyro smoothing [s]
    double minClean_s = 1.5;          ///< all flags clear for this long before an observation [s]
    /// reject an innovation beyond gateSigma · √(P_ψ + gateCompassSigma_deg²)
    double gateSigma = 3.0;
    /// the compass's own spread while walking, for the gate [°]: compassSigma_deg is larger
    /// because it weighs correlated observations, and a gate on it would let an undetected
    /// disturbance of 10-15° through
    double gateCompassSigma_deg = 2.0;
    double resyncClean_s = 4.0;  ///< field clear and gated this long: inflate P and accept [s]
    /// (addition) Innovation-based adaptation of the bias model: the normalised innovations
    /// ν/√S of the accepted observations average to zero when the bias moves as the
    /// Gauss–Markov model allows. Their running mean over about this many observations
    /// (0: off; 20 = 10 s at observationInterval_s) [observations]
    double biasAdaptObservations = 20.0;
    /// beyond this in magnitude (a run of one-sided innovations: the bias moved faster than
    /// modelled) the bias process sigma is multiplied by biasAdaptFactor until it falls back
    /// [normalised innovation]
    double biasAdaptThreshold = 0.15;
    double biasAdaptFactor = 3.0;  ///< [×, ≥ 1]
    GyroErrorModel gyro;
};

/// The cell of the §12 decision table that produced the azimuth (or why none).
enum class FusionCell {
    Initialising,   ///< before the reference period ended
    GyroOnly,       ///< no compass (or no reference): gyro azimuth
    CompassOnly,    ///< no gyro: compass azimuth
    Combination1,   ///< A: σ_gyro ≤ tol, Δ ≤ tol: variance-weighted mean (output only)
    GyroDisturbed,  ///< B: Δ above tolerance, or a flag raised: gyro, no update
    Update,         ///< C: σ_gyro > tol, Δ ≤ tol, no flag: bias update, combination 2
    Combination3,   ///< D, field clear: variance-weighted reset of the azimuth, no bias update
    GyroWarning,    ///< D, a field test raised: gyro with a warning
};
const char* fusionCellName(FusionCell c);

struct FusionOutput {
    double fused_rad = 0.0;      ///< output azimuth
    double gyro_rad = 0.0;       ///< the filter's (corrected) gyro azimuth
    double sigma_rad = 0.0;      ///< propagated std of the gyro azimuth
    double bias_rps = 0.0;       ///< current bias estimate [rad/s]
    double sinceUpdate_s = 0.0;  ///< time since the last update
    FusionCell cell = FusionCell::Initialising;
    bool updated = false;  ///< an update (bias and/or azimuth) happened at this sample
    bool warning = false;  ///< cell D with a field test raised
};

/// Common interface of the two filters (one sample: predict, then the
/// disturbance tests, then correct).
class AzimuthFilter {
  public:
    virtual ~AzimuthFilter() = default;
    virtual FusionMethod method() const = 0;
    /// Starts at `azimuth_rad` with bias `bias_rps` (from the still seconds or calibration).
    virtual void initialise(double azimuth_rad, double bias_rps) = 0;
    /// Integrates one measured azimuth rate sample (bias included) over dt.
    virtual void predict(double dt_s, double rate_rps) = 0;
    /// A silence in the input (HeadingEstimator::bridgeGap): nothing is integrated over it,
    /// but the unit may have turned by an unknown angle of this variance [rad²]; the next
    /// compass agreement corrects the azimuth and is not taken for bias.
    virtual void bridge(double turnVariance_rad2) = 0;
    /// Test 4 quantity: change of (compass − gyro) since the last update [rad].
    double azimuthDiff(double compass_rad) const {
        return wrapPi(compass_rad - out_.gyro_rad - residual_);
    }
    double sigma() const { return out_.sigma_rad; }
    double bias() const { return out_.bias_rps; }
    /// Decides this epoch. `hasCompass` false: gyro only.
    virtual const FusionOutput& correct(double dt_s, bool hasCompass, double compass_rad,
                                        const DisturbanceFlags& flags) = 0;
    const FusionOutput& output() const { return out_; }

  protected:
    FusionOutput out_;
    double residual_ = 0.0;  ///< compass − gyro just after the last update [rad]
};

class ExponentialFusion final : public AzimuthFilter {
  public:
    explicit ExponentialFusion(const ExponentialFusionSettings& s = {});
    FusionMethod method() const override { return FusionMethod::Exponential; }
    void initialise(double azimuth_rad, double bias_rps) override;
    void predict(double dt_s, double rate_rps) override;
    void bridge(double turnVariance_rad2) override;
    const FusionOutput& correct(double dt_s, bool hasCompass, double compass_rad,
                                const DisturbanceFlags& flags) override;
    const ExponentialFusionSettings& settings() const { return s_; }
    double smoothedDiff_rad() const { return smooth_; }

  private:
    double propagatedSigma2(double tau_s) const;
    ExponentialFusionSettings s_;
    double sigma0sq_ = 0.0;  ///< σ0² after the last update [rad²]
    double smooth_ = 0.0;    ///< smoothed compass − gyro [rad]
    bool smoothValid_ = false;
    double clean_s_ = 0.0;  ///< time all flags have been clear
    double fieldClean_s_ = 0.0;
    double turned_ = 0.0;     ///< gyro azimuth change since the last update [rad]
    double bridgeVar_ = 0.0;  ///< turn variance of silences since the last update [rad²]
};

class KalmanFusion final : public AzimuthFilter {
  public:
    explicit KalmanFusion(const KalmanFusionSettings& s = {});
    FusionMethod method() const override { return FusionMethod::Kalman; }
    void initialise(double azimuth_rad, double bias_rps) override;
    void predict(double dt_s, double rate_rps) override;
    void bridge(double turnVariance_rad2) override;
    const FusionOutput& correct(double dt_s, bool hasCompass, double compass_rad,
                                const DisturbanceFlags& flags) override;
    const KalmanFusionSettings& settings() const { return s_; }
    /// Covariance of [azimuth, bias] [rad², rad²/s², rad²/s].
    double P00() const { return P_[0]; }
    double P11() const { return P_[2]; }
    double lastInnovation_rad() const { return innovation_; }
    int rejectedObservations() const { return rejected_; }

  private:
    KalmanFusionSettings s_;
    double P_[3] = {0.0, 0.0, 0.0};  ///< symmetric 2×2: P00, P01, P11
    double biasMean_rps_ = 0.0;  ///< bias at the start: the Gauss–Markov part is relative to it
    double smooth_ = 0.0;
    bool smoothValid_ = false;
    double clean_s_ = 0.0, fieldClean_s_ = 0.0, sinceObs_s_ = 0.0, gated_s_ = 0.0;
    double innovation_ = 0.0;
    int rejected_ = 0;
    double innovationMean_ = 0.0;      ///< running mean of ν/√S (biasAdaptObservations)
    double phiDt_ = -1.0, phi_ = 1.0;  ///< cached e^(−dt/τ_b) and its dt
};

std::unique_ptr<AzimuthFilter> makeAzimuthFilter(FusionMethod m, const ExponentialFusionSettings& e,
                                                 const KalmanFusionSettings& k);

}  // namespace pednav
