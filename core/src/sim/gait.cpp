// The gait model of one walking bout (pns-method.md §4-§6); see gait.hpp.
#include "sim/gait.hpp"

#include <algorithm>
#include <cmath>

namespace pednav::sim::detail {
namespace {

/// Half-width of the cross-fade between the waveforms of two steps [steps].
constexpr double kBlendHalfWidth = 0.15;
/// Phase of the push-off shoulder of a forward step.
constexpr double kPushOffPhase = 0.14;
/// Concentration of the push-off bump (von Mises), about 0.06 step wide.
constexpr double kPushOffKappa = 8.0;
/// Heel strike: time before the double-support knot [s] and minimum width [s].
constexpr double kHeelLead_s = 0.02;
constexpr double kHeelWidth_s = 0.012;

double smoother(double x) {
    if (x <= 0.0) return 0.0;
    if (x >= 1.0) return 1.0;
    return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}

double wrap01(double x) {
    return x - std::floor(x);
}

/// Modified Bessel function I0 by its series (κ is small here).
double besselI0(double k) {
    double sum = 1.0, term = 1.0;
    for (int i = 1; i < 60; ++i) {
        term *= (k / 2.0) * (k / 2.0) / (static_cast<double>(i) * i);
        sum += term;
        if (term < 1e-16 * sum) break;
    }
    return sum;
}

/// Periodic von Mises bump centred at c, peak 1, minus its mean (zero mean).
double vonMisesZeroMean(double x, double c, double kappa) {
    const double bump = std::exp(kappa * (std::cos(2.0 * kPi * (x - c)) - 1.0));
    return bump - besselI0(kappa) * std::exp(-kappa);
}

double ricker(double t, double centre, double width) {
    const double u = (t - centre) / width;
    return (1.0 - u * u) * std::exp(-0.5 * u * u);
}

/// Forward vertical: one oscillation per step, maximum at `peak`, slightly
/// sharpened peak; zero mean, maximum 1.
double forwardVertical(double x, double peak) {
    const double th = 2.0 * kPi * (x - peak);
    return (std::cos(th) + 0.1 * std::cos(2.0 * th)) / 1.1;
}

/// Unit waveforms of one step, already scaled to m/s² and rad (without the
/// per-step factors). `x` is the local phase, `phi` the global one.
struct Shape {
    double f = 0.0, l = 0.0, v = 0.0, pitch = 0.0, roll = 0.0, yaw = 0.0;
};

Shape shapeOf(StepType type, double x, double phi, const GaitSettings& g, double sway) {
    Shape s;
    x = wrap01(x);
    const bool frontal = type == StepType::Forward || type == StepType::Backward;
    if (frontal) {
        // Backward steps are forward steps run backwards in time (pns-method.md
        // §4: "the frontal timing reversed"): the frontal maximum then follows
        // the vertical maximum (§6).
        const bool fwd = type == StepType::Forward;
        const double xx = fwd ? x : 1.0 - x;
        const double af = fwd ? g.forwardFrontal_ms2 : g.backwardFrontal_ms2;
        const double av = fwd ? g.forwardVertical_ms2 : g.backwardVertical_ms2;
        s.f = af * (skewWave(xx, g.forwardFrontalPeakPhase) +
                    g.pushOffBump * vonMisesZeroMean(xx, kPushOffPhase, kPushOffKappa));
        s.v = av * forwardVertical(xx, g.forwardVerticalPeakPhase);
        // Trunk sway towards the stance leg, once per stride (two steps).
        s.l = g.forwardSway_ms2 * sway * std::cos(kPi * phi);
        s.pitch = g.trunkPitch_deg * kDeg * std::cos(2.0 * kPi * (xx - g.forwardVerticalPeakPhase));
        s.roll = g.trunkRoll_deg * kDeg * sway * std::cos(kPi * phi - 0.3);
        s.yaw = g.trunkYaw_deg * kDeg * sway * std::sin(kPi * phi);
    } else {
        // Left step: steep rise from the start to the lateral maximum, slow fall
        // to the next start (§6). A right step is its mirror image (the body is
        // bilaterally symmetric): the lateral axis, roll and yaw change sign, the
        // frontal and vertical motion are the same. Its start is at a lateral
        // maximum, and on the mirrored axis the §6 slope rule gives "right".
        const double side = type == StepType::Left ? 1.0 : -1.0;
        s.l = side * g.lateralLateral_ms2 * skewWave(x, g.lateralPeakPhase);
        // Two rises of the centre of gravity per lateral step (§4).
        s.v = g.lateralVertical_ms2 * std::cos(4.0 * kPi * (x - 0.4));
        s.f = g.lateralFrontal_ms2 * std::cos(4.0 * kPi * (x - 0.15));
        s.roll = side * 1.3 * g.trunkRoll_deg * kDeg * std::cos(2.0 * kPi * (x - 0.3));
        s.pitch = 0.3 * g.trunkPitch_deg * kDeg * std::cos(4.0 * kPi * (x - 0.4));
        s.yaw = side * 0.3 * g.trunkYaw_deg * kDeg * std::sin(2.0 * kPi * x);
    }
    return s;
}

// Quintic Hermite basis with zero second derivative at both ends, and its
// first and second derivatives (in τ).
void quintic(double u, double h[4], double d1[4], double d2[4]) {
    const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
    h[0] = 1.0 - 10.0 * u3 + 15.0 * u4 - 6.0 * u5;  // p0
    h[1] = u - 6.0 * u3 + 8.0 * u4 - 3.0 * u5;      // v0·T
    h[2] = 10.0 * u3 - 15.0 * u4 + 6.0 * u5;        // p1
    h[3] = -4.0 * u3 + 7.0 * u4 - 3.0 * u5;         // v1·T
    d1[0] = -30.0 * u2 + 60.0 * u3 - 30.0 * u4;
    d1[1] = 1.0 - 18.0 * u2 + 32.0 * u3 - 15.0 * u4;
    d1[2] = 30.0 * u2 - 60.0 * u3 + 30.0 * u4;
    d1[3] = -12.0 * u2 + 28.0 * u3 - 15.0 * u4;
    d2[0] = -60.0 * u + 180.0 * u2 - 120.0 * u3;
    d2[1] = -36.0 * u + 96.0 * u2 - 60.0 * u3;
    d2[2] = 60.0 * u - 180.0 * u2 + 120.0 * u3;
    d2[3] = -24.0 * u + 84.0 * u2 - 60.0 * u3;
}

// A raised-cosine kernel of half-width h (unit area), its integral C and the integral D
// of C: the velocity of a box of unit speed over [0, T] smoothed by the kernel is
// C(t) − C(t − T), its displacement D(t) − D(t − T).
double kernelK(double x, double h) {
    return std::abs(x) >= h ? 0.0 : (1.0 + std::cos(kPi * x / h)) / (2.0 * h);
}
double kernelC(double x, double h) {
    if (x <= -h) return 0.0;
    if (x >= h) return 1.0;
    return (x + h) / (2.0 * h) + std::sin(kPi * x / h) / (2.0 * kPi);
}
double kernelD(double x, double h) {
    if (x <= -h) return 0.0;
    if (x >= h) return x;
    return (x + h) * (x + h) / (4.0 * h) - h / (2.0 * kPi * kPi) * (std::cos(kPi * x / h) + 1.0);
}

}  // namespace

double motionOffset(StepType type) {
    switch (type) {
        case StepType::Backward:
            return kPi;
        case StepType::Left:
            return -0.5 * kPi;
        case StepType::Right:
            return 0.5 * kPi;
        default:
            return 0.0;
    }
}

bool isDirectionChange(StepType a, StepType b) {
    const double d = std::abs(std::remainder(motionOffset(a) - motionOffset(b), 2.0 * kPi));
    return d > 0.25 * kPi;
}

double skewWave(double x, double peak) {
    x = wrap01(x);
    const double u = x < peak ? 0.5 * x / peak : 0.5 + 0.5 * (x - peak) / (1.0 - peak);
    return -std::cos(2.0 * kPi * u);
}

void Bout::finalizeKnots(const Eigen::Vector2d& startPos, const std::vector<double>& directions) {
    const std::size_t n = steps.size();
    knotT_.resize(n + 1);
    slope_.resize(n + 1);
    knotP_.resize(n + 1);
    knotV_.resize(n + 1);
    knotP_[0] = startPos;
    for (std::size_t k = 0; k < n; ++k) {
        knotT_[k] = steps[k].start_s;
        const double d = directions[k];
        knotP_[k + 1] = knotP_[k] + steps[k].length_m * Eigen::Vector2d(std::sin(d), std::cos(d));
    }
    knotT_[n] = end();
    slope_[0] = 1.0 / steps.front().duration_s;
    slope_[n] = 1.0 / steps.back().duration_s;
    for (std::size_t k = 1; k < n; ++k)
        slope_[k] = 2.0 / (steps[k - 1].duration_s + steps[k].duration_s);
    // Velocity at the knots: mean of the two adjacent step velocities; the
    // walker is at rest at both ends of the bout.
    knotV_[0] = knotV_[n] = Eigen::Vector2d::Zero();
    for (std::size_t k = 1; k < n; ++k) {
        if (isDirectionChange(steps[k - 1].type, steps[k].type)) {
            knotV_[k].setZero();  // the walker comes to rest before changing direction
            continue;
        }
        const Eigen::Vector2d before = (knotP_[k] - knotP_[k - 1]) / steps[k - 1].duration_s;
        const Eigen::Vector2d after = (knotP_[k + 1] - knotP_[k]) / steps[k].duration_s;
        knotV_[k] = 0.5 * (before + after);
    }
}

double Bout::phase(double t) const {
    const std::size_t n = steps.size();
    if (t <= knotT_[0]) return (t - knotT_[0]) * slope_[0];
    if (t >= knotT_[n]) return static_cast<double>(n) + (t - knotT_[n]) * slope_[n];
    const auto it = std::upper_bound(knotT_.begin(), knotT_.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - knotT_.begin()) - 1;
    const double T = knotT_[k + 1] - knotT_[k];
    const double u = (t - knotT_[k]) / T;
    const double u2 = u * u, u3 = u2 * u;
    const double h10 = u3 - 2.0 * u2 + u, h01 = -2.0 * u3 + 3.0 * u2, h11 = u3 - u2;
    return static_cast<double>(k) + h10 * slope_[k] * T + h01 + h11 * slope_[k + 1] * T;
}

void Bout::meanPath(double t, Eigen::Vector2d& p, Eigen::Vector2d& v, Eigen::Vector2d& a) const {
    const std::size_t n = steps.size();
    if (t <= knotT_[0] || t >= knotT_[n]) {
        p = t <= knotT_[0] ? knotP_[0] : knotP_[n];
        v.setZero();
        a.setZero();
        return;
    }
    const auto it = std::upper_bound(knotT_.begin(), knotT_.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - knotT_.begin()) - 1;
    const double T = knotT_[k + 1] - knotT_[k];
    double h[4], d1[4], d2[4];
    quintic((t - knotT_[k]) / T, h, d1, d2);
    const Eigen::Vector2d& p0 = knotP_[k];
    const Eigen::Vector2d& p1 = knotP_[k + 1];
    const Eigen::Vector2d v0 = knotV_[k] * T, v1 = knotV_[k + 1] * T;
    p = h[0] * p0 + h[1] * v0 + h[2] * p1 + h[3] * v1;
    v = (d1[0] * p0 + d1[1] * v0 + d1[2] * p1 + d1[3] * v1) / T;
    a = (d2[0] * p0 + d2[1] * v0 + d2[2] * p1 + d2[3] * v1) / (T * T);
}

void Bout::smoothDisplacement(double t, double h, Eigen::Vector2d& d, Eigen::Vector2d& v,
                              Eigen::Vector2d& a) const {
    d.setZero();
    v.setZero();
    a.setZero();
    const std::size_t n = steps.size();
    if (t <= knotT_[0] - h) return;
    if (t >= knotT_[n] + h) {
        d = knotP_[n] - knotP_[0];
        return;
    }
    // Steps that ended more than h ago have moved the walker by their whole length.
    const auto it = std::upper_bound(knotT_.begin() + 1, knotT_.end(), t - h);
    const std::size_t k0 = static_cast<std::size_t>(it - knotT_.begin()) - 1;
    d = knotP_[k0] - knotP_[0];
    for (std::size_t k = k0; k < n && knotT_[k] - h < t; ++k) {
        const double x0 = t - knotT_[k], x1 = t - knotT_[k + 1];
        const Eigen::Vector2d V = (knotP_[k + 1] - knotP_[k]) / (knotT_[k + 1] - knotT_[k]);
        d += V * (kernelD(x0, h) - kernelD(x1, h));
        v += V * (kernelC(x0, h) - kernelC(x1, h));
        a += V * (kernelK(x0, h) - kernelK(x1, h));
    }
}

double Bout::envelope(double phi) const {
    // Walking starts with an anticipatory push before the first step start and
    // fades out over the last step (the walker stops with the feet together).
    const double n = static_cast<double>(steps.size());
    return smoother((phi + 0.45) / 0.55) * (1.0 - smoother((phi - n + 0.2) / 0.55));
}

GaitSample Bout::gait(double t, const GaitSettings& g, double rate_hz) const {
    GaitSample out;
    if (t < influenceStart() || t > influenceEnd()) return out;
    const int n = stepCount();
    const double phi = phase(t);
    const double env = envelope(phi);
    const int k0 = static_cast<int>(std::floor(phi));
    auto ramp = [](double y) { return smoother((y + kBlendHalfWidth) / (2.0 * kBlendHalfWidth)); };
    for (int k = std::max(0, k0 - 1); k <= std::min(n - 1, k0 + 1); ++k) {
        const double lower = k == 0 ? 1.0 : ramp(phi - k);
        const double upper = k == n - 1 ? 0.0 : ramp(phi - k - 1);
        const double w = (lower - upper) * env;
        if (w <= 0.0) continue;
        const PlannedStep& st = steps[static_cast<std::size_t>(k)];
        const Shape s = shapeOf(st.type, phi - k, phi, g, swaySign);
        out.acc += w * Eigen::Vector3d(st.ampH * s.f, st.ampH * s.l, st.ampV * s.v);
        out.pitch += w * st.ampH * s.pitch;
        out.roll += w * st.ampH * s.roll;
        out.yaw += w * st.ampH * s.yaw;
    }
    // Heel strike at each double support: a short zero-mean transient, mostly
    // vertical. Its width follows the output rate (an anti-aliasing filter).
    if (g.heelStrike_ms2 > 0.0) {
        const double width = std::max(kHeelWidth_s, 0.8 / rate_hz);
        for (int k = std::max(0, k0 - 1); k <= std::min(n, k0 + 2); ++k) {
            const double tk =
                (k < n ? steps[static_cast<std::size_t>(k)].start_s : end()) - kHeelLead_s;
            if (std::abs(t - tk) > 6.0 * width) continue;
            const PlannedStep& st = steps[static_cast<std::size_t>(std::min(k, n - 1))];
            const bool lateral = st.type == StepType::Left || st.type == StepType::Right;
            const double a = g.heelStrike_ms2 * st.ampV * envelope(k) * (lateral ? 0.6 : 1.0) *
                             ricker(t, tk, width);
            out.heel += Eigen::Vector3d(-0.3 * a, 0.0, a);
        }
    }
    return out;
}

}  // namespace pednav::sim::detail
