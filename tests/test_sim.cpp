// Tests of the walk simulator (core/src/sim): determinism, validity, sensor
// models against their known truth, and the gait morphology of
// pns-method.md §4-§6 checked in the walking frame from the truth attitude.
#include <QtTest>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "pednav/core/import.hpp"
#include "pednav/core/sim.hpp"
#include "test_support.hpp"

using namespace pednav;
using namespace pednav::sim;

namespace {

using test::kDeg;

/// Walking-frame acceleration (frontal, lateral left, up) without gravity,
/// from the recorded accelerometer and the truth attitude and azimuth,
/// smoothed by a centred moving mean of `halfWidth` samples each side.
std::vector<Eigen::Vector3d> walkingFrame(const SimulatedWalk& w, double gravity, int halfWidth) {
    const Channel* acc = w.recording.find(ChannelKind::Acceleration);
    const std::size_t n = w.recording.size();
    std::vector<Eigen::Vector3d> raw(n), out(n, Eigen::Vector3d::Zero());
    for (std::size_t i = 0; i < n; ++i) {
        const auto& tp = w.track[i];
        const Eigen::Quaterniond q(tp.attitude[0], tp.attitude[1], tp.attitude[2], tp.attitude[3]);
        const Eigen::Vector3d f(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
        const Eigen::Vector3d a = q * f - Eigen::Vector3d(0.0, 0.0, gravity);
        const double psi = tp.azimuth_deg * kDeg;
        raw[i] = {a.x() * std::sin(psi) + a.y() * std::cos(psi),
                  -a.x() * std::cos(psi) + a.y() * std::sin(psi), a.z()};
    }
    for (std::size_t i = 0; i < n; ++i) {
        int c = 0;
        for (int j = -halfWidth; j <= halfWidth; ++j) {
            const long k = static_cast<long>(i) + j;
            if (k < 0 || k >= static_cast<long>(n)) continue;
            out[i] += raw[static_cast<std::size_t>(k)];
            ++c;
        }
        out[i] /= c;
    }
    return out;
}

std::size_t sampleAt(const SimulatedWalk& w, double t) {
    const double rate = w.recording.meta.nominalRate_hz;
    const long i = std::lround(t * rate);
    return static_cast<std::size_t>(
        std::clamp<long>(i, 0, static_cast<long>(w.recording.size()) - 1));
}

/// Steps expected from the scripted segments.
std::map<StepType, int> expectedSteps(const ScenarioSettings& s) {
    std::map<StepType, int> m;
    for (const auto& seg : s.segments) {
        if (seg.kind == Segment::Kind::Walk) m[seg.stepType] += seg.steps;
        if (seg.kind == Segment::Kind::Turn && seg.turnWhileWalking)
            m[StepType::Forward] += seg.steps;
    }
    return m;
}

/// Interior steps: same type as both neighbours, in a steady run (no stop,
/// no change of direction within two steps).
std::vector<std::size_t> steadySteps(const std::vector<TruthStep>& steps, StepType type) {
    std::vector<std::size_t> out;
    for (std::size_t k = 2; k + 2 < steps.size(); ++k) {
        bool ok = true;
        for (std::size_t j = k - 2; j <= k + 2; ++j) ok = ok && steps[j].type == type;
        for (std::size_t j = k - 2; j < k + 2; ++j)
            ok = ok && steps[j + 1].time_s - steps[j].time_s < 1.3;
        if (ok) out.push_back(k);
    }
    return out;
}

ScenarioSettings quiet(ScenarioSettings s) {
    s.acc.noise_ms2 = 0.0;
    s.mag.noise_uT = 0.0;
    s.gyro.noise_dps = 0.0;
    s.gyro.biasRandomWalk_dps_per_sqrt_s = 0.0;
    return s;
}

}  // namespace

class TestSim : public QObject {
    Q_OBJECT

  private slots:
    void deterministicForASeed() {
        const SimulatedWalk a = simulate(scenario("mixed", 7));
        const SimulatedWalk b = simulate(scenario("mixed", 7));
        const SimulatedWalk c = simulate(scenario("mixed", 8));
        QCOMPARE(a.recording.size(), b.recording.size());
        QVERIFY(a.recording.channels.size() == b.recording.channels.size());
        for (std::size_t ch = 0; ch < a.recording.channels.size(); ++ch)
            QVERIFY(a.recording.channels[ch].axes == b.recording.channels[ch].axes);
        QCOMPARE(a.recording.truth.steps.size(), b.recording.truth.steps.size());
        for (std::size_t k = 0; k < a.recording.truth.steps.size(); ++k)
            QCOMPARE(a.recording.truth.steps[k].time_s, b.recording.truth.steps[k].time_s);
        const bool sameLength = a.recording.size() == c.recording.size();
        const bool sameData =
            sameLength && a.recording.channels[0].axes == c.recording.channels[0].axes;
        QVERIFY(!sameData);
        const ScenarioSettings s7 = scenario("mixed", 7), s8 = scenario("mixed", 8);
        QVERIFY(s7.walkerHeight_m != s8.walkerHeight_m);
        QVERIFY(s7.mag.hardIron_uT[0] != s8.mag.hardIron_uT[0]);
    }

