// Unit tests of the §3 filters, the step settings and the automatic mounting's axis
// (pns-method.md §2-3).
#include <QtTest>

#include <cmath>

#include "pednav/core/filters.hpp"
#include "pednav/core/steps.hpp"
#include "pednav/core/walking_frame.hpp"

using namespace pednav;

class TestFilters : public QObject {
    Q_OBJECT
  private slots:
    void goldenButterworth30Hz() {
        const IirCoefficients c = designButterworthLowPass(3, 4.0, 30.0);
        const double b[4] = {0.03716, 0.11147, 0.11147, 0.03716};
        const double a[4] = {1.0, -1.35958, 0.83272, -0.17588};
        QCOMPARE(c.order, 3);
        for (int k = 0; k < 4; ++k) {
            QVERIFY2(std::abs(c.b[k] - b[k]) < 5e-6,
                     qPrintable(QString("b%1 = %2").arg(k).arg(c.b[k], 0, 'f', 6)));
            QVERIFY2(std::abs(c.a[k] - a[k]) < 5e-6,
                     qPrintable(QString("a%1 = %2").arg(k).arg(c.a[k], 0, 'f', 6)));
        }
        // About 2.3 samples (78 ms) of low-frequency delay at 30 Hz (§3).
        QVERIFY(std::abs(c.dcGroupDelay_samples() - 2.25) < 0.05);
    }
    void anyRate() {
        for (double rate : {25.0, 30.0, 50.0, 100.0, 200.0, 400.0}) {
            const IirCoefficients c = designButterworthLowPass(3, 4.0, rate);
            QVERIFY(std::abs(c.gainAt(0.0, rate) - 1.0) < 1e-9);
            QVERIFY(std::abs(c.gainAt(4.0, rate) - std::sqrt(0.5)) < 1e-6);  // -3 dB at the cut-off
            QVERIFY(c.gainAt(10.0, rate) < 0.13);
            const double delay_s = c.dcGroupDelay_samples() / rate;
            QVERIFY(delay_s > 0.07 && delay_s < 0.081);  // nearly rate independent
        }
    }
    void rejectsBadDesign() {
        QVERIFY_EXCEPTION_THROWN(designButterworthLowPass(3, 20.0, 30.0), std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(designButterworthLowPass(0, 4.0, 30.0), std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(designButterworthLowPass(3, -1.0, 30.0), std::invalid_argument);
    }
    void steadyStateStart() {
        IirFilter f(designButterworthLowPass(3, 4.0, 100.0));
        f.resetTo(9.81);
        for (int i = 0; i < 50; ++i) QVERIFY(std::abs(f.update(9.81) - 9.81) < 1e-9);
    }
    void impulseMatchesDifferenceEquation() {
        const IirCoefficients c = designButterworthLowPass(3, 4.0, 30.0);
        IirFilter f(c);
        std::vector<double> x(40, 0.0), y(40, 0.0);
        x[0] = 1.0;
        for (int n = 0; n < 40; ++n) {
            double acc = 0;
            for (int k = 0; k <= 3; ++k) {
                if (n - k >= 0) acc += c.b[k] * x[n - k];
                if (k > 0 && n - k >= 0) acc -= c.a[k] * y[n - k];
            }
            y[n] = acc;
            QVERIFY(std::abs(f.update(x[n]) - y[n]) < 1e-12);
        }
    }
    void slowLowPassStartsAtTheMean() {
        SlowLowPass g(0.1, 100.0);
        const double a[3] = {1.0, 2.0, 9.0}, b[3] = {3.0, 2.0, 11.0};
        g.update(a);
        g.update(b);
        QVERIFY(std::abs(g.value()[0] - 2.0) < 1e-12);
        QVERIFY(std::abs(g.value()[2] - 10.0) < 1e-12);
    }
    void frontalAxisSignAtAnyRate() {
        // §2 automatic mounting: a walker whose frontal fundamental leads the vertical one by
        // φ (forward: 0 < φ < 180°), along sensor +y. The sign must come out +y at every
        // rate, also for φ near 180° (an antiphase walker), where the half-sample lag of a
        // backward-difference derivative (13° at 25 Hz and 1.8 Hz) used to flip it.
        const double f_hz = 1.8, w = 2 * M_PI * f_hz;
        for (double rate : {25.0, 30.0, 100.0, 400.0})
            for (double phi_deg : {30.0, 90.0, 150.0, 170.0, -170.0, -90.0}) {
                FrontalAxisEstimator est(f_hz);
                const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
                double vPrev = 0;
                for (int k = 0; k < static_cast<int>(20 * rate); ++k) {
                    const double t = k / rate;
                    const double v = std::cos(w * t);
                    const double h = 1.5 * std::cos(w * t + phi_deg * M_PI / 180.0);
                    const Eigen::Vector3d acc(0.1 * std::cos(0.5 * w * t), h, 9.81 + v);
                    est.update(acc, up, v, k > 0 ? (v - vPrev) * rate : 0.0);
                    vPrev = v;
                }
                Eigen::Vector3d ax;
                QVERIFY(est.axis(ax));
                const double expected = phi_deg > 0 ? 1.0 : -1.0;  // a backward walk: −y
                if (std::abs(ax.y() - expected) > 1e-3)
                    qWarning("rate %.0f Hz, phase %.0f deg: axis (%.3f, %.3f, %.3f)", rate, phi_deg,
                             ax.x(), ax.y(), ax.z());
                QVERIFY(std::abs(ax.y() - expected) < 1e-3);
            }
    }
    void settingsJson() {
        // A value that parses but that validateStepSettings refuses (docs/settings.md ranges).
        auto outOfRange = [](const char* json) {
            try {
                validateStepSettings(stepSettingsFromJson(json));
            } catch (const std::invalid_argument&) {
                return true;
            }
            return false;
        };
        const StepSettings s = stepSettingsFromJson(
            R"({"lateralWindow_s": 1.1, "mounting": "-y", "typeCorrection": false})");
        QCOMPARE(s.lateralWindow_s, 1.1);
        QVERIFY(s.mounting == Mounting::MinusY);
        QVERIFY(!s.typeCorrection);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"noSuchKey": 1})"),
                                 std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"lateralWindow_s": "x"})"),
                                 std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson("[1,2"), std::invalid_argument);
        // The additions of this release, as documented in docs/settings.md.
        const StepSettings a = stepSettingsFromJson(
            R"({"boutEdgeTypes": false, "lateralBoutContinuation": false,
                "lateralContinuationMaxFrontalRatio": 0.7})");
        QVERIFY(!a.boutEdgeTypes && !a.lateralBoutContinuation);
        QCOMPARE(a.lateralContinuationMaxFrontalRatio, 0.7);
        QVERIFY(StepSettings{}.boutEdgeTypes && StepSettings{}.lateralBoutContinuation);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"boutEdgeTypes": 1})"),
                                 std::invalid_argument);
        QVERIFY(outOfRange(R"({"lateralContinuationMaxFrontalRatio": -1})"));
        const StepSettings b = stepSettingsFromJson(
            R"({"phaseVoteAmbiguity_deg": 20, "degenerateLowDensityFraction": 0})");
        QCOMPARE(b.phaseVoteAmbiguity_deg, 20.0);
        QCOMPARE(b.degenerateLowDensityFraction, 0.0);
        QCOMPARE(StepSettings{}.phaseVoteAmbiguity_deg, 30.0);
        QCOMPARE(StepSettings{}.degenerateLowDensityFraction, 0.7);
        QCOMPARE(StepSettings{}.lateralMaxDurationFactor, 1.3);
        QCOMPARE(StepSettings{}.maxStepDurationFactor, 2.5);
        QCOMPARE(StepSettings{}.boutEdgeSteps, 2);
        QCOMPARE(StepSettings{}.boutEdgeLengthFactor, 0.6);
        QVERIFY(outOfRange(R"({"boutEdgeLengthFactor": 0})"));
        QCOMPARE(stepSettingsFromJson(R"({"boutEdgeSteps": 1})").boutEdgeSteps, 1);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"boutEdgeSteps": 3})"),
                                 std::invalid_argument);
        QCOMPARE(stepSettingsFromJson(R"({"maxStepDurationFactor": 0})").maxStepDurationFactor,
                 0.0);
        QCOMPARE(
            stepSettingsFromJson(R"({"lateralMaxDurationFactor": 0})").lateralMaxDurationFactor,
            0.0);
        QVERIFY(outOfRange(R"({"lateralMaxDurationFactor": -1})"));
        QVERIFY(outOfRange(R"({"phaseVoteAmbiguity_deg": 95})"));
        QVERIFY(outOfRange(R"({"degenerateLowDensityFraction": 1.5})"));
        QCOMPARE(StepSettings{}.turningStepRate_dps, 45.0);
        QCOMPARE(StepSettings{}.pivotDensityFraction, 0.4);
        QCOMPARE(StepSettings{}.lateralMaxTurnRate_dps, 45.0);
        QVERIFY(outOfRange(R"({"lateralMaxTurnRate_dps": -1})"));
        QCOMPARE(stepSettingsFromJson(R"({"pivotDensityFraction": 0})").pivotDensityFraction, 0.0);
        QVERIFY(outOfRange(R"({"pivotDensityFraction": 1.5})"));
        QCOMPARE(StepSettings{}.closingMinMotion_ms2, 0.2);
        QCOMPARE(StepSettings{}.openingMinMotion_ms2, 0.2);
        QVERIFY(StepSettings{}.lateralBoutEndSearch);
        QVERIFY(!stepSettingsFromJson(R"({"lateralBoutEndSearch": false})").lateralBoutEndSearch);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"lateralBoutEndSearch": 1})"),
                                 std::invalid_argument);
        QVERIFY(StepSettings{}.lateralBoutStartSearch);
        QVERIFY(
            !stepSettingsFromJson(R"({"lateralBoutStartSearch": false})").lateralBoutStartSearch);
        QVERIFY(StepSettings{}.gaitInitiationForward);
        QVERIFY(!stepSettingsFromJson(R"({"gaitInitiationForward": false})").gaitInitiationForward);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"gaitInitiationForward": 0})"),
                                 std::invalid_argument);
        // A numeric setting: its default, a value read from JSON, a value out of range.
        auto number = [&](const char* key, double StepSettings::*field, double byDefault,
                          double parsed, double bad) {
            const std::string k = std::string("{\"") + key + "\": ";
            QCOMPARE(StepSettings{}.*field, byDefault);
            QCOMPARE(stepSettingsFromJson(k + std::to_string(parsed) + "}").*field, parsed);
            QVERIFY(outOfRange((k + std::to_string(bad) + "}").c_str()));
        };
        number("lateralOpeningMinRangeRatio", &StepSettings::lateralOpeningMinRangeRatio, 1.0, 0.7,
               -1.0);
        number("lateralOpeningConfirmRangeRatio", &StepSettings::lateralOpeningConfirmRangeRatio,
               0.5, 0.8, -1.0);
        QVERIFY(StepSettings{}.lateralOpeningConfirm);
        QVERIFY(!stepSettingsFromJson(R"({"lateralOpeningConfirm": false})").lateralOpeningConfirm);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"lateralOpeningConfirm": 1})"),
                                 std::invalid_argument);
        number("closingMinVerticalFraction", &StepSettings::closingMinVerticalFraction, 0.2, 0.0,
               1.5);
        QVERIFY(outOfRange(R"({"closingMinVerticalFraction": -0.1})"));
        number("handlingTiltChange_deg", &StepSettings::handlingTiltChange_deg, 20.0, 0.0, 200.0);
        number("missedCrossingDipFraction", &StepSettings::missedCrossingDipFraction, 0.25, 0.0,
               1.5);
        number("missedCrossingMinWindow", &StepSettings::missedCrossingMinWindow, 1.2, 1.0, -1.0);
        number("missedCrossingMaxWindow", &StepSettings::missedCrossingMaxWindow, 2.0, 3.0, 11.0);
        number("missedCrossingSpacingTolerance", &StepSettings::missedCrossingSpacingTolerance, 0.4,
               0.3, 1.5);
        QVERIFY(outOfRange(R"({"missedCrossingMinWindow": 2.5})"));  // above the maximum
        number("mountingCheckAngle_deg", &StepSettings::mountingCheckAngle_deg, 45.0, 90.0, 181.0);
        number("handTurnedMedianTilt_deg", &StepSettings::handTurnedMedianTilt_deg, 20.0, 0.0,
               181.0);
        number("handTurnedChange_deg", &StepSettings::handTurnedChange_deg, 20.0, 45.0, -1.0);
        number("turnLengthMinFactor", &StepSettings::turnLengthMinFactor, 0.2, 0.5, 1.5);
        QVERIFY(StepSettings{}.turnLengthCosine);
        QVERIFY(!stepSettingsFromJson(R"({"turnLengthCosine": false})").turnLengthCosine);
        QVERIFY(StepSettings{}.boutEndPastRest);
        QVERIFY(!stepSettingsFromJson(R"({"boutEndPastRest": false})").boutEndPastRest);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"boutEndPastRest": 1})"),
                                 std::invalid_argument);
        QVERIFY(outOfRange(R"({"handlingTiltChange_deg": -1})"));
        number("degenerateVerticalKeepFraction", &StepSettings::degenerateVerticalKeepFraction, 0.5,
               0.0, -0.5);
        number("lateralOpeningMinMotion_ms2", &StepSettings::lateralOpeningMinMotion_ms2, 0.2, 0.0,
               11.0);
        QVERIFY(outOfRange(R"({"openingMinMotion_ms2": 11})"));
        QCOMPARE(stepSettingsFromJson(R"({"closingMinMotion_ms2": 0})").closingMinMotion_ms2, 0.0);
        QVERIFY(outOfRange(R"({"closingMinMotion_ms2": -0.1})"));
        QCOMPARE(stepSettingsFromJson(R"({"turningStepRate_dps": 0})").turningStepRate_dps, 0.0);
        QVERIFY(outOfRange(R"({"turningStepRate_dps": -5})"));
        number("lateralTurnRateWindow_s", &StepSettings::lateralTurnRateWindow_s, 0.3, 0.0, -0.3);
        QVERIFY(outOfRange(R"({"lateralTurnRateWindow_s": 11})"));
        QVERIFY(StepSettings{}.phaseVoteTransition);
        QVERIFY(!stepSettingsFromJson(R"({"phaseVoteTransition": false})").phaseVoteTransition);
        QVERIFY(StepSettings{}.phaseVoteNewDirection);
        QVERIFY(!stepSettingsFromJson(R"({"phaseVoteNewDirection": false})").phaseVoteNewDirection);
        QVERIFY(StepSettings{}.openingForward);
        QVERIFY(!stepSettingsFromJson(R"({"openingForward": false})").openingForward);
        number("openingForwardMinVerticalFraction",
               &StepSettings::openingForwardMinVerticalFraction, 0.6, 0.0, -0.1);
        QVERIFY(outOfRange(R"({"openingForwardMinVerticalFraction": 11})"));
        QVERIFY(StepSettings{}.lateralMirrorLane);
        QVERIFY(!stepSettingsFromJson(R"({"lateralMirrorLane": false})").lateralMirrorLane);
        QVERIFY_EXCEPTION_THROWN(stepSettingsFromJson(R"({"lateralMirrorLane": 1})"),
                                 std::invalid_argument);
    }
};

QTEST_APPLESS_MAIN(TestFilters)
#include "test_filters.moc"
