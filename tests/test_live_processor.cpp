// Live processing of link samples (issue 7, core/include/pednav/core/live.hpp) on simulated
// walks with known truth: the live steps and trajectory equal the batch pipeline's on a clean
// stream, whatever the chunking; gaps, clock jumps, jitter and bad samples are handled and
// counted; memory stays flat over a 30-minute stream.
#include <QtTest>

#include <cmath>
#include <random>
#include <tuple>

#include "pednav/core/evaluation.hpp"
#include "pednav/core/live.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/walking_frame.hpp"
#include "test_support.hpp"

using namespace pednav;
using namespace pednav::sim;

namespace {
using test::kDeg;

std::vector<LinkSample> toLink(const Recording& rec, double timeOffset_s = 0.0) {
    std::vector<LinkSample> out = linkSamplesOf(rec);
    for (LinkSample& s : out) s.hostTime_s = s.deviceTime_s += timeOffset_s;
    return out;
}

/// The settings the batch pipeline uses for `rec` (its hints applied), without applying
/// them a second time.
PipelineSettings batchSettings(const Recording& rec) {
    PipelineSettings s = effectiveSettings(rec, PipelineSettings{});
    s.mountingFromRecording = false;
    s.useRecordingHints = false;
    return s;
}

SimulatedWalk walk(const std::string& name, std::uint64_t seed = 1) {
    return simulate(scenario(name, seed));
}

/// |azimuth − the walker's true azimuth| at the walk's time t (its track is at 100 Hz) [°].
double azimuthError_deg(const SimulatedWalk& w, double t, double azimuth_deg) {
    const auto k = std::min(w.track.size() - 1, static_cast<std::size_t>(std::lround(t * 100.0)));
    return std::abs(std::remainder(azimuth_deg - w.track[k].azimuth_deg, 360.0));
}

}  // namespace

