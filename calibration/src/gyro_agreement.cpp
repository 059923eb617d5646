// The axis check of a 3-axis gyro against the calibrated magnetic field (GyroFieldAgreement,
// docs/validation-calibration.md "Known limits": how a reversed gyro axis of a data set's
// mapping was found).
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "pednav/calibration/calibrator.hpp"

namespace pednav::calibration {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kTurnStep_rad = 5.0 * kPi / 180.0;  ///< well above the field's noise
constexpr double kMaxGap_s = 0.2;          ///< a longer gap between samples starts a new run
constexpr std::size_t kMaxPoints = 20000;  ///< points read at most (a stride beyond)
constexpr double kTie = 0.03;              ///< correlations this close are a tie
constexpr double kDipTie_deg = 0.5;        ///< dip spreads this close are a tie [°]

Eigen::Vector3d signs(int pattern) {
    return {(pattern & 1) ? -1.0 : 1.0, (pattern & 2) ? -1.0 : 1.0, (pattern & 4) ? -1.0 : 1.0};
}
}  // namespace

std::string reversedAxesName(int pattern) {
    std::string s;
    if (pattern & 1) s += 'x';
    if (pattern & 2) s += 'y';
    if (pattern & 4) s += 'z';
    return s;
}

GyroFieldAgreement gyroFieldAgreement(const std::vector<ImuSample>& samples,
                                      const Eigen::Vector3d& offset, const Eigen::Matrix3d& matrix,
                                      const CalibrationSettings& settings,
                                      const AgreementFrame& frame) {
    GyroFieldAgreement a;
    const bool levelled = frame.R_level_sensor.has_value();
    const Eigen::Vector3d bias =
        frame.gyroBias_rps.allFinite() ? frame.gyroBias_rps : Eigen::Vector3d::Zero();
    // Low-passed field (calibrated) and rate (bias removed), on the samples that have both;
    // a sample not after the last one is skipped, a gap longer than kMaxGap_s starts a new
    // run (no difference is taken across runs).
    struct Point {
        double t;
        Eigen::Vector3d b, w;
        std::size_t run;
    };
    std::vector<Point> pts;
    pts.reserve(samples.size());
    std::size_t run = 0;
    const double wc = 2.0 * kPi * settings.agreementLowPass_hz;
    for (const ImuSample& s : samples) {
        if (!s.mag.allFinite() || !s.gyro_rps.allFinite() || s.gyroVerticalOnly) continue;
        const Eigen::Vector3d b = matrix * (s.mag - offset), w = s.gyro_rps - bias;
        if (!pts.empty() && !(s.time_s > pts.back().t)) continue;
        if (pts.empty() || s.time_s - pts.back().t > kMaxGap_s) {
            pts.push_back({s.time_s, b, w, ++run});
            continue;
        }
        const double x = wc * (s.time_s - pts.back().t), k = x / (1.0 + x);  // first order
        const Point& p = pts.back();
        pts.push_back({s.time_s, p.b + k * (b - p.b), p.w + k * (w - p.w), run});
    }
    // A long recording is read with a stride (the live calibrator refits as it grows).
    const std::size_t stride = std::max<std::size_t>(1, pts.size() / kMaxPoints);
    std::array<double, 8> dot{};
    std::array<double, 8> predSq{};
    double rateSq = 0.0, fieldTurn = 0.0;  // [rad]
    Eigen::Vector3d turnRef = Eigen::Vector3d::Constant(NAN);
    std::size_t used = 0;
    for (std::size_t i = 1; i + 1 < pts.size(); i += stride) {
        const Point &p0 = pts[i - 1], &p = pts[i], &p1 = pts[i + 1];
        if (p0.run != p.run || p1.run != p.run) continue;
        const double dt = p1.t - p0.t;
        const double norm = p.b.norm();
        if (!(norm > 0.0)) continue;
        Eigen::Vector3d db = (p1.b - p0.b) / dt, b = p.b;
        if (levelled) {
            // 2-D models: the field's horizontal part turns with the rate about the vertical
            // (their vertical component keeps the unobservable vertical hard iron).
            db = *frame.R_level_sensor * db;
            db.z() = 0.0;
            b = *frame.R_level_sensor * b;
        }
        rateSq += db.squaredNorm();
        for (int q = 0; q < 8; ++q) {
            const Eigen::Vector3d w = signs(q).cwiseProduct(p.w);
            Eigen::Vector3d pred;
            if (levelled) {
                const double wz = frame.R_level_sensor->row(2).dot(w);
                pred = Eigen::Vector3d(wz * b.y(), -wz * b.x(), 0.0);  // −(wz ẑ) × b
            } else {
                pred = -w.cross(b);
            }
            dot[static_cast<std::size_t>(q)] += db.dot(pred);
            predSq[static_cast<std::size_t>(q)] += pred.squaredNorm();
        }
        // The field's turn, counted in steps of kTurnStep_rad so that its noise adds nothing.
        const Eigen::Vector3d u = p.b / norm;
        if (!turnRef.allFinite()) turnRef = u;
        const double step = std::acos(std::clamp(u.dot(turnRef), -1.0, 1.0));
        if (step >= kTurnStep_rad) {
            fieldTurn += step;
            turnRef = u;
        }
        ++used;
    }
    for (int q = 0; q < 8; ++q) {
        const auto k = static_cast<std::size_t>(q);
        const double d = std::sqrt(rateSq * predSq[k]);
        a.correlation[k] = d > 0.0 ? dot[k] / d : 0.0;
    }
    // The best pattern, and among those within kTie of it the one that reverses fewest axes
    // (axes the motion hardly exercised score alike either way).
    const double top = *std::max_element(a.correlation.begin(), a.correlation.end());
    int fewest = 4;
    for (int q = 0; q < 8; ++q) {
        const int reversed = (q & 1) + ((q >> 1) & 1) + ((q >> 2) & 1);
        if (a.correlation[static_cast<std::size_t>(q)] >= top - kTie && reversed < fewest) {
            fewest = reversed;
            a.best = q;
        }
    }
    a.rotationSeen_deg = fieldTurn * 180.0 / kPi;
    a.valid = used >= 100 && a.rotationSeen_deg >= settings.agreementMinRotation_deg;
    return a;
}

