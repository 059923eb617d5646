// Benchmark of the live processing and the live window (issue 7, docs/protocol.md
// §Performance): cost per sample of LiveProcessor (steps + heading + rolling traces), the live
// window fed at 1,000 frames/s through a mock port (process CPU, latency from a frame's arrival
// to its sample in the live buffer), and a 30-minute 100 Hz stream run faster through the live
// window with flat memory. Prints figures; asserts only what does not depend on the machine's
// speed (every sample arrives, memory does not grow with the stream).
#include <QtTest>

#include <algorithm>
#include <cmath>

#include "bench_support.hpp"
#include "live_test_support.hpp"
#include "live_window.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/live.hpp"
#include "pednav/core/sim.hpp"
#include "test_support.hpp"

using namespace pednav;
using pednav::test::cpuSeconds;
using pednav::test::Quantiles;
using pednav::test::rssKiB;
using pednav::test::wallSeconds;
using namespace pednav::app;

namespace {

/// The walk as link samples, the device time shifted by `offset_s` and rescaled by `dtScale`.
std::vector<LinkSample> walkSamples(const Recording& rec, double offset_s = 0.0,
                                    double dtScale = 1.0) {
    std::vector<LinkSample> out = linkSamplesOf(rec);
    for (LinkSample& s : out)
        s.deviceTime_s = offset_s + (s.deviceTime_s - rec.time_s.front()) * dtScale;
    return out;
}

Recording parkingLoop() {
    return importNative(test::sourceDir() + "/samples/parking-loop/recording.csv");
}

}  // namespace

class BenchLive : public QObject {
    Q_OBJECT
  private slots:
    void processorCostPerSample() {
        const Recording rec = parkingLoop();
        const auto samples = walkSamples(rec);
        LiveProcessor live;
        const int reps = 20;
        const double c0 = cpuSeconds();
        for (int r = 0; r < reps; ++r) {
            live.reset();
            for (const auto& s : samples) live.push(s);
            live.flush();
        }
        const double cpu = cpuSeconds() - c0;
        const double perSample = cpu / double(reps * samples.size());
        QVERIFY(live.poses().size() > 100);
        qInfo(
            "LiveProcessor (steps + heading + traces), %zu samples x %d: %.2f us/sample, "
            "%.2f M samples/s; at 1000 frames/s: %.2f %% of one core",
            samples.size(), reps, 1e6 * perSample, 1e-6 / perSample, 100.0 * 1000.0 * perSample);
    }

    /// The live window at 1,000 frames/s for 10 s: everything a live session runs (decoder on
    /// the link thread, LiveProcessor, plot refreshes at 10 Hz, status) against the wall clock.
    void liveWindowAtThousandFramesPerSecond() {
        LiveWindow lw;
        lw.show();
        const auto state = test::connectToMock(lw);
        QVERIFY(state);
        // A unit sampling at 1 kHz (simulated parking loop): 17x the PNS maximum.
        sim::ScenarioSettings sc = sim::scenario("parking-loop", 1);
        sc.rate_hz = 1000.0;
        const Recording rec = sim::simulate(sc).recording;
        const auto samples = walkSamples(rec);
        auto enc = makeEncoder({"pns-ascii", {}, {}});
        std::vector<double> latencies;
        connect(&lw, &LiveWindow::samplesProcessed, this,
                [&](int) { latencies.push_back(lw.latency().last_ms); });
        const double seconds = 10.0, rate = 1000.0;
        const double c0 = cpuSeconds(), w0 = wallSeconds();
        std::size_t sent = 0;
        while (wallSeconds() - w0 < seconds && sent < samples.size()) {
            std::string chunk;
            const std::size_t due =
                std::min(samples.size(), std::size_t((wallSeconds() - w0) * rate));
            for (; sent < due; ++sent) enc->encode(samples[sent], chunk);
            test::injectBytes(*state, QByteArray(chunk.data(), int(chunk.size())));
            QTest::qWait(5);
        }
        QTRY_COMPARE_WITH_TIMEOUT(lw.processor().stats().samplesIn, std::uint64_t(sent), 20000);
        const double cpu = cpuSeconds() - c0, wall = wallSeconds() - w0;
        QVERIFY(!latencies.empty());
        const Quantiles pct(latencies);
        qInfo(
            "live window, pns-ascii at %.0f frames/s for %.1f s: process CPU %.1f %% of one "
            "core (encoder and test loop included); arrival -> live buffer latency (first "
            "frame of each batch) median %.1f ms, p99 %.1f ms, max %.1f ms; %zu steps",
            double(sent) / wall, wall, 100.0 * cpu / wall, pct(0.5), pct(0.99), pct.max(),
            lw.processor().poses().size());
        lw.disconnectLink();
    }

    /// 30 minutes at 100 Hz through the live window, as fast as it goes: memory stays flat.
    void thirtyMinutesFlatMemory() {
        LiveWindow lw;
        lw.show();
        const auto state = test::connectToMock(lw);
        QVERIFY(state);
        const Recording rec = parkingLoop();
        auto enc = makeEncoder({"pns-ascii", {}, {}});
        // The 50 Hz walk resampled by index to 100 Hz, repeated for 30 minutes.
        const double span = double(rec.size()) * 0.01 + 0.01;
        const int reps = int(std::ceil(1800.0 / span));
        long rss10 = 0;
        std::uint64_t total = 0;
        const double w0 = wallSeconds();
        for (int r = 0; r < reps; ++r) {
            const auto samples = walkSamples(rec, r * span, 0.5);
            for (std::size_t i = 0; i < samples.size(); i += 2000) {
                std::string chunk;
                for (std::size_t k = i; k < std::min(samples.size(), i + 2000); ++k)
                    enc->encode(samples[k], chunk);
                test::injectBytes(*state, QByteArray(chunk.data(), int(chunk.size())));
                total += std::min<std::size_t>(2000, samples.size() - i);
                QTRY_VERIFY_WITH_TIMEOUT(lw.processor().stats().samplesIn + 20000 >= total, 60000);
            }
            if (r == reps / 3) rss10 = rssKiB();
        }
        QTRY_COMPARE_WITH_TIMEOUT(lw.processor().stats().samplesIn, total, 60000);
        const long rssEnd = rssKiB();
        qInfo(
            "live window, %llu frames (%.0f min at 100 Hz) in %.1f s: RSS %ld KiB after 10 "
            "min, %ld KiB at the end; %zu rows in the live buffer, %zu steps",
            (unsigned long long)total, double(total) / 6000.0, wallSeconds() - w0, rss10, rssEnd,
            lw.processor().traces().size(), lw.processor().poses().size());
        QVERIFY2(rssEnd - rss10 < 16 * 1024, "the live window's memory grows with the stream");
        lw.disconnectLink();
    }
};

QTEST_MAIN(BenchLive)
#include "bench_live.moc"
