// Calibration math, verdicts, gyro bias, profiles, step length, mounting (issue 5).
// Targets: docs/validation-calibration.md.
#include <QtTest>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <random>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/calibration/compass_fit.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/calibration/step_length.hpp"
#include "pednav/core/sim.hpp"
#include "test_support.hpp"

using namespace pednav;
using namespace pednav::calibration;

namespace {

using test::kDeg;
using test::kPi;
constexpr double kEarth_uT = 47.5;

double wrapPi(double a) {
    return a - 2 * kPi * std::round(a / (2 * kPi));
}

/// A hand-tumbled unit: uniformly random attitudes, hard iron up to 2x the
/// Earth field, scale 0.7-1.3, a little symmetric soft iron, 0.3 uT noise and
/// a share of disturbed samples.
struct Tumble {
    std::vector<Eigen::Vector3d> raw;
    Eigen::Vector3d hardIron;
    Eigen::Matrix3d distortion;  // raw = distortion * b + hardIron
};
Tumble tumble(std::uint64_t seed, int n, double outlierShare) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0), sc(0.7, 1.3);
    std::normal_distribution<double> g(0.0, 1.0);
    Tumble t;
    for (int k = 0; k < 3; ++k) t.hardIron[k] = 2.0 * kEarth_uT / std::sqrt(3.0) * u(rng);
    Eigen::Matrix3d soft = Eigen::Matrix3d::Identity();
    soft(0, 1) = soft(1, 0) = 0.05 * u(rng);
    soft(0, 2) = soft(2, 0) = 0.05 * u(rng);
    soft(1, 2) = soft(2, 1) = 0.05 * u(rng);
    t.distortion = Eigen::Vector3d(sc(rng), sc(rng), sc(rng)).asDiagonal() * soft;
    const Eigen::Vector3d earth(kEarth_uT * std::cos(63 * kDeg), 0,
                                -kEarth_uT * std::sin(63 * kDeg));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
        const Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
        const Eigen::Vector3d b = q.normalized().toRotationMatrix().transpose() * earth;
        Eigen::Vector3d m =
            t.distortion * b + t.hardIron + 0.3 * Eigen::Vector3d(g(rng), g(rng), g(rng));
        if (u01(rng) < outlierShare) m += 25.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        t.raw.push_back(m);
    }
    return t;
}

/// The calibration-circle scenario with the harsher unit errors: hard
/// iron up to 2x the Earth field, scale factors 0.7-1.3, tilt up to 25°.
sim::ScenarioSettings harshCircle(std::uint64_t seed) {
    sim::ScenarioSettings s = sim::scenario("calibration-circle", seed);
    std::mt19937_64 rng(seed * 7919 + 17);
    std::uniform_real_distribution<double> u(-1.0, 1.0), sc(0.7, 1.3);
    for (int k = 0; k < 3; ++k) {
        s.mag.hardIron_uT[k] = 2.0 * kEarth_uT / std::sqrt(3.0) * u(rng);
        s.mag.scale[k] = sc(rng);
    }
    s.tilt_deg = 25.0 * u(rng);
    s.roll_deg = 5.0 * u(rng);
    return s;
}

struct HeadingErrors {
    /// Calibrated vs true sensor field, both levelled by the calibration's levelling
    /// (what the navigator uses: the tilt is constant on the trunk): the calibration's error.
    double calibration_rms_deg = 0;
    /// The same, both levelled by the true (swaying) attitude: adds the 2-D model's blind
    /// spot, the unobservable vertical hard iron leaking through the trunk sway.
    double calibrationTrueAttitude_rms_deg = 0;
    double endToEnd_rms_deg = 0;   ///< compass (fixed calibration levelling) vs true azimuth
    double endToEnd_mean_deg = 0;  ///< its constant part
};

double azimuthEnu(const Eigen::Vector3d& v) {
    return std::atan2(v.x(), v.y());
}

