// Start-of-walk calibration: levelling, compass fit, quality, verdict with
// hysteresis, gyro bias (pns-method.md §2, §10-12, §14; calibrator.hpp).
#include "pednav/calibration/calibrator.hpp"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace pednav::calibration {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad2Deg = 180.0 / kPi;
constexpr double kGravity_mps2 = 9.80665;

std::string fmt(const char* f, double a) {
    char buf[160];
    std::snprintf(buf, sizeof buf, f, a);
    return buf;
}
std::string fmt(const char* f, double a, double b) {
    char buf[200];
    std::snprintf(buf, sizeof buf, f, a, b);
    return buf;
}
std::string fmt(const char* f, double a, double b, double c) {
    char buf[240];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}

/// The gyro's rotation since the first sample, per sample, as Calibrator::add keeps it.
struct GyroAngles {
    const std::vector<Eigen::Vector3d>& angle;  ///< ∫ω dt at each sample (sensor frame)
    const std::vector<Eigen::Vector3d>& sum;    ///< prefix sums of angle (one more entry)
    std::size_t missing = 0;                    ///< samples without a rate
    bool verticalOnly = false;                  ///< a single vertical gyro
};

/// CalibrationSettings::swayWindow_s: the 2-D fit's radial residual regressed on the
/// horizontal field the sway tilts in, b·(ẑ × θ)·ĥ, with θ the gyro-measured sway in the
/// level frame and ĥ the calibrated horizontal direction; b is the vertical field. Sets
/// r.swayFreeResidualPct (std of what is left, over the radius) and r.swayVerticalField.
/// Leaves the residual NaN without a 3-axis gyro (a single vertical one, or more than 5 % of
/// the samples without a rate: a missing rate holds the last one), with too few samples, or
/// when the coefficient is no vertical field (|b| above swayMaxVerticalRatio × the horizontal
/// norm: the regression then fits something else than the sway).
template <class LevelOf>
void swayFreeResidual(CalibrationResult& r, const std::vector<ImuSample>& samples,
                      const GyroAngles& gyro, const CalibrationSettings& st,
                      const std::vector<std::size_t>& fitIdx, const Eigen::Vector3d& up_sensor,
                      const LevelOf& levelOf) {
    const std::size_t n = samples.size();
    if (!(st.swayWindow_s > 0.0) || n < 3 || fitIdx.size() < 3 || gyro.verticalOnly ||
        gyro.missing * 20 > n || gyro.angle.size() != n)
        return;
    // θ: the rotation since the first sample minus its centred mean over the window, on the
    // horizontal axes: the sway, without the drift of the gyro's horizontal bias (a linear
    // trend, which a centred mean removes).
    const Eigen::Matrix3d& R = r.R_level_sensor;
    const double half = 0.5 * st.swayWindow_s;
    std::size_t lo = 0, hi = 0;
    double sxx = 0, sxd = 0, sd = 0, sx = 0;
    std::size_t cnt = 0, k = 0;
    std::vector<std::pair<double, double>> dx;
    dx.reserve(fitIdx.size());
    for (std::size_t i = 0; i < n && k < fitIdx.size(); ++i) {
        const double t = samples[i].time_s;
        while (lo < i && samples[lo].time_s < t - half) ++lo;
        while (hi < n && samples[hi].time_s <= t + half) ++hi;
        if (fitIdx[k] != i) continue;
        const bool inlier = r.fit.weights[k] > 0;
        ++k;
        if (!inlier) continue;
        Eigen::Vector3d theta =
            gyro.angle[i] - (gyro.sum[hi] - gyro.sum[lo]) / static_cast<double>(hi - lo);
        theta -= theta.dot(up_sensor) * up_sensor;
        const Eigen::Vector3d sway = R * theta;
        const Eigen::Vector3d hl = r.fit.apply(levelOf(i) * samples[i].mag);
        const Eigen::Vector2d h = hl.head<2>();
        const double rad = h.norm();
        if (!(rad > 0)) continue;
        const double x = Eigen::Vector3d::UnitZ().cross(sway).head<2>().dot(h) / rad;
        const double d = rad - r.fit.radius;
        dx.emplace_back(d, x);
        sxx += x * x;
        sxd += x * d;
        sx += x;
        sd += d;
        ++cnt;
    }
    if (cnt < 3) return;
    const double m = static_cast<double>(cnt);
    // Least squares d ≈ a + b·x (the residual's mean is the fit's; keep it out of b).
    const double vxx = sxx / m - (sx / m) * (sx / m);
    if (!(vxx > 0)) return;
    const double b = (sxd / m - (sx / m) * (sd / m)) / vxx;
    double s1 = 0, s2 = 0;
    for (const auto& [d, x] : dx) {
        const double e = d - b * x;
        s1 += e;
        s2 += e * e;
    }
    const double var = std::max(0.0, s2 / m - (s1 / m) * (s1 / m));
    r.swayVerticalField = b;
    if (!(std::abs(b) <= st.swayMaxVerticalRatio * r.horizontalNorm)) return;
    r.swayFreeResidualPct = 100.0 * std::sqrt(var) / std::max(r.fit.radius, 1e-12);
}

