// Generic delimited-text importer driven by a JSON column mapping
// (docs/formats.md §Generic CSV, schema "pednav-mapping/1").
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "generic_mapping.hpp"
#include "importer_support.hpp"
#include "pednav/core/import.hpp"
#include "units.hpp"

namespace pednav {

namespace fs = std::filesystem;
using detail::LineStats;
using nlohmann::json;

namespace {

constexpr const char* kSchema = "pednav-mapping/1";
/// Longest gap of a channel read from another file that is interpolated without a warning.
constexpr double kMaxGap_s = 0.5;

using detail::ColumnRef;
using detail::ColumnSpec;
using detail::FileSpec;
using detail::Mapping;

[[noreturn]] void mappingError(const std::string& mappingFile, const std::string& where,
                               const std::string& what) {
    throw InputError(mappingFile, 0, (where.empty() ? "" : where + ": ") + what);
}

void checkKeys(const json& obj, const std::set<std::string>& allowed,
               const std::string& mappingFile, const std::string& where) {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
        const std::string& k = it.key();
        if (!k.empty() && k[0] == '_') continue;  // "_comment" and the like
        if (!allowed.count(k)) mappingError(mappingFile, where, "unknown key '" + k + "'");
    }
}

ColumnRef parseColumnRef(const json& v, const std::string& mappingFile, const std::string& where) {
    ColumnRef ref;
    if (v.is_string()) {
        ref.byName = true;
        ref.name = v.get<std::string>();
        if (ref.name.empty()) mappingError(mappingFile, where, "empty column name");
    } else if (v.is_number_integer() && v.get<long long>() >= 0) {
        ref.index = static_cast<std::size_t>(v.get<long long>());
    } else {
        mappingError(mappingFile, where, "\"column\" must be a header name or a 0-based index");
    }
    return ref;
}

std::string getString(const json& obj, const char* key, const std::string& def,
                      const std::string& mappingFile, const std::string& where) {
    auto it = obj.find(key);
    if (it == obj.end()) return def;
    if (!it->is_string())
        mappingError(mappingFile, where, std::string("\"") + key + "\" must be a string");
    return it->get<std::string>();
}

double getNumber(const json& obj, const char* key, double def, const std::string& mappingFile,
                 const std::string& where) {
    auto it = obj.find(key);
    if (it == obj.end()) return def;
    if (!it->is_number() || !std::isfinite(it->get<double>()))
        mappingError(mappingFile, where, std::string("\"") + key + "\" must be a finite number");
    return it->get<double>();
}

/// Applies the format keys of `obj` (top level or one files[] entry) on top of `spec`.
void applyFormatKeys(const json& obj, FileSpec& spec, const std::string& mappingFile,
                     const std::string& where) {
    spec.delimiter = getString(obj, "delimiter", spec.delimiter, mappingFile, where);
    if (spec.delimiter != "auto" && spec.delimiter != "whitespace" && spec.delimiter != "tab" &&
        spec.delimiter.size() != 1)
        mappingError(mappingFile, where,
                     "\"delimiter\" must be \"auto\", \"whitespace\", \"tab\" or one character");
    if (auto it = obj.find("header"); it != obj.end()) {
        if (!it->is_boolean()) mappingError(mappingFile, where, "\"header\" must be true or false");
        spec.header = it->get<bool>();
    }
    if (auto it = obj.find("skip_lines"); it != obj.end()) {
        if (!it->is_number_integer() || it->get<long long>() < 0)
            mappingError(mappingFile, where, "\"skip_lines\" must be an integer >= 0");
        spec.skipLines = static_cast<std::size_t>(it->get<long long>());
    }
    spec.comment = getString(obj, "comment", spec.comment, mappingFile, where);
    if (auto it = obj.find("time"); it != obj.end()) {
        if (it->is_null()) {
            spec.time.reset();
        } else if (it->is_object()) {
            checkKeys(*it, {"column", "unit", "scale"}, mappingFile, where + ".time");
            auto c = it->find("column");
            if (c == it->end()) mappingError(mappingFile, where + ".time", "needs \"column\"");
            spec.time = parseColumnRef(*c, mappingFile, where + ".time");
            const std::string unit = getString(*it, "unit", "s", mappingFile, where + ".time");
            auto f = timeUnitFactor(unit);
            if (!f)
                mappingError(mappingFile, where + ".time",
                             "unknown time unit '" + unit + "' (s, ms, us, ns)");
            spec.timeFactor = *f * getNumber(*it, "scale", 1.0, mappingFile, where + ".time");
            if (!(spec.timeFactor > 0))
                mappingError(mappingFile, where + ".time", "\"scale\" must be > 0");
        } else {
            spec.time = parseColumnRef(*it, mappingFile, where + ".time");
            spec.timeFactor = 1.0;
        }
    }
    if (obj.contains("rate_hz")) {
        spec.rate_hz = getNumber(obj, "rate_hz", 0.0, mappingFile, where);
        if (!(spec.rate_hz > 0)) mappingError(mappingFile, where, "\"rate_hz\" must be > 0");
    }
}

std::vector<ColumnSpec> parseColumns(const json& arr, const std::string& mappingFile,
                                     const std::string& where) {
    if (!arr.is_array() || arr.empty())
        mappingError(mappingFile, where, "\"columns\" must be a non-empty array");
    std::vector<ColumnSpec> out;
    for (std::size_t i = 0; i < arr.size(); ++i) {
        const json& c = arr[i];
        ColumnSpec spec;
        spec.where = where + "[" + std::to_string(i) + "]";
        if (!c.is_object()) mappingError(mappingFile, spec.where, "must be an object");
        checkKeys(c, {"column", "channel", "axis", "unit", "scale", "offset"}, mappingFile,
                  spec.where);
        auto col = c.find("column");
        if (col == c.end()) mappingError(mappingFile, spec.where, "needs \"column\"");
        spec.ref = parseColumnRef(*col, mappingFile, spec.where);
        const std::string ch = getString(c, "channel", "", mappingFile, spec.where);
        auto kind = channelKindFromName(ch);
        if (!kind)
            mappingError(mappingFile, spec.where,
                         "unknown channel '" + ch + "' (acc, gyro, mag or pressure)");
        spec.kind = *kind;
        spec.axis = getString(c, "axis", spec.kind == ChannelKind::Pressure ? "p" : "", mappingFile,
                              spec.where);
        if (spec.kind == ChannelKind::Pressure) {
            if (spec.axis != "p")
                mappingError(mappingFile, spec.where, "pressure has the single axis \"p\"");
        } else if (spec.axis != "x" && spec.axis != "y" && spec.axis != "z") {
            mappingError(mappingFile, spec.where, "\"axis\" must be \"x\", \"y\" or \"z\"");
        }
        spec.sourceUnit = getString(c, "unit", "", mappingFile, spec.where);
        auto factor = unitFactor(spec.kind, spec.sourceUnit);
        if (factor) {
            spec.factor = *factor;
            spec.unit = canonicalUnit(spec.kind);
        } else if (spec.kind == ChannelKind::MagneticField) {
            spec.factor = 1.0;  // kept in the source's own unit
            spec.unit = spec.sourceUnit;
        } else {
            mappingError(mappingFile, spec.where,
                         "unknown " + std::string(channelKindName(spec.kind)) + " unit '" +
                             spec.sourceUnit + "'");
        }
        spec.scale = getNumber(c, "scale", 1.0, mappingFile, spec.where);
        spec.offset = getNumber(c, "offset", 0.0, mappingFile, spec.where);
        out.push_back(std::move(spec));
    }
    return out;
}

}  // namespace

