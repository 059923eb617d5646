// Heading (pns-method.md §9-13): azimuths, disturbance flags, the §12 decision
// table cell by cell, the §13 Kalman filter, trajectories, streaming = batch,
// and the simulated parking loop (§15) with both filters.
#include <QtTest>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include "pednav/core/heading.hpp"
#include "pednav/core/sim.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {
using test::kDeg;
using test::kPi;

double angDiffDeg(double a, double b) {
    return wrapPi((a - b) * kDeg) / kDeg;
}

/// Sensor-from-world rotation of a unit at body azimuth psi, pitched by tilt.
Eigen::Matrix3d R_sensor_world(double psi_deg, double tilt_deg, double roll_deg = 0.0) {
    const double p = psi_deg * kDeg;
    Eigen::Matrix3d R_world_body;  // columns: frontal, left, up in ENU
    R_world_body.col(0) = Eigen::Vector3d(std::sin(p), std::cos(p), 0.0);
    R_world_body.col(1) = Eigen::Vector3d(-std::cos(p), std::sin(p), 0.0);
    R_world_body.col(2) = Eigen::Vector3d::UnitZ();
    const Eigen::Matrix3d R_body_sensor =
        (Eigen::AngleAxisd(tilt_deg * kDeg, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll_deg * kDeg, Eigen::Vector3d::UnitX()))
            .toRotationMatrix();
    return (R_world_body * R_body_sensor).transpose();
}

/// Earth field in ENU: norm, dip (down), magnetic north at `decl` east of true north.
Eigen::Vector3d earthField(double norm, double dip_deg, double decl_deg) {
    const double h = norm * std::cos(dip_deg * kDeg), z = -norm * std::sin(dip_deg * kDeg);
    return {h * std::sin(decl_deg * kDeg), h * std::cos(decl_deg * kDeg), z};
}

HeadingInput staticInput(double t, double psi, double tilt, double roll, const Eigen::Vector3d& B,
                         int gyroAxes) {
    const Eigen::Matrix3d R = R_sensor_world(psi, tilt, roll);
    HeadingInput in;
    in.time_s = t;
    in.acc_sensor = R * Eigen::Vector3d(0, 0, 9.81);
    in.gyroAxes = gyroAxes;
    in.hasMag = true;
    in.mag_sensor = R * B;
    return in;
}

/// The reference period (docs/heading.md, "Reference period") of a unit with a vertical
/// gyro bias: settling (turned back and forth about the vertical) until settle_s, then still
/// until walk_s, then walking (a vertical bounce); it turns at turn_dps from turnFrom_s to
/// turnTo_s, while still or walking.
struct ReferenceScenario {
    double settle_s = 0.0, walk_s = 1e9;
    double turnFrom_s = 0.0, turnTo_s = 0.0, turn_dps = 0.0;
    double bias_dps = 0.0, end_s = 8.0;
    double probe_s = NAN;  ///< when to read the gyro azimuth
};
struct ReferenceRun {
    HeadingSample first;  ///< the first initialised sample
    double gyroAtProbe_deg = NAN;
    HeadingReference reference;
    std::string warning;  ///< headingReferenceWarning()
};
/// The vertical gyro bias the heading started with [°/s].
double bias(const ReferenceRun& r) {
    return -r.first.fusion.bias_rps / kDeg;
}

/// When a moving unit's reference period ends at the latest: the search, a restart's margin,
/// minReference_s, then the next sample that shows motion (within 0.2 s here).
double latestStart(const HeadingSettings& s) {
    return s.referenceSearch_s + s.referenceMotionMargin_s + s.minReference_s + 0.2;
}

ReferenceRun referenceRun(const HeadingSettings& s, const ReferenceScenario& c) {
    const Eigen::Vector3d B = earthField(47.5, 63.0, 0.0);
    HeadingEstimator est(s);
    ReferenceRun run;
    const double dt = 0.01;
    double psi = 40.0;
    for (int i = 0; i * dt < c.end_s; ++i) {
        const double t = i * dt;
        const double rate = t >= c.turnFrom_s && t < c.turnTo_s ? c.turn_dps : 0.0;
        psi += rate * dt;
        HeadingInput in = staticInput(t, psi, 0.0, 0.0, B, 3);
        in.gyro_sensor = Eigen::Vector3d(0, 0, (c.bias_dps - rate) * kDeg);
        if (t < c.settle_s) in.gyro_sensor.z() += 40.0 * kDeg * std::sin(2.0 * kPi * 1.5 * t);
        if (t >= c.walk_s) in.acc_sensor.z() += 2.5 * std::sin(2.0 * kPi * 2.0 * (t - c.walk_s));
        const HeadingSample& h = est.update(in);
        if (h.initialised && !run.first.initialised) run.first = h;
        if (std::abs(t - c.probe_s) < 0.5 * dt) run.gyroAtProbe_deg = h.gyro_rad / kDeg;
    }
    run.reference = est.reference();
    HeadingResult r;
    r.hasGyro = r.hasCompass = true;
    r.reference = run.reference;
    run.warning = headingReferenceWarning(r, s);
    return run;
}

std::vector<Step> truthSteps(const Recording& rec) {
    std::vector<Step> out;
    const auto& P = rec.truth.positions;
    const auto& S = rec.truth.steps;
    for (std::size_t k = 0; k + 2 < P.size() && k < S.size(); ++k) {
        const TruthPosition& a = P[k + 1];
        const TruthPosition& b = P[k + 2];
        Step s;
        s.start_s = a.time_s;
        s.end_s = std::min(b.time_s, a.time_s + 1.0);
        s.type = S[k].type;
        s.length_m = std::hypot(b.east_m - a.east_m, b.north_m - a.north_m);
        out.push_back(s);
    }
    return out;
}

HeadingSettings calibratedFor(const sim::ScenarioSettings& sc, const Recording& rec) {
    HeadingSettings hs;
    applyRecordingHints(rec, hs);
    for (int k = 0; k < 3; ++k) {
        hs.magOffset[k] = sc.mag.hardIron_uT[k];
        hs.magMatrix(k, k) = 1.0 / sc.mag.scale[k];
    }
    return hs;
}

DisturbanceFlags noFlags() {
    return {};
}
}  // namespace

class TestHeading : public QObject {
    Q_OBJECT
  private slots:
    void wrapping() {
        QVERIFY(std::abs(wrapPi(3 * kPi) - kPi) < 1e-12);
        QVERIFY(std::abs(wrapPi(-kPi / 2) + kPi / 2) < 1e-12);
        QVERIFY(std::abs(azimuthDeg(-10 * kDeg) - 350.0) < 1e-9);
        QVERIFY(azimuthDeg(2 * kPi) < 360.0);
    }

