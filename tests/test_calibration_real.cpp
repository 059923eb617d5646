// Calibration on real magnetometer rotations: magcal-sunsided-set2 (issue 5,
// docs/validation-calibration.md). Data: ../shared/data (PEDNAV_SHARED_DATA).
#include <QtTest>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/calibration/compass_fit.hpp"
#include "pednav/core/import.hpp"
#include "test_support.hpp"

using namespace pednav;
using namespace pednav::calibration;

namespace {

constexpr double kPi = 3.14159265358979323846;

Recording load(const std::string& dataDir, const std::string& name) {
    ImportOptions o;
    o.mappingPath = test::sourceDir() + "/samples/mappings/sunsided-set2.json";
    return importRecording(dataDir + "/magcal-sunsided-set2/" + name, o);
}

std::vector<Eigen::Vector3d> magOf(const Recording& rec) {
    std::vector<Eigen::Vector3d> m;
    for (const auto& s : samplesFromRecording(rec))
        if (s.mag.allFinite()) m.push_back(s.mag);
    return m;
}

double normSpreadPct(const std::vector<Eigen::Vector3d>& v) {
    double s = 0, s2 = 0;
    for (const auto& x : v) {
        s += x.norm();
        s2 += x.squaredNorm();
    }
    const double n = static_cast<double>(v.size()), m = s / n;
    return 100.0 * std::sqrt(std::max(0.0, s2 / n - m * m)) / m;
}

/// The recordings of a unit tumbled or turned about a horizontal axis (the axis checks).
constexpr const char* kMovedByHand[] = {"full-sphere", "roll-and-tilt-at-45-90",
                                        "rotate-ccw-around-x-pointing-forward",
                                        "rotate-ccw-around-y-pointing-left"};

}  // namespace

