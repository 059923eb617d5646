// Step detection on simulated walks with exact truth (pns-method.md §5-9).
// Thresholds are the levels reached today (docs/validation.md), not the issue
// targets where those are not met: see the QWARN lines and the report.
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "pednav/core/evaluation.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/steps.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {

std::vector<Step> runStreaming(const Recording& rec, const StepSettings& s) {
    StepDetector det(rec.meanRate_hz(), s);
    const StepInputReader input(rec);
    std::vector<Step> out;
    for (std::size_t i = 0; i < rec.size(); ++i) {
        input.push(det, rec.time_s[i], i);
        for (auto& st : det.takeSteps()) out.push_back(st);
    }
    det.flush();
    for (auto& st : det.takeSteps()) out.push_back(st);
    return out;
}

Recording transformed(const Recording& in, int axis) {
    Recording r = in;
    Channel* a = r.find(ChannelKind::Acceleration);
    for (double& v : a->axes[static_cast<std::size_t>(axis)]) v = -v;
    return r;
}

StepSettings simSettings(const Recording& rec) {
    StepSettings s;
    s.mounting = rec.meta.mounting == Mounting::Auto ? Mounting::PlusX : rec.meta.mounting;
    return s;
}

/// onOff()'s defaults: the scenario as it is, the test settings as they are.
struct AsScenario {
    void operator()(sim::ScenarioSettings&) const {}
};
/// onOff()'s walker with an upright trunk (test::makeUpright).
struct Upright {
    void operator()(sim::ScenarioSettings& sc) const { test::makeUpright(sc.gait); }
};
struct AsSimSettings {
    void operator()(StepSettings&, const sim::ScenarioSettings&) const {}
};

/// Seeds firstSeed.. (`seeds` of them) of a scenario (changed by `walker` before it is
/// simulated), scored with the test settings (changed by `on`, which sees the seed's scenario)
/// first and with `off` applied to those second: the on → off comparison of one addition.
template <class Off, class On = AsSimSettings, class Walker = AsScenario>
std::vector<std::pair<StepEvaluation, StepEvaluation>> onOff(const char* scenario, int seeds,
                                                             Off off, On onChange = {},
                                                             Walker walker = {},
                                                             int firstSeed = 1) {
    std::vector<std::pair<StepEvaluation, StepEvaluation>> out;
    for (int seed = firstSeed; seed < firstSeed + seeds; ++seed) {
        sim::ScenarioSettings sc = sim::scenario(scenario, static_cast<std::uint64_t>(seed));
        walker(sc);
        const auto walk = sim::simulate(sc);
        StepSettings on = simSettings(walk.recording);
        onChange(on, sc);
        StepSettings o = on;
        off(o);
        out.emplace_back(evaluateSteps(detectSteps(walk.recording, on).steps, walk.recording.truth),
                         evaluateSteps(detectSteps(walk.recording, o).steps, walk.recording.truth));
    }
    return out;
}

/// Sample i of a 3-axis channel (sensor frame).
Eigen::Vector3d sampleOf(const Channel& c, std::size_t i) {
    return Eigen::Vector3d(c.axes[0][i], c.axes[1][i], c.axes[2][i]);
}

/// The first sample at or after time t.
std::size_t sampleAt(const Recording& rec, double t) {
    return static_cast<std::size_t>(std::lower_bound(rec.time_s.begin(), rec.time_s.end(), t) -
                                    rec.time_s.begin());
}

/// The mean specific force over the recording (sensor frame); its direction is up.
Eigen::Vector3d meanSpecificForce(const Recording& rec) {
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < rec.size(); ++i) sum += sampleOf(*acc, i);
    return sum / double(rec.size());
}

/// The mean direction of the specific force over the recording: up, in the sensor frame.
Eigen::Vector3d meanUp(const Recording& rec) {
    return meanSpecificForce(rec).normalized();
}

/// The recording with its gyro replaced by a steady turn about meanUp() [°/s].
Recording steadyTurn(Recording r, double rate_dps) {
    const Eigen::Vector3d up = meanUp(r);
    Channel* g = r.find(ChannelKind::AngularRate);
    for (int k = 0; k < 3; ++k)
        std::fill(g->axes[static_cast<std::size_t>(k)].begin(),
                  g->axes[static_cast<std::size_t>(k)].end(), up[k] * rate_dps * M_PI / 180.0);
    return r;
}

/// The recording without its gyro.
Recording withoutGyro(const Recording& r) {
    return test::withoutChannel(r, ChannelKind::AngularRate);
}

/// A simulated walk without its gyro (a phone's accelerometer-only recording), standing
/// initialStand_s before and finalStand_s after it, and the same walk handled (test::handledCopy)
/// from 3 s after its first sample and from 4 s before its last, for 1.5 s each.
struct HandledWalk {
    Recording worn, handled;
    double onAt = 0.0, offAt = 0.0, handle_s = 1.5;
};
HandledWalk handledWalk(sim::ScenarioSettings sc, double initialStand_s, double finalStand_s) {
    sc.initialStand_s = initialStand_s;
    sc.finalStand_s = finalStand_s;
    HandledWalk h;
    h.worn = test::withoutChannel(sim::simulate(sc).recording, ChannelKind::AngularRate);
    h.onAt = h.worn.time_s.front() + 3.0;
    h.offAt = h.worn.time_s.back() - 4.0;
    h.handled = test::handledCopy(h.worn, h.onAt, h.offAt, h.handle_s);
    return h;
}

/// The steps whose middle lies outside the [from, to) intervals, as (start, end, type): what
/// a rule that only drops steps in those intervals must leave as it was.
std::vector<std::tuple<double, double, StepType>> stepsOutside(
    const std::vector<Step>& steps, const std::vector<std::pair<double, double>>& intervals) {
    std::vector<std::tuple<double, double, StepType>> w;
    for (const Step& st : steps) {
        const double mid = 0.5 * (st.start_s + st.end_s);
        bool inside = false;
        for (const auto& [a, b] : intervals) inside = inside || (mid >= a && mid < b);
        if (!inside) w.emplace_back(st.start_s, st.end_s, st.type);
    }
    return w;
}

/// The mean of one score over the seeds of onOff(): with the addition, then without it.
std::pair<double, double> meanOf(const std::vector<std::pair<StepEvaluation, StepEvaluation>>& r,
                                 double StepEvaluation::*score) {
    double on = 0, off = 0;
    for (const auto& [a, b] : r) {
        on += a.*score / double(r.size());
        off += b.*score / double(r.size());
    }
    return {on, off};
}

/// e's confusion added to sum's: StepEvaluation::typeAccuracyOf() of the sum is pooled over
/// the matched steps of every evaluation added.
void addConfusion(StepEvaluation& sum, const StepEvaluation& e) {
    for (std::size_t t = 0; t < 5; ++t)
        for (std::size_t d = 0; d < 5; ++d) sum.confusion[t][d] += e.confusion[t][d];
}

/// Pooled over the seeds of onOff(): the share of the matched true steps of type `t` typed
/// `t`, with the addition, then without it (NaN: no such step).
std::pair<double, double> typedAsItself(
    const std::vector<std::pair<StepEvaluation, StepEvaluation>>& r, StepType t) {
    StepEvaluation on, off;
    for (const auto& [a, b] : r) {
        addConfusion(on, a);
        addConfusion(off, b);
    }
    return {on.typeAccuracyOf(t), off.typeAccuracyOf(t)};
}

/// onOff()'s mean F1 and its pooled left and right typing: with the addition, then without.
struct Sides {
    std::pair<double, double> f1, left, right;
};
Sides sidesOf(const std::vector<std::pair<StepEvaluation, StepEvaluation>>& r) {
    return {meanOf(r, &StepEvaluation::f1), typedAsItself(r, StepType::Left),
            typedAsItself(r, StepType::Right)};
}

/// Mean F1 and pooled confusion of a scenario's seeds first..last with the test settings,
/// checking that no two steps start together (a bout's last step, closed when no boundary
/// followed it within maxStepDuration_s, is not emitted again when its boundary comes late).
struct SeedScores {
    double f1 = 0.0;
    StepEvaluation pooled;  ///< the seeds' confusions summed (addConfusion)
    QString twoStarts;      ///< the first seed and time where two steps start
    double typed(StepType t) const { return pooled.typeAccuracyOf(t); }
};
/// lean NaN: the scenario's walker (IPOL's lean, 0.84 and 0.61); else the trunk leans by
/// `lean` speeding up and by `slowingLean` slowing down (negative: `lean`).
SeedScores scoreSeeds(const std::string& name, std::uint64_t first, std::uint64_t last,
                      double lean = NAN, double slowingLean = -1.0) {
    SeedScores r;
    for (std::uint64_t seed = first; seed <= last; ++seed) {
        sim::ScenarioSettings sc = sim::scenario(name, seed);
        if (std::isfinite(lean)) {
            sc.gait.accelerationLean = lean;  // sim::GaitSettings::accelerationLean
            sc.gait.decelerationLean = slowingLean;
        }
        const auto walk = sim::simulate(sc);
        const auto res = detectSteps(walk.recording, simSettings(walk.recording));
        for (std::size_t i = 1; i < res.steps.size(); ++i)
            if (!(res.steps[i].start_s > res.steps[i - 1].start_s + 1e-9) && r.twoStarts.isEmpty())
                r.twoStarts =
                    QString("seed %1: two steps start at %2 s").arg(seed).arg(res.steps[i].start_s);
        const auto ev = evaluateSteps(res.steps, walk.recording.truth);
        r.f1 += ev.f1 / double(last - first + 1);
        addConfusion(r.pooled, ev);
    }
    return r;
}

/// "mean F1 …, forward …, backward …, left …, right …" of pooled seed scores.
QString figuresOf(const SeedScores& sc) {
    return QString::asprintf("mean F1 %.4f, forward %.3f, backward %.3f, left %.3f, right %.3f",
                             sc.f1, sc.typed(StepType::Forward), sc.typed(StepType::Backward),
                             sc.typed(StepType::Left), sc.typed(StepType::Right));
}
/// The first type typed as itself below its floor (floors per true type: forward, backward,
/// left, right; −1: none), as a message; empty when every type reaches its floor.
QString belowFloors(const SeedScores& sc, const QVector<double>& minTyped) {
    for (int t = 0; t < 4; ++t) {
        const double typed = sc.typed(static_cast<StepType>(t));
        if (minTyped[t] >= 0 && !(typed >= minTyped[t]))
            return QString("%1 typed as itself %2 (floor %3)")
                .arg(stepTypeName(static_cast<StepType>(t)))
                .arg(typed)
                .arg(minTyped[t]);
    }
    return {};
}

}  // namespace

