// The calibration view, offscreen (issue 5).
#include <QtTest>

#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_item.h>
#include <QLabel>
#include <QPushButton>

#include "pednav/core/sim.hpp"
#include "pednav/widgets/calibration_view.hpp"

using namespace pednav;
using namespace pednav::calibration;
using pednav::widgets::CalibrationView;

Q_DECLARE_METATYPE(pednav::calibration::CalibrationResult)

class TestCalibrationView : public QObject {
    Q_OBJECT
  private slots:
    void liveFeedFillsRingAndAccepts() {
        const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", 3));
        const double tEnd = w.recording.truth.turns.front().end_s;
        std::vector<ImuSample> all = samplesFromRecording(w.recording);
        CalibrationView view;
        view.resize(900, 400);
        view.show();
        QSignalSpy changed(&view, &CalibrationView::resultChanged);
        QCOMPARE(view.plots().size(), std::size_t(1));
        int lastFilled = 0;
        bool monotone = true;
        std::vector<ImuSample> batch;
        for (const auto& s : all) {
            if (s.time_s > tEnd) break;
            batch.push_back(s);
            if (batch.size() == 40) {
                view.addSamples(batch);
                batch.clear();
                QCoreApplication::processEvents();
                // Fits on a partial arc move the sectors around (the centre is not
                // yet determined); once the ring is nearly full it must not shrink much.
                if (lastFilled >= 30) monotone &= view.coverageRing()->filled() >= lastFilled - 3;
                lastFilled = view.coverageRing()->filled();
            }
        }
        view.addSamples(batch);
        view.refit();
        QVERIFY(changed.count() > 5);
        QVERIFY(monotone);
        QCOMPARE(view.coverageRing()->filled(), 36);
        QCOMPARE(view.result().verdict, Verdict::Good);
        QCOMPARE(view.verdictLabel()->text(), QString("GOOD"));
        QVERIFY(view.metricsLabel()->text().contains("coverage 100 %"));
        QVERIFY(view.acceptButton()->isEnabled());
        QSignalSpy acc(&view, &CalibrationView::accepted);
        QTest::mouseClick(view.acceptButton(), Qt::LeftButton);
        QCOMPARE(acc.count(), 1);
        QSignalSpy retry(&view, &CalibrationView::retryRequested);
        QTest::mouseClick(view.retryButton(), Qt::LeftButton);
        QCOMPARE(retry.count(), 1);
        QCOMPARE(view.calibrator().sampleCount(), std::size_t(0));
        QVERIFY(!view.acceptButton()->isEnabled());
        QVERIFY(!view.grab().isNull());
    }

    void ellipsoidShowsThreeProjections() {
        CalibrationView view;
        CalibrationSettings s;
        s.model = CompassModel::Ellipsoid;
        view.setSettings(s);
        QCOMPARE(view.plots().size(), std::size_t(3));
        const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", 1));
        view.setRecording(w.recording);
        // A horizontal turn cannot determine an ellipsoid: the view must say so.
        QVERIFY(view.result().verdict != Verdict::Good);
        QVERIFY(!view.grab().isNull());
    }
};

QTEST_MAIN(TestCalibrationView)
#include "test_calibration_view.moc"
