// Gyro / compass fusion: exponentially correlated filter (pns-method.md §12)
// and Kalman filter (§13). See docs/heading.md for the decision table.
#include "pednav/core/fusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pednav {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

namespace detail {

double wrapPiSlow(double a) {
    if (!std::isfinite(a)) return a;
    a = std::fmod(a + kPi, 2.0 * kPi);
    if (a <= 0.0) a += 2.0 * kPi;
    return a - kPi;
}

double wrapTwoPiSlow(double a) {
    if (!std::isfinite(a)) return a;
    a = std::fmod(a, 2.0 * kPi);
    if (a < 0.0) a += 2.0 * kPi;
    if (a >= 2.0 * kPi) a = 0.0;
    return a;
}

}  // namespace detail

double azimuthDeg(double a_rad) {
    double d = wrapTwoPi(a_rad) / kDeg;
    if (d >= 360.0) d -= 360.0;
    return d;
}

const char* fusionMethodName(FusionMethod m) {
    return m == FusionMethod::Kalman ? "kalman" : "exponential";
}

bool fusionMethodFromName(const std::string& name, FusionMethod& m) {
    if (name == "exponential") {
        m = FusionMethod::Exponential;
        return true;
    }
    if (name == "kalman") {
        m = FusionMethod::Kalman;
        return true;
    }
    return false;
}

const char* fusionCellName(FusionCell c) {
    switch (c) {
        case FusionCell::Initialising:
            return "initialising";
        case FusionCell::GyroOnly:
            return "gyro-only";
        case FusionCell::CompassOnly:
            return "compass-only";
        case FusionCell::Combination1:
            return "combination1";
        case FusionCell::GyroDisturbed:
            return "gyro-disturbed";
        case FusionCell::Update:
            return "update";
        case FusionCell::Combination3:
            return "combination3";
        case FusionCell::GyroWarning:
            return "gyro-warning";
    }
    return "?";
}

namespace {

/// Gyro-only part of the propagated azimuth variance after τ seconds [rad²] (§12).
double gyroVariance(const GyroErrorModel& g, double tau) {
    const double sb = g.biasSigma_dps * kDeg, sd = g.biasDrift_dps2 * kDeg,
                 n = g.rateNoise_dps_per_sqrt_hz * kDeg;
    const double a = sb * tau, b = 0.5 * sd * tau * tau;
    return a * a + b * b + n * n * tau;
}

/// What both filters track at a compass sample (§12, §13): how long all flags, and the
/// field and rate flags, have been clear, and the smoothed compass − gyro difference `d`
/// (an exponential mean over the clean samples, restarted when a clean stretch begins: no
/// stale pre-disturbance data). Returns whether the field and rate tests are clear now.
bool trackAgreement(const DisturbanceFlags& f, double d, double dt, double tau,
                    double& fieldClean_s, double& clean_s, double& smooth, bool& valid) {
    const bool cleanNow = !f.field() && !f.rate;
    const bool cleanBefore = fieldClean_s > 0.0;
    fieldClean_s = cleanNow ? fieldClean_s + dt : 0.0;
    clean_s = f.any() ? 0.0 : clean_s + dt;
    if (!cleanNow) return false;
    if (!valid || !cleanBefore) {
        smooth = d;
        valid = true;
        return true;
    }
    const double k = std::min(1.0, dt / std::max(tau, 1e-9));
    smooth += k * wrapPi(d - smooth);
    return true;
}

}  // namespace

// ---------------------------------------------------------------------------
// §12 exponentially correlated filter

ExponentialFusion::ExponentialFusion(const ExponentialFusionSettings& s) : s_(s) {
    s_.alpha = std::clamp(s_.alpha, 0.0, 1.0);
    initialise(0.0, 0.0);
}

double ExponentialFusion::propagatedSigma2(double tau) const {
    return sigma0sq_ + gyroVariance(s_.gyro, tau) + bridgeVar_;
}

