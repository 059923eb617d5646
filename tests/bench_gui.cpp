// Review window speed (issue 6), label bench: a 2-hour walk at 100 Hz
// (720,000 samples, the mixed sample tiled) is opened, processed and drawn;
// then zooms and pans are repainted; a 10-minute walk is re-processed as a
// settings change would. Reports times; the targets (2 s, 30 ms, 200 ms) are
// checked with QVERIFY so a regression shows, but this is not a timed unit test.
#include <QElapsedTimer>
#include <QTemporaryDir>
#include <QtTest>

#include "main_window.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/widgets/review_view.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {

/// The mixed sample repeated until `samples` rows, on one continuous 100 Hz clock.
Recording tiled(std::size_t samples) {
    const Recording src = importRecording(test::sourceDir() + "/samples/mixed/recording.csv");
    Recording out;
    out.meta = src.meta;
    for (const Channel& c : src.channels) out.addChannel(c.kind, c.unit, c.axisNames);
    out.time_s.reserve(samples);
    const double dt = 1.0 / src.meanRate_hz();
    std::size_t k = 0;
    while (out.time_s.size() < samples) {
        const std::size_t i = k % src.size();
        out.time_s.push_back(static_cast<double>(out.time_s.size()) * dt);
        for (std::size_t c = 0; c < src.channels.size(); ++c)
            for (std::size_t a = 0; a < src.channels[c].axes.size(); ++a)
                out.channels[c].axes[a].push_back(src.channels[c].axes[a][i]);
        ++k;
    }
    return out;
}

}  // namespace

class BenchGui : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QCoreApplication::setOrganizationName("PedNavBench");
        QCoreApplication::setApplicationName("bench_gui");
    }

    void twoHourWalk() {
        QTemporaryDir dir;
        const std::string path = dir.filePath("two-hours.csv").toStdString();
        {
            const Recording rec = tiled(720000);
            writeNative(rec, path);
        }
        app::MainWindow w;
        w.resize(1400, 900);
        w.show();
        w.settle();
        QElapsedTimer t;
        t.start();
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        const double loadProcess = t.elapsed();
        w.settle();  // draws every plot once
        const double total = t.elapsed();
        auto* v = w.reviewView();
        qInfo(
            "2 h at 100 Hz (%zu samples, %zu steps): open + process %.0f ms (processing %.0f ms), "
            "drawn after %.0f ms",
            w.result()->samples, w.result()->steps.size(), loadProcess, w.lastProcessing_ms(),
            total);
        // Zoom and pan: the time range of the three plots changes, they repaint.
        auto repaintAll = [&] {
            QElapsedTimer r;
            r.start();
            for (auto* p : v->timePlots())
                if (p->isVisible()) p->replot();
            return r.nsecsElapsed() / 1e6;
        };
        double worst = 0, sum = 0;
        int n = 0;
        const double T = w.result()->duration_s;
        const double spans[] = {T * 1.02, T / 2, T / 10, 600, 60, 10};
        for (double span : spans) {
            for (int pan = 0; pan < 4; ++pan) {
                const double c = T * (0.2 + 0.2 * pan);
                v->setTimeRange(c - span / 2, c + span / 2);
                const double ms = repaintAll();
                worst = std::max(worst, ms);
                sum += ms;
                ++n;
            }
        }
        qInfo("zoom/pan repaint of the 3 time plots: mean %.1f ms, worst %.1f ms over %d views",
              sum / n, worst, n);
        QElapsedTimer c;
        c.start();
        for (int i = 0; i < 50; ++i) v->setCursorTime(T * i / 50.0);
        w.settle();
        qInfo("50 cursor moves + settle: %.1f ms", c.nsecsElapsed() / 1e6);
        QVERIFY2(total < 2000, "2-hour recording: open, process and draw in under 2 s");
        QVERIFY2(worst < 30, "a zoom or pan repaints in under 30 ms");
    }

    void tenMinuteRerun() {
        const Recording rec = tiled(60000);
        PipelineSettings s;
        double best = 1e9, worst = 0;
        for (int i = 0; i < 5; ++i) {
            s.steps.lowPassCutoff_hz = 3.5 + 0.2 * i;
            QElapsedTimer t;
            t.start();
            const ProcessResult r = runPipeline(rec, s);
            const double ms = t.nsecsElapsed() / 1e6;
            best = std::min(best, ms);
            worst = std::max(worst, ms);
            QVERIFY(!r.steps.empty());
        }
        qInfo("10-minute walk (60,000 samples) re-processing: best %.0f ms, worst %.0f ms", best,
              worst);
        QVERIFY2(worst < 200, "a settings change re-runs a 10-minute walk in under 200 ms");
    }
};

QTEST_MAIN(BenchGui)
#include "bench_gui.moc"
