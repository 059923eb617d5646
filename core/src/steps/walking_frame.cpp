// Levelling and the frontal axis (pns-method.md §2).
#include "pednav/core/walking_frame.hpp"

#include <algorithm>
#include <cmath>

namespace pednav {

Eigen::Vector3d mountingAxis_sensor(Mounting m) {
    switch (m) {
        case Mounting::MinusX:
            return {-1, 0, 0};
        case Mounting::PlusY:
            return {0, 1, 0};
        case Mounting::MinusY:
            return {0, -1, 0};
        case Mounting::PlusZ:
            return {0, 0, 1};
        case Mounting::MinusZ:
            return {0, 0, -1};
        case Mounting::PlusX:
        case Mounting::Auto:
        default:
            return {1, 0, 0};
    }
}

Mounting nearestMounting(const Eigen::Vector3d& v_sensor, double* angle_deg) {
    Eigen::Index k = 0;
    v_sensor.cwiseAbs().maxCoeff(&k);
    const bool neg = v_sensor[k] < 0.0;
    static constexpr Mounting kAxes[3][2] = {{Mounting::PlusX, Mounting::MinusX},
                                             {Mounting::PlusY, Mounting::MinusY},
                                             {Mounting::PlusZ, Mounting::MinusZ}};
    if (angle_deg) {
        const double n = v_sensor.norm();
        *angle_deg = n > 0.0 ? std::acos(std::clamp(std::abs(v_sensor[k]) / n, 0.0, 1.0)) * 180.0 /
                                   3.14159265358979323846
                             : 0.0;
    }
    return kAxes[k][neg ? 1 : 0];
}

Eigen::Vector3d levelledFrontal(const Eigen::Vector3d& frontalHint_sensor,
                                const Eigen::Vector3d& up_sensor, double horizontalMin) {
    const Eigen::Vector3d f = frontalHint_sensor - frontalHint_sensor.dot(up_sensor) * up_sensor;
    const double fn = f.norm();
    if (fn >= horizontalMin * frontalHint_sensor.norm() && fn > 0.0) return f / fn;
    // Hint nearly vertical: the sensor axis most perpendicular to up.
    Eigen::Index i = 0;
    up_sensor.cwiseAbs().minCoeff(&i);
    Eigen::Vector3d e = Eigen::Vector3d::Zero();
    e[i] = 1.0;
    return (e - e.dot(up_sensor) * up_sensor).normalized();
}

Eigen::Matrix3d walkingFrameFromGravity(const Eigen::Vector3d& gravity_sensor,
                                        const Eigen::Vector3d& frontalHint_sensor) {
    const double gn = gravity_sensor.norm();
    const Eigen::Vector3d up =
        gn > 0 ? Eigen::Vector3d(gravity_sensor / gn) : Eigen::Vector3d(0, 0, 1);
    const Eigen::Vector3d f = levelledFrontal(frontalHint_sensor, up);
    const Eigen::Vector3d l = up.cross(f);  // y = z × x: positive to the left
    Eigen::Matrix3d R_walk_sensor;
    R_walk_sensor.row(0) = f.transpose();
    R_walk_sensor.row(1) = l.transpose();
    R_walk_sensor.row(2) = up.transpose();
    return R_walk_sensor;
}

FrontalAxisEstimator::FrontalAxisEstimator(double stepFrequency_hz)
    : invOmega_(1.0 / (2.0 * 3.14159265358979323846 * stepFrequency_hz)) {}

void FrontalAxisEstimator::reset() {
    c0_.setZero();
    c1_.setZero();
    c1Centred_.setZero();
    hPrevSensor_.setZero();
    n_ = 0;
}

bool FrontalAxisEstimator::axis(Eigen::Vector3d& axis_sensor) const {
    if (n_ == 0) return false;
    const Eigen::Matrix3d M = c0_ * c0_.transpose() + c1_ * c1_.transpose();
    if (!(M.trace() > 0)) return false;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
    Eigen::Vector3d d = es.eigenvectors().col(2);
    const double ref = std::abs(d.dot(c1Centred_)) > 1e-12 ? d.dot(c1Centred_) : d.dot(c0_);
    if (ref < 0) d = -d;
    axis_sensor = d;
    return true;
}

}  // namespace pednav
