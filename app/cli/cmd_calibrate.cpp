// pednav-cli calibrate (issue 5): compass / gyro calibration profile of a
// calibration walk (docs/formats.md §Calibration profile, pns-method.md §14).
#include <cmath>
#include <cstdio>
#include <iostream>

#include "cli_common.hpp"
#include "pednav/calibration/calibrator.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/calibration/walk_calibration.hpp"

namespace pednav::cli {

int cmdCalibrate(int argc, char** argv) {
    using namespace pednav::calibration;
    const Args args =
        parseArgs(argc, argv, 2,
                  {"--model", "--out", "--format", "--mapping", "--gravity-lowpass", "--levelling",
                   "--each-sample-lowpass", "--known-length", "--height"},
                  {"--force", "--level-each-sample"});
    if (args.positional.size() != 1) throw UsageError("expects one INPUT (file or folder)");
    if (!args.has("--out")) throw UsageError("--out PROFILE.json is required");
    if (!args.has("--model"))
        throw UsageError("--model ellipse2d|ellipse2d-rotated|ellipsoid is required");
    const auto model = compassModelFromName(args.get("--model"));
    if (!model || *model == CompassModel::Sphere)
        throw UsageError("unknown --model '" + args.get("--model") +
                         "' (ellipse2d, ellipse2d-rotated, ellipsoid)");
    const Recording rec = loadInput(args.positional[0], args);
    printWarnings(rec);
    const Channel* mag = rec.find(ChannelKind::MagneticField);
    if (!mag || mag->axisCount() != 3)
        throw InputError(args.positional[0], 0, "no 3-axis magnetic field channel to calibrate");

    CalibrationSettings s;
    s.model = *model;
    if (args.has("--levelling")) {
        const auto l = levellingFromName(args.get("--levelling"));
        if (!l)
            throw UsageError("unknown --levelling '" + args.get("--levelling") +
                             "' (auto, walk, each-sample)");
        s.levelling = *l;
    }
    s.gravityLowPass_hz = args.getDouble("--gravity-lowpass", s.gravityLowPass_hz);
    if (!(s.gravityLowPass_hz > 0) || !std::isfinite(s.gravityLowPass_hz))
        throw UsageError("--gravity-lowpass must be a frequency > 0 Hz");
    if (args.has("--level-each-sample")) {  // the older spelling, with its own low-pass
        if (args.has("--levelling") && s.levelling != Levelling::EachSample)
            throw UsageError("--level-each-sample contradicts --levelling " +
                             args.get("--levelling"));
        s.levelling = Levelling::EachSample;
        if (args.has("--gravity-lowpass") && !args.has("--each-sample-lowpass"))
            s.eachSampleLowPass_hz = s.gravityLowPass_hz;
    }
    s.eachSampleLowPass_hz = args.getDouble("--each-sample-lowpass", s.eachSampleLowPass_hz);
    if (!(s.eachSampleLowPass_hz > 0) || !std::isfinite(s.eachSampleLowPass_hz))
        throw UsageError("--each-sample-lowpass must be a frequency > 0 Hz");
    const CalibrationResult r = calibrateRecording(rec, s);
    Profile p = profileFromResult(
        r, rec.meta.sourcePath.empty() ? args.positional[0] : rec.meta.sourcePath, mag->unit);
    // The same walk gives the frontal axis and the step length (§2, §9).
    WalkCalibrationSettings ws;
    if (args.has("--known-length")) {
        ws.knownLength_m = args.getDouble("--known-length", 0.0);
        if (!(*ws.knownLength_m > 0)) throw UsageError("--known-length must be > 0 m");
    }
    if (args.has("--height")) {
        ws.height_m = args.getDouble("--height", 0.0);
        if (!(*ws.height_m > 0.5 && *ws.height_m < 2.6))
            throw UsageError("--height must be a height in metres");
    }
    const WalkCalibration walk = calibrateWalk(rec, r, ws);
    applyWalkCalibration(walk, p);
    const std::string out = args.get("--out");
    const SaveOutcome outcome = saveProfile(p, out, args.has("--force"));

    char line[400];
    std::snprintf(
        line, sizeof line,
        "calibrate: verdict %s (model %s, residual %.2f%%, coverage %.0f%%, norm %.2f %s, "
        "dip %.1f deg, implied heading error %.2f deg, condition %.3g)",
        verdictName(r.verdict), compassModelName(r.model), r.residualPct, r.coveragePct,
        r.fieldNorm, mag->unit.c_str(), r.dip_deg, r.headingError_deg, r.condition);
    std::cerr << line << "\n";
    if (std::isfinite(r.swayFreeResidualPct)) {
        std::snprintf(line, sizeof line,
                      "calibrate: residual beyond the trunk's sway %.2f%% (the gyro-measured sway "
                      "explains the difference; its coefficient, the vertical field: %.1f %s)",
                      r.swayFreeResidualPct, r.swayVerticalField, mag->unit.c_str());
        std::cerr << line << "\n";
    }
    if (std::isfinite(r.otherLevellingResidualPct)) {
        const bool each = r.levelling == Levelling::EachSample;
        std::snprintf(line, sizeof line, "calibrate: levelling %s (residual %.2f%% with %s)%s",
                      levellingName(r.levelling), r.otherLevellingResidualPct,
                      each ? "the walk's one tilt" : "each sample's own gravity",
                      each ? ": the unit's tilt wandered, as a hand-turned unit's does" : "");
        std::cerr << line << "\n";
    }
    for (const auto& why : r.reasons) std::cerr << "calibrate: reason: " << why << "\n";
    for (const auto& w : r.warnings) std::cerr << "calibrate: warning: " << w << "\n";
    if (r.gyroBias.valid) {
        std::snprintf(line, sizeof line, "calibrate: gyro bias %.3f +- %.3f deg/s",
                      r.gyroBias.bias_rps * 57.29577951308232,
                      r.gyroBias.sigma_rps * 57.29577951308232);
        std::cerr << line << "\n";
    }
    if (walk.factors.forwardK > 0) {
        std::snprintf(
            line, sizeof line,
            "calibrate: step length K %.3f (backward %.3f, lateral %.3f) from %s, %zu steps",
            walk.factors.forwardK, walk.factors.backwardK, walk.factors.lateralK,
            walk.lengthSource == "height"  ? "the walker's height"
            : walk.lengthSource == "truth" ? "the ground-truth track length"
                                           : "the known walk length",
            walk.steps);
        std::cerr << line << "\n";
    }
    if (walk.mounting.ok) {
        std::snprintf(line, sizeof line,
                      "calibrate: frontal axis %s (%.0f deg from it, sign confidence %.2f)%s",
                      mountingName(walk.mounting.nearestAxis), walk.mounting.angleToAxis_deg,
                      walk.mounting.signConfidence,
                      walk.mountingAccepted ? "" : ": not confident, not written");
        std::cerr << line << "\n";
    }
    if (outcome == SaveOutcome::KeptExisting)
        std::cerr << "calibrate: " << out
                  << " holds a usable profile; the bad calibration was NOT written (use --force)\n";
    else
        std::cerr << "calibrate: wrote " << out << "\n";
    return kOk;
}

}  // namespace pednav::cli
