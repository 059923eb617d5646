// The whole processing pipeline over a recording (issue 6, pipeline.hpp).
#include "pednav/core/pipeline.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <sstream>
#include <stdexcept>

#include "interval_collector.hpp"
#include "pednav/core/resample.hpp"

namespace pednav {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad2Deg = 180.0 / kPi;

/// Unwraps a wrapped azimuth trace [rad] into a continuous one [°] (NaN kept).
void unwrapDeg(const std::vector<double>& wrapped_rad, std::vector<double>& out_deg) {
    out_deg.assign(wrapped_rad.size(), NAN);
    double prevRaw = NAN, acc = 0.0;
    for (std::size_t i = 0; i < wrapped_rad.size(); ++i) {
        const double a = wrapped_rad[i];
        if (!std::isfinite(a)) continue;
        if (!std::isfinite(prevRaw)) {
            acc = wrapTwoPi(a);
        } else {
            acc += wrapPi(a - prevRaw);
        }
        prevRaw = a;
        out_deg[i] = acc * kRad2Deg;
    }
}

/// Shifts `trace` by a multiple of 360° so that it is nearest `ref` at their first common sample.
void alignTurns(std::vector<double>& trace, const std::vector<double>& ref) {
    for (std::size_t i = 0; i < trace.size() && i < ref.size(); ++i) {
        if (std::isfinite(trace[i]) && std::isfinite(ref[i])) {
            const double k = std::round((ref[i] - trace[i]) / 360.0);
            if (k != 0.0)
                for (double& v : trace) v += 360.0 * k;
            return;
        }
    }
}

using detail::IntervalCollector;

struct HeadingTraces {
    std::vector<double> fused, compass, gyro;  // wrapped [rad]
    std::vector<double> norm, hnorm, normStd, hnormStd;
    std::vector<FlagInterval> flags, disturbed;
    std::vector<double> updates;
    double initialised_s = NAN;
    double refNorm = 0.0, refDip = 0.0;
};

/// Collects the per-sample plot traces from computeHeading's own pass (its
/// observer), so the heading runs once for the result and the plots.
class TraceCollector {
  public:
    TraceCollector(const Recording& rec, HeadingTraces& out) : out_(out) {
        const std::size_t N = rec.size();
        const Channel* mag = rec.find(ChannelKind::MagneticField);
        hasMag_ = mag && mag->axisCount() == 3;
        out.fused.assign(N, NAN);
        out.compass.assign(N, NAN);
        out.gyro.assign(N, NAN);
        if (hasMag_) {
            out.norm.assign(N, NAN);
            out.hnorm.assign(N, NAN);
            out.normStd.assign(N, NAN);
            out.hnormStd.assign(N, NAN);
        }
    }
    void add(std::size_t i, double t, const HeadingSample& h) {
        out_.fused[i] = h.initialised ? h.fused_rad : NAN;
        out_.compass[i] = h.compass_rad;
        out_.gyro[i] = h.initialised ? h.gyro_rad : NAN;
        if (hasMag_) {
            out_.norm[i] = h.disturbance.norm;
            out_.hnorm[i] = h.disturbance.hnorm;
            out_.normStd[i] = h.disturbance.normStd;
            out_.hnormStd[i] = h.disturbance.hnormStd;
        }
        if (h.initialised && !std::isfinite(out_.initialised_s)) out_.initialised_s = t;
        const bool f[kDisturbanceTests] = {h.flags.norm,    h.flags.normStd, h.flags.hnormStd,
                                           h.flags.azimuth, h.flags.rate,    h.flags.dip};
        for (int k = 0; k < kDisturbanceTests; ++k)
            col_[k].push(h.initialised && f[k], t, static_cast<DisturbanceTest>(k), out_.flags);
        dist_.push(h.initialised && h.disturbed, t, DisturbanceTest::Norm, out_.disturbed);
        if (h.fusion.updated) out_.updates.push_back(t);
    }
    void finish() {
        for (int k = 0; k < kDisturbanceTests; ++k)
            col_[k].finish(static_cast<DisturbanceTest>(k), out_.flags);
        dist_.finish(DisturbanceTest::Norm, out_.disturbed);
        std::stable_sort(
            out_.flags.begin(), out_.flags.end(),
            [](const FlagInterval& a, const FlagInterval& b) { return a.start_s < b.start_s; });
    }

  private:
    HeadingTraces& out_;
    bool hasMag_ = false;
    IntervalCollector col_[kDisturbanceTests], dist_;
};

}  // namespace

