// The calibration view, offscreen (issue 5).
#include <QtTest>

#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_item.h>
#include <QLabel>
#include <QPushButton>

#include <Eigen/Geometry>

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

    void recordingLevelsAsTheBatchDoes() {
        // Levelling::Auto: a walked circle keeps the walk's one tilt; a unit turned by hand,
        // its tilt wobbling, is levelled sample by sample. The view shows calibrateRecording's
        // fit and says which levelling it used.
        const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", 2));
        Recording hand;  // two turns at 30 deg/s, the tilt wobbling by 4 deg at 0.4 Hz
        const double kPi = 3.14159265358979323846, g = 9.80665;
        const Eigen::Vector3d earth_enu(0.0, 21.6, -42.3);  // uT, dip 63 deg
        const std::size_t n = 2400;
        Channel& acc = hand.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        Channel& mag = hand.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
        for (auto* c : {&acc, &mag})
            for (auto& a : c->axes) a.resize(n);
        hand.time_s.resize(n);
        for (std::size_t i = 0; i < n; ++i) {
            const double t = 0.01 * static_cast<double>(i);
            const Eigen::Matrix3d R_enu_sensor =
                (Eigen::AngleAxisd(-30.0 * kPi / 180.0 * t, Eigen::Vector3d::UnitZ()) *
                 Eigen::AngleAxisd(4.0 * kPi / 180.0 * std::sin(2.0 * kPi * 0.4 * t),
                                   Eigen::Vector3d::UnitX()))
                    .toRotationMatrix();
            const Eigen::Vector3d f = R_enu_sensor.transpose() * Eigen::Vector3d(0, 0, g);
            const Eigen::Vector3d m =
                R_enu_sensor.transpose() * earth_enu + Eigen::Vector3d(12.0, -7.0, 3.0);
            hand.time_s[i] = t;
            for (int k = 0; k < 3; ++k) {
                acc.axes[static_cast<std::size_t>(k)][i] = f[k];
                mag.axes[static_cast<std::size_t>(k)][i] = m[k];
            }
        }
        for (const Recording* rec : {&w.recording, static_cast<const Recording*>(&hand)}) {
            CalibrationView view;
            view.setRecording(*rec);
            const CalibrationResult batch = calibrateRecording(*rec, CalibrationSettings{});
            const bool byHand = rec == &hand;
            QCOMPARE(batch.levelling, byHand ? Levelling::EachSample : Levelling::Walk);
            QCOMPARE(view.result().levelling, batch.levelling);
            QCOMPARE(view.result().residualPct, batch.residualPct);
            QCOMPARE(view.result().verdict, batch.verdict);
            QVERIFY2(view.metricsLabel()->text().contains(byHand ? "sample by sample"
                                                                 : "the walk's one tilt"),
                     qPrintable(view.metricsLabel()->text()));
            std::printf("%s: residual %.2f %%, %.2f %% with the other levelling\n",
                        byHand ? "by hand" : "walked", batch.residualPct,
                        batch.otherLevellingResidualPct);
            if (byHand) QVERIFY(batch.otherLevellingResidualPct > 2.0 * batch.residualPct);
        }
    }

    void reversedGyroAxisIsShown() {
        // The axis check's warning (CalibrationResult::warnings) is listed under the verdict,
        // which it does not change.
        const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", 1));
        Recording reversed = w.recording;
        for (Channel& c : reversed.channels)
            if (c.kind == ChannelKind::AngularRate)
                for (double& v : c.axes[2]) v = -v;
        CalibrationView asSimulated, withReversed;
        asSimulated.setRecording(w.recording);
        withReversed.setRecording(reversed);
        QVERIFY(!asSimulated.reasonsLabel()->text().contains("disagree"));
        const QString text = withReversed.reasonsLabel()->text();
        QVERIFY2(text.contains("gyro's z axis were reversed"), qPrintable(text));
        QCOMPARE(withReversed.result().verdict, asSimulated.result().verdict);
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
