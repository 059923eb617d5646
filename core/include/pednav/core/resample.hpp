// Resampling irregular, gappy input to a uniform processing rate (issue 2).
//
// Phones deliver 100-405 Hz irregularly and XSens drops packets. The resampler
// puts every channel on the grid t_k = t_0 + k / rate_hz by linear
// interpolation between the two neighbouring source samples. Where the source
// has a gap longer than `maxGap_s`, the output samples inside it are not
// invented silently: each is marked in `inGap`, the gap is listed in `gaps`,
// and its values are held from the last sample before the gap (a flat, visibly
// artificial segment) so that causal filters downstream stay finite.
#pragma once

#include <cstdint>
#include <vector>

#include "pednav/core/recording.hpp"

namespace pednav {

struct ResampleSettings {
    double rate_hz = 100.0;  ///< output rate [Hz] (default 100 Hz)
    double maxGap_s = 0.1;   ///< source intervals longer than this are gaps [s] (default 0.1 s)
    /// A gap longer than this is not filled: resample() throws std::invalid_argument naming it
    /// (a time column with a jump of days would otherwise fill memory) [s] (default 1 h)
    double maxFill_s = 3600.0;
};

struct Gap {
    double start_s = 0.0;  ///< time of the last source sample before the gap
    double end_s = 0.0;    ///< time of the first source sample after it
};

struct ResampleResult {
    /// Uniform; meta.nominalRate_hz = rate_hz; truth copied. The source's hostTime_s (host
    /// arrival times of live recordings) is not carried over: the result's is empty.
    Recording recording;
    std::vector<Gap> gaps;                 ///< source gaps longer than maxGap_s
    std::vector<std::uint8_t> inGap;       ///< per output sample: 1 inside a gap
    std::size_t droppedNonIncreasing = 0;  ///< source samples dropped before resampling
};

/// Lists the intervals of `time_s` longer than `maxGap_s`.
std::vector<Gap> findGaps(const std::vector<double>& time_s, double maxGap_s);

/// Whether a time base can be processed as it is: its mean rate lies in
/// [minRate_hz, maxRate_hz] and every interval is within `tolerance` (relative)
/// of the mean one (the rate range is widened by the same relative tolerance, so a
/// 25 Hz time base whose stamps give 24.9999 Hz is uniform). The step and heading pipelines
/// resample otherwise; they all use this one rule, so they see the same samples.
bool isUniformTimeBase(const std::vector<double>& time_s, double tolerance = 0.01,
                       double minRate_hz = 25.0, double maxRate_hz = 400.0);

/// Resamples `source` (throws std::invalid_argument for rate_hz <= 0 or fewer
/// than two samples).
ResampleResult resample(const Recording& source, const ResampleSettings& settings = {});

}  // namespace pednav
