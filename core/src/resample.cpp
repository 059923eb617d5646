#include "pednav/core/resample.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pednav {

std::vector<Gap> findGaps(const std::vector<double>& time_s, double maxGap_s) {
    std::vector<Gap> gaps;
    for (std::size_t i = 1; i < time_s.size(); ++i)
        if (time_s[i] - time_s[i - 1] > maxGap_s) gaps.push_back({time_s[i - 1], time_s[i]});
    return gaps;
}

bool isUniformTimeBase(const std::vector<double>& t, double tolerance, double minRate_hz,
                       double maxRate_hz) {
    if (t.size() < 2) return false;
    const double span = t.back() - t.front();
    if (!(span > 0)) return false;
    const double rate = static_cast<double>(t.size() - 1) / span;
    // The range with the same relative tolerance: a 25 Hz unit's mean rate can come out as
    // 24.999999999999996 Hz from its time stamps.
    if (rate < minRate_hz * (1.0 - tolerance) || rate > maxRate_hz * (1.0 + tolerance))
        return false;
    for (std::size_t i = 1; i < t.size(); ++i)
        if (!(std::abs((t[i] - t[i - 1]) * rate - 1.0) < tolerance)) return false;
    return true;
}

ResampleResult resample(const Recording& sourceIn, const ResampleSettings& settings) {
    if (!(settings.rate_hz > 0)) throw std::invalid_argument("resample: rate_hz must be positive");
    if (!(settings.maxGap_s > 0))
        throw std::invalid_argument("resample: maxGap_s must be positive");
    if (!(settings.maxFill_s > 0))
        throw std::invalid_argument("resample: maxFill_s must be positive");
    ResampleResult result;
    const Recording* src = &sourceIn;
    Recording cleaned;
    for (std::size_t i = 1; i < sourceIn.time_s.size(); ++i) {
        if (!(sourceIn.time_s[i] > sourceIn.time_s[i - 1])) {
            cleaned = sourceIn;
            result.droppedNonIncreasing = dropNonIncreasing(cleaned);
            src = &cleaned;
            break;
        }
    }
    const Recording& source = *src;
    if (source.size() < 2) throw std::invalid_argument("resample: need at least two samples");

    // The widest gap is not filled beyond maxFill_s.
    result.gaps = findGaps(source.time_s, settings.maxGap_s);
    const Gap* widest = nullptr;
    for (const Gap& g : result.gaps)
        if (!widest || g.end_s - g.start_s > widest->end_s - widest->start_s) widest = &g;
    if (widest && widest->end_s - widest->start_s > settings.maxFill_s) {
        const auto after = static_cast<std::size_t>(
            std::lower_bound(source.time_s.begin(), source.time_s.end(), widest->end_s) -
            source.time_s.begin());  // the sample after the gap, counting from 0
        std::ostringstream m;
        m.precision(10);
        m << "the time jumps by " << widest->end_s - widest->start_s << " s from sample " << after
          << " to sample " << after + 1
          << " (counting from 1 in time order; t = " << widest->start_s << " s to " << widest->end_s
          << " s), longer than a recording may pause (" << settings.maxFill_s
          << " s): split the recording there or fix its time column";
        throw std::invalid_argument(m.str());
    }

    const double dt = 1.0 / settings.rate_hz;
    const double t0 = source.time_s.front();
    const double t1 = source.time_s.back();
    // Many shorter gaps can add up too (a time column in ms read as s: 10 s per sample). More
    // than 100 output samples per source sample beyond maxFill_s at the rate: refused.
    const double nOut = std::floor((t1 - t0) * settings.rate_hz + 1e-9) + 1.0;
    const double nMax =
        100.0 * static_cast<double>(source.size()) + settings.rate_hz * settings.maxFill_s;
    if (!(nOut <= nMax)) {
        std::ostringstream m;
        m.precision(10);
        m << source.size() << " samples span " << t1 - t0 << " s, " << nOut << " samples at "
          << settings.rate_hz
          << " Hz: not a continuous recording (is its time column in the stated unit?)";
        throw std::invalid_argument(m.str());
    }
    const auto n = static_cast<std::size_t>(nOut);

    Recording& out = result.recording;
    out.meta = source.meta;
    out.meta.nominalRate_hz = settings.rate_hz;
    out.truth = source.truth;
    out.warnings = source.warnings;
    out.time_s.resize(n);
    for (std::size_t k = 0; k < n; ++k) out.time_s[k] = t0 + static_cast<double>(k) * dt;
    for (const auto& ch : source.channels) {
        Channel c;
        c.kind = ch.kind;
        c.name = ch.name;
        c.unit = ch.unit;
        c.axisNames = ch.axisNames;
        c.axes.assign(ch.axes.size(), std::vector<double>(n));
        out.channels.push_back(std::move(c));
    }
    result.inGap.assign(n, 0);

    // One forward sweep: j is the source interval [j, j+1] containing t_k.
    const auto& ts = source.time_s;
    std::size_t j = 0;
    for (std::size_t k = 0; k < n; ++k) {
        const double t = out.time_s[k];
        while (j + 2 < ts.size() && ts[j + 1] <= t) ++j;
        const double ta = ts[j], tb = ts[j + 1];
        const bool gap = (tb - ta) > settings.maxGap_s;
        double w = (t - ta) / (tb - ta);
        if (w < 0) w = 0;
        if (w > 1) w = 1;
        if (gap) {
            // Hold the last value before the gap; the sample at tb itself is real.
            if (t < tb) {
                w = 0;
                result.inGap[k] = (t > ta) ? 1 : 0;
            }
        }
        for (std::size_t c = 0; c < source.channels.size(); ++c) {
            const auto& sa = source.channels[c].axes;
            auto& oa = out.channels[c].axes;
            for (std::size_t a = 0; a < sa.size(); ++a)
                oa[a][k] = sa[a][j] + w * (sa[a][j + 1] - sa[a][j]);
        }
    }
    return result;
}

}  // namespace pednav