    void everyScenarioIsValid() {
        for (const std::string& name : scenarioNames()) {
            const ScenarioSettings s = scenario(name, 1);
            QVERIFY(s.tilt_deg * s.tilt_deg + s.roll_deg * s.roll_deg <= 30.0 * 30.0 + 1e-9);
            QVERIFY(s.walkerHeight_m >= 1.55 && s.walkerHeight_m <= 1.95);
            const SimulatedWalk w = simulate(s);
            try {
                w.recording.validate();
            } catch (const std::exception& e) {
                QFAIL((name + ": " + e.what()).c_str());
            }
            QVERIFY(w.recording.has(ChannelKind::Acceleration));
            QVERIFY(w.recording.has(ChannelKind::AngularRate));
            QVERIFY(w.recording.has(ChannelKind::MagneticField));
            QCOMPARE(w.track.size(), w.recording.size());
            QCOMPARE(w.recording.meta.sourceFormat, std::string("simulator"));
            QCOMPARE(w.recording.meta.device, "PedNav simulator (" + name + ", seed 1)");
            QCOMPARE(w.recording.meta.nominalRate_hz, s.rate_hz);
            QCOMPARE(w.recording.meta.mounting, Mounting::PlusX);
            QVERIFY(w.recording.meta.subjectHeight_m.has_value());
            QCOMPARE(*w.recording.meta.subjectHeight_m, s.walkerHeight_m);
            QVERIFY(std::abs(w.recording.meanRate_hz() - s.rate_hz) < 1e-6);
            for (std::size_t k = 1; k < w.recording.truth.steps.size(); ++k)
                QVERIFY(w.recording.truth.steps[k].time_s > w.recording.truth.steps[k - 1].time_s);
            QVERIFY(!w.recording.truth.azimuths.empty());
        }
        QVERIFY_EXCEPTION_THROWN(scenario("no-such-walk", 1), std::invalid_argument);
        ScenarioSettings bad = scenario("mixed", 1);
        bad.rate_hz = 0.0;
        QVERIFY_EXCEPTION_THROWN(simulate(bad), std::invalid_argument);
    }

    void standStillIsQuiet() {
        const ScenarioSettings s = scenario("stand-still", 3);
        const SimulatedWalk w = simulate(s);
        QVERIFY(w.recording.truth.steps.empty());
        QVERIFY(std::abs(w.recording.duration_s() - 60.0) < 1e-9);
        QVERIFY(w.disturbances.empty());
        const double end = w.track.back().east_m * w.track.back().east_m +
                           w.track.back().north_m * w.track.back().north_m;
        QCOMPARE(end, 0.0);
    }

