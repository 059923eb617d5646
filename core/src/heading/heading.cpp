// The streaming heading pipeline (pns-method.md §2, §10-13).
#include "pednav/core/heading.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>

namespace pednav {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
}  // namespace

struct HeadingEstimator::Impl {
    explicit Impl(const HeadingSettings& st) : s(st) { reset(); }

    HeadingSettings s;
    std::unique_ptr<AzimuthFilter> filter;
    std::optional<DisturbanceDetector> det;
    HeadingSample out;

    bool started = false, init = false;
    bool gapPending = false;  ///< bridgeGap(): the next sample follows a silence
    double t0 = 0.0, lastT = 0.0;
    // reference (still) period (docs/heading.md, "Reference period")
    /// Sums of a still stretch.
    struct RefSums {
        double n = 0.0, magCount = 0.0, normSum = 0.0;
        Eigen::Vector3d acc{Eigen::Vector3d::Zero()}, gyro{Eigen::Vector3d::Zero()},
            mag{Eigen::Vector3d::Zero()};
        double first_s = 0.0, last_s = 0.0;  ///< first and last sample in the sums
        double span() const { return n > 0.0 ? last_s - first_s : 0.0; }
    };
    RefSums ref;  ///< the current stretch without its last referenceMotionMargin_s
    /// The current stretch's last referenceMotionMargin_s, not yet in `ref` (replayed as the
    /// first samples of the heading when motion ends the period).
    std::deque<HeadingInput> refRecent;
    double refCount = 0.0, accNormMean = 0.0;  ///< the motion test's means over the stretch
    Eigen::Vector3d gyroMean{Eigen::Vector3d::Zero()};
    double refStart_s = 0.0;  ///< the current stretch starts here (a restart skips a margin)
    double refSeen = 0.0;     ///< samples since the first, restarts included (for the rate)
    /// The longest stretch of at least minReference_s that the search gave up, and every
    /// sample since its sums end: the period when the search ends in motion.
    std::optional<RefSums> fallback;
    std::deque<HeadingInput> sinceFallback;
    /// Bound on the two buffers (time stamps that do not advance would not drain them).
    static constexpr std::size_t kMaxReferenceBuffer = std::size_t(1) << 16;
    // levelling
    Eigen::Vector3d lp{Eigen::Vector3d::Zero()};  ///< low-pass specific force (sensor frame)
    double lpTime_s = 0.0;
    Eigen::Vector3d up_sensor{Eigen::Vector3d::UnitZ()};
    Eigen::Vector3d gyroBias_sensor{
        Eigen::Vector3d::Zero()};  ///< 3-axis bias from the still period
    double gyroOnly = 0.0, gyroOnlyBias = 0.0;
    double refNorm = 0.0, refDip = NAN;
    HeadingReference refInfo;
    double lastFlag_s = -1e300;
    double turnRate = 0.0;  ///< 0.5 s mean of the azimuth rate (tilt-correction gate) [rad/s]
    // heading updates at compassRate_hz (the magnetometer side)
    int compassEvery = 1;   ///< samples per heading update
    double gyroTurn = 0.0;  ///< bias-corrected gyro turn since the last heading update [rad]
    double invTurnSmoothing = 2.0, invTiltCorrection = 0.2;  ///< reciprocals of the settings [1/s]
    double compassLast = NAN;  ///< compass azimuth at the last heading update [rad]
    double fusedOffset = 0.0;  ///< fused − gyro at the last heading update [rad]
    // Since the last epoch (docs/heading.md §Heading epochs)
    int sinceEpoch = 0;      ///< samples since the last epoch
    int epochSamples = 0;    ///< samples accumulated
    double epochDt = 0.0;    ///< time since the last epoch [s]
    double epochTurn = 0.0;  ///< ∫ measured azimuth rate (bias included) [rad]
    double epochYaw = 0.0;   ///< ∫ bias-corrected yaw rate of the 3-axis gyro [rad]
    Eigen::Vector3d epochAcc{Eigen::Vector3d::Zero()};  ///< Σ specific force [m/s²]
    bool pendingExtrapolation = false;  ///< out's azimuths are those of the last epoch
    bool pendingMag = false;            ///< the sample waiting for extrapolate() had a field