Mapping detail::loadMapping(const std::string& mappingFile) {
    return parseMapping(detail::readSmallFile(mappingFile), mappingFile);
}

Mapping detail::parseMapping(const std::string& text, const std::string& mappingFile) {
    const json j = detail::parseJsonLenient(text, mappingFile);
    if (!j.is_object()) mappingError(mappingFile, "", "the mapping must be a JSON object");
    static const std::set<std::string> kFormatKeys = {"delimiter", "header", "skip_lines",
                                                      "comment",   "time",   "rate_hz"};
    std::set<std::string> top = kFormatKeys;
    top.insert(
        {"schema", "description", "device", "mounting", "subject_height_m", "columns", "files"});
    checkKeys(j, top, mappingFile, "");
    const std::string schema = getString(j, "schema", "", mappingFile, "");
    if (schema != kSchema)
        mappingError(mappingFile, "", "\"schema\" must be \"" + std::string(kSchema) + "\"");

    Mapping m;
    m.device = getString(j, "device", "", mappingFile, "");
    if (j.contains("mounting")) {
        const std::string name = getString(j, "mounting", "auto", mappingFile, "");
        m.mounting = mountingFromName(name);
        if (!m.mounting) mappingError(mappingFile, "", "unknown mounting '" + name + "'");
    }
    if (j.contains("subject_height_m")) {
        m.height_m = getNumber(j, "subject_height_m", 0.0, mappingFile, "");
        if (!(*m.height_m > 0)) mappingError(mappingFile, "", "\"subject_height_m\" must be > 0");
    }

    FileSpec defaults;
    applyFormatKeys(j, defaults, mappingFile, "");
    const bool hasColumns = j.contains("columns"), hasFiles = j.contains("files");
    if (hasColumns == hasFiles)
        mappingError(mappingFile, "",
                     "give either \"columns\" (one file) or \"files\" (one per sensor)");
    if (hasColumns) {
        FileSpec spec = defaults;
        spec.where = "";
        spec.columns = parseColumns(j["columns"], mappingFile, "columns");
        m.files.push_back(std::move(spec));
    } else {
        const json& files = j["files"];
        if (!files.is_array() || files.empty())
            mappingError(mappingFile, "", "\"files\" must be a non-empty array");
        m.multi = true;
        for (std::size_t i = 0; i < files.size(); ++i) {
            const std::string where = "files[" + std::to_string(i) + "]";
            const json& e = files[i];
            if (!e.is_object()) mappingError(mappingFile, where, "must be an object");
            std::set<std::string> keys = kFormatKeys;
            keys.insert({"file", "columns"});
            checkKeys(e, keys, mappingFile, where);
            FileSpec spec = defaults;
            spec.where = where;
            spec.file = getString(e, "file", "", mappingFile, where);
            if (spec.file.empty()) mappingError(mappingFile, where, "needs \"file\"");
            applyFormatKeys(e, spec, mappingFile, where);
            auto cols = e.find("columns");
            if (cols == e.end()) mappingError(mappingFile, where, "needs \"columns\"");
            spec.columns = parseColumns(*cols, mappingFile, where + ".columns");
            m.files.push_back(std::move(spec));
        }
    }

    // Consistency: every axis once, a channel within one file, the units of a channel agree.
    std::map<ChannelKind, std::size_t> fileOf;
    std::map<ChannelKind, std::string> unitOf;
    std::set<std::pair<ChannelKind, std::string>> seen;
    for (std::size_t fi = 0; fi < m.files.size(); ++fi) {
        FileSpec& spec = m.files[fi];
        if (!spec.time && !(spec.rate_hz > 0))
            mappingError(mappingFile, spec.where, "needs a \"time\" column or \"rate_hz\"");
        for (const ColumnSpec& c : spec.columns) {
            if (!seen.insert({c.kind, c.axis}).second)
                mappingError(
                    mappingFile, c.where,
                    std::string(channelKindName(c.kind)) + " axis " + c.axis + " mapped twice");
            auto f = fileOf.find(c.kind);
            if (f != fileOf.end() && f->second != fi)
                mappingError(
                    mappingFile, c.where,
                    std::string("channel ") + channelKindName(c.kind) + " is split across files");
            fileOf[c.kind] = fi;
            auto u = unitOf.find(c.kind);
            if (u != unitOf.end() && u->second != c.unit)
                mappingError(mappingFile, c.where,
                             std::string("the axes of ") + channelKindName(c.kind) +
                                 " have different units");
            unitOf[c.kind] = c.unit;
            if (c.ref.byName && !spec.header)
                mappingError(mappingFile, c.where,
                             "column " + c.ref.text() + " is named but \"header\" is false");
        }
        if (spec.time && spec.time->byName && !spec.header)
            mappingError(mappingFile, spec.where + ".time",
                         "the time column is named but \"header\" is false");
    }
    auto acc = fileOf.find(ChannelKind::Acceleration);
    if (acc == fileOf.end())
        mappingError(mappingFile, "", "no column is mapped to channel \"acc\"");
    for (const char* axis : {"x", "y", "z"})
        if (!seen.count({ChannelKind::Acceleration, axis}))
            mappingError(mappingFile, "", std::string("acc axis ") + axis + " is not mapped");
    // The file holding acc is the time base: put it first.
    std::rotate(m.files.begin(), m.files.begin() + static_cast<long>(acc->second),
                m.files.begin() + static_cast<long>(acc->second) + 1);
    return m;
}