/// Heading errors on the walk after the calibration turn (t > tEnd), against the
/// simulator's attitude at every sample (track[i].attitude: sensor to ENU).
HeadingErrors headingErrors(const sim::SimulatedWalk& w, const sim::ScenarioSettings& s,
                            const CalibrationResult& r, double tEnd) {
    const auto samples = samplesFromRecording(w.recording);
    const Eigen::Matrix3d& R = r.R_level_sensor;
    const double dec = s.mag.declination_deg * kDeg;
    double ss = 0, st = 0, se = 0, me = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        if (samples[i].time_s <= tEnd) continue;
        const auto& q = w.track[i].attitude;
        const Eigen::Matrix3d A = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
        const Eigen::Vector3d raw = samples[i].mag;
        Eigen::Vector3d truth;
        for (int k = 0; k < 3; ++k) truth[k] = (raw[k] - s.mag.hardIron_uT[k]) / s.mag.scale[k];
        const Eigen::Vector3d c = r.matrix_sensor * (raw - r.offset_sensor);
        const double e = wrapPi(azimuthFromLevel(R * c) - azimuthFromLevel(R * truth));
        ss += e * e;
        const double et = wrapPi(azimuthEnu(A * c) - azimuthEnu(A * truth));
        st += et * et;
        const double psi = azimuthFromLevel(R * c) + dec;
        const double psiTrue = azimuthEnu(A * (R.transpose() * Eigen::Vector3d::UnitX()));
        const double ee = wrapPi(psi - psiTrue);
        se += ee * ee;
        me += ee;
        ++n;
    }
    HeadingErrors h;
    const double dn = static_cast<double>(std::max<std::size_t>(n, 1));
    h.calibration_rms_deg = std::sqrt(ss / dn) / kDeg;
    h.calibrationTrueAttitude_rms_deg = std::sqrt(st / dn) / kDeg;
    h.endToEnd_rms_deg = std::sqrt(se / dn) / kDeg;
    h.endToEnd_mean_deg = me / dn / kDeg;
    return h;
}

double calibrationEnd(const Recording& rec) {
    // End of the walked calibration turn.
    return rec.truth.turns.empty() ? rec.time_s.back() : rec.truth.turns.front().end_s;
}

Recording until(const Recording& rec, double tEnd) {
    Recording out = rec;
    std::size_t n = 0;
    while (n < rec.size() && rec.time_s[n] <= tEnd) ++n;
    out.time_s.resize(n);
    for (auto& c : out.channels)
        for (auto& a : c.axes) a.resize(n);
    return out;
}

}  // namespace

class TestCalibration : public QObject {
    Q_OBJECT
  private slots:
    void ellipsoidRecoversOffsets() {
        double worst = 0, worstRes = 0;
        for (std::uint64_t seed = 1; seed <= 10; ++seed) {
            const Tumble t = tumble(seed, 3000, 0.02);
            const NormFit f = fitEllipsoid(t.raw);
            QVERIFY2(f.ok, f.failure.c_str());
            const double err = (f.offset - t.hardIron).norm() / kEarth_uT;
            worst = std::max(worst, err);
            worstRes = std::max(worstRes, f.residualPct);
            QVERIFY2(
                err < 0.01,
                qPrintable(
                    QString("seed %1: offset error %2 % of the field").arg(seed).arg(100 * err)));
            // The calibrated field is the true one up to a global scale and a rotation
            // (the distortion is not symmetric): W·distortion is a scaled rotation.
            const Eigen::Matrix3d M = f.matrix * t.distortion;
            const Eigen::Matrix3d Mn = M / std::cbrt(M.determinant());
            QVERIFY((Mn.transpose() * Mn - Eigen::Matrix3d::Identity()).norm() < 0.02);
            QVERIFY(f.residualPct < 1.0);
            QVERIFY(f.inliers < f.samples);  // the disturbed samples were down-weighted
        }
        std::printf("ellipsoid: worst offset error %.3f %% of the field, worst residual %.3f %%\n",
                    100 * worst, worstRes);
    }

    void outliersDoNotSpoilTheFit() {
        const Tumble clean = tumble(42, 2000, 0.0);
        const Tumble dirty = tumble(42, 2000, 0.05);
        const NormFit a = fitEllipsoid(clean.raw), b = fitEllipsoid(dirty.raw);
        QVERIFY(a.ok && b.ok);
        QVERIFY((a.offset - b.offset).norm() < 0.005 * kEarth_uT);
        QVERIFY(b.residualAllPct > 3 * b.residualPct);  // the outliers are there, and ignored
    }

    void sphereFitLeavesSoftIron() {
        const Tumble t = tumble(3, 2000, 0.0);
        const NormFit s = fitSphere(t.raw), e = fitEllipsoid(t.raw);
        QVERIFY(s.ok && e.ok);
        QVERIFY(s.residualPct > 5 * e.residualPct);
    }

