// pednav-cli info / convert / simulate (issue 2).
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/sim.hpp"

namespace pednav::cli {

using nlohmann::ordered_json;

namespace {

ordered_json describe(const Recording& rec, double maxGap_s) {
    ordered_json j;
    j["path"] = rec.meta.sourcePath;
    j["format"] = rec.meta.sourceFormat;
    if (!rec.meta.device.empty()) j["device"] = rec.meta.device;
    ordered_json chans = ordered_json::array();
    for (const auto& c : rec.channels) {
        ordered_json cj;
        cj["name"] = c.name;
        cj["unit"] = c.unit;
        cj["axes"] = c.axisNames;
        chans.push_back(cj);
    }
    j["channels"] = chans;
    j["samples"] = rec.size();
    j["start_s"] = rec.time_s.empty() ? 0.0 : rec.time_s.front();
    j["duration_s"] = rec.duration_s();
    j["rate_hz"] = rec.meanRate_hz();
    if (rec.meta.nominalRate_hz > 0) j["nominal_rate_hz"] = rec.meta.nominalRate_hz;
    auto gaps = findGaps(rec.time_s, maxGap_s);
    double maxGap = 0, total = 0;
    for (const auto& g : gaps) {
        maxGap = std::max(maxGap, g.end_s - g.start_s);
        total += g.end_s - g.start_s;
    }
    j["gaps"] = {{"threshold_s", maxGap_s},
                 {"count", gaps.size()},
                 {"longest_s", maxGap},
                 {"total_s", total}};
    j["mounting"] = mountingName(rec.meta.mounting);
    if (rec.meta.subjectHeight_m) j["subject_height_m"] = *rec.meta.subjectHeight_m;
    const auto& t = rec.truth;
    ordered_json gt;
    gt["present"] = !t.empty();
    gt["steps"] = t.steps.size();
    gt["positions"] = t.positions.size();
    gt["azimuths"] = t.azimuths.size();
    gt["trials"] = t.trials.size();
    gt["turns"] = t.turns.size();
    gt["disturbances"] = t.disturbances.size();
    ordered_json refs = ordered_json::object();
    for (const auto& r : t.references) refs[r.name] = r.times_s.size();
    gt["reference_steps"] = refs;
    j["ground_truth"] = gt;
    j["warnings"] = rec.warnings;
    return j;
}

}  // namespace

int cmdInfo(int argc, char** argv) {
    Args a = parseArgs(argc, argv, 2, {"--format", "--mapping", "--max-gap"});
    if (a.positional.size() != 1)
        throw UsageError(
            "usage: pednav-cli info FILE|FOLDER [--format F] [--mapping FILE] [--max-gap S]");
    double maxGap = a.getDouble("--max-gap", ResampleSettings{}.maxGap_s);
    if (!(maxGap > 0)) throw UsageError("--max-gap must be positive seconds");
    Recording rec = loadInput(a.positional[0], a);
    printWarnings(rec);
    std::cout << describe(rec, maxGap).dump(2) << "\n";
    return kOk;
}

int cmdConvert(int argc, char** argv) {
    Args a = parseArgs(argc, argv, 2, {"--format", "--mapping"});
    if (a.positional.size() != 2)
        throw UsageError("usage: pednav-cli convert IN OUT [--format F] [--mapping FILE]");
    Recording rec = loadInput(a.positional[0], a);
    printWarnings(rec);
    writeNative(rec, a.positional[1]);
    std::cerr << "wrote " << a.positional[1] << " (" << rec.size() << " samples)\n";
    return kOk;
}

int cmdSimulate(int argc, char** argv) {
    Args a = parseArgs(argc, argv, 2, {"--seed", "--out", "--rate"});
    if (a.positional.size() != 1 || !a.has("--out"))
        throw UsageError("usage: pednav-cli simulate SCENARIO --seed N --out DIR [--rate HZ]");
    long long seed = a.getInt("--seed", 1);
    if (seed < 0) throw UsageError("--seed must be a non-negative integer");
    sim::ScenarioSettings s;
    try {
        s = sim::scenario(a.positional[0], static_cast<std::uint64_t>(seed));
    } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
    }
    if (a.has("--rate")) {
        double r = a.getDouble("--rate", s.rate_hz);
        if (r < 25 || r > 400) throw UsageError("--rate must be between 25 and 400 Hz");
        s.rate_hz = r;
    }
    sim::SimulatedWalk walk = sim::simulate(s);
    sim::writeSimulation(walk, a.get("--out"));
    std::cerr << "wrote " << a.get("--out") << ": " << walk.recording.size() << " samples, "
              << walk.recording.truth.steps.size() << " steps\n";
    return kOk;
}

}  // namespace pednav::cli
