// Magnetic disturbance tests (pns-method.md §10).
#include "pednav/core/disturbance.hpp"

#include <algorithm>
#include <cmath>

#include "pednav/core/fusion.hpp"

namespace pednav {

namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::size_t samplesOf(double seconds, double rate_hz) {
    return static_cast<std::size_t>(std::max(1.0, std::round(seconds * rate_hz)));
}
}  // namespace

double DisturbanceState::dip_deg() const {
    return std::asin(std::clamp(sinDip, -1.0, 1.0)) * kRadToDeg;
}

void DisturbanceDetector::MovingStd::reset() {
    std::fill(buf_.begin(), buf_.end(), 0.0);
    head_ = count_ = 0;
    sum_ = sumSq_ = 0.0;
}

void DisturbanceDetector::MovingStd::push(double x) {
    if (count_ >= buf_.size()) {
        const double old = buf_[head_];
        sum_ -= old;
        sumSq_ -= old * old;
    } else {
        ++count_;
    }
    buf_[head_] = x;
    sum_ += x;
    sumSq_ += x * x;
    if (++head_ == buf_.size()) head_ = 0;
    if (head_ == 0) {  // re-sum once per window: no drift of the running sums
        sum_ = sumSq_ = 0.0;
        for (std::size_t i = 0; i < count_; ++i) {
            sum_ += buf_[i];
            sumSq_ += buf_[i] * buf_[i];
        }
    }
}

double DisturbanceDetector::MovingStd::stddev() const {
    if (count_ < 2) return 0.0;
    const double n = static_cast<double>(count_);
    const double mean = sum_ / n;
    return std::sqrt(std::max(0.0, sumSq_ / n - mean * mean));
}

DisturbanceDetector::DisturbanceDetector(double rate_hz, const DisturbanceSettings& settings)
    : settings_(settings),
      rate_hz_(rate_hz),
      normStd_(samplesOf(settings.stdWindow_s, rate_hz)),
      hnormStd_(samplesOf(settings.stdWindow_s, rate_hz)),
      compassHist_(samplesOf(settings.rateWindow_s, rate_hz) + 1, 0.0),
      gyroHist_(compassHist_.size(), 0.0),
      avgGain_(std::min(1.0, 1.0 / (std::max(settings.averaging_s, 1e-9) * rate_hz))),
      rateWindow_s_(static_cast<double>(compassHist_.size() - 1) / rate_hz) {}

void DisturbanceDetector::reset() {
    normStd_.reset();
    hnormStd_.reset();
    std::fill(compassHist_.begin(), compassHist_.end(), 0.0);
    std::fill(gyroHist_.begin(), gyroHist_.end(), 0.0);
    rateHead_ = rateCount_ = 0;
    compassUnwrapped_ = gyroIntegrated_ = lastCompass_ = 0.0;
    haveCompass_ = false;
    normAvg_ = dipAvg_ = azAvg_ = 0.0;
    avgStarted_ = azStarted_ = false;
    flags_ = {};
    const DisturbanceState keep = state_;
    state_ = {};
    state_.referenceNorm = keep.referenceNorm;
    state_.referenceDip_deg = keep.referenceDip_deg;
    state_.hasReference = keep.hasReference;
}

void DisturbanceDetector::setReference(double norm, double dip_deg) {
    state_.referenceNorm = norm;
    state_.referenceDip_deg = dip_deg;
    state_.hasReference = norm > 0.0 && std::isfinite(norm);
    // Thresholds in the field unit, computed once.
    const double ref = norm;
    // Horizontal reference: from the reference dip when known, else the norm itself.
    const double refH = std::isfinite(dip_deg) ? ref * std::cos(dip_deg / kRadToDeg) : ref;
    normTol_ = settings_.normTolerance_pct * 0.01 * ref;
    normStdThr_ = settings_.normStdThreshold_pct * 0.01 * ref;
    hnormStdThr_ = settings_.hnormStdThreshold_pct * 0.01 * std::max(refH, 0.05 * ref);
    dipTest_ = std::isfinite(dip_deg);
    if (dipTest_) {
        const double lo = std::max(-90.0, dip_deg - settings_.dipTolerance_deg);
        const double hi = std::min(90.0, dip_deg + settings_.dipTolerance_deg);
        sinDipLow_ = lo <= -90.0 ? -2.0 : std::sin(lo / kRadToDeg);
        sinDipHigh_ = hi >= 90.0 ? 2.0 : std::sin(hi / kRadToDeg);
    }
}