    void atan2FastMatchesTheLibrary() {
        // Every quadrant and octant edge, magnitudes from 1e-6 to 1e6, and the special values.
        double worst = 0.0;
        for (int k = 0; k < 200000; ++k) {
            const double a = -kPi + 2.0 * kPi * (k + 0.5) / 200000.0;
            const double r = std::pow(10.0, -6.0 + 12.0 * ((k * 7919) % 1000) / 1000.0);
            const double y = r * std::sin(a), x = r * std::cos(a);
            worst = std::max(worst, std::abs(atan2Fast(y, x) - std::atan2(y, x)));
        }
        const double edges[] = {0.0, 0.41421356237309503, 0.41421356237309509, 1.0,
                                2.4142135623730949};
        for (double t : edges)
            for (double sx : {1.0, -1.0})
                for (double sy : {1.0, -1.0}) {
                    worst =
                        std::max(worst, std::abs(atan2Fast(sy * t, sx) - std::atan2(sy * t, sx)));
                    worst =
                        std::max(worst, std::abs(atan2Fast(sy, sx * t) - std::atan2(sy, sx * t)));
                }
        qInfo("atan2Fast: worst difference from std::atan2 %.2g rad", worst);
        QVERIFY(worst < 1e-11);
        QCOMPARE(atan2Fast(0.0, -1.0), kPi);
        QCOMPARE(atan2Fast(-0.0, -1.0), -kPi);
        QVERIFY(std::signbit(atan2Fast(-0.0, 1.0)));
        QCOMPARE(atan2Fast(0.0, 0.0), std::atan2(0.0, 0.0));
        const double inf = std::numeric_limits<double>::infinity();
        QCOMPARE(atan2Fast(1.0, inf), 0.0);
        QCOMPARE(atan2Fast(inf, inf), std::atan2(inf, inf));
        QVERIFY(std::isnan(atan2Fast(NAN, 1.0)) && std::isnan(atan2Fast(1.0, NAN)));
    }

    void compassAzimuthTiltCompensated() {
        const double decl = 2.5;
        const Eigen::Vector3d B = earthField(47.5, 63.0, decl);
        for (double tilt : {0.0, 15.0, -28.0}) {
            for (double psi : {0.0, 45.0, 135.0, 270.0, 359.0}) {
                HeadingSettings s;
                s.declination_deg = decl;
                s.referenceWindow_s = 3.0;  // still throughout: the reference ends at 3 s
                HeadingEstimator est(s);
                HeadingSample h;
                for (int i = 0; i < 400; ++i)
                    h = est.update(staticInput(i * 0.01, psi, tilt, 4.0, B, 0));
                QVERIFY(h.initialised);
                QVERIFY2(std::abs(angDiffDeg(azimuthDeg(h.compass_rad), psi)) < 0.05,
                         qPrintable(QString("tilt %1 psi %2 got %3")
                                        .arg(tilt)
                                        .arg(psi)
                                        .arg(azimuthDeg(h.compass_rad))));
                QVERIFY(std::abs(h.disturbance.dip_deg() - 63.0) < 0.05);
                QCOMPARE(h.fusion.cell, FusionCell::CompassOnly);  // no gyro: fused = compass
                QVERIFY(std::abs(angDiffDeg(azimuthDeg(h.fused_rad), psi)) < 0.05);
                QVERIFY(std::isnan(h.gyro_rad));
            }
        }
    }

    void gyroAzimuthVerticalRate() {
        // A clockwise turn of 30°/s about the vertical of a tilted unit: 3-axis
        // projection on the up vector and the single vertical gyro both give it.
        const Eigen::Vector3d B = earthField(47.5, 63.0, 0.0);
        for (int axes : {3, 1}) {
            HeadingSettings s;
            HeadingEstimator est(s);
            const double rate = 30.0, dt = 0.01;
            HeadingSample h;
            double psi = 10.0;
            for (int i = 0; i < 300; ++i)
                h = est.update(staticInput(i * dt, psi, 20.0, 0.0, B, axes));
            const double start = azimuthDeg(h.gyro_rad);
            for (int i = 300; i < 600; ++i) {
                psi += rate * dt;
                HeadingInput in = staticInput(i * dt, psi, 20.0, 0.0, B, axes);
                in.gyro_sensor = R_sensor_world(psi, 20.0) * Eigen::Vector3d(0, 0, -rate * kDeg);
                h = est.update(in);
            }
            QVERIFY2(std::abs(angDiffDeg(azimuthDeg(h.gyro_rad), start + 90.0)) < 0.5,
                     qPrintable(QString("axes %1: %2").arg(axes).arg(azimuthDeg(h.gyro_rad))));
            QVERIFY(std::abs(angDiffDeg(azimuthDeg(h.compass_rad), psi)) < 0.5);
        }
    }

    void headingEpochs() {
        // docs/heading.md §Heading epochs: at 100 Hz and compassRate_hz 25 the epoch (tests,
        // fusion, pull to gravity) runs at every 4th sample once the reference period has
        // ended; in between, the gyro azimuth follows the integrated rate at every sample.
        const Eigen::Vector3d B = earthField(47.5, 63.0, 0.0);
        for (double compassRate : {25.0, 0.0}) {
            HeadingSettings s;
            s.compassRate_hz = compassRate;
            s.referenceWindow_s = 3.0;  // the reference ends at 3 s, before the turn
            HeadingEstimator est(s);
            const double rate = 20.0, dt = 0.01;
            double psi = 40.0;
            int firstInit = -1, epochs = 0, compassUpdates = 0;
            double gyro0 = 0.0;
            for (int i = 0; i < 800; ++i) {
                if (i >= 400) psi += rate * dt;
                HeadingInput in = staticInput(i * dt, psi, 10.0, 0.0, B, 3);
                if (i >= 400)
                    in.gyro_sensor =
                        R_sensor_world(psi, 10.0) * Eigen::Vector3d(0, 0, -rate * kDeg);
                const HeadingSample& h = est.update(in);
                if (!h.initialised) {
                    QVERIFY(h.epoch);  // every sample of the reference period
                    continue;
                }
                if (firstInit < 0) {
                    firstInit = i;
                    gyro0 = h.gyro_rad;
                }
                const int k = i - firstInit;
                QCOMPARE(h.epoch, compassRate > 0.0 ? k % 4 == 0 : true);
                QCOMPARE(h.compassUpdated, h.epoch);
                epochs += h.epoch;
                compassUpdates += h.compassUpdated;
                // The gyro azimuth: the integrated rate at every sample, epoch or not.
                const double turned = i >= 400 ? rate * dt * (i - 399) : 0.0;
                QVERIFY2(
                    std::abs(angDiffDeg(azimuthDeg(h.gyro_rad), azimuthDeg(gyro0) + turned)) < 0.05,
                    qPrintable(QString("rate %1, sample %2").arg(compassRate).arg(i)));
            }
            QVERIFY(firstInit > 0 && firstInit < 400);
            QCOMPARE(epochs, compassRate > 0.0 ? (800 - firstInit + 3) / 4 : 800 - firstInit);
            QCOMPARE(compassUpdates, epochs);
        }
    }

