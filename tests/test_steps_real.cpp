// Step detection on real recordings (data label). Credits: Oxford Step Counter
// data set (CC BY 4.0, github.com/Oxford-step-counter/DataSet); IPOL lower-back
// gait data set (Voisard et al., IPOL 2023, AGPL-3.0). Thresholds are the
// levels reached today (docs/validation.md); the issue targets are reported
// with QWARN when not met.
#include <QtTest>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "pednav/core/evaluation.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/steps.hpp"
#include "test_support.hpp"

using namespace pednav;
namespace fs = std::filesystem;

namespace {

StepSettings autoSettings() {
    StepSettings s;
    s.mounting = Mounting::Auto;
    return s;
}

/// The same walk as a slower unit delivers it: the uniform 100 Hz recording averaged over
/// each output interval (a MEMS part's output-data-rate averaging), then sampled at
/// rate_hz. The truth is unchanged (its times are in seconds).
Recording slower(const Recording& rec, double rate_hz) {
    Recording u = resample(rec, ResampleSettings{100.0, 0.1}).recording;
    const std::size_t k = static_cast<std::size_t>(std::lround(100.0 / rate_hz));
    for (Channel& c : u.channels)
        for (auto& axis : c.axes) {
            std::vector<double> avg(axis.size());
            double sum = 0;
            for (std::size_t i = 0; i < axis.size(); ++i) {
                sum += axis[i];
                if (i >= k) sum -= axis[i - k];
                avg[i] = sum / static_cast<double>(std::min(i + 1, k));
            }
            axis = avg;
        }
    return resample(u, ResampleSettings{rate_hz, 0.1}).recording;
}

/// The recording as a unit mounted another way sees it (its sensor frame rotated by R) gives
/// the same learnt axis (rotated) and the same steps and types as `base`, its own detection:
/// the levelling, the learnt frontal axis and the gyro's vertical projection are frame-free,
/// so only rounding differs.
void checkSameStepsWhenRotated(const Recording& rec, const StepDetectionResult& base,
                               const Eigen::Matrix3d& R_new_sensor) {
    const auto r = detectSteps(test::rotatedFrame(rec, R_new_sensor), autoSettings());
    QVERIFY((r.frontal_sensor - R_new_sensor * base.frontal_sensor).norm() < 1e-5);
    QCOMPARE(r.steps.size(), base.steps.size());
    for (std::size_t i = 0; i < r.steps.size(); ++i) {
        QCOMPARE(r.steps[i].type, base.steps[i].type);
        QVERIFY(std::abs(r.steps[i].start_s - base.steps[i].start_s) < 1e-6);
    }
}

/// Streaming over the same uniform samples detectSteps uses, one at a time.
void checkBatchEqualsStreaming(const Recording& rec) {
    const StepSettings s = autoSettings();
    const auto batch = detectSteps(rec, s);
    Recording u = batch.resampled
                      ? resample(rec, ResampleSettings{s.processingRate_hz, s.maxGap_s}).recording
                      : rec;
    StepDetector det(batch.rate_hz, s);
    const StepInputReader input(u);
    std::vector<Step> stream;
    for (std::size_t i = 0; i < u.size(); ++i) {
        input.push(det, u.time_s[i], i);
        for (auto& st : det.takeSteps()) stream.push_back(st);
    }
    det.flush();
    for (auto& st : det.takeSteps()) stream.push_back(st);
    QCOMPARE(stream.size(), batch.steps.size());
    for (std::size_t i = 0; i < stream.size(); ++i) {
        QCOMPARE(stream[i].start_s, batch.steps[i].start_s);
        QVERIFY(stream[i].type == batch.steps[i].type);
    }
}

/// How far the trunk leans into its own acceleration at one start or stop of an IPOL trial
/// (sim::GaitSettings::accelerationLean): over `window` samples from `from`, the frontal
/// acceleration the trunk's accelerometer reads as if it stayed upright, against the true
/// horizontal one (the specific force rotated by the gyro into the attitude of the standing
/// seconds `ref`, gravity removed). The attitude is integrated forward from `a` to `b`, or
/// backward from `b` when the walker stands after the window.
struct LeanFigures {
    double truth_ms2 = 0.0, trunk_ms2 = 0.0;  ///< means over the window
    double peakLean_deg = 0.0;                ///< largest pitch from the standing attitude
    double peakAcc_ms2 = 0.0;                 ///< largest 0.1 s mean |true acceleration|
};
LeanFigures leanAt(const Recording& rec, std::size_t a, std::size_t b, std::size_t refFrom,
                   std::size_t refTo, std::size_t from, std::size_t window, bool backward) {
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    const Channel* gyr = rec.find(ChannelKind::AngularRate);
    auto at = [](const Channel* c, std::size_t i) {
        return Eigen::Vector3d(c->axes[0][i], c->axes[1][i], c->axes[2][i]);
    };
    Eigen::Vector3d g0 = Eigen::Vector3d::Zero();
    for (std::size_t i = refFrom; i < refTo; ++i) g0 += at(acc, i);
    g0 /= double(refTo - refFrom);
    const Eigen::Vector3d up = g0.normalized();
    const double dt = (rec.time_s[b] - rec.time_s[a]) / double(b - a);
    std::vector<Eigen::Matrix3d> R(b - a + 1, Eigen::Matrix3d::Identity());
    auto step = [&](std::size_t i, double sign) {
        const Eigen::Vector3d w = at(gyr, i);
        return w.norm() > 0
                   ? Eigen::Matrix3d(Eigen::AngleAxisd(sign * w.norm() * dt, w.normalized()))
                   : Eigen::Matrix3d::Identity();
    };
    if (backward)
        for (std::size_t k = b - a; k-- > 0;) R[k] = R[k + 1] * step(a + k, -1.0);
    else
        for (std::size_t k = 1; k <= b - a; ++k) R[k] = R[k - 1] * step(a + k - 1, 1.0);
    std::vector<Eigen::Vector3d> lin(b - a + 1);
    Eigen::Vector3d v = Eigen::Vector3d::Zero(), vSum = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k <= b - a; ++k) {
        const Eigen::Vector3d l = R[k] * at(acc, a + k) - g0;
        lin[k] = l - l.dot(up) * up;
        v += lin[k] * dt;
        vSum += v;
    }
    const Eigen::Vector3d frontal = (vSum - vSum.dot(up) * up).normalized();  // the walk's way
    LeanFigures out;
    const std::size_t smooth = std::max<std::size_t>(1, std::size_t(std::lround(0.1 / dt)));
    for (std::size_t i = from; i < from + window; ++i) {
        out.truth_ms2 += lin[i - a].dot(frontal) / double(window);
        out.trunk_ms2 += (at(acc, i) - g0).dot(frontal) / double(window);
        const double tilt = std::asin(std::clamp((R[i - a] * up).dot(frontal), -1.0, 1.0));
        out.peakLean_deg = std::max(out.peakLean_deg, std::abs(tilt) * 180.0 / M_PI);
        double m = 0.0;
        for (std::size_t j = i; j < i + smooth && j <= b; ++j) m += lin[j - a].dot(frontal);
        out.peakAcc_ms2 = std::max(out.peakAcc_ms2, std::abs(m) / double(smooth));
    }
    return out;
}

