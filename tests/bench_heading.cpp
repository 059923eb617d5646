// Cost of the heading (disturbance tests + fusion + trajectory) per sample,
// against the step pipeline on the same simulated walk (target: ≤ 50 % extra).
#include <QtTest>

#include <chrono>

#include "pednav/core/heading.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/steps.hpp"

using namespace pednav;

class BenchHeading : public QObject {
    Q_OBJECT
  private slots:
    void perSample() {
        const auto sc = sim::scenario("parking-loop", 1);
        const sim::SimulatedWalk w = sim::simulate(sc);
        Recording bare = w.recording;  // the same walk without ground truth: nothing to score
        bare.truth = {};
        HeadingSettings hs;
        applyRecordingHints(w.recording, hs);
        using clk = std::chrono::steady_clock;
        auto nsPerSample = [](clk::time_point a, clk::time_point b, std::size_t n) {
            return std::chrono::duration<double, std::nano>(b - a).count() / double(n);
        };
        // Best of 5 of the step pipeline and of both filters, all on the same recording
        // (each one's samples warm in the cache alike).
        struct Costs {
            double steps = 1e300, heading[2] = {1e300, 1e300};
        };
        auto measure = [&](const Recording& rec) {
            Costs c;
            std::vector<Step> steps;
            for (int r = 0; r < 5; ++r) {
                const auto t0 = clk::now();
                steps = detectSteps(rec).steps;
                c.steps = std::min(c.steps, nsPerSample(t0, clk::now(), rec.size()));
                for (int m = 0; m < 2; ++m) {
                    hs.fusion = m ? FusionMethod::Kalman : FusionMethod::Exponential;
                    const auto a = clk::now();
                    const HeadingResult h = computeHeading(rec, steps, hs);
                    c.heading[m] = std::min(c.heading[m], nsPerSample(a, clk::now(), rec.size()));
                    if (h.track.empty()) c.heading[m] = NAN;
                }
            }
            return c;
        };
        const Costs scored = measure(w.recording), plain = measure(bare);
        qInfo(
            "samples %zu, with ground truth scored: steps %.0f ns/sample, heading exponential "
            "%.0f ns/sample (ratio %.2f), kalman %.0f ns/sample (ratio %.2f)",
            w.recording.size(), scored.steps, scored.heading[0], scored.heading[0] / scored.steps,
            scored.heading[1], scored.heading[1] / scored.steps);
        qInfo(
            "without ground truth (the target's measure: tests + fusion + trajectory, nothing "
            "to score): steps %.0f ns/sample, heading exponential %.0f ns/sample (ratio %.2f), "
            "kalman %.0f ns/sample (ratio %.2f)",
            plain.steps, plain.heading[0], plain.heading[0] / plain.steps, plain.heading[1],
            plain.heading[1] / plain.steps);
        // Target (issue 4): heading ≤ 0.5 × the step pipeline. Measured 0.47-0.48× without
        // ground truth, 0.51-0.53× with it scored (0.51-0.53× / 0.54-0.57× before the fifth
        // session's epoch pass; 0.97× before the heading epochs, 1.44× before the batch
        // history ring was sized to the longest step; docs/validation-heading.md). A
        // wall-clock figure on a shared machine: reported, warned about, not asserted.
        for (double h : plain.heading)
            if (h > 0.5 * plain.steps) QWARN("heading above 0.5 x the step pipeline on this run");
        // Regression bound:
        for (const Costs& c : {scored, plain})
            for (double h : c.heading) QVERIFY(h <= 1.0 * c.steps);
    }
};

QTEST_APPLESS_MAIN(BenchHeading)
#include "bench_heading.moc"