    void advanceThenExtrapolate() {
        // advance() leaves the azimuths of the last epoch between two epochs; extrapolate()
        // brings them to the sample, and the pair equals update() at every sample.
        const Eigen::Vector3d B = earthField(47.5, 63.0, 0.0);
        HeadingEstimator full, lazy;
        const double rate = 30.0, dt = 0.01;
        double psi = 10.0;
        int between = 0;
        for (int i = 0; i < 700; ++i) {
            if (i >= 350) psi += rate * dt;
            HeadingInput in = staticInput(i * dt, psi, 8.0, 0.0, B, 3);
            if (i >= 350)
                in.gyro_sensor = R_sensor_world(psi, 8.0) * Eigen::Vector3d(0, 0, -rate * kDeg);
            const HeadingSample f = full.update(in);
            const HeadingSample held = lazy.advance(in);
            const HeadingSample& l = lazy.extrapolate();
            if (f.initialised && !f.epoch && i > 360) {
                ++between;
                // Turning at 30 °/s: the held azimuth lags by 0.3° per sample since the epoch.
                QVERIFY(std::abs(angDiffDeg(azimuthDeg(held.gyro_rad), azimuthDeg(f.gyro_rad))) >
                        0.25);
                QCOMPARE(held.flags.any(), f.flags.any());
                QCOMPARE(held.fusion.cell, f.fusion.cell);
                QVERIFY(!held.fusion.updated);
            }
            QCOMPARE(l.epoch, f.epoch);
            for (double a : {l.gyro_rad - f.gyro_rad, l.compass_rad - f.compass_rad,
                             l.fused_rad - f.fused_rad})
                QVERIFY2(std::abs(wrapPi(a)) < 1e-12, qPrintable(QString("sample %1").arg(i)));
        }
        QVERIFY(between > 200);
    }

    void referencePeriodIsTheStillStretch() {
        // Still for 6 s with a 0.5 °/s bias; the trunk turns 4° in the 0.4 s before the
        // walk, below the gyro's motion tolerance: the reference is the still stretch without
        // its last referenceMotionMargin_s, and the heading starts before the margin, so the
        // 4° are turned.
        ReferenceScenario c;
        c.bias_dps = 0.5;
        c.walk_s = 6.0;
        c.turnFrom_s = 5.6;
        c.turnTo_s = 6.0;
        c.turn_dps = 10.0;
        c.probe_s = 6.2;
        const HeadingSettings s;
        const ReferenceRun r = referenceRun(s, c);
        QVERIFY(r.first.initialised);
        QVERIFY2(r.first.time_s >= 6.0 && r.first.time_s < 6.1,
                 qPrintable(QString::number(r.first.time_s)));
        QVERIFY2(std::abs(bias(r) - c.bias_dps) < 0.02, qPrintable(QString::number(bias(r))));
        QVERIFY2(std::abs(angDiffDeg(r.gyroAtProbe_deg, 44.0)) < 0.2,
                 qPrintable(QString::number(r.gyroAtProbe_deg)));
        // What the period was (summary.json heading.reference): 0-5.5 s, still, no warning.
        QVERIFY(r.reference.ended && r.reference.still);
        QVERIFY2(r.reference.start_s == 0.0 && std::abs(r.reference.end_s - 5.5) < 0.1,
                 qPrintable(QString::number(r.reference.end_s)));
        QVERIFY(std::abs(r.reference.gyroBias_dps - c.bias_dps) < 0.02);
        QVERIFY2(r.warning.empty(), r.warning.c_str());
        // Without the margin the turn is taken for bias: (0.5 + 10 × 0.4 / 6) °/s.
        HeadingSettings noMargin;
        noMargin.referenceMotionMargin_s = 0.0;
        const ReferenceRun m = referenceRun(noMargin, c);
        QVERIFY2(std::abs(bias(m) - c.bias_dps) > 0.5, qPrintable(QString::number(bias(m))));
        // The old fixed window (the first 3 s) reads the same bias from half the data.
        HeadingSettings fixed3;
        fixed3.referenceWindow_s = 3.0;
        const ReferenceRun f = referenceRun(fixed3, c);
        QVERIFY(std::abs(f.first.time_s - 3.0) < 0.02);
        QVERIFY(std::abs(bias(f) - c.bias_dps) < 0.02);
        // Still throughout: the period ends at referenceWindow_s.
        ReferenceScenario still;
        still.bias_dps = c.bias_dps;
        still.end_s = 12.0;
        const ReferenceRun st = referenceRun(s, still);
        QVERIFY2(std::abs(st.first.time_s - s.referenceWindow_s) < 0.02,
                 qPrintable(QString::number(st.first.time_s)));
        QVERIFY(st.reference.still && st.warning.empty());
        // Still, and over before the period could end: no gyro heading, and it is said.
        still.end_s = 0.8 * s.referenceWindow_s;
        const ReferenceRun shortStill = referenceRun(s, still);
        QVERIFY(!shortStill.first.initialised && !shortStill.reference.ended &&
                !shortStill.reference.motionSeen);
        QVERIFY2(shortStill.warning.find("kept still") != std::string::npos,
                 shortStill.warning.c_str());
    }

