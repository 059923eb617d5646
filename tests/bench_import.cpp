// Benchmark: native-format parse speed (issue 2: aim 150 MB/s or more on one core).
// Writes a ~100 MB native recording to a temporary folder, imports it, and
// reports MB/s and ns per sample. Run: ctest -L bench -V (or ./bench_import [MB]).
#include <QTemporaryDir>
#include <QtTest>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "pednav/core/import.hpp"

using namespace pednav;

class BenchImport : public QObject {
    Q_OBJECT
  private slots:
    void nativeParse() {
        const double targetMB = qEnvironmentVariableIsSet("PEDNAV_BENCH_MB")
                                    ? qEnvironmentVariable("PEDNAV_BENCH_MB").toDouble()
                                    : 100.0;
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        Recording rec;
        std::mt19937_64 rng(7);
        std::normal_distribution<double> noise(0.0, 0.05);
        // ~110 bytes per row with 10 channels.
        const std::size_t n = static_cast<std::size_t>(targetMB * 1e6 / 110.0);
        rec.time_s.resize(n);
        for (std::size_t i = 0; i < n; ++i) rec.time_s[i] = 5000.0 + 0.01 * double(i);
        auto& acc = rec.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        auto& gyr = rec.addChannel(ChannelKind::AngularRate, "rad/s", {"x", "y", "z"});
        auto& mag = rec.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
        for (std::size_t i = 0; i < n; ++i) {
            double t = 0.01 * double(i);
            acc.axes[0][i] = std::sin(11.3 * t) + noise(rng);
            acc.axes[1][i] = 0.4 * std::cos(5.6 * t) + noise(rng);
            acc.axes[2][i] = 9.81 + 2.0 * std::sin(11.3 * t + 0.4) + noise(rng);
            for (int a = 0; a < 3; ++a) gyr.axes[a][i] = 0.01 * noise(rng);
            mag.axes[0][i] = 21.0 + noise(rng);
            mag.axes[1][i] = -2.0 + noise(rng);
            mag.axes[2][i] = -42.0 + noise(rng);
        }
        rec.meta.sourceFormat = "bench";
        const std::string path = dir.filePath("bench.csv").toStdString();
        writeNative(rec, path);
        const double bytes = double(QFileInfo(QString::fromStdString(path)).size());
        double best = 1e9;
        for (int run = 0; run < 3; ++run) {
            auto t0 = std::chrono::steady_clock::now();
            Recording back = importNative(path);
            auto t1 = std::chrono::steady_clock::now();
            QCOMPARE(back.size(), n);
            best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
        }
        std::printf(
            "BENCH native_parse: %.1f MB, %zu samples, best of 3: %.3f s = %.0f MB/s, %.0f "
            "ns/sample\n",
            bytes / 1e6, n, best, bytes / 1e6 / best, best * 1e9 / double(n));
    }
};

QTEST_APPLESS_MAIN(BenchImport)
#include "bench_import.moc"
