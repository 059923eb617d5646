// XSens MTw export importer, as in the IPOL lower-back gait data set
// (docs/formats.md §XSens text export).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "importer_support.hpp"
#include "pednav/core/import.hpp"
#include "units.hpp"

namespace pednav {

namespace fs = std::filesystem;
using detail::LineStats;

namespace {

/// A 16-bit PacketCounter wrap: from near 65535 to near 0, at most this many packets on (a
/// longer "wrap" is a corrupted counter) [packets; 16384 = 164 s at 100 Hz].
constexpr double kMaxWrapGap = 16384.0;

bool startsWithNoCase(std::string_view s, std::string_view prefix) {
    if (s.size() < prefix.size()) return false;
    for (std::size_t i = 0; i < prefix.size(); ++i)
        if (std::tolower(static_cast<unsigned char>(s[i])) !=
            std::tolower(static_cast<unsigned char>(prefix[i])))
            return false;
    return true;
}

/// "Acquisition frequency: 100 Hz" → 100. Returns false when the line is not of that form.
bool parseFrequencyLine(std::string_view line, double& rate) {
    line = trim(line);
    if (!startsWithNoCase(line, "acquisition frequency")) return false;
    auto colon = line.find(':');
    if (colon == std::string_view::npos) return false;
    std::string_view rest = trim(line.substr(colon + 1));
    std::size_t end = 0;
    while (end < rest.size() &&
           (std::isdigit(static_cast<unsigned char>(rest[end])) || rest[end] == '.' ||
            rest[end] == 'e' || rest[end] == 'E' || rest[end] == '+' || rest[end] == '-'))
        ++end;
    return parseDouble(rest.substr(0, end), rate);
}

/// A group of up to three header columns (e.g. Gyr_X, Gyr_Y, Gyr_Z) that form one channel.
struct AxisColumns {
    std::vector<std::string> names;  // "x", "y", "z" in that order, only those present
    std::vector<std::size_t> index;  // column index of each
};

AxisColumns findAxes(const std::vector<std::string>& header, const std::string& prefix) {
    AxisColumns cols;
    for (const char* axis : {"X", "Y", "Z"}) {
        const std::string want = prefix + axis;
        for (std::size_t i = 0; i < header.size(); ++i) {
            if (header[i] == want) {
                cols.names.push_back(std::string(1, static_cast<char>(std::tolower(axis[0]))));
                cols.index.push_back(i);
                break;
            }
        }
    }
    return cols;
}

/// Loads the truth of `<name>.json` into `rec` (docs/formats.md §XSens text export).
void loadIpolTruth(const std::string& jsonFile, double rate, Recording& rec) {
    nlohmann::json j;
    try {
        j = detail::parseJsonLenient(detail::readSmallFile(jsonFile), jsonFile);
    } catch (const InputError& e) {
        rec.warnings.push_back(std::string(e.what()) + " (ground truth not loaded)");
        return;
    }
    if (!j.is_object()) {
        rec.warnings.push_back(
            placeMessage(jsonFile, 0, "not a JSON object (ground truth not loaded)"));
        return;
    }
    std::size_t skipped = 0;
    auto heelStrikes = [&](const char* key) {
        std::size_t n = 0;
        auto it = j.find(key);
        if (it == j.end() || !it->is_array()) return n;
        for (const auto& pair : *it) {
            if (!pair.is_array() || pair.size() < 2 || !pair[1].is_number()) {
                ++skipped;
                continue;
            }
            rec.truth.steps.push_back({pair[1].get<double>() / rate, StepType::Forward});
            ++n;
        }
        return n;
    };
    rec.truth.stepEvent = TruthStepEvent::Contact;  // a heel strike ends its step
    const std::size_t left = heelStrikes("LeftFootEvents");
    const std::size_t right = heelStrikes("RightFootEvents");
    std::stable_sort(rec.truth.steps.begin(), rec.truth.steps.end(),
                     [](const TruthStep& a, const TruthStep& b) { return a.time_s < b.time_s; });
    if (skipped > 0)
        rec.warnings.push_back(placeMessage(
            jsonFile, 0,
            std::to_string(skipped) + " foot events without a numeric heel strike skipped"));

    auto interval = [&](const char* key, const char* label, std::vector<TimeInterval>& out) {
        auto it = j.find(key);
        if (it == j.end() || !it->is_array() || it->size() < 2 || !(*it)[0].is_number() ||
            !(*it)[1].is_number())
            return;
        out.push_back({(*it)[0].get<double>() / rate, (*it)[1].get<double>() / rate, label});
    };
    interval("TrialBoundaries", "trial", rec.truth.trials);
    interval("UTurnBoundaries", "u-turn", rec.truth.turns);

    auto h = j.find("Height");
    if (h != j.end() && h->is_number()) {
        const double cm = h->get<double>();
        if (std::isfinite(cm) && cm > 0) rec.meta.subjectHeight_m = cm / 100.0;
    }
    for (const char* key : {"Subject", "Trial", "Filename", "Age", "Gender", "Weight"}) {
        auto it = j.find(key);
        if (it == j.end() || it->is_null()) continue;
        rec.meta.extra.emplace_back(asciiLower(key),
                                    it->is_string() ? it->get<std::string>() : it->dump());
    }
    rec.meta.extra.emplace_back("left_heel_strikes", std::to_string(left));
    rec.meta.extra.emplace_back("right_heel_strikes", std::to_string(right));
    rec.meta.extra.emplace_back("truth_file", jsonFile);
}

}  // namespace

/// Imports an XSens MT Manager text export (docs/formats.md §XSens text export): optional "//"
/// comment lines, "Acquisition frequency: <rate> Hz", a tab-separated header naming the
/// columns (PacketCounter, Acc_X/Y/Z in m/s², any of Gyr_X/Y/Z in rad/s and Mag_X/Y/Z in
/// XSens normalised units; other columns ignored), then one row per packet. Time is
/// PacketCounter / rate (16-bit wrap-around unwrapped), so dropped packets leave gaps. The
/// sibling `<name>.json` (name without the _lb/_lf/_rf suffix) of the IPOL data set gives the
/// truth: heel strikes → steps, TrialBoundaries → trials, UTurnBoundaries → turns, Height (cm).
Recording importXsens(const std::string& file, const ProgressFn& progress) {
    Recording rec;
    rec.meta.sourceFormat = detail::kXsensFormat;
    rec.meta.sourcePath = file;
    rec.meta.device = "XSens MTw Awinda";
    WarningCounter warnings;

    LineReader reader(file, progress);
    LineStats stats(file, warnings);
    std::string_view line;
    std::vector<std::string_view> f;

    // Preamble and header.
    double rate = 0.0;
    bool haveRate = false;
    std::vector<std::string> header;
    char delim = '\t';
    while (reader.next(line)) {
        const std::string_view t = trim(line);
        if (t.empty() || t.substr(0, 2) == "//") continue;
        if (parseFrequencyLine(t, rate)) {
            if (!(rate > 0.0))
                throw InputError(file, reader.lineNumber(), "acquisition frequency must be > 0");
            haveRate = true;
            continue;
        }
        if (startsWithNoCase(t, "acquisition frequency"))
            throw InputError(file, reader.lineNumber(), "cannot read the acquisition frequency");
        if (!haveRate)
            throw InputError(file, reader.lineNumber(),
                             "expected 'Acquisition frequency: <rate> Hz' before the header");
        delim = line.find('\t') != std::string_view::npos ? '\t' : guessDelimiter(line);
        if (delim == ' ')
            splitWhitespace(line, f);
        else
            splitFields(line, delim, f);
        for (auto h : f) header.emplace_back(trim(h));
        break;
    }
    if (reader.lineNumber() == 0) throw InputError(file, 0, "empty file");
    if (header.empty()) throw InputError(file, reader.lineNumber(), "no column header");
    const std::size_t headerLine = reader.lineNumber();

    std::size_t counterCol = header.size();
    for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == "PacketCounter") counterCol = i;
    if (counterCol == header.size())
        throw InputError(file, headerLine, "no PacketCounter column in the header");
    const AxisColumns acc = findAxes(header, "Acc_");
    const AxisColumns gyr = findAxes(header, "Gyr_");
    const AxisColumns mag = findAxes(header, "Mag_");
    if (acc.index.size() != 3)
        throw InputError(file, headerLine, "the header needs the columns Acc_X, Acc_Y and Acc_Z");