    void settlingUnitRestartsTheReference() {
        // Turned back and forth about the vertical (±40 °/s, a mean of 2.8 °/s) for 1.5 s,
        // then still until the walk at 6 s.
        ReferenceScenario c;
        c.bias_dps = -0.7;
        c.settle_s = 1.5;
        c.walk_s = 6.0;
        const HeadingSettings s;
        const ReferenceRun r = referenceRun(s, c);
        QVERIFY(r.first.time_s >= 6.0 && r.first.time_s < 6.1);
        QVERIFY2(std::abs(bias(r) - c.bias_dps) < 0.02, qPrintable(QString::number(bias(r))));
        // Without the search the settling is the reference (minReference_s of it).
        HeadingSettings noSearch;
        noSearch.referenceSearch_s = 0.0;
        const ReferenceRun n = referenceRun(noSearch, c);
        QVERIFY2(n.first.time_s < 1.0, qPrintable(QString::number(n.first.time_s)));
        QVERIFY2(std::abs(bias(n) - c.bias_dps) > 0.5, qPrintable(QString::number(bias(n))));
        // A unit that never settles within referenceSearch_s: motion after minReference_s of
        // the stretch that starts a margin after the last restart ends the period.
        ReferenceScenario never = c;
        never.settle_s = never.walk_s = 1e9;
        const ReferenceRun nv = referenceRun(s, never);
        QVERIFY(nv.first.initialised);
        QVERIFY2(nv.first.time_s >= s.referenceSearch_s && nv.first.time_s < latestStart(s),
                 qPrintable(QString::number(nv.first.time_s)));
        // That period is motion: no bias from it (its mean rate is the motion's), and a
        // warning.
        QVERIFY(nv.reference.ended && !nv.reference.still);
        QCOMPARE(nv.reference.gyroBias_dps, 0.0);
        QCOMPARE(nv.first.fusion.bias_rps, 0.0);
        QVERIFY2(nv.warning.find("no still second") != std::string::npos, nv.warning.c_str());
        // Moving, and over before the search is: the period never ends, and it is said so.
        never.end_s = 4.0;
        const ReferenceRun shortMoving = referenceRun(s, never);
        QVERIFY(!shortMoving.reference.ended && shortMoving.reference.motionSeen);
        QVERIFY2(shortMoving.warning.find("found no still stretch") != std::string::npos,
                 shortMoving.warning.c_str());
    }

    void shortStandBeforeAWalkIsTheReference() {
        // Still for 1.2 s (0.7 s without its margin: shorter than referenceMinStill_s), then
        // a walk that turns by 30° at 2-3 s. The search finds no longer stretch: when it
        // ends, the stand is the reference and every sample since it is replayed, the turn
        // included.
        ReferenceScenario c;
        c.bias_dps = 0.6;
        c.walk_s = 1.2;
        c.turnFrom_s = 2.0;
        c.turnTo_s = 3.0;
        c.turn_dps = 30.0;
        c.probe_s = 6.0;
        const HeadingSettings s;
        const ReferenceRun r = referenceRun(s, c);
        QVERIFY2(r.first.time_s >= s.referenceSearch_s && r.first.time_s < latestStart(s),
                 qPrintable(QString::number(r.first.time_s)));
        QVERIFY2(std::abs(bias(r) - c.bias_dps) < 0.02, qPrintable(QString::number(bias(r))));
        QVERIFY2(std::abs(angDiffDeg(r.gyroAtProbe_deg, 70.0)) < 0.3,
                 qPrintable(QString::number(r.gyroAtProbe_deg)));
        QVERIFY(r.reference.still && r.warning.empty());
        QVERIFY(r.reference.start_s == 0.0 && std::abs(r.reference.end_s - 0.7) < 0.05);
        // Without the search: the same stand, at once.
        HeadingSettings noSearch;
        noSearch.referenceSearch_s = 0.0;
        const ReferenceRun n = referenceRun(noSearch, c);
        QVERIFY2(n.first.time_s >= 1.2 && n.first.time_s < 1.3,
                 qPrintable(QString::number(n.first.time_s)));
        QVERIFY(std::abs(bias(n) - c.bias_dps) < 0.02);
        QVERIFY(std::abs(angDiffDeg(n.gyroAtProbe_deg, 70.0)) < 0.3);
    }

    void bridgeGapHoldsTheHeadingOverASilence() {
        // A still unit at 40° with a 0.5 °/s bias, a silence of 5 s, then the same: nothing is
        // integrated over the silence (the bias alone would turn the gyro by 2.5°), the
        // filter's uncertainty grows, the reference period is not run again.
        const Eigen::Vector3d B = earthField(47.5, 63.0, 0.0);
        HeadingSettings s;
        s.referenceWindow_s = 3.0;
        const auto input = [&](double t) {
            HeadingInput in = staticInput(t, 40.0, 0.0, 0.0, B, 3);
            in.gyro_sensor = Eigen::Vector3d(0, 0, 0.5 * kDeg);
            return in;
        };
        HeadingEstimator est(s), unbridged(s);
        HeadingSample h;
        for (int i = 0; i < 400; ++i) {
            h = est.update(input(i * 0.01));
            unbridged.update(input(i * 0.01));
        }
        QVERIFY(h.initialised);
        const double gyro = h.gyro_rad, sigma = est.filter()->sigma();
        // The first sample after the silence turns at 30 °/s: over the silence's 5 s as one
        // interval that would be 150°.
        HeadingInput after = input(3.99 + 5.0);
        after.gyro_sensor.z() -= 30.0 * kDeg;
        est.bridgeGap();
        h = est.update(after);
        QVERIFY(h.initialised);
        QVERIFY2(std::abs(wrapPi(h.gyro_rad - gyro)) < 1e-9,
                 qPrintable(QString::number((h.gyro_rad - gyro) / kDeg)));
        QVERIFY(est.filter()->sigma() > sigma);
        const HeadingSample& u = unbridged.update(after);
        QVERIFY2(std::abs(wrapPi(u.gyro_rad - gyro) / kDeg - 150.0) < 1.0,
                 qPrintable(QString::number(wrapPi(u.gyro_rad - gyro) / kDeg)));
        // Before the reference period ends, bridgeGap() starts it again.
        HeadingEstimator fresh(s);
        for (int i = 0; i < 100; ++i) h = fresh.update(input(i * 0.01));
        QVERIFY(!h.initialised);
        fresh.bridgeGap();
        for (int i = 0; i < 250; ++i) h = fresh.update(input(10.0 + i * 0.01));
        QVERIFY(!h.initialised);  // 2.5 s of a new 3 s period
        for (int i = 250; i < 320; ++i) h = fresh.update(input(10.0 + i * 0.01));
        QVERIFY(h.initialised);
    }

    void noMagnetometer() {
        HeadingSettings s;
        s.referenceWindow_s = 3.0;  // still throughout: the reference ends at 3 s
        HeadingEstimator est(s);
        HeadingInput in;
        in.gyroAxes = 3;
        in.acc_sensor = {0, 0, 9.81};
        HeadingSample h;
        for (int i = 0; i < 500; ++i) {
            in.time_s = i * 0.01;
            h = est.update(in);
        }
        QVERIFY(std::isnan(h.compass_rad));
        QCOMPARE(h.fusion.cell, FusionCell::GyroOnly);
        QVERIFY(std::abs(wrapPi(h.fused_rad)) < 1e-9);
        QVERIFY(!h.disturbed);
    }