/// Stand-still flags: |acc| and each gyro axis steady over a centred window,
/// the magnetometer steady too (a slow, constant turn keeps the gyro and the
/// accelerometer steady but not the field), and the vertical rate small.
std::vector<char> stillFlags(const std::vector<ImuSample>& s, const CalibrationSettings& st) {
    const std::size_t n = s.size();
    std::vector<char> still(n, 0);
    if (n < 3) return still;
    // Prefix sums of |acc|, gyro axes, mag axes and their squares.
    constexpr int kCh = 7;
    std::vector<std::array<double, kCh>> sum(n + 1), sq(n + 1);
    std::vector<int> bad(n + 1, 0);
    sum[0].fill(0);
    sq[0].fill(0);
    for (std::size_t i = 0; i < n; ++i) {
        std::array<double, kCh> v{};
        const bool gyro = s[i].gyro_rps.allFinite() ||
                          (s[i].gyroVerticalOnly && std::isfinite(s[i].gyro_rps.z()));
        const bool ok = s[i].acc_mps2.allFinite() && s[i].mag.allFinite();
        v[0] = ok ? s[i].acc_mps2.norm() : 0.0;
        for (int k = 0; k < 3; ++k) {
            const double g = gyro ? s[i].gyro_rps[k] : 0.0;
            v[1 + k] = std::isfinite(g) ? g : 0.0;
            v[4 + k] = ok ? s[i].mag[k] : 0.0;
        }
        for (int k = 0; k < kCh; ++k) {
            sum[i + 1][static_cast<std::size_t>(k)] =
                sum[i][static_cast<std::size_t>(k)] + v[static_cast<std::size_t>(k)];
            sq[i + 1][static_cast<std::size_t>(k)] =
                sq[i][static_cast<std::size_t>(k)] +
                v[static_cast<std::size_t>(k)] * v[static_cast<std::size_t>(k)];
        }
        bad[i + 1] = bad[i] + (ok ? 0 : 1);
    }
    const double half = 0.5 * st.stillWindow_s;
    std::size_t lo = 0, hi = 0;
    for (std::size_t i = 0; i < n; ++i) {
        while (s[i].time_s - s[lo].time_s > half) ++lo;
        while (hi + 1 < n && s[hi + 1].time_s - s[i].time_s <= half) ++hi;
        const std::size_t a = lo, b = hi + 1;  // [a, b)
        const double cnt = static_cast<double>(b - a);
        if (cnt < 5 || bad[b] - bad[a] > 0) continue;
        if (s[hi].time_s - s[lo].time_s < 0.8 * st.stillWindow_s) continue;
        auto stdv = [&](int k) {
            const auto kk = static_cast<std::size_t>(k);
            const double m = (sum[b][kk] - sum[a][kk]) / cnt;
            return std::sqrt(std::max(0.0, (sq[b][kk] - sq[a][kk]) / cnt - m * m));
        };
        auto mean = [&](int k) {
            const auto kk = static_cast<std::size_t>(k);
            return (sum[b][kk] - sum[a][kk]) / cnt;
        };
        if (stdv(0) > st.stillAccStd_mps2) continue;
        bool ok = true;
        for (int k = 1; k <= 3 && ok; ++k) ok = stdv(k) <= st.stillGyroStd_rps;
        const Eigen::Vector3d mm(mean(4), mean(5), mean(6));
        const double magTol = st.stillMagStdRel * mm.norm() + 1e-9;
        for (int k = 4; k <= 6 && ok; ++k) ok = stdv(k) <= magTol;
        if (ok) ok = Eigen::Vector3d(mean(1), mean(2), mean(3)).norm() <= st.stillGyroMax_rps;
        still[i] = ok ? 1 : 0;
    }
    return still;
}

double verticalRate(const ImuSample& s, const Eigen::Vector3d& up) {
    if (s.gyroVerticalOnly) return s.gyro_rps.z();
    return s.gyro_rps.allFinite() ? up.dot(s.gyro_rps) : NAN;
}

/// Slope of y(t) by least squares, with a standard error inflated for the
/// lag-1 autocorrelation of the residuals (effective sample size).
GyroBiasEstimate slopeWithError(const std::vector<double>& t, const std::vector<double>& y) {
    GyroBiasEstimate e;
    const std::size_t n = t.size();
    if (n < 10) return e;
    double tm = 0, ym = 0;
    for (std::size_t i = 0; i < n; ++i) {
        tm += t[i];
        ym += y[i];
    }
    tm /= static_cast<double>(n);
    ym /= static_cast<double>(n);
    double stt = 0, sty = 0;
    for (std::size_t i = 0; i < n; ++i) {
        stt += (t[i] - tm) * (t[i] - tm);
        sty += (t[i] - tm) * (y[i] - ym);
    }
    if (!(stt > 0)) return e;
    const double b = sty / stt;
    std::vector<double> r(n);
    double ss = 0;
    for (std::size_t i = 0; i < n; ++i) {
        r[i] = y[i] - ym - b * (t[i] - tm);
        ss += r[i] * r[i];
    }
    double c1 = 0;
    for (std::size_t i = 1; i < n; ++i) c1 += r[i] * r[i - 1];
    const double rho = ss > 0 ? std::clamp(c1 / ss, 0.0, 0.999) : 0.0;
    const double dn = static_cast<double>(n);
    const double nEff = std::clamp(dn * (1 - rho) / (1 + rho), 3.0, dn);
    const double s2 = ss / (dn - 2);
    e.bias_rps = b;
    e.sigma_rps = std::sqrt(s2 / stt * dn / nEff);
    e.duration_s = t.back() - t.front();
    e.valid = std::isfinite(e.bias_rps) && std::isfinite(e.sigma_rps);
    return e;
}