std::size_t detail::resolveColumn(const ColumnRef& ref, const std::vector<std::string>& header,
                                  const std::string& file, std::size_t headerLine) {
    if (!ref.byName) return ref.index;
    for (std::size_t i = 0; i < header.size(); ++i)
        if (header[i] == ref.name) return i;
    const std::string want = asciiLower(ref.name);
    for (std::size_t i = 0; i < header.size(); ++i)
        if (asciiLower(header[i]) == want) return i;
    throw InputError(file, headerLine, "no column named '" + ref.name + "' in the header");
}

namespace {

using detail::loadMapping;
using detail::resolveColumn;

/// The data of one file: time (s) and one column per FileSpec::columns entry.
struct FileData {
    std::vector<double> t;
    std::vector<std::vector<double>> cols;
    double lastRefused = std::numeric_limits<double>::quiet_NaN();  ///< detail::acceptTime
};

void splitLine(std::string_view line, char delim, std::vector<std::string_view>& out) {
    if (delim == ' ')
        splitWhitespace(line, out);
    else
        splitFields(line, delim, out);
}

FileData readFile(const FileSpec& spec, const ProgressFn& progress, WarningCounter& warnings) {
    const std::string& file = spec.path;
    LineReader reader(file, progress);
    LineStats stats(file, warnings);
    std::string_view line;
    std::vector<std::string_view> f;
    char delim = 0;
    if (spec.delimiter == "whitespace" || spec.delimiter == " ")
        delim = ' ';
    else if (spec.delimiter == "tab")
        delim = '\t';
    else if (spec.delimiter != "auto")
        delim = spec.delimiter[0];

    auto isComment = [&](std::string_view t) {
        return !spec.comment.empty() && t.substr(0, spec.comment.size()) == spec.comment;
    };
    std::vector<std::string> header;
    std::size_t headerLine = 0, expected = 0;
    std::vector<std::size_t> colIndex(spec.columns.size());
    std::size_t timeIndex = 0;
    std::size_t needed = 0;  // fields a line must have at least
    bool ready = false;
    auto setup = [&](std::string_view first) {
        if (delim == 0) delim = guessDelimiter(first);
        if (spec.header) {
            splitLine(first, delim, f);
            for (auto h : f) header.emplace_back(trim(h));
            headerLine = reader.lineNumber();
            expected = header.size();
        }
        for (std::size_t i = 0; i < spec.columns.size(); ++i) {
            colIndex[i] = resolveColumn(spec.columns[i].ref, header, file, headerLine);
            needed = std::max(needed, colIndex[i] + 1);
        }
        if (spec.time) {
            timeIndex = resolveColumn(*spec.time, header, file, headerLine);
            needed = std::max(needed, timeIndex + 1);
        }
        if (spec.header && needed > expected)
            throw InputError(file, headerLine,
                             "the mapping needs " + std::to_string(needed) +
                                 " columns but the header has " + std::to_string(expected));
        ready = true;
    };

    FileData data;
    data.cols.resize(spec.columns.size());
    std::vector<double> values(spec.columns.size());
    std::size_t dataIndex = 0;  // data lines so far, good or bad (for rate-based time)
    while (reader.next(line)) {
        if (reader.lineNumber() <= spec.skipLines) continue;
        const std::string_view t = trim(line);
        if (t.empty() || isComment(t)) continue;
        if (!ready) {
            setup(line);
            if (spec.header) continue;
        }
        const std::size_t row = dataIndex++;
        splitLine(line, delim, f);
        if (expected == 0)
            expected = std::max(f.size(), needed);  // headerless: the first line decides
        if (f.size() == expected + 1 && trim(f.back()).empty()) f.pop_back();
        if (f.size() != expected) {
            stats.bad(reader, "wrong column count (expected " + std::to_string(expected) + ")");
            continue;
        }
        bool ok = true;
        double time = 0;
        if (spec.time) {
            if (!parseDouble(f[timeIndex], time)) {
                stats.bad(reader, detail::badFieldKind(f[timeIndex]));
                continue;
            }
            time *= spec.timeFactor;
        } else {
            time = static_cast<double>(row) / spec.rate_hz;
        }
        for (std::size_t i = 0; i < spec.columns.size() && ok; ++i) {
            if (!parseDouble(f[colIndex[i]], values[i])) {
                stats.bad(reader, detail::badFieldKind(f[colIndex[i]]));
                ok = false;
            }
        }
        if (!ok) continue;
        stats.good();
        if (!detail::acceptTime(data.t, data.cols, time, stats, reader.lineNumber(),
                                "non-increasing time (sample dropped)", data.lastRefused))
            continue;
        data.t.push_back(time);
        for (std::size_t i = 0; i < spec.columns.size(); ++i) {
            const ColumnSpec& c = spec.columns[i];
            data.cols[i].push_back((values[i] * c.scale + c.offset) * c.factor);
        }
    }
    if (reader.lineNumber() == 0) throw InputError(file, 0, "empty file");
    if (!ready) throw InputError(file, reader.lineNumber(), "no header and no data lines");
    stats.check(reader.lineNumber());
    return data;
}

int axisOrder(const std::string& a) {
    return a == "x" ? 0 : a == "y" ? 1 : a == "z" ? 2 : 3;
}

}  // namespace

