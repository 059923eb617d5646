// pednav-cli process: the step pipeline over a recording (issue 3, pns-method.md §2-9).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/evaluation.hpp"
#include "pednav/core/heading.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/core/steps.hpp"

namespace pednav::cli {

using nlohmann::ordered_json;

namespace {

std::string readWhole(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, "cannot open the settings file");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void writeAtomically(const std::filesystem::path& file, const std::string& text) {
    writeFileAtomically(file.string(), text);  // temporary file, fsync, rename (text_io.hpp)
}

}  // namespace

int cmdProcess(int argc, char** argv) {
    Args a = parseArgs(argc, argv, 2,
                       {"--out", "--format", "--mapping", "--config", "--mounting", "--fusion",
                        "--track-rate", "--declination", "--calibration"});
    const char* usage =
        "usage: pednav-cli process INPUT --out DIR [--format F] [--mapping FILE] [--config FILE] "
        "[--mounting auto|+x|-x|+y|-y|+z|-z] [--fusion exponential|kalman] [--track-rate HZ] "
        "[--declination DEG] [--calibration PROFILE.json]";
    if (a.positional.size() != 1 || !a.has("--out") || a.get("--out").empty())
        throw UsageError(usage);
    std::optional<Mounting> mounting;
    if (a.has("--mounting")) {
        mounting = mountingFromName(a.get("--mounting"));
        if (!mounting) throw UsageError("--mounting must be auto|+x|-x|+y|-y|+z|-z");
    }
    Recording rec = loadInput(a.positional[0], a);
    printWarnings(rec);

    // Settings: defaults, then what the recording states, then --config, then --mounting.
    StepSettings s;
    s.mounting = rec.meta.mounting;  // Auto when the source does not state it
    if (rec.meta.subjectHeight_m && *rec.meta.subjectHeight_m > 0)
        s.walkerHeight_m = *rec.meta.subjectHeight_m;
    if (a.has("--config")) {
        const std::string path = a.get("--config");
        try {
            s = stepSettingsFromJson(readWhole(path), s);
        } catch (const std::invalid_argument& e) {
            throw InputError(path, 0, e.what());
        }
    }
    std::optional<calibration::Profile> profile;
    if (a.has("--calibration")) profile = calibration::loadProfile(a.get("--calibration"));
    if (profile) {
        const Channel* mag = rec.find(ChannelKind::MagneticField);
        if (const std::string why =
                mag ? calibration::profileUnitMismatch(*profile, mag->unit) : std::string();
            !why.empty())
            throw InputError(a.get("--calibration"), 0, why);
        // The unit's walk calibration (issue 5): step length and mounting.
        calibration::applyProfile(*profile, s, !mounting && s.mounting == Mounting::Auto);
    }
    if (mounting) s.mounting = *mounting;

    // Heading settings (docs/heading.md): recording hints, then the profile, then options.
    HeadingSettings hs;
    try {
        applyRecordingHints(rec, hs, !profile);
    } catch (const std::invalid_argument& e) {
        throw InputError(a.positional[0], 0, e.what());
    }
    if (a.has("--fusion") && !fusionMethodFromName(a.get("--fusion"), hs.fusion))
        throw UsageError("--fusion must be exponential|kalman");
    hs.trackRate_hz = a.getDouble("--track-rate", hs.trackRate_hz);
    if (!(hs.trackRate_hz > 0.0) || hs.trackRate_hz > 1000.0)
        throw UsageError("--track-rate must be in (0, 1000] Hz");
    hs.declination_deg = a.getDouble("--declination", hs.declination_deg);
    if (profile) calibration::applyProfile(*profile, hs);

    StepDetectionResult res;
    try {
        res = detectSteps(rec, s);
    } catch (const std::invalid_argument& e) {
        throw InputError(a.positional[0], 0, e.what());
    }

    hs.frontal_sensor = res.frontal_sensor;
    const HeadingResult hr = computeHeading(rec, res.steps, hs);
    // A configured mounting the walk contradicts (StepSettings::mountingCheckAngle_deg).
    const MountingCheck mc = checkMounting(rec, s);
    if (mc.mismatch)
        std::cerr << "warning: " << a.positional[0] << ": " << mountingCheckMessage(mc, s.mounting)
                  << ": its steps may be typed sideways or backward (--mounting auto learns "
                     "the axis)\n";

    // A unit on a foot, a unit turned by hand: the walker's steps are not there.
    std::vector<std::string> warnings = recordingWarnings(rec, s);
    if (std::string w = headingReferenceWarning(hr, hs); !w.empty()) warnings.push_back(w);
    for (const std::string& w : warnings)
        std::cerr << "warning: " << a.positional[0] << ": " << w << "\n";

    namespace fs = std::filesystem;
    const fs::path dir = a.get("--out");
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::is_directory(dir))
        throw InputError(dir.string(), 0, "cannot create the output folder");