    void simulatedCirclesHeading() {
        double worstCal = 0, worstStep = 0, worstAligned = 0;
        for (std::uint64_t seed = 1; seed <= 10; ++seed) {
            const sim::ScenarioSettings s = harshCircle(seed);
            const sim::SimulatedWalk w = sim::simulate(s);
            const double tEnd = calibrationEnd(w.recording);
            const Recording cal = until(w.recording, tEnd);
            CalibrationSettings cs;
            cs.model = CompassModel::Ellipse2DRotated;
            const CalibrationResult r = calibrateRecording(cal, cs);
            QVERIFY2(r.valid, r.fit.failure.c_str());
            // Levelling::Auto keeps the walk's one tilt on a walked circle: each sample's
            // own gravity carries the step accelerations (docs/validation-calibration.md).
            QCOMPARE(r.levelling, Levelling::Walk);
            QVERIFY(r.otherLevellingResidualPct > r.swayFreeResidualPct);
            const HeadingErrors h = headingErrors(w, s, r, tEnd);
            cs.model = CompassModel::Ellipse2D;
            const CalibrationResult ra = calibrateRecording(cal, cs);
            const HeadingErrors ha = headingErrors(w, s, ra, tEnd);
            std::printf(
                "seed %2d: tilt %5.1f, verdict %-8s residual %.2f %% (%.2f %% beyond the sway, "
                "vertical field %.1f uT) coverage %.0f %% "
                "cond %.1f | heading rms (calibration) %.3f deg (true attitude %.2f), end to end "
                "%.2f deg "
                "(mean %.2f) | published ellipse2d %.2f deg, verdict %s\n",
                int(seed), s.tilt_deg, verdictName(r.verdict), r.residualPct, r.swayFreeResidualPct,
                r.swayVerticalField, r.coveragePct, r.condition, h.calibration_rms_deg,
                h.calibrationTrueAttitude_rms_deg, h.endToEnd_rms_deg, h.endToEnd_mean_deg,
                ha.calibration_rms_deg, verdictName(ra.verdict));
            for (const auto& why : r.reasons) std::printf("    reason: %s\n", why.c_str());
            worstCal = std::max(worstCal, h.calibration_rms_deg);
            worstStep = std::max(worstStep, h.endToEnd_rms_deg);
            worstAligned = std::max(worstAligned, ha.calibration_rms_deg);
            QVERIFY2(h.calibration_rms_deg <= 0.5,
                     qPrintable(QString("seed %1: %2 deg").arg(seed).arg(h.calibration_rms_deg)));
            QCOMPARE(r.verdict, Verdict::Good);
            QVERIFY(r.coveragePct >= 99.0);
            QVERIFY(std::abs(r.fieldNorm) > 0);
        }
        std::printf(
            "circles: worst heading rms %.3f deg (calibration), %.2f deg end to end; "
            "published axis-aligned model worst %.2f deg\n",
            worstCal, worstStep, worstAligned);
    }

    void reversedGyroAxisIsFound() {
        // GyroFieldAgreement on walked calibration circles: the gyro as simulated agrees with
        // the calibrated field's rotation, no warning; with one of its axes reversed (a
        // mapping's sign wrong) the check names that axis, and the field calibration is the
        // same. The 2-D model compares the rate about the vertical only: z reversed is what it
        // can see on a unit tilted by at most 25°.
        for (std::uint64_t seed = 1; seed <= 10; ++seed) {
            const sim::ScenarioSettings s = harshCircle(seed);
            const sim::SimulatedWalk w = sim::simulate(s);
            const Recording cal = until(w.recording, calibrationEnd(w.recording));
            const CalibrationResult r = calibrateRecording(cal, {});
            const GyroFieldAgreement& g = r.gyroAgreement;
            QVERIFY(g.valid);
            QCOMPARE(g.best, 0);
            std::printf("seed %d: agreement %+.2f as simulated\n", int(seed), g.correlation[0]);
            QVERIFY2(g.correlation[0] > 0.5, qPrintable(QString::number(g.correlation[0])));
            QVERIFY(r.warnings.empty());
            const Recording reversed = test::withAxisReversed(cal, ChannelKind::AngularRate, 2);
            const CalibrationResult rz = calibrateRecording(reversed, {});
            std::printf(
                "seed %d: agreement %+.2f as simulated; z reversed: %+.2f as given, best "
                "'%s' %+.2f\n",
                int(seed), g.correlation[0], rz.gyroAgreement.correlation[0],
                reversedAxesName(rz.gyroAgreement.best).c_str(),
                rz.gyroAgreement.correlation[std::size_t(rz.gyroAgreement.best)]);
            QCOMPARE(rz.gyroAgreement.best, 4);
            QCOMPARE(rz.warnings.size(), std::size_t(1));
            QVERIFY(rz.warnings.front().find("gyro's z axis were reversed") != std::string::npos);
            QVERIFY((rz.offset_sensor - r.offset_sensor).norm() < 1e-9);
            // The profile keeps the warning.
            const Profile p = profileFromJson(profileToJson(profileFromResult(rz, "sim")));
            QCOMPARE(p.warnings, rz.warnings);
            QVERIFY(profileToJson(profileFromResult(r, "sim")).find("\"warnings\"") ==
                    std::string::npos);  // no key without a warning
        }
    }

