// pednav-cli info / convert / simulate (issue 2).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/steps.hpp"

namespace pednav::cli {

using nlohmann::ordered_json;

namespace {

/// The value at fraction `q` of `sorted` (linear interpolation between ranks); `sorted` is not
/// empty.
double quantile(const std::vector<double>& sorted, double q) {
    const double pos = q * static_cast<double>(sorted.size() - 1);
    const std::size_t i = static_cast<std::size_t>(pos);
    if (i + 1 >= sorted.size()) return sorted.back();
    return sorted[i] + (pos - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]);
}

/// The host arrival time against the device time (docs/cli.md §info): the offset host − device
/// of every sample minus that of the first one (its median and p5..p95: link latency jitter
/// plus drift), the device clock's drift against the host's from a least-squares line
/// host = a + b·device (ppm: (b − 1)·10⁶), and the p5..p95 width of the offsets around that
/// line (the jitter without the drift). `rec.hostTime_s` is not empty.
ordered_json hostTimeStats(const Recording& rec) {
    const std::size_t n = rec.size();
    const auto& dev = rec.time_s;
    const auto& host = rec.hostTime_s;
    const double first = host[0] - dev[0];
    std::vector<double> d(n);
    for (std::size_t i = 0; i < n; ++i) d[i] = (host[i] - dev[i]) - first;
    ordered_json j;
    j["samples"] = n;
    j["offset_first_s"] = first;
    std::vector<double> sorted = d;
    std::sort(sorted.begin(), sorted.end());
    const double p5 = quantile(sorted, 0.05), p95 = quantile(sorted, 0.95);
    j["offset_median_s"] = quantile(sorted, 0.5);
    j["offset_p5_s"] = p5;
    j["offset_p95_s"] = p95;
    j["offset_spread_s"] = p95 - p5;
    // Least squares on times relative to the first sample (large clock values lose nothing).
    double mx = 0, my = 0;
    for (std::size_t i = 0; i < n; ++i) {
        mx += dev[i] - dev[0];
        my += host[i] - host[0];
    }
    mx /= static_cast<double>(n);
    my /= static_cast<double>(n);
    double sxx = 0, sxy = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const double x = dev[i] - dev[0] - mx, y = host[i] - host[0] - my;
        sxx += x * x;
        sxy += x * y;
    }
    if (n >= 2 && sxx > 0) {
        const double b = sxy / sxx;
        j["drift_ppm"] = (b - 1.0) * 1e6;
        std::vector<double> r(n);
        for (std::size_t i = 0; i < n; ++i)
            r[i] = (host[i] - host[0] - my) - b * (dev[i] - dev[0] - mx);
        std::sort(r.begin(), r.end());
        j["jitter_s"] = quantile(r, 0.95) - quantile(r, 0.05);
    }
    return j;
}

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
    if (rec.hasHostTime() && rec.size() > 0) j["host_time"] = hostTimeStats(rec);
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
    j["warnings"] = rec.warnings;  // import problems ("FILE:LINE: ...")
    // What to know before trusting its steps (a unit on a foot, a unit turned by hand).
    j["recording_warnings"] = recordingWarnings(rec);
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
    Args a = parseArgs(argc, argv, 2, {"--seed", "--out", "--rate", "--lean", "--smoothing"});
    if (a.positional.size() != 1 || !a.has("--out"))
        throw UsageError(
            "usage: pednav-cli simulate SCENARIO --seed N --out DIR [--rate HZ] [--lean F[,G]] "
            "[--smoothing S]");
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
    if (a.has("--lean")) {
        // F (speeding up and slowing down) or F,G (speeding up, slowing down).
        const std::string v = a.get("--lean");
        auto share = [&v](const std::string& part) {
            double c = 0.0;
            if (!parseDouble(part, c) || !(c >= 0.0 && c <= 1.0))
                throw UsageError("--lean needs F or F,G between 0 and 1, got '" + v + "'");
            return c;
        };
        const std::size_t comma = v.find(',');
        s.gait.accelerationLean = share(v.substr(0, comma));
        s.gait.decelerationLean = comma == std::string::npos ? -1.0 : share(v.substr(comma + 1));
    }
    if (a.has("--smoothing")) {
        const double h = a.getDouble("--smoothing", s.gait.pathSmoothing_s);
        if (!(h >= 0.0 && h <= 2.0)) throw UsageError("--smoothing must be between 0 and 2 s");
        s.gait.pathSmoothing_s = h;
    }
    sim::SimulatedWalk walk = sim::simulate(s);
    sim::writeSimulation(walk, a.get("--out"));
    std::cerr << "wrote " << a.get("--out") << ": " << walk.recording.size() << " samples, "
              << walk.recording.truth.steps.size() << " steps\n";
    return kOk;
}

}  // namespace pednav::cli
