// Live processing of a link's samples (issue 7, live.hpp).
#include "pednav/core/live.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "interval_collector.hpp"
#include "pednav/core/fusion.hpp"
#include "pednav/core/walking_frame.hpp"

namespace pednav {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad2Deg = 180.0 / kPi;
constexpr double kMinDetectorRate_hz = 25.0, kMaxDetectorRate_hz = 400.0;  // StepDetector range
constexpr std::size_t kMinRateSamples = 8;

/// Streaming version of the pipeline's unwrapping: continuous degrees from wrapped radians.
struct Unwrapper {
    double prevRaw = NAN, acc = 0.0;
    double operator()(double a) {
        if (!std::isfinite(a)) return NAN;
        acc = std::isfinite(prevRaw) ? acc + wrapPi(a - prevRaw) : wrapTwoPi(a);
        prevRaw = a;
        return acc * kRad2Deg;
    }
};

/// A raised flag as intervals (closed ones kept while they overlap the window).
using FlagTrack = detail::IntervalCollector;

struct Input {
    double t = 0.0;
    Eigen::Vector3d acc, gyro, mag;
    int gyroAxes = 0;
    bool hasMag = false;
};

Input inputFrom(const LinkSample& s) {
    Input in;
    in.t = s.deviceTime_s;
    in.acc = {s.values[kAccX], s.values[kAccY], s.values[kAccZ]};
    in.gyro = {s.values[kGyroX], s.values[kGyroY], s.values[kGyroZ]};
    if (in.gyro.allFinite()) {
        in.gyroAxes = 3;
    } else if (std::isfinite(in.gyro.z())) {
        in.gyroAxes = 1;
        in.gyro = {0.0, 0.0, in.gyro.z()};
    } else {
        in.gyro.setZero();
    }
    in.mag = {s.values[kMagX], s.values[kMagY], s.values[kMagZ]};
    in.hasMag = in.mag.allFinite();
    if (!in.hasMag) in.mag.setZero();
    return in;
}

}  // namespace

struct LiveProcessor::Impl {
    LiveSettings cfg;
    LiveStats stats;

    double clockOffset = 0.0;  ///< session clock − device clock (device restarts) [s]
    ChannelHold magHold;       ///< the field of a slower magnetometer (magHold_s)

    // rate estimation
    std::vector<Input> pending;
    double rate_hz = 0.0;

    // segment state
    bool inSegment = false;
    Input prev;
    double t0 = 0.0;
    std::uint64_t k = 0;  // next grid index
    std::optional<StepDetector> det;
    std::optional<HeadingEstimator> est;
    TrajectoryBuilder traj;
    Unwrapper unwrap[kAzimuthSources];
    double turnShift[kAzimuthSources] = {0.0, NAN, NAN};  // compass, gyro on the fused turn
    double origin_east[kAzimuthSources] = {0, 0, 0}, origin_north[kAzimuthSources] = {0, 0, 0};
    // Auto mounting: the heading projects the hint axis until the detector has learnt its
    // own; from then on the azimuths carry the angle between the two (§2).
    bool autoMounting = false, mountingOffsetKnown = false;
    double mountingOffset_rad = 0.0;
    Eigen::Vector3d headingFrontal_sensor = Eigen::Vector3d::UnitX();

    // outputs
    LiveTraces tr;
    std::vector<Step> steps;
    std::vector<StepPose> poses;
    std::array<std::size_t, 5> counts{};
    double distance = 0.0;
    std::array<TrackXY, kAzimuthSources> tracks;
    std::vector<FlagInterval> closedFlags, closedDisturbed;
    std::vector<TimeInterval> gapIntervals;  ///< bridged gaps and restarts in the window
    FlagTrack flagTrack[kDisturbanceTests], disturbedTrack;
    bool sawCompass = false, sawGyro = false;

    explicit Impl(const LiveSettings& s) : cfg(s), traj(s.pipeline.heading.stepHistory_s) {
        validate();
        clear();
    }

    void validate() const {
        if (!(cfg.window_s > 0.0)) throw std::invalid_argument("live window_s must be > 0");
        if (!(cfg.rateEstimation_s > 0.0))
            throw std::invalid_argument("live rateEstimation_s must be > 0");
        if (!(cfg.gapThreshold_s > 0.0) || !(cfg.restartGap_s >= cfg.gapThreshold_s))
            throw std::invalid_argument("live gaps: need 0 < gapThreshold_s <= restartGap_s");
        if (!(cfg.magHold_s >= 0.0)) throw std::invalid_argument("live magHold_s must be >= 0");
        validateStepSettings(cfg.pipeline.steps);
    }