    void swayIsTakenOutOfTheResidual() {
        // CalibrationSettings::swayWindow_s: on a walked circle much of the residual is the
        // vertical field the trunk's sway tilts into the levelled plane; the gyro measures
        // the sway, and the regression's coefficient is that vertical field. A field error
        // the sway does not explain stays in the residual the verdict reads.
        const double vertical_uT = kEarth_uT * std::sin(63.0 * kDeg);  // the simulator's dip
        for (std::uint64_t seed = 1; seed <= 5; ++seed) {
            sim::ScenarioSettings s = harshCircle(seed);
            s.gait.accelerationLean = 0.84;  // the trunk IPOL measured (docs/validation.md)
            s.gait.decelerationLean = 0.61;
            const sim::SimulatedWalk w = sim::simulate(s);
            const Recording cal = until(w.recording, calibrationEnd(w.recording));
            const CalibrationResult r = calibrateRecording(cal, {});
            QVERIFY(r.valid && std::isfinite(r.swayFreeResidualPct));
            QVERIFY2(r.swayFreeResidualPct < 0.6 * r.residualPct,
                     qPrintable(QString("seed %1: %2 of %3 %")
                                    .arg(seed)
                                    .arg(r.swayFreeResidualPct)
                                    .arg(r.residualPct)));
            QVERIFY2(std::abs(r.swayVerticalField) > 0.6 * vertical_uT &&
                         std::abs(r.swayVerticalField) < 1.4 * vertical_uT,
                     qPrintable(QString("seed %1: %2 uT").arg(seed).arg(r.swayVerticalField)));
            QCOMPARE(r.verdict, Verdict::Good);
            // Without the gyro the verdict reads the whole residual (the still periods, and so
            // the levelling, are found without the gyro too: not quite the same fit).
            const Recording noGyro = test::withoutChannel(cal, ChannelKind::AngularRate);
            const CalibrationResult rn = calibrateRecording(noGyro, {});
            QVERIFY(std::isnan(rn.swayFreeResidualPct));
            QVERIFY(rn.residualPct > 1.5 * r.swayFreeResidualPct);
            // A field error the sway does not explain: the norm swelling by ±12 % every 5.3 s.
            Recording bad = cal;
            Channel* mag = nullptr;
            for (auto& c : bad.channels)
                if (c.kind == ChannelKind::MagneticField) mag = &c;
            QVERIFY(mag);
            for (std::size_t i = 0; i < bad.size(); ++i) {
                const double f = 1.0 + 0.12 * std::sin(2.0 * kPi * bad.time_s[i] / 5.3);
                for (int k = 0; k < 3; ++k)
                    mag->axes[static_cast<std::size_t>(k)][i] =
                        s.mag.hardIron_uT[k] +
                        f * (mag->axes[static_cast<std::size_t>(k)][i] - s.mag.hardIron_uT[k]);
            }
            const CalibrationResult rb = calibrateRecording(bad, {});
            std::printf(
                "seed %d: residual %.2f %% (%.2f %% beyond the sway); swelling field: %.2f %% "
                "(%.2f %%)\n",
                int(seed), r.residualPct, r.swayFreeResidualPct, rb.residualPct,
                rb.swayFreeResidualPct);
            // The sway takes none of it: what is left is the walk's own residual beyond the
            // sway and the swelling's (12/√2 % rms) together, within 15 %.
            const double expected = std::hypot(r.swayFreeResidualPct, 12.0 / std::sqrt(2.0));
            QVERIFY2(rb.swayFreeResidualPct > 0.85 * expected,
                     qPrintable(QString("seed %1: %2 %, expected about %3 %")
                                    .arg(seed)
                                    .arg(rb.swayFreeResidualPct)
                                    .arg(expected)));
            QVERIFY(rb.swayFreeResidualPct > CalibrationSettings{}.goodResidual_pct);
            QVERIFY(rb.verdict != Verdict::Good);
        }
    }

