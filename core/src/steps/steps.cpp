// The PNS step pipeline (pns-method.md §2-9), streaming.
#include "pednav/core/steps.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "pednav/core/resample.hpp"

namespace pednav {

const char* stepAxisName(StepAxis a) {
    return a == StepAxis::Frontal ? "frontal" : "lateral";
}

const char* stepCorrectionName(StepCorrection c) {
    switch (c) {
        case StepCorrection::MergedDegenerate:
            return "merged";
        case StepCorrection::Reclassified:
            return "reclassified";
        case StepCorrection::MergedPivot:
            return "merged_pivot";
        case StepCorrection::ConfirmedOpening:
            return "confirmed_opening";
        default:
            return "none";
    }
}

namespace {

struct Sample {
    double t, f, l, v;  ///< 32 bytes: the ring's windows are scanned often, keep it compact
};

/// A step candidate in sample indices, with its evidence.
struct Candidate {
    Step step;
    std::int64_t s = 0, e = 0;  ///< sample indices of start and end
    double ownRange = 0.0;      ///< range on its own axis
    bool opening = false;       ///< openBoutStep: kept only if its bout walks backward
    int lane = 0;               ///< kFrontalLane, kLeftLane or kRightLane (LateralLane)
};

constexpr int kFrontalLane = 0, kLeftLane = 1, kRightLane = 2;  ///< Candidate::lane
constexpr double kRad = M_PI / 180.0;                           ///< degrees to radians
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

/// StepSettings::lateralBoutStartSearch: the searched interval before the end of the
/// rejected candidate, in lateral windows (a sidestep lasts about one window).
constexpr double kOpeningSearchMin_windows = 0.5;
constexpr double kOpeningSearchMax_windows = 1.3;  ///< without lateralMaxDurationFactor

struct StepDetector::Impl {
    StepSettings cfg;
    double rate = 100.0, dt = 0.01, delay_s = 0.0;
    IirCoefficients coeffs;
    IirFilter lp[3];
    SlowLowPass gravityLp;
    FrontalAxisEstimator axisEstimator;
    Eigen::Vector3d frontalDir = Eigen::Vector3d::UnitX();  // sensor frame, before projection
    double frontalSign = 1.0;
    bool autoMounting = false, learning = false;
    double learnedWalk_s = 0.0, nextAxisUpdate_s = 0.0;
    /// autoMountingReplay: time of the first sample, and of the first walking one (NaN: none)
    double firstSample_s = 0.0, walkStart_s = std::numeric_limits<double>::quiet_NaN();
    /// autoMountingReplay: the walk must start this long after the first sample (one time
    /// constant of the gravity low-pass, 1 / (2π gravityCutoff_hz): its vertical settled)
    double replaySettle_s = 0.0;
    double replayCos = 1.0;  ///< cos(autoMountingReplayAngle_deg)
    /// autoMountingReplay: end of the last step given out before the latest replay; steps
    /// the replayed detection makes final that start before it are not given out again
    double givenOutEnd = -1e300;

    // ring buffer of processed samples
    std::vector<Sample> ring;
    std::int64_t mask = 0, n = 0;
    StepDetectorState st;

    // StepSettings::turningStepRate_dps: the vertical angular rate, integrated
    bool haveGyro = false;        ///< a gyro sample has been pushed
    double yaw = 0.0;             ///< ∫ vertical rate [rad]
    std::vector<double> yawRing;  ///< yaw at each sample of the ring (raw time), with a gyro
    /// StepSettings::handlingTiltChange_deg: Σ of the filtered specific force (sensor frame)
    /// up to each sample, so that a window's mean costs one subtraction. A ring of its own,
    /// longer than the main one: a walk's first step can wait for the bout's 4th step (four
    /// step durations and mergeWait_s after its end), and its start window reaches 1.5
    /// durations back from its end.
    std::vector<Eigen::Vector3d> accSumRing;
    std::int64_t accMask = 0;
    Eigen::Vector3d accSum = Eigen::Vector3d::Zero();
    /// autoMountingReplay: the filtered specific force and the up vector of the first
    /// samples (sensor frame), while the ring still holds every sample since the start
    struct FrameSample {
        Eigen::Vector3d acc_sensor = Eigen::Vector3d::Zero(), up_sensor = Eigen::Vector3d::UnitZ();
    };
    std::vector<FrameSample> learnRing;
    std::int64_t delaySamples = 0;  ///< the filter delay in samples (raw gyro vs filtered signals)

    // amplitude trackers
    double meanAbsV = 0.0, ampAlpha = 0.0;
    double vPrev = 0.0;

    // §5 frontal: vertical mean-crossing state machine
    bool high = false;
    std::int64_t lastUpZero = -1, lastDownZero = -1, windowStart = -1;
    std::int64_t lastFrontalStart = -1;
    /// The start of the step closeBoutStep emitted last (its bout's final step): a boundary
    /// that completes late after it must not emit that step a second time.
    std::int64_t closedBoutStart = -1;
    std::int64_t lastFrontalAnchor = -1;  // reported time anchor of lastFrontalStart
    // missedCrossingDipFraction: the anchor of the boundary a split gave (the step starting
    // there is marked; the one ending there is marked as the split makes it)
    std::int64_t splitAnchor = -1;
    std::int64_t prevPrevAnchor = -1;    // the anchor before that (stride classification)
    bool frontalOpen = false;            // lastFrontalStart has no step of its own yet
    std::deque<double> recentDurations;  // frontal step durations, for the bout-final step
    double recentDensity = 0.0;
    bool haveDensity = false;

    // §5 lateral, one lane per side. A step to the left runs between two minima of the
    // lateral acceleration l (§5) and rises steeply (§6); a step to the right is its mirror
    // image (the body is bilaterally symmetric), so it runs between two minima of −l and
    // rises steeply there. Each lane segments its own signal, sign × l, and keeps the steps
    // of its own side; the §7 merge settles overlaps between the lanes. Mirroring the
    // lateral axis swaps the lanes, hence left and right.
    struct LateralLane {
        double sign = 1.0;  ///< +1: l (left steps); −1: −l (right steps)
        StepType side = StepType::Left;
        int id = 1;                    ///< Candidate::lane
        std::vector<std::int64_t> dq;  ///< ring of indices: monotonic deque, minimum of [k-2H, k]
        std::size_t dqHead = 0, dqSize = 0;
        std::int64_t lastStart = -1;
        std::int64_t lastKeptEnd = -1;  ///< end (sample) of the last candidate kept
        StepType lastType = StepType::Unknown;
        /// lateralOpeningConfirm: a bout's first step that was too small on its own, waiting
        /// for the lane's next candidate (tentativeEnd: its end sample; -1: none)
        Candidate tentative;
        std::int64_t tentativeEnd = -1;
        void reset() {
            dqHead = dqSize = 0;
            lastStart = lastKeptEnd = tentativeEnd = -1;
            lastType = StepType::Unknown;
        }
    };
    std::int64_t halfWin = 1;
    LateralLane lanes[2];

    // §7-8 merge and corrections
    std::deque<Candidate> pending;  // chronological, not yet final
    std::deque<Step> emitted;       // last three final steps (corrections look back over two; the
                                    // two-step bout edges over three)
    bool lastFinalStartedBout = false;  // the last final step was the first of its bout
    double lastEmittedEnd = -1e300;
    double lastHandlingEnd = -1e300;  ///< end of the last step dropped as handling
    /// Delay-corrected time at which the front pending step is being finalised (emitReady;
    /// +inf at the end of the input): what endsBeforeRest may know of the candidates after it
    double finalizeNow_s = 0.0;
    /// the gyro is a single axis more than 60° from the vertical (the last sample's levelling)
    bool singleGyroTilted = false;
    std::vector<Step> out;
    double kLength = 0.47;

    explicit Impl(double rate_hz, const StepSettings& s) : cfg(s), rate(rate_hz) {
        if (!(rate_hz > 0)) throw std::invalid_argument("StepDetector: rate must be positive");
        validateStepSettings(cfg);
        dt = 1.0 / rate;
        coeffs = designButterworthLowPass(cfg.lowPassOrder, cfg.lowPassCutoff_hz, rate);
        delay_s = coeffs.dcGroupDelay_samples() * dt;
        const double history_s = 2.0 * cfg.maxStepDuration_s + cfg.lateralWindow_s +
                                 cfg.mergeWait_s +
                                 2.0;  // + 2 s of slack: a buffer size, not a threshold
        std::int64_t cap = 1;
        while (cap < static_cast<std::int64_t>(history_s * rate) + 4) cap <<= 1;
        ring.assign(static_cast<std::size_t>(cap), Sample{0, 0, 0, 0});
        const double accHistory_s = 6.0 * cfg.maxStepDuration_s + cfg.mergeWait_s +
                                    2.0;  // + 2 s of slack: a buffer size, not a threshold
        std::int64_t accCap = 1;
        while (accCap < static_cast<std::int64_t>(accHistory_s * rate) + 4) accCap <<= 1;
        accSumRing.assign(static_cast<std::size_t>(accCap), Eigen::Vector3d::Zero());
        // The yaw as long as the specific-force sums: a step's turn is read over its final
        // span when it becomes final (a bout's first step can wait for its 3rd and 4th).
        yawRing.assign(static_cast<std::size_t>(accCap), 0.0);
        accMask = accCap - 1;
        replaySettle_s = 1.0 / (2.0 * M_PI * cfg.gravityCutoff_hz);
        replayCos = std::cos(cfg.autoMountingReplayAngle_deg * kRad);
        delaySamples = std::llround(delay_s * rate);
        mask = cap - 1;
        halfWin = std::max<std::int64_t>(1, std::llround(0.5 * cfg.lateralWindow_s * rate));
        for (int i = 0; i < 2; ++i) {
            lanes[i].sign = i == 0 ? 1.0 : -1.0;
            lanes[i].side = i == 0 ? StepType::Left : StepType::Right;
            lanes[i].id = i == 0 ? kLeftLane : kRightLane;
            lanes[i].dq.assign(static_cast<std::size_t>(2 * halfWin + 2), 0);
        }
        ampAlpha = dt / (cfg.amplitudeMemory_s + dt);
        kLength = cfg.lengthK > 0 ? cfg.lengthK : cfg.lengthHeightFactor * cfg.walkerHeight_m;
        axisEstimator = FrontalAxisEstimator(cfg.nominalStepFrequency_hz);
        resetState();
    }

    void resetState() {
        for (auto& f : lp) f = IirFilter(coeffs);
        gravityLp = SlowLowPass(cfg.gravityCutoff_hz, rate);
        axisEstimator.reset();
        autoMounting = cfg.mounting == Mounting::Auto;
        learning = autoMounting;
        // StepSettings::autoMountingReplay: the filtered specific force and up vector of every
        // sample since the start, while the ring holds them all (released once no replay can
        // run: learning over, or the ring full).
        if (autoMounting && cfg.autoMountingReplay)
            learnRing.assign(ring.size(), FrameSample{});
        else
            std::vector<FrameSample>().swap(learnRing);
        frontalDir = mountingAxis_sensor(cfg.mounting);
        frontalSign = 1.0;
        learnedWalk_s = 0.0;
        nextAxisUpdate_s = 0.0;
        firstSample_s = 0.0;
        walkStart_s = std::numeric_limits<double>::quiet_NaN();
        givenOutEnd = -1e300;
        n = 0;
        haveGyro = false;
        singleGyroTilted = false;
        yaw = 0.0;
        std::fill(yawRing.begin(), yawRing.end(), 0.0);
        accSum.setZero();
        st = StepDetectorState{};
        resetDetection();
        out.clear();
    }