    void clear() {
        stats = LiveStats{};
        clockOffset = 0.0;
        magHold = ChannelHold(cfg.magHold_s);
        pending.clear();
        rate_hz = 0.0;
        inSegment = false;
        det.reset();
        est.reset();
        traj = TrajectoryBuilder(cfg.pipeline.heading.stepHistory_s);
        tr = LiveTraces{};
        steps.clear();
        poses.clear();
        counts.fill(0);
        distance = 0.0;
        for (auto& t : tracks) t = TrackXY{};
        for (int s = 0; s < kAzimuthSources; ++s) {
            tracks[s].east_m.push_back(0.0);
            tracks[s].north_m.push_back(0.0);
            origin_east[s] = origin_north[s] = 0.0;
        }
        closedFlags.clear();
        closedDisturbed.clear();
        gapIntervals.clear();
        for (auto& f : flagTrack) f = FlagTrack{};
        disturbedTrack = FlagTrack{};
        sawCompass = sawGyro = false;
        autoMounting = cfg.pipeline.steps.mounting == Mounting::Auto;
        headingFrontal_sensor = mountingAxis_sensor(cfg.pipeline.steps.mounting);
        mountingOffsetKnown = !autoMounting;
        mountingOffset_rad = 0.0;
    }

    void push(const LinkSample& s) {
        ++stats.samplesIn;
        Input in = inputFrom(s);
        if (!std::isfinite(in.t) || !in.acc.allFinite()) {
            ++stats.rejected;
            return;
        }
        in.t += clockOffset;
        // A magnetometer slower than the accelerometer leaves frames without a field:
        // they take the last one while it is recent (magHold_s).
        LinkSample held = s;
        magHold.apply(held, in.t, kMagX, kMagZ + 1);
        in.mag = {held.values[kMagX], held.values[kMagY], held.values[kMagZ]};
        in.hasMag = in.mag.allFinite();
        if (!in.hasMag) in.mag.setZero();
        stats.lastDeviceTime_s = in.t;
        if (rate_hz <= 0.0) {
            collectForRate(in);
            return;
        }
        feed(in);
    }

    void collectForRate(const Input& in) {
        if (!pending.empty()) {
            const double dt = in.t - pending.back().t;
            if (dt <= 0.0 || dt > cfg.restartGap_s) {
                // Out of order or a silence before the rate is known: start collecting again.
                if (dt <= 0.0) ++stats.outOfOrder;
                if (dt <= 0.0 && dt > -cfg.restartGap_s) return;
                pending.clear();
            }
        }
        pending.push_back(in);
        if (pending.size() < kMinRateSamples ||
            pending.back().t - pending.front().t < cfg.rateEstimation_s)
            return;
        std::vector<double> dts;
        dts.reserve(pending.size() - 1);
        for (std::size_t i = 1; i < pending.size(); ++i)
            dts.push_back(pending[i].t - pending[i - 1].t);
        std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
        const double median = dts[dts.size() / 2];
        stats.deviceRate_hz = median > 0.0 ? 1.0 / median : 0.0;
        rate_hz = (stats.deviceRate_hz >= kMinDetectorRate_hz &&
                   stats.deviceRate_hz <= kMaxDetectorRate_hz)
                      ? stats.deviceRate_hz
                      : cfg.pipeline.steps.processingRate_hz;
        stats.processingRate_hz = rate_hz;
        std::vector<Input> buffered;
        buffered.swap(pending);
        for (const Input& b : buffered) feed(b);
    }

    /// keepHeading: the heading goes on across the silence (LiveSettings::headingBridge_s; its
    /// reference period had ended), its traces continuous.
    void startSegment(const Input& in, bool keepHeading = false) {
        inSegment = true;
        t0 = in.t;
        k = 0;
        if (!det) {
            det.emplace(rate_hz, cfg.pipeline.steps);
        } else {
            det->reset();
        }
        if (cfg.pipeline.runHeading) {
            HeadingSettings hs = cfg.pipeline.heading;
            hs.frontal_sensor = headingFrontal_sensor;
            if (!est) {
                est.emplace(hs);
            } else if (keepHeading) {
                est->bridgeGap();
            } else {
                est->reset();
            }
        }
        if (!keepHeading) {  // a kept heading's traces go on (no 360° steps at the silence)
            for (auto& u : unwrap) u = Unwrapper{};
            turnShift[1] = turnShift[2] = NAN;  // set at their first sample
            turnShift[0] = 0.0;
        }
        // The trajectory continues where the previous segment left it.
        for (int s = 0; s < kAzimuthSources; ++s) {
            origin_east[s] = tracks[s].east_m.back();
            origin_north[s] = tracks[s].north_m.back();
        }
        traj = TrajectoryBuilder(cfg.pipeline.heading.stepHistory_s);
        prev = in;
        processGrid(in);  // grid index 0 is the segment's first sample
        k = 1;
    }

