// Shared helpers of the text importers (import_*.cpp; docs/formats.md §Bad input).
// Private to pednav_core. Pure C++17, no Qt.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "pednav/core/recording.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav::detail {

/// Source-format names (Metadata::sourceFormat, `source_format` of native files) of the
/// importers whose ground-truth steps are foot contacts (TruthStepEvent::Contact).
inline constexpr const char* kXsensFormat = "xsens";
inline constexpr const char* kOxfordFolderFormat = "oxford-folder";
inline constexpr const char* kOxfordValidationFormat = "oxford-validation";
/// The sunsided/sensor-fusion folders (MPU6050 + HMC5883L, one CSV per sensor), read through
/// the built-in copy of samples/mappings/sunsided-set2.json (docs/formats.md).
inline constexpr const char* kSunsidedFolderFormat = "sunsided-folder";
inline constexpr const char* kSunsidedAccelerometerFile = "mpu6050_accelerometer.csv";
inline constexpr const char* kSunsidedCompassFile = "hmc5883l_compass.csv";
inline constexpr const char* kSunsidedGyroscopeFile = "mpu6050_gyroscope.csv";  ///< optional
/// A folder holding the sunsided accelerometer and compass files.
bool isSunsidedFolder(const std::string& folder);
/// A native file converted from one of those (read before `truth_step_event` existed).
inline bool truthStepsAreContacts(const std::string& sourceFormat) {
    return sourceFormat == kXsensFormat || sourceFormat == kOxfordFolderFormat ||
           sourceFormat == kOxfordValidationFormat;
}

/// Why `field` is not a usable number: "NaN or Inf in a number field", "empty number field"
/// or "text in a number field".
const char* badFieldKind(std::string_view field);

/// Counts the data lines of one file and its unusable ones (docs/formats.md §Bad input): a bad
/// line is skipped and counted in a WarningCounter; check() throws InputError when the file has
/// no usable line or more than half of its data lines are bad.
class LineStats {
  public:
    LineStats(std::string file, WarningCounter& warnings)
        : file_(std::move(file)), warnings_(warnings) {}

    void good() { ++good_; }
    /// A data line that is skipped. `kind` becomes "truncated last line" when `reader` says the
    /// line had no terminator (the file was cut short).
    void bad(const LineReader& reader, const std::string& kind);
    /// A counted warning that does not make the line unusable (e.g. a dropped duplicate time).
    void note(const std::string& kind, std::size_t line) { warnings_.add(kind, file_, line); }

    std::size_t goodLines() const { return good_; }
    std::size_t badLines() const { return bad_; }
    const std::string& file() const { return file_; }

    /// Throws InputError when nothing usable was read or bad lines are more than half.
    /// `lastLine` is the reader's last line number (0: the file was empty).
    void check(std::size_t lastLine) const;

  private:
    std::string file_;
    WarningCounter& warnings_;
    std::size_t good_ = 0, bad_ = 0, firstBad_ = 0;
    std::string firstKind_;
};

/// The warning for samples dropped because their time had jumped ahead (timeOutliersBefore).
inline constexpr const char* kTimeJumpedAhead =
    "time goes back below the 1-3 samples just before this line, which had jumped ahead "
    "(those dropped)";

/// Removes the last k samples of `t` and of its parallel columns: each group is a container of
/// std::vector<double>; a column that is not as long as `t` (an axis not read) is left alone.
template <class... Groups>
void dropLastSamples(std::vector<double>& t, std::size_t k, Groups&... groups) {
    auto drop = [&](auto& group) {
        for (auto& c : group)
            if (c.size() == t.size()) c.resize(c.size() - k);
    };
    (drop(groups), ...);
    t.resize(t.size() - k);
}

/// dropNonIncreasing as an importer reads: appends nothing itself, but says whether a sample at
/// time `tNew` may be appended to `t` (and the parallel `columns`, each a std::vector<double>).
/// A time not after the last one is noted as `nonIncreasing` on `line` and refused, unless the
/// last few samples had jumped ahead (timeOutliersBefore): those are removed from `t` and
/// `columns`, noted as kTimeJumpedAhead, and the sample is accepted. `lastRefused` (NaN at
/// first) keeps the time of a refused sample while nothing has been accepted since: the
/// neighbour that tells a jumped first sample.
template <class Columns>
bool acceptTime(std::vector<double>& t, Columns& columns, double tNew, LineStats& stats,
                std::size_t line, const char* nonIncreasing, double& lastRefused) {
    if (t.empty() || tNew > t.back()) {
        lastRefused = std::numeric_limits<double>::quiet_NaN();
        return true;
    }
    const std::size_t k = timeOutliersBefore(t, t.size(), tNew, lastRefused);
    if (k == 0) {
        stats.note(nonIncreasing, line);
        lastRefused = tNew;
        return false;
    }
    dropLastSamples(t, k, columns);
    stats.note(kTimeJumpedAhead, line);
    lastRefused = std::numeric_limits<double>::quiet_NaN();
    return true;
}

/// Progress callback for one part [from, to] of a multi-file import.
ProgressFn subProgress(const ProgressFn& progress, double from, double to);

/// Reads a small text file (a JSON sidecar or mapping) through LineReader, joining lines
/// with '\n'. Throws InputError when it exceeds `maxBytes`.
std::string readSmallFile(const std::string& path, std::size_t maxBytes = 16u << 20);

/// Parses JSON, accepting the non-standard literals NaN, Infinity and -Infinity (written by
/// Python's json module) as null. Throws InputError(file, line, ...) on a syntax error.
nlohmann::json parseJsonLenient(const std::string& text, const std::string& file);

/// One sensor stream on its own time base, to be put onto another one.
struct Series {
    std::string name;  ///< for messages, e.g. "GYRO" or "gyro"
    std::string file;  ///< for messages
    std::vector<double> t;
    std::vector<std::vector<double>> axes;
};

/// Linearly interpolates (t, v) (t strictly increasing, at least one sample) at the sorted
/// times `dst`. Times outside [t.front(), t.back()] take the nearest value. Returns how many
/// `dst` times were outside.
std::size_t interpolateOnto(const std::vector<double>& t, const std::vector<double>& v,
                            const std::vector<double>& dst, std::vector<double>& out);

/// Interpolates every axis of `s` onto `dst` (docs/formats.md §Interpolation). Times of `dst`
/// outside the span of `s` take its nearest value; one warning is appended to `warnings` when
/// some lie more than `maxGap_s` outside, and one when `s` has gaps longer than `maxGap_s`
/// within the span of `dst` (interpolated linearly across anyway).
std::vector<std::vector<double>> resampleSeries(const Series& s, const std::vector<double>& dst,
                                                double maxGap_s,
                                                std::vector<std::string>& warnings);

/// Shortest "%.6g"-style text of a number, for messages.
std::string formatNumber(double v);

}  // namespace pednav::detail