    /// The §5-8 state (not the filters, the levelling, the learnt axis or the ring).
    void resetDetection() {
        meanAbsV = 0.0;
        vPrev = 0.0;
        high = false;
        lastUpZero = lastDownZero = windowStart = lastFrontalStart = lastFrontalAnchor =
            prevPrevAnchor = closedBoutStart = splitAnchor = -1;
        frontalOpen = false;
        recentDurations.clear();
        recentDensity = 0.0;
        haveDensity = false;
        for (auto& ln : lanes) ln.reset();
        pending.clear();
        emitted.clear();
        lastFinalStartedBout = false;
        lastEmittedEnd = lastHandlingEnd = -1e300;
        finalizeNow_s = 0.0;
    }

    const Sample& at(std::int64_t k) const { return ring[static_cast<std::size_t>(k & mask)]; }
    double tCorr(std::int64_t k) const { return at(k).t - delay_s; }

    /// The raw samples of the filtered samples a < b (the raw gyro of time tCorr(k) is at
    /// k − delaySamples), clipped to the yaw ring; false when nothing is left or no gyro.
    bool yawSpan(std::int64_t a, std::int64_t b, std::int64_t& ia, std::int64_t& ib) const {
        if (!haveGyro || b <= a) return false;
        const std::int64_t oldest = std::max<std::int64_t>(0, n - accMask);
        ia = std::max(a - delaySamples, oldest);
        ib = std::max(b - delaySamples, oldest);
        return ib > ia;
    }
    /// Net vertical rotation between the filtered samples a and b, clockwise positive as an
    /// azimuth [°] (yaw integrates ω·up, counter-clockwise); NaN without a gyro.
    double netTurn_deg(std::int64_t a, std::int64_t b) const {
        std::int64_t ia = 0, ib = 0;
        if (!yawSpan(a, b, ia, ib)) return std::numeric_limits<double>::quiet_NaN();
        return yawTurn_deg(ia, ib);
    }
    /// The same between two raw samples yawSpan() gave.
    double yawTurn_deg(std::int64_t ia, std::int64_t ib) const {
        return -(yawRing[static_cast<std::size_t>(ib & accMask)] -
                 yawRing[static_cast<std::size_t>(ia & accMask)]) *
               (180.0 / M_PI);
    }
    /// Mean vertical angular rate between the delay-corrected times of samples a < b (|net
    /// turn| / duration: StepEvidence::turnRate_dps) [°/s]; NaN without a gyro.
    double turnRate_dps(std::int64_t a, std::int64_t b) const {
        std::int64_t ia = 0, ib = 0;
        if (!yawSpan(a, b, ia, ib)) return std::numeric_limits<double>::quiet_NaN();
        return std::abs(yawTurn_deg(ia, ib)) / (double(ib - ia) * dt);
    }

    /// The sample nearest to delay-corrected time t, within those accSumRing holds.
    std::int64_t sampleAt(double t) const {
        const std::int64_t last = n - 1, oldest = std::max<std::int64_t>(0, n - accMask);
        const std::int64_t k = last - std::llround((tCorr(last) - t) * rate);
        return std::clamp(k, oldest, last);
    }
    /// Mean filtered specific force (sensor frame) over the samples (a, b] of the ring.
    Eigen::Vector3d meanAcc(std::int64_t a, std::int64_t b) const {
        return (accSumRing[static_cast<std::size_t>(b & accMask)] -
                accSumRing[static_cast<std::size_t>(a & accMask)]) /
               double(b - a);
    }
    /// StepEvidence::tiltChange_deg of a step from t0 to t1 (delay-corrected) [°]: the
    /// angle between the mean specific force over one step duration centred on t0 and over
    /// one centred on t1, each clipped to the samples the ring holds.
    double tiltChange_deg(double t0, double t1) const {
        if (n < 2 || !(t1 > t0)) return 0.0;
        const double h = 0.5 * (t1 - t0);
        auto window = [&](double t) {
            const std::int64_t a = sampleAt(t - h), b = sampleAt(t + h);
            return b > a ? meanAcc(a, b) : Eigen::Vector3d(Eigen::Vector3d::Zero());
        };
        const Eigen::Vector3d g0 = window(t0), g1 = window(t1);
        const double nn = g0.norm() * g1.norm();
        if (!(nn > 0.0)) return 0.0;
        return std::acos(std::clamp(g0.dot(g1) / nn, -1.0, 1.0)) / kRad;
    }

    /// The frontal unit vector (sensor frame): the mounting's (or the learnt) axis on the
    /// horizontal plane of `up_sensor`, or the most horizontal sensor axis when it is nearly
    /// vertical (§2, frontalHorizontalMin).
    Eigen::Vector3d frontalUnit(const Eigen::Vector3d& up_sensor) const {
        return levelledFrontal(frontalSign * frontalDir, up_sensor, cfg.frontalHorizontalMin);
    }
    /// §5 vertical hysteresis from the tracked mean |v| [m/s²].
    double hysteresis() const {
        return std::max(cfg.verticalHysteresisMin_ms2, cfg.verticalHysteresisFraction * meanAbsV);
    }

    /// StepSettings::autoMountingReplay: the learnt frontal axis has just moved by more than
    /// autoMountingReplayAngle_deg at sample k (already in the ring, projected on the old
    /// axis). While the ring still holds every sample since the start, every sample is
    /// projected again on the new axis (the filtered specific force and the up vector of each
    /// were kept in learnRing) and the detection (§5-8) runs again over samples 0..k−1 from
    /// its initial state, as if the new axis had been known from the start. Steps already
    /// given out stay as they were: a replayed step that starts before the end of the last
    /// of them is not given out again. Later in a walk nothing is replayed: learnRing is
    /// released before the ring wraps (update()), so here k + 3 <= mask.
    void replayFromStart(std::int64_t k) {
        for (std::int64_t i = 0; i <= k; ++i) {
            Sample& x = ring[static_cast<std::size_t>(i & mask)];
            const FrameSample& y = learnRing[static_cast<std::size_t>(i)];
            const Eigen::Vector3d fr = frontalUnit(y.up_sensor);
            x.f = y.acc_sensor.dot(fr);
            x.l = y.acc_sensor.dot(y.up_sensor.cross(fr));
        }
        givenOutEnd = std::max(givenOutEnd, lastEmittedEnd);
        const double meanAbsVNow = meanAbsV;  // sample k's update included
        resetDetection();
        st.frontalCandidates = st.lateralCandidates = 0;  // counted again by the replay
        st.frontalRejected = st.lateralRejected = st.mergeDropped = st.handlingDropped = 0;
        st.missedCrossings = 0;
        for (std::int64_t i = 0; i < k; ++i) {
            const Sample& x = at(i);
            meanAbsV += ampAlpha * (std::abs(x.v) - meanAbsV);
            detectAt(i, x.v, hysteresis());
            emitReady(x.t, false);
        }
        // The replay's final steps are the context of the next ones; a step that starts
        // before the end of one given out before the replay is not given out (givenOutEnd:
        // also those it makes final later).
        lastEmittedEnd = std::max(lastEmittedEnd, givenOutEnd);
        meanAbsV = meanAbsVNow;
    }

    /// StepSettings::turningStepRate_dps: a frontal step turning faster is forward.
    void turningType(Candidate& c, std::int64_t a, std::int64_t b) const {
        StepEvidence& ev = c.step.evidence;
        ev.turnRate_dps = turnRate_dps(a, b);
        if (cfg.turningStepRate_dps > 0.0 && ev.turnRate_dps > cfg.turningStepRate_dps) {
            ev.turning = true;
            c.step.type = StepType::Forward;
        }
    }

    // ---- per sample -------------------------------------------------------------
    void update(double t, const Eigen::Vector3d& a, const Eigen::Vector3d& w, int gyroAxes) {
        const double raw[3] = {a.x(), a.y(), a.z()};
        if (n == 0)
            for (int i = 0; i < 3; ++i) lp[i].resetTo(raw[i]);
        gravityLp.update(raw);
        const Eigen::Vector3d af(lp[0].update(raw[0]), lp[1].update(raw[1]), lp[2].update(raw[2]));
        const Eigen::Vector3d g(gravityLp.value()[0], gravityLp.value()[1], gravityLp.value()[2]);
        const double gn = g.norm();
        const Eigen::Vector3d up = gn > 0 ? Eigen::Vector3d(g / gn) : Eigen::Vector3d::UnitZ();
        Eigen::Vector3d fr = frontalUnit(up);
        Eigen::Vector3d lat = up.cross(fr);
        const double v = af.dot(up) - gn;
        double f = af.dot(fr), l = af.dot(lat);
        if (gyroAxes > 0) {
            yaw += verticalRate_rps(w, gyroAxes, up) * dt;
            haveGyro = true;
            // A single gyro far from the vertical (a unit worn tilted by more than 60°) reads
            // pitch and roll as turns: no length is taken from it (turnLengthCosine).
            singleGyroTilted = gyroAxes == 1 && std::abs(up.z()) < 0.5;
        }
        const std::int64_t k = n++;
        ring[static_cast<std::size_t>(k & mask)] = Sample{t, f, l, v};
        if (haveGyro) yawRing[static_cast<std::size_t>(k & accMask)] = yaw;
        accSum += af;
        accSumRing[static_cast<std::size_t>(k & accMask)] = accSum;
        if (!learnRing.empty())  // only while learning, and k <= mask − 3 (released below)
            learnRing[static_cast<std::size_t>(k)] = FrameSample{af, up};

        meanAbsV += ampAlpha * (std::abs(v) - meanAbsV);
        const double h = hysteresis();

        if (learning) {
            const double vRate = k > 0 ? (v - vPrev) * rate : 0.0;
            axisEstimator.update(af, up, v, vRate);
            if (k == 0) firstSample_s = t;
            if (meanAbsV > cfg.verticalHysteresisMin_ms2) {
                learnedWalk_s += dt;
                if (std::isnan(walkStart_s)) walkStart_s = t;
            }
            if (t >= nextAxisUpdate_s || k == 0) {
                Eigen::Vector3d ax;
                if (axisEstimator.axis(ax) && ax.cross(up).norm() > cfg.frontalHorizontalMin) {
                    const Eigen::Vector3d hNew = (ax - ax.dot(up) * up).normalized();
                    const Eigen::Vector3d hOld =
                        (frontalDir - frontalDir.dot(up) * up).normalized();
                    frontalDir = ax;
                    // StepSettings::autoMountingReplay: the learnt axis moved.
                    if (!learnRing.empty() && walkStart_s - firstSample_s >= replaySettle_s &&
                        hNew.dot(hOld) < replayCos) {
                        replayFromStart(k);
                        // This sample too is now on the new axis (the live state shows it).
                        fr = frontalUnit(up);
                        lat = up.cross(fr);
                        f = at(k).f;
                        l = at(k).l;
                    }
                }
                nextAxisUpdate_s = t + cfg.autoMountingUpdate_s;
            }
            if (learnedWalk_s >= cfg.autoMountingLearn_s) learning = false;
            // No replay can run any more: learning is over, or the next sample's replay would
            // need the ring to hold samples 0..k+1 plus three (k + 1 + 3 > mask).
            if (!learnRing.empty() && (!learning || k + 4 > mask))
                std::vector<FrameSample>().swap(learnRing);
        }

        st.frontalStart = st.lateralStart = false;
        detectAt(k, v, h);

        st.time_s = t;
        st.frontal_ms2 = f;
        st.lateral_ms2 = l;
        st.vertical_ms2 = v;
        st.gravity_sensor = g;
        st.R_walk_sensor.row(0) = fr.transpose();
        st.R_walk_sensor.row(1) = lat.transpose();
        st.R_walk_sensor.row(2) = up.transpose();
        st.hysteresis_ms2 = h;
        st.areaThreshold_ms2 = areaThreshold();
        st.verticalAboveMean = high;
        st.mountingLearning = learning;
        emitReady(t, false);
        st.pendingSteps = pending.size();
    }