    void endSegment() {
        if (!inSegment) return;
        det->flush();
        takeSteps();
        for (int i = 0; i < kDisturbanceTests; ++i)
            flagTrack[i].finish(static_cast<DisturbanceTest>(i), closedFlags);
        disturbedTrack.finish(DisturbanceTest::Norm, closedDisturbed);
        inSegment = false;
    }

    void feed(Input in) {
        if (!inSegment) {
            startSegment(in);
            return;
        }
        const double dt = in.t - prev.t;
        if (dt <= 0.0) {
            if (dt < -cfg.restartGap_s) {
                // The unit restarted its clock: continue the session clock from where it
                // was, so that the traces, steps and flags stay in time order.
                const double delta = prev.t + 1.0 / rate_hz - in.t;
                clockOffset += delta;
                in.t += delta;
                magHold.reset();  // this frame's field holds on the new clock
                if (in.hasMag)
                    for (int k = 0; k < 3; ++k) magHold.remember(kMagX + k, in.mag[k], in.t);
                stats.lastDeviceTime_s = in.t;
                ++stats.restarts;
                endSegment();
                startSegment(in);
            } else {
                ++stats.outOfOrder;
            }
            return;
        }
        const bool restart = dt > cfg.restartGap_s;
        const bool keepHeading =
            restart && dt <= cfg.headingBridge_s && est && est->sample().initialised;
        if (dt > cfg.gapThreshold_s) {
            ++stats.gaps;
            gapIntervals.push_back({prev.t, in.t,
                                    !restart      ? "gap"
                                    : keepHeading ? "restart_heading_kept"
                                                  : "restart"});
        }
        if (restart) {
            ++stats.restarts;
            endSegment();
            startSegment(in, keepHeading);
            return;
        }
        const double step = 1.0 / rate_hz;
        for (double tg = t0 + double(k) * step; tg <= in.t + 1e-9 * step;
             tg = t0 + double(++k) * step) {
            const double a = std::clamp((tg - prev.t) / dt, 0.0, 1.0);
            Input g;
            g.t = tg;
            g.acc = prev.acc + a * (in.acc - prev.acc);
            g.gyroAxes = std::min(prev.gyroAxes, in.gyroAxes);
            g.gyro = g.gyroAxes ? Eigen::Vector3d(prev.gyro + a * (in.gyro - prev.gyro))
                                : Eigen::Vector3d::Zero();
            g.hasMag = prev.hasMag && in.hasMag;
            g.mag = g.hasMag ? Eigen::Vector3d(prev.mag + a * (in.mag - prev.mag))
                             : Eigen::Vector3d::Zero();
            processGrid(g);
        }
        prev = in;
    }

