// The resampler: exact on linear signals, gaps reported and never bridged silently.
#include <QtTest>

#include <cmath>
#include <random>

#include "pednav/core/resample.hpp"

using namespace pednav;

namespace {
Recording irregular(std::size_t n, std::uint64_t seed, double meanDt) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(0.5, 1.5);
    Recording r;
    double t = 1000.0;
    for (std::size_t i = 0; i < n; ++i) {
        r.time_s.push_back(t);
        t += meanDt * jitter(rng);
    }
    auto& acc = r.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
    for (std::size_t i = 0; i < n; ++i) {
        double tt = r.time_s[i] - 1000.0;
        acc.axes[0][i] = 2.0 * tt + 1.0;  // linear: interpolation is exact
        acc.axes[1][i] = std::sin(2 * M_PI * 1.0 * tt);
        acc.axes[2][i] = 9.81;
    }
    return r;
}
}  // namespace

class TestResample : public QObject {
    Q_OBJECT
  private slots:
    void uniformAndExactOnLinear() {
        Recording src = irregular(4000, 1, 1.0 / 405.0);  // phone-like
        ResampleResult res = resample(src, {100.0, 0.1});
        const auto& out = res.recording;
        QVERIFY(res.gaps.empty());
        QCOMPARE(out.meta.nominalRate_hz, 100.0);
        QCOMPARE(out.time_s.front(), src.time_s.front());
        QVERIFY(out.time_s.back() <= src.time_s.back() + 1e-9);
        for (std::size_t k = 1; k < out.size(); ++k)
            QVERIFY(std::abs(out.time_s[k] - out.time_s[k - 1] - 0.01) < 1e-9);
        const auto& a = out.find(ChannelKind::Acceleration)->axes;
        double maxErrSin = 0;
        for (std::size_t k = 0; k < out.size(); ++k) {
            double tt = out.time_s[k] - 1000.0;
            QVERIFY(std::abs(a[0][k] - (2.0 * tt + 1.0)) < 1e-9);
            maxErrSin = std::max(maxErrSin, std::abs(a[1][k] - std::sin(2 * M_PI * tt)));
        }
        QVERIFY(maxErrSin < 1e-3);  // 1 Hz sine sampled at ~400 Hz: linear error < (2π·f·dt)²/8
    }
    void gapsAreReportedAndHeld() {
        Recording src = irregular(1000, 2, 0.01);
        // cut out 0.5 s after sample 500
        double cut = 0.5;
        for (std::size_t i = 501; i < src.size(); ++i) src.time_s[i] += cut;
        ResampleResult res = resample(src, {100.0, 0.1});
        QCOMPARE(res.gaps.size(), std::size_t(1));
        QCOMPARE(res.gaps[0].start_s, src.time_s[500]);
        QCOMPARE(res.gaps[0].end_s, src.time_s[501]);
        const auto& out = res.recording;
        const auto& ax = out.find(ChannelKind::Acceleration)->axes[0];
        std::size_t marked = 0;
        for (std::size_t k = 0; k < out.size(); ++k) {
            bool inside = out.time_s[k] > res.gaps[0].start_s && out.time_s[k] < res.gaps[0].end_s;
            QCOMPARE(bool(res.inGap[k]), inside);
            if (inside) {
                ++marked;
                QCOMPARE(ax[k],
                         src.find(ChannelKind::Acceleration)->axes[0][500]);  // held, not bridged
            }
        }
        QVERIFY(marked >= 50 && marked <= 62);
    }
    void nonIncreasingDropped() {
        Recording src = irregular(100, 3, 0.01);
        src.time_s[50] = src.time_s[49];  // duplicate
        src.time_s[70] = src.time_s[60];  // backwards
        ResampleResult res = resample(src, {50.0, 0.1});
        QCOMPARE(res.droppedNonIncreasing, std::size_t(2));
        res.recording.validate();
    }
    void badSettings() {
        Recording src = irregular(10, 4, 0.01);
        QVERIFY_EXCEPTION_THROWN(resample(src, {0.0, 0.1}), std::invalid_argument);
        Recording one = irregular(1, 4, 0.01);
        QVERIFY_EXCEPTION_THROWN(resample(one, {100.0, 0.1}), std::invalid_argument);
    }
    void findGapsThreshold() {
        std::vector<double> t = {0, 0.01, 0.02, 0.25, 0.26, 0.5};
        auto g = findGaps(t, 0.1);
        QCOMPARE(g.size(), std::size_t(2));
        QCOMPARE(g[0].start_s, 0.02);
        QCOMPARE(g[1].end_s, 0.5);
    }
};

QTEST_APPLESS_MAIN(TestResample)
#include "test_resample.moc"
