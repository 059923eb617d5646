// Calibration profiles: JSON, atomic save, apply (profile.hpp, docs/formats.md §Calibration
// profile).
#include "pednav/calibration/profile.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "pednav/core/text_io.hpp"

namespace pednav::calibration {

using nlohmann::json;
using nlohmann::ordered_json;

namespace {

constexpr double kRad2Deg = 180.0 / 3.14159265358979323846;

ordered_json vec(const Eigen::Vector3d& v) {
    return ordered_json::array({v.x(), v.y(), v.z()});
}
ordered_json mat(const Eigen::Matrix3d& m) {
    ordered_json a = ordered_json::array();
    for (int i = 0; i < 3; ++i) a.push_back(ordered_json::array({m(i, 0), m(i, 1), m(i, 2)}));
    return a;
}
/// JSON has no NaN: unknown values are written as null.
ordered_json num(double v) {
    return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
}

Eigen::Vector3d readVec(const json& j, const std::string& file, const char* key) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
        throw InputError(file, 0, std::string("'") + key + "' must be an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
        if (!j[key][static_cast<std::size_t>(i)].is_number())
            throw InputError(file, 0, std::string("'") + key + "' must hold numbers");
        v[i] = j[key][static_cast<std::size_t>(i)].get<double>();
    }
    return v;
}
Eigen::Matrix3d readMat(const json& j, const std::string& file, const char* key) {
    if (!j.contains(key) || !j[key].is_array() || j[key].size() != 3)
        throw InputError(file, 0, std::string("'") + key + "' must be a 3x3 array");
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i) {
        const auto& row = j[key][static_cast<std::size_t>(i)];
        if (!row.is_array() || row.size() != 3)
            throw InputError(file, 0, std::string("'") + key + "' must be a 3x3 array");
        for (int k = 0; k < 3; ++k) {
            if (!row[static_cast<std::size_t>(k)].is_number())
                throw InputError(file, 0, std::string("'") + key + "' must hold numbers");
            m(i, k) = row[static_cast<std::size_t>(k)].get<double>();
        }
    }
    return m;
}
/// A number, or `fallback` when the key is absent or null; any other type is bad input.
double readNum(const json& j, const std::string& file, const char* key, double fallback) {
    if (!j.contains(key) || j[key].is_null()) return fallback;
    if (!j[key].is_number())
        throw InputError(file, 0, std::string("'") + key + "' must be a number");
    return j[key].get<double>();
}
std::optional<double> readOpt(const json& j, const std::string& file, const char* key) {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    return readNum(j, file, key, 0.0);
}

Profile profileFromObject(const json& j, const std::string& file);

}  // namespace

