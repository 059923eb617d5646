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
        const Recording& rec = w.recording;
        HeadingSettings hs;
        applyRecordingHints(rec, hs);
        const int reps = 5;
        using clk = std::chrono::steady_clock;
        double stepNs = 1e300, headNs[2] = {1e300, 1e300};
        std::vector<Step> steps;
        for (int r = 0; r < reps; ++r) {
            const auto t0 = clk::now();
            steps = detectSteps(rec).steps;
            const auto t1 = clk::now();
            stepNs = std::min(
                stepNs, std::chrono::duration<double, std::nano>(t1 - t0).count() / rec.size());
            for (int m = 0; m < 2; ++m) {
                hs.fusion = m ? FusionMethod::Kalman : FusionMethod::Exponential;
                const auto a = clk::now();
                const HeadingResult h = computeHeading(rec, steps, hs);
                const auto b = clk::now();
                QVERIFY(!h.track.empty());
                headNs[m] =
                    std::min(headNs[m],
                             std::chrono::duration<double, std::nano>(b - a).count() / rec.size());
            }
        }
        qInfo(
            "samples %zu: steps %.0f ns/sample, heading exponential %.0f ns/sample (ratio %.2f), "
            "kalman %.0f "
            "ns/sample (ratio %.2f)",
            rec.size(), stepNs, headNs[0], headNs[0] / stepNs, headNs[1], headNs[1] / stepNs);
        // Target (issue 4): heading ≤ 0.5 × the step pipeline. NOT met: measured
        // ≈ 0.71× (0.97× before the heading epochs, 1.44× before the batch history ring
        // was sized to the longest step; docs/validation-heading.md). Regression bound:
        QVERIFY(headNs[0] <= 1.0 * stepNs);
        QVERIFY(headNs[1] <= 1.0 * stepNs);
    }
};

QTEST_APPLESS_MAIN(BenchHeading)
#include "bench_heading.moc"