const char* disturbanceTestName(DisturbanceTest t) {
    switch (t) {
        case DisturbanceTest::Norm:
            return "norm";
        case DisturbanceTest::NormStd:
            return "norm_std";
        case DisturbanceTest::HnormStd:
            return "hnorm_std";
        case DisturbanceTest::Azimuth:
            return "azimuth";
        case DisturbanceTest::Rate:
            return "rate";
        case DisturbanceTest::Dip:
            return "dip";
    }
    return "?";
}

PipelineSettings effectiveSettings(const Recording& rec, const PipelineSettings& in) {
    PipelineSettings s = in;
    if (s.mountingFromRecording) s.steps.mounting = rec.meta.mounting;
    if (s.useRecordingHints) {
        if (rec.meta.subjectHeight_m && *rec.meta.subjectHeight_m > 0)
            s.steps.walkerHeight_m = *rec.meta.subjectHeight_m;
        applyRecordingHints(rec, s.heading, !s.calibrationFromProfile);
    }
    return s;
}

ProcessResult runPipeline(const Recording& recIn, const PipelineSettings& settingsIn,
                          const PipelineProgress& progress) {
    const Channel* accIn = recIn.find(ChannelKind::Acceleration);
    if (!accIn || accIn->axisCount() < 3 || recIn.size() < 2)
        throw std::invalid_argument("need a 3-axis acceleration channel and 2 samples");
    const PipelineSettings settings = effectiveSettings(recIn, settingsIn);
    auto report = [&](double f) {
        if (progress && !progress(f)) throw PipelineCancelled();
    };
    report(0.0);

    ProcessResult r;
    ResampleResult rs;
    const Recording* rec = &stepDetectionInput(recIn, settings.steps, rs, r.rate_hz);
    r.resampled = rec != &recIn;
    const std::size_t N = rec->size();
    r.samples = N;
    r.duration_s = rec->duration_s();
    r.time_s = rec->time_s;

    // Steps, with the walking-frame traces (same loop as detectSteps()).
    StepDetector det(r.rate_hz, settings.steps);
    const StepInputReader input(*rec);
    r.filterDelay_s = det.filterDelay_s();
    r.filteredTime_s.resize(N);
    r.frontal_ms2.resize(N);
    r.lateral_ms2.resize(N);
    r.vertical_ms2.resize(N);
    r.rawFrontal_ms2.resize(N);
    r.rawLateral_ms2.resize(N);
    r.rawVertical_ms2.resize(N);
    const double stepShare = settings.runHeading ? 0.3 : 1.0;
    for (std::size_t i = 0; i < N; ++i) {
        if ((i & 0x3fff) == 0) report(stepShare * static_cast<double>(i) / static_cast<double>(N));
        const Eigen::Vector3d s = input.push(det, rec->time_s[i], i);
        const StepDetectorState& st = det.state();
        r.filteredTime_s[i] = rec->time_s[i] - r.filterDelay_s;
        r.frontal_ms2[i] = st.frontal_ms2;
        r.lateral_ms2[i] = st.lateral_ms2;
        r.vertical_ms2[i] = st.vertical_ms2;
        const Eigen::Vector3d w = st.R_walk_sensor * (s - st.gravity_sensor);
        r.rawFrontal_ms2[i] = w.x();
        r.rawLateral_ms2[i] = w.y();
        r.rawVertical_ms2[i] = w.z();
    }
    det.flush();
    r.steps = det.takeSteps();
    r.frontal_sensor = det.frontal_sensor();
    r.handlingDropped = det.state().handlingDropped;
    r.handlingTiltChange_deg = settings.steps.handlingTiltChange_deg;
    r.mounting = settings.steps.mounting;
    r.mountingCheck = checkMounting(*rec, settings.steps);
    r.recordingWarnings = recordingWarnings(recIn, settings.steps);
    for (const Step& s : r.steps) {
        r.stepCounts[static_cast<std::size_t>(s.type)]++;
        r.distance_m += s.length_m;
    }
    report(stepShare);

    // Truth track relative to its first point (local east/north, or WGS84 flattened).
    {
        std::vector<TruthPosition> tp = recIn.truth.positions;
        std::stable_sort(tp.begin(), tp.end(), [](const TruthPosition& p, const TruthPosition& q) {
            return p.time_s < q.time_s;
        });
        if (!tp.empty()) {
            const TruthPosition& o = tp.front();
            constexpr double kEarth = 6371008.8;
            for (const TruthPosition& p : tp) {
                if (p.geodetic != o.geodetic) continue;
                if (p.geodetic) {
                    const double lat0 = o.latitude_deg / kRad2Deg;
                    r.truthTrack.east_m.push_back((p.longitude_deg - o.longitude_deg) / kRad2Deg *
                                                  std::cos(lat0) * kEarth);
                    r.truthTrack.north_m.push_back((p.latitude_deg - o.latitude_deg) / kRad2Deg *
                                                   kEarth);
                } else {
                    r.truthTrack.east_m.push_back(p.east_m - o.east_m);
                    r.truthTrack.north_m.push_back(p.north_m - o.north_m);
                }
            }
        }
    }

    const Channel* gyr = rec->find(ChannelKind::AngularRate);
    const Channel* mag = rec->find(ChannelKind::MagneticField);
    r.hasCompass = mag && mag->axisCount() == 3;
    r.hasGyro = gyr && gyr->axisCount() > 0;
    if (!settings.runHeading || (!r.hasCompass && !r.hasGyro)) {
        report(1.0);
        return r;
    }

    HeadingSettings hs = settings.heading;
    hs.frontal_sensor = r.frontal_sensor;
    r.hasHeading = true;
    r.fusion = hs.fusion;

    // One heading pass gives the result and, through its observer, the plot traces.
    HeadingTraces tr;
    TraceCollector collect(*rec, tr);
    const double n = static_cast<double>(std::max<std::size_t>(rec->size(), 1));
    try {
        r.heading =
            computeHeading(*rec, r.steps, hs, [&](std::size_t i, double t, const HeadingSample& h) {
                collect.add(i, t, h);
                if ((i & 0x3fff) == 0 && progress)
                    return progress(stepShare +
                                    (1.0 - stepShare) * 0.9 * (static_cast<double>(i) / n));
                return true;
            });
    } catch (const HeadingCancelled&) {
        throw PipelineCancelled();
    }
    collect.finish();
    tr.refNorm = r.heading.referenceNorm;
    tr.refDip = r.heading.referenceDip_deg;
    report(stepShare + (1.0 - stepShare) * 0.95);

    unwrapDeg(tr.fused, r.fused_deg);
    unwrapDeg(tr.compass, r.compass_deg);
    unwrapDeg(tr.gyro, r.gyro_deg);
    alignTurns(r.compass_deg, r.fused_deg);
    alignTurns(r.gyro_deg, r.fused_deg);
    if (!r.hasCompass) r.compass_deg.clear();
    if (!r.hasGyro) r.gyro_deg.clear();
    r.magNorm = std::move(tr.norm);
    r.magHnorm = std::move(tr.hnorm);
    r.magNormStd = std::move(tr.normStd);
    r.magHnormStd = std::move(tr.hnormStd);
    r.flags = std::move(tr.flags);
    r.disturbedIntervals = std::move(tr.disturbed);
    r.biasUpdates_s = std::move(tr.updates);
    r.initialised_s = std::isfinite(tr.initialised_s) ? tr.initialised_s : r.time_s.front();
    r.referenceNorm = r.heading.referenceNorm;
    r.referenceDip_deg = r.heading.referenceDip_deg;
    if (std::string w = headingReferenceWarning(r.heading, hs); !w.empty())
        r.recordingWarnings.push_back(std::move(w));
    // As the disturbance tests use them (disturbance.cpp).
    r.referenceHnorm = std::isfinite(r.referenceDip_deg)
                           ? r.referenceNorm * std::cos(r.referenceDip_deg / kRad2Deg)
                           : r.referenceNorm;
    r.normStdThreshold = hs.disturbance.normStdThreshold_pct / 100.0 * r.referenceNorm;
    r.hnormStdThreshold = hs.disturbance.hnormStdThreshold_pct / 100.0 *
                          std::max(r.referenceHnorm, 0.05 * r.referenceNorm);

    const bool avail[kAzimuthSources] = {true, r.hasCompass, r.hasGyro};
    for (int k = 0; k < kAzimuthSources; ++k) {
        if (!avail[k]) continue;
        TrackXY& t = r.trajectories[static_cast<std::size_t>(k)];
        t.east_m.reserve(r.steps.size() + 1);
        t.north_m.reserve(r.steps.size() + 1);
        t.east_m.push_back(0.0);
        t.north_m.push_back(0.0);
        for (const StepPose& p : r.heading.steps) {
            // A source that was not yet available (NaN) holds the previous point.
            const bool ok = std::isfinite(p.east_m[k]) && std::isfinite(p.north_m[k]);
            t.east_m.push_back(ok ? p.east_m[k] : t.east_m.back());
            t.north_m.push_back(ok ? p.north_m[k] : t.north_m.back());
        }
    }
    report(1.0);
    return r;
}