    void gyroBiasFromWalkAndStill() {
        for (std::uint64_t seed = 1; seed <= 5; ++seed) {
            const sim::ScenarioSettings s = harshCircle(seed);
            const sim::SimulatedWalk w = sim::simulate(s);
            const Recording cal = until(w.recording, calibrationEnd(w.recording));
            const CalibrationResult r = calibrateRecording(cal, {});
            QVERIFY(r.gyroWalk.valid);
            QVERIFY(r.gyroStill.valid);
            // True bias about the vertical: the sensor bias projected on "up".
            const Eigen::Vector3d b(s.gyro.biasX_dps, s.gyro.biasY_dps, s.gyro.bias_dps);
            const Eigen::Vector3d up = r.R_level_sensor.transpose() * Eigen::Vector3d::UnitZ();
            const double truth = up.dot(b) * kDeg;
            const double ew = r.gyroWalk.bias_rps - truth, es = r.gyroStill.bias_rps - truth;
            std::printf(
                "seed %d: gyro bias truth %.3f dps, walk %.3f +- %.3f, still %.3f +- %.3f, "
                "combined %.3f +- %.3f dps\n",
                int(seed), truth / kDeg, r.gyroWalk.bias_rps / kDeg, r.gyroWalk.sigma_rps / kDeg,
                r.gyroStill.bias_rps / kDeg, r.gyroStill.sigma_rps / kDeg,
                r.gyroBias.bias_rps / kDeg, r.gyroBias.sigma_rps / kDeg);
            QVERIFY(std::abs(ew) < 4 * r.gyroWalk.sigma_rps + 0.03 * kDeg);
            QVERIFY(std::abs(es) < 4 * r.gyroStill.sigma_rps + 0.03 * kDeg);
            QVERIFY(std::abs(r.gyroBias.bias_rps - truth) < 0.05 * kDeg);
        }
    }

    void incrementalVerdictDoesNotFlicker() {
        const sim::ScenarioSettings s = harshCircle(4);
        const sim::SimulatedWalk w = sim::simulate(s);
        const Recording cal = until(w.recording, calibrationEnd(w.recording));
        CalibrationSettings cs;
        cs.refitEvery = 25;
        Calibrator c(cs);
        int changes = 0;
        Verdict last = Verdict::Bad;
        bool first = true;
        for (const auto& smp : samplesFromRecording(cal)) {
            if (c.add(smp)) {
                if (!first && c.result().verdict != last) ++changes;
                last = c.result().verdict;
                first = false;
            }
        }
        c.refit();
        QCOMPARE(c.result().verdict, Verdict::Good);
        QVERIFY2(changes <= 2, qPrintable(QString("%1 verdict changes").arg(changes)));
        const CalibrationResult batch = calibrateRecording(cal, cs);
        QVERIFY((batch.offset_sensor - c.result().offset_sensor).norm() < 0.05);

        // The axis check's warning, fed the same way with gyro z reversed: raised once the
        // field has turned far enough, then held (latched) to the end.
        const Recording reversed = test::withAxisReversed(cal, ChannelKind::AngularRate, 2);
        Calibrator cr(cs);
        int raised = 0, cleared = 0;
        bool warned = false;
        for (const auto& smp : samplesFromRecording(reversed)) {
            if (!cr.add(smp)) continue;
            const bool now = !cr.result().warnings.empty();
            raised += now && !warned;
            cleared += warned && !now;
            warned = now;
        }
        QCOMPARE(raised, 1);
        QCOMPARE(cleared, 0);
        QVERIFY(cr.refit().warnings.size() == 1);
        QVERIFY(c.result().warnings.empty());  // the gyro as simulated: none
    }

    void liveRefitsThinOutAsTheBufferGrows() {
        // CalibrationSettings::refitGrowthFraction: a refit reads every sample received, so a
        // long live feed refits every `refitEvery` samples at first, then every fraction of
        // the buffer; the result at the end is the same fit.
        const sim::SimulatedWalk w = sim::simulate(harshCircle(2));
        const std::vector<ImuSample> all = samplesFromRecording(w.recording);
        CalibrationSettings fixed;
        fixed.refitGrowthFraction = 0.0;
        CalibrationSettings growing;
        growing.refitGrowthFraction = 0.05;
        Calibrator a(fixed), b(growing);
        int refitsA = 0, refitsB = 0;
        for (const auto& smp : all) {
            refitsA += a.add(smp);
            refitsB += b.add(smp);
        }
        const double n = static_cast<double>(all.size());
        std::printf("%zu samples: %d refits every 50, %d with the 5 %% growth rule\n", all.size(),
                    refitsA, refitsB);
        QCOMPARE(refitsA, int(all.size() / 50));
        // 50 at a time up to 1000 samples, then ×1.05: about 20 + ln(n / 1000) / ln(1.05).
        QVERIFY(refitsB <= 20 + int(std::log(n / 1000.0) / std::log(1.05)) + 2);
        QVERIFY(refitsB < refitsA / 2);
        const CalibrationResult& ra = a.refit();
        const CalibrationResult& rb = b.refit();
        QVERIFY((ra.offset_sensor - rb.offset_sensor).norm() < 1e-9);
        QCOMPARE(ra.rawVerdict, rb.rawVerdict);  // (the held verdict depends on the refits seen)
    }