class TestLiveProcessor : public QObject {
    Q_OBJECT
  private slots:
    void cleanStreamEqualsBatch_data() {
        QTest::addColumn<QString>("name");
        QTest::addColumn<int>("chunk");
        QTest::newRow("parking-loop, one by one") << "parking-loop" << 1;
        QTest::newRow("parking-loop, chunks of 37") << "parking-loop" << 37;
        QTest::newRow("mixed, chunks of 5") << "mixed" << 5;
    }
    void cleanStreamEqualsBatch() {
        QFETCH(QString, name);
        QFETCH(int, chunk);
        const SimulatedWalk w = walk(name.toStdString());
        const Recording& rec = w.recording;
        const PipelineSettings ps = batchSettings(rec);
        const ProcessResult batch = runPipeline(rec, ps);

        LiveSettings ls;
        ls.pipeline = ps;
        LiveProcessor live(ls);
        const auto samples = toLink(rec);
        for (std::size_t i = 0; i < samples.size(); i += std::size_t(chunk)) {
            std::vector<LinkSample> b(
                samples.begin() + std::ptrdiff_t(i),
                samples.begin() + std::ptrdiff_t(std::min(samples.size(), i + chunk)));
            live.push(b);
        }
        live.flush();

        QCOMPARE(live.stats().samplesIn, std::uint64_t(samples.size()));
        QCOMPARE(live.stats().processed, std::uint64_t(samples.size()));
        QCOMPARE(live.stats().gaps, std::uint64_t(0));
        QVERIFY(std::abs(live.stats().deviceRate_hz - rec.meanRate_hz()) < 1e-6);
        // Same steps as the batch pipeline (the grid is the input clock).
        QCOMPARE(live.poses().size(), batch.steps.size());
        for (std::size_t i = 0; i < batch.steps.size(); ++i) {
            QVERIFY(std::abs(live.poses()[i].start_s - batch.steps[i].start_s) < 1e-6);
            QCOMPARE(live.poses()[i].type, batch.steps[i].type);
        }
        QVERIFY(std::abs(live.distance_m() - batch.distance_m) < 1e-6);
        // Same poses as computeHeading over the batch steps with the heading's frontal
        // axis (runPipeline hands it the detector's final walking-frame axis, which a
        // live stream cannot know in advance: ~0.03° apart on this walk).
        HeadingSettings hs = ps.heading;
        hs.frontal_sensor = mountingAxis_sensor(ps.steps.mounting);
        const HeadingResult hr = computeHeading(rec, batch.steps, hs);
        QCOMPARE(live.poses().size(), hr.steps.size());
        for (std::size_t i = 0; i < hr.steps.size(); ++i)
            for (int s = 0; s < kAzimuthSources; ++s) {
                const double a = live.poses()[i].azimuth_deg[s], b = hr.steps[i].azimuth_deg[s];
                QVERIFY2(
                    (std::isnan(a) && std::isnan(b)) ||
                        std::abs(std::remainder(a - b, 360.0)) < 1e-6,
                    qPrintable(QString("step %1 source %2: %3 vs %4").arg(i).arg(s).arg(a).arg(b)));
            }
        for (int s = 0; s < kAzimuthSources; ++s) {
            const TrackXY& a = live.trajectories()[s];
            QCOMPARE(a.size(), batch.trajectories[s].size());
            QVERIFY2(std::abs(a.east_m.back() - hr.end_east_m[s]) < 1e-6 &&
                         std::abs(a.north_m.back() - hr.end_north_m[s]) < 1e-6,
                     qPrintable(QString("source %1: live (%2, %3) batch (%4, %5)")
                                    .arg(s)
                                    .arg(a.east_m.back())
                                    .arg(a.north_m.back())
                                    .arg(hr.end_east_m[s])
                                    .arg(hr.end_north_m[s])));
        }
        // The window holds the last 60 s of traces, in step with the batch ones.
        const LiveTraces& tr = live.traces();
        QVERIFY(tr.size() > 0);
        QVERIFY(tr.time_s.back() - tr.time_s.front() <= ls.window_s * 4.0 / 3.0 + 1.0);
        const std::size_t off = batch.time_s.size() - tr.size();
        for (std::size_t i = 0; i < tr.size(); i += 97) {
            QVERIFY(std::abs(tr.time_s[i] - batch.time_s[off + i]) < 1e-9);
            QVERIFY(std::abs(tr.vertical_ms2[i] - batch.vertical_ms2[off + i]) < 1e-9);
        }
        std::size_t compared = 0;
        for (const TrackPoint& p : hr.track) {
            const auto it = std::lower_bound(tr.time_s.begin(), tr.time_s.end(), p.time_s - 1e-9);
            if (it == tr.time_s.end() || std::abs(*it - p.time_s) > 1e-9) continue;
            const std::size_t i = std::size_t(it - tr.time_s.begin());
            for (int s = 0; s < kAzimuthSources; ++s) {
                const double a = s == 0   ? tr.fused_deg[i]
                                 : s == 1 ? tr.compass_deg[i]
                                          : tr.gyro_deg[i];
                // Before the reference period ends the live traces are NaN, as the review's.
                if (!std::isfinite(p.azimuth_deg[s]) || std::isnan(tr.fused_deg[i])) continue;
                QVERIFY2(std::abs(std::remainder(a - p.azimuth_deg[s], 360.0)) < 1e-6,
                         qPrintable(QString("t %1 source %2: %3 vs %4")
                                        .arg(p.time_s)
                                        .arg(s)
                                        .arg(a)
                                        .arg(p.azimuth_deg[s])));
                ++compared;
            }
        }
        QVERIFY(compared > 1000);
        // Steps kept for the plots: those that end in the window.
        for (const Step& s : live.steps()) QVERIFY(s.end_s >= tr.time_s.front());
    }