void ExponentialFusion::bridge(double v) {
    bridgeVar_ += std::max(v, 0.0);
    // The turn is unknown: the next update moves the azimuth, never the bias (§12 C's bias
    // update needs a known gyro turn since the last update).
    turned_ = std::numeric_limits<double>::infinity();
    out_.sigma_rad = std::sqrt(propagatedSigma2(out_.sinceUpdate_s));
}

void ExponentialFusion::initialise(double azimuth_rad, double bias_rps) {
    out_ = {};
    out_.gyro_rad = out_.fused_rad = wrapTwoPi(azimuth_rad);
    out_.bias_rps = bias_rps;
    sigma0sq_ = std::pow(s_.gyro.initialSigma_deg * kDeg, 2);
    out_.sigma_rad = std::sqrt(sigma0sq_);
    residual_ = 0.0;
    smooth_ = 0.0;
    smoothValid_ = false;
    clean_s_ = fieldClean_s_ = 0.0;
    turned_ = 0.0;
    bridgeVar_ = 0.0;
}

void ExponentialFusion::predict(double dt, double rate) {
    turned_ += (rate - out_.bias_rps) * dt;
    out_.gyro_rad = wrapTwoPi(out_.gyro_rad + (rate - out_.bias_rps) * dt);
    out_.sinceUpdate_s += dt;
    out_.sigma_rad = std::sqrt(propagatedSigma2(out_.sinceUpdate_s));
}

const FusionOutput& ExponentialFusion::correct(double dt, bool hasCompass, double compass,
                                               const DisturbanceFlags& f) {
    out_.updated = false;
    out_.warning = false;
    if (!hasCompass || !std::isfinite(compass)) {
        out_.cell = FusionCell::GyroOnly;
        out_.fused_rad = out_.gyro_rad;
        return out_;
    }
    const bool smoothClean =
        trackAgreement(f, wrapPi(compass - out_.gyro_rad), dt, s_.compassSmoothing_s, fieldClean_s_,
                       clean_s_, smooth_, smoothValid_);

    const double sc2 = (s_.compassSigma_deg * kDeg) * (s_.compassSigma_deg * kDeg);
    const double sg2 = out_.sigma_rad * out_.sigma_rad;
    const double w = sg2 / (sg2 + sc2);  // variance weight of the compass
    // Row of the table: the error the gyro accumulated since the last update
    // (σ² − σ0², compared squared: no square root per sample).
    const double tol = s_.gyroErrorTolerance_deg * kDeg;
    const bool gyroAbove = sg2 - sigma0sq_ > tol * tol;

    if (!gyroAbove) {
        if (!f.any() && smoothValid_) {
            // A: combination 1 = variance-weighted mean of the smoothed compass
            // and the gyro; output only, the gyro state is kept.
            out_.cell = FusionCell::Combination1;
            out_.fused_rad = wrapTwoPi(out_.gyro_rad + w * smooth_);
        } else {
            out_.cell = FusionCell::GyroDisturbed;  // B
            out_.fused_rad = out_.gyro_rad;
        }
        return out_;
    }
    if (!f.azimuth) {
        if (!f.any() && clean_s_ >= s_.minClean_s && smoothValid_) {
            // C: bias update from the mean drift since the last update, exponential
            // correlation, azimuth moved (1 − α) of the way: combination 2.
            const double dT = std::max(out_.sinceUpdate_s, 1e-6);
            const double delta = smooth_ - residual_;  // change of compass − change of gyro
            const double dbMean = -delta / dT;         // Δb̄ = (Δψ_gyro − Δψ_compass) / ΔT
            const double bNew = out_.bias_rps + dbMean;
            if (std::abs(turned_) <= s_.maxTurnForBias_deg * kDeg)
                out_.bias_rps = (1.0 - s_.alpha) * bNew + s_.alpha * out_.bias_rps;
            const double corr = (1.0 - s_.alpha) * smooth_;
            out_.gyro_rad = wrapTwoPi(out_.gyro_rad + corr);
            smooth_ -= corr;
            residual_ = smooth_;
            turned_ = 0.0;
            sigma0sq_ = s_.alpha * s_.alpha * sg2 + (1.0 - s_.alpha) * (1.0 - s_.alpha) * sc2;
            bridgeVar_ = 0.0;
            out_.sinceUpdate_s = 0.0;
            out_.sigma_rad = std::sqrt(sigma0sq_);
            out_.cell = FusionCell::Update;
            out_.updated = true;
        } else {
            out_.cell = FusionCell::GyroDisturbed;
        }
        out_.fused_rad = out_.gyro_rad;
        return out_;
    }
    // D: Δ above its tolerance while the gyro is uncertain too.
    if (smoothClean && fieldClean_s_ >= s_.resyncClean_s && smoothValid_) {
        // Every field test clear for a while: the gyro drifted. Combination 3 =
        // variance-weighted mean, applied to the gyro azimuth; no bias update
        // (the interval is inconsistent).
        const double corr = w * smooth_;
        out_.gyro_rad = wrapTwoPi(out_.gyro_rad + corr);
        smooth_ -= corr;
        residual_ = smooth_;
        turned_ = 0.0;
        sigma0sq_ = sg2 * sc2 / (sg2 + sc2);
        bridgeVar_ = 0.0;
        out_.sinceUpdate_s = 0.0;
        out_.sigma_rad = std::sqrt(sigma0sq_);
        out_.cell = FusionCell::Combination3;
        out_.updated = true;
    } else {
        out_.cell = FusionCell::GyroWarning;
        out_.warning = true;
    }
    out_.fused_rad = out_.gyro_rad;
    return out_;
}