    void reset() {
        filter = makeAzimuthFilter(s.fusion, s.exponential, s.kalman);
        det.reset();
        out = {};
        started = init = gapPending = false;
        t0 = lastT = 0.0;
        restartReference(0.0);
        refSeen = 0.0;
        fallback.reset();
        sinceFallback.clear();
        lp.setZero();
        lpTime_s = 0.0;
        up_sensor = Eigen::Vector3d::UnitZ();
        gyroBias_sensor.setZero();
        gyroOnly = gyroOnlyBias = 0.0;
        refNorm = 0.0;
        refDip = NAN;
        refInfo = {};
        lastFlag_s = -1e300;
        turnRate = 0.0;
        compassEvery = 1;
        gyroTurn = fusedOffset = 0.0;
        compassLast = NAN;
        resetEpoch();
        pendingExtrapolation = pendingMag = false;
        invTurnSmoothing = 1.0 / std::max(s.turnRateSmoothing_s, 1e-6);
        invTiltCorrection = 1.0 / std::max(s.tiltCorrection_s, 1e-6);
    }

    /// Frontal (x) and left (y) horizontal vectors of the walking frame, sensor frame, of a
    /// common length (not 1); returns |x|².
    double walkingAxesUnscaled(const Eigen::Vector3d& up, Eigen::Vector3d& x,
                               Eigen::Vector3d& y) const {
        x = s.frontal_sensor - s.frontal_sensor.dot(up) * up;
        double x2 = x.squaredNorm();
        if (x2 < 0.04) {  // hint within 11.5° of vertical: the most horizontal sensor axis
            int k = 0;
            up.cwiseAbs().minCoeff(&k);
            const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
            x = e - e.dot(up) * up;
            x2 = x.squaredNorm();
        }
        y = up.cross(x);
        return x2;
    }
    /// Frontal (x) and left (y) horizontal unit vectors of the walking frame, sensor frame.
    void walkingAxes(const Eigen::Vector3d& up, Eigen::Vector3d& x, Eigen::Vector3d& y) const {
        const double x2 = walkingAxesUnscaled(up, x, y);
        const double k = 1.0 / std::sqrt(x2);  // one square root and one division
        x *= k;
        y *= k;
    }

    /// The compass calibration (§14) applied to a raw field: sensor frame, field unit.
    Eigen::Vector3d calibratedField(const Eigen::Vector3d& raw) const {
        return s.magMatrix * (raw - s.magOffset);
    }
    /// A calibrated field in the levelled walking frame (x frontal, y left, z up).
    Eigen::Vector3d levelled(const Eigen::Vector3d& b, const Eigen::Vector3d& up) const {
        Eigen::Vector3d x, y;
        walkingAxes(up, x, y);
        return {b.dot(x), b.dot(y), b.dot(up)};
    }
    /// Calibrated field in the levelled walking frame (x frontal, y left, z up).
    Eigen::Vector3d levelField(const Eigen::Vector3d& raw, const Eigen::Vector3d& up) const {
        return levelled(calibratedField(raw), up);
    }

    /// Compass azimuth of a horizontal field (left component y, frontal x, any common
    /// scale), declination added [rad, 0..2π).
    double compassOf(double y, double x) const {
        return wrapTwoPi(atan2Fast(y, x) + s.declination_deg * kDeg);
    }
    double compassOf(const Eigen::Vector3d& bl) const { return compassOf(bl.y(), bl.x()); }

    /// Measured azimuth rate (clockwise positive, bias included) [rad/s].
    static double azimuthRate(const HeadingInput& in, const Eigen::Vector3d& up) {
        return -verticalRate_rps(in.gyro_sensor, in.gyroAxes, up);
    }

    void resetEpoch() {
        sinceEpoch = 0;
        clearEpochSums();
    }
    void clearEpochSums() {
        epochSamples = 0;
        epochDt = epochTurn = epochYaw = 0.0;
        epochAcc.setZero();
    }

    /// Low-pass of the specific force over dt (the running time lpTime_s is kept by update):
    /// a running mean over the first time constant, then exponential (as SlowLowPass).
    void lowPass(const Eigen::Vector3d& acc, double dt) {
        const double tau = 1.0 / (2.0 * kPi * std::max(s.gravityCutoff_hz, 1e-6));
        const double k = std::max(dt / (tau + dt), dt / std::max(lpTime_s, dt));
        lp += std::min(1.0, k) * (acc - lp);
    }

    /// A new still stretch starts at t (HeadingSettings::referenceMinStill_s).
    void restartReference(double t) {
        ref = {};
        refRecent.clear();
        refCount = accNormMean = 0.0;
        gyroMean.setZero();
        refStart_s = t;
    }

