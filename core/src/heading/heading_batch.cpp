// Batch heading over a recording, the track CSV and the summary members
// (pns-method.md §9-13, docs/heading.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <type_traits>

#include "pednav/core/heading.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// Linear interpolation of truth positions at t (sorted by time).
bool truthPositionAt(const std::vector<TruthPosition>& p, double t, double& e, double& n) {
    if (p.empty()) return false;
    auto it = std::lower_bound(p.begin(), p.end(), t,
                               [](const TruthPosition& a, double x) { return a.time_s < x; });
    if (it == p.begin()) {
        e = it->east_m;
        n = it->north_m;
        return true;
    }
    if (it == p.end()) {
        e = p.back().east_m;
        n = p.back().north_m;
        return true;
    }
    const TruthPosition& b = *it;
    const TruthPosition& a = *(it - 1);
    const double f = b.time_s > a.time_s ? (t - a.time_s) / (b.time_s - a.time_s) : 1.0;
    e = a.east_m + f * (b.east_m - a.east_m);
    n = a.north_m + f * (b.north_m - a.north_m);
    return true;
}

std::string num(double v, int prec) {
    if (!std::isfinite(v)) return {};
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", prec, v);
    return buf;
}

std::string jnum(double v, int prec) {
    const std::string s = num(v, prec);
    return s.empty() ? std::string("null") : s;
}

}  // namespace

void applyRecordingHints(const Recording& rec, HeadingSettings& s, bool magnetometer) {
    // Strict: a malformed hint is an error naming the header key, never ignored.
    auto numbers = [](const std::string& key, const std::string& text, double* v, int n) {
        std::vector<std::string_view> f;
        splitWhitespace(text, f);
        bool ok = static_cast<int>(f.size()) == n;
        for (int i = 0; ok && i < n; ++i) ok = parseDouble(f[static_cast<std::size_t>(i)], v[i]);
        if (!ok)
            throw std::invalid_argument("recording header '" + key + ": " + text + "': expected " +
                                        std::to_string(n) + " number(s)");
    };
    double hard[3], scale[3];
    bool haveHard = false, haveScale = false;
    for (const auto& kv : rec.meta.extra) {
        if (kv.first == "field_declination_deg") {
            double d;
            numbers(kv.first, kv.second, &d, 1);
            if (std::abs(d) > 180.0)
                throw std::invalid_argument("recording header 'field_declination_deg: " +
                                            kv.second + "': not a declination in degrees");
            s.declination_deg = d;
        } else if (kv.first == "hard_iron_uT") {
            numbers(kv.first, kv.second, hard, 3);
            haveHard = true;
        } else if (kv.first == "mag_scale") {
            numbers(kv.first, kv.second, scale, 3);
            for (double c : scale)
                if (!(c > 0.0))
                    throw std::invalid_argument("recording header 'mag_scale: " + kv.second +
                                                "': scale factors must be positive");
            haveScale = true;
        }
    }
    // Simulator: its power-on compass errors act as a perfect calibration walk (§14),
    // unless a calibration profile is given (magnetometer = false).
    if (magnetometer && haveHard && haveScale) {
        s.magOffset = Eigen::Vector3d(hard[0], hard[1], hard[2]);
        s.magMatrix = Eigen::Vector3d(1.0 / scale[0], 1.0 / scale[1], 1.0 / scale[2]).asDiagonal();
    }
}