    /// §5 on sample k of the ring (its vertical v, the hysteresis h): both axes' detection.
    void detectAt(std::int64_t k, double v, double h) {
        frontalDetect(k, v, h);
        if (frontalOpen && (k - lastFrontalStart) * dt > cfg.maxStepDuration_s) {
            frontalOpen = false;
            closeBoutStep(lastFrontalStart, lastFrontalAnchor, k);
        }
        lateralDetect(lanes[0], k);
        if (cfg.lateralMirrorLane) lateralDetect(lanes[1], k);
        vPrev = v;
    }

    double areaThreshold() const {
        return std::max(cfg.areaDensityMin_ms2,
                        haveDensity ? cfg.areaDensityFactor * recentDensity : 0.0);
    }

    // ---- §5 frontal ---------------------------------------------------------------
    void frontalDetect(std::int64_t k, double v, double h) {
        if (k > 0) {
            if (vPrev <= 0 && v > 0) lastUpZero = k;
            if (vPrev > 0 && v <= 0) lastDownZero = k;
        }
        if (!high) {
            if (v > h && lastUpZero >= 0) {
                high = true;
                windowStart = lastUpZero;
            }
            return;
        }
        if (v < -h && lastDownZero > windowStart) {
            high = false;
            const std::int64_t dip = missedCrossing(windowStart, lastDownZero, k, h);
            if (dip >= 0) {
                // The second window starts after the dip, so that the two cannot share their
                // frontal minimum; a split counts when it gave a boundary of its own.
                const std::int64_t before = lastFrontalStart;
                frontalWindow(windowStart, dip, k, true);
                const std::int64_t first = lastFrontalStart;
                if (first != before) splitAnchor = lastFrontalAnchor;
                frontalWindow(dip + 1, lastDownZero, k);
                if (lastFrontalStart != first) ++st.missedCrossings;
            } else {
                frontalWindow(windowStart, lastDownZero, k);
            }
        }
    }

    /// StepSettings::missedCrossingDipFraction: the sample of window [ws, we] (vertical
    /// hysteresis h) at which it holds two steps, or -1. Of the pairs of humps that qualify,
    /// the one with the deepest dip below its smaller hump.
    std::int64_t missedCrossing(std::int64_t ws, std::int64_t we, std::int64_t now,
                                double h) const {
        if (cfg.missedCrossingDipFraction <= 0.0 || now - ws > mask - 2) return -1;
        const double typical = typicalDuration();
        const double len = (we - ws) * dt;
        if (len < cfg.missedCrossingMinWindow * typical ||
            len > cfg.missedCrossingMaxWindow * typical)
            return -1;
        const double minGap =
            std::max(cfg.minStepDuration_s, (1.0 - cfg.missedCrossingSpacingTolerance) * typical);
        const double maxGap = (1.0 + cfg.missedCrossingSpacingTolerance) * typical;
        std::vector<std::int64_t> humps;
        for (std::int64_t i = ws + 1; i < we; ++i)
            if (at(i).v > h && at(i).v > at(i - 1).v && at(i).v >= at(i + 1).v) humps.push_back(i);
        std::int64_t best = -1;
        double bestDepth = 0.0;
        for (std::size_t x = 0; x < humps.size(); ++x) {
            std::int64_t dip = humps[x];
            for (std::size_t y = x + 1; y < humps.size(); ++y) {
                for (std::int64_t i = humps[y - 1]; i < humps[y]; ++i)
                    if (at(i).v < at(dip).v) dip = i;
                const double gap = (humps[y] - humps[x]) * dt;
                if (gap < minGap) continue;
                if (gap > maxGap) break;
                const double lower = std::min(at(humps[x]).v, at(humps[y]).v);
                const double depth = lower - at(dip).v;
                if (at(dip).v < cfg.missedCrossingDipFraction * lower && depth > bestDepth) {
                    bestDepth = depth;
                    best = dip;
                }
            }
        }
        return best;
    }

    /// The window [ws, we] (vertical above its mean): the step start is the
    /// minimum of the frontal signal between its two maxima. splitEnd: the window is the
    /// first half of a split one (missedCrossing), so the step ending at its boundary is
    /// marked.
    void frontalWindow(std::int64_t ws, std::int64_t we, std::int64_t now, bool splitEnd = false) {
        if (now - ws > mask - 2)
            return;  // older than the history (cannot happen with sane settings)
        std::int64_t firstMax = -1, lastMax = -1;
        for (std::int64_t i = ws + 1; i < we; ++i) {
            const double c = at(i).f;
            if (c > at(i - 1).f && c >= at(i + 1).f) {
                if (firstMax < 0) firstMax = i;
                lastMax = i;
            }
        }
        std::int64_t a = ws, b = we;
        if (firstMax >= 0 && lastMax > firstMax) {
            a = firstMax;
            b = lastMax;
        }
        std::int64_t sMin = a;
        for (std::int64_t i = a; i <= b; ++i)
            if (at(i).f < at(sMin).f) sMin = i;
        // The reported time anchor: the published frontal minimum, or the
        // vertical peak of the window (verticalPeakAnchor). The evidence is
        // always computed on the published segmentation.
        std::int64_t anchor = sMin;
        if (cfg.verticalPeakAnchor) {
            anchor = ws;
            for (std::int64_t i = ws; i <= we; ++i)
                if (at(i).v > at(anchor).v) anchor = i;
        }
        st.frontalStart = true;
        const std::int64_t prev = lastFrontalStart;
        const std::int64_t prevAnchor = lastFrontalAnchor;
        if (prev >= 0 && sMin <= prev) return;  // same boundary again
        const std::int64_t prevPrev = prevPrevAnchor;
        lastFrontalStart = sMin;
        prevPrevAnchor = prevAnchor;
        lastFrontalAnchor = anchor;
        const bool prevOpen = frontalOpen;
        frontalOpen = true;  // the new boundary starts a step that is not closed yet
        if (prev < 0) {
            openBoutStep(sMin, anchor, now);
            return;
        }
        const double dur = at(sMin).t - at(prev).t;
        if (prev == closedBoutStart) {  // emitted already, as its bout's last step
            if (dur > cfg.maxStepDuration_s) openBoutStep(sMin, anchor, now);
            return;
        }
        if (dur > cfg.maxStepDuration_s) {
            if (prevOpen) closeBoutStep(prev, prevAnchor, now);  // last step of the previous bout
            openBoutStep(sMin, anchor, now);
            return;
        }
        recordDuration(dur);
        ++st.frontalCandidates;
        if (cfg.maxStepDurationFactor > 0.0 &&
            at(anchor).t - at(prevAnchor).t > cfg.maxStepDurationFactor * typicalDuration()) {
            ++st.frontalRejected;  // spans a pause or a turn on the spot
            return;
        }
        Candidate c = makeCandidate(prev, sMin, StepAxis::Frontal);
        c.step.start_s = tCorr(prevAnchor);
        c.step.end_s = tCorr(anchor);
        c.step.evidence.missedCrossing =
            splitEnd || (splitAnchor >= 0 && prevAnchor == splitAnchor);
        // The phase over the step's own window between the two vertical peaks (or over the
        // stride that ends with it: classificationSteps = 2).
        std::int64_t from = prevAnchor;
        if (cfg.classificationSteps >= 2 && prevPrev >= 0 && prevPrev < prevAnchor &&
            at(prevAnchor).t - at(prevPrev).t <= cfg.maxStepDuration_s)
            from = prevPrev;
        classifyAnchored(c, from, prevAnchor, anchor);
        turningType(c, prevAnchor, anchor);
        const double thr = areaThreshold();
        c.step.evidence.areaThreshold_ms2 = thr;
        if (c.step.evidence.areaDensity_ms2 < thr) {
            // §7: a low area density marks a spurious frontal detection of a
            // step that is really lateral. It loses every overlap with a
            // lateral candidate (strength 0); alone it stays a step.
            ++st.frontalRejected;
            if (!cfg.areaDensityOnlyInOverlaps) return;  // published: dropped outright
            c.step.evidence.strength = 0.0;
            accept(std::move(c));
            return;
        }
        const double w = 1.0 / std::max(1.0, cfg.areaDensityMemory_steps);
        recentDensity = haveDensity
                            ? recentDensity + w * (c.step.evidence.areaDensity_ms2 - recentDensity)
                            : c.step.evidence.areaDensity_ms2;
        haveDensity = true;
        accept(std::move(c));
    }

    /// Phase lead [s] of the frontal fundamental over the vertical one over the
    /// window [s, e] taken as one step period (§6, phaseClassification):
    /// f = cos(ωt − φf) leads v = cos(ωt − φv) by (φv − φf)/ω = (arg Cf − arg Cv)/ω.
    double phaseLead_s(std::int64_t s, std::int64_t e, int periods = 1,
                       double* phase_deg = nullptr) const {
        const double ts = at(s).t, T = at(e).t - ts;
        if (!(T > 0) || e <= s + 2) return 0.0;
        const double w = 2.0 * M_PI * periods / T;
        double cfr = 0, cfi = 0, cvr = 0, cvi = 0;
        for (std::int64_t i = s; i < e; ++i) {
            const double ph = w * (at(i).t - ts);
            const double cs = std::cos(ph), sn = std::sin(ph);
            cfr += at(i).f * cs;
            cfi -= at(i).f * sn;
            cvr += at(i).v * cs;
            cvi -= at(i).v * sn;
        }
        double d = std::atan2(cfi, cfr) - std::atan2(cvi, cvr);
        d -= 2.0 * M_PI * std::round(d / (2.0 * M_PI));
        if (phase_deg) *phase_deg = d * (180.0 / M_PI);
        return d / w;
    }

    /// §6 for a step anchored at its vertical peaks a < b (verticalPeakAnchor): the frontal
    /// maximum between them, or (phaseClassification) the phase over [from, b], one step
    /// (from = a) or the stride that ends with it (from, the peak before a).
    void classifyAnchored(Candidate& c, std::int64_t from, std::int64_t a, std::int64_t b) const {
        if (!cfg.verticalPeakAnchor) return;
        if (!cfg.phaseClassification) {
            classifyBetweenPeaks(c, a, b);
            return;
        }
        c.step.evidence.frontalLead_s =
            phaseLead_s(from, b, from == a ? 1 : 2, &c.step.evidence.phase_deg);
        c.step.type = c.step.evidence.frontalLead_s > 0 ? StepType::Forward : StepType::Backward;
    }

    /// §6 between two vertical peaks a and b (the step's own window when the
    /// start is anchored at the vertical peak): the frontal maximum just before
    /// the vertical maximum that ends the window is a forward step; just after
    /// the one that starts it, a backward step.
    void classifyBetweenPeaks(Candidate& c, std::int64_t a, std::int64_t b) const {
        if (b <= a + 1) return;
        std::int64_t iMax = a + 1;
        for (std::int64_t i = a + 1; i < b; ++i)
            if (at(i).f > at(iMax).f) iMax = i;
        const double before = at(b).t - at(iMax).t;  // frontal max before the closing peak
        const double after = at(iMax).t - at(a).t;   // frontal max after the opening peak
        c.step.evidence.frontalLead_s = before <= after ? before : -after;
        c.step.type = before <= after ? StepType::Forward : StepType::Backward;
    }

    void recordDuration(double d) {
        recentDurations.push_back(d);
        if (recentDurations.size() > static_cast<std::size_t>(cfg.durationMemory_steps))
            recentDurations.pop_front();
    }
    double typicalDuration() const {
        if (recentDurations.empty()) return cfg.defaultStepDuration_s;
        std::vector<double> d(recentDurations.begin(), recentDurations.end());
        std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
        return d[d.size() / 2];
    }