AccFieldAgreement accFieldAgreement(const std::vector<ImuSample>& samples,
                                    const Eigen::Vector3d& offset, const Eigen::Matrix3d& matrix,
                                    const CalibrationSettings& settings) {
    constexpr double kGravity_mps2 = 9.80665;
    AccFieldAgreement a;
    std::vector<Eigen::Vector3d> up, field;
    Eigen::Vector3d meanUp = Eigen::Vector3d::Zero();
    const std::size_t stride = std::max<std::size_t>(1, samples.size() / kMaxPoints);
    for (std::size_t i = 0; i < samples.size(); i += stride) {
        const ImuSample& s = samples[i];
        if (!s.acc_mps2.allFinite() || !s.mag.allFinite()) continue;
        const double an = s.acc_mps2.norm();
        if (std::abs(an - kGravity_mps2) >= settings.quasiStatic_mps2) continue;
        const Eigen::Vector3d b = matrix * (s.mag - offset);
        if (!(b.norm() > 0.0)) continue;
        up.push_back(s.acc_mps2 / an);
        field.push_back(b.normalized());
        meanUp += up.back();
    }
    a.samples = up.size();
    if (up.empty()) return a;
    const Eigen::Vector3d mu = meanUp.norm() > 0.0 ? meanUp.normalized() : up.front();
    for (const auto& u : up)
        a.attitudeSpread_deg = std::max(a.attitudeSpread_deg,
                                        std::acos(std::clamp(u.dot(mu), -1.0, 1.0)) * 180.0 / kPi);
    for (int q = 0; q < 8; ++q) {
        double s1 = 0.0, s2 = 0.0;
        for (std::size_t i = 0; i < up.size(); ++i) {
            const double dip =
                std::asin(std::clamp(-field[i].dot(signs(q).cwiseProduct(up[i])), -1.0, 1.0)) *
                180.0 / kPi;
            s1 += dip;
            s2 += dip * dip;
        }
        const double n = static_cast<double>(up.size()), m = s1 / n;
        a.dipStd_deg[static_cast<std::size_t>(q)] = std::sqrt(std::max(0.0, s2 / n - m * m));
    }
    // A pattern and its complement (all three reversed as well) give the same spread: the
    // candidates are the accelerometer as given and each single reversed axis. The best is
    // the smallest spread, the accelerometer as given when it is within kDipTie_deg of it.
    a.best = 0;
    for (int q : {1, 2, 4})
        if (a.dipStd_deg[static_cast<std::size_t>(q)] <
            a.dipStd_deg[static_cast<std::size_t>(a.best)])
            a.best = q;
    if (a.dipStd_deg[0] <= a.dipStd_deg[static_cast<std::size_t>(a.best)] + kDipTie_deg) a.best = 0;
    for (int q : {1, 2, 4})
        if (a.best != 0 && q != a.best &&
            a.dipStd_deg[static_cast<std::size_t>(q)] <=
                a.dipStd_deg[static_cast<std::size_t>(a.best)] + kDipTie_deg)
            a.alsoPossible = q;
    a.valid = a.samples >= settings.agreementMinStillSamples &&
              a.attitudeSpread_deg >= settings.agreementMinAttitude_deg;
    return a;
}

}  // namespace pednav::calibration
