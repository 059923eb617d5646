// Causal IIR filters designed in hertz for any sample rate (pns-method.md §3).
//
// The step pipeline low-passes every acceleration axis with a 3rd-order
// Butterworth at 4 Hz, designed for the actual rate by the bilinear transform
// with pre-warping of the cut-off. At 30 Hz this gives exactly the published
// coefficients b = [0.03716 0.11147 0.11147 0.03716],
// a = [1 -1.35958 0.83272 -0.17588] (golden test in tests/test_filters.cpp).
#pragma once

#include <array>
#include <cstddef>

namespace pednav {

/// Coefficients of a digital IIR filter H(z) = B(z)/A(z), a[0] == 1.
struct IirCoefficients {
    static constexpr int kMaxOrder = 8;
    int order = 0;
    std::array<double, kMaxOrder + 1> b{};  ///< numerator b[0..order]
    std::array<double, kMaxOrder + 1> a{};  ///< denominator a[0..order], a[0] = 1

    /// Low-frequency (DC) group delay in samples: sum(k b_k)/sum(b_k) - sum(k a_k)/sum(a_k).
    double dcGroupDelay_samples() const;
    /// Gain |H| at `frequency_hz` for a filter running at `rate_hz`.
    double gainAt(double frequency_hz, double rate_hz) const;
};

/// Butterworth low-pass of `order` (1..8) with cut-off `cutoff_hz` at
/// `rate_hz`, by the bilinear transform with pre-warping (analog cut-off
/// 2·fs·tan(π·fc/fs)); unity gain at DC. Throws std::invalid_argument when
/// the cut-off is not in (0, rate/2) or the order is out of range.
IirCoefficients designButterworthLowPass(int order, double cutoff_hz, double rate_hz);

/// One channel of a causal IIR filter (direct form II transposed). Holds only
/// `order` state values: bounded memory, safe to run one sample at a time.
class IirFilter {
  public:
    IirFilter() = default;
    explicit IirFilter(const IirCoefficients& c) : c_(c) { reset(); }

    /// Clears the state (output starts from 0).
    void reset() { z_.fill(0.0); }
    /// Sets the state to the steady state of a constant input `x0`, so that a
    /// signal that starts at x0 (e.g. gravity) produces no start-up transient.
    void resetTo(double x0);
    /// Filters one sample.
    double update(double x) {
        const int n = c_.order;
        const double y = c_.b[0] * x + z_[0];
        for (int i = 1; i < n; ++i) z_[i - 1] = c_.b[i] * x - c_.a[i] * y + z_[i];
        if (n > 0) z_[n - 1] = c_.b[n] * x - c_.a[n] * y;
        return n > 0 ? y : x;
    }
    const IirCoefficients& coefficients() const { return c_; }

  private:
    IirCoefficients c_;
    std::array<double, IirCoefficients::kMaxOrder> z_{};
};

/// A first-order low-pass for slow quantities such as gravity (§2: 0.1 Hz).
/// During its first time constant it returns the running mean of what it was
/// given (the "mean over a quiet period"), then it forgets exponentially, so
/// it starts without a transient and needs no look-ahead.
class SlowLowPass {
  public:
    SlowLowPass() = default;
    SlowLowPass(double cutoff_hz, double rate_hz);
    void reset() { n_ = 0; }
    /// Filters one sample of a 3-vector (in place in `state`).
    void update(const double x[3]);
    const double* value() const { return y_; }
    bool started() const { return n_ > 0; }

  private:
    double alphaMin_ = 1.0;  ///< final exponential weight dt/(tau+dt)
    double n_ = 0.0;
    double y_[3] = {0.0, 0.0, 0.0};
};

}  // namespace pednav