bool ProcessResult::positionAt(double t, AzimuthSource src, double& e, double& n) const {
    const int k = static_cast<int>(src);
    const auto& tr = heading.track;
    if (tr.empty()) return false;
    auto it = std::lower_bound(tr.begin(), tr.end(), t,
                               [](const TrackPoint& p, double v) { return p.time_s < v; });
    if (it == tr.end()) --it;
    if (it != tr.begin() && it->time_s > t) {
        const TrackPoint& b = *it;
        const TrackPoint& a = *(it - 1);
        const double f = b.time_s > a.time_s ? (t - a.time_s) / (b.time_s - a.time_s) : 1.0;
        e = a.east_m[k] + f * (b.east_m[k] - a.east_m[k]);
        n = a.north_m[k] + f * (b.north_m[k] - a.north_m[k]);
    } else {
        e = it->east_m[k];
        n = it->north_m[k];
    }
    return std::isfinite(e) && std::isfinite(n);
}

int ProcessResult::stepAt(double t, double slack_s) const {
    if (steps.empty()) return -1;
    // Steps are in start order and do not nest: the candidate is the last one starting <= t.
    auto it = std::upper_bound(steps.begin(), steps.end(), t,
                               [](double v, const Step& s) { return v < s.start_s; });
    int best = -1;
    double bestDist = slack_s;
    auto consider = [&](std::vector<Step>::const_iterator c) {
        if (c < steps.begin() || c >= steps.end()) return;
        const double d = t < c->start_s ? c->start_s - t : (t > c->end_s ? t - c->end_s : 0.0);
        if (d <= bestDist) {
            bestDist = d;
            best = static_cast<int>(c - steps.begin());
        }
    };
    consider(it - 1);
    if (best >= 0 && bestDist == 0.0) return best;
    consider(it);
    return best;
}