int levelOf(Verdict v) {
    return static_cast<int>(v);
}

}  // namespace

namespace {
/// The warning for a gyro whose axes disagree with the magnetometer's (GyroFieldAgreement).
std::string axisWarningText(const GyroFieldAgreement& g) {
    const std::string axes = reversedAxesName(g.best);
    std::string named;  // "y", "x and z", "x, y and z"
    for (std::size_t k = 0; k < axes.size(); ++k)
        named += (k == 0 ? "" : k + 1 == axes.size() ? " and " : ", ") + std::string(1, axes[k]);
    const bool one = axes.size() == 1;
    char line[400];
    std::snprintf(line, sizeof line,
                  "the gyro and the magnetometer disagree about the unit's rotation (agreement "
                  "%+.2f), as if the gyro's %s were reversed (%+.2f with %s reversed); check "
                  "the axis signs of both sensors (in a column mapping: scale -1%s)",
                  g.correlation[0], (named + (one ? " axis" : " axes")).c_str(),
                  g.correlation[std::size_t(g.best)], named.c_str(), one ? "" : " on each");
    return line;
}

/// Each-sample levelling applies to the 2-D models only.
bool eachSampleLevelling(const CalibrationSettings& s) {
    return s.levelling == Levelling::EachSample && isHorizontalModel(s.model);
}
}  // namespace

const char* levellingName(Levelling l) {
    switch (l) {
        case Levelling::Walk:
            return "walk";
        case Levelling::EachSample:
            return "each-sample";
        case Levelling::Auto:
            return "auto";
    }
    return "auto";
}

std::optional<Levelling> levellingFromName(const std::string& name) {
    for (Levelling l : {Levelling::Walk, Levelling::EachSample, Levelling::Auto})
        if (name == levellingName(l)) return l;
    return std::nullopt;
}

const char* verdictName(Verdict v) {
    switch (v) {
        case Verdict::Good:
            return "good";
        case Verdict::Marginal:
            return "marginal";
        case Verdict::Bad:
            return "bad";
    }
    return "?";
}

std::optional<Verdict> verdictFromName(const std::string& name) {
    for (auto v : {Verdict::Good, Verdict::Marginal, Verdict::Bad})
        if (name == verdictName(v)) return v;
    return std::nullopt;
}

Eigen::Matrix3d levelRotation(const Eigen::Vector3d& up_sensor,
                              const Eigen::Vector3d& reference_sensor) {
    if (!up_sensor.allFinite() || up_sensor.norm() <= 0) return Eigen::Matrix3d::Identity();
    // Rows: level x (the reference axis on the horizontal plane), level y = z × x, level z.
    // With the reference sensor x this is roll about x, then pitch about y.
    const Eigen::Vector3d u = up_sensor.normalized();
    Eigen::Vector3d x = reference_sensor - reference_sensor.dot(u) * u;
    // Up exactly along the reference (a caller that did not ask levelReferenceAxis): the
    // sensor axis of x and y farther from the vertical stands in. The norm test is a
    // floating-point guard, not a threshold.
    if (!(x.norm() > 1e-12)) {
        const Eigen::Vector3d other =
            std::abs(u.x()) < std::abs(u.y()) ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
        x = other - other.dot(u) * u;
    }
    x.normalize();
    Eigen::Matrix3d R;
    R.row(0) = x.transpose();
    R.row(1) = u.cross(x).transpose();
    R.row(2) = u.transpose();
    return R;
}

/// levelReferenceAxis: sensor x stops being the reference within this of the vertical. Not
/// a tuning: any angle keeps the levelling continuous while the walk's tilt varies by less
/// than it, and sensor y is then at least 90° − this from the vertical [°].
constexpr double kReferenceMinFromVertical_deg = 30.0;

Eigen::Vector3d levelReferenceAxis(const Eigen::Vector3d& up_sensor) {
    const double c = up_sensor.norm() > 0 ? std::abs(up_sensor.x()) / up_sensor.norm() : 0.0;
    return c > std::cos(kReferenceMinFromVertical_deg / kRad2Deg) ? Eigen::Vector3d::UnitY()
                                                                  : Eigen::Vector3d::UnitX();
}

