// Heading on real recordings (pns-method.md §10-13): the IPOL lower-back
// trials (Voisard et al., IPOL 2023, github.com/CyrilVoisard/ipol_dataset_1,
// AGPL-3.0): stand, walk 10 m, U-turn, walk 10 m back. The fused azimuth must
// turn by 180 ± 5° across the U-turn on the median trial and the out-and-back
// trajectory must close within 5 % of the 20 m walked (median). Both filters
// are run side by side (docs/validation-heading.md).
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <Eigen/Geometry>

#include "pednav/core/heading.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/steps.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {
using test::kDeg;
/// The trial ends at the last heel strike; a detected step may end up to this later [s]
/// (the ±0.2 s step matching tolerance plus the median offset of the detections).
constexpr double kClosureMargin_s = 0.3;

using test::median;

/// Circular mean of a track azimuth column over [a, b].
double meanAz(const HeadingResult& r, int src, double a, double b) {
    double c = 0, s = 0;
    for (const TrackPoint& p : r.track) {
        if (p.time_s < a || p.time_s > b || !std::isfinite(p.azimuth_deg[src])) continue;
        c += std::cos(p.azimuth_deg[src] * kDeg);
        s += std::sin(p.azimuth_deg[src] * kDeg);
    }
    return std::atan2(s, c) / kDeg;
}

/// Position (source src) on the track at the last row at or before t; 0 before the first.
void positionAt(const HeadingResult& r, int src, double t, double& e, double& n) {
    e = n = 0.0;
    for (const TrackPoint& p : r.track) {
        if (p.time_s > t) break;
        e = p.east_m[src];
        n = p.north_m[src];
    }
}

/// A foot-mounted strapdown track with zero-velocity updates (validation reference only:
/// not the PNS method). The foot is still when, over ±halfWindow_s, its rate stays within
/// rate_rps of the rest bias and its specific force within acc_ms2 of gravity; each swing's
/// velocity is integrated from zero and its end error removed linearly; on stance the
/// attitude is pulled towards the measured vertical.
struct StillSettings {
    double rate_rps = 0.6;
    double acc_ms2 = 0.8;
    double halfWindow_s = 0.03;
};
constexpr double kRestMargin_s = 0.5;
constexpr double kMinStride_m = 0.2;
constexpr double kRelevelGain = 0.05;  ///< per still sample, fraction of the tilt error removed

struct FootSwing {
    double start_s = 0.0, end_s = 0.0;
    Eigen::Vector2d position = Eigen::Vector2d::Zero();  ///< after it [m], start 0
};
struct FootTrack {
    std::vector<FootSwing> swings;
    double path_m = 0.0;
    int strides = 0;  ///< swings that moved the foot by at least kMinStride_m

    Eigen::Vector2d end() const {
        return swings.empty() ? Eigen::Vector2d::Zero() : swings.back().position;
    }
    /// Where the foot is at t: planted between swings, linear within one.
    Eigen::Vector2d at(double t) const {
        Eigen::Vector2d p = Eigen::Vector2d::Zero();
        for (const FootSwing& w : swings) {
            if (t >= w.end_s) {
                p = w.position;
                continue;
            }
            if (t > w.start_s) p += (w.position - p) * (t - w.start_s) / (w.end_s - w.start_s);
            break;
        }
        return p;
    }
    /// Mean direction of the strides [first, last) (indices among the strides) [rad].
    double strideDirection(int first, int last) const {
        Eigen::Vector2d sum = Eigen::Vector2d::Zero(), prev = Eigen::Vector2d::Zero();
        int k = 0;
        for (const FootSwing& w : swings) {
            const Eigen::Vector2d d = w.position - prev;
            prev = w.position;
            if (d.norm() < kMinStride_m) continue;
            if (k >= first && k < last) sum += d.normalized();
            ++k;
        }
        return std::atan2(sum.y(), sum.x());
    }
    /// The same track turned so that its farthest point lies on +x.
    FootTrack alongOutboundLeg() const {
        Eigen::Vector2d far = Eigen::Vector2d::Zero();
        for (const FootSwing& w : swings)
            if (w.position.norm() > far.norm()) far = w.position;
        const Eigen::Rotation2Dd R(-std::atan2(far.y(), far.x()));
        FootTrack t = *this;
        for (FootSwing& w : t.swings) w.position = R * w.position;
        return t;
    }
};