std::string formatStepsCsv(const std::vector<Step>& steps, const HeadingResult* heading) {
    std::ostringstream csv;
    csv << "time_s,end_s,type,length_m,direction_offset_deg,axis,area_density_ms2,area_threshold_"
           "ms2,frontal_lead_s,rise_slope_ms3,fall_slope_ms3,max_position,correction,azimuth_deg,"
           "east_m,north_m,phase_deg,bout_edge,turn_rate_dps,turning,tilt_change_deg,turn_deg,"
           "turn_length_factor,missed_crossing\n";
    char buf[512];
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const Step& st = steps[i];
        const auto& e = st.evidence;
        std::snprintf(
            buf, sizeof buf, "%.4f,%.4f,%s,%.3f,%.0f,%s,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%s,",
            st.start_s, st.end_s, stepTypeName(st.type), st.length_m, st.directionOffset_deg,
            stepAxisName(e.axis), e.areaDensity_ms2, e.areaThreshold_ms2, e.frontalLead_s,
            e.riseSlope_ms3, e.fallSlope_ms3, e.maxPosition, stepCorrectionName(e.correction));
        csv << buf;
        const StepPose* sp = heading && i < heading->steps.size() ? &heading->steps[i] : nullptr;
        if (sp && std::isfinite(sp->azimuth_deg[0])) {
            std::snprintf(buf, sizeof buf, "%.2f,%.3f,%.3f", sp->azimuth_deg[0], sp->east_m[0],
                          sp->north_m[0]);
            csv << buf;
        } else {
            csv << ",,";
        }
        auto optional1 = [&](double v) {  // one decimal, an empty cell when not measured
            if (std::isfinite(v)) {
                std::snprintf(buf, sizeof buf, ",%.1f", v);
                csv << buf;
            } else {
                csv << ',';
            }
        };
        optional1(e.phase_deg);
        csv << (e.boutEdge ? ",1" : ",0");
        optional1(e.turnRate_dps);
        csv << (e.turning ? ",1" : ",0");
        optional1(e.tiltChange_deg);
        optional1(e.turn_deg);
        std::snprintf(buf, sizeof buf, ",%.3f,%d\n", e.turnLengthFactor, e.missedCrossing ? 1 : 0);
        csv << buf;
    }
    return csv.str();
}

}  // namespace pednav