    void processGrid(const Input& g) {
        ++stats.processed;
        det->update(g.t, g.acc, g.gyro, g.gyroAxes);
        const StepDetectorState& st = det->state();
        double az[kAzimuthSources] = {NAN, NAN, NAN};
        double norm = NAN;
        if (est) {
            HeadingInput hi;
            hi.time_s = g.t;
            hi.acc_sensor = g.acc;
            hi.gyroAxes = g.gyroAxes;
            hi.gyro_sensor = g.gyro;
            hi.hasMag = g.hasMag;
            hi.mag_sensor = g.mag;
            const HeadingSample& h = est->update(hi);
            sawCompass = sawCompass || g.hasMag;
            sawGyro = sawGyro || g.gyroAxes > 0;
            if (autoMounting && !mountingOffsetKnown && !st.mountingLearning) {
                mountingOffset_rad =
                    azimuthBetween(h.up_sensor, headingFrontal_sensor, det->frontal_sensor());
                mountingOffsetKnown = true;
            }
            const double off = mountingOffset_rad;
            az[0] = h.initialised ? h.fused_rad + off : NAN;
            az[1] = std::isfinite(h.compass_rad) ? h.compass_rad + off : NAN;
            az[2] = h.initialised && std::isfinite(h.gyro_rad) ? h.gyro_rad + off : NAN;
            if (h.epoch) traj.addAzimuths(g.t, az[0], az[1], az[2]);  // as computeHeading
            if (g.hasMag) norm = h.disturbance.norm;
            const bool f[kDisturbanceTests] = {h.flags.norm,    h.flags.normStd, h.flags.hnormStd,
                                               h.flags.azimuth, h.flags.rate,    h.flags.dip};
            for (int i = 0; i < kDisturbanceTests; ++i)
                flagTrack[i].push(h.initialised && f[i], g.t, static_cast<DisturbanceTest>(i),
                                  closedFlags);
            disturbedTrack.push(h.initialised && h.disturbed, g.t, DisturbanceTest::Norm,
                                closedDisturbed);
        }
        tr.time_s.push_back(g.t);
        tr.filteredTime_s.push_back(g.t - det->filterDelay_s());
        tr.frontal_ms2.push_back(st.frontal_ms2);
        tr.lateral_ms2.push_back(st.lateral_ms2);
        tr.vertical_ms2.push_back(st.vertical_ms2);
        tr.magNorm.push_back(norm);
        double deg[kAzimuthSources];
        for (int s = 0; s < kAzimuthSources; ++s) deg[s] = unwrap[s](az[s]);
        // Compass and gyro kept within half a turn of the fused trace (they step by 360°
        // when they drift further, e.g. a disturbed compass): a live plot shows a minute,
        // where turns of difference accumulated since the start would only waste the axis.
        for (int s = 1; s < kAzimuthSources; ++s) {
            if (!std::isfinite(deg[s])) continue;
            if (!std::isfinite(turnShift[s])) turnShift[s] = 0.0;
            if (std::isfinite(deg[0]))
                turnShift[s] += 360.0 * std::round((deg[0] - (deg[s] + turnShift[s])) / 360.0);
            deg[s] += turnShift[s];
        }
        tr.fused_deg.push_back(deg[0]);
        tr.compass_deg.push_back(deg[1]);
        tr.gyro_deg.push_back(deg[2]);
        takeSteps();
        trim();
    }

    /// Clockwise (azimuth) angle from the horizontal projection of `from` to that of `to`.
    static double azimuthBetween(const Eigen::Vector3d& up, const Eigen::Vector3d& from,
                                 const Eigen::Vector3d& to) {
        const Eigen::Vector3d a = from - from.dot(up) * up, b = to - to.dot(up) * up;
        if (a.norm() < 1e-6 || b.norm() < 1e-6) return 0.0;
        // Counter-clockwise seen from above is positive about `up`; azimuths turn clockwise.
        return -std::atan2(up.dot(a.cross(b)), a.dot(b));
    }

    void takeSteps() {
        for (const Step& s : det->takeSteps()) {
            StepPose p = traj.addStep(s);
            for (int k2 = 0; k2 < kAzimuthSources; ++k2) {
                p.east_m[k2] += origin_east[k2];
                p.north_m[k2] += origin_north[k2];
                // A source not yet available (NaN) holds the previous point, as in
                // ProcessResult::trajectories.
                const bool ok = std::isfinite(p.east_m[k2]) && std::isfinite(p.north_m[k2]);
                TrackXY& t = tracks[k2];
                t.east_m.push_back(ok ? p.east_m[k2] : t.east_m.back());
                t.north_m.push_back(ok ? p.north_m[k2] : t.north_m.back());
            }
            poses.push_back(p);
            steps.push_back(s);
            counts[static_cast<std::size_t>(s.type)]++;
            distance += s.length_m;
        }
    }

    /// Drops what left the window, in amortised O(1): only once the stale rows are
    /// at least a quarter of the buffer (so memory stays within 4/3 of the window).
    void trim() {
        if (tr.time_s.empty()) return;
        const double cut = tr.time_s.back() - cfg.window_s;
        if (tr.time_s.front() >= cut) return;
        const std::size_t stale = static_cast<std::size_t>(
            std::lower_bound(tr.time_s.begin(), tr.time_s.end(), cut) - tr.time_s.begin());
        if (stale < 64 || stale * 4 < tr.time_s.size()) return;
        auto drop = [stale](std::vector<double>& v) {
            v.erase(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(stale));
        };
        drop(tr.time_s);
        drop(tr.filteredTime_s);
        drop(tr.frontal_ms2);
        drop(tr.lateral_ms2);
        drop(tr.vertical_ms2);
        drop(tr.magNorm);
        drop(tr.fused_deg);
        drop(tr.compass_deg);
        drop(tr.gyro_deg);
        const double first = tr.time_s.front();
        steps.erase(std::remove_if(steps.begin(), steps.end(),
                                   [first](const Step& s) { return s.end_s < first; }),
                    steps.end());
        auto dropIntervals = [first](std::vector<FlagInterval>& v) {
            v.erase(std::remove_if(v.begin(), v.end(),
                                   [first](const FlagInterval& f) { return f.end_s < first; }),
                    v.end());
        };
        dropIntervals(closedFlags);
        dropIntervals(closedDisturbed);
        gapIntervals.erase(
            std::remove_if(gapIntervals.begin(), gapIntervals.end(),
                           [first](const TimeInterval& g) { return g.end_s < first; }),
            gapIntervals.end());
    }

