// The in-memory recording model (issue 2). Pure C++17, no Qt.
//
// A recording is a time vector in seconds on the source's own clock (no offset
// removed) and named channels with units, stored columnar: one contiguous
// std::vector<double> per axis of each channel, all of the same length as the
// time vector. Acceleration is required; the other channels are optional.
#pragma once

#include <cstddef>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace pednav {

/// What a channel measures. Units are fixed per kind once imported, except the
/// magnetic field, which keeps the source's unit when it is not convertible to µT.
enum class ChannelKind {
    Acceleration,   ///< m/s², specific force including gravity, 3 axes
    AngularRate,    ///< rad/s, 1 axis (vertical gyro) or 3 axes
    MagneticField,  ///< µT, or the source's normalised unit (e.g. "xsens_norm", "gauss"->µT)
    Pressure,       ///< hPa, 1 axis
};

const char* channelKindName(ChannelKind kind);  ///< "acc", "gyro", "mag", "pressure"
std::optional<ChannelKind> channelKindFromName(const std::string& name);
const char* canonicalUnit(ChannelKind kind);  ///< "m/s^2", "rad/s", "uT", "hPa"

/// One named channel: `axes.size()` components, each a contiguous column.
struct Channel {
    ChannelKind kind = ChannelKind::Acceleration;
    std::string name;                    ///< e.g. "acc", "gyro", "mag", "pressure"
    std::string unit;                    ///< e.g. "m/s^2", "rad/s", "uT", "hPa"
    std::vector<std::string> axisNames;  ///< e.g. {"x","y","z"}; {"z"} for a vertical gyro
    std::vector<std::vector<double>> axes;

    std::size_t axisCount() const { return axes.size(); }
    std::size_t size() const { return axes.empty() ? 0 : axes.front().size(); }
    /// Index of the axis named `axis` ("x", "y", "z"), or -1.
    int axisIndex(const std::string& axis) const;
};

/// Which signed sensor axis points forward (walking-frame x), or automatic.
enum class Mounting { Auto, PlusX, MinusX, PlusY, MinusY, PlusZ, MinusZ };
const char* mountingName(Mounting m);  ///< "auto", "+x", "-x", ...
std::optional<Mounting> mountingFromName(const std::string& name);

struct Metadata {
    std::string sourceFormat;     ///< "pednav", "oxford-folder", "oxford-validation", "xsens",
                                  ///< "getsensordata", "generic-csv", "simulator"
    std::string sourcePath;       ///< file or folder it came from
    std::string device;           ///< free text, e.g. "BMI160 accelerometer"
    double nominalRate_hz = 0.0;  ///< 0 when the source does not state one
    Mounting mounting = Mounting::Auto;
    std::optional<double> subjectHeight_m;
    std::vector<std::pair<std::string, std::string>>
        extra;  ///< other key: value pairs, kept in order
};

enum class StepType { Forward, Backward, Left, Right, Unknown };
const char* stepTypeName(StepType t);  ///< "forward", "backward", "left", "right", "unknown"
std::optional<StepType> stepTypeFromName(const std::string& name);

struct TruthStep {
    double time_s = 0.0;
    StepType type = StepType::Unknown;
};

/// A ground-truth position: local east/north in metres, or WGS84 latitude/longitude.
struct TruthPosition {
    double time_s = 0.0;
    bool geodetic = false;  ///< true: lat/lon valid; false: east/north valid
    double east_m = 0.0, north_m = 0.0;
    double latitude_deg = 0.0, longitude_deg = 0.0;
    std::string label;  ///< landmark id, floor, ... (may be empty)
};

struct TruthAzimuth {
    double time_s = 0.0;
    double azimuth_deg = 0.0;  ///< clockwise from north
};

struct TimeInterval {
    double start_s = 0.0;
    double end_s = 0.0;
    std::string label;  ///< e.g. "trial", "u-turn", "disturbance"
};

/// Another algorithm's step count stored in the source (e.g. the Oxford
/// algorithm or the phone's hardware counter in the Oxford validation files).
struct ReferenceSteps {
    std::string name;  ///< e.g. "oxford_algo", "phone_hw"
    std::vector<double> times_s;
};

/// What a true step's time marks.
enum class TruthStepEvent {
    Start,   ///< the start of the step (the simulator; native files unless they say otherwise)
    Contact  ///< the foot contact that ends it: a heel strike (IPOL), a foot switch (Oxford)
};
const char* truthStepEventName(TruthStepEvent e);  ///< "start", "contact"
std::optional<TruthStepEvent> truthStepEventFromName(const std::string& name);