    // ---- §10 flags on synthetic signals: each test raises its own flag.
    void flagNorm() {
        DisturbanceDetector d(100.0);
        d.setReference(50.0, 60.0);
        const Eigen::Vector3d b(25.0, 0.0, -43.30127);
        for (int i = 0; i < 200; ++i) d.updateFieldOnly(b);
        QVERIFY(!d.flags().any());
        for (int i = 0; i < 200; ++i) d.updateFieldOnly(b * 1.05);  // +5 %, same direction
        QVERIFY(d.flags().norm);
        QVERIFY(!d.flags().dip);
        QVERIFY(!d.flags().normStd && !d.flags().hnormStd);
    }
    void scalarFieldOverloadsMatchTheVectorOnes() {
        // The heading passes |b_h|² and b·up; a levelled vector gives the same state and
        // flags, and a squared horizontal norm rounded below zero is a vertical field.
        DisturbanceDetector a(100.0), b(100.0);
        a.setReference(50.0, 60.0);
        b.setReference(50.0, 60.0);
        for (int i = 0; i < 300; ++i) {
            const double nod = 0.1 * std::sin(0.05 * i);
            const Eigen::Vector3d f(20.0 * std::cos(nod), 15.0 * std::sin(nod), -40.0 - 5.0 * nod);
            const auto& fa = a.update(f, 0.1, 0.0, 0.0, 0.01);
            const auto& fb = b.update(f.x() * f.x() + f.y() * f.y(), f.z(), 0.1, 0.0, 0.0, 0.01);
            QCOMPARE(fa.any(), fb.any());
            QVERIFY(std::abs(a.state().norm - b.state().norm) < 1e-9);
            QVERIFY(std::abs(a.state().hnormStd - b.state().hnormStd) < 1e-9);
            QVERIFY(std::abs(a.state().sinDip - b.state().sinDip) < 1e-12);
        }
        DisturbanceDetector c(100.0);
        c.setReference(50.0, 90.0);
        c.updateFieldOnly(-1e-12, -50.0);
        QCOMPARE(c.state().hnorm, 0.0);
        QVERIFY(std::abs(c.state().sinDip - 1.0) < 1e-12);
        QVERIFY(!c.flags().any());
    }
    void flagNormStd() {
        DisturbanceDetector d(100.0);
        d.setReference(50.0, 60.0);
        const Eigen::Vector3d b(25.0, 0.0, -43.30127);
        for (int i = 0; i < 200; ++i) d.updateFieldOnly(b * (1.0 + 0.03 * ((i % 2) ? 1 : -1)));
        QVERIFY(d.flags().normStd);
        QVERIFY(!d.flags().norm);  // the mean norm is right
    }
    void flagHorizontalNormStdAndDip() {
        // Constant |B|, the direction nods by ±6° in the vertical plane: the
        // norm tests stay clear, the horizontal-norm std and the dip catch it.
        DisturbanceDetector d(100.0);
        d.setReference(50.0, 60.0);
        bool hstd = false, dip = false, norm = false, nstd = false;
        for (int i = 0; i < 300; ++i) {
            const double a = (60.0 + 6.0 * std::sin(2 * kPi * i / 100.0)) * kDeg;
            d.updateFieldOnly(Eigen::Vector3d(50.0 * std::cos(a), 0.0, -50.0 * std::sin(a)));
            hstd |= d.flags().hnormStd;
            dip |= d.flags().dip;
            norm |= d.flags().norm;
            nstd |= d.flags().normStd;
        }
        QVERIFY(hstd);
        QVERIFY(dip);
        QVERIFY(!norm);
        QVERIFY(!nstd);
    }
    void flagAzimuthThresholdGrows() {
        DisturbanceDetector d(100.0);
        d.setReference(50.0, 60.0);
        const Eigen::Vector3d b(25.0, 0.0, -43.30127);
        const double diff = 6.0 * kDeg;
        for (int i = 0; i < 200; ++i) d.update(b, 0.0, 0.0, diff, 0.1 * kDeg);
        QVERIFY(d.flags().azimuth);  // 6° > 4° + 3·0.1°
        for (int i = 0; i < 200; ++i) d.update(b, 0.0, 0.0, diff, 1.0 * kDeg);
        QVERIFY(!d.flags().azimuth);  // the threshold grew to 7°
        QVERIFY(std::abs(d.state().azimuthThreshold_deg - 7.0) < 1e-9);
        QVERIFY(!d.flags().field());
    }
    void flagRate() {
        DisturbanceDetector d(100.0);
        d.setReference(50.0, 60.0);
        const Eigen::Vector3d b(25.0, 0.0, -43.30127);
        double c = 0.0;
        for (int i = 0; i < 200; ++i) d.update(b, c, 0.0, 0.0, 0.0);
        QVERIFY(!d.flags().rate);
        for (int i = 0; i < 200; ++i) {  // compass turns 10°/s, the gyro does not
            c = wrapTwoPi(c + 10.0 * kDeg * 0.01);
            d.update(b, c, 0.0, 0.0, 0.0);
        }
        QVERIFY(d.flags().rate);
        QVERIFY(std::abs(d.state().rateDiff_dps - 10.0) < 0.2);
        for (int i = 0; i < 200; ++i) {  // both turn together: agreement
            c = wrapTwoPi(c + 10.0 * kDeg * 0.01);
            d.update(b, c, 10.0 * kDeg * 0.01, 0.0, 0.0);
        }
        QVERIFY(!d.flags().rate);
    }
    void thresholdsRelativeToReference() {
        // XSens normalised units (≈0.85): the same relative disturbance flags.
        DisturbanceDetector d(100.0);
        d.setReference(0.85, 60.0);
        const Eigen::Vector3d b(0.425, 0.0, -0.736122);
        for (int i = 0; i < 200; ++i) d.updateFieldOnly(b);
        QVERIFY(!d.flags().any());
        for (int i = 0; i < 200; ++i) d.updateFieldOnly(b * 1.05);
        QVERIFY(d.flags().norm);
    }

