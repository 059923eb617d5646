// Step-length factors and mounting (step_length.hpp, pns-method.md §2, §9).
#include "pednav/calibration/step_length.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "pednav/core/walking_frame.hpp"

namespace pednav::calibration {

namespace {
constexpr double kPi = 3.14159265358979323846;

double root4(double r) {
    return std::pow(std::max(r, 0.0), 0.25);
}

int typeIndex(StepType t) {
    switch (t) {
        case StepType::Backward:
            return 1;
        case StepType::Left:
        case StepType::Right:
            return 2;
        default:
            return 0;
    }
}
}  // namespace

double StepLengthFactors::factor(StepType t) const {
    switch (typeIndex(t)) {
        case 1:
            return backwardK;
        case 2:
            return lateralK;
        default:
            return forwardK;
    }
}

double StepLengthFactors::length_m(const StepAmplitude& s) const {
    return factor(s.type) * s.lengthWeight * root4(s.verticalRange_mps2);
}

StepLengthFactors fitStepFactors(const KnownWalk& walk, const StepLengthSettings& s) {
    return fitStepFactors(std::vector<KnownWalk>{walk}, s);
}

StepLengthFactors fitStepFactors(const std::vector<KnownWalk>& walks, const StepLengthSettings& s) {
    if (walks.empty()) throw std::invalid_argument("fitStepFactors: no walk");
    const double ratio[3] = {1.0, s.backwardRatio, s.lateralRatio};
    Eigen::MatrixXd A(static_cast<Eigen::Index>(walks.size()), 3);
    Eigen::VectorXd L(static_cast<Eigen::Index>(walks.size()));
    double total = 0, totalL = 0;
    for (std::size_t w = 0; w < walks.size(); ++w) {
        if (walks[w].steps.empty() || !(walks[w].length_m > 0))
            throw std::invalid_argument("fitStepFactors: each walk needs steps and a length > 0");
        Eigen::Vector3d sums = Eigen::Vector3d::Zero();
        for (const auto& st : walks[w].steps)
            sums[typeIndex(st.type)] += st.lengthWeight * root4(st.verticalRange_mps2);
        A.row(static_cast<Eigen::Index>(w)) = sums.transpose();
        L[static_cast<Eigen::Index>(w)] = walks[w].length_m;
        total += sums[0] * ratio[0] + sums[1] * ratio[1] + sums[2] * ratio[2];
        totalL += walks[w].length_m;
    }
    StepLengthFactors f;
    // Per-type least squares on the types present, when well conditioned.
    std::vector<int> present;
    for (int k = 0; k < 3; ++k)
        if (A.col(k).norm() > 0) present.push_back(k);
    if (walks.size() >= present.size() && present.size() > 1) {
        Eigen::MatrixXd Ap(A.rows(), static_cast<Eigen::Index>(present.size()));
        for (std::size_t k = 0; k < present.size(); ++k)
            Ap.col(static_cast<Eigen::Index>(k)) = A.col(present[k]);
        Eigen::JacobiSVD<Eigen::MatrixXd> svd(Ap, Eigen::ComputeThinU | Eigen::ComputeThinV);
        const auto sv = svd.singularValues();
        if (sv[sv.size() - 1] > 0 && sv[0] / sv[sv.size() - 1] < 1e3) {
            const Eigen::VectorXd k = svd.solve(L);
            if ((k.array() > 0).all()) {
                double K[3] = {0, 0, 0};
                for (std::size_t i = 0; i < present.size(); ++i)
                    K[present[i]] = k[static_cast<Eigen::Index>(i)];
                f.forwardK =
                    K[0] > 0 ? K[0] : (K[1] > 0 ? K[1] / s.backwardRatio : K[2] / s.lateralRatio);
                f.backwardK = K[1] > 0 ? K[1] : f.forwardK * s.backwardRatio;
                f.lateralK = K[2] > 0 ? K[2] : f.forwardK * s.lateralRatio;
                f.source = "walks";
                return f;
            }
        }
    }
    if (!(total > 0)) throw std::invalid_argument("fitStepFactors: zero step amplitudes");
    f.forwardK = totalL / total;
    f.backwardK = f.forwardK * s.backwardRatio;
    f.lateralK = f.forwardK * s.lateralRatio;
    f.source = "walk";
    return f;
}

StepLengthFactors factorsFromHeight(double height_m, double medianRange_mps2,
                                    const StepLengthSettings& s) {
    if (!(height_m > 0)) throw std::invalid_argument("factorsFromHeight: height must be > 0");
    const double range = medianRange_mps2 > 0 ? medianRange_mps2 : s.referenceRange_mps2;
    StepLengthFactors f;
    f.forwardK = s.heightRatio * height_m / root4(range);
    f.backwardK = f.forwardK * s.backwardRatio;
    f.lateralK = f.forwardK * s.lateralRatio;
    f.source = "height";
    return f;
}

MountingEstimate estimateMounting(const std::vector<double>& time_s,
                                  const std::vector<Eigen::Vector3d>& acc_mps2,
                                  const Eigen::Matrix3d& R_level_sensor, double lagMax_s) {
    MountingEstimate e;
    const std::size_t n = std::min(time_s.size(), acc_mps2.size());
    if (n < 50) return e;
    std::vector<Eigen::Vector3d> a;
    a.reserve(n);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
        a.push_back(R_level_sensor * acc_mps2[i]);
        mean += a.back();
    }
    mean /= static_cast<double>(n);
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (auto& v : a) {
        v -= mean;
        C += v.head<2>() * v.head<2>().transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(C);
    const Eigen::Vector2d ev = es.eigenvalues();
    Eigen::Vector2d dir = es.eigenvectors().col(1);
    e.anisotropy = ev[0] > 0 ? ev[1] / ev[0] : INFINITY;
    // Sign: frontal leads vertical -> antisymmetric part of the cross-correlation > 0.
    const double dt = (time_s[n - 1] - time_s[0]) / static_cast<double>(n - 1);
    if (!(dt > 0)) return e;  // no time span: no evidence
    // Lags beyond a quarter of the record carry no evidence (and would make the loop quadratic).
    const int maxLag = static_cast<int>(
        std::clamp<double>(std::lround(lagMax_s / dt), 1.0, std::max<double>(1.0, n / 4.0)));
    std::vector<double> f(n), v(n);
    for (std::size_t i = 0; i < n; ++i) {
        f[i] = dir.dot(a[i].head<2>());
        v[i] = a[i].z();
    }
    double anti = 0, total = 0;
    for (int lag = 1; lag <= maxLag; ++lag) {
        double cp = 0, cm = 0;
        for (std::size_t i = 0; i + static_cast<std::size_t>(lag) < n; ++i) {
            cp += f[i] * v[i + static_cast<std::size_t>(lag)];  // v later than f
            cm += f[i + static_cast<std::size_t>(lag)] * v[i];  // f later than v
        }
        anti += cp - cm;
        total += std::abs(cp) + std::abs(cm);
    }
    if (anti < 0) dir = -dir;
    e.signConfidence = total > 0 ? std::abs(anti) / total : 0.0;
    e.frontalAngle_deg = std::atan2(dir.y(), dir.x()) * 180.0 / kPi;
    e.frontal_sensor = R_level_sensor.transpose() * Eigen::Vector3d(dir.x(), dir.y(), 0.0);
    e.nearestAxis = nearestMounting(e.frontal_sensor, &e.angleToAxis_deg);
    e.ok = true;
    return e;
}

}  // namespace pednav::calibration