struct GroundTruth {
    std::vector<TruthStep> steps;
    TruthStepEvent stepEvent = TruthStepEvent::Start;  ///< what steps[i].time_s marks
    std::vector<TruthPosition> positions;
    std::vector<TruthAzimuth> azimuths;
    std::vector<TimeInterval> trials;        ///< trial boundaries
    std::vector<TimeInterval> turns;         ///< e.g. IPOL U-turn boundaries
    std::vector<TimeInterval> disturbances;  ///< known magnetic disturbances (simulator)
    std::vector<ReferenceSteps> references;

    bool empty() const {
        return steps.empty() && positions.empty() && azimuths.empty() && trials.empty() &&
               turns.empty() && disturbances.empty() && references.empty();
    }
};

class Recording {
  public:
    std::vector<double> time_s;  ///< strictly increasing after import
    /// Optional: host arrival time of each sample's frame [s, steady clock of the recorder, any
    /// origin] (live recordings, native column `host_time_s`; docs/formats.md). Empty when
    /// absent, else the same length as time_s, row for row. Never used as the time base; not
    /// required to increase (frames of one chunk share their arrival time). Functions that drop
    /// or reorder rows keep it aligned; resample() drops it.
    std::vector<double> hostTime_s;
    std::vector<Channel> channels;
    Metadata meta;
    GroundTruth truth;
    std::vector<std::string> warnings;  ///< counted, non-fatal import problems ("FILE:LINE: ...")

    std::size_t size() const { return time_s.size(); }
    bool hasHostTime() const { return !hostTime_s.empty(); }
    double duration_s() const { return time_s.size() < 2 ? 0.0 : time_s.back() - time_s.front(); }
    /// Mean rate over the whole recording (samples-1)/duration, 0 when undefined.
    double meanRate_hz() const;

    const Channel* find(ChannelKind kind) const;
    Channel* find(ChannelKind kind);
    bool has(ChannelKind kind) const { return find(kind) != nullptr; }
    /// Adds (or replaces) a channel of `kind` with `axisNames`, all columns sized like time_s.
    Channel& addChannel(ChannelKind kind, const std::string& unit,
                        const std::vector<std::string>& axisNames);

    /// The angular-rate channel as the pipelines read it (§11): all three axes, or a single
    /// gyro taken as about sensor z.
    struct GyroLayout {
        const Channel* channel = nullptr;
        int axes = 0;           ///< 3, 1 (single gyro: channel->axes[zAxis]) or 0 (none)
        std::size_t zAxis = 0;  ///< the single gyro's column ("z" when named so, else the first)
    };
    GyroLayout gyroLayout() const;

    /// Throws std::runtime_error when the recording is inconsistent: no
    /// acceleration, columns (or a non-empty hostTime_s) of the wrong length,
    /// non-increasing time.
    void validate() const;
};

/// Time stamps that jumped ahead (a corrupted digit, a clock glitch), so that the samples
/// after them would all look non-increasing. `t[0..end)` are the accepted, increasing times
/// and `tNext` is a time that is not after `t[end - 1]`. Returns the number k of last accepted
/// samples to drop instead of tNext: those at or after tNext, when there are at most
/// kMaxTimeOutliers of them and they lie more than kTimeOutlierRatio × (tNext − the sample
/// before them) ahead of tNext. When nothing was accepted before them, a neighbour of tNext
/// in the stream decides instead: `tNeighbour`, the time of the sample after tNext (a reader
/// that can look ahead) or of a sample refused just before it (one that cannot), below the
/// jumped ones; they must lie more than kTimeOutlierRatio × |tNext − tNeighbour| ahead of
/// tNext. NaN: no neighbour, no decision. 0: tNext is the sample out of order (a repeated
/// or backward time stamp).
std::size_t timeOutliersBefore(const std::vector<double>& t, std::size_t end, double tNext,
                               double tNeighbour = std::numeric_limits<double>::quiet_NaN());
inline constexpr std::size_t kMaxTimeOutliers = 3;
inline constexpr double kTimeOutlierRatio = 10.0;

/// Removes the samples whose timestamp is not strictly greater than the last
/// kept one (all channels and hostTime_s together), except that a few kept samples that had
/// jumped ahead are dropped instead (timeOutliersBefore). Returns how many were dropped.
/// Throws std::invalid_argument when a non-empty hostTime_s is not the size of time_s.
std::size_t dropNonIncreasing(Recording& rec);

}  // namespace pednav