    std::vector<double> time;
    std::vector<std::vector<double>> accCols(3), gyrCols(gyr.index.size()),
        magCols(mag.index.size());
    double wrap = 0.0, lastCounter = -1e300;
    bool wrapUnconfirmed = false;  // the last sample wrapped; the next one confirms it
    double preWrapCounter = 0.0;   // the counter before that wrap
    double lastRefused = std::numeric_limits<double>::quiet_NaN();  // timeOutliersBefore
    std::vector<double> row(header.size());
    // Drops the last k samples, which had jumped ahead, noted on the current line.
    auto dropLast = [&](std::size_t k) {
        detail::dropLastSamples(time, k, accCols, gyrCols, magCols);
        lastCounter = time.empty() ? -1e300 : std::round(time.back() * rate);
        stats.note(detail::kTimeJumpedAhead, reader.lineNumber());
    };
    auto dropJumped = [&](double candidate) {
        const std::size_t k =
            timeOutliersBefore(time, time.size(), candidate / rate, lastRefused / rate);
        if (k == 0) return false;
        dropLast(k);
        return true;
    };
    while (reader.next(line)) {
        if (trim(line).empty()) continue;
        if (delim == ' ')
            splitWhitespace(line, f);
        else
            splitFields(line, delim, f);
        // Tolerate one trailing delimiter.
        if (f.size() == header.size() + 1 && trim(f.back()).empty()) f.pop_back();
        if (f.size() != header.size()) {
            stats.bad(reader,
                      "wrong column count (expected " + std::to_string(header.size()) + ")");
            continue;
        }
        bool ok = true;
        auto get = [&](std::size_t col, double& v) {
            if (!ok) return;
            if (!parseDouble(f[col], v)) {
                stats.bad(reader, detail::badFieldKind(f[col]));
                ok = false;
            }
        };
        double counter = 0;
        get(counterCol, counter);
        double a[3] = {0, 0, 0}, g[3] = {0, 0, 0}, m[3] = {0, 0, 0};
        for (std::size_t k = 0; k < 3; ++k) get(acc.index[k], a[k]);
        for (std::size_t k = 0; k < gyr.index.size(); ++k) get(gyr.index[k], g[k]);
        for (std::size_t k = 0; k < mag.index.size(); ++k) get(mag.index[k], m[k]);
        if (!ok) continue;
        stats.good();
        // A counter that jumped ahead (a corrupted digit) shows up when the next one is not
        // after it: the samples that jumped go (timeOutliersBefore). PacketCounter is 16 bits
        // in XSens devices: a counter that goes back from near the top of its range to near
        // its bottom wrapped (within kMaxWrapGap packets), unless the next counter carries on
        // from before the "wrap" (then the wrapping sample was a corrupted low counter and
        // goes); anything else that is not after the last counter is dropped.
        if (wrapUnconfirmed) {
            wrapUnconfirmed = false;
            const double before = counter + wrap - 65536.0;  // on the counter before the wrap
            const double after = counter + wrap;
            const bool carriesOn =
                before > preWrapCounter && before - preWrapCounter <= kMaxWrapGap;
            const bool follows = after > lastCounter && after - lastCounter <= kMaxWrapGap;
            if (carriesOn && !follows) {
                wrap -= 65536.0;
                dropLast(1);
            }
        }
        double c = counter + wrap;
        if (!(c > lastCounter) && !dropJumped(c)) {
            const double wrapped = c + 65536.0;
            const bool wraps = wrapped > lastCounter && wrapped - lastCounter <= kMaxWrapGap;
            if (wraps || dropJumped(wrapped)) {
                wrapUnconfirmed = wraps;
                preWrapCounter = lastCounter;
                wrap += 65536.0;
                c = wrapped;
            } else {
                stats.note("non-increasing PacketCounter (sample dropped)", reader.lineNumber());
                lastRefused = c;
                continue;
            }
        }
        lastRefused = std::numeric_limits<double>::quiet_NaN();
        lastCounter = c;
        time.push_back(c / rate);
        for (std::size_t k = 0; k < 3; ++k) accCols[k].push_back(a[k]);
        for (std::size_t k = 0; k < gyr.index.size(); ++k) gyrCols[k].push_back(g[k]);
        for (std::size_t k = 0; k < mag.index.size(); ++k) magCols[k].push_back(m[k]);
    }
    stats.check(reader.lineNumber());