Verdict classify(const CalibrationResult& r, const CalibrationSettings& s, double relax,
                 std::vector<std::string>* reasons) {
    auto say = [&](const std::string& m) {
        if (reasons) reasons->push_back(m);
    };
    if (!r.valid) {
        say("no usable fit: " +
            (r.fit.failure.empty() ? std::string("no samples") : r.fit.failure));
        return Verdict::Bad;
    }
    int level = 0;
    auto worse = [&](Verdict v) { level = std::max(level, levelOf(v)); };
    const bool sphere = !isHorizontalModel(r.model);
    const double goodCov = (sphere ? s.goodSphereCoverage_pct : s.goodCoverage_pct) * (1 - relax);
    const double badCov = (sphere ? s.badSphereCoverage_pct : s.badCoverage_pct) * (1 - relax);
    const char* what = sphere ? "of the sphere" : "of the 10-degree azimuth sectors";
    if (r.coveragePct < badCov) {
        worse(Verdict::Bad);
        say(fmt("too little coverage: %.0f%% ", r.coveragePct) + what +
            fmt(" visited (bad below %.0f%%, good from %.0f%%); keep turning", badCov, goodCov));
    } else if (r.coveragePct < goodCov) {
        worse(Verdict::Marginal);
        say(fmt("incomplete coverage: %.0f%% ", r.coveragePct) + what +
            fmt(" visited (good from %.0f%%)", goodCov));
    }
    const double goodRes = s.goodResidual_pct * (1 + relax),
                 badRes = s.badResidual_pct * (1 + relax);
    const bool swayFree = std::isfinite(r.swayFreeResidualPct);
    const double res = swayFree ? r.swayFreeResidualPct : r.residualPct;
    const char* beyond = swayFree ? " beyond the trunk's sway" : "";
    if (res > badRes) {
        worse(Verdict::Bad);
        say(fmt("residual too large: calibrated norm varies by %.2f%%", res) + beyond +
            fmt(" (std/mean; bad above %.1f%%)", badRes));
    } else if (res > goodRes) {
        worse(Verdict::Marginal);
        say(fmt("residual high: calibrated norm varies by %.2f%%", res) + beyond +
            fmt(" (good up to %.1f%%)", goodRes));
    }
    const double goodH = s.goodHeadingError_deg * (1 + relax),
                 badH = s.badHeadingError_deg * (1 + relax);
    if (r.headingError_deg > badH) {
        worse(Verdict::Bad);
        say(fmt("implied heading error %.1f deg too large (bad above %.1f deg)", r.headingError_deg,
                badH));
    } else if (r.headingError_deg > goodH) {
        worse(Verdict::Marginal);
        say(fmt("implied heading error %.1f deg (good up to %.1f deg)", r.headingError_deg, goodH));
    }
    if (s.magUnitIsMicroTesla && !sphere) {
        const double lo = s.minHorizontalNorm_uT * (1 - relax),
                     hi = s.maxHorizontalNorm_uT * (1 + relax);
        if (!(r.horizontalNorm >= lo && r.horizontalNorm <= hi)) {
            worse(Verdict::Bad);
            say(
                fmt("horizontal field %.1f uT outside the plausible %.0f-%.0f uT (2-D model: the "
                    "total norm is not tested, the vertical hard iron being unobservable)",
                    r.horizontalNorm, lo, hi));
        }
    } else if (s.magUnitIsMicroTesla) {
        const double lo = s.minFieldNorm_uT * (1 - relax), hi = s.maxFieldNorm_uT * (1 + relax);
        if (!(r.fieldNorm >= lo && r.fieldNorm <= hi)) {
            worse(Verdict::Bad);
            say(fmt("field norm %.1f uT outside the plausible Earth field %.0f-%.0f uT",
                    r.fieldNorm, lo, hi));
        }
    }
    const double goodC = s.goodCondition * (1 + relax), badC = s.badCondition * (1 + relax);
    if (!(r.condition <= badC)) {
        worse(Verdict::Bad);
        say(fmt(
            "fit ill-conditioned: condition %.3g (bad above %.3g); turn through more directions",
            r.condition, badC));
    } else if (r.condition > goodC) {
        worse(Verdict::Marginal);
        say(fmt("fit weakly conditioned: condition %.3g (good up to %.3g)", r.condition, goodC));
    }
    return static_cast<Verdict>(level);
}

Calibrator::Calibrator(CalibrationSettings settings) : settings_(std::move(settings)) {
    result_.model = settings_.model;
}

void Calibrator::reset() {
    samples_.clear();
    gravityLp_.clear();
    gyroAngle_.clear();
    gyroAngleSum_.assign(1, Eigen::Vector3d::Zero());
    lastRate_.setZero();
    gyroMissing_ = 0;
    gyroVerticalOnly_ = false;
    axisWarning_ = false;
    accWarning_ = false;
    sinceRefit_ = 0;
    result_ = CalibrationResult{};
    result_.model = settings_.model;
    upgradeCount_ = 0;
    haveVerdict_ = false;
    ++revision_;
}

bool Calibrator::add(const ImuSample& sample) {
    Eigen::Vector3d g = sample.acc_mps2;
    if (!gravityLp_.empty()) {
        const Eigen::Vector3d& prev = gravityLp_.back();
        const double dt = std::clamp(sample.time_s - samples_.back().time_s, 0.0, 1.0);
        const double cutoff_hz = eachSampleLevelling(settings_) ? settings_.eachSampleLowPass_hz
                                                                : settings_.gravityLowPass_hz;
        const double a = 1.0 - std::exp(-2.0 * kPi * cutoff_hz * dt);
        if (!prev.allFinite())
            g = sample.acc_mps2;
        else if (sample.acc_mps2.allFinite())
            g = prev + a * (sample.acc_mps2 - prev);
        else
            g = prev;
    }
    {
        const bool have = sample.gyro_rps.allFinite();
        if (!have) ++gyroMissing_;
        gyroVerticalOnly_ = gyroVerticalOnly_ || sample.gyroVerticalOnly;
        const Eigen::Vector3d w = have ? sample.gyro_rps : lastRate_;
        Eigen::Vector3d angle = Eigen::Vector3d::Zero();
        if (!gyroAngle_.empty())
            angle = gyroAngle_.back() +
                    0.5 * (w + lastRate_) *
                        std::clamp(sample.time_s - samples_.back().time_s, 0.0, 1.0);
        lastRate_ = w;
        gyroAngle_.push_back(angle);
        gyroAngleSum_.push_back(gyroAngleSum_.back() + angle);
    }
    samples_.push_back(sample);
    gravityLp_.push_back(g);
    ++sinceRefit_;
    if (refitDue(settings_, sinceRefit_, samples_.size())) {
        refit();
        return true;
    }
    return false;
}