    void disturbancesAreFlagged() {
        const SimulatedWalk w = walk("parking-loop", 2);
        QVERIFY(!w.disturbances.empty());
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        ls.window_s = 1e6;  // keep everything to compare with the truth
        LiveProcessor live(ls);
        live.push(toLink(w.recording));
        live.flush();
        const auto flagged = live.disturbedIntervals();
        QVERIFY(!flagged.empty());
        // Every true disturbance overlaps a flagged interval.
        for (const TimeInterval& d : w.disturbances) {
            bool hit = false;
            for (const FlagInterval& f : flagged)
                hit = hit || (f.start_s <= d.end_s && f.end_s >= d.start_s);
            QVERIFY2(hit, qPrintable(QString("disturbance at %1 s not flagged").arg(d.start_s)));
        }
        QVERIFY(live.referenceNorm() > 0.0);
        QVERIFY(live.hasCompass() && live.hasGyro());
    }

    void shortGapIsBridged() {
        const SimulatedWalk w = walk("parking-loop");
        const auto all = toLink(w.recording);
        std::vector<LinkSample> s;
        const double t0 = 30.0, t1 = 30.3;  // 0.3 s of lost lines mid-walk
        for (const auto& x : all)
            if (x.deviceTime_s < t0 || x.deviceTime_s >= t1) s.push_back(x);
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        ls.window_s = 1e6;  // keep the gap in the window
        LiveProcessor live(ls);
        live.push(s);
        live.flush();
        QCOMPARE(live.stats().gaps, std::uint64_t(1));
        QCOMPARE(live.stats().restarts, std::uint64_t(0));
        QCOMPARE(live.stats().processed, std::uint64_t(all.size()));  // the grid bridges it
        QCOMPARE(live.gaps().size(), std::size_t(1));                 // and shows where
        QVERIFY(std::abs(live.gaps()[0].start_s - (t0 - 0.01)) < 0.011);
        QVERIFY(std::abs(live.gaps()[0].end_s - t1) < 0.011);
        QCOMPARE(live.gaps()[0].label, std::string("gap"));
        const double nTrue = double(w.recording.truth.steps.size());
        QVERIFY2(std::abs(double(live.poses().size()) - nTrue) <= 3.0,
                 qPrintable(QString("%1 steps for %2 true").arg(live.poses().size()).arg(nTrue)));
    }

    void longSilenceRestartsAndTrackContinues() {
        const SimulatedWalk w = walk("parking-loop");
        const auto all = toLink(w.recording);
        std::vector<LinkSample> before, after;
        for (const auto& x : all) (x.deviceTime_s < 40.0 ? before : after).push_back(x);
        for (auto& x : after) x.deviceTime_s += 5.0;  // 5 s of silence
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        live.push(before);
        const std::size_t stepsBefore = live.poses().size();
        live.push(after.front());  // ends the first segment
        QCOMPARE(live.stats().restarts, std::uint64_t(1));
        const TrackXY& fused = live.trajectories()[0];
        const double e = fused.east_m.back(), n = fused.north_m.back();
        QVERIFY(live.poses().size() >= stepsBefore);
        std::vector<LinkSample> rest(after.begin() + 1, after.end());
        live.push(rest);
        live.flush();
        // New steps were found after the restart and the track starts where it stopped:
        // the first new step is one step length from the old end, not from the origin.
        QVERIFY(live.poses().size() > stepsBefore + 20);
        bool found = false;
        for (std::size_t i = 1; i < fused.size(); ++i) {
            if (fused.east_m[i - 1] == e && fused.north_m[i - 1] == n) {
                const double d = std::hypot(fused.east_m[i] - e, fused.north_m[i] - n);
                QVERIFY2(d < 1.5, qPrintable(QString("jump of %1 m after the restart").arg(d)));
                found = true;
                break;
            }
        }
        QVERIFY(found);
    }