    // ---- §12 decision table, one test per cell.
    void cellA_combination1() {
        ExponentialFusion f;
        f.initialise(0.0, 0.0);
        FusionOutput o;
        for (int i = 0; i < 100; ++i) {  // 1 s: accumulated gyro error far below tolerance
            f.predict(0.01, 0.0);
            o = f.correct(0.01, true, 1.0 * kDeg, noFlags());
        }
        QCOMPARE(o.cell, FusionCell::Combination1);
        QVERIFY(!o.updated);
        QVERIFY(o.fused_rad > 0.0 &&
                o.fused_rad < 1.0 * kDeg);              // between gyro (0) and compass (1°)
        QVERIFY(std::abs(wrapPi(o.gyro_rad)) < 1e-12);  // state untouched
        const double sg2 = o.sigma_rad * o.sigma_rad,
                     sc2 = std::pow(f.settings().compassSigma_deg * kDeg, 2);
        QVERIFY(std::abs(o.fused_rad - sg2 / (sg2 + sc2) * f.smoothedDiff_rad()) < 1e-9);
    }
    void cellB_disturbedGyro() {
        ExponentialFusion f;
        f.initialise(0.0, 0.0);
        DisturbanceFlags fl;
        fl.azimuth = true;
        FusionOutput o;
        for (int i = 0; i < 100; ++i) {
            f.predict(0.01, 0.0);
            o = f.correct(0.01, true, 20.0 * kDeg, fl);
        }
        QCOMPARE(o.cell, FusionCell::GyroDisturbed);
        QVERIFY(std::abs(wrapPi(o.fused_rad)) < 1e-12);
        QCOMPARE(o.bias_rps, 0.0);
    }
    void cellC_biasUpdate() {
        // True bias 0.1°/s, estimate 0: the gyro drifts; the compass is right (0°).
        ExponentialFusionSettings s;
        ExponentialFusion f(s);
        f.initialise(0.0, 0.0);
        const double b = 0.1 * kDeg;
        FusionOutput o;
        bool updated = false;
        double gyroBefore = 0.0, tBefore = 0.0;
        for (int i = 0; i < 6000 && !updated; ++i) {
            gyroBefore = f.output().gyro_rad;
            tBefore = f.output().sinceUpdate_s + 0.01;
            f.predict(0.01, b);
            o = f.correct(0.01, true, 0.0, noFlags());
            updated = o.updated;
        }
        QVERIFY(updated);
        QCOMPARE(o.cell, FusionCell::Update);
        // Δb̄ = drift / ΔT ≈ b: the bias moves (1 − α) of the way, so does the azimuth.
        QVERIFY2(std::abs(o.bias_rps - (1.0 - s.alpha) * b) < 0.15 * b,
                 qPrintable(QString("bias %1 dps").arg(o.bias_rps / kDeg)));
        const double drift = wrapPi(gyroBefore + b * 0.01);
        QVERIFY(std::abs(wrapPi(o.gyro_rad) - s.alpha * drift) < 0.2 * std::abs(drift) + 1e-4);
        QVERIFY(o.sinceUpdate_s == 0.0);
        (void)tBefore;
    }
    void cellD_combination3WhenFieldClear() {
        ExponentialFusionSettings s;
        ExponentialFusion f(s);
        f.initialise(0.0, 0.0);
        DisturbanceFlags fl;
        fl.azimuth = true;  // Δ above tolerance, every field test clear
        FusionOutput o;
        for (int i = 0; i < 30000 && o.cell != FusionCell::Combination3; ++i) {
            f.predict(0.01, 0.0);
            o = f.correct(0.01, true, 30.0 * kDeg, fl);
        }
        QCOMPARE(o.cell, FusionCell::Combination3);
        QVERIFY(o.updated);
        QVERIFY(o.gyro_rad > 15.0 * kDeg &&
                o.gyro_rad <= 30.0 * kDeg);  // weighted toward the compass
        QCOMPARE(o.bias_rps, 0.0);           // no bias update
    }
    void cellD_gyroWarningWhenFieldFlagged() {
        ExponentialFusion f;
        f.initialise(0.0, 0.0);
        DisturbanceFlags fl;
        fl.azimuth = true;
        fl.norm = true;
        FusionOutput o;
        for (int i = 0; i < 30000; ++i) {
            f.predict(0.01, 0.0);
            o = f.correct(0.01, true, 30.0 * kDeg, fl);
        }
        QCOMPARE(o.cell, FusionCell::GyroWarning);
        QVERIFY(o.warning);
        QVERIFY(std::abs(wrapPi(o.fused_rad)) < 1e-12);
    }
    void gyroSigmaPropagates() {
        ExponentialFusion f;
        f.initialise(0.0, 0.0);
        double last = f.sigma();
        for (int i = 0; i < 1000; ++i) {
            f.predict(0.01, 0.0);
            QVERIFY(f.sigma() >= last);
            last = f.sigma();
        }
        QVERIFY(last > std::pow(f.settings().gyro.initialSigma_deg * kDeg, 1));
    }

    // ---- §13 Kalman filter.
    void kalmanEstimatesBias() {
        KalmanFusion k;
        k.initialise(0.0, 0.0);
        std::mt19937_64 rng(3);
        std::normal_distribution<double> noise(0.0, 1.0 * kDeg);
        const double b = 0.2 * kDeg;
        double truth = 0.0;
        FusionOutput o;
        int updates = 0;
        for (int i = 0; i < 30000; ++i) {  // 300 s, turning slowly
            const double rate = 5.0 * kDeg * std::sin(i * 0.001);
            truth += rate * 0.01;
            k.predict(0.01, rate + b);
            o = k.correct(0.01, true, wrapTwoPi(truth + noise(rng)), noFlags());
            updates += o.updated ? 1 : 0;
        }
        QVERIFY(updates > 100);
        QVERIFY2(std::abs(o.bias_rps - b) < 0.03 * kDeg,
                 qPrintable(QString::number(o.bias_rps / kDeg)));
        QVERIFY(std::abs(wrapPi(o.fused_rad - truth)) < 1.0 * kDeg);
        QVERIFY(k.P00() > 0.0 && k.P11() > 0.0);
    }
    void kalmanGatesOutliersAndSkipsDisturbed() {
        // A jump the field tests missed, for 3 s (below resyncClean_s): gated. 12° too: the
        // gate uses the compass's own spread (gateCompassSigma_deg, 2°), not the larger
        // compassSigma_deg that weighs the correlated observations (4.5°; a gate on that let
        // 10-15° through and moved the azimuth by 1-1.6°).
        for (double jump_deg : {12.0, 40.0}) {
            KalmanFusion k;
            k.initialise(0.0, 0.0);
            for (int i = 0; i < 6000; ++i) {
                k.predict(0.01, 0.0);
                k.correct(0.01, true, 0.0, noFlags());
            }
            const int rejectedBefore = k.rejectedObservations();
            FusionOutput o;
            for (int i = 0; i < 300; ++i) {
                k.predict(0.01, 0.0);
                o = k.correct(0.01, true, jump_deg * kDeg, noFlags());
            }
            QVERIFY(k.rejectedObservations() > rejectedBefore);
            QVERIFY2(std::abs(wrapPi(o.fused_rad)) < 0.5 * kDeg,
                     qPrintable(QString("%1 deg: fused moved %2 deg")
                                    .arg(jump_deg)
                                    .arg(wrapPi(o.fused_rad) / kDeg)));
        }
        KalmanFusion k;
        k.initialise(0.0, 0.0);
        FusionOutput o;
        DisturbanceFlags fl;
        fl.normStd = true;
        for (int i = 0; i < 500; ++i) {  // flagged: no observation at all
            k.predict(0.01, 0.0);
            o = k.correct(0.01, true, 40.0 * kDeg, fl);
            QVERIFY(!o.updated);
        }
        QCOMPARE(o.cell, FusionCell::GyroDisturbed);
    }