/// Imports delimited text described by a JSON column mapping (docs/formats.md §Generic CSV,
/// schema "pednav-mapping/1"). `path` is a file (mapping with "columns") or a folder (mapping
/// with "files", resolved relative to it; a file path then stands for its folder). Values
/// are converted to canonical units; with several files the file holding acc is the time base
/// and the other channels are linearly interpolated onto it (docs/formats.md §Interpolation).
namespace {

/// importGenericCsv with a parsed mapping; `mappingName` is the metadata's "mapping".
Recording importWithMapping(const std::string& path, Mapping m, const std::string& mappingName,
                            const ProgressFn& progress) {
    std::error_code ec;
    const bool isDir = fs::is_directory(path, ec);
    if (!isDir && !fs::exists(path, ec)) throw InputError(path, 0, "no such file or folder");
    if (m.multi) {
        const fs::path dir = isDir ? fs::path(path) : fs::path(path).parent_path();
        for (FileSpec& spec : m.files) {
            const fs::path p(spec.file);
            spec.path = (p.is_absolute() ? p : dir / p).string();
            if (!fs::exists(spec.path, ec))
                throw InputError(spec.path, 0,
                                 "file listed in the mapping (" + spec.where + ") does not exist");
        }
    } else {
        if (isDir)
            throw InputError(path, 0,
                             "is a folder but the mapping has no \"files\" list: give a file");
        m.files[0].file = m.files[0].path = path;
    }

    Recording rec;
    rec.meta.sourceFormat = "generic-csv";
    rec.meta.sourcePath = path;
    rec.meta.device = m.device;
    if (m.mounting) rec.meta.mounting = *m.mounting;
    rec.meta.subjectHeight_m = m.height_m;
    rec.meta.nominalRate_hz = m.files[0].rate_hz;
    rec.meta.extra.emplace_back("mapping", mappingName);
    WarningCounter warnings;
    std::vector<std::string> interpWarnings;

    // Channels gathered as (axis name, column) per kind, in file order.
    struct Gathered {
        std::string unit;
        std::vector<std::pair<std::string, std::vector<double>>> axes;
    };
    std::map<ChannelKind, Gathered> channels;
    const double n = static_cast<double>(m.files.size());
    for (std::size_t fi = 0; fi < m.files.size(); ++fi) {
        const FileSpec& spec = m.files[fi];
        FileData data =
            readFile(spec, detail::subProgress(progress, fi / n, (fi + 1) / n), warnings);
        std::vector<std::vector<double>> cols;
        if (fi == 0) {
            rec.time_s = data.t;
            cols = std::move(data.cols);
        } else {
            detail::Series s{fs::path(spec.file).filename().string(), spec.path, data.t,
                             std::move(data.cols)};
            cols = detail::resampleSeries(s, rec.time_s, kMaxGap_s, interpWarnings);
        }
        std::set<ChannelKind> kinds;
        for (std::size_t i = 0; i < spec.columns.size(); ++i) {
            const ColumnSpec& c = spec.columns[i];
            auto& g = channels[c.kind];
            g.unit = c.unit;
            g.axes.emplace_back(c.axis, std::move(cols[i]));
            kinds.insert(c.kind);
        }
        if (m.multi) {
            const double dur = data.t.size() > 1 ? data.t.back() - data.t.front() : 0.0;
            for (ChannelKind k : kinds) {
                const std::string name = channelKindName(k);
                rec.meta.extra.emplace_back(name + "_file", spec.file);
                rec.meta.extra.emplace_back(name + "_samples", std::to_string(data.t.size()));
                rec.meta.extra.emplace_back(
                    name + "_rate_hz",
                    detail::formatNumber(dur > 0 ? (data.t.size() - 1) / dur : 0.0));
            }
        }
    }
    for (auto& [kind, g] : channels) {
        std::stable_sort(g.axes.begin(), g.axes.end(), [](const auto& a, const auto& b) {
            return axisOrder(a.first) < axisOrder(b.first);
        });
        std::vector<std::string> names;
        for (const auto& a : g.axes) names.push_back(a.first);
        Channel& c = rec.addChannel(kind, g.unit, names);
        for (std::size_t i = 0; i < g.axes.size(); ++i) c.axes[i] = std::move(g.axes[i].second);
    }
    // Put acc first, as the other importers do.
    std::stable_partition(rec.channels.begin(), rec.channels.end(),
                          [](const Channel& c) { return c.kind == ChannelKind::Acceleration; });

    rec.warnings = warnings.summary();
    rec.warnings.insert(rec.warnings.end(), interpWarnings.begin(), interpWarnings.end());
    rec.validate();
    return rec;
}

}  // namespace