using test::median;
}  // namespace

class TestStepsReal : public QObject {
    Q_OBJECT
  private slots:
    void oxfordNeckPouch_data() {
        QTest::addColumn<QString>("rel");
        QTest::addColumn<double>("maxCountErr");
        QTest::addColumn<double>("minF1");
        QTest::newRow("Pixel_Jamie")
            << "oxford-step-counter/optimisation/data/Pixel_Jamie_Hard_NeckPouch_1" << 1.0 << 0.96;
        QTest::newRow("Samsung_Carmelo")
            << "oxford-step-counter/optimisation/data/Samsung_Carmelo_Hard_NeckPouch_1" << 1.0
            << 0.99;
        QTest::newRow("user1_neckpouch")
            << "oxford-step-counter/validation/user1_neckpouch_1506422851785.csv" << 1.0 << 0.99;
        QTest::newRow("user1_armband")
            << "oxford-step-counter/validation/user1_armband_1506423438471.csv" << 1.5 << 0.97;
    }
    void oxfordNeckPouch() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        QFETCH(QString, rel);
        QFETCH(double, maxCountErr);
        QFETCH(double, minF1);
        const Recording rec = importRecording((fs::path(dir) / rel.toStdString()).string());
        const auto ev = evaluateSteps(detectSteps(rec, autoSettings()).steps, rec.truth);
        qInfo("%s: true %zu detected %zu count error %.2f %% F1 %.4f", qPrintable(rel), ev.nTrue,
              ev.nPred, ev.countError_pct, ev.f1);
        if (rel.contains("neckpouch")) QVERIFY(!rec.truth.references.empty());
        for (const auto& r : rec.truth.references) {
            const auto er = evaluateSteps(
                r.times_s, std::vector<StepType>(r.times_s.size(), StepType::Forward), rec.truth);
            qInfo("  reference %s: count error %.2f %% F1 %.4f", r.name.c_str(), er.countError_pct,
                  er.f1);
            // Issue target on the neck-pouch validation file: a smaller count error than the
            // Oxford algorithm's own count stored in it (the armband file is reported only).
            // Measured: 347 steps for 346 (0.29 %) against its 344 (0.58 %); F1 0.993
            // against its 0.980. Without closingMinVerticalFraction: 348 (0.58 %), the step
            // after the walker stopped at the end of the file.
            if (rel.contains("neckpouch")) {
                QVERIFY(ev.countError_pct < er.countError_pct);
                QVERIFY(ev.f1 > er.f1);
                StepSettings off = autoSettings();
                off.closingMinVerticalFraction = 0.0;
                const auto without = detectSteps(rec, off).steps;
                const auto with = detectSteps(rec, autoSettings()).steps;
                const auto evOff = evaluateSteps(without, rec.truth);
                qInfo("  without closingMinVerticalFraction: detected %zu, count error %.2f %%",
                      evOff.nPred, evOff.countError_pct);
                // Exactly one step fewer: the last one, after the walker stopped.
                QCOMPARE(with.size() + 1, without.size());
                for (std::size_t i = 0; i < with.size(); ++i)
                    QCOMPARE(with[i].start_s, without[i].start_s);
            }
        }
        // StepSettings::handlingTiltChange_deg: the steps it removes are the phone being put
        // into its pouch or armband, or taken out (Pixel: its first step, the 1.6 s before the
        // walk; Samsung: its last, after the walker stopped; armband: its first): they cost
        // no true step, the F1 only gains, and the count error grows by one step at most.
        {
            StepSettings off = autoSettings();
            off.handlingTiltChange_deg = 0.0;
            const auto with = detectSteps(rec, autoSettings()).steps;
            const auto without = detectSteps(rec, off).steps;
            const auto evOff = evaluateSteps(without, rec.truth);
            qInfo(
                "  without handlingTiltChange_deg: detected %zu, count error %.2f %%, F1 %.4f "
                "(%zu handling steps removed)",
                evOff.nPred, evOff.countError_pct, evOff.f1, without.size() - with.size());
            QVERIFY(with.size() <= without.size());
            // The count of dropped steps the batch reports (summary.json handling_dropped): at
            // least what went (a candidate merged into a dropped one's neighbour without the
            // test can be dropped on its own with it: the armband's first two).
            const std::size_t dropped = detectSteps(rec, autoSettings()).handlingDropped;
            QVERIFY(dropped >= without.size() - with.size());
            QCOMPARE(dropped == 0, with.size() == without.size());
            QCOMPARE(ev.matched, evOff.matched);
            QVERIFY(ev.countError_pct <= evOff.countError_pct + 100.0 / double(ev.nTrue) + 1e-9);
            QVERIFY(ev.f1 >= evOff.f1);
        }
        if (ev.countError_pct > 1.0 || ev.f1 < 0.99)
            QWARN("issue target (count error <= 1 %, F1 >= 0.99) not reached");
        QVERIFY(ev.countError_pct <= maxCountErr);
        QVERIFY(ev.f1 >= minF1);
        checkBatchEqualsStreaming(rec);
    }
    void ipolLowerBack() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const fs::path folder = fs::path(dir) / "ipol-lowerback-gait" / "GaitData";
        double f1 = 0, cnt = 0, minF1 = 1, fwdOk = 0, matched = 0;
        double fwdOkNoVote = 0, matchedNoVote = 0;     // ablation: phaseVoteAmbiguity_deg 0
        double fwdOkNoTurn = 0, matchedNoTurn = 0;     // ablation: turningStepRate_dps 0
        double f1NoPivot = 0, cntNoPivot = 0;          // ablation: pivotDensityFraction 0
        double f1NoStill = 0;                          // ablation: lateralOpeningMinMotion_ms2 0
        double f1NoReplay = 0, f1NoReplayNoStill = 0;  // ablation: autoMountingReplay off
        double fwdOkNoReplay = 0, matchedNoReplay = 0;
        double f1NoTurnWindow = 0;                     // ablation: lateralTurnRateWindow_s 0
        double f1HalfSteps06 = 0, cntHalfSteps06 = 0;  // ablation: degenerateLowDensityFraction 0.6
        int startFwd = 0, startFwdOneEdge = 0;         // ablation: boutEdgeSteps 1
        int startFwdNoInit = 0;                        // ablation: gaitInitiationForward off
        int n = 0;
        // Of the first two true steps of the trial, those found (a step ending within the
        // tolerance of the heel strike, once the offset is removed) and typed forward.
        auto startsForward = [](const Recording& rec, const std::vector<Step>& steps,
                                double offset) {
            std::vector<double> heel;
            for (const auto& t : rec.truth.steps)
                if (t.time_s >= rec.truth.trials.front().start_s) heel.push_back(t.time_s);
            std::sort(heel.begin(), heel.end());
            int ok = 0;
            for (std::size_t k = 0; k < 2 && k < heel.size(); ++k)
                for (const auto& st : steps)
                    if (std::abs(st.end_s + offset - heel[k]) <= 0.2) {
                        ok += st.type == StepType::Forward;
                        break;
                    }
            return ok;
        };
        auto startsForwardWith = [&](const Recording& rec, const StepSettings& s) {
            const auto steps = detectSteps(rec, s).steps;
            return startsForward(rec, steps, evaluateSteps(steps, rec.truth).offset_s);
        };
        for (const auto& e : fs::directory_iterator(folder)) {
            const std::string name = e.path().filename().string();
            if (name.size() < 7 || name.substr(name.size() - 7) != "_lb.txt") continue;
            const Recording rec = importRecording(e.path().string());
            QVERIFY(!rec.truth.trials.empty());
            const auto steps = detectSteps(rec, autoSettings()).steps;
            const auto ev = evaluateSteps(steps, rec.truth);
            qInfo("%s: true %zu detected %zu F1 %.4f count error %.2f %%", name.c_str(), ev.nTrue,
                  ev.nPred, ev.f1, ev.countError_pct);
            f1 += ev.f1;
            cnt += ev.countError_pct;
            minF1 = std::min(minF1, ev.f1);
            fwdOk += ev.typeAccuracy * ev.matched;
            matched += ev.matched;
            StepSettings noVote = autoSettings();
            noVote.phaseVoteAmbiguity_deg = 0.0;
            const auto ev0 = evaluateSteps(detectSteps(rec, noVote).steps, rec.truth);
            fwdOkNoVote += ev0.typeAccuracy * ev0.matched;
            matchedNoVote += ev0.matched;
            StepSettings noTurn = autoSettings();
            noTurn.turningStepRate_dps = 0.0;
            const auto ev1 = evaluateSteps(detectSteps(rec, noTurn).steps, rec.truth);
            fwdOkNoTurn += ev1.typeAccuracy * ev1.matched;
            matchedNoTurn += ev1.matched;
            StepSettings noPivot = autoSettings();
            noPivot.pivotDensityFraction = 0.0;
            const auto ev2 = evaluateSteps(detectSteps(rec, noPivot).steps, rec.truth);
            f1NoPivot += ev2.f1;
            cntNoPivot += ev2.countError_pct;
            StepSettings noStill = autoSettings();
            noStill.lateralOpeningMinMotion_ms2 = 0.0;
            f1NoStill += evaluateSteps(detectSteps(rec, noStill).steps, rec.truth).f1;
            StepSettings noReplay = autoSettings();
            noReplay.autoMountingReplay = false;
            const auto ev3 = evaluateSteps(detectSteps(rec, noReplay).steps, rec.truth);
            f1NoReplay += ev3.f1;
            fwdOkNoReplay += ev3.typeAccuracy * ev3.matched;
            matchedNoReplay += ev3.matched;
            noReplay.lateralOpeningMinMotion_ms2 = 0.0;
            f1NoReplayNoStill += evaluateSteps(detectSteps(rec, noReplay).steps, rec.truth).f1;
            StepSettings noTurnWindow = autoSettings();
            noTurnWindow.lateralTurnRateWindow_s = 0.0;
            f1NoTurnWindow += evaluateSteps(detectSteps(rec, noTurnWindow).steps, rec.truth).f1;
            StepSettings shortHalves = autoSettings();
            shortHalves.degenerateLowDensityFraction = 0.6;  // the default until session 15
            const auto ev4 = evaluateSteps(detectSteps(rec, shortHalves).steps, rec.truth);
            f1HalfSteps06 += ev4.f1;
            cntHalfSteps06 += ev4.countError_pct;
            StepSettings oneEdge = autoSettings();
            oneEdge.boutEdgeSteps = 1;
            startFwd += startsForward(rec, steps, ev.offset_s);
            startFwdOneEdge += startsForwardWith(rec, oneEdge);
            StepSettings noInit = autoSettings();
            noInit.gaitInitiationForward = false;
            startFwdNoInit += startsForwardWith(rec, noInit);
            ++n;
            checkBatchEqualsStreaming(rec);
        }
        QCOMPARE(n, 19);
        f1 /= n;
        cnt /= n;
        f1NoPivot /= n;
        f1NoStill /= n;
        f1NoReplay /= n;
        f1NoReplayNoStill /= n;
        f1NoTurnWindow /= n;
        f1HalfSteps06 /= n;
        cntHalfSteps06 /= n;
        cntNoPivot /= n;
        const double fwd = fwdOk / matched;
        const double fwdNoVote = fwdOkNoVote / matchedNoVote;
        const double fwdNoTurn = fwdOkNoTurn / matchedNoTurn;
        qInfo(
            "IPOL: mean F1 %.4f, min %.4f, mean count error %.2f %%, forward %.3f (%.3f "
            "without the phase vote, %.3f without the turning steps)",
            f1, minF1, cnt, fwd, fwdNoVote, fwdNoTurn);
        qInfo("  without the turn pivots: mean F1 %.4f, mean count error %.2f %%", f1NoPivot,
              cntNoPivot);
        // The phase vote (docs/validation.md) is what takes the antiphase walkers' steps
        // off the forward/backward boundary: 0.984 without it, 0.995 with it (today's
        // other defaults). The turning steps (turningStepRate_dps) take the steps of the
        // U-turn and of the turn at the trial's end: 0.980 without, 0.995 with.
        QVERIFY(fwd >= fwdNoVote + 0.005);
        QVERIFY(fwd >= fwdNoTurn + 0.008);
        // The turn pivots (pivotDensityFraction) join the double-support pivot of a U-turn to
        // the step it belongs to: count error 2.47 % → 1.54 %, F1 0.966 → 0.970.
        QVERIFY(cnt <= cntNoPivot - 0.5);
        QVERIFY(f1 > f1NoPivot);
        // lateralOpeningMinMotion_ms2: a lateral candidate that opens a bout from standing
        // (the standing walker's noise to the first push) is no sidestep, and the frontal
        // fragments it overlaps go with it: F1 0.9748 → 0.9762 when added; with
        // autoMountingReplay it no longer changes IPOL (below).
        // lateralTurnRateWindow_s: no sidestep beside the pivot of a U-turn either (the turn
        // rate over each third of the candidate): F1 0.9755 → 0.9770 (0.9747 → 0.9762 when added).
        qInfo(
            "  without the lateral opening motion check: mean F1 %.4f; without the turn-rate "
            "window %.4f",
            f1NoStill, f1NoTurnWindow);
        QVERIFY(f1 >= f1NoTurnWindow + 0.001);
        // degenerateLowDensityFraction 0.7 (0.6 before the fifteenth session): a low-density
        // fragment up to 0.7 of the walk's step duration is a half step, merged; F1 0.9770 →
        // 0.9791, count error 1.65 → 1.49 % (10-1, 13-1 and 5-1 lose a false step of
        // 0.36-0.39 s in or just after the U-turn; no trial loses).
        qInfo("  with degenerateLowDensityFraction 0.6: mean F1 %.4f, mean count error %.2f %%",
              f1HalfSteps06, cntHalfSteps06);
        QVERIFY(f1 >= f1HalfSteps06 + 0.001);
        QVERIFY(cnt <= cntHalfSteps06);
        // autoMountingReplay: the first seconds projected again on the learnt axis each time
        // it moves (docs/validation.md, "The first seconds projected again"): typed forward
        // 98.6 % -> 99.5 %, F1 0.9770 either way. With it, the lateral opening check no
        // longer changes IPOL (the noise minima it held back came from samples projected on
        // an unsettled axis); it still does without the replay.
        const double fwdNoReplay = fwdOkNoReplay / matchedNoReplay;
        qInfo(
            "  without autoMountingReplay: mean F1 %.4f, typed forward %.3f; and without the "
            "lateral opening motion check: mean F1 %.4f",
            f1NoReplay, fwdNoReplay, f1NoReplayNoStill);
        QVERIFY(fwd >= fwdNoReplay + 0.005);
        QVERIFY(f1 >= f1NoReplay);
        QVERIFY(f1 >= f1NoStill);
        QVERIFY(f1NoReplay >= f1NoReplayNoStill + 0.001);
        // boutEdgeSteps 2: the first two steps from standing take the type of the 3rd and
        // 4th (the first waits for them). gaitInitiationForward: a first step found on the
        // lateral axis (the weight shift before it) is forward. Of the trials' first two
        // heel strikes, matched by a step typed forward: 35; 33 with one edge step, 35
        // without the gait-initiation rule. Before autoMountingReplay: 29, 25, 26 (the
        // first steps' samples were projected on the axes of the standing noise; the
        // gait-initiation rule had retyped some of what that produced).
        qInfo(
            "  first two steps of the trials typed forward: %d (%d with one edge step, %d "
            "without gaitInitiationForward)",
            startFwd, startFwdOneEdge, startFwdNoInit);
        QVERIFY(startFwd >= startFwdOneEdge + 2);
        QVERIFY(startFwd >= startFwdNoInit);
        if (f1 < 0.98 || minF1 < 0.93 || cnt > 2.0 || fwd < 0.98)
            QWARN("issue IPOL targets not reached");
        QVERIFY(f1 >= 0.97);
        QVERIFY(minF1 >= 0.93);  // the target
        QVERIFY(cnt <= 2.0);     // the target
        QVERIFY(fwd >= 0.98);    // the target
    }
    void trunkLeansIntoItsAcceleration() {
        // The evidence for sim::GaitSettings::accelerationLean (docs/validation.md, "Does the
        // trunk lean into its acceleration?"): at each IPOL trial's start (0.8 s from the
        // first toe-off) and stop (0.8 s to the last heel strike), the share of the true
        // horizontal acceleration that an accelerometer on the trunk does not see because the
        // trunk pitched into it, 1 − trunk / true.
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const fs::path folder = fs::path(dir) / "ipol-lowerback-gait" / "GaitData";
        std::vector<double> starts, stops, startTrue, stopTrue, peakLean, peakAcc;
        test::EdgeFrontal edges;  // what the detector's frontal axis reads there
        for (const auto& e : fs::directory_iterator(folder)) {
            const std::string name = e.path().filename().string();
            if (name.size() < 7 || name.substr(name.size() - 7) != "_lb.txt") continue;
            const Recording rec = importRecording(e.path().string());
            QVERIFY(!rec.truth.trials.empty() && rec.find(ChannelKind::AngularRate));
            const test::EdgeFrontal ed = test::edgeStepFrontal(rec, autoSettings());
            edges.first_ms2.insert(edges.first_ms2.end(), ed.first_ms2.begin(), ed.first_ms2.end());
            edges.last_ms2.insert(edges.last_ms2.end(), ed.last_ms2.begin(), ed.last_ms2.end());
            const double rate = 1.0 / (rec.time_s[1] - rec.time_s[0]);
            auto index = [&](double t) {
                return std::size_t(std::lround((t - rec.time_s.front()) * rate));
            };
            const std::size_t n = rec.size(), w = std::size_t(std::lround(0.8 * rate));
            const std::size_t before = std::size_t(std::lround(1.2 * rate)),
                              after = std::size_t(std::lround(2.0 * rate)),
                              ref = std::size_t(std::lround(0.5 * rate));
            const std::size_t i0 = index(rec.truth.trials.front().start_s);
            if (i0 >= before + ref && i0 + after < n) {  // stands before its first toe-off
                const LeanFigures f = leanAt(rec, i0 - before, i0 + after, i0 - before - ref,
                                             i0 - before, i0, w, false);
                starts.push_back(1.0 - f.trunk_ms2 / f.truth_ms2);
                startTrue.push_back(f.truth_ms2);
                peakLean.push_back(f.peakLean_deg);
                peakAcc.push_back(f.peakAcc_ms2);
            }
            const std::size_t i1 = index(rec.truth.trials.back().end_s);
            if (i1 >= after && i1 + before + ref < n) {  // stands after its last heel strike
                const LeanFigures f = leanAt(rec, i1 - after, i1 + before, i1 + before,
                                             i1 + before + ref, i1 - w, w, true);
                stops.push_back(1.0 - f.trunk_ms2 / f.truth_ms2);
                stopTrue.push_back(f.truth_ms2);
            }
        }
        qInfo(
            "IPOL: trunk lean share at %zu starts: median %.2f (true acceleration median %.2f "
            "m/s2); at %zu stops: median %.2f (%.2f m/s2)",
            starts.size(), median(starts), median(startTrue), stops.size(), median(stops),
            median(stopTrue));
        qInfo(
            "IPOL starts: peak pitch from standing median %.1f deg, peak acceleration (0.1 s "
            "mean) median %.2f m/s2",
            median(peakLean), median(peakAcc));
        qInfo(
            "IPOL: mean filtered frontal over a walk's first step median %.2f m/s2 (%zu), over "
            "its last %.2f m/s2 (%zu)",
            median(edges.first_ms2), edges.first_ms2.size(), median(edges.last_ms2),
            edges.last_ms2.size());
        QVERIFY(starts.size() >= 15 && stops.size() >= 10);
        // An upright trunk would read the whole acceleration (share 0). Today: 0.84 at the
        // starts, 0.61 at the stops.
        QVERIFY2(median(starts) > 0.6 && median(starts) < 1.1,
                 qPrintable(QString::number(median(starts))));
        QVERIFY2(median(stops) > 0.4 && median(stops) < 0.8,
                 qPrintable(QString::number(median(stops))));
        QVERIFY(median(startTrue) > 0.5);
    }
    /// boutEndPastRest: where a trial's walker stands after the last step (no step starts
    /// within a pause of its end), that step is the end of its bout and takes the bout-edge
    /// length, although a sway candidate that the §8 test drops follows it. The rule makes no
    /// step an edge that is not the end of a bout in the output (the next step is a pause
    /// away, lateral, or there is none).
    void ipolWalkEndsOnABoutEdge() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const fs::path folder = fs::path(dir) / "ipol-lowerback-gait" / "GaitData";
        int standing = 0, edges = 0, edgesWithout = 0;
        int made = 0, missed = 0, missedWithout = 0;  // over every step of the recordings
        for (const auto& e : fs::directory_iterator(folder)) {
            const std::string name = e.path().filename().string();
            if (name.size() < 7 || name.substr(name.size() - 7) != "_lb.txt") continue;
            const Recording rec = importRecording(e.path().string());
            QVERIFY(!rec.truth.trials.empty());
            const double t1 = rec.truth.trials.front().end_s;
            StepSettings without = autoSettings();
            without.boutEndPastRest = false;
            const auto steps = detectSteps(rec, autoSettings()).steps;
            const auto stepsWithout = detectSteps(rec, without).steps;
            QCOMPARE(steps.size(), stepsWithout.size());  // the rule only marks steps
            const double pause = autoSettings().maxStepDuration_s;
            auto endsBout = [&](std::size_t k) {
                return k + 1 == steps.size() || steps[k + 1].start_s - steps[k].end_s >= pause ||
                       steps[k + 1].evidence.axis != StepAxis::Frontal;
            };
            auto walking = [&](const Step& st) {
                return st.type == StepType::Forward || st.type == StepType::Backward;
            };
            for (std::size_t k = 0; k < steps.size(); ++k) {
                QCOMPARE(steps[k].start_s, stepsWithout[k].start_s);
                if (steps[k].evidence.boutEdge && !stepsWithout[k].evidence.boutEdge) {
                    ++made;
                    QVERIFY2(endsBout(k), name.c_str());
                }
                if (walking(steps[k]) && endsBout(k)) {
                    missed += !steps[k].evidence.boutEdge;
                    missedWithout += !stepsWithout[k].evidence.boutEdge;
                }
            }
            // The trial's last step (its heel strike is the trial's end).
            std::size_t last = steps.size();
            for (std::size_t k = 0; k < steps.size(); ++k)
                if (steps[k].end_s <= t1 + 0.3) last = k;
            QVERIFY2(last < steps.size(), name.c_str());
            if (last + 1 < steps.size() && steps[last + 1].start_s - steps[last].end_s < pause)
                continue;  // the walker goes on (a turn after the trial)
            ++standing;
            edges += steps[last].evidence.boutEdge;
            edgesWithout += stepsWithout[last].evidence.boutEdge;
            QVERIFY2(steps[last].evidence.boutEdge, name.c_str());
        }
        qInfo(
            "IPOL trials whose walker stands after the last step: %d; its step a bout edge: %d "
            "(%d without boutEndPastRest). Over the recordings the rule made %d edges, each a "
            "bout's end; walking steps that end a bout and are no edge: %d (%d without)",
            standing, edges, edgesWithout, made, missed, missedWithout);
        QVERIFY(standing >= 8);
        QVERIFY(edgesWithout < edges);  // the rule is what makes them edges
        QVERIFY(missed < missedWithout);
    }

    /// handTurnedWarning on every shared recording: the hand-turned magnetometer rotations
    /// (magcal-sunsided-set2) are told, except the flat turn about the vertical (its tilt
    /// hardly changes) and the unit left unmoved; no worn unit is (IPOL lower back and feet,
    /// the Oxford neck pouches and armband).
    void handTurnedUnitsAreSaid() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const fs::path root(dir);
        std::vector<std::pair<fs::path, bool>> cases;  // recording, turned by hand
        for (const auto& e : fs::directory_iterator(root / "ipol-lowerback-gait" / "GaitData"))
            if (e.path().extension() == ".txt") cases.emplace_back(e.path(), false);
        for (const char* p :
             {"oxford-step-counter/optimisation/data/Pixel_Jamie_Hard_NeckPouch_1",
              "oxford-step-counter/optimisation/data/Samsung_Carmelo_Hard_NeckPouch_1",
              "oxford-step-counter/validation/user1_neckpouch_1506422851785.csv",
              "oxford-step-counter/validation/user1_armband_1506423438471.csv"})
            cases.emplace_back(root / p, false);
        int told = 0, rotations = 0;
        for (const auto& e : fs::directory_iterator(root / "magcal-sunsided-set2")) {
            if (!e.is_directory()) continue;
            const std::string n = e.path().filename().string();
            const bool flat =
                n.find("around-z") != std::string::npos || n.find("unmoved") != std::string::npos;
            cases.emplace_back(e.path(), !flat);
            rotations += !flat;
        }
        QVERIFY(cases.size() >= 21 + 4 + 6);  // 19 trials and 2 feet, 4 Oxford, 6 rotations
        for (const auto& [path, byHand] : cases) {
            const Recording rec = importRecording(path.string());
            const AttitudeSpread a = attitudeSpread(rec);
            const double m = a.medianFromUsual_deg;
            if (std::getenv("PEDNAV_VERBOSE"))
                qInfo(
                    "  %s: median angle from the usual direction %.1f deg, change per second "
                    "(90th percentile) %.1f deg",
                    path.filename().string().c_str(), m, a.changeP90_deg);
            const bool warned = !handTurnedWarning(rec, autoSettings()).empty();
            QVERIFY2(warned == byHand, qPrintable(QString::fromStdString(path.string()) +
                                                  QString(": %1 deg").arg(m)));
            told += warned;
        }
        QCOMPARE(told, rotations);
        QVERIFY(rotations >= 4);
    }

    void ipolAnyMountingAndRate() {
        // pns-method.md §1-2: the unit leans by an unknown tilt, its heading on the body is
        // found automatically, and everything works from 25 to 400 Hz. The IPOL trials as
        // other units would record them: rotated by two fixed rotations (mounting auto must
        // find the same frontal axis and the same steps), and at 50, 33 and 25 Hz.
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const fs::path folder = fs::path(dir) / "ipol-lowerback-gait" / "GaitData";
        const Eigen::Matrix3d R_new_sensor[2] = {
            Eigen::AngleAxisd(2.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix(),
            Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
        constexpr int kRates = 3;
        const double rates_hz[kRates] = {50.0, 100.0 / 3.0, 25.0};
        double f1[kRates] = {}, minF1[kRates] = {1, 1, 1}, count[kRates] = {};
        double typeOk[kRates] = {}, matched[kRates] = {};
        double f1AsRecorded = 0;
        int n = 0;
        for (const auto& e : fs::directory_iterator(folder)) {
            const std::string name = e.path().filename().string();
            if (name.size() < 7 || name.substr(name.size() - 7) != "_lb.txt") continue;
            const Recording rec = importRecording(e.path().string());
            for (const Channel& c : rec.channels) QCOMPARE(c.axisCount(), std::size_t(3));
            const auto base = detectSteps(rec, autoSettings());
            f1AsRecorded += evaluateSteps(base.steps, rec.truth).f1;
            for (const Eigen::Matrix3d& R : R_new_sensor) {
                checkSameStepsWhenRotated(rec, base, R);
                if (QTest::currentTestFailed()) return;
            }
            for (int k = 0; k < kRates; ++k) {
                const Recording slow = slower(rec, rates_hz[k]);
                const auto res = detectSteps(slow, autoSettings());
                QVERIFY(!res.resampled);  // processed at the unit's own rate
                // §7: no two steps given out overlap (autoMountingReplay gives none twice)
                for (std::size_t i = 1; i < res.steps.size(); ++i) {
                    const Step &a = res.steps[i - 1], &b = res.steps[i];
                    const double shared = std::min(a.end_s, b.end_s) - b.start_s;
                    const double shorter = std::min(a.end_s - a.start_s, b.end_s - b.start_s);
                    QVERIFY(shared <= StepSettings{}.overlapFraction * shorter + 1e-9);
                }
                QVERIFY(std::abs(res.rate_hz - rates_hz[k]) < 1e-6 * rates_hz[k]);
                const auto ev = evaluateSteps(res.steps, slow.truth);
                f1[k] += ev.f1;
                minF1[k] = std::min(minF1[k], ev.f1);
                count[k] += ev.countError_pct;
                typeOk[k] += ev.typeAccuracy * ev.matched;
                matched[k] += ev.matched;
            }
            ++n;
        }
        QCOMPARE(n, 19);
        f1AsRecorded /= n;
        for (int k = 0; k < kRates; ++k) {
            f1[k] /= n;
            count[k] /= n;
            qInfo(
                "IPOL at %.0f Hz: mean F1 %.4f (as recorded %.4f), min %.4f, mean count error "
                "%.2f %%, typed forward %.3f (%.0f mistyped)",
                rates_hz[k], f1[k], f1AsRecorded, minF1[k], count[k], typeOk[k] / matched[k],
                matched[k] - typeOk[k]);
        }
        // Measured (docs/validation.md, "Other units"): 0.975 at 50 Hz, 0.968-0.969 at 33 and
        // 25 Hz (a 0.5 s step is 12.5 samples at 25 Hz; the filters and windows are in hertz
        // and seconds). Typed forward 99.1 % at 25 Hz (98.7 % without autoMountingReplay), 94.9 %
        // before the frontal sign was time-aligned (walking_frame.hpp).
        for (int k = 0; k < kRates; ++k) {
            QVERIFY(f1[k] >= 0.96);
            QVERIFY(minF1[k] >= 0.89);
            QVERIFY(count[k] <= 3.0);
            QVERIFY(typeOk[k] / matched[k] >= 0.965);
        }
        QVERIFY(f1[0] >= f1AsRecorded - 0.005);
    }
    void oxfordAnyPhone_data() {
        QTest::addColumn<QString>("rel");
        QTest::newRow("Pixel_Jamie")
            << "oxford-step-counter/optimisation/data/Pixel_Jamie_Hard_NeckPouch_1";
        QTest::newRow("Samsung_Carmelo")
            << "oxford-step-counter/optimisation/data/Samsung_Carmelo_Hard_NeckPouch_1";
        QTest::newRow("user1_neckpouch")
            << "oxford-step-counter/validation/user1_neckpouch_1506422851785.csv";
        QTest::newRow("user1_armband")
            << "oxford-step-counter/validation/user1_armband_1506423438471.csv";
    }
    void oxfordAnyPhone() {
        // The Oxford walks as other phones would record them (the scoring set holds other
        // phones and walkers): the phone turned another way in its pouch (two fixed
        // rotations: the same steps), a slower accelerometer (50 and 25 Hz, averaged as a MEMS
        // part's output data rate), and a noisier, coarser one (white noise of 0.3 m/s² on
        // each axis, then 0.02 m/s² steps). Measured (docs/validation.md, "Other phones"): F1
        // within 0.0043 and the detected count within one step of the recording's own; asserted
        // within 0.01 and two steps.
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        QFETCH(QString, rel);
        const Recording rec = importRecording((fs::path(dir) / rel.toStdString()).string());
        const auto base = detectSteps(rec, autoSettings());
        const auto ev0 = evaluateSteps(base.steps, rec.truth);
        const Eigen::Matrix3d R_new_sensor[2] = {
            Eigen::AngleAxisd(2.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix(),
            Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()).toRotationMatrix()};
        for (const Eigen::Matrix3d& R : R_new_sensor) {
            checkSameStepsWhenRotated(rec, base, R);
            if (QTest::currentTestFailed()) return;
        }
        Recording noisy = rec;
        std::mt19937 gen(7);
        std::normal_distribution<double> noise(0.0, 0.3);
        for (auto& axis : noisy.find(ChannelKind::Acceleration)->axes)
            for (double& x : axis) x = std::round((x + noise(gen)) / 0.02) * 0.02;
        const std::pair<const char*, Recording> phones[3] = {
            {"50 Hz", slower(rec, 50.0)}, {"25 Hz", slower(rec, 25.0)}, {"noisy", noisy}};
        for (const auto& [name, other] : phones) {
            const auto ev = evaluateSteps(detectSteps(other, autoSettings()).steps, other.truth);
            qInfo(
                "%s, %s: detected %zu (as recorded %zu), count error %.2f %% (%.2f), F1 %.4f "
                "(%.4f)",
                qPrintable(rel), name, ev.nPred, ev0.nPred, ev.countError_pct, ev0.countError_pct,
                ev.f1, ev0.f1);
            QVERIFY(ev.f1 >= ev0.f1 - 0.01);
            QVERIFY(std::abs(double(ev.nPred) - double(ev0.nPred)) <= 2.0);
        }
    }
    void ipolWrongMountingIsFound() {
        // checkMounting on the 19 IPOL trials (the XSens on the lower back, x up, the walk
        // along −z's horizontal part): the reversed mountings ±z → +z and the sideways ±y are
        // mismatches, −z is not, and the learnt axis is nearest −z in every trial.
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        int n = 0;
        for (const auto& e :
             fs::directory_iterator(fs::path(dir) / "ipol-lowerback-gait" / "GaitData")) {
            const std::string name = e.path().filename().string();
            if (name.size() < 7 || name.substr(name.size() - 7) != "_lb.txt") continue;
            const Recording rec = importRecording(e.path().string());
            StepSettings s = autoSettings();
            for (Mounting m :
                 {Mounting::MinusZ, Mounting::PlusZ, Mounting::PlusY, Mounting::MinusY}) {
                s.mounting = m;
                const MountingCheck c = checkMounting(rec, s);
                QVERIFY2(c.checked, name.c_str());
                QCOMPARE(c.nearest, Mounting::MinusZ);
                QVERIFY2(c.mismatch == (m != Mounting::MinusZ), name.c_str());
                if (qEnvironmentVariableIsSet("PEDNAV_VERBOSE"))
                    qInfo("%s: mounting %s, %.1f deg from the walk's frontal axis", name.c_str(),
                          mountingName(m), c.angle_deg);
            }
            ++n;
        }
        QCOMPARE(n, 19);
    }
    void cliProcess() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const std::string in = (fs::path(dir) / "ipol-lowerback-gait/GaitData/1-1_lb.txt").string();
        const fs::path out = fs::temp_directory_path() / "pednav_test_process";
        fs::remove_all(out);
        const std::string cmd = "\"" + pednav::test::cliPath() + "\" process \"" + in +
                                "\" --out \"" + out.string() + "\" --mounting auto > /dev/null";
        QCOMPARE(std::system(cmd.c_str()), 0);
        QVERIFY(fs::exists(out / "steps.csv"));
        QVERIFY(fs::exists(out / "summary.json"));
        QFile f(QString::fromStdString((out / "summary.json").string()));
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QByteArray text = f.readAll();
        QVERIFY(text.contains("\"evaluation\""));
        QVERIFY(text.contains("\"distance_m\""));
        const std::string bad = "\"" + pednav::test::cliPath() + "\" process 2> /dev/null";
        QCOMPARE(WEXITSTATUS(std::system(bad.c_str())), 1);
        const std::string missing = "\"" + pednav::test::cliPath() +
                                    "\" process /no/such/file --out \"" + out.string() +
                                    "\" 2> /dev/null";
        QCOMPARE(WEXITSTATUS(std::system(missing.c_str())), 2);
        fs::remove_all(out);
    }
};

QTEST_APPLESS_MAIN(TestStepsReal)
#include "test_steps_real.moc"