bool Calibrator::addBatch(const std::vector<ImuSample>& samples) {
    bool refreshed = false;
    for (const auto& s : samples) refreshed = add(s) || refreshed;
    return refreshed;
}

std::vector<Eigen::Vector3d> Calibrator::levelledMag() const {
    std::vector<Eigen::Vector3d> out;
    out.reserve(samples_.size());
    for (std::size_t i = 0; i < samples_.size(); ++i)
        if (samples_[i].mag.allFinite()) out.push_back(levellingOfSample(i) * samples_[i].mag);
    return out;
}

Eigen::Matrix3d Calibrator::sampleLevelling(std::size_t i, Levelling levelling,
                                            const Eigen::Matrix3d& R_level_sensor) const {
    if (levelling == Levelling::EachSample && i < gravityLp_.size() && gravityLp_[i].allFinite()) {
        // About the walk's reference axis, so that every sample's level x is the same axis.
        const Eigen::Vector3d up = R_level_sensor.row(2).transpose();
        return levelRotation(gravityLp_[i], levelReferenceAxis(up));
    }
    return R_level_sensor;
}

Eigen::Matrix3d Calibrator::levellingOfSample(std::size_t i) const {
    return sampleLevelling(i, result_.levelling, result_.R_level_sensor);
}

Verdict Calibrator::applyHysteresis(const CalibrationResult& r, std::vector<std::string>& reasons) {
    std::vector<std::string> strictReasons;
    const Verdict strict = classify(r, settings_, 0.0, &strictReasons);
    if (!haveVerdict_) {
        haveVerdict_ = true;
        upgradeCount_ = 0;
        reasons = strictReasons;
        return strict;
    }
    const Verdict prev = result_.verdict;
    if (strict == prev) {
        upgradeCount_ = 0;
        reasons = strictReasons;
        return prev;
    }
    if (levelOf(strict) > levelOf(prev)) {  // worse: downgrade only beyond the margin
        upgradeCount_ = 0;
        std::vector<std::string> lenientReasons;
        const Verdict lenient = classify(r, settings_, settings_.hysteresisMargin, &lenientReasons);
        if (levelOf(lenient) <= levelOf(prev)) {
            reasons = strictReasons;
            reasons.push_back(std::string("verdict held at ") + verdictName(prev) +
                              " (within the hysteresis margin)");
            return prev;
        }
        reasons = lenientReasons;
        return lenient;
    }
    // Better: upgrade once it held for upgradeRefits refits.
    if (++upgradeCount_ >= settings_.upgradeRefits) {
        upgradeCount_ = 0;
        reasons = strictReasons;
        return strict;
    }
    reasons = strictReasons;
    reasons.push_back(std::string("verdict held at ") + verdictName(prev) + " until " +
                      verdictName(strict) + " holds for " +
                      std::to_string(settings_.upgradeRefits) + " refits");
    return prev;
}