// ---------------------------------------------------------------------------
// §13 Kalman filter on the increments [δψ, δb]

KalmanFusion::KalmanFusion(const KalmanFusionSettings& s) : s_(s) {
    initialise(0.0, 0.0);
}

void KalmanFusion::initialise(double azimuth_rad, double bias_rps) {
    out_ = {};
    out_.gyro_rad = out_.fused_rad = wrapTwoPi(azimuth_rad);
    out_.bias_rps = biasMean_rps_ = bias_rps;
    P_[0] = std::pow(s_.gyro.initialSigma_deg * kDeg, 2);
    P_[1] = 0.0;
    P_[2] = std::pow(s_.gyro.biasSigma_dps * kDeg, 2);
    out_.sigma_rad = std::sqrt(P_[0]);
    residual_ = 0.0;
    smooth_ = 0.0;
    smoothValid_ = false;
    clean_s_ = fieldClean_s_ = sinceObs_s_ = gated_s_ = 0.0;
    innovation_ = 0.0;
    rejected_ = 0;
    innovationMean_ = 0.0;
}

void KalmanFusion::bridge(double v) {
    P_[0] += std::max(v, 0.0);  // the azimuth only: the bias did not act over the silence
    out_.sigma_rad = std::sqrt(std::max(P_[0], 0.0));
}

void KalmanFusion::predict(double dt, double rate) {
    // Motion model: ψ̇ = rate − b; b = b0 + β, β Gauss–Markov (τ_b, σ_gm).
    out_.gyro_rad = wrapTwoPi(out_.gyro_rad + (rate - out_.bias_rps) * dt);
    if (dt != phiDt_) {  // time stamps jitter by ulps: no exp() per sample
        phiDt_ = dt;
        const double x = dt / std::max(s_.biasCorrelation_s, 1e-6);
        // e^(−x) by its series when x is small (error x⁴/24 < 4·10⁻¹⁴ for x < 10⁻³).
        phi_ = x < 1e-3 ? 1.0 - x * (1.0 - x * (0.5 - x / 6.0)) : std::exp(-x);
    }
    const double phi = phi_;
    out_.bias_rps = biasMean_rps_ + phi * (out_.bias_rps - biasMean_rps_);
    // P = F P Fᵀ + Q with F = [[1, −dt], [0, φ]] on the error state δb = b_true − b_est.
    const double p00 = P_[0], p01 = P_[1], p11 = P_[2];
    const double n = s_.gyro.rateNoise_dps_per_sqrt_hz * kDeg;
    // KalmanFusionSettings::biasAdaptThreshold: one-sided innovations open the bias model.
    const bool adapt =
        s_.biasAdaptObservations > 0.0 && std::abs(innovationMean_) > s_.biasAdaptThreshold;
    const double sgm =
        s_.biasProcessSigma_dps * kDeg * (adapt ? std::max(1.0, s_.biasAdaptFactor) : 1.0);
    P_[0] = p00 - 2.0 * dt * p01 + dt * dt * p11 + n * n * dt;
    P_[1] = phi * (p01 - dt * p11);
    P_[2] = phi * phi * p11 + sgm * sgm * (1.0 - phi * phi);
    out_.sinceUpdate_s += dt;
    out_.sigma_rad = std::sqrt(std::max(P_[0], 0.0));
}