std::string utcNow() {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&t, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

Profile profileFromResult(const CalibrationResult& r, const std::string& source,
                          const std::string& unit) {
    Profile p;
    p.model = r.model;
    p.offset = r.offset_sensor;
    p.matrix = r.matrix_sensor;
    p.unit = unit;
    p.R_level_sensor = r.R_level_sensor;
    p.tilt_deg = r.tilt_deg;
    p.levelling = levellingName(r.levelling);
    p.fieldNorm = r.fieldNorm;
    p.dip_deg = r.dip_deg;
    p.residualPct = r.residualPct;
    p.swayFreeResidualPct = r.swayFreeResidualPct;
    p.coveragePct = r.coveragePct;
    p.headingError_deg = r.headingError_deg;
    p.condition = r.condition;
    p.verdict = r.verdict;
    p.reasons = r.reasons;
    p.warnings = r.warnings;
    if (r.gyroBias.valid) {
        p.gyroBias_dps = r.gyroBias.bias_rps * kRad2Deg;
        p.gyroBiasSigma_dps = r.gyroBias.sigma_rps * kRad2Deg;
    }
    p.created = utcNow();
    p.source = source;
    return p;
}

std::string profileToJson(const Profile& p) {
    ordered_json j;
    j["schema"] = p.schema;
    j["model"] = compassModelName(p.model);
    j["unit"] = p.unit;
    j["offset"] = vec(p.offset);
    j["matrix"] = mat(p.matrix);
    j["field_norm"] = num(p.fieldNorm);
    j["dip_deg"] = num(p.dip_deg);
    j["residual_pct"] = num(p.residualPct);
    j["sway_free_residual_pct"] = num(p.swayFreeResidualPct);
    j["coverage_pct"] = num(p.coveragePct);
    j["heading_error_deg"] = num(p.headingError_deg);
    j["condition"] = num(p.condition);
    j["verdict"] = verdictName(p.verdict);
    j["reasons"] = p.reasons;
    if (!p.warnings.empty()) j["warnings"] = p.warnings;
    j["gyro_bias_dps"] = p.gyroBias_dps ? num(*p.gyroBias_dps) : ordered_json(nullptr);
    j["gyro_bias_sigma_dps"] =
        p.gyroBiasSigma_dps ? num(*p.gyroBiasSigma_dps) : ordered_json(nullptr);
    j["step_k"] = p.stepK ? num(*p.stepK) : ordered_json(nullptr);
    if (p.stepKBackward) j["step_k_backward"] = num(*p.stepKBackward);
    if (p.stepKLateral) j["step_k_lateral"] = num(*p.stepKLateral);
    j["tilt_deg"] = num(p.tilt_deg);
    j["level_rotation"] = mat(p.R_level_sensor);
    if (!p.levelling.empty()) j["levelling"] = p.levelling;
    if (!p.mounting.empty()) j["mounting"] = p.mounting;
    j["created"] = p.created;
    j["source"] = p.source;
    return j.dump(2) + "\n";
}

Profile profileFromJson(const std::string& text, const std::string& file) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error& e) {
        throw InputError(file, 0, std::string("not valid JSON: ") + e.what());
    }
    if (!j.is_object()) throw InputError(file, 0, "a calibration profile must be a JSON object");
    try {
        return profileFromObject(j, file);
    } catch (const json::exception& e) {  // a key of the wrong type
        throw InputError(file, 0, std::string("malformed profile: ") + e.what());
    }
}

namespace {
Profile profileFromObject(const json& j, const std::string& file) {
    Profile p;
    const std::string schema = j.value("schema", std::string());
    if (schema.rfind("pednav-calibration/", 0) != 0)
        throw InputError(file, 0, "schema '" + schema + "' is not pednav-calibration/N");
    if (schema != kProfileSchema)
        throw InputError(
            file, 0,
            "unsupported schema '" + schema + "' (this build reads " + kProfileSchema + ")");
    p.schema = schema;
    const auto model = compassModelFromName(j.value("model", std::string()));
    if (!model)
        throw InputError(file, 0, "unknown model '" + j.value("model", std::string()) + "'");
    p.model = *model;
    p.unit = j.value("unit", std::string("uT"));
    p.offset = readVec(j, file, "offset");
    p.matrix = readMat(j, file, "matrix");
    if (j.contains("level_rotation")) p.R_level_sensor = readMat(j, file, "level_rotation");
    p.fieldNorm = readNum(j, file, "field_norm", NAN);
    p.dip_deg = readNum(j, file, "dip_deg", NAN);
    p.residualPct = readNum(j, file, "residual_pct", NAN);
    p.swayFreeResidualPct = readNum(j, file, "sway_free_residual_pct", NAN);
    p.coveragePct = readNum(j, file, "coverage_pct", NAN);
    p.headingError_deg = readNum(j, file, "heading_error_deg", NAN);
    p.condition = readNum(j, file, "condition", NAN);
    p.tilt_deg = readNum(j, file, "tilt_deg", NAN);
    p.levelling = j.value("levelling", std::string());
    if (!p.levelling.empty() && p.levelling != levellingName(Levelling::Walk) &&
        p.levelling != levellingName(Levelling::EachSample))
        throw InputError(file, 0, "levelling must be walk or each-sample");
    const auto v = verdictFromName(j.value("verdict", std::string()));
    if (!v) throw InputError(file, 0, "verdict must be good, marginal or bad");
    p.verdict = *v;
    if (j.contains("reasons") && j["reasons"].is_array())
        for (const auto& r : j["reasons"])
            if (r.is_string()) p.reasons.push_back(r.get<std::string>());
    if (j.contains("warnings") && j["warnings"].is_array())
        for (const auto& w : j["warnings"])
            if (w.is_string()) p.warnings.push_back(w.get<std::string>());
    p.gyroBias_dps = readOpt(j, file, "gyro_bias_dps");
    p.gyroBiasSigma_dps = readOpt(j, file, "gyro_bias_sigma_dps");
    p.stepK = readOpt(j, file, "step_k");
    p.stepKBackward = readOpt(j, file, "step_k_backward");
    p.stepKLateral = readOpt(j, file, "step_k_lateral");
    p.mounting = j.value("mounting", std::string());
    p.created = j.value("created", std::string());
    p.source = j.value("source", std::string());
    if (!p.matrix.allFinite() || !p.offset.allFinite() || std::abs(p.matrix.determinant()) < 1e-12)
        throw InputError(file, 0, "matrix is singular or not finite");
    return p;
}
}  // namespace