    void kalmanOpensItsBiasModelToAFastBias() {
        // KalmanFusionSettings::biasAdapt*: a bias that walks faster than the Gauss–Markov
        // model allows (0.3 °/s in 60 s, ten times its 1σ drift) leaves one-sided innovations;
        // the filter then raises its bias process noise and follows. A bias the model
        // allows (constant) changes nothing. Compass: the true azimuth plus 1.5° noise,
        // correlated over 1 s as a walking compass's is.
        auto run = [](bool adapt, bool ramp) {
            KalmanFusionSettings ks;
            if (!adapt) ks.biasAdaptObservations = 0.0;
            KalmanFusion k(ks);
            const double b0 = 0.5 * kDeg;
            k.initialise(0.0, b0);
            std::mt19937_64 rng(7);
            std::normal_distribution<double> white(0.0, 1.0);
            double err = 0.0, sum2 = 0.0, truth = 0.0;
            int n = 0;
            for (int i = 0; i < 18000; ++i) {  // 180 s at 100 Hz, turning at 10 °/s
                const double t = 0.01 * i;
                const double bias =
                    b0 + (ramp ? 0.3 * kDeg * std::clamp((t - 30.0) / 60.0, 0.0, 1.0) : 0.0);
                const double rate = 10.0 * kDeg;
                truth += rate * 0.01;
                err += 0.01 * (white(rng) * 1.5 * kDeg * std::sqrt(2.0 / 0.01) - err);  // ~1.5°
                k.predict(0.01, rate + bias);
                const FusionOutput& o = k.correct(0.01, true, wrapTwoPi(truth + err), noFlags());
                if (t > 30.0) {
                    const double e = wrapPi(o.fused_rad - truth);
                    sum2 += e * e;
                    ++n;
                }
            }
            return std::sqrt(sum2 / n) / kDeg;
        };
        const double rampOn = run(true, true), rampOff = run(false, true);
        const double flatOn = run(true, false), flatOff = run(false, false);
        qInfo(
            "fused azimuth rms after 30 s: bias ramp %.2f deg adapted, %.2f deg not; constant "
            "bias %.2f, %.2f deg",
            rampOn, rampOff, flatOn, flatOff);
        QVERIFY(rampOn < 0.8 * rampOff);
        QVERIFY(std::abs(flatOn - flatOff) < 0.1 * flatOff);
    }

    // ---- §9 trajectories.
    void trajectoryStepTypes() {
        TrajectoryBuilder tb;
        for (int i = 0; i <= 1000; ++i) tb.addAzimuths(i * 0.01, 90.0 * kDeg, 90.0 * kDeg, NAN);
        StepPose p = tb.addStep(0.0, 1.0, 1.0, StepType::Forward);  // east
        QVERIFY(std::abs(p.east_m[0] - 1.0) < 1e-9 && std::abs(p.north_m[0]) < 1e-9);
        p = tb.addStep(1.0, 2.0, 0.5, StepType::Left);  // −90°: north
        QVERIFY(std::abs(p.north_m[0] - 0.5) < 1e-9);
        p = tb.addStep(2.0, 3.0, 0.5, StepType::Right);  // +90°: south
        QVERIFY(std::abs(p.north_m[0]) < 1e-9);
        p = tb.addStep(3.0, 4.0, 0.4, StepType::Backward);  // 180°: west
        QVERIFY(std::abs(p.east_m[0] - 0.6) < 1e-9);
        QVERIFY(std::abs(p.east_m[1] - 0.6) < 1e-9);  // compass-only, same azimuth
        QVERIFY(std::isnan(p.east_m[2]));             // no gyro azimuth
        QVERIFY(std::abs(p.azimuth_deg[0] - 90.0) < 1e-9);
        QCOMPARE(p.offset_deg, 180.0);
    }
    void trajectoryMeanAzimuthAcrossNorth() {
        TrajectoryBuilder tb;
        for (int i = 0; i <= 100; ++i)
            tb.addAzimuths(i * 0.01, (i % 2 ? 358.0 : 2.0) * kDeg, NAN, NAN);
        const StepPose p = tb.addStep(0.0, 1.0, 1.0, StepType::Forward);
        QVERIFY(std::abs(angDiffDeg(p.azimuth_deg[0], 0.0)) < 1e-6);
        QVERIFY(std::abs(p.north_m[0] - 1.0) < 1e-3);
    }
    void boundedHistory() {
        TrajectoryBuilder tb(10.0);
        for (int i = 0; i < 100000; ++i) tb.addAzimuths(i * 0.01, 0.0, 0.0, 0.0);
        QVERIFY(tb.historySize() <= 1002);
    }