    /// The step that starts at the last boundary `s` of a walking bout: it has
    /// no next boundary, so it ends one typical step duration later (§8 keeps
    /// or drops it like any other step).
    void closeBoutStep(std::int64_t s, std::int64_t anchor, std::int64_t now) {
        if (!cfg.closeBoutSteps) return;
        const std::int64_t len = std::max<std::int64_t>(2, std::llround(typicalDuration() * rate));
        const std::int64_t e = std::min(s + len, now);
        if (e - s < 2) return;
        closedBoutStart = s;
        ++st.frontalCandidates;
        const std::int64_t end = std::min(anchor + len, now);
        // StepSettings::closingMinMotion_ms2: the boundary was the end of the last step when
        // the trunk stands still over the second half of the window.
        if (cfg.closingMinMotion_ms2 > 0.0 &&
            span(&Sample::f, anchor + (end - anchor) / 2, end) < cfg.closingMinMotion_ms2) {
            ++st.frontalRejected;
            return;
        }
        Candidate c = makeCandidate(s, e, StepAxis::Frontal);
        c.step.start_s = tCorr(anchor);
        c.step.end_s = tCorr(end);
        if (cfg.verticalPeakAnchor && !cfg.phaseClassification)
            classifyBetweenPeaks(c, anchor, end);
        turningType(c, anchor, end);
        acceptBoutEdgeStep(std::move(c));
    }

    /// Range of one filtered signal (&Sample::f, ::l or ::v) over samples [a, b] [m/s²].
    double span(double Sample::*signal, std::int64_t a, std::int64_t b) const {
        double lo = 1e300, hi = -1e300;
        for (std::int64_t i = a; i <= b; ++i) {
            lo = std::min(lo, at(i).*signal);
            hi = std::max(hi, at(i).*signal);
        }
        return hi - lo;
    }

    /// The §7 density test of a bout's closing or opening step, then the merge.
    void acceptBoutEdgeStep(Candidate c) {
        c.step.evidence.areaThreshold_ms2 = areaThreshold();
        if (c.step.evidence.areaDensity_ms2 < c.step.evidence.areaThreshold_ms2) {
            ++st.frontalRejected;
            if (!cfg.areaDensityOnlyInOverlaps) return;
            c.step.evidence.strength = 0.0;  // as in frontalWindow (§7)
        }
        accept(std::move(c));
    }

    /// StepSettings::openingMinMotion_ms2: the first boundary `s` of a bout is the start of its
    /// first step for a forward walker (the heel strike) but the end of it for a backward one
    /// (a backward step's vertical peak comes late in the step). The step that ends at the
    /// boundary, one typical duration long, becomes a candidate when the trunk moved over the
    /// first half of that window; finalizeFront keeps it in a backward bout, and in a forward
    /// one when its vertical range is a step's (StepSettings::openingForward).
    void openBoutStep(std::int64_t s, std::int64_t anchor, std::int64_t now) {
        if (!(cfg.openingMinMotion_ms2 > 0.0)) return;
        const std::int64_t len = std::max<std::int64_t>(2, std::llround(typicalDuration() * rate));
        const std::int64_t oldest = std::max<std::int64_t>(0, n - mask + 2);
        const std::int64_t a = anchor - len, from = s - len;
        if (a < oldest || from < oldest || now - from > mask - 2) return;
        if (span(&Sample::f, a, a + len / 2) < cfg.openingMinMotion_ms2)
            return;  // standing: s starts the first step
        ++st.frontalCandidates;
        Candidate c = makeCandidate(from, s, StepAxis::Frontal);
        c.step.start_s = tCorr(a);
        c.step.end_s = tCorr(anchor);
        classifyAnchored(c, a, a, anchor);
        turningType(c, a, anchor);
        c.opening = true;
        acceptBoutEdgeStep(std::move(c));
    }

    // ---- §5 lateral ---------------------------------------------------------------
    void lateralDetect(LateralLane& ln, std::int64_t k) {
        auto& dq = ln.dq;
        auto& dqHead = ln.dqHead;
        auto& dqSize = ln.dqSize;
        const std::size_t cap = dq.size();
        const double lk = ln.sign * at(k).l;
        while (dqSize > 0) {
            const std::int64_t back = dq[(dqHead + dqSize - 1) % cap];
            if (ln.sign * at(back).l > lk)
                --dqSize;
            else
                break;
        }
        dq[(dqHead + dqSize) % cap] = k;
        ++dqSize;
        while (dq[dqHead] < k - 2 * halfWin) {
            dqHead = (dqHead + 1) % cap;
            --dqSize;
        }
        const std::int64_t centre = k - halfWin;
        if (centre < halfWin || dq[dqHead] != centre) return;
        st.lateralStart = true;
        const std::int64_t prev = ln.lastStart;
        ln.lastStart = centre;
        // StepSettings::lateralOpeningConfirm: the candidate after a tentative opening decides
        // on it, whatever becomes of the candidate itself.
        const bool confirming = ln.tentativeEnd >= 0 && prev == ln.tentativeEnd;
        ln.tentativeEnd = -1;
        if (prev < 0) return;
        const double dur = at(centre).t - at(prev).t;
        if (dur <= 0) return;
        if (dur > cfg.maxStepDuration_s) {
            closeLateralBout(ln, prev, centre);
            return;
        }
        ++st.lateralCandidates;
        if (cfg.lateralMaxDurationFactor > 0.0 &&
            dur > cfg.lateralMaxDurationFactor * cfg.lateralWindow_s) {
            ++st.lateralRejected;  // not a sidestep: lateral steps are regular in duration
            const bool opensBout = prev != ln.lastKeptEnd;  // before closeLateralBout
            closeLateralBout(ln, prev, centre);
            if (opensBout) openLateralBout(ln, prev, centre);
            return;
        }
        Candidate c = makeCandidate(prev, centre, StepAxis::Lateral, &ln);
        const StepEvidence& e = c.step.evidence;
        // The lane's bout so far: after a tentative opening (lateralOpeningConfirm), as if it
        // had been kept; if this candidate is kept as its continuation, it was the first step.
        const std::int64_t boutEnd = confirming ? prev : ln.lastKeptEnd;
        const StepType boutType = confirming ? ln.tentative.step.type : ln.lastType;
        // A step that continues a lateral bout (it starts where the last kept lateral step
        // ended) may have its maximum near the centre, e.g. the last sidestep before walking
        // on: it keeps the bout's type instead of being dropped (lateralBoutContinuation).
        const bool central = std::abs(e.maxPosition - 0.5) < cfg.lateralCentralHalfWidth;
        const bool continues =
            cfg.lateralBoutContinuation && prev == boutEnd && boutType != StepType::Unknown &&
            e.frontalRange_ms2 <= cfg.lateralContinuationMaxFrontalRatio * e.lateralRange_ms2;
        const bool turns = sidestepTurns(c, prev, centre);
        // StepSettings::lateralOpeningMinMotion_ms2: a bout's first sidestep moves over its
        // first half; one that starts in stillness runs from a minimum of the standing
        // walker's noise to the first push.
        const bool still =
            cfg.lateralOpeningMinMotion_ms2 > 0.0 && prev != boutEnd &&
            span(&Sample::l, prev, prev + (centre - prev) / 2) < cfg.lateralOpeningMinMotion_ms2;
        const bool shape = lateralShape(e, cfg.lateralMaxFrontalRatio);
        // The lane keeps the steps of its side (§6 slopes on its signal); a central one
        // that continues the lane's bout takes the bout's type, which is the lane's side.
        const bool ownSide = !cfg.lateralMirrorLane || c.step.type == ln.side;
        bool keep = shape && (central ? continues : ownSide) && !turns && !still;
        if (still && shape && !central && !turns) eraseConflicting(c);
        if (confirming && keep) {
            ln.tentative.step.evidence.correction = StepCorrection::ConfirmedOpening;
            if (accept(std::move(ln.tentative))) {
                ln.lastKeptEnd = boutEnd;
                ln.lastType = boutType;
            } else if (central) {
                keep = false;  // it continued a bout whose first step lost its merge
            }
        }
        if (!keep) {
            ++st.lateralRejected;
            if (!shape) openLateralBout(ln, prev, centre);
            return;
        }
        if (central) c.step.type = ln.lastType;
        const StepType type = c.step.type;
        if (accept(std::move(c))) {
            ln.lastKeptEnd = centre;
            ln.lastType = type;
        }
    }

    /// StepSettings::lateralMaxTurnRate_dps: no sidestep while the trunk turns fast. Records
    /// the candidate's turn rate over samples [a, b]; true when it is above the limit.
    bool sidestepTurns(Candidate& c, std::int64_t a, std::int64_t b) const {
        c.step.evidence.turnRate_dps = turnRate_dps(a, b);
        if (!(cfg.lateralMaxTurnRate_dps > 0.0)) return false;
        // ... over the whole candidate, or over any of its consecutive parts of about
        // lateralTurnRateWindow_s (a sidestep next to the pivot of a U-turn); at most one part
        // per sample interval (a window below the sample period adds nothing).
        bool fast = c.step.evidence.turnRate_dps > cfg.lateralMaxTurnRate_dps;
        if (cfg.lateralTurnRateWindow_s > 0.0 && haveGyro && b > a) {
            const double T = at(b).t - at(a).t;
            const auto parts = std::min<std::int64_t>(
                b - a, static_cast<std::int64_t>(
                           std::max(1.0, std::round(T / cfg.lateralTurnRateWindow_s))));
            for (std::int64_t i = 0; i < parts && !fast; ++i)
                fast = turnRate_dps(a + (b - a) * i / parts, a + (b - a) * (i + 1) / parts) >
                       cfg.lateralMaxTurnRate_dps;
        }
        return fast;
    }

    /// §7 range tests of a lateral candidate: lateral range at least lateralMinRange_ms2,
    /// frontal range at most `maxFrontalRatio` × it, vertical at most lateralMaxVerticalRatio ×.
    bool lateralShape(const StepEvidence& e, double maxFrontalRatio) const {
        return e.lateralRange_ms2 >= cfg.lateralMinRange_ms2 &&
               e.frontalRange_ms2 <= maxFrontalRatio * e.lateralRange_ms2 &&
               e.verticalRange_ms2 <= cfg.lateralMaxVerticalRatio * e.lateralRange_ms2;
    }

    /// The lowest local minimum of the lateral signal among samples [lo, hi] (each needs
    /// its two neighbours in the history); -1 when there is none.
    std::int64_t lowestLateralMinimum(const LateralLane& ln, std::int64_t lo,
                                      std::int64_t hi) const {
        auto l = [&](std::int64_t i) { return ln.sign * at(i).l; };
        std::int64_t best = -1;
        for (std::int64_t i = lo; i <= hi; ++i)
            if (l(i) < l(i - 1) && l(i) <= l(i + 1) && (best < 0 || l(i) < l(best))) best = i;
        return best;
    }

    /// The longest sidestep, in lateral windows: lateralMaxDurationFactor, or
    /// kOpeningSearchMax_windows without it (the bout-start search's reach).
    double longestSidestep_windows() const {
        return cfg.lateralMaxDurationFactor > 0.0 ? cfg.lateralMaxDurationFactor
                                                  : kOpeningSearchMax_windows;
    }

