// Throughput of the whole step pipeline in batch (one core). Reports samples/s;
// no wall-clock assertion (docs/validation.md).
#include <QtTest>

#include <chrono>

#include "pednav/core/sim.hpp"
#include "pednav/core/steps.hpp"

using namespace pednav;

class BenchSteps : public QObject {
    Q_OBJECT
  private slots:
    void throughput() {
        const auto walk = sim::simulate(sim::scenario("parking-loop", 1));
        const Recording& rec = walk.recording;
        const StepInputReader input(rec);  // acceleration and the gyro (the turn of each step)
        StepSettings s;
        s.mounting = Mounting::Auto;
        std::size_t samples = 0, steps = 0;
        const auto t0 = std::chrono::steady_clock::now();
        for (int rep = 0; rep < 20; ++rep) {
            StepDetector det(rec.meanRate_hz(), s);
            for (std::size_t i = 0; i < rec.size(); ++i) input.push(det, rec.time_s[i], i);
            det.flush();
            steps += det.takeSteps().size();
            samples += rec.size();
        }
        const double sec =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        qInfo("step pipeline: %zu samples in %.3f s = %.2f million samples/s (%zu steps)", samples,
              sec, samples / sec / 1e6, steps);
        QVERIFY(steps > 0);
    }
};

QTEST_APPLESS_MAIN(BenchSteps)
#include "bench_steps.moc"