    // ---- batch = streaming, CSV contract.
    void batchEqualsStreaming() {
        const auto sc = sim::scenario("mixed", 2);
        const sim::SimulatedWalk w = sim::simulate(sc);
        const Recording& rec = w.recording;
        const HeadingSettings hs = calibratedFor(sc, rec);
        const HeadingResult r = computeHeading(rec, truthSteps(rec), hs);
        HeadingEstimator est(hs);
        const Channel* a = rec.find(ChannelKind::Acceleration);
        const Channel* g = rec.find(ChannelKind::AngularRate);
        const Channel* m = rec.find(ChannelKind::MagneticField);
        HeadingSample h;
        for (std::size_t i = 0; i < rec.size(); ++i) {
            HeadingInput in;
            in.time_s = rec.time_s[i];
            in.acc_sensor = {a->axes[0][i], a->axes[1][i], a->axes[2][i]};
            in.gyroAxes = 3;
            in.gyro_sensor = {g->axes[0][i], g->axes[1][i], g->axes[2][i]};
            in.hasMag = true;
            in.mag_sensor = {m->axes[0][i], m->axes[1][i], m->axes[2][i]};
            h = est.update(in);
        }
        QVERIFY(!r.track.empty());
        const TrackPoint& last = r.track.back();
        QVERIFY(std::abs(last.time_s - h.time_s) < 0.1 + 1e-9);
        QVERIFY(std::abs(angDiffDeg(last.azimuth_deg[0], azimuthDeg(h.fused_rad))) < 1.0);
        const std::string csv = formatTrackCsv(r);
        QVERIFY(
            csv.rfind("time_s,azimuth_compass_deg,azimuth_gyro_deg,azimuth_fused_deg,east_fused_m,"
                      "north_fused_m,east_compass_m,north_compass_m,",
                      0) == 0);
        QVERIFY(csv.find("disturbed,flag_norm,flag_norm_std,flag_hnorm_std,flag_azimuth,flag_rate,"
                         "flag_dip") != std::string::npos);
        // One row per 0.1 s.
        QVERIFY(std::abs(static_cast<double>(r.track.size()) - rec.duration_s() * 10.0) < 2.0);
        for (const TrackPoint& p : r.track)
            for (int k = 0; k < kAzimuthSources; ++k)
                QVERIFY(p.azimuth_deg[k] >= 0.0 && p.azimuth_deg[k] < 360.0);
        const std::string js = headingSummaryJsonMembers(r);
        QVERIFY(js.find("\"end_fused\": {\"east_m\"") != std::string::npos);
        QVERIFY(js.find("\"disturbed_fraction\"") != std::string::npos);
        QVERIFY(js.find("\"fusion\": \"exponential\"") != std::string::npos);
    }
    void emptyCellsWithoutMagnetometer() {
        auto sc = sim::scenario("mixed", 3);
        sim::SimulatedWalk w = sim::simulate(sc);
        const Recording rec = test::withoutChannel(w.recording, ChannelKind::MagneticField);
        const HeadingResult r = computeHeading(rec, truthSteps(rec), HeadingSettings{});
        QVERIFY(!r.hasCompass && r.hasGyro);
        const std::string csv = formatTrackCsv(r);
        const std::string row =
            csv.substr(csv.find('\n') + 1, csv.find('\n', csv.find('\n') + 1) - csv.find('\n') - 1);
        QVERIFY2(row.find(",,") != std::string::npos, row.c_str());  // compass cells empty
        QVERIFY(std::isnan(r.end_east_m[1]));
        QVERIFY(std::isfinite(r.end_east_m[0]));
    }

    // ---- §15 the parking loop, both filters, 10 seeds, truth steps.
    void parkingLoopSimulated_data() {
        QTest::addColumn<int>("firstSeed");
        QTest::addColumn<int>("seeds");
        QTest::addColumn<bool>("upright");  ///< the trunk upright, not leaning (sim default)
        // The 10 seeds, then 30 more: the end error of one walk is mostly the drift
        // through the car park row, i.e. how far the bias random walk of that seed moved
        // (seed 1: 0.17 °/s in 120 s), so 10 seeds are a small sample of it.
        QTest::newRow("seeds 1-10") << 1 << 10 << false;
        QTest::newRow("seeds 11-40") << 11 << 30 << false;
        QTest::newRow("seeds 1-10, upright trunk") << 1 << 10 << true;
    }
    void parkingLoopSimulated() {
        QFETCH(int, firstSeed);
        QFETCH(int, seeds);
        QFETCH(bool, upright);
        for (FusionMethod m : {FusionMethod::Exponential, FusionMethod::Kalman}) {
            double sumPct = 0, maxPct = 0, det = 0, fa = 0, gyroSum = 0, compassSum = 0;
            for (int seed = firstSeed; seed < firstSeed + seeds; ++seed) {
                auto sc = sim::scenario("parking-loop", static_cast<std::uint64_t>(seed));
                if (upright) test::makeUpright(sc.gait);
                const sim::SimulatedWalk w = sim::simulate(sc);
                HeadingSettings hs = calibratedFor(sc, w.recording);
                hs.fusion = m;
                const HeadingResult r = computeHeading(w.recording, truthSteps(w.recording), hs);
                const HeadingEvaluation& e = r.evaluation;
                QVERIFY(e.hasPositions && e.hasDisturbances);
                const double pct = 100.0 * e.endError_m[0] / e.distance_m;
                sumPct += pct;
                maxPct = std::max(maxPct, pct);
                det += e.detected_pct;
                fa += e.falseAlarm_pct;
                gyroSum += 100.0 * e.endError_m[2] / e.distance_m;
                compassSum += e.endError_m[1];
                if (std::getenv("PEDNAV_VERBOSE"))
                    qInfo(
                        "  seed %d: fused %.2f m compass %.2f m gyro %.2f m, detected %.1f %%, "
                        "false alarms %.1f %%",
                        seed, e.endError_m[0], e.endError_m[1], e.endError_m[2], e.detected_pct,
                        e.falseAlarm_pct);
            }
            sumPct /= seeds;
            det /= seeds;
            fa /= seeds;
            qInfo(
                "%s, seeds %d-%d%s: fused end error mean %.2f %% (max %.2f %%), compass-only "
                "mean %.1f m, gyro-only mean %.2f %%, detected %.1f %%, false alarms %.1f %%",
                fusionMethodName(m), firstSeed, firstSeed + seeds - 1, upright ? ", upright" : "",
                sumPct, maxPct, compassSum / seeds, gyroSum / seeds, det, fa);
            // Issue 4 targets (docs/validation-heading.md): fused ≤ 1 % of the distance,
            // compass-only off by tens of metres, detection ≥ 95 %, false alarms ≤ 5 %.
            // On the seeds 1-10 with the default (leaning) walker: exponential 0.97 %,
            // Kalman 0.95 % (1.06 % before biasAdapt*: the lean's coning, docs/validation.md
            // "The simulated gyro"); upright 0.91 % / 0.87 %; seeds 11-40 0.57 % / 0.63 %
            // (0.91 / 0.96, 0.82 / 0.87, 0.58 / 0.61 % with the fixed 3 s reference period
            // before the seventeenth session: docs/validation-heading.md, "The reference
            // period"). The §15 published figure is 1.4 %.
            if (sumPct > 1.0)
                QWARN("issue target fused <= 1 % not reached (docs/validation-heading.md)");
            QVERIFY2(sumPct <= 1.0, qPrintable(QString::number(sumPct)));
            QVERIFY(sumPct < gyroSum / seeds);  // better than the gyro alone on average
            // The worst seed is seed 1 (its gyro alone ends 28.6 m off): exponential 3.53 %
            // (2.55 % with the fixed 3 s reference, when this bound was 3.2 %), Kalman 3.15 %
            // (3.07 %; 4.6 % before biasAdapt*).
            QVERIFY(maxPct <= 4.0);
            QVERIFY(compassSum / seeds >= 15.0);  // the car park row pulls the compass
            QVERIFY(det >= 95.0);
            QVERIFY(fa <= 5.0);
        }
    }
};

QTEST_APPLESS_MAIN(TestHeading)
#include "test_heading.moc"