    /// The oldest sample of the stretch's margin joins its sums.
    void addReference() {
        const HeadingInput& r = refRecent.front();
        if (ref.n == 0.0) ref.first_s = r.time_s;
        ref.n += 1.0;
        ref.acc += r.acc_sensor;
        ref.gyro += r.gyro_sensor;
        if (r.hasMag) {
            const Eigen::Vector3d bcal = calibratedField(r.mag_sensor);
            ref.mag += bcal;
            ref.normSum += bcal.norm();
            ref.magCount += 1.0;
        }
        ref.last_s = r.time_s;
        refRecent.pop_front();
    }

    /// A sample after the fallback stretch (kept for its replay).
    void keepSinceFallback(const HeadingInput& in) {
        if (!fallback) return;
        sinceFallback.push_back(in);
        if (sinceFallback.size() > kMaxReferenceBuffer) {
            fallback.reset();
            sinceFallback.clear();
        }
    }

    /// The output while the reference period runs.
    const HeadingSample& initialising(const HeadingInput& in) {
        const bool hasGyro = in.gyroAxes > 0;
        up_sensor = (ref.n > 0.0 ? Eigen::Vector3d(ref.acc / ref.n) : in.acc_sensor).normalized();
        out.initialised = false;
        out.epoch = true;
        pendingExtrapolation = false;
        out.up_sensor = up_sensor;
        out.compass_rad = in.hasMag ? compassOf(levelField(in.mag_sensor, up_sensor)) : NAN;
        out.gyro_rad = hasGyro ? (in.hasMag ? out.compass_rad : 0.0) : NAN;
        out.fused_rad = in.hasMag ? out.compass_rad : out.gyro_rad;
        out.flags = {};
        out.disturbed = false;
        out.fusion = {};
        out.fusion.cell = FusionCell::Initialising;
        return out;
    }

    void finishReference(const HeadingInput& in, bool still) {
        const double elapsed = std::max(in.time_s - t0, 1e-3);
        const double n = ref.n;
        up_sensor = (ref.acc / n).normalized();
        lp = ref.acc / n;
        // A period that was not still: its mean rate is the motion's (a walk's 0.5 s can turn
        // by tens of degrees per second), so no bias rather than that.
        if (in.gyroAxes >= 3)
            gyroBias_sensor = still ? Eigen::Vector3d(ref.gyro / n) : Eigen::Vector3d::Zero();
        double bias = 0.0;  // azimuth-rate bias [rad/s]
        HeadingInput mean = in;
        mean.gyro_sensor = ref.gyro / n;
        if (in.gyroAxes > 0 && still) bias = azimuthRate(mean, up_sensor);
        if (s.gyroBias_dps) bias = -*s.gyroBias_dps * kDeg;  // bias about up → azimuth-rate bias
        double az = 0.0;
        if (ref.magCount > 0.0) {
            const Eigen::Vector3d blev =
                levelled(ref.mag / ref.magCount, up_sensor);  // calibrated already
            az = compassOf(blev);
            refNorm = s.referenceNorm > 0.0 ? s.referenceNorm : ref.normSum / ref.magCount;
            refDip = std::isfinite(s.referenceDip_deg)
                         ? s.referenceDip_deg
                         : std::atan2(-blev.z(), std::hypot(blev.x(), blev.y())) / kDeg;
        }
        // The rate over the period, to 1 mHz: time stamps that differ in their last bits (a
        // live grid, a file) give the same rate, and the same filters.
        const double rate_hz =
            refSeen > 1.0 ? std::round((refSeen - 1.0) / elapsed * 1000.0) / 1000.0 : 100.0;
        const double sampleRate_hz = std::clamp(rate_hz, 1.0, 2000.0);
        compassEvery =
            s.compassRate_hz > 0.0
                ? std::max(1, static_cast<int>(std::lround(sampleRate_hz / s.compassRate_hz)))
                : 1;
        gyroTurn = fusedOffset = 0.0;
        resetEpoch();
        det.emplace(sampleRate_hz / compassEvery, s.disturbance);
        det->setReference(refNorm, refDip);
        refInfo.ended = true;
        refInfo.still = still;
        refInfo.start_s = ref.first_s;
        refInfo.end_s = ref.last_s;
        refInfo.gyroBias_dps = in.gyroAxes > 0 ? (bias == 0.0 ? 0.0 : -bias / kDeg) : NAN;
        filter->initialise(az, bias);
        gyroOnly = az;
        gyroOnlyBias = bias;
        init = true;
    }