/// Swings that begin in [from_s − kRestMargin_s, to_s]; the rest before that gives the gyro
/// bias and gravity (a foot's first swing starts a little before its toe-off event).
FootTrack footTrack(const Recording& rec, double from_s, double to_s,
                    const StillSettings& still_ = {}) {
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    const Channel* gyr = rec.find(ChannelKind::AngularRate);
    FootTrack out;
    if (!acc || !gyr || acc->axisCount() != 3 || gyr->axisCount() != 3) return out;
    const std::size_t n = rec.size();
    auto a = [&](std::size_t i) {
        return Eigen::Vector3d(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
    };
    auto w = [&](std::size_t i) {
        return Eigen::Vector3d(gyr->axes[0][i], gyr->axes[1][i], gyr->axes[2][i]);
    };
    Eigen::Vector3d aRest = Eigen::Vector3d::Zero(), bias = Eigen::Vector3d::Zero();
    std::size_t nRest = 0;
    for (std::size_t i = 0; i < n && rec.time_s[i] < from_s - kRestMargin_s; ++i, ++nRest) {
        aRest += a(i);
        bias += w(i);
    }
    if (nRest < 50) return out;
    aRest /= double(nRest);
    bias /= double(nRest);
    const double g = aRest.norm();
    // Time stamps are counter / rate: a little slack keeps ±halfWindow_s at whole samples.
    const double half = still_.halfWindow_s + 1e-6;
    auto quiet = [&](std::size_t j) {
        return (w(j) - bias).norm() <= still_.rate_rps &&
               std::abs(a(j).norm() - g) <= still_.acc_ms2;
    };
    std::vector<char> still(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
        bool s = true;
        for (std::size_t j = i; j-- > 0 && rec.time_s[i] - rec.time_s[j] <= half;)
            s = s && quiet(j);
        for (std::size_t j = i; j < n && rec.time_s[j] - rec.time_s[i] <= half; ++j)
            s = s && quiet(j);
        still[i] = s;
    }
    Eigen::Quaterniond R_level_sensor =
        Eigen::Quaterniond::FromTwoVectors(aRest, Eigen::Vector3d::UnitZ());
    std::vector<Eigen::Vector3d> aLevel(n);
    for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) {
            const Eigen::Vector3d rate = 0.5 * (w(i) + w(i - 1)) - bias;
            const double angle = rate.norm() * (rec.time_s[i] - rec.time_s[i - 1]);
            if (angle > 0)
                R_level_sensor = R_level_sensor *
                                 Eigen::Quaterniond(Eigen::AngleAxisd(angle, rate.normalized()));
            if (still[i]) {
                const Eigen::Quaterniond tilt = Eigen::Quaterniond::FromTwoVectors(
                    R_level_sensor * a(i), Eigen::Vector3d::UnitZ());
                R_level_sensor =
                    Eigen::Quaterniond::Identity().slerp(kRelevelGain, tilt) * R_level_sensor;
            }
            R_level_sensor.normalize();
        }
        aLevel[i] = R_level_sensor * a(i) - Eigen::Vector3d(0, 0, g);
    }
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (std::size_t i = 1; i < n;) {
        if (still[i]) {
            ++i;
            continue;
        }
        const std::size_t i0 = i - 1;
        while (i < n && !still[i]) ++i;
        if (i >= n) break;  // a swing the recording cuts off: no zero velocity at its end
        const std::size_t i1 = i;
        if (rec.time_s[i0] < from_s - kRestMargin_s || rec.time_s[i0] > to_s) continue;
        std::vector<Eigen::Vector3d> v(i1 - i0 + 1, Eigen::Vector3d::Zero());
        for (std::size_t k = i0 + 1; k <= i1; ++k)
            v[k - i0] = v[k - i0 - 1] +
                        0.5 * (aLevel[k] + aLevel[k - 1]) * (rec.time_s[k] - rec.time_s[k - 1]);
        const double T = rec.time_s[i1] - rec.time_s[i0];
        const Eigen::Vector3d before = p;
        auto corrected = [&](std::size_t k) {
            return Eigen::Vector3d(v[k - i0] - v.back() * (rec.time_s[k] - rec.time_s[i0]) / T);
        };
        for (std::size_t k = i0 + 1; k <= i1; ++k)
            p += 0.5 * (corrected(k - 1) + corrected(k)) * (rec.time_s[k] - rec.time_s[k - 1]);
        const double d = (p - before).head<2>().norm();
        out.path_m += d;
        if (d >= kMinStride_m) ++out.strides;
        out.swings.push_back({rec.time_s[i0], rec.time_s[i1], p.head<2>()});
    }
    return out;
}