HeadingResult computeHeading(const Recording& recIn, const std::vector<Step>& steps,
                             const HeadingSettings& settings, const HeadingObserver& observer) {
    HeadingResult r;
    r.fusion = settings.fusion;
    const Recording* rec = &recIn;
    ResampleResult rs;
    if (!isUniformTimeBase(recIn.time_s)) {
        ResampleSettings rss;
        rss.rate_hz = settings.processingRate_hz;
        rss.maxGap_s = settings.maxGap_s;
        rs = resample(recIn, rss);
        rec = &rs.recording;
        r.resampled = true;
    }
    {
        const Channel* acc = rec->find(ChannelKind::Acceleration);
        if (!acc || acc->axisCount() < 3)
            throw std::invalid_argument("computeHeading: need a 3-axis acceleration channel");
    }
    const std::size_t N = rec->size();
    r.rate_hz = rec->meanRate_hz();
    const Channel* acc = rec->find(ChannelKind::Acceleration);
    const Channel* mag = rec->find(ChannelKind::MagneticField);
    if (mag && mag->axisCount() != 3) mag = nullptr;
    r.hasCompass = mag != nullptr;
    const Recording::GyroLayout gyro = rec->gyroLayout();
    const Channel* gyr = gyro.channel;
    r.hasGyro = gyro.axes > 0;
    const int gyroAxes = gyro.axes;
    const std::size_t gz = gyro.zAxis;

    HeadingEstimator est(settings);
    // Each step is added as soon as the clock passes its end (the steps are all known), so
    // the azimuth history needs to span the longest step only, not stepHistory_s: a ring of
    // a few hundred entries that stays in cache instead of megabytes paged in at every call.
    double longestStep_s = 0.0;
    for (const Step& s : steps) longestStep_s = std::max(longestStep_s, s.end_s - s.start_s);
    const double history_s = std::min(settings.stepHistory_s, longestStep_s + 1.0);
    TrajectoryBuilder traj(history_s);
    // Sized once: growing a ring or a vector of this size costs page faults, not copies.
    if (N > 1) {
        const double rate =
            double(N - 1) / std::max(rec->time_s.back() - rec->time_s.front(), 1e-9);
        // The trajectory takes the heading epochs (compassRate_hz), the reference period's
        // samples all (the ring grows for those if it must).
        const double entryRate =
            settings.compassRate_hz > 0.0 ? std::min(rate, settings.compassRate_hz) : rate;
        traj.reserve(std::min<std::size_t>(N, std::size_t(history_s * entryRate * 1.05) + 8));
        r.track.reserve(std::size_t((rec->time_s.back() - rec->time_s.front()) *
                                    std::max(settings.trackRate_hz, 1e-6)) +
                        2);
    }
    std::vector<std::size_t> byEnd(steps.size());
    std::iota(byEnd.begin(), byEnd.end(), 0);
    std::stable_sort(byEnd.begin(), byEnd.end(),
                     [&](std::size_t a, std::size_t b) { return steps[a].end_s < steps[b].end_s; });
    r.steps.resize(steps.size());
    std::size_t nextStep = 0;

    // Evaluation against truth disturbances (simulator).
    std::vector<TimeInterval> dist = rec->truth.disturbances;
    std::sort(dist.begin(), dist.end(),
              [](const TimeInterval& a, const TimeInterval& b) { return a.start_s < b.start_s; });
    std::size_t di = 0;
    double nDist = 0, nDistFlag = 0, nClean = 0, nCleanFlag = 0;
    double nInit = 0, nFlag = 0;
    // Counted in locals (the estimator's calls would make the compiler reload and store
    // the result's members at every sample), copied into the result after the loop.
    constexpr std::size_t kCells = std::extent_v<decltype(HeadingResult::cellCount)>;
    std::size_t cellCount[kCells] = {};
    std::size_t updates = 0, warnings = 0;

    const double trackDt = 1.0 / std::max(settings.trackRate_hz, 1e-6);
    double nextTrack = N ? rec->time_s.front() : 0.0;
    HeadingInput in;
    in.gyroAxes = gyroAxes;
    in.hasMag = r.hasCompass;
    for (std::size_t i = 0; i < N; ++i) {
        const double t = rec->time_s[i];
        in.time_s = t;
        in.acc_sensor = {acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]};
        if (gyroAxes == 3) {
            in.gyro_sensor = {gyr->axes[0][i], gyr->axes[1][i], gyr->axes[2][i]};
        } else if (gyroAxes == 1) {
            in.gyro_sensor = {0.0, 0.0, gyr->axes[gz][i]};
        }
        if (mag) in.mag_sensor = {mag->axes[0][i], mag->axes[1][i], mag->axes[2][i]};
        // The azimuths between two epochs are extrapolated only where someone reads them:
        // an observer, a track row.
        const bool trackRow = t + 1e-9 >= nextTrack;
        const HeadingSample& h = est.advance(in);  // the estimator's sample, updated in place
        if (observer || trackRow) est.extrapolate();
        if (observer && !observer(i, t, h)) throw HeadingCancelled();
        // The step azimuths are means over the epochs (compassRate_hz) inside each step.
        if (h.epoch) traj.addAzimuths(t, h.fused_rad, h.compass_rad, h.gyro_rad);
        while (nextStep < byEnd.size() && steps[byEnd[nextStep]].end_s <= t) {
            const std::size_t k = byEnd[nextStep++];
            r.steps[k] = traj.addStep(steps[k]);
        }
        if (h.initialised) {
            ++nInit;
            if (h.disturbed) ++nFlag;
            cellCount[static_cast<int>(h.fusion.cell)]++;
            if (h.fusion.updated) ++updates;
            if (h.fusion.warning) ++warnings;
            if (!dist.empty()) {
                while (di < dist.size() && dist[di].end_s < t) ++di;
                const bool inDist =
                    di < dist.size() && dist[di].start_s <= t && t <= dist[di].end_s;
                // Truth-clean samples this close to a truth disturbance are a transition:
                // neither detections nor false alarms (docs/validation-heading.md).
                const double margin = settings.evaluationMargin_s;
                const bool nearDist =
                    !inDist && ((di > 0 && t - dist[di - 1].end_s < margin) ||
                                (di < dist.size() && dist[di].start_s - t < margin));
                if (inDist) {
                    ++nDist;
                    if (h.disturbed) ++nDistFlag;
                } else if (!nearDist) {
                    ++nClean;
                    if (h.disturbed) ++nCleanFlag;
                }
            }
        } else {
            cellCount[0]++;
        }
        if (trackRow) {
            TrackPoint p;
            p.time_s = t;
            p.azimuth_deg[0] = std::isfinite(h.fused_rad) ? azimuthDeg(h.fused_rad) : NAN;
            p.azimuth_deg[1] = std::isfinite(h.compass_rad) ? azimuthDeg(h.compass_rad) : NAN;
            p.azimuth_deg[2] = std::isfinite(h.gyro_rad) ? azimuthDeg(h.gyro_rad) : NAN;
            p.sigma_deg = r.hasGyro && h.initialised ? h.fusion.sigma_rad / kDeg : NAN;
            p.flags = h.flags;
            p.disturbed = h.disturbed;
            p.cell = h.fusion.cell;
            p.warning = h.fusion.warning;
            r.track.push_back(p);
            nextTrack += trackDt;
            if (nextTrack < t) nextTrack = t + trackDt;  // after a jump in time
        }
    }
    while (nextStep < byEnd.size()) {
        const std::size_t k = byEnd[nextStep++];
        r.steps[k] = traj.addStep(steps[k]);
    }
    std::copy(cellCount, cellCount + kCells, r.cellCount);
    r.updates = updates;
    r.warnings = warnings;
    r.referenceNorm = est.referenceNorm();
    r.referenceDip_deg = est.referenceDip_deg();
    r.reference = est.reference();
    r.disturbedFraction = nInit > 0 ? nFlag / nInit : 0.0;
    for (int k = 0; k < kAzimuthSources; ++k) {
        const AzimuthSource src = static_cast<AzimuthSource>(k);
        r.end_east_m[k] = traj.east_m(src);
        r.end_north_m[k] = traj.north_m(src);
    }
    const bool avail[kAzimuthSources] = {r.hasCompass || r.hasGyro, r.hasCompass, r.hasGyro};
    for (int k = 0; k < kAzimuthSources; ++k)
        if (!avail[k]) r.end_east_m[k] = r.end_north_m[k] = NAN;
    for (const Step& s : steps) r.distance_m += s.length_m;

    // Positions along the track: each step's displacement spread linearly over [start, end].
    {
        std::vector<std::size_t> byStart(steps.size());
        std::iota(byStart.begin(), byStart.end(), 0);
        std::stable_sort(byStart.begin(), byStart.end(), [&](std::size_t a, std::size_t b) {
            return steps[a].start_s < steps[b].start_s;
        });
        std::vector<double> de(steps.size() * kAzimuthSources, 0.0), dn(de.size(), 0.0);
        for (std::size_t k = 0; k < steps.size(); ++k) {
            const StepPose& p = r.steps[k];
            for (int s = 0; s < kAzimuthSources; ++s) {
                if (!std::isfinite(p.azimuth_deg[s])) continue;
                const double dir = (p.azimuth_deg[s] + p.offset_deg) * kDeg;
                de[k * kAzimuthSources + s] = p.length_m * std::sin(dir);
                dn[k * kAzimuthSources + s] = p.length_m * std::cos(dir);
            }
        }
        double base_e[kAzimuthSources] = {0, 0, 0}, base_n[kAzimuthSources] = {0, 0, 0};
        std::size_t endPtr = 0, startPtr = 0;
        for (TrackPoint& tp : r.track) {
            const double t = tp.time_s;
            while (endPtr < byEnd.size() && steps[byEnd[endPtr]].end_s <= t) {
                const std::size_t k = byEnd[endPtr++];
                for (int s = 0; s < kAzimuthSources; ++s) {
                    base_e[s] += de[k * kAzimuthSources + s];
                    base_n[s] += dn[k * kAzimuthSources + s];
                }
            }
            while (startPtr < byStart.size() && steps[byStart[startPtr]].end_s <= t) ++startPtr;
            double e[kAzimuthSources], nn[kAzimuthSources];
            for (int s = 0; s < kAzimuthSources; ++s) {
                e[s] = base_e[s];
                nn[s] = base_n[s];
            }
            for (std::size_t j = startPtr; j < byStart.size() && steps[byStart[j]].start_s < t;
                 ++j) {
                const std::size_t k = byStart[j];
                const Step& st = steps[k];
                if (st.end_s <= t) continue;  // already in the base
                const double f = (t - st.start_s) / (st.end_s - st.start_s);
                for (int s = 0; s < kAzimuthSources; ++s) {
                    e[s] += f * de[k * kAzimuthSources + s];
                    nn[s] += f * dn[k * kAzimuthSources + s];
                }
            }
            for (int s = 0; s < kAzimuthSources; ++s) {
                tp.east_m[s] = avail[s] ? e[s] : NAN;
                tp.north_m[s] = avail[s] ? nn[s] : NAN;
            }
        }
    }

    // Evaluation with ground truth.
    HeadingEvaluation& ev = r.evaluation;
    if (!dist.empty() && nInit > 0) {
        ev.hasDisturbances = true;
        ev.detected_pct = nDist > 0 ? 100.0 * nDistFlag / nDist : NAN;
        ev.falseAlarm_pct = nClean > 0 ? 100.0 * nCleanFlag / nClean : NAN;
    }
    std::vector<TruthPosition> tpos;
    for (const TruthPosition& p : rec->truth.positions)
        if (!p.geodetic) tpos.push_back(p);
    auto byTime = [](const TruthPosition& a, const TruthPosition& b) {
        return a.time_s < b.time_s;
    };
    if (!std::is_sorted(tpos.begin(), tpos.end(), byTime))
        std::stable_sort(tpos.begin(), tpos.end(), byTime);
    if (tpos.size() >= 2 && !steps.empty()) {
        ev.hasPositions = true;
        // Metres: no overflow for std::hypot to guard against, and a sample's worth of
        // truth positions makes its cost show.
        for (std::size_t i = 1; i < tpos.size(); ++i) {
            const double de = tpos[i].east_m - tpos[i - 1].east_m;
            const double dn = tpos[i].north_m - tpos[i - 1].north_m;
            ev.distance_m += std::sqrt(de * de + dn * dn);
        }
        const double e0 = tpos.front().east_m, n0 = tpos.front().north_m;
        for (int s = 0; s < kAzimuthSources; ++s) {
            if (!avail[s]) continue;
            ev.endError_m[s] = std::hypot(r.end_east_m[s] - (tpos.back().east_m - e0),
                                          r.end_north_m[s] - (tpos.back().north_m - n0));
            double sum = 0.0;
            for (const StepPose& p : r.steps) {
                double te, tn;
                truthPositionAt(tpos, p.end_s, te, tn);
                sum += std::hypot(p.east_m[s] - (te - e0), p.north_m[s] - (tn - n0));
            }
            ev.meanError_m[s] = sum / static_cast<double>(r.steps.size());
        }
    }
    if (!rec->truth.azimuths.empty()) {
        const auto& ta = rec->truth.azimuths;
        double sum[kAzimuthSources] = {0, 0, 0};
        double cnt[kAzimuthSources] = {0, 0, 0};
        // The track's times increase: one pass over the truth, not a search per row.
        std::size_t ti = 0;
        for (const TrackPoint& p : r.track) {
            if (p.cell == FusionCell::Initialising) continue;
            while (ti < ta.size() && ta[ti].time_s < p.time_s) ++ti;
            const TruthAzimuth* it = ti < ta.size() ? &ta[ti] : &ta.back();
            for (int s = 0; s < kAzimuthSources; ++s) {
                if (!std::isfinite(p.azimuth_deg[s])) continue;
                const double d = wrapPi((p.azimuth_deg[s] - it->azimuth_deg) * kDeg) / kDeg;
                sum[s] += d * d;
                cnt[s] += 1;
            }
        }
        for (int s = 0; s < kAzimuthSources; ++s)
            if (cnt[s] > 0) ev.azimuthRms_deg[s] = std::sqrt(sum[s] / cnt[s]);
    }
    return r;
}