    void restValuesMatchTheSensorModels() {
        const ScenarioSettings s = scenario("parking-loop", 2);
        const SimulatedWalk w = simulate(s);
        const Channel* acc = w.recording.find(ChannelKind::Acceleration);
        const Channel* mag = w.recording.find(ChannelKind::MagneticField);
        const std::size_t n = sampleAt(w, s.initialStand_s - 1.0);  // inside the initial stand
        double accNorm = 0.0, magNorm = 0.0, rawNorm = 0.0;
        for (std::size_t i = 0; i < n; ++i) {
            Eigen::Vector3d a(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
            Eigen::Vector3d m, raw;
            for (int k = 0; k < 3; ++k) {
                raw[k] = mag->axes[static_cast<std::size_t>(k)][i];
                m[k] = (raw[k] - s.mag.hardIron_uT[k]) / s.mag.scale[k];
            }
            accNorm += a.norm();
            magNorm += m.norm();
            rawNorm += raw.norm();
        }
        accNorm /= n;
        magNorm /= n;
        rawNorm /= n;
        QVERIFY2(std::abs(accNorm - s.acc.gravity_ms2) < 0.01, std::to_string(accNorm).c_str());
        QVERIFY2(std::abs(magNorm - s.mag.fieldIntensity_uT) < 0.05,
                 std::to_string(magNorm).c_str());
        // The power-on hard iron visibly changes the raw norm.
        QVERIFY(std::abs(rawNorm - s.mag.fieldIntensity_uT) > 1.0);

        // Without noise: exact. Gravity in the sensor frame follows the tilt.
        ScenarioSettings q = quiet(s);
        q.dipoles.clear();  // the cars 30 m away still add a few nT
        const SimulatedWalk wq = simulate(q);
        const Channel* a0 = wq.recording.find(ChannelKind::Acceleration);
        const Channel* m0 = wq.recording.find(ChannelKind::MagneticField);
        const Eigen::Vector3d f(a0->axes[0][10], a0->axes[1][10], a0->axes[2][10]);
        QVERIFY(std::abs(f.norm() - q.acc.gravity_ms2) < 1e-9);
        const double tilt = std::acos(f.z() / f.norm()) / kDeg;
        const double expected =
            std::acos(std::cos(q.tilt_deg * kDeg) * std::cos(q.roll_deg * kDeg)) / kDeg;
        QVERIFY2(std::abs(tilt - expected) < 1e-6,
                 (std::to_string(tilt) + " vs " + std::to_string(expected)).c_str());
        Eigen::Vector3d m;
        for (int k = 0; k < 3; ++k)
            m[k] =
                (m0->axes[static_cast<std::size_t>(k)][10] - q.mag.hardIron_uT[k]) / q.mag.scale[k];
        QVERIFY(std::abs(m.norm() - q.mag.fieldIntensity_uT) < 1e-6);
        // Dip angle: between the field and the up axis (sensor frame, from gravity).
        const double dip = std::asin(-m.dot(f.normalized()) / m.norm()) / kDeg;
        QVERIFY(std::abs(dip - q.mag.inclination_deg) < 1e-6);
    }

    void parkingLoopClosesAndIs260m() {
        for (std::uint64_t seed : {1u, 2u, 3u}) {
            const ScenarioSettings s = scenario("parking-loop", seed);
            const SimulatedWalk w = simulate(s);
            double length = 0.0;
            for (std::size_t i = 1; i < w.track.size(); ++i)
                length += std::hypot(w.track[i].east_m - w.track[i - 1].east_m,
                                     w.track[i].north_m - w.track[i - 1].north_m);
            const double closure = std::hypot(w.track.back().east_m, w.track.back().north_m);
            QVERIFY2(length > 245.0 && length < 275.0, std::to_string(length).c_str());
            QVERIFY2(closure < 5.0, std::to_string(closure).c_str());
            // The two long lines: about 100 m north, then back south.
            double maxNorth = 0.0, maxEast = 0.0;
            for (const auto& p : w.track) {
                maxNorth = std::max(maxNorth, p.north_m);
                maxEast = std::max(maxEast, p.east_m);
            }
            QVERIFY2(std::abs(maxNorth - 100.0) < 5.0, std::to_string(maxNorth).c_str());
            QVERIFY2(std::abs(maxEast - 30.0) < 3.0, std::to_string(maxEast).c_str());
            // Stand-still at the start, azimuth back to north at the end.
            QCOMPARE(w.track[sampleAt(w, 2.0)].north_m, 0.0);
            const double az = w.track.back().azimuth_deg;
            QVERIFY(std::min(az, 360.0 - az) < 1e-6);
            // Truth positions of the steps lie on the track.
            for (const auto& p : w.recording.truth.positions) {
                const auto& tp = w.track[sampleAt(w, p.time_s)];
                QVERIFY(std::hypot(tp.east_m - p.east_m, tp.north_m - p.north_m) < 0.05);
            }
        }
    }

    void stepCountsMatchTheSegments() {
        for (const std::string& name : scenarioNames()) {
            const ScenarioSettings s = scenario(name, 4);
            const SimulatedWalk w = simulate(s);
            std::map<StepType, int> got;
            for (const auto& st : w.recording.truth.steps) got[st.type]++;
            const auto want = expectedSteps(s);
            for (StepType t :
                 {StepType::Forward, StepType::Backward, StepType::Left, StepType::Right}) {
                const int g = got.count(t) ? got[t] : 0;
                const int e = want.count(t) ? want.at(t) : 0;
                QVERIFY2(g == e, (name + " " + stepTypeName(t) + ": " + std::to_string(g) + " vs " +
                                  std::to_string(e))
                                     .c_str());
            }
            // One truth position per step, plus the start and the end.
            QCOMPARE(w.recording.truth.positions.size(), w.recording.truth.steps.size() + 2);
        }
        const ScenarioSettings m = scenario("mixed", 4);
        const auto want = expectedSteps(m);
        QVERIFY(want.at(StepType::Forward) > 0 && want.at(StepType::Backward) > 0 &&
                want.at(StepType::Left) > 0 && want.at(StepType::Right) > 0);
    }

    /// §6: forward when the frontal maximum comes just before the vertical
    /// maximum, backward when after; checked in the window where the vertical
    /// is above its mean around each step start (§5), which holds the step start.
    void frontalTimingSeparatesForwardAndBackward() {
        int fwdOk = 0, fwdAll = 0, bwdOk = 0, bwdAll = 0, startInside = 0, starts = 0;
        for (std::uint64_t seed : {1u, 2u, 3u}) {
            const ScenarioSettings s = scenario("backward", seed);
            const SimulatedWalk w = simulate(s);
            const auto wf = walkingFrame(w, s.acc.gravity_ms2, 3);
            const auto& steps = w.recording.truth.steps;
            for (StepType type : {StepType::Forward, StepType::Backward}) {
                for (std::size_t k : steadySteps(steps, type)) {
                    const std::size_t i0 = sampleAt(w, steps[k].time_s);
                    std::size_t a = i0, b = i0;
                    while (a > 0 && wf[a - 1].z() > 0.0) --a;
                    while (b + 1 < wf.size() && wf[b + 1].z() > 0.0) ++b;
                    ++starts;
                    if (wf[i0].z() > 0.0) ++startInside;
                    if (b - a < 3) continue;
                    std::size_t fm = a, vm = a;
                    for (std::size_t i = a; i <= b; ++i) {
                        if (wf[i].x() > wf[fm].x()) fm = i;
                        if (wf[i].z() > wf[vm].z()) vm = i;
                    }
                    if (type == StepType::Forward) {
                        ++fwdAll;
                        fwdOk += fm < vm;
                    } else {
                        ++bwdAll;
                        bwdOk += fm > vm;
                    }
                }
            }
        }
        QVERIFY(fwdAll > 40 && bwdAll > 15);
        QVERIFY2(fwdOk >= 0.97 * fwdAll,
                 (std::to_string(fwdOk) + "/" + std::to_string(fwdAll)).c_str());
        QVERIFY2(bwdOk >= 0.97 * bwdAll,
                 (std::to_string(bwdOk) + "/" + std::to_string(bwdAll)).c_str());
        // §5: the step start lies where the vertical is above its mean.
        QVERIFY2(startInside >= 0.95 * starts,
                 (std::to_string(startInside) + "/" + std::to_string(starts)).c_str());
    }

    /// The step start is the frontal minimum (truth definition): in steady
    /// forward walking the smoothed frontal signal has its minimum near it.
    void stepStartIsTheFrontalMinimum() {
        const ScenarioSettings s = scenario("parking-loop", 1);
        const SimulatedWalk w = simulate(s);
        const auto wf = walkingFrame(w, s.acc.gravity_ms2, 2);
        const auto& steps = w.recording.truth.steps;
        int ok = 0, all = 0;
        for (std::size_t k : steadySteps(steps, StepType::Forward)) {
            const std::size_t i0 = sampleAt(w, steps[k].time_s);
            const std::size_t i1 = sampleAt(w, steps[k + 1].time_s);
            std::size_t mi = i0;
            for (std::size_t i = (i0 + sampleAt(w, steps[k - 1].time_s)) / 2; i < (i0 + i1) / 2;
                 ++i)
                if (wf[i].x() < wf[mi].x()) mi = i;
            ++all;
            ok += std::abs(static_cast<double>(mi) - static_cast<double>(i0)) / s.rate_hz < 0.05;
        }
        QVERIFY(all > 300);
        QVERIFY2(ok >= 0.97 * all, (std::to_string(ok) + "/" + std::to_string(all)).c_str());
        // Cadence and magnitudes of forward walking (pns-method.md §4).
        const double cadence = (steps.size() - 1) / (steps.back().time_s - steps.front().time_s);
        QVERIFY2(cadence > 1.5 && cadence < 2.1, std::to_string(cadence).c_str());
        double vmax = 0.0, fmax = 0.0;
        for (std::size_t k : steadySteps(steps, StepType::Forward)) {
            for (std::size_t i = sampleAt(w, steps[k].time_s); i < sampleAt(w, steps[k + 1].time_s);
                 ++i) {
                vmax = std::max(vmax, std::abs(wf[i].z()));
                fmax = std::max(fmax, std::abs(wf[i].x()));
            }
        }
        QVERIFY2(vmax > 2.0 && vmax < 6.0, std::to_string(vmax).c_str());
        QVERIFY2(fmax > 1.5 && fmax < 5.0, std::to_string(fmax).c_str());
    }

    /// §6: a step to the left rises more steeply from its start to its maximum than it
    /// falls from it. A step to the right is its mirror image: it starts at a lateral
    /// maximum and falls steeply, i.e. it is a step to the left on the mirrored axis −y.
    /// Cut between two minima of the other axis (§5: for a right step, between two minima
    /// of y, where the published detector cuts it), the same step rises slowly and falls
    /// steeply: the slope rule then gives the other side there, so it reads "right" on y.
    void lateralSlopesGiveTheSide() {
        int own[2] = {0, 0}, other[2] = {0, 0}, all[2] = {0, 0};
        double durations = 0.0;
        int nd = 0;
        for (std::uint64_t seed = 1; seed <= 8; ++seed) {
            const ScenarioSettings s = scenario("lateral", seed);
            const SimulatedWalk w = simulate(s);
            const auto wf = walkingFrame(w, s.acc.gravity_ms2, 3);
            const auto& steps = w.recording.truth.steps;
            // §6 on sign × y over samples [a, b]: true when the rise to the maximum is the
            // steeper ("left" on that axis).
            auto risesSteeply = [&](double sign, std::size_t a, std::size_t b) {
                std::size_t m = a;
                for (std::size_t i = a; i <= b; ++i)
                    if (sign * wf[i].y() > sign * wf[m].y()) m = i;
                const double rise =
                    std::abs(sign * (wf[m].y() - wf[a].y())) / std::max<double>(1.0, m - a);
                const double fall =
                    std::abs(sign * (wf[m].y() - wf[b].y())) / std::max<double>(1.0, b - m);
                return rise > fall;
            };
            // The lowest sample of sign × y over [a, b].
            auto lowest = [&](double sign, std::size_t a, std::size_t b) {
                std::size_t m = a;
                for (std::size_t i = a; i <= b; ++i)
                    if (sign * wf[i].y() < sign * wf[m].y()) m = i;
                return m;
            };
            for (std::size_t k = 1; k + 2 < steps.size(); ++k) {
                const StepType t = steps[k].type;
                if (t != StepType::Left && t != StepType::Right) continue;
                if (steps[k + 1].type != t || steps[k - 1].type != t) continue;
                const std::size_t i0 = sampleAt(w, steps[k].time_s),
                                  i1 = sampleAt(w, steps[k + 1].time_s),
                                  i2 = sampleAt(w, steps[k + 2].time_s);
                durations += steps[k + 1].time_s - steps[k].time_s;
                ++nd;
                const int idx = t == StepType::Left ? 0 : 1;
                const double side = t == StepType::Left ? 1.0 : -1.0;
                ++all[idx];
                // From its start to the next, on its side's axis: a steep rise.
                own[idx] += risesSteeply(side, i0, i1);
                // Between the minima of the other axis (the maxima of its own, inside it and
                // inside the next step): a slow rise.
                other[idx] += !risesSteeply(-side, lowest(-side, i0, i1), lowest(-side, i1, i2));
            }
        }
        qInfo("left: %d steps, %d rise steeply, %d slowly on -y; right: %d, %d on -y, %d on y",
              all[0], own[0], other[0], all[1], own[1], other[1]);
        QVERIFY(all[0] > 15 && all[1] > 15);
        for (int i = 0; i < 2; ++i) {
            const std::string n = "/" + std::to_string(all[i]);
            QVERIFY2(own[i] >= 0.95 * all[i], (std::to_string(own[i]) + n).c_str());
            QVERIFY2(other[i] >= 0.95 * all[i], (std::to_string(other[i]) + n).c_str());
        }
        const double meanDuration = durations / nd;
        QVERIFY2(meanDuration > 0.8 && meanDuration < 1.0, std::to_string(meanDuration).c_str());
    }

    void disturbancesOnlyOnTheSecondLine() {
        for (std::uint64_t seed : {1u, 2u}) {
            const ScenarioSettings s = scenario("parking-loop", seed);
            const SimulatedWalk w = simulate(s);
            QVERIFY(!w.disturbances.empty());
            QCOMPARE(w.recording.truth.disturbances.size(), w.disturbances.size());
            // The second 100 m line is segment 4.
            const TimeInterval* line2 = nullptr;
            for (const auto& tr : w.recording.truth.trials)
                if (tr.label.rfind("segment 4:", 0) == 0) line2 = &tr;
            QVERIFY(line2 != nullptr);
            double disturbed = 0.0;
            for (const auto& d : w.disturbances) {
                QVERIFY(d.start_s >= line2->start_s && d.end_s <= line2->end_s);
                disturbed += d.end_s - d.start_s;
                // Above the threshold inside, at the sensor.
                const auto& mid = w.track[sampleAt(w, 0.5 * (d.start_s + d.end_s))];
                QVERIFY(mid.disturbance_uT > s.mag.disturbanceThreshold_uT ||
                        d.end_s - d.start_s < 1.0);
            }
            QVERIFY(disturbed > 5.0);
            // Strong: some car brings more than 5 µT.
            double peak = 0.0;
            for (const auto& p : w.track) peak = std::max(peak, p.disturbance_uT);
            QVERIFY2(peak > 5.0, std::to_string(peak).c_str());
            // Dipoles a few metres from the path, along the second line.
            QVERIFY(w.dipoles.size() >= 4);
            for (const auto& d : w.dipoles) QVERIFY(std::abs(d.east_m - 30.0) < 6.0);
        }
    }

    void dipoleFallsAsInverseCube() {
        Dipole d;
        d.east_m = 10.0;
        d.north_m = -3.0;
        d.up_m = 0.5;
        d.moment_Am2 = 400.0;
        d.azimuth_deg = 30.0;
        d.inclination_deg = 20.0;
        const Eigen::Vector3d dir = Eigen::Vector3d(0.3, -0.8, 0.2).normalized();
        auto at = [&](double r) {
            const auto b = dipoleField_uT(d, d.east_m + r * dir.x(), d.north_m + r * dir.y(),
                                          d.up_m + r * dir.z());
            return Eigen::Vector3d(b[0], b[1], b[2]);
        };
        for (double r : {1.0, 2.5, 4.0}) {
            const Eigen::Vector3d b1 = at(r), b2 = at(2.0 * r);
            QVERIFY((b1 - 8.0 * b2).norm() < 1e-9 * b1.norm());
        }
        // On the axis: |B| = μ0/(4π)·2m/r³ = 0.1·2·400/8 µT at 2 m.
        const double az = d.azimuth_deg * kDeg, inc = d.inclination_deg * kDeg;
        const Eigen::Vector3d axis(std::cos(inc) * std::sin(az), std::cos(inc) * std::cos(az),
                                   -std::sin(inc));
        const auto b = dipoleField_uT(d, d.east_m + 2.0 * axis.x(), d.north_m + 2.0 * axis.y(),
                                      d.up_m + 2.0 * axis.z());
        QVERIFY(std::abs(Eigen::Vector3d(b[0], b[1], b[2]).norm() - 10.0) < 1e-9);

        // In a simulation: a standing walker, a car 2 m then 4 m away.
        auto standing = [](double distance) {
            ScenarioSettings s = quiet(scenario("stand-still", 1));
            s.initialStand_s = 2.0;
            Dipole car;
            car.east_m = distance;
            car.up_m = s.sensorHeightPerHeight * s.walkerHeight_m;
            car.moment_Am2 = 500.0;
            car.azimuth_deg = 90.0;
            s.dipoles = {car};
            const SimulatedWalk w = simulate(s);
            ScenarioSettings none = s;
            none.dipoles.clear();
            const SimulatedWalk w0 = simulate(none);
            const Channel* m = w.recording.find(ChannelKind::MagneticField);
            const Channel* m0 = w0.recording.find(ChannelKind::MagneticField);
            Eigen::Vector3d diff;
            for (int k = 0; k < 3; ++k)
                diff[k] = (m->axes[static_cast<std::size_t>(k)][5] -
                           m0->axes[static_cast<std::size_t>(k)][5]) /
                          s.mag.scale[k];
            return std::make_pair(diff.norm(), w.track[5].disturbance_uT);
        };
        const auto near = standing(2.0), far = standing(4.0);
        QVERIFY(std::abs(near.first / far.first - 8.0) < 1e-6);
        QVERIFY(std::abs(near.first - near.second) < 1e-9);
    }

    void gyroFollowsTheAzimuth() {
        const ScenarioSettings s = scenario("parking-loop", 1);
        const SimulatedWalk w = simulate(s);
        const Channel* g = w.recording.find(ChannelKind::AngularRate);
        const double dt = 1.0 / s.rate_hz;
        // Vertical rate: project the sensor rate on the up axis (known attitude),
        // minus the known bias. Clockwise azimuth = minus the rate about up.
        double yaw = 0.0, raw = 0.0, maxErr = 0.0;
        const double az0 = w.track.front().azimuth_deg;
        for (std::size_t i = 0; i < w.recording.size(); ++i) {
            const auto& tp = w.track[i];
            const Eigen::Quaterniond q(tp.attitude[0], tp.attitude[1], tp.attitude[2],
                                       tp.attitude[3]);
            const Eigen::Vector3d up = q.conjugate() * Eigen::Vector3d::UnitZ();
            const Eigen::Vector3d rate(g->axes[0][i], g->axes[1][i], g->axes[2][i]);
            const Eigen::Vector3d bias(tp.gyroBias_rps[0], tp.gyroBias_rps[1], tp.gyroBias_rps[2]);
            yaw -= (rate - bias).dot(up) * dt / kDeg;
            raw -= rate.dot(up) * dt / kDeg;
            double truth = tp.azimuth_deg - az0;
            // Unwrap against the integrated yaw.
            truth += 360.0 * std::round((yaw - truth) / 360.0);
            maxErr = std::max(maxErr, std::abs(yaw - truth));
        }
        // The trunk oscillates by a few degrees about the body azimuth.
        QVERIFY2(maxErr < 5.0, std::to_string(maxErr).c_str());
        QVERIFY2(std::abs(yaw - 360.0) < 1.5, std::to_string(yaw).c_str());
        // The bias is really there: without removing it the yaw drifts.
        double biasIntegral = 0.0;
        for (const auto& tp : w.track) {
            const Eigen::Quaterniond q(tp.attitude[0], tp.attitude[1], tp.attitude[2],
                                       tp.attitude[3]);
            const Eigen::Vector3d up = q.conjugate() * Eigen::Vector3d::UnitZ();
            biasIntegral +=
                Eigen::Vector3d(tp.gyroBias_rps[0], tp.gyroBias_rps[1], tp.gyroBias_rps[2])
                    .dot(up) *
                dt / kDeg;
        }
        QVERIFY(std::abs((yaw - raw) - biasIntegral) < 1e-6);
        QCOMPARE(w.track.front().gyroBias_rps[2], s.gyro.bias_dps * kDeg);

        // The bias random walk: RMS change over 60 s ≈ density × √60 (10 walks).
        double sum2 = 0.0;
        const int walks = 10;
        for (int seed = 1; seed <= walks; ++seed) {
            const SimulatedWalk st =
                simulate(scenario("stand-still", static_cast<std::uint64_t>(seed)));
            for (int k = 0; k < 3; ++k) {
                const double d =
                    (st.track.back().gyroBias_rps[k] - st.track.front().gyroBias_rps[k]) / kDeg;
                sum2 += d * d;
            }
        }
        const double rms = std::sqrt(sum2 / (3.0 * walks));
        const double expected = s.gyro.biasRandomWalk_dps_per_sqrt_s * std::sqrt(60.0);
        QVERIFY2(rms > 0.6 * expected && rms < 1.4 * expected,
                 std::to_string(rms / expected).c_str());
    }

    void gyroIntegratesToTheAttitude() {
        // The simulated gyro is the sensor's rate averaged over each sample period, so
        // that strapdown integration, sample by sample as the heading does (rate i over
        // the period ending at sample i), returns the simulated attitude. A point sample
        // of the rate aliased the kinks of the trunk's motion at the step boundaries: this
        // walk's integrated attitude drifted by 0.60° upright; with the measured lean the
        // heading's gyro levelling, without its pull to gravity, was off by 1.7° rms on the
        // parking loop (docs/validation.md, "The simulated gyro").
        for (double lean : {0.0, 0.84}) {
            ScenarioSettings s = quiet(scenario("parking-loop", 3));
            s.gyro.bias_dps = s.gyro.biasX_dps = s.gyro.biasY_dps = 0.0;
            s.gait.accelerationLean = lean;
            s.gait.decelerationLean = lean > 0.0 ? 0.61 : -1.0;
            const SimulatedWalk w = simulate(s);
            const Channel* g = w.recording.find(ChannelKind::AngularRate);
            QVERIFY(g);
            const auto att = [&](std::size_t i) {
                const auto& a = w.track[i].attitude;
                return Eigen::Quaterniond(a[0], a[1], a[2], a[3]);
            };
            Eigen::Quaterniond q = att(0);
            double maxErr_deg = 0.0;
            for (std::size_t i = 1; i < w.recording.size(); ++i) {
                const double dt = w.recording.time_s[i] - w.recording.time_s[i - 1];
                const Eigen::Vector3d rate(g->axes[0][i], g->axes[1][i], g->axes[2][i]);
                if (rate.norm() > 0.0)
                    q = q *
                        Eigen::Quaterniond(Eigen::AngleAxisd(rate.norm() * dt, rate.normalized()));
                q.normalize();
                maxErr_deg = std::max(maxErr_deg, q.angularDistance(att(i)) / kDeg);
            }
            if (std::getenv("PEDNAV_VERBOSE"))
                qInfo("lean %.2f: integrated gyro vs simulated attitude, max %.4f deg over %.0f s",
                      lean, maxErr_deg, w.recording.duration_s());
            QVERIFY2(maxErr_deg < 0.05, std::to_string(maxErr_deg).c_str());
        }
    }

    void mountingYawAndTilt() {
        ScenarioSettings s = quiet(scenario("backward", 2));
        s.mountingYaw_deg = 90.0;
        s.tilt_deg = 0.0;
        s.roll_deg = 0.0;
        s.gait.trunkPitch_deg = s.gait.trunkRoll_deg = s.gait.trunkYaw_deg = 0.0;
        test::makeUpright(s.gait);  // an unmoving trunk
        const SimulatedWalk w = simulate(s);
        QCOMPARE(w.recording.meta.mounting, Mounting::PlusY);
        // With the unit level and sensor +y frontal, the sensor y axis carries
        // the frontal walking-frame acceleration.
        const Channel* acc = w.recording.find(ChannelKind::Acceleration);
        double maxDiff = 0.0;
        for (std::size_t i = 0; i < w.recording.size(); i += 7) {
            maxDiff = std::max(maxDiff, std::abs(acc->axes[1][i] - w.track[i].walkAcc_ms2[0]));
            maxDiff = std::max(
                maxDiff, std::abs(acc->axes[2][i] - s.acc.gravity_ms2 - w.track[i].walkAcc_ms2[2]));
        }
        QVERIFY2(maxDiff < 1e-9, std::to_string(maxDiff).c_str());
    }

    void trunkLeansIntoItsAcceleration() {
        // GaitSettings::accelerationLean: 1 is a rigid inverted pendulum, whose frontal
        // accelerometer does not see the walker speeding up; 0 an upright trunk, whose frontal
        // reading over the first step holds the speed gained. The kinematics are the same.
        auto run = [](double lean, double slowing = -1.0) {
            ScenarioSettings s = quiet(scenario("backward", 1));
            s.tilt_deg = s.roll_deg = 0.0;
            s.gait.trunkPitch_deg = s.gait.trunkRoll_deg = s.gait.trunkYaw_deg = 0.0;
            s.gait.accelerationLean = lean;
            s.gait.decelerationLean = slowing;
            return simulate(s);
        };
        const SimulatedWalk upright = run(0.0), pendulum = run(1.0), half = run(0.5);
        const SimulatedWalk startsOnly = run(1.0, 0.0);  // leans speeding up only
        QCOMPARE(pendulum.track.size(), upright.track.size());
        double maxKinematic = 0.0, maxPitch = 0.0;
        for (std::size_t i = 0; i < upright.track.size(); ++i) {
            for (int k = 0; k < 3; ++k)
                maxKinematic = std::max(maxKinematic, std::abs(pendulum.track[i].walkAcc_ms2[k] -
                                                               upright.track[i].walkAcc_ms2[k]));
            const Eigen::Quaterniond q(pendulum.track[i].attitude[0], pendulum.track[i].attitude[1],
                                       pendulum.track[i].attitude[2],
                                       pendulum.track[i].attitude[3]);
            const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();  // sensor frontal, in ENU
            maxPitch = std::max(maxPitch, std::asin(std::clamp(-x.z(), -1.0, 1.0)) / kDeg);
        }
        QVERIFY2(maxKinematic < 1e-12, std::to_string(maxKinematic).c_str());
        QVERIFY2(maxPitch > 3.0 && maxPitch < 30.0, std::to_string(maxPitch).c_str());
        // Mean sensor-x reading over the first forward step (from rest).
        const auto& truth = upright.recording.truth.steps;
        QVERIFY(truth.size() > 2);
        auto meanFrontal = [&](const SimulatedWalk& w, double t0, double t1) {
            const Channel* acc = w.recording.find(ChannelKind::Acceleration);
            double sum = 0.0;
            int n = 0;
            for (std::size_t i = 0; i < w.recording.size(); ++i)
                if (w.recording.time_s[i] >= t0 && w.recording.time_s[i] < t1) {
                    sum += acc->axes[0][i];
                    ++n;
                }
            return sum / std::max(n, 1);
        };
        const double t0 = truth[0].time_s, t1 = truth[1].time_s;
        const double up = meanFrontal(upright, t0, t1), pe = meanFrontal(pendulum, t0, t1),
                     ha = meanFrontal(half, t0, t1);
        qInfo("first step's mean frontal reading: upright %.3f, half lean %.3f, pendulum %.3f m/s2",
              up, ha, pe);
        // What the pendulum does not see is the speed gained (the rest is the gait's own swing,
        // which both trunks see); half the lean hides half of it.
        const double gained = up - pe;
        QVERIFY2(gained > 0.5 && pe < 0.3 * up, std::to_string(gained).c_str());
        QVERIFY2(std::abs((up - ha) - 0.5 * gained) < 0.1 * gained, std::to_string(ha).c_str());
        // decelerationLean: leaning while speeding up only hides most of the start but not
        // the stop (the last forward step before the first direction change). Not all of the
        // start: the generator's first step ends slowing a little, and its last step before a
        // change starts speeding up a little (velocity overshoot of its quintic path).
        std::size_t k = 0;
        while (k + 2 < truth.size() && truth[k + 1].type == truth[k].type) ++k;
        const double s0 = truth[k].time_s, s1 = truth[k + 1].time_s;
        const double lost = meanFrontal(upright, s0, s1) - meanFrontal(pendulum, s0, s1);
        const double first = meanFrontal(startsOnly, t0, t1),
                     last = meanFrontal(startsOnly, s0, s1);
        qInfo(
            "leaning speeding up only: first step %.3f (pendulum %.3f), last forward step %.3f "
            "(upright %.3f, pendulum %.3f) m/s2",
            first, pe, last, meanFrontal(upright, s0, s1), meanFrontal(pendulum, s0, s1));
        QVERIFY2(std::abs(lost) > 0.3, std::to_string(lost).c_str());
        QVERIFY(std::abs(first - pe) < 0.3 * gained);
        QVERIFY(std::abs(last - meanFrontal(upright, s0, s1)) <
                std::abs(last - meanFrontal(pendulum, s0, s1)));
        ScenarioSettings bad = scenario("backward", 1);
        bad.gait.accelerationLean = 1.5;
        QVERIFY_EXCEPTION_THROWN(simulate(bad), std::invalid_argument);
        bad.gait.accelerationLean = 0.0;
        bad.gait.decelerationLean = 1.2;
        QVERIFY_EXCEPTION_THROWN(simulate(bad), std::invalid_argument);
        bad.gait.decelerationLean = -1.0;
        bad.gait.pathSmoothing_s = -0.1;
        QVERIFY_EXCEPTION_THROWN(simulate(bad), std::invalid_argument);
    }

    void smoothedPathStartsBeforeTheFirstStep() {
        // GaitSettings::pathSmoothing_s: the same steps, the same route and length, but the
        // walker starts moving before the first step and speeds up more gently. The mean
        // path's frontal acceleration is read from the trunk's pitch with accelerationLean 1
        // and the trunk's own oscillations off (tan(pitch) = a / g).
        auto run = [](double h) {
            ScenarioSettings s = quiet(scenario("parking-loop", 2));
            s.tilt_deg = s.roll_deg = 0.0;
            s.gait.trunkPitch_deg = s.gait.trunkRoll_deg = s.gait.trunkYaw_deg = 0.0;
            s.gait.accelerationLean = 1.0;
            s.gait.pathSmoothing_s = h;
            return simulate(s);
        };
        const SimulatedWalk quintic = run(0.0), smooth = run(0.4);
        QCOMPARE(smooth.recording.truth.steps.size(), quintic.recording.truth.steps.size());
        auto length = [](const SimulatedWalk& w) {
            double l = 0.0;
            for (std::size_t i = 1; i < w.track.size(); ++i)
                l += std::hypot(w.track[i].east_m - w.track[i - 1].east_m,
                                w.track[i].north_m - w.track[i - 1].north_m);
            return l;
        };
        const double lq = length(quintic), ls = length(smooth);
        QVERIFY2(std::abs(ls - lq) < 0.01 * lq, qPrintable(QString("%1 %2").arg(ls).arg(lq)));
        const auto& endQ = quintic.track.back();
        const auto& endS = smooth.track.back();
        QVERIFY(std::hypot(endS.east_m - endQ.east_m, endS.north_m - endQ.north_m) < 1e-6);
        const double t0 = quintic.recording.truth.steps.front().time_s;
        const auto& before = smooth.track[sampleAt(smooth, t0 - 0.2)];
        QVERIFY(std::hypot(before.east_m, before.north_m) > 1e-3);  // moving already
        const auto& still = quintic.track[sampleAt(quintic, t0 - 0.2)];
        QCOMPARE(std::hypot(still.east_m, still.north_m), 0.0);
        auto peakAcceleration = [&](const SimulatedWalk& w) {
            double peak = 0.0;
            for (const auto& tp : w.track) {
                if (tp.time_s < t0 - 0.5 || tp.time_s > t0 + 0.8) continue;
                const Eigen::Quaterniond q(tp.attitude[0], tp.attitude[1], tp.attitude[2],
                                           tp.attitude[3]);
                const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
                peak = std::max(peak, std::abs(std::tan(std::asin(-x.z()))) * 9.80665);
            }
            return peak;
        };
        const double pq = peakAcceleration(quintic), ps = peakAcceleration(smooth);
        qInfo("first start's peak mean-path acceleration: quintic %.2f, smoothed 0.4 s %.2f m/s2",
              pq, ps);
        QVERIFY2(pq > 2.0 && ps < 0.5 * pq, qPrintable(QString("%1 %2").arg(pq).arg(ps)));
    }

    void writesTheFolder() {
        const SimulatedWalk w = simulate(scenario("mixed", 1));
        const std::filesystem::path dir =
            std::filesystem::temp_directory_path() /
            ("pednav_test_sim_" + std::to_string(QCoreApplication::applicationPid()));
        std::filesystem::remove_all(dir);
        writeSimulation(w, (dir / "walk").string());
        for (const char* f :
             {"recording.csv", "truth_steps.csv", "truth_track.csv", "truth_disturbances.csv"})
            QVERIFY(std::filesystem::exists(dir / "walk" / f));
        auto lines = [&](const char* f) {
            std::ifstream in(dir / "walk" / f);
            std::vector<std::string> out;
            for (std::string l; std::getline(in, l);) out.push_back(l);
            return out;
        };
        const auto steps = lines("truth_steps.csv");
        QCOMPARE(steps.front(), std::string("time_s,type"));
        QCOMPARE(steps.size(), w.recording.truth.steps.size() + 1);
        QVERIFY(steps[1].find(",forward") != std::string::npos);
        const auto track = lines("truth_track.csv");
        QCOMPARE(track.front(), std::string("time_s,east_m,north_m,azimuth_deg"));
        const double expectRows = std::floor(w.recording.duration_s() * 10.0 + 1e-6) + 1.0;
        QVERIFY(std::abs(static_cast<double>(track.size() - 1) - expectRows) <= 1.0);
        QCOMPARE(lines("truth_disturbances.csv").front(), std::string("start_s,end_s"));
        const Recording back = importNative((dir / "walk" / "recording.csv").string());
        QCOMPARE(back.size(), w.recording.size());
        QCOMPARE(back.truth.steps.size(), w.recording.truth.steps.size());
        std::filesystem::remove_all(dir);
    }
};

QTEST_APPLESS_MAIN(TestSim)
#include "test_sim.moc"