    void hysteresisHoldsNearThreshold() {
        CalibrationSettings s;
        CalibrationResult r;
        r.valid = true;
        r.model = CompassModel::Ellipse2DRotated;
        r.coveragePct = 100;
        r.residualPct = 1;
        r.headingError_deg = 0.5;
        r.fieldNorm = 45;
        r.horizontalNorm = 20;
        r.condition = 5;
        QCOMPARE(classify(r, s, 0, nullptr), Verdict::Good);
        r.residualPct = s.goodResidual_pct * 1.05;  // just over the good limit
        std::vector<std::string> why;
        QCOMPARE(classify(r, s, 0, &why), Verdict::Marginal);
        QVERIFY(!why.empty() && why.front().find("residual") != std::string::npos);
        QCOMPARE(classify(r, s, s.hysteresisMargin, nullptr), Verdict::Good);  // held
        // With a gyro the verdict reads the residual beyond the trunk's sway.
        r.swayFreeResidualPct = 1.0;
        QCOMPARE(classify(r, s, 0, nullptr), Verdict::Good);
        r.swayFreeResidualPct = s.goodResidual_pct * 1.05;
        why.clear();
        QCOMPARE(classify(r, s, 0, &why), Verdict::Marginal);
        QVERIFY(!why.empty() && why.front().find("beyond the trunk's sway") != std::string::npos);
        r.swayFreeResidualPct = NAN;
        r.model = CompassModel::Ellipsoid;
        r.coveragePct = 80;
        r.fieldNorm = 12;
        why.clear();
        QCOMPARE(classify(r, s, 0, &why), Verdict::Bad);
        bool normReason = false;
        for (const auto& m : why) normReason |= m.find("field norm") != std::string::npos;
        QVERIFY(normReason);
        r.model = CompassModel::Ellipse2D;
        r.horizontalNorm = 2;
        QCOMPARE(classify(r, s, 0, nullptr), Verdict::Bad);
    }

    void partialArcIsBad() {
        // Only 70 degrees of turn: too little coverage, ill-conditioned.
        std::mt19937_64 rng(5);
        std::normal_distribution<double> g(0, 0.3);
        Calibrator c;
        for (int i = 0; i < 700; ++i) {
            ImuSample s;
            s.time_s = i * 0.01;
            s.acc_mps2 = {0, 0, 9.81};
            const double psi = 70.0 * kDeg * i / 700.0;
            const Eigen::Vector3d b(21.6 * std::cos(psi), 21.6 * std::sin(psi), -42.3);
            s.mag = Eigen::Vector3d(1.2 * b.x() + 30, 0.8 * b.y() - 20, b.z() + 5) +
                    Eigen::Vector3d(g(rng), g(rng), g(rng));
            c.add(s);
        }
        const CalibrationResult& r = c.refit();
        QCOMPARE(r.verdict, Verdict::Bad);
        bool coverage = false;
        for (const auto& m : r.reasons) coverage |= m.find("coverage") != std::string::npos;
        QVERIFY(coverage);
    }

