// Writing a simulated walk and its truth to a folder.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "pednav/core/import.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav::sim {
namespace {

void append(std::string& out, double v, int decimals) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    out += buf;
}

}  // namespace

void writeSimulation(const SimulatedWalk& walk, const std::string& folder) {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::create_directories(fs::path(folder), ec);
    if (ec) throw InputError(folder, 0, "cannot create the folder: " + ec.message());
    const fs::path dir(folder);

    writeNative(walk.recording, (dir / "recording.csv").string());

    std::string steps = "time_s,type\n";
    for (const auto& s : walk.recording.truth.steps) {
        append(steps, s.time_s, 4);
        steps += ',';
        steps += stepTypeName(s.type);
        steps += '\n';
    }
    writeFileAtomically((dir / "truth_steps.csv").string(), steps);

    // The track decimated to 10 Hz (every sample whose time is a multiple of 0.1 s).
    std::string track = "time_s,east_m,north_m,azimuth_deg\n";
    double next = 0.0;
    for (const auto& p : walk.track) {
        if (p.time_s + 1e-9 < next) continue;
        append(track, p.time_s, 3);
        track += ',';
        append(track, p.east_m, 4);
        track += ',';
        append(track, p.north_m, 4);
        track += ',';
        append(track, p.azimuth_deg, 3);
        track += '\n';
        next = std::round(p.time_s * 10.0) / 10.0 + 0.1;
    }
    writeFileAtomically((dir / "truth_track.csv").string(), track);

    std::string dist = "start_s,end_s\n";
    for (const auto& d : walk.disturbances) {
        append(dist, d.start_s, 3);
        dist += ',';
        append(dist, d.end_s, 3);
        dist += '\n';
    }
    writeFileAtomically((dir / "truth_disturbances.csv").string(), dist);
}

}  // namespace pednav::sim