std::string formatTrackCsv(const HeadingResult& r) {
    std::ostringstream o;
    o << "time_s,azimuth_compass_deg,azimuth_gyro_deg,azimuth_fused_deg,east_fused_m,north_fused_m,"
         "east_compass_m,north_compass_m,east_gyro_m,north_gyro_m,disturbed,flag_norm,flag_norm_"
         "std,"
         "flag_hnorm_std,flag_azimuth,flag_rate,flag_dip,sigma_gyro_deg,fusion_cell,warning\n";
    const bool field = r.hasCompass;
    const bool both = r.hasCompass && r.hasGyro;
    auto flag = [](bool avail, bool v) {
        return avail ? std::string(v ? "1" : "0") : std::string();
    };
    for (const TrackPoint& p : r.track) {
        o << num(p.time_s, 3) << ',' << num(p.azimuth_deg[1], 2) << ',' << num(p.azimuth_deg[2], 2)
          << ',' << num(p.azimuth_deg[0], 2) << ',' << num(p.east_m[0], 3) << ','
          << num(p.north_m[0], 3) << ',' << num(p.east_m[1], 3) << ',' << num(p.north_m[1], 3)
          << ',' << num(p.east_m[2], 3) << ',' << num(p.north_m[2], 3) << ','
          << flag(field, p.disturbed) << ',' << flag(field, p.flags.norm) << ','
          << flag(field, p.flags.normStd) << ',' << flag(field, p.flags.hnormStd) << ','
          << flag(both, p.flags.azimuth) << ',' << flag(both, p.flags.rate) << ','
          << flag(field, p.flags.dip) << ',' << num(p.sigma_deg, 3) << ',' << fusionCellName(p.cell)
          << ',' << (p.warning ? 1 : 0) << '\n';
    }
    return o.str();
}

