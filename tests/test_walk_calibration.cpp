// The walk part of the calibration (issue 5): step length factor and frontal
// axis from the calibration walk, on simulated walks with known truth.
#include <QtTest>

#include <cmath>

#include "pednav/calibration/walk_calibration.hpp"
#include "pednav/core/sim.hpp"

using namespace pednav;
using namespace pednav::calibration;

class TestWalkCalibration : public QObject {
    Q_OBJECT
  private slots:
    void knownLengthGivesTheLength() {
        for (std::uint64_t seed = 1; seed <= 5; ++seed) {
            const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", seed));
            const Recording& rec = w.recording;
            const CalibrationResult compass = calibrateRecording(rec, {});
            const double truth = truthTrackLength_m(rec);
            QVERIFY2(truth > 10.0, qPrintable(QString::number(truth)));
            const WalkCalibration walk = calibrateWalk(rec, compass);
            QCOMPARE(QString::fromStdString(walk.lengthSource), QString("truth"));
            QVERIFY(walk.steps >= 30);
            // The fitted K makes the detected steps add up to the walked length.
            const StepDetectionResult det = detectSteps(rec, [&] {
                StepSettings s;
                s.mounting = walk.mountingAccepted ? walk.mounting.nearestAxis : Mounting::Auto;
                return s;
            }());
            double sum = 0;
            // (each step with the detector's own factors: bout edge, turn: lengthWeight)
            for (const Step& s : det.steps)
                sum += walk.factors.length_m(
                    {s.type, s.evidence.verticalRange_ms2, s.evidence.lengthWeight});
            QVERIFY2(std::abs(sum - truth) / truth < 0.02,
                     qPrintable(QString("seed %1: %2 m for %3 m").arg(seed).arg(sum).arg(truth)));
            // An explicit length wins over the truth.
            WalkCalibrationSettings ws;
            ws.knownLength_m = 2.0 * truth;
            const WalkCalibration twice = calibrateWalk(rec, compass, ws);
            QCOMPARE(QString::fromStdString(twice.lengthSource), QString("option"));
            QVERIFY(std::abs(twice.factors.forwardK / walk.factors.forwardK - 2.0) < 0.02);
        }
    }
    void heightRuleWithoutLength() {
        const sim::SimulatedWalk w = sim::simulate(sim::scenario("calibration-circle", 7));
        Recording rec = w.recording;
        rec.truth.positions.clear();
        rec.meta.subjectHeight_m = 1.80;
        const WalkCalibration walk = calibrateWalk(rec, calibrateRecording(rec, {}));
        QCOMPARE(QString::fromStdString(walk.lengthSource), QString("height"));
        QVERIFY(walk.factors.forwardK > 0);
        QVERIFY(walk.factors.backwardK < walk.factors.forwardK);
        QVERIFY(walk.factors.lateralK < walk.factors.forwardK);
        Profile p;
        applyWalkCalibration(walk, p);
        QVERIFY(p.stepK && std::abs(*p.stepK - walk.factors.forwardK) < 1e-12);
    }
    void mountingFromTheWalk() {
        const struct {
            double yaw;
            Mounting expected;
        } cases[] = {{0.0, Mounting::PlusX},
                     {90.0, Mounting::PlusY},
                     {180.0, Mounting::MinusX},
                     {270.0, Mounting::MinusY}};
        for (const auto& c : cases) {
            sim::ScenarioSettings s = sim::scenario("calibration-circle", 3);
            s.mountingYaw_deg = c.yaw;
            const Recording rec = sim::simulate(s).recording;
            const WalkCalibration walk = calibrateWalk(rec, calibrateRecording(rec, {}));
            QVERIFY2(walk.mountingAccepted, qPrintable(QString("yaw %1").arg(c.yaw)));
            QVERIFY2(walk.mounting.nearestAxis == c.expected,
                     qPrintable(QString("yaw %1: got %2")
                                    .arg(c.yaw)
                                    .arg(mountingName(walk.mounting.nearestAxis))));
            Profile p;
            applyWalkCalibration(walk, p);
            QCOMPARE(QString::fromStdString(p.mounting), QString(mountingName(c.expected)));
        }
    }
};

QTEST_APPLESS_MAIN(TestWalkCalibration)
#include "test_walk_calibration.moc"