    void profileRoundTripAndGuard() {
        const sim::ScenarioSettings s = harshCircle(2);
        const sim::SimulatedWalk w = sim::simulate(s);
        const Recording cal = until(w.recording, calibrationEnd(w.recording));
        const CalibrationResult r = calibrateRecording(cal, {});
        Profile p = profileFromResult(r, "sim seed 2");
        p.stepK = 0.48;
        const Profile q = profileFromJson(profileToJson(p));
        QCOMPARE(q.model, p.model);
        QVERIFY((q.matrix - p.matrix).norm() < 1e-9 && (q.offset - p.offset).norm() < 1e-9);
        QCOMPARE(q.verdict, p.verdict);
        QVERIFY(q.gyroBias_dps.has_value() && std::abs(*q.gyroBias_dps - *p.gyroBias_dps) < 1e-9);
        QCOMPARE(*q.stepK, 0.48);
        QVERIFY(std::isfinite(p.swayFreeResidualPct));  // a 3-axis gyro: the sway taken out
        QVERIFY(std::abs(q.swayFreeResidualPct - p.swayFreeResidualPct) < 1e-9);
        Profile noSway = p;  // as written before the key existed, or without a 3-axis gyro
        noSway.swayFreeResidualPct = NAN;
        QVERIFY(std::isnan(profileFromJson(profileToJson(noSway)).swayFreeResidualPct));
        QCOMPARE(p.levelling, std::string("walk"));  // Levelling::Auto kept the walk's tilt
        QCOMPARE(q.levelling, p.levelling);
        Profile byHand = p;
        byHand.levelling = "each-sample";
        QCOMPARE(profileFromJson(profileToJson(byHand)).levelling, std::string("each-sample"));
        std::string badLevelling = profileToJson(byHand);
        badLevelling.replace(badLevelling.find("each-sample"), 11, "sideways");
        bool refused = false;
        try {
            profileFromJson(badLevelling);
        } catch (const InputError&) {
            refused = true;
        }
        QVERIFY(refused);
        for (Levelling l : {Levelling::Walk, Levelling::EachSample, Levelling::Auto})
            QCOMPARE(levellingFromName(levellingName(l)), std::optional<Levelling>(l));
        QVERIFY(!levellingFromName("tilted"));

        const auto dir = std::filesystem::temp_directory_path() / "pednav_test_calibration";
        std::filesystem::create_directories(dir);
        const std::string path = (dir / "unit.json").string();
        std::filesystem::remove(path);
        QCOMPARE(saveProfile(p, path, false), SaveOutcome::Written);
        Profile bad = p;
        bad.verdict = Verdict::Bad;
        bad.reasons = {"too little coverage"};
        QCOMPARE(saveProfile(bad, path, false), SaveOutcome::KeptExisting);
        QCOMPARE(loadProfile(path).verdict, p.verdict);
        QCOMPARE(saveProfile(bad, path, true), SaveOutcome::Written);
        QCOMPARE(loadProfile(path).verdict, Verdict::Bad);
        bool threw = false;
        try {
            profileFromJson("{\"schema\":\"other/1\"}");
        } catch (const InputError&) {
            threw = true;
        }
        QVERIFY(threw);

        // applyProfile calibrates the mag channel in place.
        Recording rec = w.recording;
        applyProfile(p, rec);
        const Channel* m = rec.find(ChannelKind::MagneticField);
        const std::size_t i = rec.size() - 10;
        const Eigen::Vector3d raw(w.recording.find(ChannelKind::MagneticField)->axes[0][i],
                                  w.recording.find(ChannelKind::MagneticField)->axes[1][i],
                                  w.recording.find(ChannelKind::MagneticField)->axes[2][i]);
        const Eigen::Vector3d c = p.matrix * (raw - p.offset);
        QVERIFY(std::abs(m->axes[0][i] - c.x()) < 1e-9 && std::abs(m->axes[2][i] - c.z()) < 1e-9);
        std::filesystem::remove_all(dir);
    }

    void stepLengthFactors() {
        std::mt19937_64 rng(9);
        std::uniform_real_distribution<double> r(3.0, 7.0);
        const double K = 0.47;
        KnownWalk walk;
        for (int i = 0; i < 60; ++i) {
            StepAmplitude a{StepType::Forward, r(rng)};
            walk.length_m += K * std::pow(a.verticalRange_mps2, 0.25);
            walk.steps.push_back(a);
        }
        const StepLengthFactors f = fitStepFactors(walk);
        QVERIFY(std::abs(f.forwardK - K) < 1e-9);
        QCOMPARE(f.source, std::string("walk"));
        QVERIFY(f.backwardK < f.forwardK && f.lateralK < f.forwardK);
        // Per-type factors from walks with different mixtures.
        const double Kb = 0.3, Kl = 0.25;
        std::vector<KnownWalk> walks(3);
        for (int w = 0; w < 3; ++w)
            for (int i = 0; i < 30; ++i) {
                const StepType t = i % 3 == w   ? StepType::Backward
                                   : i % 4 == 0 ? StepType::Left
                                                : StepType::Forward;
                StepAmplitude a{t, r(rng)};
                const double k = t == StepType::Forward ? K : t == StepType::Backward ? Kb : Kl;
                walks[static_cast<std::size_t>(w)].length_m +=
                    k * std::pow(a.verticalRange_mps2, 0.25);
                walks[static_cast<std::size_t>(w)].steps.push_back(a);
            }
        const StepLengthFactors g = fitStepFactors(walks);
        QCOMPARE(g.source, std::string("walks"));
        QVERIFY(std::abs(g.forwardK - K) < 1e-6 && std::abs(g.backwardK - Kb) < 1e-6 &&
                std::abs(g.lateralK - Kl) < 1e-6);
        const StepLengthFactors h = factorsFromHeight(1.80, 5.0);
        QVERIFY(std::abs(h.length_m({StepType::Forward, 5.0}) - 0.415 * 1.80) < 1e-9);
    }