struct TrialFigures {
    double turn_deg[kAzimuthSources];
    double closure_pct[kAzimuthSources];
};
}  // namespace

class TestHeadingReal : public QObject {
    Q_OBJECT
  private slots:
    void ipolUTurnAndClosure() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const std::filesystem::path gait =
            std::filesystem::path(dir) / "ipol-lowerback-gait" / "GaitData";
        for (int useTruth = 1; useTruth >= 0; --useTruth)
            for (FusionMethod m : {FusionMethod::Exponential, FusionMethod::Kalman}) {
                std::vector<double> turn[kAzimuthSources], closure[kAzimuthSources];
                int trials = 0;
                for (int subject = 1; subject <= 19; ++subject) {
                    const auto file = gait / (std::to_string(subject) + "-1_lb.txt");
                    if (!std::filesystem::exists(file)) continue;
                    const Recording rec = importRecording(file.string());
                    QVERIFY(!rec.truth.turns.empty());
                    QVERIFY(rec.has(ChannelKind::MagneticField) &&
                            rec.has(ChannelKind::AngularRate));
                    StepSettings ss;
                    ss.mounting = Mounting::Auto;  // as pednav-cli process: no mounting stated
                    if (rec.meta.subjectHeight_m && *rec.meta.subjectHeight_m > 0)
                        ss.walkerHeight_m = *rec.meta.subjectHeight_m;
                    StepDetectionResult sd = detectSteps(rec, ss);
                    QVERIFY(!rec.truth.trials.empty());
                    const double t0 = rec.truth.trials.front().start_s;  // first toe-off
                    const double t1 = rec.truth.trials.front().end_s;    // last heel strike
                    if (useTruth) {
                        // Heading isolated from step errors: the trial's steps (first toe-off
                        // to first heel strike, then heel strike to heel strike), forward,
                        // each 20 m / N long (the protocol's distance).
                        std::vector<double> ts;
                        for (const TruthStep& t : rec.truth.steps)
                            if (t.time_s >= t0 && t.time_s <= t1) ts.push_back(t.time_s);
                        std::sort(ts.begin(), ts.end());
                        sd.steps.clear();
                        double prev = t0;
                        for (double h : ts) {
                            Step st;
                            st.start_s = prev;
                            st.end_s = std::min(h, prev + 1.2);
                            st.type = StepType::Forward;
                            st.length_m = 20.0 / static_cast<double>(ts.size());
                            sd.steps.push_back(st);
                            prev = h;
                        }
                    }
                    HeadingSettings hs;
                    hs.fusion = m;
                    hs.frontal_sensor = sd.frontal_sensor;
                    const HeadingResult r = computeHeading(rec, sd.steps, hs);
                    QCOMPARE(r.referenceNorm > 0.5 && r.referenceNorm < 1.2,
                             true);  // normalised units
                    const TimeInterval& u = rec.truth.turns.front();
                    // Walked distance: the protocol's 20 m (the step lengths are the step
                    // helper's).
                    for (int k = 0; k < kAzimuthSources; ++k) {
                        const double before =
                            meanAz(r, k, std::max(t0, u.start_s - 3.0), u.start_s);
                        const double after = meanAz(r, k, u.end_s, std::min(t1, u.end_s + 3.0));
                        turn[k].push_back(std::abs(wrapPi((after - before) * kDeg) / kDeg));
                        // Closure over the trial: from its start to the end of its last
                        // step (the steps before and after it are not part of the walk).
                        double e0, n0, e1, n1;
                        positionAt(r, k, t0, e0, n0);
                        positionAt(r, k, t1 + kClosureMargin_s, e1, n1);
                        closure[k].push_back(100.0 * std::hypot(e1 - e0, n1 - n0) / 20.0);
                        if (std::getenv("PEDNAV_VERBOSE") && k == 0) {
                            // The closure along and across the outbound leg (start → U-turn).
                            double eu, nu;
                            positionAt(r, k, u.start_s, eu, nu);
                            const double L = std::max(std::hypot(eu - e0, nu - n0), 1e-9);
                            const double ux = (eu - e0) / L, uy = (nu - n0) / L;
                            const double along = (e1 - e0) * ux + (n1 - n0) * uy;
                            const double across = -(e1 - e0) * uy + (n1 - n0) * ux;
                            qInfo(
                                "  %d: turn %.1f closure %.1f %% (along %+.2f m, across %+.2f m) "
                                "steps %zu dist %.1f m disturbed %.2f",
                                subject, turn[k].back(), closure[k].back(), along, across,
                                sd.steps.size(), r.distance_m, r.disturbedFraction);
                        }
                    }
                    ++trials;
                }
                QCOMPARE(trials, 19);
                qInfo(
                    "%s steps, %s: U-turn median fused %.1f compass %.1f gyro %.1f deg; closure "
                    "median fused %.1f %% "
                    "compass %.1f %% gyro %.1f %%",
                    useTruth ? "truth" : "detected", fusionMethodName(m), median(turn[0]),
                    median(turn[1]), median(turn[2]), median(closure[0]), median(closure[1]),
                    median(closure[2]));
                QVERIFY(std::abs(median(turn[0]) - 180.0) <= 5.0);
                // Closure, issue 4 target 5 % with the detected steps (measured 3.2 %, 9th-11th
                // values 3.1, 3.2, 3.6 %; 5.1 % with the fixed 3 s reference period before the
                // seventeenth session, docs/validation-heading.md "The reference period").
                // With truth steps (20 m / N each, no length model) 6.1 %, a regression bound.
                QVERIFY(median(closure[0]) <= (useTruth ? 6.5 : 5.0));
                QVERIFY(median(closure[0]) < median(closure[1]));  // fused beats compass-only
            }
    }

    /// The ablation of StepSettings::turnLengthCosine on the IPOL closure (detected steps,
    /// exponential filter): the median with the rule, without it, and the U-turns' sideways
    /// movement (docs/validation-heading.md, "Turning steps").
    void ipolClosureAndTurningSteps() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const std::filesystem::path gait =
            std::filesystem::path(dir) / "ipol-lowerback-gait" / "GaitData";
        std::vector<double> closure[2], across[2];
        for (int subject = 1; subject <= 19; ++subject) {
            const Recording rec =
                importRecording((gait / (std::to_string(subject) + "-1_lb.txt")).string());
            QVERIFY(!rec.truth.trials.empty() && !rec.truth.turns.empty());
            const double t0 = rec.truth.trials.front().start_s, t1 = rec.truth.trials.front().end_s;
            const TimeInterval& u = rec.truth.turns.front();
            for (int rule = 0; rule < 2; ++rule) {
                StepSettings ss;
                ss.mounting = Mounting::Auto;
                ss.turnLengthCosine = rule == 1;
                if (rec.meta.subjectHeight_m) ss.walkerHeight_m = *rec.meta.subjectHeight_m;
                const StepDetectionResult sd = detectSteps(rec, ss);
                HeadingSettings hs;
                hs.frontal_sensor = sd.frontal_sensor;
                const HeadingResult r = computeHeading(rec, sd.steps, hs);
                double e0, n0, e1, n1, eu, nu, ev, nv;
                positionAt(r, 0, t0, e0, n0);
                positionAt(r, 0, t1 + kClosureMargin_s, e1, n1);
                positionAt(r, 0, u.start_s, eu, nu);
                positionAt(r, 0, u.end_s, ev, nv);
                closure[rule].push_back(100.0 * std::hypot(e1 - e0, n1 - n0) / 20.0);
                const Eigen::Vector2d out = Eigen::Vector2d(eu - e0, nu - n0).normalized();
                across[rule].push_back(std::abs(out.x() * (nv - nu) - out.y() * (ev - eu)));
            }
        }
        qInfo(
            "IPOL, detected steps, exponential: closure median %.2f %% with turnLengthCosine, "
            "%.2f %% without; the U-turn's sideways movement median %.2f m with, %.2f m "
            "without",
            median(closure[1]), median(closure[0]), median(across[1]), median(across[0]));
        QVERIFY(median(closure[1]) <= median(closure[0]));
        QVERIFY(median(across[1]) < median(across[0]));
    }
    /// Trial 1-1 also has sensors on both feet: their zero-velocity tracks are a truth for
    /// the walk itself (docs/validation-heading.md, "The feet of trial 1-1"). Does the walker
    /// come back to the start, how long is the walk, how far does it turn, and how does the
    /// lower-back dead reckoning compare?
    void footMountedReference() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const std::filesystem::path gait =
            std::filesystem::path(dir) / "ipol-lowerback-gait" / "GaitData";
        const Recording back = importRecording((gait / "1-1_lb.txt").string());
        QVERIFY(!back.truth.trials.empty() && !back.truth.turns.empty());
        const double t0 = back.truth.trials.front().start_s, t1 = back.truth.trials.front().end_s;
        const TimeInterval& u = back.truth.turns.front();
        double path[2], closure[2], turn[2];
        FootTrack leg[2];
        int f = 0;
        for (const char* foot : {"1-1_lf.txt", "1-1_rf.txt"}) {
            const Recording rec = importRecording((gait / foot).string());
            const FootTrack tr = footTrack(rec, t0, t1 + kClosureMargin_s);
            QVERIFY2(tr.strides >= 15, foot);  // 17-18 strides in 20 m
            path[f] = tr.path_m;
            closure[f] = tr.end().norm();
            // The heading change: the outbound strides 2-6 against the last five but one.
            turn[f] = std::abs(wrapPi(tr.strideDirection(tr.strides - 6, tr.strides - 1) -
                                      tr.strideDirection(1, 6))) /
                      kDeg;
            leg[f] = tr.alongOutboundLeg();
            qInfo("  %s: %d strides, path %.2f m, closure %.2f m, turn %.1f deg", foot, tr.strides,
                  path[f], closure[f], turn[f]);
            // The reference's own thresholds hardly matter.
            for (const StillSettings& other :
                 {StillSettings{0.4, 0.5, 0.03}, StillSettings{1.0, 0.8, 0.03},
                  StillSettings{0.6, 0.8, 0.05}}) {
                const FootTrack alt = footTrack(rec, t0, t1 + kClosureMargin_s, other);
                qInfo(
                    "    still within %.1f rad/s, %.1f m/s^2, +-%.2f s: path %.2f m, closure "
                    "%.2f m",
                    other.rate_rps, other.acc_ms2, other.halfWindow_s, alt.path_m,
                    alt.end().norm());
                QVERIFY(std::abs(alt.path_m - tr.path_m) <= 0.03 * tr.path_m);
            }
            ++f;
        }
        // The reference itself: both feet see the same walk.
        QVERIFY(std::abs(path[0] - path[1]) <= 0.05 * 0.5 * (path[0] + path[1]));
        QVERIFY(std::abs(turn[0] - turn[1]) <= 5.0);
        // The walker comes back to the start (the protocol's "start ≈ end"): an out-and-back
        // dead-reckoned track should close.
        QVERIFY(closure[0] <= 0.5 && closure[1] <= 0.5);
        const double footPath = 0.5 * (path[0] + path[1]), footTurn = 0.5 * (turn[0] + turn[1]);
        // The body: the mean of the two feet, each on its own outbound leg (+x).
        auto body = [&](double t) { return Eigen::Vector2d(0.5 * (leg[0].at(t) + leg[1].at(t))); };
        const Eigen::Vector2d bu0 = body(u.start_s), bu1 = body(u.end_s);
        qInfo(
            "  body: %.2f m out at the U-turn's start, %.2f m at its end; moved %.2f m "
            "(along %+.2f, across %+.2f) during it",
            bu0.x(), bu1.x(), (bu1 - bu0).norm(), bu1.x() - bu0.x(), bu1.y() - bu0.y());

        StepSettings ss;
        ss.mounting = Mounting::Auto;
        if (back.meta.subjectHeight_m) ss.walkerHeight_m = *back.meta.subjectHeight_m;
        const StepDetectionResult sd = detectSteps(back, ss);
        HeadingSettings hs;
        hs.frontal_sensor = sd.frontal_sensor;
        const HeadingResult r = computeHeading(back, sd.steps, hs);
        const double turnBack =
            std::abs(wrapPi((meanAz(r, 0, u.end_s, std::min(t1, u.end_s + 3.0)) -
                             meanAz(r, 0, std::max(t0, u.start_s - 3.0), u.start_s)) *
                            kDeg) /
                     kDeg);
        double distance = 0.0;
        int inTrial = 0;
        for (const Step& s : sd.steps)
            if (s.start_s >= t0 - 0.1 && s.start_s <= t1 + kClosureMargin_s) {
                distance += s.length_m;
                ++inTrial;
                if (std::getenv("PEDNAV_VERBOSE"))
                    qInfo("    step %.2f-%.2f: %.2f m, the body %.2f m", s.start_s, s.end_s,
                          s.length_m, (body(s.end_s) - body(s.start_s)).norm());
            }
        double e0, n0, e1, n1, eu, nu, ev, nv;
        positionAt(r, 0, t0, e0, n0);
        positionAt(r, 0, t1 + kClosureMargin_s, e1, n1);
        positionAt(r, 0, u.start_s, eu, nu);
        positionAt(r, 0, u.end_s, ev, nv);
        const double dr = std::hypot(e1 - e0, n1 - n0);
        // The U-turn's movement along and across (left +) the outbound leg.
        const Eigen::Vector2d outLeg = Eigen::Vector2d(eu - e0, nu - n0).normalized(),
                              moved(ev - eu, nv - nu);
        const double movedAlong = moved.dot(outLeg),
                     movedAcross = outLeg.x() * moved.y() - outLeg.y() * moved.x();
        qInfo(
            "  lower back (detected steps, fused): %d steps, distance %.2f m (feet %.2f m, "
            "%+.1f %%), U-turn %.1f deg (feet %.1f), closure %.2f m (feet %.2f / %.2f m), "
            "%.2f m out at the U-turn's start, moved %.2f m (along %+.2f, across %+.2f) during it",
            inTrial, distance, footPath, 100.0 * (distance / footPath - 1.0), turnBack, footTurn,
            dr, closure[0], closure[1], std::hypot(eu - e0, nu - n0), moved.norm(), movedAlong,
            movedAcross);
        QVERIFY(std::abs(turnBack - footTurn) <= 5.0);
        // Regression bounds for the step length model (K from the height, §9) against the
        // feet: measured +5.7 % and a closure of 1.02 m (+11.1 % and 1.26 m before
        // turnLengthCosine).
        QVERIFY(std::abs(distance / footPath - 1.0) <= 0.1);
        QVERIFY(dr <= 1.2);
        // The U-turn: the body moves 0.44 m, nearly straight on (across +0.07 m); the turning
        // steps at their walking length had carried the track 0.60 m sideways, 0.22 m with
        // turnLengthCosine.
        QVERIFY(std::abs(movedAcross) <= 0.4);
    }
};

QTEST_APPLESS_MAIN(TestHeadingReal)
#include "test_heading_real.moc"