    const HeadingSample& advance(const HeadingInput& in) {
        double dt = started ? in.time_s - lastT : 0.0;
        if (!(dt > 0.0)) dt = 0.0;
        if (!started) {
            t0 = refStart_s = in.time_s;
            started = true;
        }
        lastT = in.time_s;
        if (gapPending && init) {
            // After a silence (bridgeGap): nothing integrates it, the filter's azimuth gets
            // the variance of a turn it may hide (bridgeTurnSigma_deg), and the field tests'
            // windows start again.
            gapPending = false;
            filter->bridge(std::pow(s.bridgeTurnSigma_deg * kDeg, 2));
            det->reset();
            det->setReference(refNorm, refDip);
            dt = 0.0;
        }
        // The low-pass clock (its running-mean phase) runs from the first sample.
        lpTime_s = lpTime_s <= 0.0 ? 1e-9 : lpTime_s + dt;
        out.time_s = in.time_s;
        const bool hasGyro = in.gyroAxes > 0;

        if (!init) {
            refSeen += 1.0;
            if (in.time_s < refStart_s) {  // a restart's margin: the unit may still be settling
                keepSinceFallback(in);
                return initialising(in);
            }
            const double an = in.acc_sensor.norm();
            const bool gyroMoving =
                hasGyro && s.stillGyroTolerance_dps > 0.0 && refCount > 0.0 &&
                (in.gyro_sensor - gyroMean).norm() > s.stillGyroTolerance_dps * kDeg;
            const bool moving =
                refCount > 0.0 &&
                (std::abs(an - accNormMean) > s.stillAccTolerance_ms2 || gyroMoving);
            refInfo.motionSeen = refInfo.motionSeen || moving;
            const double elapsed = in.time_s - refStart_s;
            // The still stretch so far without its last referenceMotionMargin_s.
            const double stillSpan = elapsed - s.referenceMotionMargin_s;
            if (moving && stillSpan < s.referenceMinStill_s &&
                in.time_s - t0 < s.referenceSearch_s) {
                // Too short a still stretch: look on, from a margin after the motion; the
                // longest one given up (of minReference_s) stays at hand.
                if (ref.n > 0.0 && ref.span() >= s.minReference_s &&
                    (!fallback || ref.span() > fallback->span())) {
                    fallback = ref;
                    sinceFallback = refRecent;
                }
                restartReference(in.time_s + s.referenceMotionMargin_s);
                keepSinceFallback(in);
                return initialising(in);
            }
            if (refCount > 0.0 &&
                (elapsed >= s.referenceWindow_s || (moving && elapsed >= s.minReference_s))) {
                // Motion: the last referenceMotionMargin_s stay out when enough remains, and
                // the heading starts before them (they are replayed); the window's end
                // without motion: all of it was still. Motion after too short a stretch, once
                // the search is over: the longer stretch the search gave up, if any. A period
                // with less than minReference_s before its margin is motion (`still` false):
                // it gives no gyro bias (finishReference).
                std::deque<HeadingInput> replay;
                bool still = !moving || stillSpan >= s.minReference_s;
                if (moving && stillSpan < s.referenceMinStill_s && fallback &&
                    fallback->span() > stillSpan) {
                    ref = *fallback;
                    replay.swap(sinceFallback);
                    still = true;
                } else {
                    const bool keepMargin = moving && stillSpan >= s.minReference_s && ref.n > 0.0;
                    if (!keepMargin)
                        while (!refRecent.empty()) addReference();
                    replay.swap(refRecent);
                }
                fallback.reset();
                sinceFallback.clear();
                finishReference(in, still);
                // The replayed samples with their own time (and low-pass clock).
                const double lpNow = lpTime_s;
                double prev = ref.last_s;
                for (const HeadingInput& r : replay) {
                    out.time_s = r.time_s;
                    lpTime_s = std::max(1e-9, lpNow - (in.time_s - r.time_s));
                    process(r, std::max(0.0, r.time_s - prev));
                    prev = std::max(prev, r.time_s);
                }
                lpTime_s = lpNow;
                out.time_s = in.time_s;
                return process(in, std::max(0.0, in.time_s - prev));
            }
            refRecent.push_back(in);
            while (!refRecent.empty() &&
                   (refRecent.front().time_s <= in.time_s - s.referenceMotionMargin_s ||
                    refRecent.size() > kMaxReferenceBuffer))
                addReference();
            refCount += 1.0;
            accNormMean += (an - accNormMean) / refCount;
            gyroMean += (in.gyro_sensor - gyroMean) / refCount;
            keepSinceFallback(in);
            return initialising(in);
        }
        return process(in, dt);
    }