    /// StepSettings::lateralBoutStartSearch: the candidate [prev, next] that would open a
    /// lateral bout was no sidestep (too long, or failing the §7 range tests); the lowest
    /// local minimum of the lateral signal in [kOpeningSearchMin_windows,
    /// lateralMaxDurationFactor] × lateralWindow_s before `next` (after `prev`) starts the
    /// bout's first step instead, when that step passes every lateral test (§5, §7).
    /// Without lateralMaxDurationFactor (0) the search reaches kOpeningSearchMax_windows.
    void openLateralBout(LateralLane& ln, std::int64_t prev, std::int64_t next) {
        if (!cfg.lateralBoutStartSearch || prev == ln.lastKeptEnd) return;
        const std::int64_t lo = std::max<std::int64_t>(
            prev + 1, next - std::llround(longestSidestep_windows() * cfg.lateralWindow_s * rate));
        const std::int64_t hi =
            next - std::llround(kOpeningSearchMin_windows * cfg.lateralWindow_s * rate);
        const std::int64_t best = lowestLateralMinimum(ln, lo, hi);
        if (best < 0) return;
        ++st.lateralCandidates;
        Candidate c = makeCandidate(best, next, StepAxis::Lateral, &ln);
        const StepEvidence& e = c.step.evidence;
        const bool turns = sidestepTurns(c, best, next);
        // The walk goes on sideways: a frontal step that does not overlap this one ends
        // within half a window of its start (after standing, the first lateral minimum is no
        // hidden step start: the search would find the stillness before the first push).
        // Those frontal steps before it (final or pending) are also the reference of its
        // size: it moves the trunk sideways at least as much as they moved it forward
        // (lateralOpeningMinRangeRatio).
        const double half = 0.5 * cfg.lateralWindow_s;
        bool walking = false;
        double frontalRange = 0.0;
        int nf = 0;
        auto walked = [&](const Step& f) {
            const bool otherSide = cfg.lateralMirrorLane && !frontalStep(f) && f.type != ln.side;
            if ((!frontalStep(f) && !otherSide) || f.start_s >= c.step.start_s ||
                conflicts(f, c.step))
                return;
            if (std::abs(f.end_s - c.step.start_s) <= half) walking = true;
            if (f.end_s <= c.step.start_s + half)
                frontalRange +=
                    otherSide ? f.evidence.lateralRange_ms2 : f.evidence.frontalRange_ms2,
                    ++nf;
        };
        for (const Step& f : emitted) walked(f);
        for (const Candidate& f : pending) walked(f.step);
        const bool sidestep = walking && lateralShape(e, cfg.lateralContinuationMaxFrontalRatio) &&
                              !turns &&
                              std::abs(e.maxPosition - 0.5) >= cfg.lateralCentralHalfWidth &&
                              (!cfg.lateralMirrorLane || c.step.type == ln.side);
        // Its size against the walk's steps (lateralOpeningMinRangeRatio; 0 without them).
        const double size = nf > 0 ? e.lateralRange_ms2 * nf / frontalRange : 0.0;
        if (!sidestep || !(size >= cfg.lateralOpeningMinRangeRatio)) {
            ++st.lateralRejected;
            // StepSettings::lateralOpeningConfirm: too small alone, but a sidestep in every
            // other respect; the lane's next candidate decides.
            if (sidestep && cfg.lateralOpeningConfirm &&
                size >= cfg.lateralOpeningConfirmRangeRatio) {
                ln.tentative = std::move(c);
                ln.tentativeEnd = next;
            }
            return;
        }
        const StepType type = c.step.type;
        if (accept(std::move(c))) {
            ln.lastKeptEnd = next;
            ln.lastType = type;
        }
    }

    /// StepSettings::lateralBoutEndSearch: the next lateral minimum after a lateral bout's
    /// last kept step came too late (`next`), because the walk that follows sways lower
    /// within half a window of the last step's end. The lowest local minimum of the lateral
    /// signal in [0.7, 1.3] × lateralWindow_s after `prev` ends the bout's last step, which
    /// takes the bout's type when it is clearly lateral.
    void closeLateralBout(LateralLane& ln, std::int64_t prev, std::int64_t next) {
        if (!cfg.lateralBoutEndSearch || prev != ln.lastKeptEnd || ln.lastType == StepType::Unknown)
            return;
        const std::int64_t lo =
            prev + static_cast<std::int64_t>(std::llround(0.7 * cfg.lateralWindow_s * rate));
        const std::int64_t hi =
            std::min<std::int64_t>(next - 1, prev + std::llround(1.3 * cfg.lateralWindow_s * rate));
        const std::int64_t best = lowestLateralMinimum(ln, std::max(lo, prev + 2), hi);
        if (best < 0) return;
        ++st.lateralCandidates;
        Candidate c = makeCandidate(prev, best, StepAxis::Lateral, &ln);
        const StepEvidence& e = c.step.evidence;
        if (!lateralShape(e, cfg.lateralContinuationMaxFrontalRatio)) {
            ++st.lateralRejected;
            return;
        }
        c.step.type = ln.lastType;
        if (accept(std::move(c))) ln.lastKeptEnd = best;
    }

    // ---- features (§6-7) ------------------------------------------------------------
    /// The §6-7 features of samples [s, e]; a lateral candidate is measured on its lane's
    /// signal (sign × l: the maximum, slopes and type of its side).
    Candidate makeCandidate(std::int64_t s, std::int64_t e, StepAxis axis,
                            const LateralLane* ln = nullptr) const {
        const double ls = ln ? ln->sign : 1.0;
        Candidate c;
        c.lane = ln ? ln->id : kFrontalLane;
        c.s = s;
        c.e = e;
        StepEvidence& ev = c.step.evidence;
        ev.axis = axis;
        double fmin = 1e300, fmax = -1e300, lmin = 1e300, lmax = -1e300, vmin = 1e300,
               vmax = -1e300;
        std::int64_t ifmax = s, ilmax = s, ivmax = s;
        for (std::int64_t i = s; i <= e; ++i) {
            const Sample& p = at(i);
            if (p.f > fmax) fmax = p.f, ifmax = i;
            const double pl = ls * p.l;
            if (pl > lmax) lmax = pl, ilmax = i;
            if (p.v > vmax) vmax = p.v, ivmax = i;
            fmin = std::min(fmin, p.f);
            lmin = std::min(lmin, pl);
            vmin = std::min(vmin, p.v);
        }
        ev.frontalRange_ms2 = fmax - fmin;
        ev.lateralRange_ms2 = lmax - lmin;
        ev.verticalRange_ms2 = vmax - vmin;
        const double ts = at(s).t, te = at(e).t, T = te - ts;
        const bool frontal = axis == StepAxis::Frontal;
        const std::int64_t im = frontal ? ifmax : ilmax;
        auto val = [&](std::int64_t i) { return frontal ? at(i).f : ls * at(i).l; };
        const double xs = val(s), xe = val(e), xm = val(im), tm = at(im).t;
        ev.areaDensity_ms2 =
            T > 0 ? 0.5 * std::abs((tm - ts) * (xe - xs) - (te - ts) * (xm - xs)) / T : 0.0;
        ev.riseSlope_ms3 = tm > ts ? (xm - xs) / (tm - ts) : 0.0;
        ev.fallSlope_ms3 = te > tm ? (xm - xe) / (te - tm) : 0.0;
        ev.maxPosition = T > 0 ? (tm - ts) / T : 0.5;
        const bool riseSteeper = std::abs(ev.riseSlope_ms3) > std::abs(ev.fallSlope_ms3);
        // §6: frontal max just before the vertical max: forward.
        double lead = at(ivmax).t - at(ifmax).t;
        if (T > 0) lead -= T * std::round(lead / T);
        ev.frontalLead_s = lead;
        if (frontal && cfg.phaseClassification && T > 0 && e > s + 2) {
            ev.frontalLead_s = phaseLead_s(s, e, 1, &ev.phase_deg);
            lead = ev.frontalLead_s;
        }
        if (frontal) {
            // Measured on simulated and real (IPOL) forward walks: the frontal fall is the steeper.
            ev.slopeType = riseSteeper ? StepType::Backward : StepType::Forward;
            c.step.type = lead > 0 ? StepType::Forward : StepType::Backward;
            c.ownRange = ev.frontalRange_ms2;
            ev.strength = ev.frontalRange_ms2 / std::max(ev.lateralRange_ms2, 1e-9);
        } else {
            ev.slopeType = riseSteeper == (ls > 0) ? StepType::Left : StepType::Right;
            c.step.type = ev.slopeType;
            c.ownRange = ev.lateralRange_ms2;
            ev.strength = ev.lateralRange_ms2 / std::max(ev.frontalRange_ms2, 1e-9);
        }
        c.step.start_s = ts - delay_s;
        c.step.end_s = te - delay_s;
        return c;
    }

    // ---- §7 merge ----------------------------------------------------------------------
    static double overlap(const Step& a, const Step& b) {
        return std::min(a.end_s, b.end_s) - std::max(a.start_s, b.start_s);
    }
    bool conflicts(const Step& a, const Step& b) const {
        const double shorter = std::min(a.end_s - a.start_s, b.end_s - b.start_s);
        return overlap(a, b) > cfg.overlapFraction * shorter;
    }

    /// Drops the pending steps of the other axis or lateral lane that overlap `c` (§7 merge).
    void eraseConflicting(const Candidate& c) {
        for (auto it = pending.begin(); it != pending.end();) {
            if (it->lane != c.lane && conflicts(it->step, c.step)) {
                it = pending.erase(it);
                ++st.mergeDropped;
            } else {
                ++it;
            }
        }
    }

    /// §7 merge; false when the candidate lost to an overlapping step.
    bool accept(Candidate c) {
        if (!emitted.empty() && conflicts(c.step, emitted.back())) {
            ++st.mergeDropped;
            return false;
        }
        double best = -1.0;
        for (const auto& p : pending)
            if (p.lane != c.lane && conflicts(p.step, c.step))
                best = std::max(best, p.step.evidence.strength);
        if (best >= 0.0) {
            if (c.step.evidence.strength <= best) {
                ++st.mergeDropped;
                return false;
            }
            eraseConflicting(c);
        }
        auto pos =
            std::upper_bound(pending.begin(), pending.end(), c.step.start_s,
                             [](double t, const Candidate& x) { return t < x.step.start_s; });
        pending.insert(pos, std::move(c));
        return true;
    }

    // ---- §8 corrections and emission --------------------------------------------------
    /// StepSettings::lateralOpeningConfirm: a step that a tentative bout opening overlaps
    /// waits until the lane's next candidate has decided on the opening.
    /// The next candidate is due within lateralMaxDurationFactor (1.3 by default) windows of
    /// the opening's end and is known half a window later; at most that long.
    bool heldByOpening(const Step& x, double tNow) const {
        const double wait_s = (longestSidestep_windows() + 0.5) * cfg.lateralWindow_s;
        for (const auto& ln : lanes)
            if (ln.tentativeEnd >= 0 && tNow - ln.tentative.step.end_s < wait_s &&
                conflicts(x, ln.tentative.step))
                return true;
        return false;
    }

    void emitReady(double now, bool all) {
        const double tNow = now - delay_s;
        while (!pending.empty()) {
            // A step waits for the two next ones and mergeWait_s after them (or a pause); the
            // first frontal step of a bout also for the bout's 4th step (boutStartWaits, asked
            // last: it reads the pending bout, the time tests are cheap).
            const bool ready =
                all || (((pending.size() >= 3 && tNow - pending[2].step.end_s >= cfg.mergeWait_s) ||
                         tNow - pending[0].step.end_s >= cfg.maxStepDuration_s + cfg.mergeWait_s) &&
                        !boutStartWaits(tNow) && !heldByOpening(pending.front().step, tNow));
            if (!ready) break;
            finalizeNow_s = all ? std::numeric_limits<double>::infinity() : tNow;
            finalizeFront();
        }
    }

