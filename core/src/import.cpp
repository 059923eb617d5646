// Format detection, dispatch, and the native PedNav format (docs/formats.md).
#include "pednav/core/import.hpp"

#include "importer_support.hpp"
#include "units.hpp"

#include <unistd.h>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace pednav {

namespace fs = std::filesystem;

std::vector<std::string> importerNames() {
    return {"pednav",        "oxford-folder", "oxford-validation", "xsens",
            "getsensordata", "generic-csv",   "sunsided-folder"};
}

namespace {

/// The first lines of a file (at most `maxLines`, 64 KiB), for detection.
std::vector<std::string> headLines(const std::string& file, std::size_t maxLines) {
    std::vector<std::string> lines;
    LineReader reader(file);
    std::string_view line;
    std::size_t bytes = 0;
    while (lines.size() < maxLines && bytes < (64u << 10) && reader.next(line)) {
        bytes += line.size();
        lines.emplace_back(line);
    }
    return lines;
}

bool startsWith(std::string_view s, std::string_view prefix) {
    return s.substr(0, prefix.size()) == prefix;
}

bool isGetSensorDataType(std::string_view line) {
    static constexpr const char* kTypes[] = {"ACCE;", "GYRO;", "MAGN;", "PRES;", "POSI;", "LIGH;",
                                             "PROX;", "HUMI;", "TEMP;", "AHRS;", "GNSS;", "WIFI;",
                                             "BLUE;", "SOUN;", "RFID;", "IMUX;", "IMUL;", "AUDIO;"};
    for (const char* t : kTypes)
        if (startsWith(line, t)) return true;
    return false;
}

std::string detectFolderFormat(const fs::path& dir) {
    std::error_code ec;
    if (fs::exists(dir / "accelerometer.csv", ec) && fs::exists(dir / "stepcounter.csv", ec))
        return "oxford-folder";
    if (detail::isSunsidedFolder(dir.string())) return detail::kSunsidedFolderFormat;
    return "";
}

/// The folder of `file` ("." for a bare file name).
fs::path folderOf(const fs::path& file) {
    const fs::path parent = file.parent_path();
    return parent.empty() ? fs::path(".") : parent;
}

/// True when `name` is one of the files of a folder recording of `format`.
bool isMemberName(const std::string& name, const std::string& format) {
    if (format == "oxford-folder")
        return name == "accelerometer.csv" || name == "stepcounter.csv" || name == "metadata.txt";
    if (format == detail::kSunsidedFolderFormat)
        return name == detail::kSunsidedAccelerometerFile || name == detail::kSunsidedCompassFile ||
               name == detail::kSunsidedGyroscopeFile;
    return false;
}

/// The format of the folder `file` is one of the files of (an Oxford or a sunsided folder,
/// picked in a file dialog), or "".
std::string memberOfFolderFormat(const fs::path& file) {
    const std::string folder = detectFolderFormat(folderOf(file));
    return isMemberName(file.filename().string(), folder) ? folder : "";
}

}  // namespace

std::string detectFormat(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) return detectFolderFormat(path);
    if (!fs::exists(path, ec)) return "";
    if (std::string f = memberOfFolderFormat(fs::path(path)); !f.empty()) return f;
    std::vector<std::string> lines = headLines(path, 20);
    if (lines.empty()) return "";
    const std::string& first = lines.front();
    if (startsWith(first, "# pednav-recording")) return "pednav";
    if (startsWith(first, "Acquisition frequency:")) return "xsens";
    std::size_t gsd = 0, numeric7 = 0, dataLines = 0;
    std::vector<std::string_view> fields;
    for (const auto& l : lines) {
        if (startsWith(l, "PacketCounter")) return "xsens";
        if (startsWith(l, "time_s,") && l.find("acc_x") != std::string::npos) return "pednav";
        if (l.empty()) continue;
        if (l[0] == '%' || isGetSensorDataType(l)) {
            gsd += isGetSensorDataType(l);
            continue;
        }
        ++dataLines;
        splitFields(l, ',', fields);
        if (fields.size() == 7) {
            bool allNum = true;
            double v;
            for (auto f : fields) allNum = allNum && parseDouble(f, v);
            std::int64_t ts;
            if (allNum && parseInt64(fields[0], ts) && ts > 1000000000LL) ++numeric7;
        }
    }
    if (gsd > 0 && gsd >= dataLines) return "getsensordata";
    if (numeric7 > 0 && numeric7 + 1 >= dataLines) return "oxford-validation";
    return "";
}