    void levellingOfAnyUnit() {
        // levelRotation: takes up to level z with no yaw (its reference axis in the vertical
        // plane of level x). With sensor x as the reference it is roll about x, then pitch
        // about y (the published levelling, §2); levelReferenceAxis keeps it continuous for a
        // unit standing on its end, where roll and pitch are undefined.
        const Eigen::Vector3d ups[] = {{0.03, -0.05, 1.0},
                                       {0.5, 0.2, 0.8},
                                       {-0.3, 0.9, 0.1},
                                       {0.1, 0.1, -1.0},
                                       {0.99, 0.1, 0.05}};
        for (const auto& up0 : ups) {
            const Eigen::Vector3d u = up0.normalized();
            const Eigen::Matrix3d R = levelRotation(u);
            const double roll = std::atan2(u.y(), u.z());
            const double pitch = std::atan2(-u.x(), std::hypot(u.y(), u.z()));
            const Eigen::Matrix3d published = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                                  .toRotationMatrix();
            QVERIFY((R - published).norm() < 1e-12);
            QVERIFY((R * u - Eigen::Vector3d::UnitZ()).norm() < 1e-12);
            QVERIFY((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
        }
        // A unit with x up (within 30°) is levelled about sensor y; 1° of sway around that
        // attitude moves the levelling by about 1°, never by a jump.
        QCOMPARE(levelReferenceAxis(Eigen::Vector3d(0.9, 0.2, 0.3)), Eigen::Vector3d(0, 1, 0));
        QCOMPARE(levelReferenceAxis(Eigen::Vector3d(0.8, 0.2, 0.6)), Eigen::Vector3d(1, 0, 0));
        const Eigen::Vector3d xUp(1.0, 0.0, 0.0);
        const Eigen::Vector3d ref = levelReferenceAxis(xUp);
        const Eigen::Matrix3d R0 = levelRotation(xUp, ref);
        for (int k = 0; k < 36; ++k) {
            const double a = k * 10.0 * kPi / 180.0;
            const Eigen::Vector3d tilted =
                Eigen::AngleAxisd(1.0 * kPi / 180.0,
                                  Eigen::Vector3d(0.0, std::cos(a), std::sin(a))) *
                xUp;
            const Eigen::Matrix3d R = levelRotation(tilted, ref);
            const double angle = Eigen::AngleAxisd(R * R0.transpose()).angle() * 180.0 / kPi;
            QVERIFY2(angle < 1.01, qPrintable(QString::number(angle)));
            // With sensor x as the reference the same sway turns the level frame by up to 180°.
        }
        const Eigen::Vector3d swayY =
            Eigen::AngleAxisd(1.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) * xUp;
        const Eigen::Vector3d swayZ =
            Eigen::AngleAxisd(1.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()) * xUp;
        QVERIFY(Eigen::AngleAxisd(levelRotation(swayY) * levelRotation(swayZ).transpose()).angle() >
                kPi / 4);
    }
    void mountingFromWalk() {
        for (double yaw : {0.0, 90.0, 180.0, 270.0}) {
            sim::ScenarioSettings s = sim::scenario("parking-loop", 3);
            s.mountingYaw_deg = yaw;
            s.dipoles.clear();
            const sim::SimulatedWalk w = sim::simulate(s);
            const auto samples = samplesFromRecording(w.recording);
            std::vector<double> t;
            std::vector<Eigen::Vector3d> a;
            Eigen::Vector3d g = Eigen::Vector3d::Zero();
            for (const auto& x : samples) {
                t.push_back(x.time_s);
                a.push_back(x.acc_mps2);
                g += x.acc_mps2;
            }
            const MountingEstimate m = estimateMounting(t, a, levelRotation(g.normalized()));
            const Mounting expect = yaw == 0     ? Mounting::PlusX
                                    : yaw == 90  ? Mounting::PlusY
                                    : yaw == 180 ? Mounting::MinusX
                                                 : Mounting::MinusY;
            std::printf(
                "mounting yaw %.0f: estimated %s (%.1f deg off the axis, anisotropy %.1f, "
                "sign confidence %.2f)\n",
                yaw, mountingName(m.nearestAxis), m.angleToAxis_deg, m.anisotropy,
                m.signConfidence);
            QVERIFY(m.ok);
            QCOMPARE(mountingName(m.nearestAxis), mountingName(expect));
        }
    }
};

QTEST_GUILESS_MAIN(TestCalibration)
#include "test_calibration.moc"