    /// What the §8 degenerate test says of candidate c among its neighbours nb (the two
    /// previous final steps and the two next pending ones); endsBout: nothing frontal follows
    /// it within a pause (boutEnd).
    struct DegenerateVerdict {
        bool degenerate = false;
        bool closingStill = false;      ///< closingMinVerticalFraction: dropped, not merged
        double medianDuration_s = 0.0;  ///< the neighbours' median duration (merge rule)
    };
    DegenerateVerdict degenerateVerdict(const Candidate& c, const std::vector<const Step*>& nb,
                                        bool endsBout) const {
        const Step& s = c.step;
        const double dur = s.end_s - s.start_s;
        DegenerateVerdict v;
        v.degenerate = dur < cfg.minStepDuration_s;
        if (!nb.empty()) {
            // The typical duration is that of the neighbours on its own axis (a sidestep
            // lasts about twice a frontal step); all neighbours when none is on its axis.
            std::vector<double> d, dAll;
            double amp = 0.0, vamp = 0.0;
            int na = 0;
            for (const Step* p : nb) {
                dAll.push_back(p->end_s - p->start_s);
                if (p->evidence.axis == s.evidence.axis) {
                    d.push_back(p->end_s - p->start_s);
                    amp += p->evidence.axis == StepAxis::Frontal ? p->evidence.frontalRange_ms2
                                                                 : p->evidence.lateralRange_ms2;
                    vamp += p->evidence.verticalRange_ms2;
                    ++na;
                }
            }
            if (d.empty()) d.swap(dAll);
            std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
            const double med = d[d.size() / 2];
            v.medianDuration_s = med;
            if (dur < cfg.degenerateDurationFraction * med) v.degenerate = true;
            if (s.evidence.axis == StepAxis::Frontal &&
                s.evidence.areaDensity_ms2 < s.evidence.areaThreshold_ms2 &&
                dur < cfg.degenerateLowDensityFraction * med)
                v.degenerate = true;
            // Too small against the vertical swing of the steps around it, e.g.
            // the weight shift before the first step of a walk (PedNav addition).
            std::vector<double> vr;
            for (const Step* p : nb)
                if (std::abs(p->start_s - s.start_s) <= cfg.degenerateNeighbourhood_s)
                    vr.push_back(p->evidence.verticalRange_ms2);
            if (!vr.empty()) {
                std::nth_element(vr.begin(), vr.begin() + vr.size() / 2, vr.end());
                if (s.evidence.verticalRange_ms2 <
                    cfg.degenerateVerticalFraction * vr[vr.size() / 2])
                    v.degenerate = true;
                // StepSettings::closingMinVerticalFraction: the last frontal step of a bout
                // whose centre of gravity hardly rises and falls is the walker coming to rest;
                // it is dropped, never merged (into a sidestep that follows it, say). endsBout
                // (boutEnd) reads the pending steps, as the bout-edge rules do: a candidate that
                // is still within its mergeWait_s may yet be replaced.
                if (frontalStep(s) && endsBout &&
                    s.evidence.verticalRange_ms2 <
                        cfg.closingMinVerticalFraction * vr[vr.size() / 2])
                    v.degenerate = v.closingStill = true;
            }
            // A turning step (turningStepRate_dps) is exempt: in a pivot the trunk turns
            // more than it moves forward, so its frontal swing is small for a whole step.
            // So is a frontal step whose centre of gravity rose and fell like its neighbours'
            // (degenerateVerticalKeepFraction): the first step from standing, a pivot.
            if (na > 0 && c.ownRange < cfg.degenerateAmplitudeFraction * amp / na) {
                const bool verticalStep =
                    frontalStep(s) && cfg.degenerateVerticalKeepFraction > 0.0 &&
                    s.evidence.verticalRange_ms2 >= cfg.degenerateVerticalKeepFraction * vamp / na;
                if (!s.evidence.turning && !verticalStep) v.degenerate = true;
            }
        }
        return v;
    }

    void finalizeFront() {
        Candidate c = std::move(pending.front());
        pending.pop_front();
        Step& s = c.step;
        // An opening step (openBoutStep) stays only when the two next frontal steps of its
        // bout agree on backward: a forward walker's first boundary is its first heel strike.
        // Or on forward (StepSettings::openingForward), when its vertical range is a step's:
        // the trunk's weight shift before a forward walker's first heel strike moves it too,
        // but lifts no foot.
        if (c.opening) {
            const bool inBout =
                pending.size() >= 2 && pending[0].step.start_s - s.end_s < cfg.maxStepDuration_s;
            const StepType next =
                inBout ? agreeing(pending[0].step, pending[1].step) : StepType::Unknown;
            const bool keep =
                next == StepType::Backward ||
                (next == StepType::Forward && cfg.openingForward &&
                 s.evidence.verticalRange_ms2 >= cfg.openingForwardMinVerticalFraction * 0.5 *
                                                     (pending[0].step.evidence.verticalRange_ms2 +
                                                      pending[1].step.evidence.verticalRange_ms2));
            if (!keep) {
                ++st.frontalRejected;
                return;
            }
            s.type = next;
        }
        // Neighbours: the two previous (final) and the two next (pending).
        std::vector<const Step*> nb;
        for (std::size_t i = emitted.size() > 2 ? emitted.size() - 2 : 0; i < emitted.size(); ++i)
            nb.push_back(&emitted[i]);
        for (std::size_t i = 0; i < pending.size() && i < 2; ++i) nb.push_back(&pending[i].step);
        // Degenerate (too short or too small): part of a neighbour (§8).
        const DegenerateVerdict verdict = degenerateVerdict(c, nb, boutEnd(s));
        const bool degenerate = verdict.degenerate;
        if (!nb.empty()) {
            const double med = verdict.medianDuration_s;
            if (degenerate && !verdict.closingStill && !pending.empty()) {
                Step& next = pending.front().step;
                const double gapNext = next.start_s - s.end_s;
                const double gapPrev = emitted.empty() ? 1e300 : s.start_s - emitted.back().end_s;
                const double withNext = next.end_s - s.start_s;
                const double withPrev = emitted.empty() ? 1e300 : s.end_s - emitted.back().start_s;
                // Merge into the neighbour it touches whose merged duration is most typical.
                if (gapNext < cfg.degenerateMergeGapFraction * med &&
                    (std::abs(withNext - med) < std::abs(withPrev - med) ||
                     gapPrev > cfg.degenerateMergeGapFraction * med)) {
                    next.start_s = s.start_s;
                    next.evidence.correction = StepCorrection::MergedDegenerate;
                }
            }
        }
        // The pivot of a turn on the spot (pivotDensityFraction): part of the next frontal
        // step, which it touches (the swing that follows it). Otherwise it stays a step.
        if (!degenerate && frontalStep(s) && s.evidence.turning && !pending.empty() &&
            !pending.front().opening &&
            s.evidence.areaDensity_ms2 < cfg.pivotDensityFraction * s.evidence.areaThreshold_ms2) {
            Step& next = pending.front().step;
            if (frontalStep(next) &&
                next.start_s - s.end_s < cfg.degenerateMergeGapFraction * (s.end_s - s.start_s)) {
                next.start_s = s.start_s;
                next.evidence.correction = StepCorrection::MergedPivot;
                return;
            }
        }
        if (degenerate) return;
        // A unit being handled at a walk's edge (handlingTiltChange_deg; docs/validation.md,
        // "A unit being handled"): no step. Nor is the step that directly follows a handled
        // one (no pause, no kept step between) and ends the walk: the rest of the handling,
        // when it took more than one candidate.
        s.evidence.tiltChange_deg = tiltChange_deg(s.start_s, s.end_s);
        if (cfg.handlingTiltChange_deg > 0.0) {
            const bool endsWalk = pending.empty() ||
                                  pending.front().step.start_s - s.end_s >= cfg.maxStepDuration_s ||
                                  endsBeforeRest(s, true);
            const bool tilted = s.evidence.tiltChange_deg > cfg.handlingTiltChange_deg;
            const bool followsHandling = lastHandlingEnd > lastEmittedEnd &&
                                         s.start_s - lastHandlingEnd < cfg.maxStepDuration_s;
            if ((tilted && (afterPause(s) || endsWalk)) || (endsWalk && followsHandling)) {
                ++st.handlingDropped;
                lastHandlingEnd = s.end_s;
                return;
            }
        }
        // A turning step (turningStepRate_dps) stays forward: no vote or check retypes it.
        const bool turning = s.evidence.turning;
        if (s.evidence.axis == StepAxis::Frontal && !turning) phaseVote(s);
        // Type verification (§8): differs from its two previous and its two next.
        // At the edge of a walking segment (after a pause), the next two alone decide.
        std::vector<const Step*> nbType;
        if (cfg.typeCorrection) {
            const double pause = cfg.maxStepDuration_s;
            const bool prevOk = emitted.size() >= 2 && s.start_s - emitted.back().end_s < pause;
            const bool edge = cfg.edgeTypeCorrection &&
                              (emitted.empty() || s.start_s - emitted.back().end_s >= pause);
            if (prevOk || edge)
                for (const Step* p : nb)
                    if (p->end_s <= s.start_s ? prevOk : true) nbType.push_back(p);
        }
        if (nbType.size() >= 4 ||
            (nbType.size() >= 2 && cfg.edgeTypeCorrection && pending.size() >= 2 &&
             (emitted.empty() || s.start_s - emitted.back().end_s >= cfg.maxStepDuration_s))) {
            const StepType t0 = nbType.back()->type;
            bool same = true;
            for (const Step* p : nbType) same = same && p->type == t0;
            if (same && s.type != t0 && !turning) {
                StepType check = s.type;
                if (s.evidence.axis == StepAxis::Frontal)
                    check = s.evidence.slopeType;
                else
                    check = (s.evidence.maxPosition < 0.5) == (c.lane != kRightLane)
                                ? StepType::Left
                                : StepType::Right;
                if (check == t0) {
                    s.type = t0;
                    s.evidence.correction = StepCorrection::Reclassified;
                }
            }
        }
        if (cfg.gaitInitiationForward && !frontalStep(s)) gaitInitiationType(s);
        if (cfg.gaitInitiationForward && frontalStep(s) && !turning) gaitInitiationFrontal(s);
        const bool startsBout = boutStart(s), endsBout = boutEnd(s) || endsBeforeRest(s);
        if (cfg.boutEdgeTypes && frontalStep(s) && !turning) boutEdgeType(s, startsBout, endsBout);
        finishStep(s);
        if (walkingStep(s) && (startsBout || endsBout)) s.evidence.boutEdge = true;
        // StepSettings::turnLengthCosine: the trunk turned by Δψ over the step, over its final
        // span (a merged pivot or half step included). A single gyro far from the vertical
        // reads pitch and roll as turns: no turn is taken from it.
        s.evidence.turn_deg = singleGyroTilted
                                  ? std::numeric_limits<double>::quiet_NaN()
                                  : netTurn_deg(sampleAt(s.start_s), sampleAt(s.end_s));
        if (cfg.turnLengthCosine && std::isfinite(s.evidence.turn_deg))
            // (cos is not monotonic past 90°: a step turned further keeps the least share)
            s.evidence.turnLengthFactor =
                std::max(cfg.turnLengthMinFactor,
                         std::cos(std::min(std::abs(s.evidence.turn_deg), 90.0) * kRad));
        // The factors besides K and the type's (§9 additions), once: the walk calibration
        // fits K with the same weight.
        s.evidence.lengthWeight =
            (s.evidence.boutEdge ? cfg.boutEdgeLengthFactor : 1.0) * s.evidence.turnLengthFactor;
        s.length_m *= s.evidence.lengthWeight;
        if (s.start_s >= givenOutEnd) out.push_back(s);  // autoMountingReplay: not twice
        emitted.push_back(s);
        if (emitted.size() > 3) emitted.pop_front();
        lastFinalStartedBout = startsBout;
        lastEmittedEnd = s.end_s;
    }

