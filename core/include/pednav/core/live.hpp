// Live processing of a link's samples (issue 7): the step detector and the
// heading pipeline run sample by sample on what a unit streams, and the last
// minute of their traces is kept for the live plots. Pure C++17, no Qt.
//
// The frames carry a device time that may jitter (host arrival times for the
// `raw` protocol), skip (dropped lines) or jump (a unit restarted). The
// detectors need a uniform clock (pns-method.md §3 filters), so the input is
// linearly interpolated onto a uniform grid at the processing rate: the
// device's own rate, estimated from its first samples, or
// StepSettings::processingRate_hz when that is outside the detector's range.
// Silences up to restartGap_s are bridged (and counted as gaps); a longer one,
// or a clock going backwards, ends the segment (the pending steps are decided)
// and starts a new one where the trajectory left off.
//
// Memory is bounded: the traces hold window_s seconds (trimmed in amortised
// O(1)), the steps and flag intervals those of the window; only the
// trajectories grow, by one point per step.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pednav/core/pipeline.hpp"
#include "pednav/core/protocol.hpp"

namespace pednav {

struct LiveSettings {
    double window_s = 60.0;  ///< history kept for the live plots [s] (default 60)
    /// Device-time span of the first samples from which the device's rate is estimated
    /// (median interval); processing starts after it [s] (default 1).
    double rateEstimation_s = 1.0;
    /// A device-time interval longer than this is a gap (counted), bridged by interpolation
    /// [s] (default 0.1, as StepSettings::maxGap_s).
    double gapThreshold_s = 0.1;
    /// A longer silence, or the device clock going back by more than this, ends the
    /// segment: pending steps are decided and the detectors restart [s] (default 1). A
    /// clock going back (the unit restarted) is continued: the session clock resumes one
    /// sample after the last one, so traces, steps and flags stay in time order.
    double restartGap_s = 1.0;
    /// A silence that restarts the segment but is no longer than this keeps the heading
    /// across it (HeadingEstimator::bridgeGap: azimuths and gyro bias held, the filter's
    /// uncertainty grown over the silence): a walker who went on walking has no still
    /// seconds for a new reference period. Longer silences and a clock going back start the
    /// heading again [s] (default 10; 0: never kept).
    double headingBridge_s = 10.0;
    /// Frames without a field (a magnetometer slower than the accelerometer) take the
    /// last field received this recently [s] (default 0.5; 0: none).
    double magHold_s = ChannelHold::kDefaultHold_s;
    /// Steps, heading, mounting and calibration (PipelineSettings::mountingFromRecording
    /// and useRecordingHints do not apply: there is no recording).
    PipelineSettings pipeline;
};

/// Counters of the live processing (status bar).
struct LiveStats {
    std::uint64_t samplesIn = 0;   ///< samples pushed
    std::uint64_t processed = 0;   ///< grid samples run through the detectors
    std::uint64_t rejected = 0;    ///< no finite time or acceleration
    std::uint64_t outOfOrder = 0;  ///< device time not after the previous one (dropped)
    /// Intervals longer than gapThreshold_s, the silences that restarted the processing
    /// included (a clock going back counts in restarts only).
    std::uint64_t gaps = 0;
    std::uint64_t restarts = 0;  ///< segments ended by a silence or a clock jump
    double deviceRate_hz = 0.0;  ///< estimated from the first samples (0: not yet)
    double processingRate_hz = 0.0;
    double lastDeviceTime_s = 0.0;  ///< session clock (device clock, continued across restarts)
};

/// The rolling traces: one row per processed grid sample, oldest first, the
/// last LiveSettings::window_s seconds. Columns as in ProcessResult.
struct LiveTraces {
    std::vector<double> time_s;          ///< grid time (session clock: the device's, continued)
    std::vector<double> filteredTime_s;  ///< time_s − filter delay (the step clock)
    std::vector<double> frontal_ms2, lateral_ms2, vertical_ms2;  ///< filtered, walking frame
    std::vector<double> magNorm;  ///< averaged field norm as test 1 sees it (NaN: no field)
    /// Azimuths [°], unwrapped and continuous within a segment and across a silence that
    /// kept the heading (LiveSettings::headingBridge_s) (display modulo 360); the
    /// compass and gyro traces stay within 180° of the fused one (a 360° step when they
    /// drift further). NaN before the reference period ends or without the source.
    std::vector<double> fused_deg, compass_deg, gyro_deg;
    std::size_t size() const { return time_s.size(); }
};

class LiveProcessor {
  public:
    /// Throws std::invalid_argument for invalid step settings or window.
    explicit LiveProcessor(const LiveSettings& settings = {});
    ~LiveProcessor();
    LiveProcessor(LiveProcessor&&) noexcept;
    LiveProcessor& operator=(LiveProcessor&&) noexcept;

    /// Forgets everything (new session, new settings take effect).
    void reset();
    void setSettings(const LiveSettings& settings);  ///< and reset()
    const LiveSettings& settings() const;

    void push(const LinkSample& s);
    void push(const std::vector<LinkSample>& batch);
    /// End of the stream: decides the pending steps and ends the segment (a later push
    /// starts a new one where the trajectory left off).
    void flush();

    const LiveTraces& traces() const;
    /// Final steps whose end lies in the window, in time order.
    const std::vector<Step>& steps() const;
    /// Every step of the session, with its pose (direction and position per source).
    const std::vector<StepPose>& poses() const;
    /// Step counts per StepType over the session, and the distance walked [m].
    const std::array<std::size_t, 5>& stepCounts() const;
    double distance_m() const;
    /// Trajectories, origin first then one point per step: fused, compass, gyro.
    const std::array<TrackXY, kAzimuthSources>& trajectories() const;
    /// Raised intervals of each test and of the overall "disturbed" output that
    /// overlap the window; a still raised one ends at the last processed time.
    std::vector<FlagInterval> flagIntervals() const;
    std::vector<FlagInterval> disturbedIntervals() const;
    /// Device-time intervals without samples that overlap the window: "gap" (bridged by
    /// interpolation), "restart" (a silence that ended the segment) or "restart_heading_kept"
    /// (one that kept the heading: LiveSettings::headingBridge_s).
    const std::vector<TimeInterval>& gaps() const;
    bool hasCompass() const;  ///< the stream carries a 3-axis field
    bool hasGyro() const;
    double referenceNorm() const;  ///< field unit; 0 until the reference period ends
    double filterDelay_s() const;
    /// The detectors' internal states (GUI), valid once processing has started.
    const StepDetectorState* stepState() const;
    const HeadingSample* headingSample() const;
    /// The heading's reference period (docs/heading.md), null without heading.
    const HeadingReference* headingReference() const;
    const LiveStats& stats() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> d_;
};

}  // namespace pednav