const FusionOutput& KalmanFusion::correct(double dt, bool hasCompass, double compass,
                                          const DisturbanceFlags& f) {
    out_.updated = false;
    out_.warning = false;
    out_.fused_rad = out_.gyro_rad;
    if (!hasCompass || !std::isfinite(compass)) {
        out_.cell = FusionCell::GyroOnly;
        return out_;
    }
    const bool smoothClean =
        trackAgreement(f, wrapPi(compass - out_.gyro_rad), dt, s_.compassSmoothing_s, fieldClean_s_,
                       clean_s_, smooth_, smoothValid_);
    sinceObs_s_ += dt;
    out_.cell = f.any() ? FusionCell::GyroDisturbed : FusionCell::Combination1;
    if (sinceObs_s_ < s_.observationInterval_s || !smoothValid_) return out_;

    // The azimuth flag is the gate's business here: only the field and rate tests block.
    if (!smoothClean || fieldClean_s_ < s_.minClean_s) {
        gated_s_ = 0.0;
        return out_;
    }
    sinceObs_s_ = 0.0;
    const double R = std::pow(s_.compassSigma_deg * kDeg, 2);
    // The gate compares the innovation with the compass's own spread (gateCompassSigma_deg),
    // not with R, which is inflated for the correlation between observations.
    const double Rgate = std::pow(s_.gateCompassSigma_deg * kDeg, 2);
    const double nu = smooth_;  // observation (smoothed compass) − predicted azimuth
    double S = P_[0] + R;
    innovation_ = nu;
    if (nu * nu > s_.gateSigma * s_.gateSigma * (P_[0] + Rgate)) {
        ++rejected_;
        gated_s_ += s_.observationInterval_s;
        if (fieldClean_s_ >= s_.resyncClean_s && gated_s_ >= s_.resyncClean_s) {
            // Persistent disagreement under a clean field: the prediction is wrong.
            P_[0] += nu * nu;
            S = P_[0] + R;
            gated_s_ = 0.0;
        } else {
            out_.cell = FusionCell::GyroDisturbed;  // gated out
            return out_;
        }
    }
    gated_s_ = 0.0;
    if (s_.biasAdaptObservations > 0.0)
        innovationMean_ +=
            (nu / std::sqrt(S) - innovationMean_) / std::max(1.0, s_.biasAdaptObservations);
    const double k0 = P_[0] / S, k1 = P_[1] / S;
    const double dpsi = k0 * nu, db = k1 * nu;
    out_.gyro_rad = wrapTwoPi(out_.gyro_rad + dpsi);
    // δb = b_true − b_est: the estimate moves by the estimated increment.
    out_.bias_rps += db;
    const double p00 = P_[0], p01 = P_[1], p11 = P_[2];
    P_[0] = p00 - k0 * p00;
    P_[1] = p01 - k0 * p01;
    P_[2] = p11 - k1 * p01;
    smooth_ -= dpsi;
    residual_ = smooth_;
    out_.sinceUpdate_s = 0.0;
    out_.sigma_rad = std::sqrt(std::max(P_[0], 0.0));
    out_.fused_rad = out_.gyro_rad;
    out_.cell = FusionCell::Update;
    out_.updated = true;
    return out_;
}

std::unique_ptr<AzimuthFilter> makeAzimuthFilter(FusionMethod m, const ExponentialFusionSettings& e,
                                                 const KalmanFusionSettings& k) {
    if (m == FusionMethod::Kalman) return std::make_unique<KalmanFusion>(k);
    return std::make_unique<ExponentialFusion>(e);
}

}  // namespace pednav