    /// StepSettings::phaseVoteAmbiguity_deg: a frontal step whose phase is within the
    /// ambiguity of 0° or ±180° takes the sign of Σ sin(phase) over itself and the frontal
    /// steps of its bout among its two previous (final) and two next (pending) neighbours.
    void phaseVote(Step& s) const {
        const double amb = cfg.phaseVoteAmbiguity_deg;
        const double ph = s.evidence.phase_deg;
        if (!(amb > 0.0) || !std::isfinite(ph)) return;
        if (phaseClear(ph)) return;  // clear on its own
        const double pause = cfg.maxStepDuration_s;
        double vote = std::sin(ph * kRad);
        int voters = 0;
        auto add = [&](const Step& x) {
            if (x.evidence.axis != StepAxis::Frontal || !std::isfinite(x.evidence.phase_deg))
                return false;
            if (x.evidence.turning) return true;  // in the bout, but its phase says nothing
            vote += std::sin(x.evidence.phase_deg * kRad);
            ++voters;
            return true;
        };
        double edge = s.start_s;  // walk back through the bout: contiguous frontal steps only
        int back = 0;
        for (auto it = emitted.rbegin(); it != emitted.rend() && back < 2; ++it, ++back) {
            if (edge - it->end_s >= pause || !add(*it)) break;
            edge = it->start_s;
        }
        edge = s.end_s;
        for (std::size_t i = 0; i < pending.size() && i < 2; ++i) {
            const Step& x = pending[i].step;
            if (x.start_s - edge >= pause || !add(x)) break;
            edge = x.end_s;
        }
        if (voters == 0) return;
        if (changeNeighbours(s)) {
            double after = cfg.phaseVoteNewDirection ? newDirectionPhase() : kNan;
            if (!std::isfinite(after) && cfg.phaseVoteTransition) after = transitionPhase(s);
            if (std::isfinite(after)) vote = std::sin(after * kRad);
        }
        const StepType t = vote > 0.0 ? StepType::Forward : StepType::Backward;
        if (t != s.type) {
            s.type = t;
            s.evidence.correction = StepCorrection::Reclassified;
        }
    }

    /// StepSettings::phaseVoteTransition for ambiguous step s (about to be final): the phase
    /// of the next step when the previous step has s's sign, the next is ambiguous with the
    /// other sign and the one after it clear with that sign; NaN otherwise. Needs
    /// changeNeighbours(s).
    double transitionPhase(const Step& s) const {
        const double amb = cfg.phaseVoteAmbiguity_deg;
        const Step &w = emitted.back(), &x = pending[0].step, &y = pending[1].step;
        auto clear = [&](const Step& q) { return phaseClear(q.evidence.phase_deg); };
        const auto positive = phasePositive;
        const bool own = positive(s);
        // Both ambiguous at the same boundary (0° or ±180°), on either side of it.
        const bool sameBoundary =
            (std::abs(x.evidence.phase_deg) < amb) == (std::abs(s.evidence.phase_deg) < amb);
        if (clear(x) || positive(x) == own || !sameBoundary || positive(w) != own || !clear(y) ||
            positive(y) != positive(x))
            return kNan;
        return x.evidence.phase_deg;
    }

    /// StepSettings::phaseVoteNewDirection for ambiguous step s (about to be final): the phase
    /// of the next step when the previous step is clear with one sign and the next two are
    /// clear with the other; NaN otherwise. Needs changeNeighbours(s).
    double newDirectionPhase() const {
        const Step &w = emitted.back(), &x = pending[0].step, &y = pending[1].step;
        const auto positive = phasePositive;
        for (const Step* q : {&w, &x, &y})
            if (!phaseClear(q->evidence.phase_deg)) return kNan;
        if (positive(x) != positive(y) || positive(w) == positive(x)) return kNan;
        return x.evidence.phase_deg;
    }
    /// A step's phase on the forward side of the boundary (sin > 0).
    static bool phasePositive(const Step& q) { return std::sin(q.evidence.phase_deg * kRad) > 0.0; }
    /// The neighbours the direction-change rules read (the last final step and the next two
    /// pending ones) are frontal, not turning, with a phase, and in one bout with s.
    bool changeNeighbours(const Step& s) const {
        const double pause = cfg.maxStepDuration_s;
        if (pending.size() < 2 || emitted.empty()) return false;
        const Step &w = emitted.back(), &x = pending[0].step, &y = pending[1].step;
        auto usable = [&](const Step& q) {
            return frontalStep(q) && !q.evidence.turning && std::isfinite(q.evidence.phase_deg);
        };
        return usable(w) && usable(x) && usable(y) && s.start_s - w.end_s < pause &&
               x.start_s - s.end_s < pause && y.start_s - x.end_s < pause;
    }

    /// A phase at least phaseVoteAmbiguity_deg away from 0° and ±180° (phaseVote).
    bool phaseClear(double phase_deg) const {
        const double p = std::abs(phase_deg), amb = cfg.phaseVoteAmbiguity_deg;
        return p >= amb && p <= 180.0 - amb;
    }
    /// s follows a pause (or nothing): it starts a walk.
    bool afterPause(const Step& s) const {
        return emitted.empty() || s.start_s - emitted.back().end_s >= cfg.maxStepDuration_s;
    }

    static bool frontalStep(const Step& x) { return x.evidence.axis == StepAxis::Frontal; }
    /// A forward or backward step, whichever axis found it (gaitInitiationForward).
    static bool walkingStep(const Step& x) {
        return x.type == StepType::Forward || x.type == StepType::Backward;
    }
    /// s (about to be final) starts a bout: after a pause, a sidestep or nothing.
    bool boutStart(const Step& s) const {
        return emitted.empty() || s.start_s - emitted.back().end_s >= cfg.maxStepDuration_s ||
               !walkingStep(emitted.back());
    }
    /// Pending step i ends a bout: nothing, a pause or a lateral step follows it.
    bool pendingEndsBout(std::size_t i) const {
        return i + 1 >= pending.size() ||
               pending[i + 1].step.start_s - pending[i].step.end_s >= cfg.maxStepDuration_s ||
               !frontalStep(pending[i + 1].step);
    }
    /// Two frontal steps of one type, less than a pause apart: that type; else Unknown.
    StepType agreeing(const Step& a, const Step& b) const {
        const double gap = std::max(a.start_s, b.start_s) - std::min(a.end_s, b.end_s);
        return frontalStep(a) && frontalStep(b) && a.type == b.type && gap < cfg.maxStepDuration_s
                   ? a.type
                   : StepType::Unknown;
    }

    /// StepSettings::gaitInitiationForward: lateral step s (about to be final), the first or
    /// second step of a walk, followed by two frontal steps agreeing on forward: forward.
    void gaitInitiationType(Step& s) const {
        const double pause = cfg.maxStepDuration_s;
        const std::size_t n = emitted.size();
        bool walkStart = afterPause(s);
        if (!walkStart && frontalStep(emitted[n - 1]))  // the second step, after a frontal first
            walkStart = n == 1 || emitted[n - 1].start_s - emitted[n - 2].end_s >= pause;
        if (!walkStart || pending.empty() || pending[0].step.start_s - s.end_s >= pause) return;
        if (!forwardAhead(0)) return;
        s.type = StepType::Forward;
        s.evidence.correction = StepCorrection::Reclassified;
    }
    /// gaitInitiationForward, the other order: frontal step s (about to be final) is a walk's
    /// first step and the lateral step after it is the weight shift (gaitInitiationType
    /// makes it forward): s takes the type of the two frontal steps after that one.
    void gaitInitiationFrontal(Step& s) const {
        const double pause = cfg.maxStepDuration_s;
        if (!afterPause(s) || pending.size() < 3 || frontalStep(pending[0].step) ||
            pending[0].step.start_s - s.end_s >= pause ||
            pending[1].step.start_s - pending[0].step.end_s >= pause || !forwardAhead(1))
            return;
        s.type = StepType::Forward;
        s.evidence.correction = StepCorrection::Reclassified;
    }
    /// The frontal steps of the bout that starts at pending step `from` (fragments skipped)
    /// begin with two that agree on forward, and neither is an opening candidate.
    bool forwardAhead(std::size_t from) const {
        const BoutAhead next = boutStepsAhead(from);  // frontal, without fragments
        if (next.size < 2) return false;
        const Candidate &a = pending[next.index[0]], &b = pending[next.index[1]];
        return !a.opening && !b.opening && agreeing(a.step, b.step) == StepType::Forward;
    }

    /// agreeing(), for two final steps that are not themselves a bout's first or last step
    /// (in a short bout, its closing steps are typed by its middle, not by its opening).
    StepType agreeingInside(const Step& a, const Step& b) const {
        return a.evidence.boutEdge || b.evidence.boutEdge ? StepType::Unknown : agreeing(a, b);
    }

    /// StepSettings::boutEdgeTypes: a frontal step at the start of a bout (after a pause or a
    /// lateral step) takes the type of the next frontal steps when they are close and agree;
    /// at its end (before a pause or a lateral step), that of the previous ones.
    /// boutEdgeSteps 2: the first two steps take the type of the 3rd and 4th, the last two
    /// that of the two before them.
    void boutEdgeType(Step& s, bool start, bool end) const {
        const bool two = cfg.boutEdgeSteps >= 2;
        StepType t0 = StepType::Unknown;
        const std::size_t nf = emitted.size();
        if (start && !end) {
            const BoutAhead next = boutStepsAhead(0);
            if (two && next.size >= 3)
                t0 = agreeing(pending[next.index[1]].step, pending[next.index[2]].step);
            else if (pending.size() >= 2 && !pendingEndsBout(0))
                t0 = agreeing(pending[0].step, pending[1].step);
        } else if (two && !start && !end && lastFinalStartedBout && pending.size() >= 2 &&
                   !pendingEndsBout(0)) {
            t0 = agreeing(pending[0].step, pending[1].step);  // the second step of the bout
        } else if (end && !start) {
            // The last step: the two before the second-to-last (two) or before it (one).
            if (two && nf >= 3 && frontalStep(emitted[nf - 1]))
                t0 = agreeingInside(emitted[nf - 2], emitted[nf - 3]);
            else if (nf >= 2)
                t0 = agreeingInside(emitted[nf - 1], emitted[nf - 2]);
        } else if (two && !start && !end && pendingEndsBout(0) && nf >= 2) {
            t0 = agreeingInside(emitted[nf - 1], emitted[nf - 2]);  // the second-to-last
        }
        if (t0 != StepType::Unknown && t0 != s.type &&
            (t0 == StepType::Forward || t0 == StepType::Backward)) {
            s.type = t0;
            s.evidence.correction = StepCorrection::Reclassified;
        }
    }
    /// The pending steps of the bout that s (about to be final) starts, in order, without the
    /// fragments among them: a step shorter than degenerateDurationFraction × their median
    /// duration is a piece of a step that §8 will merge, not a step of its own. `from`: the
    /// index of the first of them in `pending`; at most the first kAhead steps are read.
    /// `closed`: the bout ends within `pending` (a pause, a lateral step or the end of the
    /// recording follows it). Fixed-size: it runs per sample while a bout's first step waits.
    static constexpr std::size_t kAhead = 6;
    struct BoutAhead {
        std::array<std::size_t, kAhead> index{};
        std::size_t size = 0;
        bool closed = false;
        double medianDuration_s = 0.0;  ///< of the steps read (fragments included)
    };
    BoutAhead boutStepsAhead(std::size_t from) const {
        BoutAhead out;
        std::array<double, kAhead> d{};
        std::size_t n = from;
        while (n < pending.size() && n - from < kAhead && frontalStep(pending[n].step) &&
               (n == from || !pendingEndsBout(n - 1))) {
            d[n - from] = pending[n].step.end_s - pending[n].step.start_s;
            ++n;
        }
        out.closed = n < pending.size() && n - from < kAhead;
        const std::size_t m = n - from;
        if (m == 0) return out;
        std::array<double, kAhead> sorted = d;
        std::nth_element(sorted.begin(), sorted.begin() + m / 2, sorted.begin() + m);
        const double med = sorted[m / 2];
        out.medianDuration_s = med;
        for (std::size_t k = 0; k < m; ++k)
            if (d[k] >= cfg.degenerateDurationFraction * med) out.index[out.size++] = from + k;
        return out;
    }
    /// The front pending step starts a frontal bout that boutEdgeSteps 2 types by its 3rd and
    /// 4th steps (boutEdgeType), and those are not all found yet: it waits for them, unless
    /// the bout has ended (a pause, a lateral step), four further candidates are pending
    /// (the bound of §8), or the time for four steps of the bout's median duration, plus
    /// mergeWait_s, has passed since its end (`tNow`, delay-corrected; a slow walker's bout
    /// waits longer than maxStepDuration_s + mergeWait_s, a stopped one no longer).
    /// gaitInitiationForward: so does a walk's first frontal step followed by a lateral one,
    /// for the two frontal steps after that (gaitInitiationFrontal), within the same bounds.
    bool boutStartWaits(double tNow) const {
        if (gaitInitiationWaits(tNow)) return true;
        if (!cfg.boutEdgeTypes || cfg.boutEdgeSteps < 2 || pending.size() < 2 ||
            pending.size() > 4 || !frontalStep(pending.front().step) ||
            !boutStart(pending.front().step) || pendingEndsBout(0))
            return false;
        return waitsFor(3, 1, tNow);
    }
    bool gaitInitiationWaits(double tNow) const {
        if (!cfg.gaitInitiationForward || pending.size() < 2 || pending.size() > 4) return false;
        const Step &s = pending[0].step, &lat = pending[1].step;
        if (!frontalStep(s) || frontalStep(lat) || lat.start_s - s.end_s >= cfg.maxStepDuration_s ||
            !afterPause(s))
            return false;
        return waitsFor(2, 2, tNow);
    }
    /// The front pending step waits for `need` frontal steps of the bout that starts at
    /// pending step `from`: not while they are found or the bout has ended, and no longer
    /// than four of their median durations (or its own, if longer) + mergeWait_s after its end.
    bool waitsFor(std::size_t need, std::size_t from, double tNow) const {
        const BoutAhead ahead = boutStepsAhead(from);
        if (ahead.size >= need || ahead.closed) return false;
        const Step& s = pending.front().step;
        const double typical = std::max(ahead.medianDuration_s, s.end_s - s.start_s);
        return tNow - s.end_s < 4.0 * typical + cfg.mergeWait_s;
    }
    /// StepSettings::boutEndPastRest: s (about to be final) is followed by one candidate that
    /// the §8 degenerate test, asked now, would drop or merge away, and by nothing frontal
    /// within a pause after that: the walker standing after the walk. A prediction: the test
    /// is asked with the neighbours the candidate has now (the step before s, s, and the
    /// pending ones after it; one more may come), and only once what follows the candidate is
    /// known, a later candidate or a pause since its end (else s is not taken as an end: the
    /// rule declines, it never waits). walkEnd: a lateral step after the candidate does not
    /// count as an end (the walk goes on sideways); only nothing, or a pause, does.
    bool endsBeforeRest(const Step& s, bool walkEnd = false) const {
        if (!cfg.boutEndPastRest || pending.empty() || pending.front().opening) return false;
        const Candidate& rest = pending.front();
        if (pending.size() < 2 && finalizeNow_s - rest.step.end_s < cfg.maxStepDuration_s)
            return false;
        const bool restEndsBout =
            pending.size() < 2 ||
            pending[1].step.start_s - rest.step.end_s >= cfg.maxStepDuration_s ||
            (!walkEnd && !frontalStep(pending[1].step));
        if (!restEndsBout) return false;
        std::vector<const Step*> nb;
        if (!emitted.empty()) nb.push_back(&emitted.back());
        nb.push_back(&s);
        for (std::size_t i = 1; i < pending.size() && i < 3; ++i) nb.push_back(&pending[i].step);
        return degenerateVerdict(rest, nb, restEndsBout).degenerate;
    }
    /// s (about to be final) ends its bout: the next step is far, lateral, or there is none.
    bool boutEnd(const Step& s) const {
        return pending.empty() || pending.front().step.start_s - s.end_s >= cfg.maxStepDuration_s ||
               !frontalStep(pending.front().step);
    }