const CalibrationResult& Calibrator::refit() {
    sinceRefit_ = 0;
    ++revision_;
    CalibrationResult r;
    r.model = settings_.model;
    const auto& st = settings_;
    const std::size_t n = samples_.size();

    // Stand-still periods and gravity.
    const std::vector<char> still = stillFlags(samples_, st);
    Eigen::Vector3d gStill = Eigen::Vector3d::Zero(), gLp = Eigen::Vector3d::Zero();
    std::size_t nStill = 0, nLp = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (still[i]) {
            gStill += samples_[i].acc_mps2;
            ++nStill;
            if (i > 0) r.still_s += samples_[i].time_s - samples_[i - 1].time_s;
        }
        if (gravityLp_[i].allFinite()) {
            gLp += gravityLp_[i];
            ++nLp;
        }
    }
    Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    if (nStill > 0 && r.still_s >= st.minStillForTilt_s) {
        up = gStill.normalized();
        r.tiltFromStill = true;
    } else if (nLp > 0) {
        up = gLp.normalized();
    }
    // The walk's reference axis (sensor x, or y for a unit standing on its end) levels it
    // and each of its samples alike.
    const Eigen::Vector3d reference = levelReferenceAxis(up);
    r.R_level_sensor = levelRotation(up, reference);
    // Levelling of sample i (the walk's or the sample's own, see Levelling; 2-D models).
    r.levelling = eachSampleLevelling(st) ? Levelling::EachSample : Levelling::Walk;
    auto levelOfSample = [&](std::size_t i) {
        return sampleLevelling(i, r.levelling, r.R_level_sensor);
    };
    r.tilt_deg = std::acos(std::clamp(up.z(), -1.0, 1.0)) * kRad2Deg;

    // Samples for the fit.
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < n; ++i)
        if (samples_[i].mag.allFinite()) idx.push_back(i);
    r.samples = idx.size();
    const std::size_t stride =
        st.maxFitSamples > 0
            ? std::max<std::size_t>(1, (idx.size() + st.maxFitSamples - 1) / st.maxFitSamples)
            : 1;
    std::vector<std::size_t> fitIdx;
    for (std::size_t k = 0; k < idx.size(); k += stride) fitIdx.push_back(idx[k]);
    const bool horizontal = isHorizontalModel(st.model);
    if (horizontal) {
        std::vector<Eigen::Vector2d> h;
        h.reserve(fitIdx.size());
        for (auto i : fitIdx) h.push_back((levelOfSample(i) * samples_[i].mag).head<2>());
        r.fit = fitEllipse2D(h, st.model, st.fit);
    } else if (st.model == CompassModel::Sphere) {
        std::vector<Eigen::Vector3d> m;
        for (auto i : fitIdx) m.push_back(samples_[i].mag);
        r.fit = fitSphere(m, st.fit);
    } else {
        std::vector<Eigen::Vector3d> m;
        for (auto i : fitIdx) m.push_back(samples_[i].mag);
        r.fit = fitEllipsoid(m, st.fit);
    }
    r.valid = r.fit.ok;
    if (r.valid) {
        const Eigen::Matrix3d& R = r.R_level_sensor;
        if (horizontal) {
            r.matrix_sensor = R.transpose() * r.fit.matrix * R;
            r.offset_sensor = R.transpose() * r.fit.offset;
        } else {
            r.matrix_sensor = r.fit.matrix;
            r.offset_sensor = r.fit.offset;
        }
        r.residualPct = r.fit.residualPct;
        r.residualAllPct = r.fit.residualAllPct;
        r.condition = r.fit.condition;
        r.inliers = r.fit.inliers;

        // Calibrated samples (inliers of the fit) for norm, dip and coverage.
        const int nSectors = std::max(1, static_cast<int>(std::lround(360.0 / st.sectorWidth_deg)));
        const int nBins = horizontal ? nSectors : st.sphereBands * st.sphereSectors;
        r.binCounts.assign(static_cast<std::size_t>(nBins), 0);
        double sumN = 0, sumH = 0, sumDip = 0;
        std::size_t cnt = 0, cntDip = 0;
        for (std::size_t k = 0; k < fitIdx.size(); ++k) {
            if (!(r.fit.weights[k] > 0)) continue;
            const ImuSample& s = samples_[fitIdx[k]];
            const Eigen::Vector3d c =
                horizontal
                    ? Eigen::Vector3d(R.transpose() * r.fit.apply(levelOfSample(fitIdx[k]) * s.mag))
                    : Eigen::Vector3d(r.matrix_sensor * (s.mag - r.offset_sensor));
            sumN += c.norm();
            ++cnt;
            int bin = 0;
            if (horizontal) {
                const Eigen::Vector3d cl = R * c;
                const double hn = cl.head<2>().norm();
                sumH += hn;
                sumDip += std::atan2(-cl.z(), hn);
                ++cntDip;
                double a = std::atan2(cl.y(), cl.x()) + kPi;
                bin = static_cast<int>(a / (2 * kPi) * nSectors);
                bin = std::clamp(bin, 0, nSectors - 1);
            } else {
                const Eigen::Vector3d u = c.normalized();
                int band = static_cast<int>((u.z() + 1.0) / 2.0 * st.sphereBands);
                band = std::clamp(band, 0, st.sphereBands - 1);
                int sec = static_cast<int>((std::atan2(u.y(), u.x()) + kPi) / (2 * kPi) *
                                           st.sphereSectors);
                sec = std::clamp(sec, 0, st.sphereSectors - 1);
                bin = band * st.sphereSectors + sec;
                // Dip from the instantaneous gravity when quasi-static (tumbled unit).
                const double an = s.acc_mps2.norm();
                if (s.acc_mps2.allFinite() && std::abs(an - kGravity_mps2) < st.quasiStatic_mps2) {
                    sumDip +=
                        std::asin(std::clamp(-s.acc_mps2.dot(c) / (an * c.norm()), -1.0, 1.0));
                    ++cntDip;
                }
            }
            ++r.binCounts[static_cast<std::size_t>(bin)];
        }
        if (cnt > 0) r.fieldNorm = sumN / static_cast<double>(cnt);
        r.dip_deg = cntDip > 0 ? sumDip / static_cast<double>(cntDip) * kRad2Deg : NAN;
        if (horizontal) {
            r.horizontalNorm = cnt > 0 ? sumH / static_cast<double>(cnt) : 0.0;
            swayFreeResidual(r, samples_,
                             GyroAngles{gyroAngle_, gyroAngleSum_, gyroMissing_, gyroVerticalOnly_},
                             st, fitIdx, up, levelOfSample);
            r.headingError_deg =
                (std::isfinite(r.swayFreeResidualPct) ? r.swayFreeResidualPct : r.residualPct) /
                100.0 * kRad2Deg;
        } else {
            const double cd = std::isfinite(r.dip_deg) ? std::cos(r.dip_deg / kRad2Deg) : 1.0;
            r.horizontalNorm = r.fieldNorm * cd;
            r.headingError_deg = r.fit.residualStd / std::max(r.horizontalNorm, 1e-12) * kRad2Deg;
        }
        int visited = 0;
        for (int c : r.binCounts) visited += c >= st.minSamplesPerBin ? 1 : 0;
        r.coveragePct = 100.0 * visited / nBins;

        // Gyro bias from the walk: gyro rate vs calibrated compass azimuth rate (2-D only).
        if (horizontal) {
            const double cut = st.fit.tukeyC * r.fit.residualStd;
            std::vector<double> tt, ee;
            double theta = 0, prevPsi = 0, psiUnwrapped = 0;
            bool first = true, havePrevRate = false;
            double prevRate = 0, prevT = 0;
            for (std::size_t i = 0; i < n; ++i) {
                const ImuSample& s = samples_[i];
                const double w = verticalRate(s, up);
                if (!std::isfinite(w)) continue;
                if (havePrevRate) theta += 0.5 * (w + prevRate) * (s.time_s - prevT);
                prevRate = w;
                prevT = s.time_s;
                havePrevRate = true;
                if (!s.mag.allFinite()) continue;
                const Eigen::Vector3d cl = r.fit.apply(levelOfSample(i) * s.mag);
                if (std::abs(cl.head<2>().norm() - r.fit.radius) > cut) continue;
                const double psi = std::atan2(cl.y(), cl.x());
                if (first) {
                    psiUnwrapped = psi;
                    first = false;
                } else {
                    double d = psi - prevPsi;
                    d -= 2 * kPi * std::round(d / (2 * kPi));
                    psiUnwrapped += d;
                }
                prevPsi = psi;
                tt.push_back(s.time_s);
                ee.push_back(theta + psiUnwrapped);
            }
            r.gyroWalk = slopeWithError(tt, ee);
        }
    }

    // Gyro bias at rest.
    {
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        double sv = 0, sv2 = 0;
        std::size_t cnt = 0;
        bool vertOnly = false;
        for (std::size_t i = 0; i < n; ++i) {
            if (!still[i]) continue;
            const double w = verticalRate(samples_[i], up);
            if (!std::isfinite(w)) continue;
            vertOnly = samples_[i].gyroVerticalOnly;
            if (!vertOnly) sum += samples_[i].gyro_rps;
            sv += w;
            sv2 += w * w;
            ++cnt;
        }
        if (cnt >= 10) {
            const double dn = static_cast<double>(cnt);
            const double m = sv / dn;
            r.gyroStill.valid = true;
            r.gyroStill.bias_rps = m;
            r.gyroStill.sigma_rps = std::sqrt(std::max(0.0, sv2 / dn - m * m) / dn);
            r.gyroStill.duration_s = r.still_s;
            if (!vertOnly) r.gyroStillXyz_rps = sum / dn;
        }
    }
    if (r.gyroWalk.valid && r.gyroStill.valid) {
        const double w1 = 1.0 / std::max(r.gyroWalk.sigma_rps * r.gyroWalk.sigma_rps, 1e-30);
        const double w2 = 1.0 / std::max(r.gyroStill.sigma_rps * r.gyroStill.sigma_rps, 1e-30);
        r.gyroBias.valid = true;
        r.gyroBias.bias_rps = (w1 * r.gyroWalk.bias_rps + w2 * r.gyroStill.bias_rps) / (w1 + w2);
        r.gyroBias.sigma_rps = std::sqrt(1.0 / (w1 + w2));
        r.gyroBias.duration_s = r.gyroWalk.duration_s + r.gyroStill.duration_s;
    } else if (r.gyroWalk.valid) {
        r.gyroBias = r.gyroWalk;
    } else if (r.gyroStill.valid) {
        r.gyroBias = r.gyroStill;
    }

    // The axis check: a 3-axis gyro against the calibrated field's rotation.
    if (r.valid && !gyroVerticalOnly_ && gyroMissing_ * 20 < n) {
        AgreementFrame frame;
        if (horizontal) frame.R_level_sensor = r.R_level_sensor;
        frame.gyroBias_rps = r.gyroStillXyz_rps;
        r.gyroAgreement = gyroFieldAgreement(samples_, r.offset_sensor, r.matrix_sensor, st, frame);
        const GyroFieldAgreement& g = r.gyroAgreement;
        const double asGiven = g.correlation[0], best = g.correlation[std::size_t(g.best)];
        const bool reversed = g.valid && g.best != 0 && best >= st.agreementReversedAtLeast;
        // Latched while refits come in (live): raised at the full margin, cleared once the
        // gyro as given is within half of it.
        if (reversed && asGiven <= best - st.agreementMargin)
            axisWarning_ = true;
        else if (!reversed || asGiven > best - 0.5 * st.agreementMargin)
            axisWarning_ = false;
        if (axisWarning_) r.warnings.push_back(axisWarningText(g));
    }
    // The accelerometer against the field's dip (a tumbled unit: the ellipsoid model).
    if (r.valid && st.model == CompassModel::Ellipsoid) {
        r.accAgreement = accFieldAgreement(samples_, r.offset_sensor, r.matrix_sensor, st);
        const AccFieldAgreement& g = r.accAgreement;
        const double asGiven = g.dipStd_deg[0], best = g.dipStd_deg[std::size_t(g.best)];
        // Latched as the gyro's: raised at the thresholds, cleared well inside them.
        if (g.valid && g.best != 0 && asGiven > st.agreementDipWarnStd_deg &&
            best < st.agreementDipRatio * asGiven)
            accWarning_ = true;
        else if (!(g.best != 0 && asGiven > 0.5 * st.agreementDipWarnStd_deg &&
                   best < 1.5 * st.agreementDipRatio * asGiven))
            accWarning_ = false;
        if (accWarning_ && g.best != 0) {
            std::string axes = reversedAxesName(g.best);
            if (g.alsoPossible) axes += " (or " + reversedAxesName(g.alsoPossible) + ")";
            char line[400];
            std::snprintf(line, sizeof line,
                          "the accelerometer and the magnetometer disagree: the field's dip "
                          "swings by %.1f deg (std) as the unit turns, %.1f deg as if the "
                          "accelerometer's %s axis were reversed (or the other two); check "
                          "the axis signs of both sensors (in a column mapping: scale -1)",
                          asGiven, best, axes.c_str());
            r.warnings.push_back(line);
        }
    }

    r.rawVerdict = classify(r, st, 0.0, nullptr);
    std::vector<std::string> reasons;
    r.verdict = applyHysteresis(r, reasons);
    r.reasons = reasons;
    result_ = std::move(r);
    return result_;
}