Recording importGenericCsv(const std::string& path, const std::string& mappingFile,
                           const ProgressFn& progress) {
    return importWithMapping(path, loadMapping(mappingFile), mappingFile, progress);
}

bool detail::isSunsidedFolder(const std::string& folder) {
    std::error_code ec;
    const fs::path dir(folder);
    return fs::is_directory(dir, ec) && fs::exists(dir / detail::kSunsidedAccelerometerFile, ec) &&
           fs::exists(dir / detail::kSunsidedCompassFile, ec);
}

Recording importSunsidedFolder(const std::string& folder, const ProgressFn& progress) {
    std::error_code ec;
    if (!fs::is_directory(folder, ec)) throw InputError(folder, 0, "not a folder");
    for (const char* f : {detail::kSunsidedAccelerometerFile, detail::kSunsidedCompassFile})
        if (!fs::exists(fs::path(folder) / f, ec))
            throw InputError(folder, 0, std::string("a sunsided/sensor-fusion folder needs ") + f);
    const std::string name = std::string("built-in ") + detail::kSunsidedMappingName;
    Mapping m = detail::parseMapping(detail::sunsidedMappingText(), name);
    // The gyroscope is optional: a folder without its file imports without it.
    if (!fs::exists(fs::path(folder) / detail::kSunsidedGyroscopeFile, ec))
        m.files.erase(std::remove_if(m.files.begin(), m.files.end(),
                                     [](const FileSpec& f) {
                                         return f.file == detail::kSunsidedGyroscopeFile;
                                     }),
                      m.files.end());
    Recording rec = importWithMapping(folder, std::move(m), name, progress);
    rec.meta.sourceFormat = detail::kSunsidedFolderFormat;
    return rec;
}

}  // namespace pednav