    void finishStep(Step& s) const {
        double L = kLength * std::pow(std::max(0.0, s.evidence.verticalRange_ms2), 0.25);
        switch (s.type) {
            case StepType::Backward:
                L *= cfg.backwardLengthFactor;
                s.directionOffset_deg = 180.0;
                break;
            case StepType::Left:
                L *= cfg.lateralLengthFactor;
                s.directionOffset_deg = -90.0;
                break;
            case StepType::Right:
                L *= cfg.lateralLengthFactor;
                s.directionOffset_deg = 90.0;
                break;
            default:
                s.directionOffset_deg = 0.0;
                break;
        }
        s.length_m = L;
    }
};

StepDetector::StepDetector(double rate_hz, const StepSettings& settings)
    : d_(std::make_unique<Impl>(rate_hz, settings)) {}
StepDetector::~StepDetector() = default;
StepDetector::StepDetector(StepDetector&&) noexcept = default;
StepDetector& StepDetector::operator=(StepDetector&&) noexcept = default;

void StepDetector::reset() {
    d_->resetState();
}
void StepDetector::update(double time_s, const Eigen::Vector3d& acc_sensor) {
    d_->update(time_s, acc_sensor, Eigen::Vector3d::Zero(), 0);
}
void StepDetector::update(double time_s, const Eigen::Vector3d& acc_sensor,
                          const Eigen::Vector3d& gyro_sensor, int gyroAxes) {
    d_->update(time_s, acc_sensor, gyro_sensor, gyroAxes);
}

StepInputReader::StepInputReader(const Recording& rec) {
    const Channel* a = rec.find(ChannelKind::Acceleration);
    if (!a || a->axisCount() < 3)
        throw std::invalid_argument("step detection: need a 3-axis acceleration channel");
    for (int i = 0; i < 3; ++i) acc_[i] = &a->axes[static_cast<std::size_t>(i)];
    const Recording::GyroLayout g = rec.gyroLayout();
    gyroAxes_ = g.axes;
    if (g.axes == 3)
        for (int i = 0; i < 3; ++i) gyro_[i] = &g.channel->axes[static_cast<std::size_t>(i)];
    else if (g.axes == 1)
        gyro_[2] = &g.channel->axes[g.zAxis];  // a single gyro: about sensor z (the PNS's)
}

Eigen::Vector3d StepInputReader::acc(std::size_t i) const {
    return {(*acc_[0])[i], (*acc_[1])[i], (*acc_[2])[i]};
}

Eigen::Vector3d StepInputReader::push(StepDetector& det, double time_s, std::size_t i) const {
    const Eigen::Vector3d a = acc(i);
    if (gyroAxes_ == 3)
        det.update(time_s, a, Eigen::Vector3d((*gyro_[0])[i], (*gyro_[1])[i], (*gyro_[2])[i]), 3);
    else if (gyroAxes_ == 1)
        det.update(time_s, a, Eigen::Vector3d(0.0, 0.0, (*gyro_[2])[i]), 1);
    else
        det.update(time_s, a);
    return a;
}
void StepDetector::flush() {
    if (d_->frontalOpen && d_->n > 0) {
        d_->frontalOpen = false;
        d_->closeBoutStep(d_->lastFrontalStart, d_->lastFrontalAnchor, d_->n - 1);
    }
    d_->emitReady(0.0, true);
    d_->st.pendingSteps = 0;
}
std::vector<Step> StepDetector::takeSteps() {
    std::vector<Step> r;
    r.swap(d_->out);
    return r;
}
const StepDetectorState& StepDetector::state() const {
    return d_->st;
}
const StepSettings& StepDetector::settings() const {
    return d_->cfg;
}
double StepDetector::rate_hz() const {
    return d_->rate;
}
double StepDetector::filterDelay_s() const {
    return d_->delay_s;
}
Eigen::Vector3d StepDetector::frontal_sensor() const {
    return d_->st.R_walk_sensor.row(0).transpose();
}

StepDetectionResult detectSteps(const Recording& recIn, const StepSettings& settings) {
    StepDetectionResult res;
    const Channel* acc = recIn.find(ChannelKind::Acceleration);
    if (!acc || acc->axisCount() < 3 || recIn.size() < 2)
        throw std::invalid_argument(
            "detectSteps: need a 3-axis acceleration channel and 2 samples");
    ResampleResult rs;
    double r = 0.0;
    const Recording& in = stepDetectionInput(recIn, settings, rs, r);
    const Recording* rec = &in;
    res.resampled = rec != &recIn;
    StepDetector det(r, settings);
    const StepInputReader input(*rec);
    for (std::size_t i = 0; i < rec->size(); ++i) input.push(det, rec->time_s[i], i);
    det.flush();
    res.steps = det.takeSteps();
    res.rate_hz = r;
    res.samples = rec->size();
    res.frontal_sensor = det.frontal_sensor();
    res.handlingDropped = det.state().handlingDropped;
    res.missedCrossings = det.state().missedCrossings;
    return res;
}

const Recording& stepDetectionInput(const Recording& rec, const StepSettings& settings,
                                    ResampleResult& storage, double& rate_hz) {
    // Uniform time base within 1 %: processed as is.
    if (isUniformTimeBase(rec.time_s)) {
        rate_hz = rec.meanRate_hz();
        return rec;
    }
    storage = resample(rec, ResampleSettings{settings.processingRate_hz, settings.maxGap_s});
    rate_hz = settings.processingRate_hz;
    return storage.recording;
}

MountingCheck checkMounting(const Recording& recIn, const StepSettings& settings) {
    MountingCheck out;
    const Channel* acc = recIn.find(ChannelKind::Acceleration);
    if (settings.mounting == Mounting::Auto || !acc || acc->axisCount() < 3 || recIn.size() < 2)
        return out;
    // The walk's own axis, learnt as Auto learns it (the same input as detectSteps()); the
    // detection stops as soon as the axis is frozen (autoMountingLearn_s of walking), so the
    // check costs at most that much of the walk.
    ResampleResult rs;
    double rate = 0.0;
    const Recording* rec = &stepDetectionInput(recIn, settings, rs, rate);
    StepSettings learn = settings;
    learn.mounting = Mounting::Auto;
    StepDetector det(rate, learn);
    const StepInputReader input(*rec);
    bool frozen = false;
    Eigen::Vector3d up = Eigen::Vector3d::Zero();  // the mean specific force up to the freeze
    for (std::size_t i = 0; i < rec->size() && !frozen; ++i) {
        up += input.push(det, rec->time_s[i], i);
        out.learntSteps += det.takeSteps().size();
        frozen = i > 0 && !det.state().mountingLearning;
    }
    if (!frozen) {
        det.flush();
        out.learntSteps += det.takeSteps().size();
        if (out.learntSteps < 20) return out;
    }
    if (!(up.norm() > 0.0)) return out;
    up.normalize();
    const Eigen::Vector3d learnt = det.frontal_sensor();
    const Eigen::Vector3d axis = mountingAxis_sensor(settings.mounting);
    // The configured axis as the detector uses it (Impl::frontalUnit).
    const Eigen::Vector3d set = levelledFrontal(axis, up, settings.frontalHorizontalMin);
    out.checked = true;
    out.learnt_sensor = learnt.normalized();
    out.verticalMounting =
        (axis - axis.dot(up) * up).norm() < settings.frontalHorizontalMin * axis.norm();
    const Eigen::Vector3d lh = (learnt - learnt.dot(up) * up).normalized();
    out.angle_deg = std::acos(std::clamp(lh.dot(set), -1.0, 1.0)) / kRad;
    out.mismatch = out.verticalMounting || out.angle_deg > settings.mountingCheckAngle_deg;
    out.nearest = nearestMounting(out.learnt_sensor);
    return out;
}

std::string mountingCheckMessage(const MountingCheck& c, Mounting configured) {
    if (!c.checked || !c.mismatch) return {};
    const std::string set = mountingName(configured), near = mountingName(c.nearest);
    const std::string angle = std::to_string(static_cast<long>(std::lround(c.angle_deg)));
    if (c.verticalMounting)
        return "the mounting " + set +
               " is nearly vertical in this walk (the frontal axis must lie near the "
               "horizontal), and the walk's frontal axis is nearest " +
               near;
    if (c.nearest == configured)
        return "the walk's frontal axis lies " + angle + " degrees from the mounting " + set +
               " (the unit is turned on the body)";
    return "the walk's frontal axis is nearest " + near + ", " + angle +
           " degrees from the mounting " + set;
}

}  // namespace pednav
