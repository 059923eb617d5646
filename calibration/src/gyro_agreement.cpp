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
                                      const CalibrationSettings& settings) {
    GyroFieldAgreement a;
    // Low-passed field (calibrated) and rate, on the samples that have both; a gap longer
    // than 0.1 s restarts the filters.
    struct Point {
        double t;
        Eigen::Vector3d b, w;
    };
    std::vector<Point> pts;
    pts.reserve(samples.size());
    for (const ImuSample& s : samples) {
        if (!s.mag.allFinite() || !s.gyro_rps.allFinite() || s.gyroVerticalOnly) continue;
        const Eigen::Vector3d b = matrix * (s.mag - offset);
        if (pts.empty() || !(s.time_s - pts.back().t > 0.0) || s.time_s - pts.back().t > 0.1) {
            pts.push_back({s.time_s, b, s.gyro_rps});
            continue;
        }
        const double k =
            1.0 - std::exp(-2.0 * kPi * settings.agreementLowPass_hz * (s.time_s - pts.back().t));
        const Point& p = pts.back();
        pts.push_back({s.time_s, p.b + k * (b - p.b), p.w + k * (s.gyro_rps - p.w)});
    }
    std::array<double, 8> dot{};
    std::array<double, 8> predSq{};
    double rateSq = 0.0, fieldTurn = 0.0;  // [rad]
    Eigen::Vector3d turnRef = Eigen::Vector3d::Constant(NAN);
    std::size_t used = 0;
    for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
        const double dt = pts[i + 1].t - pts[i - 1].t;
        if (!(dt > 0.0 && dt < 0.2)) continue;
        const Eigen::Vector3d db = (pts[i + 1].b - pts[i - 1].b) / dt;
        const double norm = pts[i].b.norm();
        if (!(norm > 0.0)) continue;
        rateSq += db.squaredNorm();
        for (int p = 0; p < 8; ++p) {
            const Eigen::Vector3d pred = -(signs(p).cwiseProduct(pts[i].w)).cross(pts[i].b);
            dot[static_cast<std::size_t>(p)] += db.dot(pred);
            predSq[static_cast<std::size_t>(p)] += pred.squaredNorm();
        }
        // The field's turn, counted in steps of kTurnStep_rad so that its noise adds nothing.
        const Eigen::Vector3d u = pts[i].b / norm;
        if (!turnRef.allFinite()) turnRef = u;
        const double step = std::acos(std::clamp(u.dot(turnRef), -1.0, 1.0));
        if (step >= kTurnStep_rad) {
            fieldTurn += step;
            turnRef = u;
        }
        ++used;
    }
    for (int p = 0; p < 8; ++p) {
        const auto k = static_cast<std::size_t>(p);
        const double d = std::sqrt(rateSq * predSq[k]);
        a.correlation[k] = d > 0.0 ? dot[k] / d : 0.0;
        if (a.correlation[k] > a.correlation[static_cast<std::size_t>(a.best)]) a.best = p;
    }
    a.rotationSeen_deg = fieldTurn * 180.0 / kPi;
    a.valid = used >= 100 && a.rotationSeen_deg >= settings.agreementMinRotation_deg;
    return a;
}

}  // namespace pednav::calibration