    std::size_t counts[5] = {0, 0, 0, 0, 0};
    double distance = 0.0;
    for (const Step& st : res.steps) {
        counts[static_cast<int>(st.type)]++;
        distance += st.length_m;
    }
    writeAtomically(dir / "steps.csv", formatStepsCsv(res.steps, &hr));
    writeAtomically(dir / "track.csv", formatTrackCsv(hr));

    ordered_json j;
    j["input"] = rec.meta.sourcePath;
    j["format"] = rec.meta.sourceFormat;
    j["samples"] = rec.size();
    j["duration_s"] = rec.duration_s();
    j["rate_hz"] = res.rate_hz;
    j["resampled"] = res.resampled;
    j["mounting"] = mountingName(s.mounting);
    j["frontal_sensor"] = {res.frontal_sensor.x(), res.frontal_sensor.y(), res.frontal_sensor.z()};
    j["steps"] = {{"total", res.steps.size()},
                  {"forward", counts[static_cast<int>(StepType::Forward)]},
                  {"backward", counts[static_cast<int>(StepType::Backward)]},
                  {"left", counts[static_cast<int>(StepType::Left)]},
                  {"right", counts[static_cast<int>(StepType::Right)]}};
    j["distance_m"] = distance;
    j["handling_dropped"] = res.handlingDropped;
    j["missed_crossings"] = res.missedCrossings;
    j["recording_warnings"] = warnings;  // what to know before trusting the steps; often []
    if (mc.checked)
        j["mounting_check"] = {{"learnt_nearest", mountingName(mc.nearest)},
                               {"angle_deg", mc.angle_deg},
                               {"vertical", mc.verticalMounting},
                               {"mismatch", mc.mismatch}};
    if (!rec.truth.steps.empty()) {
        const StepEvaluation ev = evaluateSteps(res.steps, rec.truth);
        ordered_json ej = {{"n_true", ev.nTrue},
                           {"n_pred", ev.nPred},
                           {"count_err_pct", ev.countError_pct},
                           {"precision", ev.precision},
                           {"recall", ev.recall},
                           {"f1", ev.f1},
                           {"type_accuracy", ev.typeAccuracy},
                           {"matched", ev.matched},
                           {"offset_s", ev.offset_s},
                           {"tolerance_s", EvaluationSettings{}.tolerance_s},
                           {"truth_step_event", truthStepEventName(rec.truth.stepEvent)},
                           {"trials_only", !rec.truth.trials.empty()}};
        ordered_json refs = ordered_json::object();
        for (const auto& r : rec.truth.references) {
            const std::vector<StepType> types(r.times_s.size(), StepType::Forward);
            const StepEvaluation er = evaluateSteps(r.times_s, types, rec.truth);
            refs[r.name] = {
                {"n_pred", er.nPred}, {"count_err_pct", er.countError_pct}, {"f1", er.f1}};
        }
        if (!refs.empty()) ej["references"] = refs;
        j["evaluation"] = ej;
    }
    {
        const ordered_json h = ordered_json::parse("{" + headingSummaryJsonMembers(hr) + "}");
        for (auto it = h.begin(); it != h.end(); ++it) j[it.key()] = it.value();
    }
    writeAtomically(dir / "summary.json", j.dump(2) + "\n");
    std::cout << j.dump(2) << "\n";
    return kOk;
}

}  // namespace pednav::cli