std::string headingSummaryJsonMembers(const HeadingResult& r, const std::string& ind) {
    std::ostringstream o;
    auto pos = [&](const char* name, int k) {
        o << ind << '"' << name << "\": ";
        if (!std::isfinite(r.end_east_m[k]))
            o << "null";
        else
            o << "{\"east_m\": " << jnum(r.end_east_m[k], 3)
              << ", \"north_m\": " << jnum(r.end_north_m[k], 3) << "}";
        o << ",\n";
    };
    o << ind << "\"fusion\": \"" << fusionMethodName(r.fusion) << "\",\n";
    pos("end_fused", 0);
    pos("end_compass", 1);
    pos("end_gyro", 2);
    o << ind << "\"disturbed_fraction\": " << jnum(r.hasCompass ? r.disturbedFraction : NAN, 4)
      << ",\n";
    o << ind << "\"heading\": {\"has_compass\": " << (r.hasCompass ? "true" : "false")
      << ", \"has_gyro\": " << (r.hasGyro ? "true" : "false") << ", \"updates\": " << r.updates
      << ", \"warnings\": " << r.warnings << ", \"reference_norm\": " << jnum(r.referenceNorm, 4)
      << ", \"reference_dip_deg\": " << jnum(r.referenceDip_deg, 2)
      << ", \"distance_m\": " << jnum(r.distance_m, 2)
      << ", \"reference\": {\"ended\": " << (r.reference.ended ? "true" : "false")
      << ", \"still\": " << (r.reference.still ? "true" : "false")
      << ", \"start_s\": " << jnum(r.reference.start_s, 3)
      << ", \"end_s\": " << jnum(r.reference.end_s, 3)
      << ", \"gyro_bias_dps\": " << jnum(r.reference.gyroBias_dps, 4) << "}}";
    const HeadingEvaluation& e = r.evaluation;
    if (e.hasPositions || e.hasDisturbances) {
        o << ",\n" << ind << "\"heading_errors\": {";
        bool first = true;
        auto kv = [&](const char* k, double v, int prec) {
            o << (first ? "" : ", ") << '"' << k << "\": " << jnum(v, prec);
            first = false;
        };
        if (e.hasPositions) {
            kv("truth_distance_m", e.distance_m, 2);
            kv("end_error_fused_m", e.endError_m[0], 3);
            kv("end_error_compass_m", e.endError_m[1], 3);
            kv("end_error_gyro_m", e.endError_m[2], 3);
            kv("mean_error_fused_m", e.meanError_m[0], 3);
            kv("mean_error_compass_m", e.meanError_m[1], 3);
            kv("mean_error_gyro_m", e.meanError_m[2], 3);
            kv("end_error_fused_pct",
               e.distance_m > 0 ? 100.0 * e.endError_m[0] / e.distance_m : NAN, 2);
        }
        if (e.hasDisturbances) {
            kv("disturbance_detected_pct", e.detected_pct, 2);
            kv("disturbance_false_alarm_pct", e.falseAlarm_pct, 2);
        }
        kv("azimuth_rms_fused_deg", e.azimuthRms_deg[0], 3);
        kv("azimuth_rms_compass_deg", e.azimuthRms_deg[1], 3);
        kv("azimuth_rms_gyro_deg", e.azimuthRms_deg[2], 3);
        o << "}";
    }
    o << "\n";
    return o.str();
}

std::string headingReferenceWarning(const HeadingResult& r, const HeadingSettings& s) {
    if (!r.hasGyro && !r.hasCompass) return {};
    char buf[96];
    if (!r.reference.ended) {
        if (r.reference.motionSeen)
            return "the recording ended before the heading's reference period did (it found no "
                   "still stretch to end it on): the gyro and the fusion never started";
        std::snprintf(buf, sizeof buf, "%.0f s", s.referenceWindow_s);
        return std::string(
                   "the unit kept still until the recording ended, within the "
                   "heading's reference period (") +
               buf + "): the gyro and the fusion never started";
    }
    if (r.reference.still) return {};
    std::snprintf(buf, sizeof buf, "%.1f-%.1f s", r.reference.start_s, r.reference.end_s);
    std::string w = std::string(
                        "no still second before the walk: the heading's references "
                        "(vertical, compass start, field) come from motion at ") +
                    buf;
    if (r.hasGyro && !s.gyroBias_dps) w += " and the gyro starts without a bias estimate";
    return w +
           ", so the heading is rough until the compass corrects it; stand still for 2-3 s "
           "before walking";
}

}  // namespace pednav