std::vector<ImuSample> samplesFromRecording(const Recording& rec) {
    std::vector<ImuSample> out(rec.size());
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    const Channel* gyro = rec.find(ChannelKind::AngularRate);
    const Channel* mag = rec.find(ChannelKind::MagneticField);
    auto axes3 = [](const Channel* c) {
        std::array<int, 3> ix{-1, -1, -1};
        if (!c) return ix;
        const char* names[3] = {"x", "y", "z"};
        for (int k = 0; k < 3; ++k) {
            ix[static_cast<std::size_t>(k)] = c->axisIndex(names[k]);
            if (ix[static_cast<std::size_t>(k)] < 0 && static_cast<int>(c->axisCount()) == 3)
                ix[static_cast<std::size_t>(k)] = k;
        }
        return ix;
    };
    const auto ia = axes3(acc), im = axes3(mag);
    const bool gyroVert = gyro && gyro->axisCount() == 1;
    const auto ig = gyroVert ? std::array<int, 3>{-1, -1, 0} : axes3(gyro);
    for (std::size_t i = 0; i < rec.size(); ++i) {
        ImuSample& s = out[i];
        s.time_s = rec.time_s[i];
        s.gyroVerticalOnly = gyroVert;
        for (int k = 0; k < 3; ++k) {
            const auto kk = static_cast<std::size_t>(k);
            if (acc && ia[kk] >= 0) s.acc_mps2[k] = acc->axes[static_cast<std::size_t>(ia[kk])][i];
            if (mag && im[kk] >= 0) s.mag[k] = mag->axes[static_cast<std::size_t>(im[kk])][i];
            if (gyro && ig[kk] >= 0)
                s.gyro_rps[k] = gyro->axes[static_cast<std::size_t>(ig[kk])][i];
        }
    }
    return out;
}