Profile loadProfile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, "cannot open calibration profile");
    std::ostringstream ss;
    ss << in.rdbuf();
    return profileFromJson(ss.str(), path);
}

SaveOutcome saveProfile(const Profile& p, const std::string& path, bool force) {
    if (!force && p.verdict == Verdict::Bad && std::filesystem::exists(path)) {
        try {
            const Profile old = loadProfile(path);
            if (old.verdict != Verdict::Bad) return SaveOutcome::KeptExisting;
        } catch (const InputError&) {
            // An unreadable file is not a usable profile: replace it.
        }
    }
    writeFileAtomically(path, profileToJson(p));
    return SaveOutcome::Written;
}

void applyProfile(const Profile& p, Recording& rec) {
    Channel* mag = rec.find(ChannelKind::MagneticField);
    if (!mag) throw std::invalid_argument("applyProfile: the recording has no magnetic field");
    if (mag->axisCount() != 3)
        throw std::invalid_argument("applyProfile: the magnetic field needs 3 axes");
    int ix[3];
    const char* names[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
        ix[k] = mag->axisIndex(names[k]);
        if (ix[k] < 0) ix[k] = k;
    }
    auto col = [&](int k) -> std::vector<double>& {
        return mag->axes[static_cast<std::size_t>(ix[k])];
    };
    for (std::size_t i = 0; i < mag->size(); ++i) {
        const Eigen::Vector3d raw(col(0)[i], col(1)[i], col(2)[i]);
        const Eigen::Vector3d c = p.matrix * (raw - p.offset);
        for (int k = 0; k < 3; ++k) col(k)[i] = c[k];
    }
    rec.meta.extra.emplace_back("mag_calibration", p.source.empty() ? p.created : p.source);
}

void applyProfile(const Profile& p, HeadingSettings& s) {
    s.magOffset = p.offset;
    s.magMatrix = p.matrix;
    if (p.fieldNorm > 0.0) s.referenceNorm = p.fieldNorm;
    if (std::isfinite(p.dip_deg)) s.referenceDip_deg = p.dip_deg;
    if (p.gyroBias_dps) s.gyroBias_dps = p.gyroBias_dps;
}

bool applyProfile(const Profile& p, StepSettings& s, bool mountingAutomatic) {
    if (p.stepK && *p.stepK > 0 && s.lengthK <= 0) {
        s.lengthK = *p.stepK;
        if (p.stepKBackward && *p.stepKBackward > 0)
            s.backwardLengthFactor = *p.stepKBackward / *p.stepK;
        if (p.stepKLateral && *p.stepKLateral > 0)
            s.lateralLengthFactor = *p.stepKLateral / *p.stepK;
    }
    if (mountingAutomatic && !p.mounting.empty()) {
        if (auto m = mountingFromName(p.mounting)) {
            s.mounting = *m;
            return true;
        }
    }
    return false;
}

bool applyProfile(const Profile& p, PipelineSettings& s, bool mountingAutomatic) {
    s.calibrationFromProfile = true;
    applyProfile(p, s.heading);
    return applyProfile(p, s.steps, mountingAutomatic);
}

std::string profileUnitMismatch(const Profile& p, const std::string& fieldUnit) {
    if (p.unit.empty() || p.unit == fieldUnit) return {};
    return "the profile is in " + p.unit + ", the magnetic field in " + fieldUnit +
           ": calibrate this unit's recordings in their own unit";
}

}  // namespace pednav::calibration
