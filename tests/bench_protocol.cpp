// Benchmark of the live link (issue 7, docs/protocol.md §Performance): sustained decode rate
// per protocol, CPU per 1,000 frames/s (decoder alone, and the Qt link worker end to end with a
// mock port), latency from frame arrival to the GUI batch, and a 30-minute 100 Hz stream run
// faster through decoder + NativeWriter and through the Qt link with flat memory (RSS before
// and after). Prints figures; asserts only what does not depend on the machine's speed.
#include <QElapsedTimer>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <cmath>

#include "bench_support.hpp"
#include "mock_link_port.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/protocol.hpp"
#include "serial_link.hpp"

using namespace pednav;
using pednav::test::cpuSeconds;
using pednav::test::Quantiles;
using pednav::test::rssKiB;
using pednav::test::wallSeconds;

namespace {

LinkSample sampleAt(std::size_t i) {
    LinkSample s;
    const double t = 0.01 * double(i);
    s.deviceTime_s = t;
    s.values[kAccX] = std::sin(t);
    s.values[kAccY] = 0.3 * std::cos(t);
    s.values[kAccZ] = 9.81 + std::sin(2 * t);
    s.values[kGyroX] = 0.01;
    s.values[kGyroY] = -0.02;
    s.values[kGyroZ] = 0.3 * std::sin(t);
    s.values[kMagX] = 21.5;
    s.values[kMagY] = -3.0 + 0.001 * t;
    s.values[kMagZ] = -42.25;
    s.values[kPressure] = 963.25;
    return s;
}

}  // namespace

class BenchProtocol : public QObject {
    Q_OBJECT
  private slots:
    void decodeRate() {
        const std::size_t n = 200000;
        for (const char* p : {"pns-ascii", "raw", "cobs"}) {
            ProtocolOptions o;
            o.name = p;
            auto enc = makeEncoder(o);
            std::string bytes;
            for (std::size_t i = 0; i < n; ++i) enc->encode(sampleAt(i), bytes);
            auto dec = makeDecoder(o);
            std::vector<LinkSample> out;
            out.reserve(1024);
            const double c0 = cpuSeconds();
            for (std::size_t i = 0; i < bytes.size(); i += 256) {
                out.clear();
                dec->feed(reinterpret_cast<const std::uint8_t*>(bytes.data() + i),
                          std::min<std::size_t>(256, bytes.size() - i), 0.0, out);
            }
            const double cpu = cpuSeconds() - c0;
            QCOMPARE(dec->counters().goodFrames, std::uint64_t(n));
            const double rate = double(n) / cpu;
            qInfo(
                "decode %-9s: %.0f frames/s, %.1f MB/s, %.2f us/frame, CPU at 1000 frames/s: "
                "%.3f %% of one core",
                p, rate, double(bytes.size()) / cpu / 1e6, 1e6 * cpu / double(n),
                100.0 * 1000.0 / rate);
        }
    }

    /// The Qt link at 1,000 frames/s for 5 s: process CPU (worker + test thread) and latency.
    void linkCpuAndLatency() {
        auto state = std::make_shared<test::MockPortState>();
        SerialLink link(test::mockFactory(state), SerialLinkSettings{});
        QSignalSpy connected(&link, &SerialLink::connectedChanged);
        std::vector<double> latency_ms;
        std::size_t received = 0;
        connect(&link, &SerialLink::samplesReady, this, [&](const QVector<LinkSample>& b) {
            const double now = wallSeconds();
            received += std::size_t(b.size());
            for (const auto& s : b) latency_ms.push_back(1e3 * (now - s.deviceTime_s));
        });
        link.open();
        QTRY_VERIFY_WITH_TIMEOUT(connected.count() >= 1, 20000);
        auto enc = makeEncoder({"pns-ascii", {}, {}});
        const double seconds = 5.0, rate = 1000.0;
        const double c0 = cpuSeconds(), w0 = wallSeconds();
        std::size_t sent = 0;
        while (wallSeconds() - w0 < seconds) {
            // 10 frames every 10 ms, stamped with their send time (device time = wall clock).
            std::string chunk;
            const double now = wallSeconds();
            const std::size_t due = std::size_t((now - w0) * rate);
            for (; sent < due; ++sent) {
                LinkSample s = sampleAt(sent);
                s.deviceTime_s = now;
                enc->encode(s, chunk);
            }
            test::injectBytes(*state, QByteArray(chunk.data(), int(chunk.size())));
            QTest::qWait(10);
        }
        QTRY_COMPARE_WITH_TIMEOUT(received, sent, 20000);
        const double cpu = cpuSeconds() - c0, wall = wallSeconds() - w0;
        const Quantiles pct(latency_ms);
        qInfo(
            "Qt link, pns-ascii at %.0f frames/s for %.1f s: process CPU %.1f %% of one core "
            "(encoder + test loop included); arrival -> GUI batch latency median %.1f ms, "
            "p99 %.1f ms, max %.1f ms (batch interval %d ms)",
            double(sent) / wall, wall, 100.0 * cpu / wall, pct(0.5), pct(0.99), pct.max(),
            SerialLinkSettings{}.batchInterval_ms);
        QVERIFY(link.shutdown(20000));
    }

