// IPIN "GetSensorData" Android logfile importer (docs/formats.md §GetSensorData logfile).
#include <algorithm>
#include <cctype>
#include <string>
#include <utility>
#include <vector>

#include "importer_support.hpp"
#include "pednav/core/import.hpp"

namespace pednav {

using detail::LineStats;

namespace {

/// Longest gap of a non-acc sensor that is still interpolated without a warning.
constexpr double kMaxGap_s = 0.5;

bool looksLikeRecordType(std::string_view t) {
    if (t.empty() || t.size() > 8) return false;
    for (char c : t)
        if (!std::isupper(static_cast<unsigned char>(c)) &&
            !std::isdigit(static_cast<unsigned char>(c)))
            return false;
    return true;
}

/// A three-axis or one-axis sensor stream in AppTimestamp time.
struct Stream {
    const char* type;
    ChannelKind kind;
    std::vector<std::string> axisNames;
    detail::Series series;
    double lastRefused = std::numeric_limits<double>::quiet_NaN();  ///< detail::acceptTime
    /// The warning for a dropped record of this type
    std::string nonIncreasing =
        std::string("non-increasing ") + type + " AppTimestamp (sample dropped)";
};

}  // namespace

/// Imports a GetSensorData logfile (IPIN competition format, docs/formats.md §GetSensorData
/// logfile): '%' comment lines and `TYPE;AppTimestamp;...` records. ACCE (m/s²) gives the time
/// base (its AppTimestamps, s); GYRO (rad/s), MAGN (µT) and PRES (mbar = hPa) are linearly
/// interpolated onto it by AppTimestamp; acc times outside a sensor's span hold its nearest
/// value, and gaps over 0.5 s are reported, both as warnings. POSI records become geodetic
/// truth positions labelled "floor F / building B". Other record types are counted in
/// meta.extra "ignored_records".
Recording importGetSensorData(const std::string& file, const ProgressFn& progress) {
    Recording rec;
    rec.meta.sourceFormat = "getsensordata";
    rec.meta.sourcePath = file;
    WarningCounter warnings;

    Stream acce{
        "ACCE", ChannelKind::Acceleration, {"x", "y", "z"}, {"ACCE", file, {}, {{}, {}, {}}}};
    Stream gyro{
        "GYRO", ChannelKind::AngularRate, {"x", "y", "z"}, {"GYRO", file, {}, {{}, {}, {}}}};
    Stream magn{
        "MAGN", ChannelKind::MagneticField, {"x", "y", "z"}, {"MAGN", file, {}, {{}, {}, {}}}};
    Stream pres{"PRES", ChannelKind::Pressure, {"p"}, {"PRES", file, {}, {{}}}};
    std::vector<std::pair<std::string, std::size_t>> ignored;

    LineReader reader(file, progress);
    LineStats stats(file, warnings);
    std::string_view line;
    std::vector<std::string_view> f;
    while (reader.next(line)) {
        const std::string_view t = trim(line);
        if (t.empty() || t.front() == '%') continue;
        splitFields(line, ';', f);
        const std::string_view type = trim(f[0]);
        Stream* s = nullptr;
        std::size_t minFields = 0, maxFields = 0;
        if (type == "ACCE")
            s = &acce;
        else if (type == "GYRO")
            s = &gyro;
        else if (type == "MAGN")
            s = &magn;
        if (s) {
            minFields = 6;  // TYPE;App;Sensor;x;y;z[;Accuracy]
            maxFields = 7;
        } else if (type == "PRES") {
            s = &pres;
            minFields = 4;  // PRES;App;Sensor;mbar[;Accuracy]
            maxFields = 5;
        } else if (type == "POSI") {
            // POSI;Timestamp;Counter;Latitude;Longitude[;floorID[;buildingID]]
            if (f.size() < 5 || f.size() > 7) {
                stats.bad(reader, "wrong column count (POSI needs 5 to 7 fields)");
                continue;
            }
            double ts = 0, lat = 0, lon = 0;
            bool ok = true;
            for (auto [idx, out] :
                 {std::pair<std::size_t, double*>{1, &ts}, {3, &lat}, {4, &lon}}) {
                if (ok && !parseDouble(f[idx], *out)) {
                    stats.bad(reader, detail::badFieldKind(f[idx]));
                    ok = false;
                }
            }
            if (!ok) continue;
            if (lat < -90 || lat > 90 || lon < -180 || lon > 180) {
                stats.bad(reader, "latitude/longitude out of range");
                continue;
            }
            stats.good();
            TruthPosition p;
            p.time_s = ts;
            p.geodetic = true;
            p.latitude_deg = lat;
            p.longitude_deg = lon;
            if (f.size() >= 6) p.label = "floor " + std::string(trim(f[5]));
            if (f.size() >= 7) p.label += " / building " + std::string(trim(f[6]));
            rec.truth.positions.push_back(std::move(p));
            continue;
        } else if (looksLikeRecordType(type) && f.size() >= 2) {
            stats.good();
            auto it = std::find_if(ignored.begin(), ignored.end(),
                                   [&](const auto& e) { return e.first == type; });
            if (it == ignored.end())
                ignored.emplace_back(std::string(type), 1);
            else
                ++it->second;
            continue;
        } else {
            stats.bad(reader, "not a TYPE;... record");
            continue;
        }

        if (f.size() < minFields || f.size() > maxFields) {
            stats.bad(reader, std::string("wrong column count (") + s->type + " needs " +
                                  std::to_string(minFields) + " or " + std::to_string(maxFields) +
                                  " fields)");
            continue;
        }
        double app = 0, v[3] = {0, 0, 0};
        if (!parseDouble(f[1], app)) {
            stats.bad(reader, detail::badFieldKind(f[1]));
            continue;
        }
        const std::size_t nAxes = s->axisNames.size();
        bool ok = true;
        for (std::size_t k = 0; k < nAxes && ok; ++k) {
            if (!parseDouble(f[3 + k], v[k])) {
                stats.bad(reader, detail::badFieldKind(f[3 + k]));
                ok = false;
            }
        }
        if (!ok) continue;
        stats.good();
        auto& series = s->series;
        if (!detail::acceptTime(series.t, series.axes, app, stats, reader.lineNumber(),
                                s->nonIncreasing.c_str(), s->lastRefused))
            continue;
        series.t.push_back(app);
        for (std::size_t k = 0; k < nAxes; ++k) series.axes[k].push_back(v[k]);
    }
    stats.check(reader.lineNumber());
    if (acce.series.t.empty())
        throw InputError(file, reader.lineNumber(), "no usable ACCE record: no time base");

    rec.addChannel(ChannelKind::Acceleration, canonicalUnit(ChannelKind::Acceleration),
                   acce.axisNames)
        .axes = std::move(acce.series.axes);
    rec.time_s = std::move(acce.series.t);

    std::vector<std::string> interpWarnings;
    for (Stream* s : {&gyro, &magn, &pres}) {
        if (s->series.t.empty()) continue;
        if (s->series.t.size() == 1)
            interpWarnings.push_back(placeMessage(
                file, 0, std::string(s->type) + " has a single sample: held constant"));
        auto cols = detail::resampleSeries(s->series, rec.time_s, kMaxGap_s, interpWarnings);
        Channel& c = rec.addChannel(s->kind, canonicalUnit(s->kind), s->axisNames);
        c.axes = std::move(cols);
        rec.meta.extra.emplace_back(std::string(s->type) + "_samples",
                                    std::to_string(s->series.t.size()));
    }
    if (!ignored.empty()) {
        std::string list;
        for (const auto& [type, n] : ignored) {
            if (!list.empty()) list += ", ";
            list += type + ": " + std::to_string(n);
        }
        rec.meta.extra.emplace_back("ignored_records", list);
    }

    rec.warnings = warnings.summary();
    rec.warnings.insert(rec.warnings.end(), interpWarnings.begin(), interpWarnings.end());
    rec.validate();
    return rec;
}

}  // namespace pednav
