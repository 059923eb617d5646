// The walking frame: levelling from the accelerometer and the frontal axis
// (pns-method.md §2).
//
// Walking frame: x frontal (forward), y lateral (positive to the left), z
// vertical (up). The vertical is the direction of the slowly low-passed
// specific force (gravity); the frontal axis is either a signed sensor axis
// (the mounting setting) or found automatically, projected on the horizontal.
#pragma once

#include <cmath>

#include <Eigen/Dense>

#include "pednav/core/recording.hpp"

namespace pednav {

/// The unit vector of a signed sensor axis (+x → (1,0,0)); Auto gives +x.
Eigen::Vector3d mountingAxis_sensor(Mounting m);
/// The signed sensor axis nearest to `v_sensor` (the largest |component|, its sign), and the
/// angle between them [°] when `angle_deg` is given.
Mounting nearestMounting(const Eigen::Vector3d& v_sensor, double* angle_deg = nullptr);

/// The frontal unit vector (sensor frame) that the axis `frontalHint_sensor` gives on the
/// horizontal plane of the unit vector `up_sensor`: the hint's horizontal part, or, when that
/// keeps less than `horizontalMin` of the hint's length (a nearly vertical hint), the most
/// horizontal sensor axis's (§2, StepSettings::frontalHorizontalMin).
Eigen::Vector3d levelledFrontal(const Eigen::Vector3d& frontalHint_sensor,
                                const Eigen::Vector3d& up_sensor, double horizontalMin = 0.2);

/// Rotation from the sensor frame to the walking frame: rows are the frontal,
/// lateral (left) and up unit vectors expressed in the sensor frame.
/// `gravity_sensor` is the mean specific force (points up); the frontal row is
/// levelledFrontal() of `frontalHint_sensor`.
Eigen::Matrix3d walkingFrameFromGravity(const Eigen::Vector3d& gravity_sensor,
                                        const Eigen::Vector3d& frontalHint_sensor);

/// Rate about the vertical, counter-clockwise seen from above (ω·up) [rad/s]: a 3-axis gyro
/// (`gyroAxes` 3) on the up vector, or a single gyro about sensor z (`gyroAxes` 1,
/// gyro_sensor.z()) scaled by the tilt (§11: scale factor 1 once the tilt is known; |up_z|
/// taken as at least 0.3). The step detector and the heading read the gyro alike.
inline double verticalRate_rps(const Eigen::Vector3d& gyro_sensor, int gyroAxes,
                               const Eigen::Vector3d& up_sensor) {
    if (gyroAxes >= 3) return gyro_sensor.dot(up_sensor);
    const double uz =
        std::abs(up_sensor.z()) > 0.3 ? up_sensor.z() : (up_sensor.z() < 0 ? -0.3 : 0.3);
    return gyro_sensor.z() / uz;
}

/// Automatic mounting (§2): the frontal direction is the horizontal direction
/// whose acceleration co-varies with the vertical acceleration at the step
/// frequency (in phase and in quadrature). The lateral sway of forward walking
/// oscillates once per stride, i.e. at half that frequency, so it does not
/// contribute. The axis is learnt over the first walking seconds (the
/// calibration walk) and then frozen; the sign is chosen by the caller so that
/// steps come out forward.
class FrontalAxisEstimator {
  public:
    /// `stepFrequency_hz`: nominal step frequency weighting the quadrature term.
    explicit FrontalAxisEstimator(double stepFrequency_hz = 1.8);
    void reset();
    /// One sample: filtered specific force (sensor frame), up unit vector,
    /// vertical dynamic acceleration and its time derivative as the backward difference
    /// (v_k − v_{k−1}) / dt.
    void update(const Eigen::Vector3d& acc_sensor, const Eigen::Vector3d& up_sensor,
                double vertical_ms2, double verticalRate_ms3) {
        const Eigen::Vector3d h = acc_sensor - acc_sensor.dot(up_sensor) * up_sensor;
        if (n_ == 0) hPrevSensor_ = h;
        c0_ += h * vertical_ms2;
        c1_ += h * (verticalRate_ms3 * invOmega_);
        // The backward difference is the derivative half a sample earlier: for the sign it
        // is paired with the mean of this and the previous horizontal acceleration. At 25 Hz
        // half a sample is 13° of a 1.8 Hz step, enough to flip the sign for a walker whose
        // frontal and vertical fundamentals are nearly in antiphase (IPOL subject 5).
        c1Centred_ += (0.5 * (h + hPrevSensor_)) * (verticalRate_ms3 * invOmega_);
        hPrevSensor_ = h;
        ++n_;
    }
    /// The axis (unit, sensor frame), sign such that the quadrature term is
    /// positive (frontal leads vertical; the time-aligned term decides the sign);
    /// false when there is no evidence yet.
    bool axis(Eigen::Vector3d& axis_sensor) const;

  private:
    double invOmega_;
    Eigen::Vector3d c0_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d c1_ = Eigen::Vector3d::Zero();
    Eigen::Vector3d c1Centred_ = Eigen::Vector3d::Zero();    ///< quadrature, time-aligned (sign)
    Eigen::Vector3d hPrevSensor_ = Eigen::Vector3d::Zero();  ///< previous horizontal acceleration
    long long n_ = 0;
};

}  // namespace pednav