    /// 30 minutes at 100 Hz (180,000 frames) as fast as possible: memory stays flat.
    void longStreamFlatMemory() {
        QTemporaryDir dir;
        const std::size_t n = 180000;
        auto enc = makeEncoder({"pns-ascii", {}, {}});
        auto dec = makeDecoder({"pns-ascii", {}, {}});
        Recording layout;
        layout.meta.sourceFormat = "live-pns-ascii";
        layout.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        layout.addChannel(ChannelKind::AngularRate, "rad/s", {"x", "y", "z"});
        layout.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
        layout.addChannel(ChannelKind::Pressure, "hPa", {"p"});
        const std::string path = dir.filePath("long.csv").toStdString();
        NativeWriter writer(path, layout);
        std::vector<LinkSample> out;
        std::string chunk;
        long rssStart = 0;
        const double w0 = wallSeconds();
        for (std::size_t i = 0; i < n; ++i) {
            enc->encode(sampleAt(i), chunk);
            if (chunk.size() >= 1024 || i + 1 == n) {
                out.clear();
                dec->feed(reinterpret_cast<const std::uint8_t*>(chunk.data()), chunk.size(), 0,
                          out);
                chunk.clear();
                for (const auto& s : out) writer.append(s.deviceTime_s, s.values.data(), 10);
            }
            if (i == n / 10) rssStart = rssKiB();  // after warm-up (buffers at their size)
        }
        writer.close();
        const long rssEnd = rssKiB();
        QCOMPARE(writer.rows(), n);
        qInfo(
            "decoder + NativeWriter, 180,000 frames (30 min at 100 Hz) in %.2f s (%.0fx real "
            "time): RSS %ld KiB at 10 %%, %ld KiB at the end",
            wallSeconds() - w0, 1800.0 / (wallSeconds() - w0), rssStart, rssEnd);
        QVERIFY2(rssEnd - rssStart < 8 * 1024, "memory grows with the stream length");

        // The same through the Qt link (batches dropped by the receiver, as a live view would).
        auto state = std::make_shared<test::MockPortState>();
        SerialLink link(test::mockFactory(state), SerialLinkSettings{});
        QSignalSpy connected(&link, &SerialLink::connectedChanged);
        std::size_t received = 0;
        connect(&link, &SerialLink::samplesReady, this,
                [&](const QVector<LinkSample>& b) { received += std::size_t(b.size()); });
        link.open();
        QTRY_VERIFY_WITH_TIMEOUT(connected.count() >= 1, 20000);
        long rssLinkStart = 0;
        const double l0 = wallSeconds();
        for (std::size_t i = 0; i < n; i += 1000) {
            std::string c;
            for (std::size_t k = i; k < i + 1000 && k < n; ++k) enc->encode(sampleAt(k), c);
            test::injectBytes(*state, QByteArray(c.data(), int(c.size())));
            // Keep at most ~20,000 frames queued, like a port at 40x real time would.
            QTRY_VERIFY_WITH_TIMEOUT(received + 20000 >= i, 60000);
            if (i == n / 10) rssLinkStart = rssKiB();
        }
        QTRY_COMPARE_WITH_TIMEOUT(received, n, 60000);
        const long rssLinkEnd = rssKiB();
        qInfo("Qt link, 180,000 frames in %.2f s: RSS %ld KiB at 10 %%, %ld KiB at the end",
              wallSeconds() - l0, rssLinkStart, rssLinkEnd);
        QVERIFY2(rssLinkEnd - rssLinkStart < 16 * 1024, "the link's memory grows");
        QVERIFY(link.shutdown(20000));
    }
};

QTEST_GUILESS_MAIN(BenchProtocol)
#include "bench_protocol.moc"