void DisturbanceDetector::fieldTests(double horizontal2, double vertical) {
    const double h2 = std::max(horizontal2, 0.0);
    const double hn = std::sqrt(h2);
    const double n = std::sqrt(h2 + vertical * vertical);
    // The dip is averaged as its sine (−B_z/|B|, no trigonometry per sample); the
    // test compares it with the sines of refDip ± tolerance (asin is monotonic).
    const double sinDip = n > 0.0 ? -vertical / n : 0.0;
    if (!avgStarted_) {
        normAvg_ = n;
        dipAvg_ = sinDip;
        avgStarted_ = true;
    } else {
        normAvg_ += avgGain_ * (n - normAvg_);
        dipAvg_ += avgGain_ * (sinDip - dipAvg_);
    }
    state_.norm = normAvg_;
    state_.hnorm = hn;
    state_.sinDip = dipAvg_;
    normStd_.push(n);
    hnormStd_.push(hn);
    state_.normStd = normStd_.stddev();
    state_.hnormStd = hnormStd_.stddev();
    flags_ = {};
    if (!state_.hasReference) return;
    flags_.norm = std::abs(normAvg_ - state_.referenceNorm) > normTol_;
    flags_.normStd = state_.normStd > normStdThr_;
    flags_.hnormStd = state_.hnormStd > hnormStdThr_;
    flags_.dip = dipTest_ && (dipAvg_ < sinDipLow_ || dipAvg_ > sinDipHigh_);
}

const DisturbanceFlags& DisturbanceDetector::updateFieldOnly(const Eigen::Vector3d& b) {
    return updateFieldOnly(b.x() * b.x() + b.y() * b.y(), b.z());
}

const DisturbanceFlags& DisturbanceDetector::updateFieldOnly(double horizontal2, double vertical) {
    fieldTests(horizontal2, vertical);
    return flags_;
}

const DisturbanceFlags& DisturbanceDetector::update(const Eigen::Vector3d& b, double compass_rad,
                                                    double gyroIncrement_rad,
                                                    double azimuthDiff_rad, double gyroSigma_rad) {
    return update(b.x() * b.x() + b.y() * b.y(), b.z(), compass_rad, gyroIncrement_rad,
                  azimuthDiff_rad, gyroSigma_rad);
}

const DisturbanceFlags& DisturbanceDetector::update(double horizontal2, double vertical,
                                                    double compass_rad, double gyroIncrement_rad,
                                                    double azimuthDiff_rad, double gyroSigma_rad) {
    fieldTests(horizontal2, vertical);
    // Test 4: the threshold follows the propagated gyro azimuth error.
    const double thr =
        settings_.azimuthBase_deg / kRadToDeg + settings_.azimuthSigmaFactor * gyroSigma_rad;
    if (!azStarted_) {
        azAvg_ = azimuthDiff_rad;
        azStarted_ = true;
    } else {
        azAvg_ = wrapPi(azAvg_ + avgGain_ * wrapPi(azimuthDiff_rad - azAvg_));  // stays in (−π, π]
    }
    state_.azimuthDiff_deg = azAvg_ * kRadToDeg;
    state_.azimuthThreshold_deg = thr * kRadToDeg;
    // Test 5: mean rates over rateWindow_s from unwrapped histories.
    if (!haveCompass_) {
        compassUnwrapped_ = compass_rad;
        haveCompass_ = true;
    } else {
        compassUnwrapped_ += wrapPi(compass_rad - lastCompass_);
    }
    lastCompass_ = compass_rad;
    gyroIntegrated_ += gyroIncrement_rad;
    const std::size_t n = compassHist_.size();
    compassHist_[rateHead_] = compassUnwrapped_;
    gyroHist_[rateHead_] = gyroIntegrated_;
    if (++rateHead_ == n) rateHead_ = 0;
    if (rateCount_ < n) ++rateCount_;
    double rateDiff = 0.0;
    if (rateCount_ == n) {
        const std::size_t oldest = rateHead_;  // the slot written n-1 samples ago
        const double window_s = rateWindow_s_;
        rateDiff =
            ((compassUnwrapped_ - compassHist_[oldest]) - (gyroIntegrated_ - gyroHist_[oldest])) /
            window_s;
    }
    state_.rateDiff_dps = rateDiff * kRadToDeg;
    if (state_.hasReference) {
        flags_.azimuth = std::abs(azAvg_) > thr;
        flags_.rate =
            rateCount_ == n && std::abs(state_.rateDiff_dps) > settings_.rateThreshold_dps;
    }
    return flags_;
}

}  // namespace pednav