    /// One sample once the reference period has ended.
    const HeadingSample& process(const HeadingInput& in, double dt) {
        const bool hasGyro = in.gyroAxes > 0;
        // At every sample (docs/heading.md §Heading epochs): the gyro propagates the up
        // vector (§2) and the measured azimuth rate is integrated; both are cheap.
        const bool gyroLevel = in.gyroAxes >= 3 && s.gyroLevelling;
        if (gyroLevel) {
            const Eigen::Vector3d w = in.gyro_sensor - gyroBias_sensor;
            up_sensor -= dt * w.cross(up_sensor);  // a world-fixed vector seen from the unit
            // −ω·up (bias included, §11) and −(ω − b)·up from one dot product each.
            const double rate = -in.gyro_sensor.dot(up_sensor);
            epochTurn += rate * dt;
            epochYaw += (rate + gyroBias_sensor.dot(up_sensor)) * dt;
        } else if (hasGyro) {
            epochTurn += azimuthRate(in, up_sensor) * dt;
        }
        epochAcc += in.acc_sensor;
        ++epochSamples;
        epochDt += dt;
        out.initialised = true;
        out.up_sensor = up_sensor;

        if (sinceEpoch != 0 && sinceEpoch < compassEvery) {
            // Between two epochs: flags, cell and filter states held (the azimuths follow
            // the gyro once extrapolate() is asked for them).
            ++sinceEpoch;
            out.epoch = false;
            out.compassUpdated = false;
            out.fusion.updated = false;
            pendingExtrapolation = hasGyro;
            pendingMag = in.hasMag;
            return holdDisturbed(in.time_s);
        }
        sinceEpoch = 1;
        out.epoch = true;
        pendingExtrapolation = false;
        runEpoch(in, gyroLevel);
        return holdDisturbed(in.time_s);
    }

    /// Between two epochs the three azimuths follow the gyro from their values at the
    /// last epoch (docs/heading.md §Heading epochs).
    const HeadingSample& extrapolate() {
        if (!pendingExtrapolation) return out;
        pendingExtrapolation = false;
        out.gyro_rad = wrapTwoPi(gyroOnly + epochTurn - gyroOnlyBias * epochDt);
        const double turn = epochTurn - filter->bias() * epochDt;
        out.fusion.gyro_rad = wrapTwoPi(filter->output().gyro_rad + turn);
        if (pendingMag) {
            out.compass_rad = wrapTwoPi(compassLast + gyroTurn + turn);
            out.fusion.fused_rad = wrapTwoPi(out.fusion.gyro_rad + fusedOffset);
        } else {
            out.fusion.fused_rad = out.fusion.gyro_rad;
        }
        out.fused_rad = out.fusion.fused_rad;
        return out;
    }