    void shortSilenceKeepsTheHeading() {
        // The link goes silent for 3 s in the middle of the walk (LiveSettings::headingBridge_s
        // 10 s): the segment restarts, but the heading goes on with its azimuth and bias, where
        // a new reference period would find no still second in a walk.
        const SimulatedWalk w = walk("parking-loop");
        const double cut = 40.0, silence = 3.0;
        std::vector<LinkSample> link = toLink(w.recording);
        for (auto& x : link)
            if (x.deviceTime_s >= cut) x.deviceTime_s += silence;
        const auto run = [&](double bridge) {
            LiveSettings ls;
            ls.pipeline = batchSettings(w.recording);
            ls.window_s = 1e4;  // the whole walk in the traces
            ls.headingBridge_s = bridge;
            LiveProcessor live(ls);
            live.push(link);
            live.flush();
            const auto restarts = live.stats().restarts;
            // After the silence: seconds until the fused azimuth is back, and its median
            // error against the walker's azimuth over the next 20 s.
            const LiveTraces& tr = live.traces();
            double back = NAN;
            std::vector<double> err;
            for (std::size_t i = 0; i < tr.size(); ++i) {
                const double t = tr.time_s[i] - silence;  // the walk's own time
                if (t < cut) continue;
                if (std::isnan(back) && std::isfinite(tr.fused_deg[i])) back = t - cut;
                if (t > cut + 20.0 || !std::isfinite(tr.fused_deg[i])) continue;
                err.push_back(azimuthError_deg(w, t, tr.fused_deg[i]));
            }
            const double medianErr = test::median(err);  // NaN when empty
            qInfo(
                "headingBridge_s %.0f: fused azimuth back %.2f s after the silence, median "
                "error %.2f deg over the next 20 s",
                bridge, back, medianErr);
            return std::make_tuple(restarts, back, medianErr);
        };
        const auto [restartsKept, backKept, errKept] = run(10.0);
        const auto [restartsNew, backNew, errNew] = run(0.0);
        QCOMPARE(restartsKept, std::uint64_t(1));
        QCOMPARE(restartsNew, std::uint64_t(1));
        QVERIFY(backKept < 0.05);  // the first grid sample
        QVERIFY(errKept < 3.0);
        QVERIFY(backNew > 4.0);  // a new reference period: the search, then motion
        QVERIFY(errNew > errKept);
        // The traces stay continuous across a kept heading: a silence after the loop's
        // fourth turn, when the fused trace reads 360° (unwrapped), goes on at 360°, not 0°.
        std::vector<LinkSample> late;
        for (const auto& x : toLink(w.recording))
            if (x.deviceTime_s < 224.5 || x.deviceTime_s >= 226.0) late.push_back(x);
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        ls.window_s = 1e4;
        LiveProcessor live(ls);
        live.push(late);
        live.flush();
        QCOMPARE(live.stats().restarts, std::uint64_t(1));
        QVERIFY(!live.gaps().empty());
        QCOMPARE(live.gaps().back().label, std::string("restart_heading_kept"));  // the band's
        const LiveTraces& tr = live.traces();
        QVERIFY(tr.time_s.back() > 226.0 && tr.fused_deg.back() > 300.0);
        for (std::size_t i = 1; i < tr.size(); ++i)
            if (std::isfinite(tr.fused_deg[i]) && std::isfinite(tr.fused_deg[i - 1]))
                QVERIFY2(std::abs(tr.fused_deg[i] - tr.fused_deg[i - 1]) < 90.0,
                         qPrintable(QString("fused steps at %1 s").arg(tr.time_s[i])));
    }