Recording importRecording(const std::string& path, const ImportOptions& options) {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw InputError(path, 0, "no such file or folder");
    std::string format = options.format;
    if (format.empty() || format == "auto") {
        if (!options.mappingPath.empty()) {
            format = "generic-csv";
        } else {
            format = detectFormat(path);
            if (format.empty()) {
                throw InputError(path, 0,
                                 fs::is_directory(path, ec)
                                     ? "folder of an unrecognised kind (an Oxford folder needs "
                                       "accelerometer.csv and stepcounter.csv, a "
                                       "sunsided/sensor-fusion folder "
                                       "mpu6050_accelerometer.csv and hmc5883l_compass.csv; "
                                       "for other folders give a column mapping with --mapping)"
                                     : "unrecognised format (give --format, or a column mapping "
                                       "with --mapping for generic CSV)");
            }
        }
    }
    // A file of a folder recording (accelerometer.csv of an Oxford folder, picked in a file
    // dialog) stands for its folder.
    // With --format given, the file need only be named as that format's files are.
    const std::string input =
        !fs::is_directory(path, ec) && isMemberName(fs::path(path).filename().string(), format)
            ? folderOf(fs::path(path)).string()
            : path;
    Recording rec;
    if (format == "pednav") {
        rec = importNative(path, options.progress);
    } else if (format == "oxford-folder") {
        rec = importOxfordFolder(input, options.progress);
    } else if (format == "oxford-validation") {
        rec = importOxfordValidation(path, options.progress);
    } else if (format == "xsens") {
        rec = importXsens(path, options.progress);
    } else if (format == "getsensordata") {
        rec = importGetSensorData(path, options.progress);
    } else if (format == detail::kSunsidedFolderFormat) {
        rec = importSunsidedFolder(input, options.progress);
    } else if (format == "generic-csv") {
        if (options.mappingPath.empty())
            throw InputError(path, 0,
                             "the generic CSV importer needs a column mapping (--mapping FILE)");
        rec = importGenericCsv(path, options.mappingPath, options.progress);
    } else {
        throw InputError(path, 0, "unknown format '" + format + "'");
    }
    if (rec.meta.sourceFormat.empty()) rec.meta.sourceFormat = format;
    if (rec.meta.sourcePath.empty()) rec.meta.sourcePath = input;
    try {
        rec.validate();
    } catch (const std::exception& e) {
        throw InputError(path, 0, e.what());
    }
    return rec;
}

// ---------------------------------------------------------------------------
// Native format
// ---------------------------------------------------------------------------

