// StepSettings from JSON (docs/settings.md): keys are the field names.
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "pednav/core/steps.hpp"

#include <cmath>
#include <cstdio>

namespace pednav {

StepSettings stepSettingsFromJson(const std::string& text, const StepSettings& base) {
    StepSettings s = base;
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const std::exception& e) {
        throw std::invalid_argument(std::string("settings: not valid JSON: ") + e.what());
    }
    if (!j.is_object())
        throw std::invalid_argument("settings: the top level must be a JSON object");
    // Accept either the flat object or {"steps": {...}}.
    if (j.contains("steps") && j["steps"].is_object()) j = j["steps"];
    for (auto it = j.begin(); it != j.end(); ++it) {
        const std::string& k = it.key();
        const auto& v = it.value();
        auto num = [&](double& field) {
            if (!v.is_number()) throw std::invalid_argument("settings: " + k + " must be a number");
            field = v.get<double>();
        };
#define PEDNAV_NUM(name) \
    if (k == #name) {    \
        num(s.name);     \
        continue;        \
    }
        PEDNAV_NUM(lowPassCutoff_hz)
        PEDNAV_NUM(gravityCutoff_hz)
        PEDNAV_NUM(autoMountingLearn_s)
        PEDNAV_NUM(nominalStepFrequency_hz)
        PEDNAV_NUM(autoMountingUpdate_s)
        PEDNAV_NUM(autoMountingReplayAngle_deg)
        PEDNAV_NUM(verticalHysteresisFraction)
        PEDNAV_NUM(verticalHysteresisMin_ms2)
        PEDNAV_NUM(missedCrossingDipFraction)
        PEDNAV_NUM(missedCrossingMinWindow)
        PEDNAV_NUM(missedCrossingMaxWindow)
        PEDNAV_NUM(missedCrossingSpacingTolerance)
        PEDNAV_NUM(amplitudeMemory_s)
        PEDNAV_NUM(lateralWindow_s)
        PEDNAV_NUM(minStepDuration_s)
        PEDNAV_NUM(maxStepDuration_s)
        PEDNAV_NUM(defaultStepDuration_s)
        PEDNAV_NUM(frontalHorizontalMin)
        PEDNAV_NUM(degenerateMergeGapFraction)
        PEDNAV_NUM(areaDensityFactor)
        PEDNAV_NUM(areaDensityMin_ms2)
        PEDNAV_NUM(areaDensityMemory_steps)
        PEDNAV_NUM(lateralMinRange_ms2)
        PEDNAV_NUM(lateralMaxFrontalRatio)
        PEDNAV_NUM(lateralMaxVerticalRatio)
        PEDNAV_NUM(lateralCentralHalfWidth)
        PEDNAV_NUM(lateralContinuationMaxFrontalRatio)
        PEDNAV_NUM(lateralOpeningMinRangeRatio)
        PEDNAV_NUM(lateralOpeningMinMotion_ms2)
        PEDNAV_NUM(degenerateVerticalKeepFraction)
        PEDNAV_NUM(closingMinVerticalFraction)
        PEDNAV_NUM(handlingTiltChange_deg)
        PEDNAV_NUM(handTurnedMedianTilt_deg)
        PEDNAV_NUM(handTurnedChange_deg)
        PEDNAV_NUM(mountingCheckAngle_deg)
        PEDNAV_NUM(phaseVoteAmbiguity_deg)
        PEDNAV_NUM(lateralOpeningConfirmRangeRatio)
        PEDNAV_NUM(turningStepRate_dps)
        PEDNAV_NUM(closingMinMotion_ms2)
        PEDNAV_NUM(openingMinMotion_ms2)
        PEDNAV_NUM(openingForwardMinVerticalFraction)
        PEDNAV_NUM(boutEdgeLengthFactor)
        PEDNAV_NUM(turnLengthMinFactor)
        PEDNAV_NUM(maxStepDurationFactor)
        PEDNAV_NUM(lateralMaxDurationFactor)
        PEDNAV_NUM(degenerateLowDensityFraction)
        PEDNAV_NUM(pivotDensityFraction)
        PEDNAV_NUM(lateralMaxTurnRate_dps)
        PEDNAV_NUM(lateralTurnRateWindow_s)
        PEDNAV_NUM(overlapFraction)
        PEDNAV_NUM(mergeWait_s)
        PEDNAV_NUM(degenerateDurationFraction)
        PEDNAV_NUM(degenerateAmplitudeFraction)
        PEDNAV_NUM(degenerateVerticalFraction)
        PEDNAV_NUM(degenerateNeighbourhood_s)
        PEDNAV_NUM(walkerHeight_m)
        PEDNAV_NUM(lengthHeightFactor)
        PEDNAV_NUM(lengthK)
        PEDNAV_NUM(backwardLengthFactor)
        PEDNAV_NUM(lateralLengthFactor)
        PEDNAV_NUM(processingRate_hz)
        PEDNAV_NUM(maxGap_s)
#undef PEDNAV_NUM
        if (k == "durationMemory_steps") {
            if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 100)
                throw std::invalid_argument("settings: durationMemory_steps must be 1..100");
            s.durationMemory_steps = v.get<int>();
            continue;
        }
        if (k == "boutEdgeSteps") {
            if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 2)
                throw std::invalid_argument("settings: boutEdgeSteps must be 1 or 2");
            s.boutEdgeSteps = v.get<int>();
            continue;
        }
        if (k == "classificationSteps") {
            if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 2)
                throw std::invalid_argument("settings: classificationSteps must be 1 or 2");
            s.classificationSteps = v.get<int>();
            continue;
        }
        if (k == "lowPassOrder") {
            if (!v.is_number_integer())
                throw std::invalid_argument("settings: lowPassOrder must be an integer");
            s.lowPassOrder = v.get<int>();
            continue;
        }
        if (k == "edgeTypeCorrection") {
            if (!v.is_boolean())
                throw std::invalid_argument("settings: edgeTypeCorrection must be true/false");
            s.edgeTypeCorrection = v.get<bool>();
            continue;
        }
        bool* flag = k == "verticalPeakAnchor"          ? &s.verticalPeakAnchor
                     : k == "phaseClassification"       ? &s.phaseClassification
                     : k == "autoMountingReplay"        ? &s.autoMountingReplay
                     : k == "closeBoutSteps"            ? &s.closeBoutSteps
                     : k == "areaDensityOnlyInOverlaps" ? &s.areaDensityOnlyInOverlaps
                     : k == "boutEdgeTypes"             ? &s.boutEdgeTypes
                     : k == "boutEndPastRest"           ? &s.boutEndPastRest
                     : k == "turnLengthCosine"          ? &s.turnLengthCosine
                     : k == "gaitInitiationForward"     ? &s.gaitInitiationForward
                     : k == "phaseVoteTransition"       ? &s.phaseVoteTransition
                     : k == "phaseVoteNewDirection"     ? &s.phaseVoteNewDirection
                     : k == "openingForward"            ? &s.openingForward
                     : k == "lateralBoutContinuation"   ? &s.lateralBoutContinuation
                     : k == "lateralMirrorLane"         ? &s.lateralMirrorLane
                     : k == "lateralBoutEndSearch"      ? &s.lateralBoutEndSearch
                     : k == "lateralBoutStartSearch"    ? &s.lateralBoutStartSearch
                     : k == "lateralOpeningConfirm"     ? &s.lateralOpeningConfirm
                                                        : nullptr;
        if (flag) {
            if (!v.is_boolean())
                throw std::invalid_argument("settings: " + k + " must be true/false");
            *flag = v.get<bool>();
            continue;
        }
        if (k == "typeCorrection") {
            if (!v.is_boolean())
                throw std::invalid_argument("settings: typeCorrection must be true/false");
            s.typeCorrection = v.get<bool>();
            continue;
        }
        if (k == "mounting") {
            auto m = v.is_string() ? mountingFromName(v.get<std::string>()) : std::nullopt;
            if (!m)
                throw std::invalid_argument("settings: mounting must be auto|+x|-x|+y|-y|+z|-z");
            s.mounting = *m;
            continue;
        }
        throw std::invalid_argument("settings: unknown key '" + k + "' (see docs/settings.md)");
    }
    validateStepSettings(s);
    return s;
}