    /// One heading epoch (compassRate_hz): tilt correction of the up vector with the mean
    /// acceleration since the last epoch, the filter prediction over that interval, then
    /// the magnetometer side (levelled field, compass, disturbance tests, fusion decision).
    void runEpoch(const HeadingInput& in, bool gyroLevel) {
        const bool hasGyro = in.gyroAxes > 0;
        const double D = epochDt;
        const Eigen::Vector3d meanAcc = epochAcc * (1.0 / std::max(epochSamples, 1));
        if (gyroLevel) {
            const double yawRate = D > 0.0 ? epochYaw / D : 0.0;
            turnRate += std::min(1.0, D * invTurnSmoothing) * (yawRate - turnRate);
            const double an2 = meanAcc.squaredNorm();
            if (an2 > 1e-12 && std::abs(turnRate) < s.tiltTurnGate_dps * kDeg) {
                const double k = std::min(1.0, D * invTiltCorrection);
                up_sensor += k * (meanAcc * (1.0 / std::sqrt(an2)) - up_sensor);
            }
            // Back to unit length. Over one epoch the gyro propagation and the pull move
            // |up|² by far less than 10⁻³, so one Newton step of 1/√n² (relative error
            // (3/8)(n² − 1)², below 4·10⁻⁷) does it without a square root or a division.
            const double n2 = up_sensor.squaredNorm();
            if (std::abs(n2 - 1.0) < 1e-3)
                up_sensor *= 0.5 * (3.0 - n2);
            else if (n2 > 0.0)
                up_sensor *= 1.0 / std::sqrt(n2);
        } else {
            lowPass(meanAcc, D);
            if (lp.norm() > 1e-9) up_sensor = lp.normalized();
        }
        out.up_sensor = up_sensor;

        if (hasGyro) {
            filter->predict(D, D > 0.0 ? epochTurn / D : 0.0);
            gyroOnly = wrapTwoPi(gyroOnly + epochTurn - gyroOnlyBias * D);
            gyroTurn += epochTurn - filter->bias() * D;
            out.gyro_rad = gyroOnly;
        } else {
            out.gyro_rad = NAN;
        }
        clearEpochSums();

        out.compassUpdated = in.hasMag;
        if (in.hasMag) {
            // The compass needs only the direction of the field's horizontal part, and the
            // tests its horizontal norm and vertical component: the frontal axis is not
            // normalised (atan2 of a scaled pair; |b_h|² = |b|² − (b·up)²).
            const Eigen::Vector3d b = calibratedField(in.mag_sensor);
            Eigen::Vector3d x, y;
            walkingAxesUnscaled(up_sensor, x, y);
            const double bz = b.dot(up_sensor);
            const double compass = compassOf(b.dot(y), b.dot(x));
            const double h2 = b.squaredNorm() - bz * bz;
            compassLast = compass;
            out.compass_rad = compass;
            if (hasGyro) {
                out.flags = det->update(h2, bz, compass, gyroTurn, filter->azimuthDiff(compass),
                                        filter->sigma());
                out.fusion = filter->correct(D, true, compass, out.flags);
                out.fused_rad = out.fusion.fused_rad;
                fusedOffset = wrapPi(out.fusion.fused_rad - out.fusion.gyro_rad);
            } else {
                out.flags = det->updateFieldOnly(h2, bz);
                out.fusion = {};
                out.fusion.cell = FusionCell::CompassOnly;
                out.fused_rad = compass;
            }
            out.disturbance = det->state();
        } else {
            out.compass_rad = NAN;
            out.flags = {};
            if (hasGyro) {
                out.fusion = filter->correct(D, false, NAN, out.flags);
                out.fused_rad = out.fusion.fused_rad;
            } else {
                out.fusion = {};
                out.fusion.cell = FusionCell::CompassOnly;
                out.fused_rad = NAN;
            }
        }
        gyroTurn = 0.0;
    }

    const HeadingSample& holdDisturbed(double t) {
        if (out.flags.any()) lastFlag_s = t;
        out.disturbed = out.flags.any() || t - lastFlag_s < s.disturbance.holdAfter_s;
        return out;
    }
};

HeadingEstimator::HeadingEstimator(const HeadingSettings& settings)
    : d_(std::make_unique<Impl>(settings)) {}
HeadingEstimator::~HeadingEstimator() = default;
HeadingEstimator::HeadingEstimator(HeadingEstimator&&) noexcept = default;
HeadingEstimator& HeadingEstimator::operator=(HeadingEstimator&&) noexcept = default;
void HeadingEstimator::reset() {
    d_->reset();
}
const HeadingSample& HeadingEstimator::update(const HeadingInput& in) {
    d_->advance(in);
    return d_->extrapolate();
}
const HeadingSample& HeadingEstimator::advance(const HeadingInput& in) {
    return d_->advance(in);
}
const HeadingSample& HeadingEstimator::extrapolate() {
    return d_->extrapolate();
}
const HeadingSample& HeadingEstimator::sample() const {
    return d_->out;
}
const HeadingSettings& HeadingEstimator::settings() const {
    return d_->s;
}
const AzimuthFilter* HeadingEstimator::filter() const {
    return d_->filter.get();
}
double HeadingEstimator::referenceNorm() const {
    return d_->refNorm;
}
double HeadingEstimator::referenceDip_deg() const {
    return d_->refDip;
}
void HeadingEstimator::bridgeGap() {
    if (d_->init)
        d_->gapPending = true;
    else
        d_->reset();
}
const HeadingReference& HeadingEstimator::reference() const {
    return d_->refInfo;
}

}  // namespace pednav