class TestStepsSim : public QObject {
    Q_OBJECT
  private slots:
    void scenarios_data() {
        QTest::addColumn<QString>("name");
        QTest::addColumn<double>("minF1");
        QTest::addColumn<double>("minForward");
        /// type accuracy of the left and of the right steps (-1: none)
        QTest::addColumn<double>("minLeft");
        QTest::addColumn<double>("minBackward");  ///< -1: none
        // The issue's targets on the default (leaning) walker, every one of them; the upright
        // walker's figures are in docs/validation.md ("The leaning walker as the default").
        QTest::newRow("parking-loop") << "parking-loop" << 0.995 << 0.99 << -1.0 << -1.0;
        QTest::newRow("backward") << "backward" << 0.995 << 0.99 << -1.0 << 0.97;
        QTest::newRow("lateral") << "lateral" << 0.995 << 0.99 << 0.97 << -1.0;
        QTest::newRow("mixed") << "mixed" << 0.995 << 0.99 << 0.97 << 0.97;
    }
    void scenarios() {
        QFETCH(QString, name);
        QFETCH(double, minF1);
        QFETCH(double, minForward);
        QFETCH(double, minLeft);
        QFETCH(double, minBackward);
        const SeedScores sc = scoreSeeds(name.toStdString(), 1, 10);
        QVERIFY2(sc.twoStarts.isEmpty(), qPrintable(sc.twoStarts));
        const double fwd = sc.typed(StepType::Forward);
        qInfo("%s: mean F1 %.4f, forward %.3f, backward %.3f, left %.3f, right %.3f",
              qPrintable(name), sc.f1, fwd, sc.typed(StepType::Backward), sc.typed(StepType::Left),
              sc.typed(StepType::Right));
        if (sc.f1 < 0.995) QWARN("issue target F1 >= 0.995 not reached (docs/validation.md)");
        QVERIFY2(sc.f1 >= minF1, qPrintable(QString("F1 %1").arg(sc.f1)));
        QVERIFY2(fwd >= minForward, qPrintable(QString("forward %1").arg(fwd)));
        if (minBackward >= 0.0)
            QVERIFY2(sc.typed(StepType::Backward) >= minBackward,
                     qPrintable(QString("backward %1").arg(sc.typed(StepType::Backward))));
        if (minLeft >= 0.0) {
            QVERIFY2(sc.typed(StepType::Left) >= minLeft,
                     qPrintable(QString("left %1").arg(sc.typed(StepType::Left))));
            QVERIFY2(sc.typed(StepType::Right) >= minLeft,
                     qPrintable(QString("right %1").arg(sc.typed(StepType::Right))));
        }
    }
    void heldOutSeeds_data() {
        // Minimum type accuracies per true type (forward, backward, left, right; -1: none)
        // on seeds 11-40, which no rule was tuned on before the eleventh session measured
        // them (docs/validation.md, "Seeds 11-40"): on the default (leaning) walker the
        // issue's targets (forward 0.99, the others 0.97); the upright walker's floors are
        // otherTrunks' rows.
        QTest::addColumn<QString>("name");
        QTest::addColumn<QVector<double>>("minTyped");
        QTest::newRow("parking-loop") << "parking-loop" << QVector<double>{0.99, -1, -1, -1};
        QTest::newRow("backward") << "backward" << QVector<double>{0.99, 0.97, -1, -1};
        QTest::newRow("lateral") << "lateral" << QVector<double>{0.99, -1, 0.97, 0.97};
        QTest::newRow("mixed") << "mixed" << QVector<double>{0.99, 0.97, 0.97, 0.97};
    }
    void heldOutSeeds() {
        // The scenarios' seeds 1-10 are those of the issue's targets and of every measurement
        // in docs/validation.md; 30 further seeds (new walkers, tilts, durations, bouts) show
        // how far the figures hold for walks no rule was tuned on. F1 must stay at the issue's
        // target; type accuracies are floors below today's levels (a regression fails).
        QFETCH(QString, name);
        QFETCH(QVector<double>, minTyped);
        const SeedScores sc = scoreSeeds(name.toStdString(), 11, 40);
        QVERIFY2(sc.twoStarts.isEmpty(), qPrintable(sc.twoStarts));
        qInfo("%s, seeds 11-40: %s", qPrintable(name), qPrintable(figuresOf(sc)));
        QVERIFY2(sc.f1 >= 0.995, qPrintable(QString("F1 %1").arg(sc.f1)));
        const QString low = belowFloors(sc, minTyped);
        QVERIFY2(low.isEmpty(), qPrintable(low));
    }
    void otherTrunks_data() {
        // Trunks other than the default one (IPOL's, leaning by 0.84 speeding up and 0.61
        // slowing down: docs/validation.md, "Does the trunk lean into its acceleration?"):
        // leaning by 0.7 both ways, and upright (the simulator's walker before the thirteenth
        // session, which reads the whole speed change of its starts, stops and reversals).
        // Type floors at today's levels less about two points; floors per true type: forward,
        // backward, left, right (-1: none).
        QTest::addColumn<QString>("name");
        QTest::addColumn<double>("lean");
        QTest::addColumn<double>("slowingLean");
        QTest::addColumn<int>("firstSeed");
        QTest::addColumn<int>("lastSeed");
        QTest::addColumn<QVector<double>>("minTyped");
        // One row: the scenario, the lean both ways (0: upright), its seeds and floors.
        auto row = [](const char* name, double lean, int first, int last, QVector<double> floors) {
            const QString tag = lean > 0.0 ? QString(", %1").arg(lean)
                                           : QString(", upright, seeds %1-%2").arg(first).arg(last);
            QTest::newRow(qPrintable(name + tag))
                << QString(name) << lean << -1.0 << first << last << floors;
        };
        const QVector<double> forwardOnly{0.99, -1, -1, -1};
        row("parking-loop", 0.7, 1, 10, forwardOnly);
        row("backward", 0.7, 1, 10, {0.98, 0.98, -1, -1});
        row("lateral", 0.7, 1, 10, {0.98, -1, 0.97, 0.97});
        row("mixed", 0.7, 1, 10, {0.97, 0.95, 0.97, 0.97});
        // Upright, seeds 1-10 (backward: forward 0.963, backward 0.996; lateral: 0.997,
        // left 0.983, right 0.990; mixed: 0.962, 0.975, 1.000, 1.000) and 11-40 (backward
        // 0.970, 0.984; mixed 0.936, 0.951, ...).
        row("parking-loop", 0.0, 1, 10, forwardOnly);
        row("backward", 0.0, 1, 10, {0.95, 0.97, -1, -1});
        row("lateral", 0.0, 1, 10, {0.99, -1, 0.97, 0.97});
        row("mixed", 0.0, 1, 10, {0.95, 0.95, 0.97, 0.97});
        row("parking-loop", 0.0, 11, 40, forwardOnly);
        row("backward", 0.0, 11, 40, {0.95, 0.96, -1, -1});
        row("lateral", 0.0, 11, 40, {0.98, -1, 0.97, 0.97});
        row("mixed", 0.0, 11, 40, {0.91, 0.92, 0.96, 0.96});
    }
    void leaningTrunkHidesTheSpeedUp() {
        // What the detector's frontal axis reads over a walk's first and last step, upright
        // and leaning (lateral walk, seeds 1-20: its forward bouts start and end at rest);
        // IPOL's lower back reads about −0.1 and −0.4 m/s2 (test_steps_real).
        double first[2], last[2];
        for (int lean = 0; lean < 2; ++lean) {
            test::EdgeFrontal all;
            for (std::uint64_t seed = 1; seed <= 20; ++seed) {
                sim::ScenarioSettings sc = sim::scenario("lateral", seed);
                sc.gait.accelerationLean = lean ? 0.7 : 0.0;
                sc.gait.decelerationLean = -1.0;  // the same slowing down
                const auto walk = sim::simulate(sc);
                const auto e = test::edgeStepFrontal(walk.recording, simSettings(walk.recording));
                all.first_ms2.insert(all.first_ms2.end(), e.first_ms2.begin(), e.first_ms2.end());
                all.last_ms2.insert(all.last_ms2.end(), e.last_ms2.begin(), e.last_ms2.end());
            }
            first[lean] = test::median(all.first_ms2);
            last[lean] = test::median(all.last_ms2);
            qInfo(
                "lateral seeds 1-20, lean %.1f: mean filtered frontal over a walk's first step "
                "median %.2f m/s2 (%zu), over its last %.2f m/s2 (%zu)",
                lean ? 0.7 : 0.0, first[lean], all.first_ms2.size(), last[lean],
                all.last_ms2.size());
        }
        QVERIFY(first[0] > 0.8 && last[0] < -0.6);  // the upright trunk reads the speed change
        QVERIFY(first[1] < 0.6 * first[0] && last[1] > 0.6 * last[0]);
    }
    void otherTrunks() {
        // However much the trunk leans into its starts and stops (hiding the speed it gains
        // from its own accelerometer, or not at all), the steps must be found.
        QFETCH(QString, name);
        QFETCH(double, lean);
        QFETCH(double, slowingLean);
        QFETCH(int, firstSeed);
        QFETCH(int, lastSeed);
        QFETCH(QVector<double>, minTyped);
        const SeedScores sc = scoreSeeds(name.toStdString(), std::uint64_t(firstSeed),
                                         std::uint64_t(lastSeed), lean, slowingLean);
        QVERIFY2(sc.twoStarts.isEmpty(), qPrintable(sc.twoStarts));
        qInfo("%s, lean %.2f/%.2f, seeds %d-%d: %s", qPrintable(name), lean,
              slowingLean < 0 ? lean : slowingLean, firstSeed, lastSeed, qPrintable(figuresOf(sc)));
        QVERIFY2(sc.f1 >= 0.995, qPrintable(QString("F1 %1").arg(sc.f1)));
        const QString low = belowFloors(sc, minTyped);
        QVERIFY2(low.isEmpty(), qPrintable(low));
    }
    void noSidestepsInFastTurns() {
        // StepSettings::lateralMaxTurnRate_dps: in the walked turns of the mixed walks the
        // trunk's sway made lateral "steps" over forward ones; without them more forward
        // steps are typed forward, and no F1 is lost.
        for (const char* name : {"mixed", "lateral"}) {
            const auto r = onOff(name, 10, [](StepSettings& o) { o.lateralMaxTurnRate_dps = 0.0; });
            const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
            const auto [fOn, fOff] = typedAsItself(r, StepType::Forward);
            qInfo("%s: forward typed forward %.4f without the limit, %.4f with it; F1 %.4f, %.4f",
                  name, fOff, fOn, f1Off, f1On);
            QVERIFY(fOn >= fOff + 0.002);
            QVERIFY(f1On >= f1Off - 1e-9);
        }
        // lateralTurnRateWindow_s: the limit also over each third of a candidate. In the
        // parking loop's turns a candidate beside the turn's fastest part turned slowly on
        // average; with the window those forward steps stay forward.
        const auto r =
            onOff("parking-loop", 10, [](StepSettings& o) { o.lateralTurnRateWindow_s = 0.0; });
        const auto [fOn, fOff] = typedAsItself(r, StepType::Forward);
        const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
        qInfo(
            "parking-loop: forward typed forward %.4f over the whole candidate only, %.4f "
            "over its thirds too; F1 %.4f, %.4f",
            fOff, fOn, f1Off, f1On);
        QVERIFY(fOn >= fOff + 0.0005);
        QVERIFY(f1On >= f1Off - 1e-9);
        // A window below the sample period is one sample per part (not 10⁹ empty parts per
        // candidate): the same steps as a window of one sample period.
        const auto walk = sim::simulate(sim::scenario("lateral", 1));
        StepSettings perSample = simSettings(walk.recording), tiny = perSample;
        perSample.lateralTurnRateWindow_s = 0.99 / walk.recording.meanRate_hz();
        tiny.lateralTurnRateWindow_s = 1e-9;
        const auto a = detectSteps(walk.recording, perSample).steps;
        const auto b = detectSteps(walk.recording, tiny).steps;
        QCOMPARE(b.size(), a.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            QCOMPARE(b[i].start_s, a[i].start_s);
            QCOMPARE(b[i].type, a[i].type);
        }
    }
    void newDirectionWithALeaningTrunk() {
        // StepSettings::phaseVoteNewDirection: a trunk leaning into its acceleration
        // (accelerationLean 0.7, as IPOL's lower back) leaves the first step of a new
        // direction ambiguous, between a clear step of the old one and clear steps of the
        // new; it takes the new direction. Both types gain at least 0.03 in both walks
        // (backward: forward 0.940 → 1.000, backward 0.907 → 1.000), detection unchanged. With
        // the upright trunk the ambiguous step is not always that one: printed, with F1 kept.
        auto lean = [](sim::ScenarioSettings& sc) {
            sc.gait.accelerationLean = 0.7;
            sc.gait.decelerationLean = -1.0;
        };
        auto off = [](StepSettings& o) { o.phaseVoteNewDirection = false; };
        for (const char* name : {"backward", "mixed"}) {
            const auto r = onOff(name, 10, off, AsSimSettings{}, lean);
            const auto [fOn, fOff] = typedAsItself(r, StepType::Forward);
            const auto [bOn, bOff] = typedAsItself(r, StepType::Backward);
            const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
            const auto u = onOff(name, 10, off, AsSimSettings{}, Upright{});
            const auto [ufOn, ufOff] = typedAsItself(u, StepType::Forward);
            const auto [ubOn, ubOff] = typedAsItself(u, StepType::Backward);
            const auto [uf1On, uf1Off] = meanOf(u, &StepEvaluation::f1);
            qInfo(
                "%s, leaning: forward %.3f without the rule, %.3f with it; backward %.3f, %.3f; "
                "upright: forward %.3f, %.3f; backward %.3f, %.3f",
                name, fOff, fOn, bOff, bOn, ufOff, ufOn, ubOff, ubOn);
            QVERIFY(fOn >= fOff + 0.03 && bOn >= bOff + 0.03);
            QVERIFY(std::abs(f1On - f1Off) < 1e-9 && std::abs(uf1On - uf1Off) < 1e-9);
        }
    }
    void directionChangesTakeTheNewType() {
        // StepSettings::phaseVoteTransition: at a change from backward to forward walking the
        // stride that ends with the first forward step still holds the last backward one, and
        // the next stride is not yet clear of it: two ambiguous phases of opposite signs
        // between clear ones. The first takes the sign of the steps after it.
        // Forward typing gains at least this in each scenario on the upright walker the rule
        // was built on (backward: 0.905 → 0.963). The leaning trunk (the default walker) leaves
        // the ambiguity on the new direction's first step instead (newDirectionWithALeaningTrunk):
        // there the rule must cost nothing.
        auto off = [](StepSettings& o) { o.phaseVoteTransition = false; };
        for (const auto& [name, gain] : {std::pair{"backward", 0.03}, std::pair{"mixed", 0.01}}) {
            const auto r = onOff(name, 10, off, AsSimSettings{}, Upright{});
            const auto [fOn, fOff] = typedAsItself(r, StepType::Forward);
            const auto [bOn, bOff] = typedAsItself(r, StepType::Backward);
            const auto l = onOff(name, 10, off);
            const auto [lfOn, lfOff] = typedAsItself(l, StepType::Forward);
            const auto [lbOn, lbOff] = typedAsItself(l, StepType::Backward);
            qInfo(
                "%s, upright: forward typed forward %.3f without the rule, %.3f with it; backward "
                "%.3f, %.3f; leaning: forward %.3f, %.3f; backward %.3f, %.3f",
                name, fOff, fOn, bOff, bOn, lfOff, lfOn, lbOff, lbOn);
            QVERIFY(fOn >= fOff + gain);
            QVERIFY(bOn >= bOff - 1e-9);
            QVERIFY(lfOn >= lfOff - 1e-9 && lbOn >= lbOff - 1e-9);
        }
    }
    void walkingOnAfterSidesteps() {
        // §8 degenerate test: a step is short against its neighbours on its own axis. The
        // first frontal steps after a lateral bout (sidesteps last about twice as long) are
        // whole steps: every true frontal step among the first three after a sidestep is
        // found within the scoring tolerance.
        int checked = 0, found = 0;
        for (std::uint64_t seed = 1; seed <= 10; ++seed) {
            const auto walk = sim::simulate(sim::scenario("lateral", seed));
            const auto steps = detectSteps(walk.recording, simSettings(walk.recording)).steps;
            const auto ev = evaluateSteps(steps, walk.recording.truth);
            const auto& truth = walk.recording.truth.steps;
            auto lateral = [](StepType t) { return t == StepType::Left || t == StepType::Right; };
            for (std::size_t k = 1; k < truth.size(); ++k) {
                if (lateral(truth[k].type)) continue;
                bool afterSidestep = false;
                for (std::size_t j = k >= 3 ? k - 3 : 0; j < k; ++j)
                    afterSidestep = afterSidestep || lateral(truth[j].type);
                if (!afterSidestep || truth[k].time_s - truth[k - 1].time_s > 1.5) continue;
                ++checked;
                for (const auto& st : steps)
                    if (st.evidence.axis == StepAxis::Frontal &&
                        std::abs(st.start_s + ev.offset_s - truth[k].time_s) <= 0.2) {
                        ++found;
                        break;
                    }
            }
        }
        qInfo("frontal steps just after sidesteps: %d of %d found", found, checked);
        QVERIFY(checked > 50);
        QCOMPARE(found, checked);
    }
    void closingStepsNeedMotion() {
        // StepSettings::closingMinMotion_ms2: the simulated walker stops dead after the last
        // step of a bout, so the bout's last boundary is the end of that step, and a closing
        // step started there matches no true step. With the check those go, and no true step
        // is lost.
        for (const char* name : {"backward", "mixed"}) {
            const auto r = onOff(name, 5, [](StepSettings& o) { o.closingMinMotion_ms2 = 0.0; });
            const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
            const auto [recallOn, recallOff] = meanOf(r, &StepEvaluation::recall);
            qInfo("%s: F1 %.4f without the check, %.4f with it; recall %.4f, %.4f", name, f1Off,
                  f1On, recallOff, recallOn);
            QVERIFY(f1On >= f1Off + 0.005);
            QVERIFY(recallOn >= recallOff - 1e-9);
        }
    }
    void backwardBoutsKeepTheirFirstStep() {
        // StepSettings::openingMinMotion_ms2: a backward bout's first boundary is the end of
        // its first step. Without the opening step that step is missed after every pause;
        // with it, recall rises and no forward bout gains a step (parking loop: forward only).
        // Measured on the upright walker; the leaning trunk's bouts open without it, and
        // there it must cost nothing.
        auto off = [](StepSettings& o) { o.openingMinMotion_ms2 = 0.0; };
        const auto [recallOn, recallOff] =
            meanOf(onOff("backward", 5, off, AsSimSettings{}, Upright{}), &StepEvaluation::recall);
        const auto [leanOn, leanOff] = meanOf(onOff("backward", 5, off), &StepEvaluation::recall);
        qInfo(
            "backward, upright: recall %.4f without the opening steps, %.4f with them; leaning: "
            "%.4f, %.4f",
            recallOff, recallOn, leanOff, leanOn);
        QVERIFY(recallOn >= recallOff + 0.005);
        QVERIFY(leanOn >= leanOff - 1e-9);
        const auto loop = sim::simulate(sim::scenario("parking-loop", 1));
        StepSettings on = simSettings(loop.recording), without = on;
        off(without);
        QCOMPARE(detectSteps(loop.recording, on).steps.size(),
                 detectSteps(loop.recording, without).steps.size());
    }
    void forwardBoutsKeepTheirFirstStep() {
        // StepSettings::openingForward: a forward bout that starts from rest after a reversal
        // can have its first boundary at the end of its first step, as a backward bout has;
        // its opening step is kept when its vertical range is a step's. Recall rises in the
        // backward walk on both trunks; IPOL and Oxford are unchanged (test_steps_real: their
        // weight shifts before the first heel strike reach about 0.3 of a step's range).
        auto off = [](StepSettings& o) { o.openingForward = false; };
        const auto lean = onOff("backward", 10, off);
        const auto up = onOff("backward", 10, off, AsSimSettings{}, Upright{});
        const auto [rOn, rOff] = meanOf(lean, &StepEvaluation::recall);
        const auto [f1On, f1Off] = meanOf(lean, &StepEvaluation::f1);
        const auto [uOn, uOff] = meanOf(up, &StepEvaluation::recall);
        const auto [uf1On, uf1Off] = meanOf(up, &StepEvaluation::f1);
        const auto [fOn, fOff] = typedAsItself(lean, StepType::Forward);
        qInfo(
            "backward, leaning: recall %.4f without forward openings, %.4f with them (F1 %.4f, "
            "%.4f); upright: recall %.4f, %.4f (F1 %.4f, %.4f)",
            rOff, rOn, f1Off, f1On, uOff, uOn, uf1Off, uf1On);
        QVERIFY(rOn >= rOff + 0.002 && f1On >= f1Off + 0.001);
        QVERIFY(uOn >= uOff + 0.001 && uf1On >= uf1Off);
        QVERIFY(fOn >= fOff - 1e-9);
        // Forward walks from standing gain nothing: no opening before their first heel strike.
        for (const char* name : {"parking-loop", "lateral"}) {
            const auto r = onOff(name, 10, off);
            const auto [on, off0] = meanOf(r, &StepEvaluation::f1);
            QVERIFY2(std::abs(on - off0) < 1e-9, name);
        }
    }
    void lateralBoutsKeepTheirLastStep() {
        // StepSettings::lateralBoutEndSearch: after the last sidestep of a bout the walk's sway
        // hides the lateral minimum that ends it; searching the lowest local minimum near one
        // lateral window recovers that step. In the mixed walks (a sidestep bout straight
        // into a walk or into a bout to the other side) F1 rises; nothing is lost elsewhere.
        const auto mixed =
            onOff("mixed", 10, [](StepSettings& o) { o.lateralBoutEndSearch = false; });
        const auto lateral =
            onOff("lateral", 10, [](StepSettings& o) { o.lateralBoutEndSearch = false; });
        const auto [f1On, f1Off] = meanOf(mixed, &StepEvaluation::f1);
        const auto [f1LatOn, f1LatOff] = meanOf(lateral, &StepEvaluation::f1);
        qInfo("F1 without the search, with it: mixed %.4f, %.4f; lateral %.4f, %.4f", f1Off, f1On,
              f1LatOff, f1LatOn);
        QVERIFY(f1On >= f1Off + 0.003);
        QVERIFY(f1LatOn >= f1LatOff - 1e-9);
    }
    void autoMountingReplaysTheFirstSeconds() {
        // StepSettings::autoMountingReplay: with the mounting learnt (auto), the axis moves
        // while the walker stands and at the first strides; the first steps were built from
        // samples projected on those axes. The replay projects them again on each new axis
        // and detects again. Measured on the upright walker, forward typed forward over seeds
        // 1-10: lateral 0.9867 → 0.9967, parking loop 0.9981 → 0.9997 (docs/validation.md). The
        // leaning trunk reads less of its first speed-up, which had misled the first axes: there
        // the replay must cost nothing, and the target holds.
        auto off = [](StepSettings& o) { o.autoMountingReplay = false; };
        auto learnt = [](StepSettings& on, const sim::ScenarioSettings&) {
            on.mounting = Mounting::Auto;
        };
        for (const char* name : {"lateral", "parking-loop"}) {
            const auto r = onOff(name, 10, off, learnt, Upright{});
            const auto [on, off0] = typedAsItself(r, StepType::Forward);
            const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
            const auto l = onOff(name, 10, off, learnt);
            const auto [lOn, lOff] = typedAsItself(l, StepType::Forward);
            const auto [lf1On, lf1Off] = meanOf(l, &StepEvaluation::f1);
            qInfo(
                "%s, mounting auto, upright: forward typed forward %.4f without the replay, %.4f "
                "with it; F1 %.4f, %.4f; leaning: forward %.4f, %.4f; F1 %.4f, %.4f",
                name, off0, on, f1Off, f1On, lOff, lOn, lf1Off, lf1On);
            QVERIFY(on >= 0.99 && lOn >= 0.99);  // the issue's target for forward steps
            QVERIFY(on >= off0 + 0.001);
            QVERIFY(f1On >= f1Off - 1e-9);
            QVERIFY(lOn >= lOff - 1e-9 && lf1On >= lf1Off - 1e-9);
        }
    }
    void learntMountingAtAnyYaw() {
        // §2: the frontal axis learnt (mounting auto) whichever way the unit is turned on the
        // trunk: the sensor's x axis lateral (90°, 270°), backward (180°) or between (135°)
        // gives the figures of the unit worn with x frontal (0°), within 0.01 or one step of
        // the type's pooled count (mixed has 80-90 left steps over seeds 1-10) (seeds 1-10).
        auto learntAt = [](const char* name, double yaw) {
            return onOff(
                name, 10, [](StepSettings&) {},
                [](StepSettings& on, const sim::ScenarioSettings&) {
                    on.mounting = Mounting::Auto;
                },
                [yaw](sim::ScenarioSettings& sc) { sc.mountingYaw_deg = yaw; });
        };
        for (const char* name : {"backward", "lateral", "mixed"}) {
            const auto atZero = learntAt(name, 0.0);
            for (double yaw : {90.0, 135.0, 180.0, 270.0}) {
                const auto turned = learntAt(name, yaw);
                const double f1 = meanOf(turned, &StepEvaluation::f1).first;
                qInfo("%s, unit turned %.0f deg, mounting auto: F1 %.4f (at 0 deg: %.4f)", name,
                      yaw, f1, meanOf(atZero, &StepEvaluation::f1).first);
                QVERIFY(f1 >= 0.995);
                for (StepType t :
                     {StepType::Forward, StepType::Backward, StepType::Left, StepType::Right}) {
                    const double ref = typedAsItself(atZero, t).first;
                    if (std::isnan(ref)) continue;
                    const double got = typedAsItself(turned, t).first;
                    StepEvaluation pooled;
                    for (const auto& e : turned) addConfusion(pooled, e.first);
                    double count = 0;
                    for (std::size_t d = 0; d < 5; ++d)
                        count += pooled.confusion[static_cast<std::size_t>(t)][d];
                    QVERIFY2(got >= ref - std::max(0.01, 1.0 / std::max(count, 1.0) + 1e-9),
                             qPrintable(QString("%1 at %2 deg: %3 typed as itself, at 0 deg %4")
                                            .arg(stepTypeName(t))
                                            .arg(yaw)
                                            .arg(got)
                                            .arg(ref)));
                }
            }
        }
    }
    void secondSidestepConfirmsTheFirst() {
        // StepSettings::lateralOpeningConfirm: a bout's first sidestep found by the start
        // search but smaller than lateralOpeningMinRangeRatio × the walk's steps (lateral range
        // 0.8-1.0 × on some walkers) is kept when the next sidestep continues the bout; the
        // frontal steps it overlaps wait for that decision. Measured on the mixed walk's
        // held-out seeds 11-40 (docs/validation.md), upright walker: left 0.965 → 0.987, F1
        // 0.9960 → 0.9971; seeds 1-10, IPOL and Oxford unchanged (no second sidestep after a
        // stop). On the leaning walker the gain is smaller (printed); it must cost nothing.
        auto off = [](StepSettings& o) { o.lateralOpeningConfirm = false; };
        const auto r = onOff("mixed", 30, off, AsSimSettings{}, Upright{}, 11);
        {
            const auto l = onOff("mixed", 30, off, AsSimSettings{}, AsScenario{}, 11);
            const auto [lf1, lleft, lright] = sidesOf(l);
            qInfo(
                "mixed seeds 11-40, leaning: left typed left %.3f without the confirmation, %.3f "
                "with it; right %.3f, %.3f; F1 %.4f, %.4f",
                lleft.second, lleft.first, lright.second, lright.first, lf1.second, lf1.first);
            QVERIFY(lleft.first >= lleft.second - 1e-9 && lright.first >= lright.second - 1e-9);
            QVERIFY(lf1.first >= lf1.second - 1e-9);
        }
        const auto [f1, left, right] = sidesOf(r);
        const auto [f1On, f1Off] = f1;
        const auto [leftOn, leftOff] = left;
        const auto [rightOn, rightOff] = right;
        const auto [fwdOn, fwdOff] = typedAsItself(r, StepType::Forward);
        qInfo(
            "mixed seeds 11-40, upright: left typed left %.3f without the confirmation, %.3f with "
            "it; "
            "right %.3f, %.3f; forward %.3f, %.3f; F1 %.4f, %.4f",
            leftOff, leftOn, rightOff, rightOn, fwdOff, fwdOn, f1Off, f1On);
        QVERIFY(leftOn >= leftOff + 0.01);
        QVERIFY(rightOn >= rightOff - 1e-9);
        // The case that showed it: mixed seed 14's left bout after a forward walk (true left
        // steps from 28.07 s). Its first sidestep is 0.99 × the walk's steps; it is found, and
        // its evidence says why (upright, as it was found).
        sim::ScenarioSettings sc14 = sim::scenario("mixed", 14);
        Upright{}(sc14);
        const auto walk = sim::simulate(sc14);
        const auto steps = detectSteps(walk.recording, simSettings(walk.recording)).steps;
        const auto first = std::find_if(steps.begin(), steps.end(), [](const Step& x) {
            return x.evidence.correction == StepCorrection::ConfirmedOpening;
        });
        QVERIFY(first != steps.end());
        QCOMPARE(first->type, StepType::Left);
        QCOMPARE(first->evidence.axis, StepAxis::Lateral);
        QVERIFY(std::abs(first->start_s - 28.07) < 0.1);
        QCOMPARE(QString(stepCorrectionName(first->evidence.correction)),
                 QString("confirmed_opening"));
        QVERIFY(fwdOn >= fwdOff - 1e-9);
        QVERIFY(f1On >= f1Off + 0.0005);
    }
    void lateralBoutsKeepTheirFirstStep() {
        // StepSettings::lateralBoutStartSearch: a sidestep bout straight out of a forward walk
        // has its first starting minimum hidden by the walk's lower sway minimum; the search
        // finds it, so that step is typed left (it was a forward step), and no step is lost.
        for (const char* name : {"lateral", "mixed"}) {
            const auto r =
                onOff(name, 10, [](StepSettings& o) { o.lateralBoutStartSearch = false; });
            const auto [f1On, f1Off] = meanOf(r, &StepEvaluation::f1);
            const auto [on, off] = typedAsItself(r, StepType::Left);
            qInfo("%s: left typed left %.3f without the search, %.3f with it; F1 %.4f, %.4f", name,
                  off, on, f1Off, f1On);
            QVERIFY(on >= 0.97);  // the issue's target for left steps
            QVERIFY(on >= off + 0.05);
            QVERIFY(f1On >= f1Off);
        }
        // lateralOpeningMinRangeRatio reaches the detector: asking the first sidestep to be
        // five times the frontal steps' size leaves those steps to the frontal detector, unless
        // the next sidestep confirms them (lateralOpeningConfirm, whose floor is its own).
        const auto walk = sim::simulate(sim::scenario("lateral", 1));
        const auto byDefault = evaluateSteps(
            detectSteps(walk.recording, simSettings(walk.recording)).steps, walk.recording.truth);
        for (const char* strictJson : {R"({"lateralOpeningMinRangeRatio": 5,
                                           "lateralOpeningConfirm": false})",
                                       R"({"lateralOpeningMinRangeRatio": 5,
                                           "lateralOpeningConfirmRangeRatio": 5})"}) {
            StepSettings five = stepSettingsFromJson(strictJson);
            five.mounting = Mounting::PlusX;
            const auto strict =
                evaluateSteps(detectSteps(walk.recording, five).steps, walk.recording.truth);
            QVERIFY2(
                strict.typeAccuracyOf(StepType::Left) < byDefault.typeAccuracyOf(StepType::Left),
                strictJson);
        }
    }
    void sidestepsStartMoving() {
        // StepSettings::lateralOpeningMinMotion_ms2: after standing, the first lateral minimum
        // lies in the standing walker's noise, and the candidate from it to the first push is
        // no sidestep. Since each side has its lane, such a candidate mostly has the wrong
        // side's shape and its lane drops it anyway: the check's gain was on the IPOL walkers,
        // and with autoMountingReplay it is there only without the replay (test_steps_real).
        // Here: it loses no true step and adds no false one.
        for (const char* name : {"mixed", "lateral"}) {
            const auto r =
                onOff(name, 10, [](StepSettings& o) { o.lateralOpeningMinMotion_ms2 = 0.0; });
            const auto [pOn, pOff] = meanOf(r, &StepEvaluation::precision);
            const auto [rOn, rOff] = meanOf(r, &StepEvaluation::recall);
            qInfo("%s: precision %.4f without the check, %.4f with it; recall %.4f, %.4f", name,
                  pOff, pOn, rOff, rOn);
            QVERIFY(pOn >= pOff - 1e-9);
            QVERIFY(rOn >= rOff - 1e-9);
        }
    }
    void stepsWithSmallFrontalSwings() {
        // §8 amplitude test: a frontal step whose frontal range is below 0.25 × its
        // neighbours' is degenerate, unless it turns (turningStepRate_dps: in a pivot the
        // trunk turns more than it moves forward) or its vertical swing is a step's
        // (degenerateVerticalKeepFraction: the first step from standing). The forward walk of
        // the parking loop with the frontal swing of every 6th step damped to 10 %: the
        // published test alone merges those steps into a neighbour; either exemption keeps
        // them.
        const auto walk = sim::simulate(sim::scenario("parking-loop", 3));
        Recording rec = walk.recording;
        const StepSettings s = simSettings(rec);
        Channel* acc = rec.find(ChannelKind::Acceleration);
        const auto& truth = rec.truth.steps;
        const Eigen::Vector3d up = meanUp(rec);
        // The frontal direction: sensor x (mounting +x) levelled.
        const Eigen::Vector3d front = (Eigen::Vector3d::UnitX() - up.x() * up).normalized();
        int damped = 0;
        for (std::size_t k = 6; k + 1 < truth.size(); k += 6) {
            if (truth[k + 1].time_s - truth[k].time_s > 1.0) continue;  // across a pause
            const std::size_t a = sampleAt(rec, truth[k].time_s - 0.1),
                              b = sampleAt(rec, truth[k + 1].time_s + 0.1);
            double mean = 0;
            for (std::size_t i = a; i < b; ++i)
                for (int j = 0; j < 3; ++j) mean += front[j] * acc->axes[j][i] / double(b - a);
            for (std::size_t i = a; i < b; ++i) {
                double f = 0;
                for (int j = 0; j < 3; ++j) f += front[j] * acc->axes[j][i];
                for (int j = 0; j < 3; ++j) acc->axes[j][i] -= 0.9 * (f - mean) * front[j];
            }
            ++damped;
        }
        QVERIFY(damped > 30);
        QVERIFY(rec.find(ChannelKind::AngularRate) != nullptr);
        const Recording turning = steadyTurn(rec, 90.0), noGyro = withoutGyro(rec);
        StepSettings frontalRangeOnly = s;
        frontalRangeOnly.degenerateVerticalKeepFraction = 0.0;
        const auto merged = evaluateSteps(detectSteps(noGyro, frontalRangeOnly).steps, rec.truth);
        const auto byVertical = evaluateSteps(detectSteps(noGyro, s).steps, rec.truth);
        const auto byTurn = evaluateSteps(detectSteps(turning, frontalRangeOnly).steps, rec.truth);
        qInfo(
            "%d damped steps: recall %.4f with the frontal range alone, %.4f with the "
            "vertical swing, %.4f turning",
            damped, merged.recall, byVertical.recall, byTurn.recall);
        const double lost = 0.5 * damped / double(merged.nTrue);
        QVERIFY(byVertical.recall >= merged.recall + lost);
        QVERIFY(byTurn.recall >= merged.recall + lost);
    }
    void missedMeanCrossingIsSplit() {
        // StepSettings::missedCrossingDipFraction: when the vertical's mean shifts for a
        // moment (a unit tilting in its pouch, a walker setting off again), one of its
        // troughs can stay above minus the hysteresis, and §5 then sees one window with two
        // humps a step apart: two steps that it took for one. The parking loop with a
        // raised-cosine upward offset, 1.5 steps wide, centred on the trough of every 8th
        // step, 1.2 × that trough's depth (raw): the published segmentation loses those
        // steps; the split gives them back. The clean walks are never split.
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
            const auto walk = sim::simulate(sim::scenario("parking-loop", seed));
            Recording rec = walk.recording;
            const StepSettings s = simSettings(rec);
            StepSettings off = s;
            off.missedCrossingDipFraction = 0.0;
            Channel* acc = rec.find(ChannelKind::Acceleration);
            const Eigen::Vector3d up = meanUp(rec);
            const double g = meanSpecificForce(rec).norm();
            const auto& truth = rec.truth.steps;
            int shifted = 0;
            for (std::size_t k = 5; k + 2 < truth.size(); k += 8) {
                const double a = truth[k].time_s, d = truth[k + 1].time_s - a;
                if (d > 1.0) continue;  // across a pause
                double trough = 0;      // the raw vertical's lowest point mid-step
                for (std::size_t i = sampleAt(rec, a + 0.3 * d); i < sampleAt(rec, a + 0.7 * d);
                     ++i)
                    trough = std::min(trough, up.dot(sampleOf(*acc, i)) - g);
                const std::size_t i0 = sampleAt(rec, a - 0.25 * d),
                                  i1 = sampleAt(rec, a + 1.25 * d);
                for (std::size_t i = i0; i < i1; ++i) {
                    const double x = double(i - i0) / double(i1 - i0);
                    const double lift = -1.2 * trough * 0.5 * (1.0 - std::cos(2.0 * M_PI * x));
                    for (int j = 0; j < 3; ++j) acc->axes[j][i] += lift * up[j];
                }
                ++shifted;
            }
            QVERIFY(shifted > 30);
            const auto cleanRun = detectSteps(walk.recording, s);
            const auto clean = evaluateSteps(cleanRun.steps, rec.truth);
            const auto splitRun = detectSteps(rec, s);
            const auto split = evaluateSteps(splitRun.steps, rec.truth);
            const auto published = evaluateSteps(detectSteps(rec, off).steps, rec.truth);
            qInfo(
                "seed %d, %d troughs lifted: recall %.4f clean, %.4f without the split, %.4f "
                "with it (%zu windows split)",
                int(seed), shifted, clean.recall, published.recall, split.recall,
                splitRun.missedCrossings);
            QCOMPARE(cleanRun.missedCrossings, std::size_t(0));
            // Each split boundary marks the step ending and the one starting there (either may
            // be merged or dropped later); a clean walk has none.
            auto marked = [](const std::vector<Step>& steps) {
                return std::count_if(steps.begin(), steps.end(),
                                     [](const Step& x) { return x.evidence.missedCrossing; });
            };
            QCOMPARE(marked(cleanRun.steps), std::ptrdiff_t(0));
            QVERIFY(marked(splitRun.steps) >= std::ptrdiff_t(splitRun.missedCrossings));
            QVERIFY(marked(splitRun.steps) <= 2 * std::ptrdiff_t(splitRun.missedCrossings));
            QVERIFY(published.recall <= clean.recall - 0.5 * shifted / double(clean.nTrue));
            QVERIFY(splitRun.missedCrossings >= std::size_t(shifted) * 9 / 10);
            QVERIFY(split.recall >= clean.recall - 0.005);
            QVERIFY(split.precision >= clean.precision - 0.005);
        }
    }
    void turningStepsAreForward() {
        // StepSettings::turningStepRate_dps: the same backward walk with its gyro replaced
        // by a steady turn about the vertical. Turning at 90 °/s every frontal step is
        // forward; at 20 °/s (below the 45 °/s default) the steps keep their own types; no
        // gyro at all is the same as the rule off.
        const auto walk = sim::simulate(sim::scenario("backward", 3));
        const Recording& rec = walk.recording;
        const StepSettings s = simSettings(rec);
        QVERIFY(rec.find(ChannelKind::AngularRate) != nullptr);
        auto backwardShare = [](const std::vector<Step>& steps) {
            double b = 0, f = 0;
            for (const Step& x : steps) {
                if (x.evidence.axis != StepAxis::Frontal) continue;
                ++f;
                if (x.type == StepType::Backward) ++b;
            }
            return f > 0 ? b / f : 0.0;
        };
        const auto fast = detectSteps(steadyTurn(rec, 90.0), s).steps;
        const auto slow = detectSteps(steadyTurn(rec, 20.0), s).steps;
        const auto own = detectSteps(rec, s).steps;  // the simulator never turns walking backward
        const Recording noGyro = withoutGyro(rec);
        StepSettings off = s;
        off.turningStepRate_dps = 0.0;
        const auto a = detectSteps(noGyro, s).steps, b = detectSteps(rec, off).steps;
        qInfo("backward share of the frontal steps: own gyro %.3f, 20 deg/s %.3f, 90 deg/s %.3f",
              backwardShare(own), backwardShare(slow), backwardShare(fast));
        QVERIFY(backwardShare(own) > 0.3);
        QCOMPARE(backwardShare(slow), backwardShare(own));
        QCOMPARE(backwardShare(fast), 0.0);
        for (const Step& x : fast)
            if (x.evidence.axis == StepAxis::Frontal) {
                QVERIFY(x.evidence.turning);
                QVERIFY(std::abs(x.evidence.turnRate_dps - 90.0) < 2.0);
            }
        QCOMPARE(a.size(), b.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            QVERIFY(std::isnan(a[i].evidence.turnRate_dps));
            QVERIFY(a[i].type == b[i].type);
        }
    }
    void boutEdgeStepsAreShorter() {
        // §9 + boutEdgeLengthFactor: the first and last frontal step of each bout are 0.6 ×
        // their §9 length, and the walk's detected distance gets closer to the truth.
        double errOn = 0.0, errOff = 0.0;
        int edges = 0;
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
            const auto walk = sim::simulate(sim::scenario("mixed", seed));
            StepSettings on = simSettings(walk.recording), off = on;
            off.boutEdgeLengthFactor = 1.0;
            const auto a = detectSteps(walk.recording, on).steps;
            const auto b = detectSteps(walk.recording, off).steps;
            QCOMPARE(a.size(), b.size());
            double da = 0.0, db = 0.0, truth = 0.0;
            for (std::size_t i = 0; i < a.size(); ++i) {
                da += a[i].length_m;
                db += b[i].length_m;
                const bool frontalEdge = a[i].evidence.boutEdge;
                if (frontalEdge) {
                    ++edges;
                    QCOMPARE(a[i].evidence.axis, StepAxis::Frontal);
                    QVERIFY(std::abs(a[i].length_m - 0.6 * b[i].length_m) < 1e-9);
                } else {
                    QCOMPARE(a[i].length_m, b[i].length_m);
                }
            }
            QVERIFY(a.front().evidence.boutEdge);  // the walk's first frontal step
            for (std::size_t k = 1; k < walk.track.size(); ++k)
                truth += std::hypot(walk.track[k].east_m - walk.track[k - 1].east_m,
                                    walk.track[k].north_m - walk.track[k - 1].north_m);
            errOn += std::abs(da / truth - 1.0);
            errOff += std::abs(db / truth - 1.0);
        }
        qInfo("bout-edge steps %d; distance error %.1f %% with the factor, %.1f %% without", edges,
              100.0 * errOn / 3.0, 100.0 * errOff / 3.0);
        QVERIFY(edges >= 12);
        QVERIFY(errOn < errOff);
    }
    void batchEqualsStreaming() {
        const auto walk = sim::simulate(sim::scenario("mixed", 3));
        const StepSettings s = simSettings(walk.recording);
        const auto batch = detectSteps(walk.recording, s).steps;
        const auto stream = runStreaming(walk.recording, s);
        QCOMPARE(stream.size(), batch.size());
        for (std::size_t i = 0; i < batch.size(); ++i) {
            QCOMPARE(stream[i].start_s, batch[i].start_s);
            QVERIFY(stream[i].type == batch[i].type);
        }
    }
    void turnPivotsLeaveWalkedTurnsAlone() {
        // pivotDensityFraction takes a U-turn's double-support pivot (IPOL, test_steps_real);
        // the simulator's corners and turns are walked, their turning steps dense: the same
        // steps with and without it.
        for (const char* name : {"parking-loop", "mixed"})
            for (std::uint64_t seed = 1; seed <= 3; ++seed) {
                const auto walk = sim::simulate(sim::scenario(name, seed));
                StepSettings off = simSettings(walk.recording);
                off.pivotDensityFraction = 0.0;
                const auto a = detectSteps(walk.recording, simSettings(walk.recording)).steps;
                const auto b = detectSteps(walk.recording, off).steps;
                QCOMPARE(a.size(), b.size());
                std::size_t turning = 0;
                for (std::size_t i = 0; i < a.size(); ++i) {
                    QCOMPARE(a[i].start_s, b[i].start_s);
                    QVERIFY(a[i].type == b[i].type);
                    QVERIFY(a[i].evidence.correction != StepCorrection::MergedPivot);
                    if (a[i].evidence.turning) ++turning;
                }
                QVERIFY(turning > 0);  // the walk turns: the rule was asked
            }
    }
    void evaluationPairsContactsWithStepEnds() {
        // Ten contiguous steps of 0.55 s from a first toe-off at 2.0 s; the truth is their
        // heel strikes (the end of each), inside a trial from that toe-off to the last strike.
        std::vector<Step> steps(10);
        GroundTruth truth;
        for (int k = 0; k < 10; ++k) {
            steps[k].start_s = 2.0 + 0.55 * k;
            steps[k].end_s = steps[k].start_s + 0.55;
            steps[k].type = StepType::Forward;
            truth.steps.push_back({steps[k].end_s, StepType::Forward});
        }
        truth.trials.push_back({2.0, steps.back().end_s, "trial"});
        truth.stepEvent = TruthStepEvent::Contact;
        const StepEvaluation contact = evaluateSteps(steps, truth);
        QCOMPARE(contact.matched, std::size_t(10));
        QCOMPARE(contact.nPred, std::size_t(10));
        QVERIFY(std::abs(contact.offset_s) < 1e-9);
        // Read as step starts, the first step (from the toe-off) has no strike of its own
        // and the last strike no step starting there: one false and one missed step.
        truth.stepEvent = TruthStepEvent::Start;
        const StepEvaluation start = evaluateSteps(steps, truth);
        QCOMPARE(start.matched, std::size_t(9));
        QVERIFY(start.f1 < 0.91);
    }
    void boundedDelay() {
        // When a step becomes final, at most 4 later steps have ended (§8); with the mounting
        // given, and learnt (auto: the first seconds are replayed, autoMountingReplay).
        const auto walk = sim::simulate(sim::scenario("parking-loop", 2));
        const Recording& rec = walk.recording;
        for (bool learnt : {false, true}) {
            StepSettings s = simSettings(rec);
            if (learnt) s.mounting = Mounting::Auto;
            StepDetector det(rec.meanRate_hz(), s);
            const StepInputReader input(rec);
            std::vector<std::pair<Step, double>> emitted;
            for (std::size_t i = 0; i < rec.size(); ++i) {
                input.push(det, rec.time_s[i], i);
                for (auto& st : det.takeSteps())
                    emitted.emplace_back(st, rec.time_s[i] - det.filterDelay_s());
            }
            QVERIFY(emitted.size() > 100);
            int worst = 0;
            for (std::size_t i = 0; i < emitted.size(); ++i) {
                int later = 0;
                for (std::size_t j = i + 1; j < emitted.size(); ++j)
                    if (emitted[j].first.end_s <= emitted[i].second) ++later;
                worst = std::max(worst, later);
            }
            qInfo("mounting %s: worst delay: %d later steps ended before a step was final",
                  learnt ? "auto" : "given", worst);
            QVERIFY(worst <= 4);
        }
    }
    void mirrorLateralSwapsLeftRight() {
        // Each side has its lateral lane (left: between minima of l, right: between minima of
        // −l), and mirroring the lateral axis swaps the lanes: the mirrored walk gives the
        // same steps, at the same times, with left and right swapped (pns-method.md §6).
        auto mirrored = [](StepType t) {
            return t == StepType::Left    ? StepType::Right
                   : t == StepType::Right ? StepType::Left
                                          : t;
        };
        int lateral = 0, steps = 0, same = 0;
        for (const char* name : {"lateral", "mixed"})
            for (std::uint64_t seed = 1; seed <= 4; ++seed) {
                const auto walk = sim::simulate(sim::scenario(name, seed));
                const StepSettings s = simSettings(walk.recording);
                const auto a = detectSteps(walk.recording, s).steps;
                const auto b =
                    detectSteps(transformed(walk.recording, 1), s).steps;  // sensor y mirrored
                QCOMPARE(b.size(), a.size());
                for (std::size_t i = 0; i < a.size(); ++i) {
                    ++steps;
                    lateral += a[i].evidence.axis == StepAxis::Lateral;
                    same += std::abs(a[i].start_s - b[i].start_s) < 1e-9 &&
                            std::abs(a[i].end_s - b[i].end_s) < 1e-9 &&
                            b[i].type == mirrored(a[i].type);
                }
            }
        qInfo("%d steps (%d lateral), %d the same with left and right swapped", steps, lateral,
              same);
        QVERIFY(lateral > 100);
        QCOMPARE(same, steps);
    }
    void reverseFrontalSwapsForwardBackward() {
        int frontal = 0, swapped = 0;
        for (std::uint64_t seed = 1; seed <= 3; ++seed) {
            const auto walk = sim::simulate(sim::scenario("backward", seed));
            const StepSettings s = simSettings(walk.recording);
            const auto a = detectSteps(walk.recording, s).steps;
            const auto b =
                detectSteps(transformed(walk.recording, 0), s).steps;  // sensor x reversed
            for (const auto& x : a) {
                if (x.type != StepType::Forward && x.type != StepType::Backward) continue;
                ++frontal;
                for (const auto& y : b)
                    if (std::abs(y.start_s - x.start_s) < 0.3 &&
                        y.type == (x.type == StepType::Forward ? StepType::Backward
                                                               : StepType::Forward)) {
                        ++swapped;
                        break;
                    }
            }
        }
        qInfo("frontal steps %d, swapped by reversal %d", frontal, swapped);
        QVERIFY(frontal > 50);
        // The issue's target: every one (207 of 208 before openingForward: the reversed
        // backward bout's first step, its boundary late as a backward walker's).
        QCOMPARE(swapped, frontal);
    }
    void anyForwardWalker() {
        // pns-method.md §4: every rule must hold for any walker. The parking loop walked by
        // brisk to very slow walkers (forward steps of 0.44-1.1 s) with strong to weak trunk
        // accelerations (× 1 to × 0.3 on every axis), the mounting given and learnt.
        for (double durationFactor : {0.8, 1.3, 2.0})
            for (double amplitudeFactor : {1.0, 0.5, 0.3})
                for (bool learnt : {false, true}) {
                    double f1 = 0.0, forward = 0.0, duration_s = 0.0;
                    const int seeds = 3;
                    for (int seed = 1; seed <= seeds; ++seed) {
                        auto sc = sim::scenario("parking-loop", static_cast<std::uint64_t>(seed));
                        sc.stepDuration_s *= durationFactor;
                        duration_s = sc.stepDuration_s;
                        sim::GaitSettings& g = sc.gait;
                        for (double* a : {&g.forwardFrontal_ms2, &g.forwardVertical_ms2,
                                          &g.forwardSway_ms2, &g.heelStrike_ms2})
                            *a *= amplitudeFactor;
                        const auto walk = sim::simulate(sc);
                        StepSettings s = simSettings(walk.recording);
                        if (learnt) s.mounting = Mounting::Auto;
                        const auto ev = evaluateSteps(detectSteps(walk.recording, s).steps,
                                                      walk.recording.truth);
                        f1 += ev.f1 / seeds;
                        forward += ev.typeAccuracyOf(StepType::Forward) / seeds;
                    }
                    qInfo(
                        "steps %.2f s, accelerations x %.1f, mounting %s: F1 %.4f, forward "
                        "typed forward %.3f",
                        duration_s, amplitudeFactor, learnt ? "auto" : "given", f1, forward);
                    QVERIFY(f1 >= 0.995);
                    QVERIFY(forward >= (amplitudeFactor >= 0.5 ? 0.98 : 0.97));
                }
    }
    void slowSidestepsWithTheirWindow() {
        // §5: the lateral window is the walker's typical sidestep duration (0.9 s by default).
        // A slower walker (the lateral scenario with every step 1.3 and 1.6 times longer:
        // sidesteps of 1.11 and 1.36 s) is found again when lateralWindow_s is set to their
        // duration; with the default, sidesteps longer than lateralMaxDurationFactor × 0.9 s
        // are not sidesteps (printed beside it, docs/validation.md).
        for (double factor : {1.3, 1.6}) {
            double window_s = 0.0;  // the last seed's sidestep duration (printed)
            const auto r = onOff(
                "lateral", 5,
                [](StepSettings& byDefault) {
                    byDefault.lateralWindow_s = StepSettings{}.lateralWindow_s;
                },
                [&](StepSettings& own, const sim::ScenarioSettings& sc) {
                    own.lateralWindow_s = window_s = sc.lateralStepDuration_s;
                },
                [&](sim::ScenarioSettings& sc) {
                    sc.stepDuration_s *= factor;
                    sc.lateralStepDuration_s *= factor;
                });
            const Sides sides = sidesOf(r);
            const auto [f1Own, f1Default] = sides.f1;
            const auto [leftOwn, leftDefault] = sides.left;
            const auto [rightOwn, rightDefault] = sides.right;
            qInfo(
                "sidesteps of %.2f s: window %.2f s: F1 %.4f, left %.3f, right %.3f; default "
                "window: F1 %.4f, left %.3f, right %.3f",
                window_s, window_s, f1Own, leftOwn, rightOwn, f1Default, leftDefault, rightDefault);
            QVERIFY(f1Own >= 0.995);
            QVERIFY(leftOwn >= 0.97);
            QVERIFY(rightOwn >= 0.97);
        }
    }
    void rateIndependence() {
        for (double rate : {25.0, 60.0, 200.0, 400.0}) {
            auto sc = sim::scenario("parking-loop", 4);
            sc.rate_hz = rate;
            const auto walk = sim::simulate(sc);
            const auto ev =
                evaluateSteps(detectSteps(walk.recording, simSettings(walk.recording)).steps,
                              walk.recording.truth);
            qInfo("rate %.0f Hz: F1 %.4f", rate, ev.f1);
            QVERIFY(ev.f1 >= 0.97);
        }
    }
    void handledUnitGivesNoStep() {
        // StepSettings::handlingTiltChange_deg: the unit is handled before the walk and after
        // it (test::handledCopy). No gyro, as a phone's accelerometer-only recording. Without the
        // test the handling gives steps; with it none, and the test changes no other step.
        int handlingSteps = 0;
        double minHandlingTilt = 180.0;
        for (const char* name : {"parking-loop", "mixed"}) {
            for (int seed = 1; seed <= 5; ++seed) {
                const HandledWalk hw =
                    handledWalk(sim::scenario(name, static_cast<std::uint64_t>(seed)), 7.0, 6.0);
                const Recording &worn = hw.worn, &handled = hw.handled;
                const double onAt = hw.onAt, offAt = hw.offAt, handle_s = hw.handle_s;
                const std::vector<std::pair<double, double>> handling = {
                    {onAt, onAt + handle_s + 0.5}, {offAt - 0.5, offAt + handle_s}};
                StepSettings on = simSettings(worn), off = on;
                off.handlingTiltChange_deg = 0.0;
                auto count = [&](const std::vector<Step>& steps) {
                    return int(steps.size() - stepsOutside(steps, handling).size());
                };
                const auto asWorn = detectSteps(worn, on).steps;
                const auto handledRun = detectSteps(handled, on);
                const auto& withTest = handledRun.steps;
                const auto without = detectSteps(handled, off).steps;
                // The count the batch reports (summary.json handling_dropped): what went.
                QVERIFY(handledRun.handlingDropped >= without.size() - withTest.size());
                QCOMPARE(handledRun.handlingDropped == 0, withTest.size() == without.size());
                QCOMPARE(detectSteps(worn, on).handlingDropped, std::size_t(0));
                // The largest tilt change of a worn step at a walk's edge (a pause before or
                // after it), where the test applies.
                double maxTilt = 0.0;
                const double pause = on.maxStepDuration_s;
                for (std::size_t k = 0; k < asWorn.size(); ++k)
                    if (k == 0 || k + 1 == asWorn.size() ||
                        asWorn[k].start_s - asWorn[k - 1].end_s >= pause ||
                        asWorn[k + 1].start_s - asWorn[k].end_s >= pause)
                        maxTilt = std::max(maxTilt, asWorn[k].evidence.tiltChange_deg);
                for (const Step& st : without)
                    if (stepsOutside({st}, handling).empty())
                        minHandlingTilt = std::min(minHandlingTilt, st.evidence.tiltChange_deg);
                const auto evWorn = evaluateSteps(asWorn, worn.truth);
                const auto evOn = evaluateSteps(withTest, handled.truth);
                qInfo(
                    "%s seed %d: handling steps %d without the test, %d with it; walk matched "
                    "%zu of %zu (worn %zu); largest tilt change of a worn step at a walk's edge "
                    "%.1f deg",
                    name, seed, count(without), count(withTest), evOn.matched, evOn.nTrue,
                    evWorn.matched, maxTilt);
                handlingSteps += count(without);
                QCOMPARE(count(withTest), 0);
                QCOMPARE(count(asWorn), 0);
                QVERIFY(stepsOutside(withTest, handling) == stepsOutside(without, handling));
                // The handling may cost the walk's first step, with or without the test (the
                // §7 area-density threshold remembers its strong candidates): one at most.
                QVERIFY(evOn.matched + 1 >= evWorn.matched);
                QVERIFY(maxTilt < 0.5 * StepSettings{}.handlingTiltChange_deg);
            }
        }
        qInfo("%d handling steps without the test; the least tilted turns by %.1f deg",
              handlingSteps, minHandlingTilt);
        QVERIFY(handlingSteps >= 10);  // the handling gives steps: the test has work to do
    }
    void shortWalksAfterHandling() {
        // StepSettings::handlingTiltChange_deg: a unit picked up, then a walk of two to four
        // steps half a second later, then the unit taken off two seconds after the walk. The
        // test drops the handling and none of the walk's true steps (its rule for the rest of
        // a handling reads only a step that follows the dropped one directly).
        int walkSteps = 0;
        for (int n : {2, 3, 4}) {
            for (int seed = 1; seed <= 3; ++seed) {
                sim::ScenarioSettings sc =
                    sim::scenario("parking-loop", static_cast<std::uint64_t>(seed));
                sim::Segment walkSeg;
                walkSeg.kind = sim::Segment::Kind::Walk;
                walkSeg.steps = n;
                sc.segments = {walkSeg};
                sc.dipoles.clear();
                const HandledWalk hw = handledWalk(sc, 5.0, 6.0);
                const Recording &worn = hw.worn, &handled = hw.handled;
                const double onAt = hw.onAt, offAt = hw.offAt, handle_s = hw.handle_s;
                const std::vector<std::pair<double, double>> handling = {{onAt, onAt + handle_s},
                                                                         {offAt, offAt + handle_s}};
                StepSettings on = simSettings(worn), off = on;
                off.handlingTiltChange_deg = 0.0;
                const auto withTest = detectSteps(handled, on).steps;
                const auto without = detectSteps(handled, off).steps;
                const auto kept = stepsOutside(withTest, handling);
                const auto ev = evaluateSteps(withTest, handled.truth);
                qInfo(
                    "%d steps, seed %d: %zu of %zu steps kept outside the handling (%zu "
                    "without the test), %zu true steps matched of %zu",
                    n, seed, kept.size(), withTest.size(), stepsOutside(without, handling).size(),
                    ev.matched, ev.nTrue);
                // Every step kept is one the walk has without the test, and no true step is
                // lost. (A junk candidate of such a short walk can go with the handling: the
                // §8 neighbours of a step no longer include the dropped handling candidates,
                // as in the 2-step walk of seed 1, whose 1.2 s "backward" step at 6.1 s, 0.56 s
                // after the last heel strike, is then a half step.)
                const auto outsideWithout = stepsOutside(without, handling);
                for (const auto& st : kept)
                    QVERIFY(std::find(outsideWithout.begin(), outsideWithout.end(), st) !=
                            outsideWithout.end());
                QCOMPARE(kept.size(), withTest.size());
                const auto evWithout = evaluateSteps(without, handled.truth);
                QVERIFY(ev.matched >= evWithout.matched);
                walkSteps += int(kept.size());
            }
        }
        QVERIFY(walkSteps >= 2 * 3 * 3);  // the short walks are found
    }
    void wrongMountingIsFound() {
        // checkMounting: the simulated walks are worn with sensor x forward (seeds 1-3 of
        // every scenario). A sideways or reversed mounting lies 90° or 180° from the walk's
        // frontal axis and is a mismatch; +x is within a few degrees; Auto is not checked.
        for (const char* name : {"parking-loop", "mixed", "lateral", "backward"}) {
            for (int seed = 1; seed <= 3; ++seed) {
                const auto walk = sim::simulate(sim::scenario(name, std::uint64_t(seed)));
                StepSettings s;
                double worst = 0.0;
                for (Mounting m :
                     {Mounting::PlusX, Mounting::MinusX, Mounting::PlusY, Mounting::MinusY}) {
                    s.mounting = m;
                    const MountingCheck c = checkMounting(walk.recording, s);
                    QVERIFY(c.checked);
                    QCOMPARE(c.nearest, Mounting::PlusX);
                    QCOMPARE(c.mismatch, m != Mounting::PlusX);
                    if (m == Mounting::PlusX) worst = c.angle_deg;
                    if (m == Mounting::MinusX) QVERIFY(c.angle_deg > 160.0);
                    if (m == Mounting::PlusY || m == Mounting::MinusY)
                        QVERIFY(std::abs(c.angle_deg - 90.0) < 20.0);
                }
                QVERIFY2(worst < 10.0, qPrintable(QString::number(worst)));
                s.mounting = Mounting::Auto;
                QVERIFY(!checkMounting(walk.recording, s).checked);
                if (qEnvironmentVariableIsSet("PEDNAV_VERBOSE")) {
                    QString line = QString("%1 seed %2:").arg(name).arg(seed);
                    for (Mounting m :
                         {Mounting::PlusX, Mounting::MinusX, Mounting::PlusY, Mounting::MinusY}) {
                        s.mounting = m;
                        line += QString(" %1 %2 deg")
                                    .arg(mountingName(m))
                                    .arg(checkMounting(walk.recording, s).angle_deg, 0, 'f', 1);
                    }
                    qInfo("%s", qPrintable(line));
                }
            }
        }
        // A unit worn almost upright (tilted by 5°): its z axis keeps less than
        // frontalHorizontalMin of its length on the horizontal plane, so a +z mounting is
        // nearly vertical, whatever its angle to the walk, and is said so.
        sim::ScenarioSettings upright = sim::scenario("parking-loop", 1);
        upright.tilt_deg = 5.0;
        upright.roll_deg = 0.0;
        StepSettings vz;
        vz.mounting = Mounting::PlusZ;
        const MountingCheck cz = checkMounting(sim::simulate(upright).recording, vz);
        QVERIFY(cz.checked && cz.verticalMounting && cz.mismatch);
        QCOMPARE(cz.nearest, Mounting::PlusX);
        const std::string said = mountingCheckMessage(cz, vz.mounting);
        QVERIFY2(said.find("+z is nearly vertical") != std::string::npos &&
                     said.find("nearest +x") != std::string::npos,
                 said.c_str());
        // Standing still: nothing to learn from, nothing said.
        StepSettings s;
        s.mounting = Mounting::MinusY;
        QVERIFY(
            !checkMounting(sim::simulate(sim::scenario("stand-still", 1)).recording, s).checked);
    }
    /// placementWarning: a unit on a foot, ankle, shank or shoe is said (the walker's steps
    /// are not in its signal); a trunk-worn unit, an armband or no stated placement is not.
    void placementWarningNamesAFoot() {
        Recording rec = sim::simulate(sim::scenario("parking-loop", 1)).recording;
        QVERIFY(placementWarning(rec).empty());
        for (const auto& [key, value, foot] :
             {std::tuple<const char*, const char*, bool>{"position", "left foot", true},
              {"position", "right foot", true},
              {"placement", "Ankle", true},
              {"position", "lower back", false},
              {"placement", "NeckPouch", false},
              {"placement", "armband", false},
              {"Position", "Right_Ankle", true},
              {"position", "footpath", false},
              {"device", "foot switch", false}}) {
            Recording r = rec;
            r.meta.extra.emplace_back(key, value);
            const std::string w = placementWarning(r);
            QVERIFY2(w.empty() != foot, value);
            if (foot) QVERIFY2(w.find(value) != std::string::npos, w.c_str());
        }
    }
    /// handTurnedWarning: a unit turned every way by hand (the acceleration's direction
    /// sweeps round the sensor) is told; the simulated walks, worn on the trunk, are not, nor
    /// is a walk followed by as long lying still in another attitude.
    void handTurnedUnitIsSaid() {
        for (const char* name : {"parking-loop", "mixed", "calibration-circle"}) {
            const Recording walk = sim::simulate(sim::scenario(name, 1)).recording;
            QVERIFY2(attitudeSpread(walk).medianFromUsual_deg < 10.0, name);
            QVERIFY2(handTurnedWarning(walk).empty(), name);
        }
        // 40 s at 100 Hz, turned about x at 40 deg/s for 20 s, then about y.
        Recording hand;
        Channel& acc = hand.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        for (int i = 0; i < 4000; ++i) {
            const double t = 0.01 * i, a = 40.0 * t * 3.14159265358979 / 180.0;
            hand.time_s.push_back(t);
            const Eigen::Vector3d g = i < 2000 ? Eigen::Vector3d(0, std::sin(a), std::cos(a))
                                               : Eigen::Vector3d(std::sin(a), 0, std::cos(a));
            for (int k = 0; k < 3; ++k) acc.axes[k].push_back(9.81 * g[k]);
        }
        const AttitudeSpread spread = attitudeSpread(hand);
        QVERIFY(spread.medianFromUsual_deg > 45.0 && spread.changeP90_deg > 30.0);
        const std::string w = handTurnedWarning(hand);
        QVERIFY2(w.find("turned by hand") != std::string::npos, w.c_str());
        QCOMPARE(recordingWarnings(hand).size(), std::size_t(1));
        StepSettings off;
        off.handTurnedMedianTilt_deg = 0.0;
        QVERIFY(handTurnedWarning(hand, off).empty());
        // The parking loop, then the unit on a table on its side for as long (x up): half of
        // the seconds lie 90 deg from the other half, but the attitude changed only once.
        const Recording walk = sim::simulate(sim::scenario("parking-loop", 1)).recording;
        Recording laid;
        Channel& la = laid.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        const Channel* wa = walk.find(ChannelKind::Acceleration);
        laid.time_s = walk.time_s;
        for (int k = 0; k < 3; ++k) la.axes[k] = wa->axes[k];
        const double t1 = walk.time_s.back(), dt = walk.time_s[1] - walk.time_s[0];
        for (std::size_t i = 1; i <= walk.size(); ++i) {
            laid.time_s.push_back(t1 + dt * double(i));
            la.axes[0].push_back(9.81 + 0.01 * std::sin(0.1 * double(i)));
            la.axes[1].push_back(0.0);
            la.axes[2].push_back(0.0);
        }
        const AttitudeSpread ls = attitudeSpread(laid);
        QVERIFY(ls.medianFromUsual_deg > 20.0);  // the spread alone would have told it
        QVERIFY2(handTurnedWarning(laid).empty(), handTurnedWarning(laid).c_str());
        // A short recording: 5 s held at 50 degrees, then 6 s upright (a unit put into its
        // pouch): one large change, not a hand turning it.
        Recording shortOne;
        Channel& sa = shortOne.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        for (int i = 0; i < 1100; ++i) {
            const double a = (i < 500 ? 50.0 : 0.0) * 3.14159265358979 / 180.0;
            shortOne.time_s.push_back(0.01 * i);
            sa.axes[0].push_back(0.0);
            sa.axes[1].push_back(9.81 * std::sin(a));
            sa.axes[2].push_back(9.81 * std::cos(a));
        }
        QVERIFY(attitudeSpread(shortOne).medianFromUsual_deg > 20.0);
        QCOMPARE(attitudeSpread(shortOne).largeChanges, std::size_t(1));
        QVERIFY2(handTurnedWarning(shortOne).empty(), handTurnedWarning(shortOne).c_str());
    }
    /// StepEvidence::turn_deg (the trunk's net turn over the step's final span) against the
    /// simulator's azimuth, and the length factor turnLengthCosine takes from it. The simulated
    /// walked turns keep their full step length by construction, so these walks test the turn,
    /// not the benefit of the rule (docs/validation-heading.md, "Turning steps").
    void stepTurnFollowsTheTruth() {
        auto truthAz = [](const Recording& r, double t) {
            const auto& a = r.truth.azimuths;
            auto it = std::lower_bound(a.begin(), a.end(), t, [](const TruthAzimuth& x, double v) {
                return x.time_s < v;
            });
            return it == a.end() ? a.back().azimuth_deg : it->azimuth_deg;
        };
        auto truthAt = [](const Recording& r, double t) {  // east/north, linear between rows
            const auto& p = r.truth.positions;
            auto it = std::lower_bound(p.begin(), p.end(), t, [](const TruthPosition& x, double v) {
                return x.time_s < v;
            });
            if (it == p.begin()) return Eigen::Vector2d(p.front().east_m, p.front().north_m);
            if (it == p.end()) return Eigen::Vector2d(p.back().east_m, p.back().north_m);
            const auto& b = *it;
            const auto& a = *(it - 1);
            const double f = b.time_s > a.time_s ? (t - a.time_s) / (b.time_s - a.time_s) : 0.0;
            return Eigen::Vector2d(a.east_m + f * (b.east_m - a.east_m),
                                   a.north_m + f * (b.north_m - a.north_m));
        };
        for (const char* name : {"parking-loop", "mixed", "lateral"}) {
            std::vector<double> err;
            int turning = 0;
            double moved = 0, shortened = 0, unshortened = 0;  // steps shortened by > 10 %
            for (std::uint64_t seed = 1; seed <= 3; ++seed) {
                const auto walk = sim::simulate(sim::scenario(name, seed));
                const Recording& rec = walk.recording;
                QVERIFY(!rec.truth.azimuths.empty());
                const StepSettings st = simSettings(rec);
                for (const Step& s : detectSteps(rec, st).steps) {
                    QVERIFY(std::isfinite(s.evidence.turn_deg));
                    const double truth =
                        std::remainder(truthAz(rec, s.end_s) - truthAz(rec, s.start_s), 360.0);
                    err.push_back(std::abs(s.evidence.turn_deg - truth));
                    const double expected =
                        std::max(st.turnLengthMinFactor,
                                 std::cos(std::min(std::abs(s.evidence.turn_deg), 90.0) *
                                          3.14159265358979 / 180.0));
                    QVERIFY(std::abs(s.evidence.turnLengthFactor - expected) < 1e-9);
                    turning += std::abs(truth) > 20.0;
                    if (s.evidence.turnLengthFactor < 0.9) {
                        moved += (truthAt(rec, s.end_s) - truthAt(rec, s.start_s)).norm();
                        shortened += s.length_m;
                        unshortened += s.length_m / s.evidence.turnLengthFactor;
                    }
                }
            }
            std::sort(err.begin(), err.end());
            const double med = err[err.size() / 2], p90 = err[err.size() * 9 / 10];
            if (std::getenv("PEDNAV_VERBOSE"))
                qInfo(
                    "  %s: |turn - truth| median %.2f deg, 90th percentile %.2f deg, max %.2f "
                    "deg over %zu steps (%d turning more than 20 deg); the steps shortened by "
                    "more than 10 %% moved %.1f m in truth, %.1f m without the rule, %.1f m "
                    "with it",
                    name, med, p90, err.back(), err.size(), turning, moved, unshortened, shortened);
            QVERIFY2(med < 2.0 && p90 < 3.0 && err.back() < 15.0, name);
            QVERIFY(turning > 0);
        }
        // A single gyro lying horizontal (the unit turned 90° about its x axis, only its
        // gyro z kept) sees pitch and roll, not turns: no length factor is taken from it.
        {
            const auto walk = sim::simulate(sim::scenario("parking-loop", 1));
            Eigen::Matrix3d R_new_sensor;
            R_new_sensor << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // sensor z now horizontal
            Recording sideways = test::rotatedFrame(walk.recording, R_new_sensor);
            Channel* g = sideways.find(ChannelKind::AngularRate);
            QVERIFY(g && g->axisCount() == 3);
            g->axes.erase(g->axes.begin(), g->axes.begin() + 2);
            g->axisNames = {"z"};
            StepSettings st = simSettings(walk.recording);
            st.mounting = Mounting::Auto;
            for (const Step& s : detectSteps(sideways, st).steps)
                QCOMPARE(s.evidence.turnLengthFactor, 1.0);
        }
        // Without a gyro there is no turn and no factor.
        const auto walk = sim::simulate(sim::scenario("mixed", 1));
        const Recording accOnly = test::withoutChannel(walk.recording, ChannelKind::AngularRate);
        for (const Step& s : detectSteps(accOnly, simSettings(accOnly)).steps) {
            QVERIFY(!std::isfinite(s.evidence.turn_deg));
            QCOMPARE(s.evidence.turnLengthFactor, 1.0);
        }
    }
    void standingStillGivesNoStep() {
        const auto walk = sim::simulate(sim::scenario("stand-still", 1));
        QCOMPARE(detectSteps(walk.recording, simSettings(walk.recording)).steps.size(),
                 std::size_t(0));
    }
};

QTEST_APPLESS_MAIN(TestStepsSim)
#include "test_steps_sim.moc"