    std::vector<FlagInterval> withOpen(const std::vector<FlagInterval>& closed,
                                       const FlagTrack* tracksOpen, int n, bool overall) const {
        std::vector<FlagInterval> out = closed;
        for (int i = 0; i < n; ++i)
            if (tracksOpen[i].on)
                out.push_back({overall ? DisturbanceTest::Norm : static_cast<DisturbanceTest>(i),
                               tracksOpen[i].start, tracksOpen[i].last});
        std::stable_sort(out.begin(), out.end(), [](const FlagInterval& a, const FlagInterval& b) {
            return a.start_s < b.start_s;
        });
        return out;
    }
};

LiveProcessor::LiveProcessor(const LiveSettings& settings) : d_(std::make_unique<Impl>(settings)) {}
LiveProcessor::~LiveProcessor() = default;
LiveProcessor::LiveProcessor(LiveProcessor&&) noexcept = default;
LiveProcessor& LiveProcessor::operator=(LiveProcessor&&) noexcept = default;

void LiveProcessor::reset() {
    d_->clear();
}

void LiveProcessor::setSettings(const LiveSettings& settings) {
    LiveSettings old = d_->cfg;
    d_->cfg = settings;
    try {
        d_->validate();
    } catch (...) {
        d_->cfg = old;
        throw;
    }
    d_->clear();
}

const LiveSettings& LiveProcessor::settings() const {
    return d_->cfg;
}

void LiveProcessor::push(const LinkSample& s) {
    d_->push(s);
}

void LiveProcessor::push(const std::vector<LinkSample>& batch) {
    for (const LinkSample& s : batch) d_->push(s);
}

void LiveProcessor::flush() {
    if (d_->inSegment) d_->endSegment();
}

const LiveTraces& LiveProcessor::traces() const {
    return d_->tr;
}
const std::vector<Step>& LiveProcessor::steps() const {
    return d_->steps;
}
const std::vector<StepPose>& LiveProcessor::poses() const {
    return d_->poses;
}
const std::array<std::size_t, 5>& LiveProcessor::stepCounts() const {
    return d_->counts;
}
double LiveProcessor::distance_m() const {
    return d_->distance;
}
const std::array<TrackXY, kAzimuthSources>& LiveProcessor::trajectories() const {
    return d_->tracks;
}
std::vector<FlagInterval> LiveProcessor::flagIntervals() const {
    return d_->withOpen(d_->closedFlags, d_->flagTrack, kDisturbanceTests, false);
}
std::vector<FlagInterval> LiveProcessor::disturbedIntervals() const {
    return d_->withOpen(d_->closedDisturbed, &d_->disturbedTrack, 1, true);
}
const std::vector<TimeInterval>& LiveProcessor::gaps() const {
    return d_->gapIntervals;
}
bool LiveProcessor::hasCompass() const {
    return d_->sawCompass;
}
bool LiveProcessor::hasGyro() const {
    return d_->sawGyro;
}
double LiveProcessor::referenceNorm() const {
    return d_->est ? d_->est->referenceNorm() : 0.0;
}
double LiveProcessor::filterDelay_s() const {
    return d_->det ? d_->det->filterDelay_s() : 0.0;
}
const StepDetectorState* LiveProcessor::stepState() const {
    return d_->det ? &d_->det->state() : nullptr;
}
const HeadingSample* LiveProcessor::headingSample() const {
    return d_->est ? &d_->est->sample() : nullptr;
}
const HeadingReference* LiveProcessor::headingReference() const {
    return d_->est ? &d_->est->reference() : nullptr;
}
const LiveStats& LiveProcessor::stats() const {
    return d_->stats;
}

}  // namespace pednav
