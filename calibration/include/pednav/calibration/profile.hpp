// Calibration profiles: one JSON file per unit (issue 5, docs/formats.md §Calibration profile).
//
// Schema "pednav-calibration/1". The calibrated field is
//   calibrated = matrix · (raw − offset)
// in the sensor frame, 3×3 even for the 2-D models (there the matrix is the
// levelled 2-D correction rotated back into the sensor frame, identity on the
// vertical of the calibration walk's level frame). Profiles are written
// atomically, and a bad calibration never replaces a usable (good or marginal)
// profile unless forced.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/core/heading.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav::calibration {

inline constexpr const char* kProfileSchema = "pednav-calibration/1";

struct Profile {
    std::string schema = kProfileSchema;
    CompassModel model = CompassModel::Ellipse2DRotated;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();      ///< hard iron, sensor frame (unit)
    Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  ///< soft iron / scale
    std::string unit = "uT";                               ///< unit of offset and field_norm
    Eigen::Matrix3d R_level_sensor = Eigen::Matrix3d::Identity();  ///< levelling of the walk
    double tilt_deg = 0.0;
    /// The levelling of the fit (CalibrationResult::levelling): "walk" or "each-sample";
    /// empty in profiles written before it existed.
    std::string levelling;
    double fieldNorm = 0.0;  ///< reference norm for the disturbance tests (§10)
    double dip_deg = 0.0;    ///< reference dip (§10); NaN when unknown
    double residualPct = 0.0;
    /// CalibrationResult::swayFreeResidualPct; NaN without a 3-axis gyro (or in profiles
    /// written before it existed).
    double swayFreeResidualPct = NAN;
    double coveragePct = 0.0;
    double headingError_deg = 0.0;
    double condition = 0.0;
    Verdict verdict = Verdict::Bad;
    std::vector<std::string> reasons;
    /// CalibrationResult::warnings (an axis sign that disagrees, ...); empty in profiles
    /// written before they existed.
    std::vector<std::string> warnings;
    std::optional<double> gyroBias_dps;       ///< vertical gyro bias at the start (§12)
    std::optional<double> gyroBiasSigma_dps;  ///< its standard error
    std::optional<double> stepK;              ///< forward step-length factor (§9)
    std::optional<double> stepKBackward, stepKLateral;
    std::string mounting;  ///< e.g. "+x" when estimated, empty otherwise
    std::string created;   ///< ISO 8601 UTC
    std::string source;    ///< recording it came from
};

/// The profile of a calibration result (created = now, UTC).
Profile profileFromResult(const CalibrationResult& r, const std::string& source,
                          const std::string& unit = "uT");

std::string profileToJson(const Profile& p);
/// Parses a profile; throws InputError ("FILE: problem") for a malformed one.
Profile profileFromJson(const std::string& text, const std::string& file = "profile");
Profile loadProfile(const std::string& path);

enum class SaveOutcome { Written, KeptExisting };
/// Writes `p` to `path` atomically, unless `p` is bad, `path` holds a good or
/// marginal profile and `force` is false (then KeptExisting, nothing written).
SaveOutcome saveProfile(const Profile& p, const std::string& path, bool force);

/// Calibrates the magnetic-field channel of `rec` in place (throws
/// std::invalid_argument when there is none or it has not 3 axes).
void applyProfile(const Profile& p, Recording& rec);

/// The heading side of a profile, as every consumer applies it (CLI process,
/// review window, live view): the §14 correction (offset, matrix), the §10
/// references (field norm, dip) and the §12 initial gyro bias when stated.
void applyProfile(const Profile& p, HeadingSettings& s);
/// The walk side: the step-length factor K (§9) and the backward/lateral factors
/// when `s.lengthK` is not set already, and the mounting when
/// `mountingAutomatic` and the profile states one. True when the mounting was set.
bool applyProfile(const Profile& p, StepSettings& s, bool mountingAutomatic);
/// Both sides on a pipeline's settings (review window, live view): heading, walk, and
/// calibrationFromProfile (the recording's own field hints no longer apply). True when
/// the mounting was set.
bool applyProfile(const Profile& p, PipelineSettings& s, bool mountingAutomatic);
/// Why a profile cannot correct a field recorded in `fieldUnit` ("" when it can: same
/// unit, or the profile states none): every consumer refuses such a profile.
std::string profileUnitMismatch(const Profile& p, const std::string& fieldUnit);

/// The current UTC time as "YYYY-MM-DDThh:mm:ssZ".
std::string utcNow();

}  // namespace pednav::calibration