bool Calibrator::refitDue(const CalibrationSettings& settings, std::size_t sinceRefit,
                          std::size_t total) {
    const double fraction = std::isfinite(settings.refitGrowthFraction)
                                ? std::clamp(settings.refitGrowthFraction, 0.0, 0.5)
                                : 0.0;
    return settings.refitEvery > 0 && sinceRefit >= settings.refitEvery &&
           static_cast<double>(sinceRefit) >= fraction * static_cast<double>(total);
}

namespace {

Calibrator batchCalibrator(const std::vector<ImuSample>& samples, const CalibrationSettings& s) {
    Calibrator cal(s);
    cal.addBatch(samples);
    cal.refit();
    return cal;
}

/// The residual that compares two levellings: the one the verdict reads (beyond the sway
/// when measured); infinite for a failed fit.
double levellingScore(const CalibrationResult& r) {
    const double v = std::isfinite(r.swayFreeResidualPct) ? r.swayFreeResidualPct : r.residualPct;
    return r.valid && std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
}

}  // namespace

Calibrator Calibrator::fitBatch(const std::vector<ImuSample>& samples,
                                const CalibrationSettings& settings) {
    CalibrationSettings s = settings;
    s.refitEvery = 0;
    if (s.levelling != Levelling::Auto) return batchCalibrator(samples, s);
    s.levelling = Levelling::Walk;
    Calibrator walk = batchCalibrator(samples, s);
    if (!isHorizontalModel(s.model)) return walk;
    s.levelling = Levelling::EachSample;
    Calibrator each = batchCalibrator(samples, s);
    const double sw = levellingScore(walk.result_), se = levellingScore(each.result_);
    Calibrator& kept = se < sw ? each : walk;
    const double other = se < sw ? sw : se;
    kept.result_.otherLevellingResidualPct = std::isfinite(other) ? other : NAN;
    return std::move(kept);
}

CalibrationResult calibrateSamples(const std::vector<ImuSample>& samples,
                                   const CalibrationSettings& settings) {
    return Calibrator::fitBatch(samples, settings).result();
}

CalibrationResult calibrateRecording(const Recording& rec, const CalibrationSettings& settings) {
    CalibrationSettings s = settings;
    const Channel* mag = rec.find(ChannelKind::MagneticField);
    if (mag && mag->unit != "uT") s.magUnitIsMicroTesla = false;
    return calibrateSamples(samplesFromRecording(rec), s);
}

}  // namespace pednav::calibration