    void silenceOverATurnIsCorrectedByTheCompass() {
        // The link loses the 3 s in which the walker turns by 90° (87-90 s of the loop, a
        // clean field there). The kept heading holds the old azimuth; the silence's turn
        // variance (HeadingSettings::bridgeTurnSigma_deg) lets the next clean compass
        // correct it, without taking the difference for bias; the traces stay continuous.
        const SimulatedWalk w = walk("parking-loop");
        std::vector<LinkSample> before, soon, rest;
        for (const auto& x : toLink(w.recording)) {
            if (x.deviceTime_s < 87.0)
                before.push_back(x);
            else if (x.deviceTime_s >= 90.0)
                (x.deviceTime_s < 93.0 ? soon : rest).push_back(x);
        }
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        ls.window_s = 1e4;
        LiveProcessor live(ls);
        live.push(before);
        const double biasBefore = live.headingSample()->fusion.bias_rps;
        live.push(soon);
        // The updates within 3 s of the silence moved the azimuth, not the bias.
        const double biasAfter = live.headingSample()->fusion.bias_rps;
        live.push(rest);
        live.flush();
        QCOMPARE(live.stats().restarts, std::uint64_t(1));
        const LiveTraces& tr = live.traces();
        double corrected = NAN, worstStep = 0.0, prev = NAN;
        for (std::size_t i = 0; i < tr.size(); ++i) {
            const double t = tr.time_s[i], f = tr.fused_deg[i];
            if (std::isfinite(prev) && std::isfinite(f))
                worstStep = std::max(worstStep, std::abs(f - prev));
            prev = f;
            if (t < 90.0 || !std::isnan(corrected) || !std::isfinite(f)) continue;
            if (azimuthError_deg(w, t, f) < 5.0) corrected = t - 90.0;
        }
        qInfo(
            "silence over a 90 deg turn: fused within 5 deg of the truth %.1f s after it, "
            "largest step between samples %.1f deg, bias %.3f -> %.3f deg/s over it",
            corrected, worstStep, biasBefore / kDeg, biasAfter / kDeg);
        QVERIFY(corrected < 10.0);
        QVERIFY(worstStep < 90.0);  // the correction (70 % of 90°), not a 360° wrap
        QVERIFY(std::abs(biasAfter - biasBefore) / kDeg < 0.02);
    }

    void deviceClockRestartContinuesTheSession() {
        // The unit resets (unplugged, powered again): its clock starts over at 0.
        const SimulatedWalk w = walk("parking-loop");
        auto first = toLink(w.recording, 1000.0);  // a unit that had run for a while
        auto second = toLink(w.recording);
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        live.push(first);
        const double lastBefore = live.traces().time_s.back();
        const std::size_t stepsBefore = live.poses().size();
        live.push(second);
        live.flush();
        QCOMPARE(live.stats().restarts, std::uint64_t(1));
        const LiveTraces& tr = live.traces();
        QVERIFY(std::is_sorted(tr.time_s.begin(), tr.time_s.end()));
        QVERIFY(tr.time_s.back() > lastBefore);
        QVERIFY2(tr.time_s.back() - tr.time_s.front() <= ls.window_s * 4.0 / 3.0 + 1.0,
                 "the window is trimmed after the restart");
        QVERIFY(live.poses().size() > stepsBefore + stepsBefore / 2);
        for (std::size_t i = 1; i < live.poses().size(); ++i)
            QVERIFY(live.poses()[i].start_s >= live.poses()[i - 1].start_s);
        for (std::size_t i = 1; i < live.steps().size(); ++i)
            QVERIFY(live.steps()[i].start_s >= live.steps()[i - 1].start_s);
    }

