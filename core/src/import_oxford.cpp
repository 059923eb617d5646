// Oxford step-counter data set importers (docs/formats.md §Oxford step counter).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "importer_support.hpp"
#include "pednav/core/import.hpp"

namespace pednav {

namespace fs = std::filesystem;
using detail::LineStats;

namespace {

constexpr const char* kNonIncreasing = "non-increasing timestamp (sample dropped)";

/// Parses a nanosecond timestamp field (integer, or a decimal number as a fallback) to seconds.
bool parseNanoseconds(std::string_view field, double& t_s) {
    std::int64_t ns = 0;
    if (parseInt64(field, ns)) {
        t_s = static_cast<double>(ns) / 1e9;
        return true;
    }
    double v = 0;
    if (!parseDouble(field, v)) return false;
    t_s = v / 1e9;
    return true;
}

/// Parses fields[i] for every i in `idx` into out[...]; on failure reports the bad line.
bool parseNumbers(const std::vector<std::string_view>& fields,
                  std::initializer_list<std::size_t> idx, double* out, LineStats& stats,
                  const LineReader& reader) {
    std::size_t k = 0;
    for (std::size_t i : idx) {
        if (!parseDouble(fields[i], out[k])) {
            stats.bad(reader, detail::badFieldKind(fields[i]));
            return false;
        }
        ++k;
    }
    return true;
}

std::string columnCountKind(std::size_t expected) {
    return "wrong column count (expected " + std::to_string(expected) + ")";
}

/// Accelerometer rows as read: time (s) and the x, y, z columns (m/s²).
struct AccRows {
    std::vector<double> t;
    std::vector<std::vector<double>> axes{3};
    double lastRefused = std::numeric_limits<double>::quiet_NaN();  ///< detail::acceptTime
};

void moveIntoRecording(Recording& rec, AccRows& rows) {
    rec.time_s.clear();
    Channel& acc = rec.addChannel(ChannelKind::Acceleration,
                                  canonicalUnit(ChannelKind::Acceleration), {"x", "y", "z"});
    acc.axes = std::move(rows.axes);
    rec.time_s = std::move(rows.t);
}

void appendWarnings(Recording& rec, const WarningCounter& warnings) {
    auto s = warnings.summary();
    rec.warnings.insert(rec.warnings.begin(), s.begin(), s.end());
}

}  // namespace

/// Imports an Oxford "optimisation" folder: accelerometer.csv (timestamp_ns, accuracy, x, y, z;
/// m/s²), stepcounter.csv (timestamp_ns, foot1, foot2: each 0→1 transition of a foot column is
/// one forward step; the first row only sets the initial state) and metadata.txt
/// ("accelerometer : <device>"). See docs/formats.md §Oxford step counter.
Recording importOxfordFolder(const std::string& folder, const ProgressFn& progress) {
    const fs::path dir(folder);
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw InputError(folder, 0, "not a folder");
    const std::string accFile = (dir / "accelerometer.csv").string();
    const std::string stepFile = (dir / "stepcounter.csv").string();
    const std::string metaFile = (dir / "metadata.txt").string();
    if (!fs::exists(accFile, ec)) throw InputError(folder, 0, "no accelerometer.csv in the folder");

    Recording rec;
    rec.meta.sourceFormat = detail::kOxfordFolderFormat;
    rec.meta.sourcePath = folder;
    WarningCounter warnings;
    std::vector<std::string_view> f;
    std::string_view line;

    // accelerometer.csv
    AccRows rows;
    {
        LineReader reader(accFile, detail::subProgress(progress, 0.0, 0.9));
        LineStats stats(accFile, warnings);
        while (reader.next(line)) {
            if (trim(line).empty()) continue;
            splitFields(line, ',', f);
            if (f.size() != 5) {
                stats.bad(reader, columnCountKind(5));
                continue;
            }
            double t = 0, v[3];
            if (!parseNanoseconds(f[0], t)) {
                stats.bad(reader, detail::badFieldKind(f[0]));
                continue;
            }
            double accuracy = 0;
            if (!parseDouble(f[1], accuracy)) {
                stats.bad(reader, detail::badFieldKind(f[1]));
                continue;
            }
            if (!parseNumbers(f, {2, 3, 4}, v, stats, reader)) continue;
            stats.good();
            if (!detail::acceptTime(rows.t, rows.axes, t, stats, reader.lineNumber(),
                                    kNonIncreasing, rows.lastRefused))
                continue;
            rows.t.push_back(t);
            for (int a = 0; a < 3; ++a) rows.axes[a].push_back(v[a]);
        }
        stats.check(reader.lineNumber());
    }
    moveIntoRecording(rec, rows);

    // stepcounter.csv: the truth.
    if (fs::exists(stepFile, ec)) {
        LineReader reader(stepFile, detail::subProgress(progress, 0.9, 1.0));
        LineStats stats(stepFile, warnings);
        bool first = true;
        bool prev[2] = {false, false};
        while (reader.next(line)) {
            if (trim(line).empty()) continue;
            splitFields(line, ',', f);
            if (f.size() != 3) {
                stats.bad(reader, columnCountKind(3));
                continue;
            }
            double t = 0, v[2];
            if (!parseNanoseconds(f[0], t)) {
                stats.bad(reader, detail::badFieldKind(f[0]));
                continue;
            }
            if (!parseNumbers(f, {1, 2}, v, stats, reader)) continue;
            stats.good();
            for (int k = 0; k < 2; ++k) {
                const bool down = v[k] > 0.5;
                if (!first && down && !prev[k]) rec.truth.steps.push_back({t, StepType::Forward});
                prev[k] = down;
            }
            first = false;
        }
        stats.check(reader.lineNumber());
        rec.truth.stepEvent = TruthStepEvent::Contact;  // a foot switch closing ends its step
        std::stable_sort(
            rec.truth.steps.begin(), rec.truth.steps.end(),
            [](const TruthStep& a, const TruthStep& b) { return a.time_s < b.time_s; });
    } else {
        rec.warnings.push_back(
            placeMessage(folder, 0, "no stepcounter.csv: no ground-truth steps"));
    }

    // metadata.txt: "key : value" lines.
    if (fs::exists(metaFile, ec)) {
        LineReader reader(metaFile);
        while (reader.next(line)) {
            const auto colon = line.find(':');
            if (colon == std::string_view::npos) continue;
            const std::string key(trim(line.substr(0, colon)));
            const std::string value(trim(line.substr(colon + 1)));
            if (key.empty()) continue;
            if (key == "accelerometer" && rec.meta.device.empty())
                rec.meta.device = value;
            else
                rec.meta.extra.emplace_back(key, value);
        }
    }
    // <Phone>_<User>_<Surface>_<Placement>_<Run>, e.g. Pixel_Jamie_Hard_NeckPouch_1.
    static const std::regex kFolderName(R"(^([^_]+)_([^_]+)_([^_]+)_([^_]+)_(\d+)$)");
    std::smatch m;
    const std::string name =
        dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
    if (std::regex_match(name, m, kFolderName)) {
        rec.meta.extra.emplace_back("phone", m[1].str());
        rec.meta.extra.emplace_back("user", m[2].str());
        rec.meta.extra.emplace_back("surface", m[3].str());
        rec.meta.extra.emplace_back("placement", m[4].str());
        rec.meta.extra.emplace_back("run", m[5].str());
    }
    appendWarnings(rec, warnings);
    rec.validate();
    return rec;
}

/// Imports an Oxford "validation" file: timestamp_ns, x, y, z (m/s²), then the cumulative
/// counts steps_algo, steps_groundtruth, steps_hw. Each increment of k of the ground truth
/// adds k forward steps at that row's time (the first row is the baseline); the other two
/// counts become truth.references "oxford_algo" and (when it ever counts) "phone_hw". See
/// docs/formats.md §Oxford step counter.
Recording importOxfordValidation(const std::string& file, const ProgressFn& progress) {
    Recording rec;
    rec.meta.sourceFormat = detail::kOxfordValidationFormat;
    rec.meta.sourcePath = file;
    WarningCounter warnings;
    std::vector<std::string_view> f;
    std::string_view line;

    AccRows rows;
    ReferenceSteps algo{"oxford_algo", {}}, hw{"phone_hw", {}};
    {
        LineReader reader(file, progress);
        LineStats stats(file, warnings);
        bool first = true;
        double prevCount[3] = {0, 0, 0};
        while (reader.next(line)) {
            if (trim(line).empty()) continue;
            splitFields(line, ',', f);
            if (f.size() != 7) {
                stats.bad(reader, columnCountKind(7));
                continue;
            }
            double t = 0, v[3], c[3];
            if (!parseNanoseconds(f[0], t)) {
                stats.bad(reader, detail::badFieldKind(f[0]));
                continue;
            }
            if (!parseNumbers(f, {1, 2, 3}, v, stats, reader)) continue;
            if (!parseNumbers(f, {4, 5, 6}, c, stats, reader)) continue;
            stats.good();
            if (first) {
                std::copy(c, c + 3, prevCount);
                first = false;
            }
            // Step counts first: a row whose timestamp repeats still carries its increments.
            for (int k = 0; k < 3; ++k) {
                const double inc = std::round(c[k] - prevCount[k]);
                if (inc < 0) {
                    stats.note("cumulative step count decreased (new baseline)",
                               reader.lineNumber());
                } else if (inc > 0) {
                    if (inc > 1000) {
                        stats.note("implausible step count jump (ignored)", reader.lineNumber());
                    } else {
                        const auto n = static_cast<int>(inc);
                        for (int s = 0; s < n; ++s) {
                            if (k == 0) algo.times_s.push_back(t);
                            if (k == 1) rec.truth.steps.push_back({t, StepType::Forward});
                            if (k == 2) hw.times_s.push_back(t);
                        }
                    }
                }
                prevCount[k] = c[k];
            }
            const std::size_t kept = rows.t.size();
            if (!detail::acceptTime(rows.t, rows.axes, t, stats, reader.lineNumber(),
                                    kNonIncreasing, rows.lastRefused))
                continue;
            if (rows.t.size() < kept) {
                // Rows whose time had jumped ahead were dropped: the step counts they carried
                // are counted at this row's time instead of at theirs.
                auto retime = [t](double& x) { x = std::min(x, t); };
                for (auto& st : rec.truth.steps) retime(st.time_s);
                for (double& x : algo.times_s) retime(x);
                for (double& x : hw.times_s) retime(x);
            }
            rows.t.push_back(t);
            for (int a = 0; a < 3; ++a) rows.axes[a].push_back(v[a]);
        }
        stats.check(reader.lineNumber());
    }
    moveIntoRecording(rec, rows);
    auto byTime = [](const TruthStep& a, const TruthStep& b) { return a.time_s < b.time_s; };
    rec.truth.stepEvent = TruthStepEvent::Contact;  // counted at the foot contact
    std::stable_sort(rec.truth.steps.begin(), rec.truth.steps.end(), byTime);
    std::sort(algo.times_s.begin(), algo.times_s.end());
    std::sort(hw.times_s.begin(), hw.times_s.end());
    rec.truth.references.push_back(std::move(algo));
    if (!hw.times_s.empty()) rec.truth.references.push_back(std::move(hw));

    // userN_<placement>_<start-ms>.csv
    static const std::regex kName(R"(^(user\d+)_([A-Za-z]+)_(\d+)$)");
    std::smatch m;
    const std::string stem = fs::path(file).stem().string();
    if (std::regex_match(stem, m, kName)) {
        rec.meta.extra.emplace_back("user", m[1].str());
        rec.meta.extra.emplace_back("placement", m[2].str());
        rec.meta.extra.emplace_back("start_ms", m[3].str());
    }
    appendWarnings(rec, warnings);
    rec.validate();
    return rec;
}

}  // namespace pednav