namespace {

struct NativeColumn {
    enum class Role {
        Time,
        HostTime,
        Channel,
        TruthStep,
        TruthEast,
        TruthNorth,
        TruthLat,
        TruthLon,
        TruthAzimuth,
        Ignore
    };
    Role role = Role::Ignore;
    ChannelKind kind = ChannelKind::Acceleration;
    std::string axis;
    std::string unit;
    int channelIndex = -1;  // into rec.channels
    int axisIndex = -1;
};

/// Splits "acc_x[m/s^2]" into name "acc_x" and unit "m/s^2".
void splitNameUnit(std::string_view col, std::string& name, std::string& unit) {
    col = trim(col);
    auto lb = col.find('[');
    if (lb != std::string_view::npos && col.back() == ']') {
        name = std::string(trim(col.substr(0, lb)));
        unit = std::string(col.substr(lb + 1, col.size() - lb - 2));
    } else {
        name = std::string(col);
        unit.clear();
    }
}

/// Scale from `unit` to the canonical unit of `kind` (units.hpp); false when
/// unknown. An unknown magnetic unit is kept as-is (the source's normalised
/// unit, scale 1).
bool unitScale(ChannelKind kind, const std::string& unit, double& scale, std::string& outUnit) {
    outUnit = canonicalUnit(kind);
    scale = 1.0;
    if (auto f = unitFactor(kind, unit)) {
        scale = *f;
        return true;
    }
    if (kind == ChannelKind::MagneticField) {
        outUnit = unit.empty() ? "arb" : unit;
        return true;
    }
    return false;
}

void appendNumber(std::string& out, double v, int precision) {
    char buf[64];
    std::to_chars_result r = precision > 0 ? std::to_chars(buf, buf + sizeof buf, v,
                                                           std::chars_format::general, precision)
                                           : std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

}  // namespace

Recording importNative(const std::string& file, const ProgressFn& progress) {
    LineReader reader(file, progress);
    Recording rec;
    rec.meta.sourceFormat = "pednav";
    rec.meta.sourcePath = file;
    std::string_view line;
    std::vector<NativeColumn> cols;
    bool haveHeader = false;
    bool haveStepEvent = false;  // a truth_step_event line was read
    std::string originalFormat;  // the source_format line
    bool hasHostTime = false;
    WarningCounter warn;
    std::vector<std::string_view> fields;
    std::size_t dataLines = 0, badLines = 0;
    while (reader.next(line)) {
        if (!haveHeader) {
            if (line.empty()) continue;
            if (line[0] == '#') {
                std::string_view body = trim(line.substr(1));
                auto colon = body.find(':');
                if (colon == std::string_view::npos) continue;
                std::string key(trim(body.substr(0, colon)));
                std::string value(trim(body.substr(colon + 1)));
                if (key == "pednav-recording") {
                    if (value != "1")
                        throw InputError(file, reader.lineNumber(),
                                         "unsupported native format version '" + value +
                                             "' (this build reads version 1)");
                } else if (key == "source_format") {
                    originalFormat = value;
                    rec.meta.extra.emplace_back("original_format", value);
                } else if (key == "device") {
                    rec.meta.device = value;
                } else if (key == "nominal_rate_hz") {
                    double r;
                    if (!parseDouble(value, r) || r <= 0)
                        throw InputError(file, reader.lineNumber(),
                                         "nominal_rate_hz is not a positive number");
                    rec.meta.nominalRate_hz = r;
                } else if (key == "mounting") {
                    auto m = mountingFromName(value);
                    if (!m)
                        throw InputError(
                            file, reader.lineNumber(),
                            "unknown mounting '" + value + "' (auto, +x, -x, +y, -y, +z, -z)");
                    rec.meta.mounting = *m;
                } else if (key == "subject_height_m") {
                    double h;
                    if (!parseDouble(value, h) || h <= 0.5 || h > 2.6)
                        throw InputError(file, reader.lineNumber(),
                                         "subject_height_m must be a height in metres");
                    rec.meta.subjectHeight_m = h;
                } else if (key == "truth_trial" || key == "truth_turn" ||
                           key == "truth_disturbance") {
                    std::vector<std::string_view> f;
                    splitFields(value, ',', f);
                    double a, b;
                    if (f.size() < 2 || !parseDouble(f[0], a) || !parseDouble(f[1], b) || b < a)
                        throw InputError(file, reader.lineNumber(), key + " needs 'start_s,end_s'");
                    TimeInterval iv{a, b, f.size() > 2 ? std::string(trim(f[2])) : std::string()};
                    if (key == "truth_trial")
                        rec.truth.trials.push_back(iv);
                    else if (key == "truth_turn")
                        rec.truth.turns.push_back(iv);
                    else
                        rec.truth.disturbances.push_back(iv);
                } else if (key == "truth_step_event") {
                    const auto e = truthStepEventFromName(value);
                    if (!e)
                        throw InputError(
                            file, reader.lineNumber(),
                            "truth_step_event must be 'start' or 'contact', not '" + value + "'");
                    rec.truth.stepEvent = *e;
                    haveStepEvent = true;
                } else if (key == "reference_steps") {
                    // "name: t1 t2 t3 ..." stored as "reference_steps: name t1 t2 ..."
                    std::vector<std::string_view> f;
                    splitWhitespace(value, f);
                    if (f.empty()) continue;
                    ReferenceSteps ref;
                    ref.name = std::string(f[0]);
                    for (std::size_t i = 1; i < f.size(); ++i) {
                        double t;
                        if (!parseDouble(f[i], t))
                            throw InputError(
                                file, reader.lineNumber(),
                                "reference_steps: '" + std::string(f[i]) + "' is not a time");
                        ref.times_s.push_back(t);
                    }
                    rec.truth.references.push_back(std::move(ref));
                } else {
                    rec.meta.extra.emplace_back(key, value);
                }
                continue;
            }
            // header row
            splitFields(line, ',', fields);
            std::map<std::string, int> channelOf;
            for (auto f : fields) {
                NativeColumn c;
                std::string name, unit;
                splitNameUnit(f, name, unit);
                if (name == "time_s" || (name == "time" && (unit == "s" || unit.empty()))) {
                    c.role = NativeColumn::Role::Time;
                } else if (name == "host_time_s" ||
                           (name == "host_time" && (unit == "s" || unit.empty()))) {
                    if (hasHostTime)
                        throw InputError(file, reader.lineNumber(),
                                         "column 'host_time_s' appears twice");
                    hasHostTime = true;
                    c.role = NativeColumn::Role::HostTime;
                } else if (name == "truth_step") {
                    c.role = NativeColumn::Role::TruthStep;
                } else if (name == "truth_east_m") {
                    c.role = NativeColumn::Role::TruthEast;
                } else if (name == "truth_north_m") {
                    c.role = NativeColumn::Role::TruthNorth;
                } else if (name == "truth_lat_deg") {
                    c.role = NativeColumn::Role::TruthLat;
                } else if (name == "truth_lon_deg") {
                    c.role = NativeColumn::Role::TruthLon;
                } else if (name == "truth_azimuth_deg") {
                    c.role = NativeColumn::Role::TruthAzimuth;
                } else {
                    auto us = name.rfind('_');
                    std::optional<ChannelKind> kind;
                    std::string axis;
                    if (us != std::string::npos) {
                        kind = channelKindFromName(name.substr(0, us));
                        axis = name.substr(us + 1);
                    } else {
                        kind = channelKindFromName(name);
                        axis = "p";
                    }
                    if (!kind)
                        throw InputError(file, reader.lineNumber(),
                                         "unknown column '" + name +
                                             "' (expected time_s, host_time_s, acc_x[m/s^2], "
                                             "gyro_z[rad/s], mag_x[uT], pressure[hPa] or truth_*)");
                    double scale;
                    std::string canon;
                    if (!unitScale(*kind, unit, scale, canon))
                        throw InputError(file, reader.lineNumber(),
                                         "column '" + std::string(trim(f)) + "': unit '" + unit +
                                             "' is not a unit of " + channelKindName(*kind) +
                                             " (expected " + canonicalUnit(*kind) + ")");
                    c.role = NativeColumn::Role::Channel;
                    c.kind = *kind;
                    c.axis = axis;
                    c.unit = unit;
                    std::string key = channelKindName(*kind);
                    auto it = channelOf.find(key);
                    if (it == channelOf.end()) {
                        Channel ch;
                        ch.kind = *kind;
                        ch.name = key;
                        ch.unit = canon;
                        rec.channels.push_back(ch);
                        it =
                            channelOf.emplace(key, static_cast<int>(rec.channels.size()) - 1).first;
                    }
                    Channel& ch = rec.channels[static_cast<std::size_t>(it->second)];
                    if (ch.axisIndex(axis) >= 0)
                        throw InputError(file, reader.lineNumber(),
                                         "column '" + name + "' appears twice");
                    ch.axisNames.push_back(axis);
                    ch.axes.emplace_back();
                    c.channelIndex = it->second;
                    c.axisIndex = static_cast<int>(ch.axes.size()) - 1;
                }
                cols.push_back(c);
            }
            if (std::none_of(cols.begin(), cols.end(), [](const NativeColumn& c) {
                    return c.role == NativeColumn::Role::Time;
                }))
                throw InputError(file, reader.lineNumber(), "the header has no time_s column");
            if (channelOf.find("acc") == channelOf.end())
                throw InputError(file, reader.lineNumber(),
                                 "the header has no acceleration columns (acc_x, acc_y, acc_z)");
            haveHeader = true;
            continue;
        }
        if (line.empty() || line[0] == '#') continue;
        ++dataLines;
        splitFields(line, ',', fields);
        if (fields.size() != cols.size()) {
            ++badLines;
            warn.add(reader.lastLineUnterminated()
                         ? "truncated last line skipped"
                         : "wrong number of columns (" + std::to_string(fields.size()) +
                               " instead of " + std::to_string(cols.size()) + "), line skipped",
                     file, reader.lineNumber());
            continue;
        }
        // Parse all numeric cells first so that a bad line changes nothing.
        double t = 0, host = 0;
        bool ok = true;
        double values[64];
        std::size_t nv = 0;
        for (std::size_t i = 0; i < cols.size() && ok; ++i) {
            const auto& c = cols[i];
            if (c.role == NativeColumn::Role::Time) {
                ok = parseDouble(fields[i], t);
            } else if (c.role == NativeColumn::Role::HostTime) {
                ok = parseDouble(fields[i], host);
            } else if (c.role == NativeColumn::Role::Channel) {
                if (nv < 64) ok = parseDouble(fields[i], values[nv++]);
            }
        }
        if (!ok) {
            ++badLines;
            warn.add(reader.lastLineUnterminated()
                         ? "truncated last line skipped"
                         : "a cell is empty, not a number, NaN or Inf; line skipped",
                     file, reader.lineNumber());
            continue;
        }
        rec.time_s.push_back(t);
        if (hasHostTime) rec.hostTime_s.push_back(host);
        nv = 0;
        for (std::size_t i = 0; i < cols.size(); ++i) {
            const auto& c = cols[i];
            switch (c.role) {
                case NativeColumn::Role::Channel: {
                    double scale;
                    std::string canon;
                    unitScale(c.kind, c.unit, scale, canon);
                    rec.channels[static_cast<std::size_t>(c.channelIndex)]
                        .axes[static_cast<std::size_t>(c.axisIndex)]
                        .push_back(values[nv++] * scale);
                    break;
                }
                case NativeColumn::Role::TruthStep: {
                    std::string_view cell = trim(fields[i]);
                    if (cell.empty()) break;
                    std::vector<std::string_view> types;
                    splitFields(cell, '|', types);
                    for (auto ty : types) {
                        auto st = stepTypeFromName(std::string(trim(ty)));
                        if (!st) {
                            warn.add("unknown step type in truth_step ignored", file,
                                     reader.lineNumber());
                            continue;
                        }
                        rec.truth.steps.push_back({t, *st});
                    }
                    break;
                }
                case NativeColumn::Role::TruthEast:
                case NativeColumn::Role::TruthNorth:
                case NativeColumn::Role::TruthLat:
                case NativeColumn::Role::TruthLon:
                case NativeColumn::Role::TruthAzimuth:
                case NativeColumn::Role::Time:
                case NativeColumn::Role::HostTime:
                case NativeColumn::Role::Ignore:
                    break;
            }
        }
        // Positions and azimuths: one truth entry per row that has them.
        double e = 0, n = 0, la = 0, lo = 0, az = 0;
        bool he = false, hn = false, hla = false, hlo = false, haz = false;
        for (std::size_t i = 0; i < cols.size(); ++i) {
            switch (cols[i].role) {
                case NativeColumn::Role::TruthEast:
                    he = parseDouble(fields[i], e);
                    break;
                case NativeColumn::Role::TruthNorth:
                    hn = parseDouble(fields[i], n);
                    break;
                case NativeColumn::Role::TruthLat:
                    hla = parseDouble(fields[i], la);
                    break;
                case NativeColumn::Role::TruthLon:
                    hlo = parseDouble(fields[i], lo);
                    break;
                case NativeColumn::Role::TruthAzimuth:
                    haz = parseDouble(fields[i], az);
                    break;
                default:
                    break;
            }
        }
        if (he && hn) {
            TruthPosition p;
            p.time_s = t;
            p.east_m = e;
            p.north_m = n;
            rec.truth.positions.push_back(p);
        } else if (hla && hlo) {
            TruthPosition p;
            p.time_s = t;
            p.geodetic = true;
            p.latitude_deg = la;
            p.longitude_deg = lo;
            rec.truth.positions.push_back(p);
        }
        if (haz) rec.truth.azimuths.push_back({t, az});
    }
    if (!haveHeader)
        throw InputError(file, reader.lineNumber(),
                         reader.lineNumber() == 0 ? "the file is empty"
                                                  : "no header row (time_s,acc_x[m/s^2],...)");
    if (badLines > 0 && badLines * 2 > dataLines)
        throw InputError(file, 0,
                         std::to_string(badLines) + " of " + std::to_string(dataLines) +
                             " data lines are unusable; first: " + warn.summary().front());
    if (rec.time_s.empty()) throw InputError(file, reader.lineNumber(), "no data rows");
    rec.warnings = warn.summary();
    if (!haveStepEvent && !rec.truth.steps.empty()) {
        // Written before the key existed: converted IPOL (XSens) and Oxford truth are foot
        // contacts; anything else keeps the documented default (start).
        if (detail::truthStepsAreContacts(originalFormat)) {
            rec.truth.stepEvent = TruthStepEvent::Contact;
            rec.warnings.push_back(
                placeMessage(file, 0,
                             "no truth_step_event line: the truth steps of a " + originalFormat +
                                 " source are foot contacts, scored against the steps' ends"));
        }
    }
    std::size_t dropped = dropNonIncreasing(rec);
    if (dropped > 0)
        rec.warnings.push_back(placeMessage(
            file, 0,
            std::to_string(dropped) +
                " sample(s) dropped for their time: non-increasing, or jumped ahead of the "
                "samples after"));
    for (auto& ch : rec.channels) {
        if (ch.kind == ChannelKind::Acceleration && ch.axisCount() != 3)
            throw InputError(file, 0, "acceleration needs 3 axes (acc_x, acc_y, acc_z)");
    }
    return rec;
}

namespace {

/// The metadata lines and the column header of `rec` (the start of formatNative's text), with
/// the `host_time_s` column when `hostTime`.
void appendNativeHeader(std::string& out, const Recording& rec, bool hostTime) {
    out += "# pednav-recording: 1\n";
    out += "# source_format: " +
           (rec.meta.sourceFormat.empty() ? std::string("unknown") : rec.meta.sourceFormat) + "\n";
    if (!rec.meta.device.empty()) out += "# device: " + rec.meta.device + "\n";
    if (rec.meta.nominalRate_hz > 0) {
        out += "# nominal_rate_hz: ";
        appendNumber(out, rec.meta.nominalRate_hz, 0);
        out += "\n";
    }
    out += std::string("# mounting: ") + mountingName(rec.meta.mounting) + "\n";
    if (rec.meta.subjectHeight_m) {
        out += "# subject_height_m: ";
        appendNumber(out, *rec.meta.subjectHeight_m, 0);
        out += "\n";
    }
    for (const auto& [k, v] : rec.meta.extra) {
        if (k == "original_format") continue;
        out += "# " + k + ": " + v + "\n";
    }
    auto interval = [&](const char* key, const TimeInterval& iv) {
        out += std::string("# ") + key + ": ";
        appendNumber(out, iv.start_s, 0);
        out += ",";
        appendNumber(out, iv.end_s, 0);
        if (!iv.label.empty()) out += "," + iv.label;
        out += "\n";
    };
    if (!rec.truth.steps.empty())
        out += std::string("# truth_step_event: ") + truthStepEventName(rec.truth.stepEvent) + "\n";
    for (const auto& iv : rec.truth.trials) interval("truth_trial", iv);
    for (const auto& iv : rec.truth.turns) interval("truth_turn", iv);
    for (const auto& iv : rec.truth.disturbances) interval("truth_disturbance", iv);
    for (const auto& ref : rec.truth.references) {
        out += "# reference_steps: " + ref.name;
        for (double t : ref.times_s) {
            out += ' ';
            appendNumber(out, t, 0);
        }
        out += "\n";
    }
    // Header
    out += "time_s";
    if (hostTime) out += ",host_time_s";
    for (const auto& ch : rec.channels) {
        for (const auto& a : ch.axisNames) {
            out += ',';
            out += ch.name;
            if (ch.kind != ChannelKind::Pressure || a != "p") out += "_" + a;
            out += "[" + ch.unit + "]";
        }
    }
    const auto& T = rec.truth;
    const bool hasSteps = !T.steps.empty();
    bool hasLocal = false, hasGeo = false;
    for (const auto& p : T.positions) (p.geodetic ? hasGeo : hasLocal) = true;
    const bool hasAz = !T.azimuths.empty();
    if (hasSteps) out += ",truth_step";
    if (hasLocal) out += ",truth_east_m,truth_north_m";
    if (hasGeo) out += ",truth_lat_deg,truth_lon_deg";
    if (hasAz) out += ",truth_azimuth_deg";
    out += '\n';
}

/// The time (and host time when `hostTime`) and channel cells of one data row: `count` values
/// from `valueAt(k)`. Times are written with the shortest text that reads back exactly.
template <typename ValueAt>
void appendNativeCells(std::string& out, double time_s, bool hostTime, double hostTime_s,
                       std::size_t count, ValueAt valueAt) {
    appendNumber(out, time_s, 0);
    if (hostTime) {
        out += ',';
        appendNumber(out, hostTime_s, 0);
    }
    for (std::size_t k = 0; k < count; ++k) {
        out += ',';
        appendNumber(out, valueAt(k), 7);
    }
}

}  // namespace

std::string formatNative(const Recording& rec) {
    std::string out;
    const bool hostTime = rec.hasHostTime();
    if (hostTime && rec.hostTime_s.size() != rec.size())
        throw std::invalid_argument("formatNative: host time has " +
                                    std::to_string(rec.hostTime_s.size()) + " samples, time has " +
                                    std::to_string(rec.size()));
    out.reserve(rec.size() * (16 + (hostTime ? 18 : 0) + 10 * 11) + 1024);
    appendNativeHeader(out, rec, hostTime);
    const auto& T = rec.truth;
    const bool hasSteps = !T.steps.empty();
    bool hasLocal = false, hasGeo = false;
    for (const auto& p : T.positions) (p.geodetic ? hasGeo : hasLocal) = true;
    const bool hasAz = !T.azimuths.empty();
    // Truth events go to the sample nearest their time.
    const std::size_t n = rec.size();
    auto nearest = [&](double t) -> std::size_t {
        auto it = std::lower_bound(rec.time_s.begin(), rec.time_s.end(), t);
        if (it == rec.time_s.end()) return n - 1;
        std::size_t i = static_cast<std::size_t>(it - rec.time_s.begin());
        if (i > 0 && (t - rec.time_s[i - 1]) < (rec.time_s[i] - t)) --i;
        return i;
    };
    std::vector<std::string> stepCell(hasSteps ? n : 0);
    for (const auto& s : T.steps) {
        if (n == 0) break;
        auto& cell = stepCell[nearest(s.time_s)];
        if (!cell.empty()) cell += '|';
        cell += stepTypeName(s.type);
    }
    std::vector<int> posAt(hasLocal || hasGeo ? n : 0, -1), azAt(hasAz ? n : 0, -1);
    for (std::size_t i = 0; i < T.positions.size() && n > 0; ++i)
        posAt[nearest(T.positions[i].time_s)] = static_cast<int>(i);
    for (std::size_t i = 0; i < T.azimuths.size() && n > 0; ++i)
        azAt[nearest(T.azimuths[i].time_s)] = static_cast<int>(i);
    std::vector<const std::vector<double>*> columns;
    for (const auto& ch : rec.channels)
        for (const auto& a : ch.axes) columns.push_back(&a);
    for (std::size_t i = 0; i < n; ++i) {
        appendNativeCells(out, rec.time_s[i], hostTime, hostTime ? rec.hostTime_s[i] : 0.0,
                          columns.size(), [&](std::size_t k) { return (*columns[k])[i]; });
        if (hasSteps) {
            out += ',';
            out += stepCell[i];
        }
        if (hasLocal) {
            out += ',';
            if (posAt[i] >= 0 && !T.positions[posAt[i]].geodetic) {
                appendNumber(out, T.positions[posAt[i]].east_m, 7);
                out += ',';
                appendNumber(out, T.positions[posAt[i]].north_m, 7);
            } else {
                out += ',';
            }
        }
        if (hasGeo) {
            out += ',';
            if (posAt[i] >= 0 && T.positions[posAt[i]].geodetic) {
                appendNumber(out, T.positions[posAt[i]].latitude_deg, 10);
                out += ',';
                appendNumber(out, T.positions[posAt[i]].longitude_deg, 10);
            } else {
                out += ',';
            }
        }
        if (hasAz) {
            out += ',';
            if (azAt[i] >= 0) appendNumber(out, T.azimuths[azAt[i]].azimuth_deg, 7);
        }
        out += '\n';
    }
    return out;
}

void writeNative(const Recording& rec, const std::string& file) {
    writeFileAtomically(file, formatNative(rec));
}

// NativeWriter -------------------------------------------------------------------------------

NativeWriter::NativeWriter(const std::string& file, const Recording& layout, double flushInterval_s,
                           bool withHostTime)
    : file_(file), hostTime_(withHostTime), flushInterval_s_(flushInterval_s) {
    for (const auto& ch : layout.channels) width_ += ch.axisCount();
    f_ = std::fopen(file.c_str(), "wb");
    if (!f_) throw InputError(file, 0, std::string("cannot create: ") + std::strerror(errno));
    std::setvbuf(f_, nullptr, _IONBF, 0);  // our buffer holds whole lines only
    Recording header = layout;
    header.time_s.clear();
    header.hostTime_s.clear();
    header.truth = {};
    for (auto& ch : header.channels)
        for (auto& a : ch.axes) a.clear();
    appendNativeHeader(buf_, header, hostTime_);
    try {
        flush();
    } catch (...) {  // the destructor does not run for a constructor that throws
        std::fclose(f_);
        f_ = nullptr;
        throw;
    }
}

NativeWriter::~NativeWriter() {
    try {
        close();
    } catch (...) {
    }
}

void NativeWriter::append(double time_s, const double* values, std::size_t count,
                          double hostTime_s) {
    if (!f_) throw InputError(file_, 0, "append after close");
    if (count != width_)
        throw std::invalid_argument("NativeWriter::append: " + std::to_string(count) +
                                    " values for " + std::to_string(width_) + " columns");
    if (!hostTime_ && !std::isnan(hostTime_s))
        throw std::invalid_argument(
            "NativeWriter::append: a host time for a file without the host_time_s column");
    appendNativeCells(buf_, time_s, hostTime_, hostTime_s, count,
                      [&](std::size_t k) { return values[k]; });
    buf_ += '\n';
    ++rows_;
    flushIfDue();
}

void NativeWriter::flushIfDue() {
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - lastFlush_).count() >= flushInterval_s_ ||
        buf_.size() >= (1u << 20))
        flush();
}

void NativeWriter::flush() {
    if (!f_) return;
    if (!buf_.empty() && std::fwrite(buf_.data(), 1, buf_.size(), f_) != buf_.size())
        throw InputError(file_, 0, std::string("write failed: ") + std::strerror(errno));
    buf_.clear();
    std::fflush(f_);
    lastFlush_ = std::chrono::steady_clock::now();
}

void NativeWriter::close() {
    if (!f_) return;
    flush();
    ::fsync(fileno(f_));
    const bool bad = std::fclose(f_) != 0;
    f_ = nullptr;
    if (bad) throw InputError(file_, 0, std::string("close failed: ") + std::strerror(errno));
}

}  // namespace pednav