    void slowMagnetometerIsHeld() {
        // The field in one frame out of four (a 25 Hz magnetometer beside 100 Hz inertial
        // sensors): the compass still runs, as with the field in every frame.
        const SimulatedWalk w = walk("parking-loop");
        auto s = toLink(w.recording);
        for (std::size_t i = 0; i < s.size(); ++i)
            if (i % 4)
                for (std::size_t k = kMagX; k <= kMagZ; ++k) s[i].values[k] = NAN;
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls), every(ls);
        live.push(s);
        every.push(toLink(w.recording));
        live.flush();
        every.flush();
        QVERIFY(live.hasCompass());
        const LiveTraces& a = live.traces();
        const LiveTraces& b = every.traces();
        QCOMPARE(a.size(), b.size());
        std::size_t finite = 0;
        double worst = 0.0;
        for (std::size_t i = 0; i < a.size(); ++i) {
            if (!std::isfinite(a.compass_deg[i]) || !std::isfinite(b.compass_deg[i])) continue;
            ++finite;
            worst =
                std::max(worst, std::abs(std::remainder(a.fused_deg[i] - b.fused_deg[i], 360.0)));
        }
        QVERIFY(finite > a.size() / 2);
        QVERIFY2(worst < 5.0, qPrintable(QString("fused differs by up to %1°").arg(worst)));
        // Without the hold the field is missing in three frames out of four, and with it
        // the compass of most grid samples.
        LiveSettings noHold = ls;
        noHold.magHold_s = 0.0;
        LiveProcessor none(noHold);
        none.push(s);
        none.flush();
        const auto finiteCompass = [](const LiveTraces& t) {
            return std::size_t(std::count_if(t.compass_deg.begin(), t.compass_deg.end(),
                                             [](double v) { return std::isfinite(v); }));
        };
        QVERIFY2(finiteCompass(none.traces()) < finite / 2,
                 qPrintable(QString("%1 compass samples without the hold, %2 with it")
                                .arg(finiteCompass(none.traces()))
                                .arg(finite)));
    }

    void badSamplesAreCountedNotProcessed() {
        const SimulatedWalk w = walk("parking-loop");
        auto s = toLink(w.recording);
        s.resize(2000);
        std::vector<LinkSample> in;
        for (std::size_t i = 0; i < s.size(); ++i) {
            in.push_back(s[i]);
            if (i == 500) {
                LinkSample bad = s[i];
                bad.values[kAccY] = NAN;
                in.push_back(bad);  // rejected
            }
            if (i == 700) in.push_back(s[i - 3]);  // late duplicate: out of order
        }
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        live.push(in);
        QCOMPARE(live.stats().rejected, std::uint64_t(1));
        QCOMPARE(live.stats().outOfOrder, std::uint64_t(1));
        QCOMPARE(live.stats().processed, std::uint64_t(2000));
        for (double v : live.traces().vertical_ms2) QVERIFY(std::isfinite(v));
    }

    void jitteredArrivalTimes() {
        // `raw` without a device rate: the time is the host's arrival time, with jitter.
        const SimulatedWalk w = walk("parking-loop");
        auto s = toLink(w.recording);
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> jitter(-0.003, 0.003);
        for (auto& x : s) x.deviceTime_s += jitter(rng);
        // Jitter can reorder neighbours by at most 6 ms < 10 ms: still increasing.
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        live.push(s);
        live.flush();
        QVERIFY2(std::abs(live.stats().deviceRate_hz - 100.0) < 15.0,
                 qPrintable(QString::number(live.stats().deviceRate_hz)));
        QVERIFY(live.stats().processingRate_hz >= 25.0 && live.stats().processingRate_hz <= 400.0);
        const StepEvaluation e = evaluateSteps(
            [&] {
                std::vector<Step> v;
                for (const StepPose& p : live.poses()) {
                    Step st;
                    st.start_s = p.start_s;
                    st.end_s = p.end_s;
                    st.type = p.type;
                    v.push_back(st);
                }
                return v;
            }(),
            w.recording.truth);
        QVERIFY2(e.f1 > 0.97, qPrintable(QString("F1 %1").arg(e.f1)));
    }

    void highRateIsProcessedAtTheProcessingRate() {
        ScenarioSettings sc = scenario("parking-loop", 3);
        sc.rate_hz = 1000.0;  // above the detector's 400 Hz
        const SimulatedWalk w = simulate(sc);
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        live.push(toLink(w.recording));
        live.flush();
        QVERIFY(std::abs(live.stats().deviceRate_hz - 1000.0) < 1.0);
        QCOMPARE(live.stats().processingRate_hz, ls.pipeline.steps.processingRate_hz);
        const double nTrue = double(w.recording.truth.steps.size());
        QVERIFY2(std::abs(double(live.poses().size()) - nTrue) <= 0.02 * nTrue + 1,
                 qPrintable(QString("%1 steps for %2").arg(live.poses().size()).arg(nTrue)));
    }

    void memoryIsFlatOverThirtyMinutes() {
        const SimulatedWalk w = walk("parking-loop");
        const double span = w.recording.duration_s() + 0.01;
        LiveSettings ls;
        ls.pipeline = batchSettings(w.recording);
        LiveProcessor live(ls);
        std::size_t maxRows = 0, maxCap = 0, maxSteps = 0, capAt10 = 0;
        const int reps = int(std::ceil(1800.0 / span));
        for (int r = 0; r < reps; ++r) {
            auto chunk = toLink(w.recording, r * span);
            live.push(chunk);
            maxRows = std::max(maxRows, live.traces().size());
            maxCap = std::max(maxCap, live.traces().time_s.capacity());
            maxSteps = std::max(maxSteps, live.steps().size());
            if (r == reps / 3) capAt10 = maxCap;
        }
        live.flush();
        QVERIFY(live.stats().lastDeviceTime_s >= 1800.0);
        const double rate = live.stats().processingRate_hz;
        QVERIFY2(double(maxRows) <= ls.window_s * rate * 4.0 / 3.0 + 130.0,
                 qPrintable(QString("%1 rows").arg(maxRows)));
        QCOMPARE(maxCap, capAt10);            // no growth after the first ten minutes
        QVERIFY(maxSteps < 300);              // steps of one minute
        QVERIFY(live.poses().size() > 2000);  // the session's steps are all there
        QCOMPARE(live.stats().restarts, std::uint64_t(0));
    }

    void autoMountingFindsTheFrontalAxis() {
        // The unit worn with +y forward, mounting left to Auto: once learnt, the live
        // azimuths are those of the body, as with the mounting given.
        ScenarioSettings sc = scenario("parking-loop", 4);
        sc.mountingYaw_deg = 90.0;
        const SimulatedWalk w = simulate(sc);
        PipelineSettings known = batchSettings(w.recording);
        known.steps.mounting = Mounting::PlusY;
        PipelineSettings autoM = known;
        autoM.steps.mounting = Mounting::Auto;
        LiveSettings a, b;
        a.pipeline = known;
        b.pipeline = autoM;
        LiveProcessor withKnown(a), withAuto(b);
        const auto s = toLink(w.recording);
        withKnown.push(s);
        withAuto.push(s);
        const auto& ta = withKnown.traces();
        const auto& tb = withAuto.traces();
        QCOMPARE(ta.size(), tb.size());
        double worst = 0.0;
        for (std::size_t i = 0; i < ta.size(); ++i)
            if (std::isfinite(ta.fused_deg[i]) && std::isfinite(tb.fused_deg[i]))
                worst = std::max(
                    worst, std::abs(std::remainder(ta.fused_deg[i] - tb.fused_deg[i], 360.0)));
        QVERIFY2(worst < 5.0, qPrintable(QString("azimuths differ by up to %1°").arg(worst)));
    }

    void invalidSettingsAreRefused() {
        LiveSettings s;
        s.window_s = 0.0;
        QVERIFY_EXCEPTION_THROWN(LiveProcessor{s}, std::invalid_argument);
        LiveSettings g;
        g.restartGap_s = 0.01;  // below the gap threshold
        QVERIFY_EXCEPTION_THROWN(LiveProcessor{g}, std::invalid_argument);
        LiveProcessor ok;
        QVERIFY_EXCEPTION_THROWN(ok.setSettings(s), std::invalid_argument);
        QCOMPARE(ok.settings().window_s, 60.0);  // unchanged
    }
};

QTEST_GUILESS_MAIN(TestLiveProcessor)
#include "test_live_processor.moc"
