// Butterworth design by the bilinear transform with pre-warping (pns-method.md §3).
#include "pednav/core/filters.hpp"

#include <cmath>
#include <complex>
#include <stdexcept>
#include <vector>

namespace pednav {

namespace {
constexpr double kPi = 3.14159265358979323846;

/// Real coefficients of prod (1 - r_k z^-1), lowest power first.
std::vector<double> polyFromRoots(const std::vector<std::complex<double>>& roots) {
    std::vector<std::complex<double>> p{1.0};
    for (const auto& r : roots) {
        std::vector<std::complex<double>> q(p.size() + 1, 0.0);
        for (std::size_t i = 0; i < p.size(); ++i) {
            q[i] += p[i];
            q[i + 1] -= r * p[i];
        }
        p = std::move(q);
    }
    std::vector<double> out(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) out[i] = p[i].real();
    return out;
}
}  // namespace

double IirCoefficients::dcGroupDelay_samples() const {
    double sb = 0, skb = 0, sa = 0, ska = 0;
    for (int k = 0; k <= order; ++k) {
        sb += b[k];
        skb += k * b[k];
        sa += a[k];
        ska += k * a[k];
    }
    return skb / sb - ska / sa;
}

double IirCoefficients::gainAt(double frequency_hz, double rate_hz) const {
    const double w = 2.0 * kPi * frequency_hz / rate_hz;
    std::complex<double> nb = 0.0, na = 0.0;
    for (int k = 0; k <= order; ++k) {
        const std::complex<double> zk = std::polar(1.0, -w * k);
        nb += b[k] * zk;
        na += a[k] * zk;
    }
    return std::abs(nb / na);
}

IirCoefficients designButterworthLowPass(int order, double cutoff_hz, double rate_hz) {
    if (order < 1 || order > IirCoefficients::kMaxOrder)
        throw std::invalid_argument("Butterworth order must be 1..8");
    if (!(rate_hz > 0) || !(cutoff_hz > 0) || !(cutoff_hz < 0.5 * rate_hz))
        throw std::invalid_argument("Butterworth cut-off must lie in (0, rate/2)");
    const double fs2 = 2.0 * rate_hz;
    const double wc = fs2 * std::tan(kPi * cutoff_hz / rate_hz);  // pre-warped analog cut-off
    std::vector<std::complex<double>> zPoles, zZeros;
    for (int k = 0; k < order; ++k) {
        const double theta = kPi * (2.0 * k + order + 1) / (2.0 * order);
        const std::complex<double> s = wc * std::polar(1.0, theta);  // left half-plane
        zPoles.push_back((fs2 + s) / (fs2 - s));
        zZeros.push_back(-1.0);
    }
    const auto a = polyFromRoots(zPoles);
    auto b = polyFromRoots(zZeros);
    double sa = 0, sb = 0;
    for (double v : a) sa += v;
    for (double v : b) sb += v;
    IirCoefficients c;
    c.order = order;
    for (int k = 0; k <= order; ++k) {
        c.a[k] = a[k];
        c.b[k] = b[k] * sa / sb;  // unity DC gain
    }
    return c;
}

void IirFilter::resetTo(double x0) {
    const int n = c_.order;
    if (n == 0) return;
    // DF2T steady state for y = x0 (unity DC gain): z_{n-1} = (b_n - a_n) x0, z_{i-1} = (b_i - a_i)
    // x0 + z_i.
    z_[n - 1] = (c_.b[n] - c_.a[n]) * x0;
    for (int i = n - 1; i >= 1; --i) z_[i - 1] = (c_.b[i] - c_.a[i]) * x0 + z_[i];
}

SlowLowPass::SlowLowPass(double cutoff_hz, double rate_hz) {
    if (!(cutoff_hz > 0) || !(rate_hz > 0))
        throw std::invalid_argument("SlowLowPass: cut-off and rate must be positive");
    const double tau = 1.0 / (2.0 * kPi * cutoff_hz);
    const double dt = 1.0 / rate_hz;
    alphaMin_ = dt / (tau + dt);
}

void SlowLowPass::update(const double x[3]) {
    n_ += 1.0;
    const double alpha = std::max(1.0 / n_, alphaMin_);
    for (int i = 0; i < 3; ++i) y_[i] += alpha * (x[i] - y_[i]);
}

}  // namespace pednav