class TestCalibrationReal : public QObject {
    Q_OBJECT
  private slots:
    void fullSphereEllipsoid() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const Recording rec = load(dir, "full-sphere");
        const Channel* mag = rec.find(ChannelKind::MagneticField);
        QVERIFY(mag != nullptr);
        QCOMPARE(mag->unit, std::string("uT"));
        const auto m = magOf(rec);
        const double raw = normSpreadPct(m);
        const NormFit sphere = fitSphere(m);
        CalibrationSettings cs;
        cs.model = CompassModel::Ellipsoid;
        const CalibrationResult r = calibrateRecording(rec, cs);
        QVERIFY2(r.valid, r.fit.failure.c_str());
        std::vector<Eigen::Vector3d> cal, calSphere;
        for (const auto& x : m) {
            cal.push_back(r.matrix_sensor * (x - r.offset_sensor));
            calSphere.push_back(sphere.apply(x));
        }
        const ToolMetrics tm = toolMetrics(cal), ts = toolMetrics(calSphere);
        std::printf(
            "full-sphere: %zu samples; raw norm std/mean %.2f %%; sphere fit %.2f %% "
            "(inliers %.2f %%); ellipsoid %.3f %% inliers (%zu/%zu fitted), %.3f %% all samples; "
            "norm %.2f uT, dip %.1f deg, sphere coverage %.0f %%, cond %.1f, implied heading "
            "error %.2f deg, verdict %s\n",
            m.size(), raw, sphere.residualAllPct, sphere.residualPct, r.residualPct, r.inliers,
            r.fit.samples, r.residualAllPct, r.fieldNorm, r.dip_deg, r.coveragePct, r.condition,
            r.headingError_deg, verdictName(r.verdict));
        std::printf(
            "full-sphere: MotionCal-style fit error: ellipsoid %.3f %%, sphere %.2f %%; "
            "Magneto-style norm residual: ellipsoid %.3f uT, sphere %.2f uT\n",
            tm.motionCalFitError_pct, ts.motionCalFitError_pct, tm.magnetoNormResidual,
            ts.magnetoNormResidual);
        for (const auto& why : r.reasons) std::printf("    reason: %s\n", why.c_str());
        QVERIFY(raw > 10.0);
        QVERIFY(sphere.residualAllPct > 3.0);
        QVERIFY2(r.residualPct < 0.5, qPrintable(QString::number(r.residualPct)));
        QVERIFY(r.fieldNorm > 20 && r.fieldNorm < 70);
    }

    void zRotationTwoTurns() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const Recording upright = load(dir, "rotate-ccw-around-z-pointing-up");
        // The same turns as other units would record them: standing on its end (sensor x
        // up, as in the source's set-2 recording rotate-ccw-around-x-pointing-up, which is not
        // among the shared files), on its side (y up), upside
        // down, and tilted anyhow. Each frame is the recorded one rotated (every channel).
        const std::pair<const char*, Eigen::Matrix3d> frames[] = {
            {"as recorded", Eigen::Matrix3d::Identity()},
            {"x up", Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitY()).toRotationMatrix()},
            {"y up", Eigen::AngleAxisd(-kPi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix()},
            {"upside down", Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix()},
            {"tilted",
             Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix()}};
        double uprightResidual[2] = {0, 0};
        for (const auto& [frameName, R_new_old] : frames) {
            const Recording rec = test::rotatedFrame(upright, R_new_old);
            for (CompassModel model : {CompassModel::Ellipse2D, CompassModel::Ellipse2DRotated}) {
                // Turned by hand: the tilt wanders by about 3 deg, so each sample is
                // levelled with its own gravity, low-passed at 1 Hz.
                CalibrationSettings cs;
                cs.model = model;
                cs.levelling = Levelling::EachSample;
                const CalibrationResult r = calibrateRecording(rec, cs);
                QVERIFY2(r.valid, r.fit.failure.c_str());
                // The default (Levelling::Auto) finds that levelling itself: the walk's one
                // tilt leaves a residual more than twice as large.
                CalibrationSettings ca;
                ca.model = model;
                const CalibrationResult ra = calibrateRecording(rec, ca);
                QCOMPARE(ra.levelling, Levelling::EachSample);
                QCOMPARE(ra.residualPct, r.residualPct);
                QCOMPARE(ra.verdict, r.verdict);
                QVERIFY2(ra.otherLevellingResidualPct > 2.0 * ra.swayFreeResidualPct,
                         qPrintable(QString("%1: %2 against %3 %")
                                        .arg(frameName)
                                        .arg(ra.otherLevellingResidualPct)
                                        .arg(ra.swayFreeResidualPct)));
                // Heading over the recording, unwrapped, levelled as the calibration was.
                const Eigen::Vector3d ref = levelReferenceAxis(r.R_level_sensor.row(2).transpose());
                double total = 0, prev = 0;
                bool first = true;
                for (const auto& s : samplesFromRecording(rec)) {
                    if (!s.mag.allFinite()) continue;
                    const double psi =
                        azimuthFromLevel(r.fit.apply(levelRotation(s.acc_mps2, ref) * s.mag));
                    if (!first) {
                        double d = psi - prev;
                        d -= 2 * kPi * std::round(d / (2 * kPi));
                        total += d;
                    }
                    prev = psi;
                    first = false;
                }
                const double turned = total * 180.0 / kPi;
                std::printf(
                    "z rotation, %s, %s: heading turned %.1f deg; residual %.2f %% (all %.2f %%, "
                    "%.2f %% beyond the sway), coverage %.0f %%, horizontal %.2f uT, norm %.2f "
                    "uT, dip %.1f deg, tilt %.1f deg, cond %.1f, implied heading error %.2f deg, "
                    "verdict %s; gyro bias walk %.3f +- %.3f dps, still %s %.3f dps\n",
                    frameName, compassModelName(model), turned, r.residualPct, r.residualAllPct,
                    r.swayFreeResidualPct, r.coveragePct, r.horizontalNorm, r.fieldNorm, r.dip_deg,
                    r.tilt_deg, r.condition, r.headingError_deg, verdictName(r.verdict),
                    r.gyroWalk.bias_rps * 180 / kPi, r.gyroWalk.sigma_rps * 180 / kPi,
                    r.gyroStill.valid ? "valid" : "none", r.gyroStill.bias_rps * 180 / kPi);
                for (const auto& why : r.reasons) std::printf("    reason: %s\n", why.c_str());
                QVERIFY2(std::abs(std::abs(turned) - 720.0) <= 10.0,
                         qPrintable(QString::number(turned)));
                QCOMPARE(r.coveragePct, 100.0);
                // The fit does not depend on how the unit was mounted: within 0.1 point of
                // the recorded frame's residual (the axis-aligned ellipse is aligned with
                // the levelled reference axis, which the tilt moves a little).
                const int m = model == CompassModel::Ellipse2D ? 0 : 1;
                if (R_new_old.isIdentity()) uprightResidual[m] = r.residualPct;
                QVERIFY2(std::abs(r.residualPct - uprightResidual[m]) < 0.1,
                         qPrintable(QString::number(r.residualPct)));
            }
        }
    }

    void gyroAgreesWithTheField() {
        // GyroFieldAgreement: the field a tumbled or turned unit sees rotates in the sensor
        // frame as its gyro says, with the mapping's signs (samples/mappings/sunsided-set2.json
        // reverses gyro x as the source's README says, and gyro y as these recordings say).
        // With gyro y as the README has it, the check finds the reversed axis.
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        CalibrationSettings cs;
        cs.model = CompassModel::Ellipsoid;
        int warned = 0;
        for (const char* name : kMovedByHand) {
            const Recording rec = load(dir, name);
            const CalibrationResult r = calibrateRecording(rec, cs);
            const GyroFieldAgreement& g = r.gyroAgreement;
            std::printf("%s: field turned %.0f deg, agreement as mapped %+.2f (best: '%s' %+.2f)\n",
                        name, g.rotationSeen_deg, g.correlation[0],
                        reversedAxesName(g.best).c_str(), g.correlation[std::size_t(g.best)]);
            QVERIFY2(g.valid, name);
            QVERIFY2(g.correlation[0] >= 0.85, name);
            QVERIFY2(r.warnings.empty(), name);
            const Recording asReadme = test::withAxisReversed(rec, ChannelKind::AngularRate, 1);
            const CalibrationResult w = calibrateRecording(asReadme, cs);
            std::printf("  with gyro y as the README has it: %+.2f (best: '%s' %+.2f)%s\n",
                        w.gyroAgreement.correlation[0],
                        reversedAxesName(w.gyroAgreement.best).c_str(),
                        w.gyroAgreement.correlation[std::size_t(w.gyroAgreement.best)],
                        w.warnings.empty() ? "" : ", warned");
            if (!w.warnings.empty()) {
                ++warned;
                QCOMPARE(w.gyroAgreement.best, 2);  // y
                QVERIFY2(
                    w.warnings.front().find("gyro's y axis were reversed") != std::string::npos,
                    w.warnings.front().c_str());
            }
            QCOMPARE(w.fit.offset, r.fit.offset);  // the field calibration is the same
        }
        // The x rotation turns about x only, where a reversed y changes little: the other
        // three say it.
        QCOMPARE(warned, 3);
    }

    void accelerometerAgreesWithTheField() {
        // AccFieldAgreement: the dip of a tumbled unit's quasi-static samples stays put with
        // the mapping's accelerometer signs; with one accelerometer axis reversed it swings
        // with the attitude and the calibration names the axis (the field calibration itself
        // is the same).
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        CalibrationSettings cs;
        cs.model = CompassModel::Ellipsoid;
        for (const char* name : kMovedByHand) {
            const Recording rec = load(dir, name);
            const CalibrationResult r = calibrateRecording(rec, cs);
            const AccFieldAgreement& a = r.accAgreement;
            const Recording reversed = test::withAxisReversed(rec, ChannelKind::Acceleration, 2);
            const CalibrationResult w = calibrateRecording(reversed, cs);
            std::printf(
                "%s: %zu quasi-static samples over %.0f deg; dip std %.1f deg as mapped, "
                "%.1f with acc z reversed\n",
                name, a.samples, a.attitudeSpread_deg, a.dipStd_deg[0],
                w.accAgreement.dipStd_deg[0]);
            QVERIFY2(a.valid, name);
            QVERIFY2(a.dipStd_deg[0] < 5.0, name);
            QVERIFY2(r.warnings.empty(), name);
            QCOMPARE(w.warnings.size(), std::size_t(1));
            QVERIFY2(w.warnings.front().find("accelerometer's z axis were reversed") !=
                         std::string::npos,
                     w.warnings.front().c_str());
            QCOMPARE(w.fit.offset, r.fit.offset);
        }
    }

    void gyroBiasAgreesWithStandStill() {
        PEDNAV_REQUIRE_SHARED_DATA(dir);
        const CalibrationResult still =
            calibrateRecording(load(dir, "unmoved-with-x-pointing-forward"), {});
        const CalibrationResult walk =
            calibrateRecording(load(dir, "rotate-ccw-around-z-pointing-up"), {});
        QVERIFY(still.gyroStill.valid);
        QVERIFY(walk.gyroWalk.valid);
        const double d = (walk.gyroWalk.bias_rps - still.gyroStill.bias_rps) * 180 / kPi;
        std::printf(
            "gyro vertical bias: unmoved recording %.3f +- %.3f dps (%.0f s still; 3-axis "
            "%.2f %.2f %.2f dps); z rotation walk %.3f +- %.3f dps; difference %.3f dps\n",
            still.gyroStill.bias_rps * 180 / kPi, still.gyroStill.sigma_rps * 180 / kPi,
            still.still_s, still.gyroStillXyz_rps.x() * 180 / kPi,
            still.gyroStillXyz_rps.y() * 180 / kPi, still.gyroStillXyz_rps.z() * 180 / kPi,
            walk.gyroWalk.bias_rps * 180 / kPi, walk.gyroWalk.sigma_rps * 180 / kPi, d);
        // The walk estimate is bias + (gyro scale − 1) · mean turn rate: two turns the
        // same way at ~30 deg/s make a 1 % scale error (MPU6050: +-3 %) look like
        // 0.3 deg/s of bias (measured: 0.19 deg/s since the mapping reverses gyro y; 0.47
        // before). Tolerance: 3 % of the mean rate plus 3 sigma.
        const double meanRate_dps = 720.0 / 24.0;
        std::printf("tolerance %.3f dps\n",
                    0.03 * meanRate_dps + 3 * walk.gyroWalk.sigma_rps * 180 / kPi);
        QVERIFY(std::abs(d) < 0.03 * meanRate_dps + 3 * walk.gyroWalk.sigma_rps * 180 / kPi);
    }
};

QTEST_GUILESS_MAIN(TestCalibrationReal)
#include "test_calibration_real.moc"