    rec.addChannel(ChannelKind::Acceleration, canonicalUnit(ChannelKind::Acceleration), acc.names)
        .axes = std::move(accCols);
    if (!gyr.index.empty())
        rec.addChannel(ChannelKind::AngularRate, canonicalUnit(ChannelKind::AngularRate), gyr.names)
            .axes = std::move(gyrCols);
    if (!mag.index.empty())
        rec.addChannel(ChannelKind::MagneticField, "xsens_norm", mag.names).axes =
            std::move(magCols);
    rec.time_s = std::move(time);
    rec.meta.nominalRate_hz = rate;

    // Expected gaps from dropped packets: say how many, as information.
    std::size_t gaps = 0;
    for (std::size_t i = 1; i < rec.time_s.size(); ++i)
        if (rec.time_s[i] - rec.time_s[i - 1] > 1.5 / rate) ++gaps;
    rec.meta.extra.emplace_back("packet_gaps", std::to_string(gaps));

    // Sibling truth: <dir>/<stem without _lb/_lf/_rf>.json
    const fs::path p(file);
    std::string stem = p.stem().string();
    std::string position;
    for (auto [suffix, where] : {std::pair<const char*, const char*>{"_lb", "lower back"},
                                 {"_lf", "left foot"},
                                 {"_rf", "right foot"}}) {
        const std::string s(suffix);
        if (stem.size() > s.size() && stem.compare(stem.size() - s.size(), s.size(), s) == 0) {
            stem.resize(stem.size() - s.size());
            position = where;
            break;
        }
    }
    if (!position.empty()) rec.meta.extra.emplace_back("position", position);
    std::error_code ec;
    const fs::path json = p.parent_path() / (stem + ".json");
    if (fs::is_regular_file(json, ec)) loadIpolTruth(json.string(), rate, rec);

    auto s = warnings.summary();
    rec.warnings.insert(rec.warnings.begin(), s.begin(), s.end());
    rec.validate();
    return rec;
}

}  // namespace pednav