void validateStepSettings(const StepSettings& s) {
    auto range = [](const char* key, double v, double lo, double hi, bool loOpen) {
        const bool ok = std::isfinite(v) && (loOpen ? v > lo : v >= lo) && v <= hi;
        if (!ok) {
            char msg[200];
            std::snprintf(msg, sizeof msg,
                          "settings: %s = %g is outside %s%g, %g] (docs/settings.md)", key, v,
                          loOpen ? "(" : "[", lo, hi);
            throw std::invalid_argument(msg);
        }
    };
    range("lowPassCutoff_hz", s.lowPassCutoff_hz, 0.2, 50.0, true);
    if (s.lowPassOrder < 1 || s.lowPassOrder > 8)
        throw std::invalid_argument("settings: lowPassOrder must be 1..8");
    range("gravityCutoff_hz", s.gravityCutoff_hz, 0.0, 5.0, true);
    range("autoMountingLearn_s", s.autoMountingLearn_s, 0.0, 3600.0, true);
    range("autoMountingReplayAngle_deg", s.autoMountingReplayAngle_deg, 0.0, 180.0, true);
    range("nominalStepFrequency_hz", s.nominalStepFrequency_hz, 0.2, 5.0, false);
    range("autoMountingUpdate_s", s.autoMountingUpdate_s, 0.0, 60.0, true);
    range("verticalHysteresisFraction", s.verticalHysteresisFraction, 0.0, 2.0, false);
    range("verticalHysteresisMin_ms2", s.verticalHysteresisMin_ms2, 0.0, 10.0, false);
    range("missedCrossingDipFraction", s.missedCrossingDipFraction, 0.0, 1.0, false);
    range("missedCrossingMinWindow", s.missedCrossingMinWindow, 0.0, 10.0, false);
    range("missedCrossingMaxWindow", s.missedCrossingMaxWindow, 0.0, 10.0, false);
    if (s.missedCrossingMaxWindow < s.missedCrossingMinWindow)
        throw std::invalid_argument(
            "settings: missedCrossingMaxWindow must be at least missedCrossingMinWindow "
            "(docs/settings.md)");
    range("missedCrossingSpacingTolerance", s.missedCrossingSpacingTolerance, 0.0, 1.0, false);
    range("amplitudeMemory_s", s.amplitudeMemory_s, 0.0, 60.0, true);
    range("lateralWindow_s", s.lateralWindow_s, 0.1, 5.0, false);
    range("minStepDuration_s", s.minStepDuration_s, 0.0, 5.0, false);
    range("maxStepDuration_s", s.maxStepDuration_s, s.minStepDuration_s, 10.0, true);
    range("defaultStepDuration_s", s.defaultStepDuration_s, 0.1, 5.0, false);
    range("frontalHorizontalMin", s.frontalHorizontalMin, 0.0, 1.0, true);
    range("degenerateMergeGapFraction", s.degenerateMergeGapFraction, 0.0, 2.0, false);
    if (s.boutEdgeSteps < 1 || s.boutEdgeSteps > 2)
        throw std::invalid_argument("settings: boutEdgeSteps must be 1 or 2");
    if (s.durationMemory_steps < 1 || s.durationMemory_steps > 100)
        throw std::invalid_argument("settings: durationMemory_steps must be 1..100");
    range("areaDensityFactor", s.areaDensityFactor, 0.0, 10.0, false);
    range("areaDensityMin_ms2", s.areaDensityMin_ms2, 0.0, 10.0, false);
    range("areaDensityMemory_steps", s.areaDensityMemory_steps, 1.0, 1000.0, false);
    range("lateralMinRange_ms2", s.lateralMinRange_ms2, 0.0, 20.0, false);
    range("lateralMaxFrontalRatio", s.lateralMaxFrontalRatio, 0.0, 100.0, true);
    range("lateralMaxVerticalRatio", s.lateralMaxVerticalRatio, 0.0, 100.0, true);
    range("lateralCentralHalfWidth", s.lateralCentralHalfWidth, 0.0, 0.5, false);
    range("lateralContinuationMaxFrontalRatio", s.lateralContinuationMaxFrontalRatio, 0.0, 10.0,
          false);
    range("lateralOpeningMinRangeRatio", s.lateralOpeningMinRangeRatio, 0.0, 10.0, false);
    range("lateralOpeningConfirmRangeRatio", s.lateralOpeningConfirmRangeRatio, 0.0, 10.0, false);
    range("lateralOpeningMinMotion_ms2", s.lateralOpeningMinMotion_ms2, 0.0, 10.0, false);
    range("closingMinVerticalFraction", s.closingMinVerticalFraction, 0.0, 1.0, false);
    range("handlingTiltChange_deg", s.handlingTiltChange_deg, 0.0, 180.0, false);
    range("handTurnedMedianTilt_deg", s.handTurnedMedianTilt_deg, 0.0, 180.0, false);
    range("handTurnedChange_deg", s.handTurnedChange_deg, 0.0, 180.0, false);
    range("mountingCheckAngle_deg", s.mountingCheckAngle_deg, 0.0, 180.0, false);
    range("degenerateVerticalKeepFraction", s.degenerateVerticalKeepFraction, 0.0, 10.0, false);
    range("phaseVoteAmbiguity_deg", s.phaseVoteAmbiguity_deg, 0.0, 90.0, false);
    range("turningStepRate_dps", s.turningStepRate_dps, 0.0, 3600.0, false);
    range("closingMinMotion_ms2", s.closingMinMotion_ms2, 0.0, 10.0, false);
    range("openingMinMotion_ms2", s.openingMinMotion_ms2, 0.0, 10.0, false);
    range("openingForwardMinVerticalFraction", s.openingForwardMinVerticalFraction, 0.0, 10.0,
          false);
    range("overlapFraction", s.overlapFraction, 0.0, 1.0, true);
    range("mergeWait_s", s.mergeWait_s, 0.0, 5.0, false);
    range("degenerateDurationFraction", s.degenerateDurationFraction, 0.0, 1.0, false);
    range("degenerateAmplitudeFraction", s.degenerateAmplitudeFraction, 0.0, 1.0, false);
    range("degenerateVerticalFraction", s.degenerateVerticalFraction, 0.0, 1.0, false);
    range("degenerateLowDensityFraction", s.degenerateLowDensityFraction, 0.0, 1.0, false);
    range("pivotDensityFraction", s.pivotDensityFraction, 0.0, 1.0, false);
    range("lateralMaxTurnRate_dps", s.lateralMaxTurnRate_dps, 0.0, 3600.0, false);
    range("lateralTurnRateWindow_s", s.lateralTurnRateWindow_s, 0.0, 10.0, false);
    range("boutEdgeLengthFactor", s.boutEdgeLengthFactor, 0.1, 1.0, true);
    range("turnLengthMinFactor", s.turnLengthMinFactor, 0.0, 1.0, false);
    range("maxStepDurationFactor", s.maxStepDurationFactor, 0.0, 20.0, false);
    range("lateralMaxDurationFactor", s.lateralMaxDurationFactor, 0.0, 10.0, false);
    range("degenerateNeighbourhood_s", s.degenerateNeighbourhood_s, 0.0, 60.0, true);
    range("walkerHeight_m", s.walkerHeight_m, 0.5, 2.6, false);
    range("lengthHeightFactor", s.lengthHeightFactor, 0.0, 2.0, true);
    range("lengthK", s.lengthK, 0.0, 5.0, false);
    range("backwardLengthFactor", s.backwardLengthFactor, 0.0, 2.0, true);
    range("lateralLengthFactor", s.lateralLengthFactor, 0.0, 2.0, true);
    range("processingRate_hz", s.processingRate_hz, 25.0, 400.0, false);
    range("maxGap_s", s.maxGap_s, 0.0, 60.0, true);
}

}  // namespace pednav
