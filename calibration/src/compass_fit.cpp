// Compass model fits: algebraic start, trimmed, then robust Levenberg-Marquardt
// on the geometric residual (pns-method.md §14; compass_fit.hpp).
#include "pednav/calibration/compass_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace pednav::calibration {

const char* compassModelName(CompassModel model) {
    switch (model) {
        case CompassModel::Ellipse2D:
            return "ellipse2d";
        case CompassModel::Ellipse2DRotated:
            return "ellipse2d-rotated";
        case CompassModel::Ellipsoid:
            return "ellipsoid";
        case CompassModel::Sphere:
            return "sphere";
    }
    return "?";
}

std::optional<CompassModel> compassModelFromName(const std::string& name) {
    for (auto m : {CompassModel::Ellipse2D, CompassModel::Ellipse2DRotated, CompassModel::Ellipsoid,
                   CompassModel::Sphere})
        if (name == compassModelName(m)) return m;
    return std::nullopt;
}

namespace {

/// How the matrix W is parameterised.
enum class WForm { Scalar, Diagonal, Symmetric };

template <int D>
struct Params {
    using Vec = Eigen::Matrix<double, D, 1>;
    using Mat = Eigen::Matrix<double, D, D>;
    Vec o = Vec::Zero();
    Mat W = Mat::Identity();
};

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
}

/// Robust sigma of `r`: 1.4826 · median absolute deviation from the median.
double robustSigma(const std::vector<double>& r, double floor) {
    const double med = median(r);
    std::vector<double> dev(r.size());
    for (std::size_t i = 0; i < r.size(); ++i) dev[i] = std::abs(r[i] - med);
    return std::max(1.4826 * median(dev), floor);
}

template <int D>
int paramCount(WForm form) {
    switch (form) {
        case WForm::Scalar:
            return D + 1;
        case WForm::Diagonal:
            return 2 * D;
        case WForm::Symmetric:
            return D + D * (D + 1) / 2;
    }
    return 0;
}

template <int D>
Eigen::VectorXd pack(const Params<D>& p, WForm form) {
    Eigen::VectorXd x(paramCount<D>(form));
    for (int i = 0; i < D; ++i) x[i] = p.o[i];
    int k = D;
    if (form == WForm::Scalar) {
        x[k] = p.W.trace() / D;
    } else if (form == WForm::Diagonal) {
        for (int i = 0; i < D; ++i) x[k++] = p.W(i, i);
    } else {
        for (int i = 0; i < D; ++i)
            for (int j = i; j < D; ++j) x[k++] = 0.5 * (p.W(i, j) + p.W(j, i));
    }
    return x;
}

template <int D>
Params<D> unpack(const Eigen::VectorXd& x, WForm form) {
    Params<D> p;
    for (int i = 0; i < D; ++i) p.o[i] = x[i];
    int k = D;
    p.W.setZero();
    if (form == WForm::Scalar) {
        p.W.diagonal().setConstant(x[k]);
    } else if (form == WForm::Diagonal) {
        for (int i = 0; i < D; ++i) p.W(i, i) = x[k++];
    } else {
        for (int i = 0; i < D; ++i)
            for (int j = i; j < D; ++j) p.W(i, j) = p.W(j, i) = x[k++];
    }
    return p;
}

/// Residuals r_i = |W(m_i − o)| − 1 and, when J is given, their Jacobian.
template <int D>
void residuals(const std::vector<Eigen::Matrix<double, D, 1>>& m, const Params<D>& p, WForm form,
               Eigen::VectorXd& r, Eigen::MatrixXd* J) {
    const int n = static_cast<int>(m.size());
    r.resize(n);
    if (J) J->resize(n, paramCount<D>(form));
    for (int i = 0; i < n; ++i) {
        const Eigen::Matrix<double, D, 1> d = m[static_cast<std::size_t>(i)] - p.o;
        const Eigen::Matrix<double, D, 1> u = p.W * d;
        const double nu = std::max(u.norm(), 1e-12);
        r[i] = nu - 1.0;
        if (!J) continue;
        const Eigen::Matrix<double, 1, D> dro = -(u.transpose() * p.W) / nu;
        for (int j = 0; j < D; ++j) (*J)(i, j) = dro[j];
        int k = D;
        if (form == WForm::Scalar) {
            (*J)(i, k) = u.dot(d) / nu;
        } else if (form == WForm::Diagonal) {
            for (int j = 0; j < D; ++j) (*J)(i, k++) = u[j] * d[j] / nu;
        } else {
            for (int a = 0; a < D; ++a)
                for (int b = a; b < D; ++b)
                    (*J)(i, k++) = (a == b ? u[a] * d[a] : u[a] * d[b] + u[b] * d[a]) / nu;
        }
    }
}

/// Weighted Levenberg-Marquardt with fixed weights. Returns the iterations used.
template <int D>
int levenbergMarquardt(const std::vector<Eigen::Matrix<double, D, 1>>& m, const Eigen::VectorXd& w,
                       WForm form, Params<D>& p, int maxIter) {
    Eigen::VectorXd x = pack(p, form);
    Eigen::VectorXd r;
    Eigen::MatrixXd J;
    residuals(m, unpack<D>(x, form), form, r, &J);
    double cost = (w.array() * r.array().square()).sum();
    double lambda = 1e-3;
    int it = 0;
    for (; it < maxIter; ++it) {
        const Eigen::MatrixXd JtW = J.transpose() * w.asDiagonal();
        const Eigen::MatrixXd H = JtW * J;
        const Eigen::VectorXd g = JtW * r;
        bool improved = false;
        for (int tries = 0; tries < 12; ++tries) {
            Eigen::MatrixXd A = H;
            A.diagonal() += lambda * H.diagonal().cwiseMax(1e-12);
            const Eigen::VectorXd step = A.ldlt().solve(-g);
            if (!step.allFinite()) {
                lambda *= 10;
                continue;
            }
            const Eigen::VectorXd xn = x + step;
            Eigen::VectorXd rn;
            residuals(m, unpack<D>(xn, form), form, rn, nullptr);
            const double cn = (w.array() * rn.array().square()).sum();
            if (std::isfinite(cn) && cn < cost) {
                const double rel = (cost - cn) / std::max(cost, 1e-300);
                x = xn;
                cost = cn;
                lambda = std::max(lambda / 3.0, 1e-12);
                improved = true;
                if (rel < 1e-12 || step.norm() < 1e-12 * (1.0 + x.norm())) {
                    p = unpack<D>(x, form);
                    return it + 1;
                }
                break;
            }
            lambda *= 10;
        }
        if (!improved) break;
        residuals(m, unpack<D>(x, form), form, r, &J);
    }
    p = unpack<D>(x, form);
    return it;
}

/// Symmetric square root of a symmetric positive-definite matrix; false if not SPD.
template <int D>
bool spdSqrt(const Eigen::Matrix<double, D, D>& M, Eigen::Matrix<double, D, D>& S) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> es(0.5 * (M + M.transpose()));
    if (es.info() != Eigen::Success) return false;
    const auto ev = es.eigenvalues();
    if (ev.minCoeff() <= 0 || !ev.allFinite()) return false;
    S = es.eigenvectors() * ev.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose();
    return true;
}

/// Algebraic conic / quadric fit on the samples with keep[i] true, in
/// normalised coordinates (mean removed, RMS spread 1). Returns false when the
/// fitted quadric is not an ellipse / ellipsoid.
template <int D>
bool algebraicFit(const std::vector<Eigen::Matrix<double, D, 1>>& m, const std::vector<char>& keep,
                  WForm form, Params<D>& out) {
    using Vec = Eigen::Matrix<double, D, 1>;
    using Mat = Eigen::Matrix<double, D, D>;
    Vec mu = Vec::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < m.size(); ++i)
        if (keep[i]) {
            mu += m[i];
            ++n;
        }
    if (n < 10) return false;
    mu /= static_cast<double>(n);
    double s2 = 0;
    for (std::size_t i = 0; i < m.size(); ++i)
        if (keep[i]) s2 += (m[i] - mu).squaredNorm();
    const double s = std::sqrt(s2 / static_cast<double>(n));
    if (!(s > 0)) return false;

    // Basis: quadratic terms, then 2·linear terms, then 1.
    const int nq = form == WForm::Scalar ? 1 : form == WForm::Diagonal ? D : D * (D + 1) / 2;
    const int nb = nq + D + 1;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(nb, nb);
    Eigen::VectorXd row(nb);
    for (std::size_t i = 0; i < m.size(); ++i) {
        if (!keep[i]) continue;
        const Vec x = (m[i] - mu) / s;
        int k = 0;
        if (form == WForm::Scalar) {
            row[k++] = x.squaredNorm();
        } else if (form == WForm::Diagonal) {
            for (int a = 0; a < D; ++a) row[k++] = x[a] * x[a];
        } else {
            for (int a = 0; a < D; ++a)
                for (int b = a; b < D; ++b) row[k++] = (a == b ? 1.0 : 2.0) * x[a] * x[b];
        }
        for (int a = 0; a < D; ++a) row[k++] = 2.0 * x[a];
        row[k] = 1.0;
        S.noalias() += row * row.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(S);
    if (es.info() != Eigen::Success) return false;
    const Eigen::VectorXd v = es.eigenvectors().col(0);
    Mat A = Mat::Zero();
    int k = 0;
    if (form == WForm::Scalar) {
        A.diagonal().setConstant(v[k++]);
    } else if (form == WForm::Diagonal) {
        for (int a = 0; a < D; ++a) A(a, a) = v[k++];
    } else {
        for (int a = 0; a < D; ++a)
            for (int b = a; b < D; ++b) A(a, b) = A(b, a) = v[k++];
    }
    Vec b;
    for (int a = 0; a < D; ++a) b[a] = v[k++];
    const double c = v[k];
    const Eigen::FullPivLU<Mat> lu(A);
    if (!lu.isInvertible()) return false;
    const Vec o = -lu.solve(b);
    const double kk = o.dot(A * o) - c;
    if (!(std::abs(kk) > 0)) return false;
    Mat Wn;
    if (!spdSqrt<D>(A / kk, Wn)) return false;
    out.o = mu + s * o;
    out.W = Wn / s;
    return out.o.allFinite() && out.W.allFinite();
}

template <int D>
NormFit robustFit(const std::vector<Eigen::Matrix<double, D, 1>>& m, WForm form, CompassModel model,
                  const FitSettings& st) {
    NormFit res;
    res.model = model;
    res.samples = m.size();
    const std::size_t minSamples = static_cast<std::size_t>(4 * paramCount<D>(form));
    if (m.size() < minSamples) {
        res.failure = "too few samples (" + std::to_string(m.size()) + " < " +
                      std::to_string(minSamples) + ")";
        return res;
    }
    // 1. Algebraic start, trimmed twice. Fall back to the (more robust) sphere start.
    std::vector<char> keep(m.size(), 1);
    Params<D> p;
    bool haveStart = false;
    for (int round = 0; round < 3; ++round) {
        Params<D> q;
        bool ok = algebraicFit<D>(m, keep, form, q);
        if (!ok && form != WForm::Scalar) ok = algebraicFit<D>(m, keep, WForm::Scalar, q);
        if (!ok) break;
        p = q;
        haveStart = true;
        Eigen::VectorXd r;
        residuals(m, p, form, r, nullptr);
        std::vector<double> rv(r.data(), r.data() + r.size());
        const double med = median(rv);
        const double sig = robustSigma(rv, st.minSigmaRel);
        std::size_t kept = 0;
        for (std::size_t i = 0; i < m.size(); ++i) {
            keep[i] = std::abs(rv[i] - med) <= st.trimSigma * sig;
            kept += keep[i] ? 1 : 0;
        }
        if (kept < m.size() / 2) std::fill(keep.begin(), keep.end(), 1);
    }
    if (!haveStart) {
        res.failure = "degenerate samples: no ellipse/ellipsoid through them";
        return res;
    }
    // 2. Robust LM: Tukey biweight on the geometric residual.
    Eigen::VectorXd w = Eigen::VectorXd::Ones(static_cast<Eigen::Index>(m.size()));
    for (std::size_t i = 0; i < m.size(); ++i) w[static_cast<Eigen::Index>(i)] = keep[i] ? 1 : 0;
    Eigen::VectorXd r;
    for (int round = 0; round < std::max(1, st.robustRounds); ++round) {
        res.iterations += levenbergMarquardt<D>(m, w, form, p, st.maxIterations);
        residuals(m, p, form, r, nullptr);
        std::vector<double> rv(r.data(), r.data() + r.size());
        const double sig = robustSigma(rv, st.minSigmaRel);
        const double cut = st.tukeyC * sig;
        for (Eigen::Index i = 0; i < r.size(); ++i) {
            const double z = r[i] / cut;
            w[i] = std::abs(z) < 1 ? (1 - z * z) * (1 - z * z) : 0.0;
        }
    }
    res.iterations += levenbergMarquardt<D>(m, w, form, p, st.maxIterations);
    if (!p.o.allFinite() || !p.W.allFinite()) {
        res.failure = "fit diverged";
        return res;
    }
    // Make W positive definite (the sign of W is free).
    if (p.W.determinant() < 0) p.W = -p.W;
    const double det = p.W.determinant();
    if (!(det > 0)) {
        res.failure = "singular soft-iron matrix";
        return res;
    }
    // Condition of the column-normalised weighted Jacobian.
    Eigen::MatrixXd J;
    residuals(m, p, form, r, &J);
    Eigen::MatrixXd Jw = w.cwiseSqrt().asDiagonal() * J;
    for (Eigen::Index c = 0; c < Jw.cols(); ++c) {
        const double nc = Jw.col(c).norm();
        if (nc > 0) Jw.col(c) /= nc;
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jw);
    const auto sv = svd.singularValues();
    res.condition =
        sv[sv.size() - 1] > 0 ? sv[0] / sv[sv.size() - 1] : std::numeric_limits<double>::infinity();

    // Scale: volume preserving, calibrated norm in the source unit.
    const double g = std::pow(det, -1.0 / D);
    const Eigen::Matrix<double, D, D> Wf = p.W * g;
    res.offset.setZero();
    res.matrix.setIdentity();
    res.offset.head<D>() = p.o;
    res.matrix.topLeftCorner<D, D>() = Wf;
    double sum = 0, sum2 = 0, sumAll = 0, sum2All = 0;
    std::size_t nin = 0;
    res.weights.resize(m.size());
    for (std::size_t i = 0; i < m.size(); ++i) {
        const double nrm = (Wf * (m[i] - p.o)).norm();
        res.weights[i] = w[static_cast<Eigen::Index>(i)];
        sumAll += nrm;
        sum2All += nrm * nrm;
        if (res.weights[i] > 0) {
            sum += nrm;
            sum2 += nrm * nrm;
            ++nin;
        }
    }
    res.inliers = nin;
    if (nin < 2) {
        res.failure = "no inliers";
        return res;
    }
    const double dn = static_cast<double>(nin), da = static_cast<double>(m.size());
    res.radius = sum / dn;
    res.residualStd = std::sqrt(std::max(0.0, sum2 / dn - res.radius * res.radius));
    res.residualPct = 100.0 * res.residualStd / res.radius;
    const double meanAll = sumAll / da;
    res.residualAllPct =
        100.0 * std::sqrt(std::max(0.0, sum2All / da - meanAll * meanAll)) / meanAll;
    res.ok = true;
    return res;
}

}  // namespace

NormFit fitEllipse2D(const std::vector<Eigen::Vector2d>& h, CompassModel model,
                     const FitSettings& settings) {
    const WForm form = model == CompassModel::Ellipse2DRotated ? WForm::Symmetric : WForm::Diagonal;
    const CompassModel mm =
        model == CompassModel::Ellipse2DRotated ? model : CompassModel::Ellipse2D;
    return robustFit<2>(h, form, mm, settings);
}

NormFit fitEllipsoid(const std::vector<Eigen::Vector3d>& m, const FitSettings& settings) {
    return robustFit<3>(m, WForm::Symmetric, CompassModel::Ellipsoid, settings);
}

NormFit fitSphere(const std::vector<Eigen::Vector3d>& m, const FitSettings& settings) {
    return robustFit<3>(m, WForm::Scalar, CompassModel::Sphere, settings);
}

ToolMetrics toolMetrics(const std::vector<Eigen::Vector3d>& calibrated) {
    ToolMetrics t;
    if (calibrated.empty()) return t;
    double sum = 0;
    for (const auto& c : calibrated) sum += c.norm();
    const double R = sum / static_cast<double>(calibrated.size());
    double ss = 0, sa = 0;
    for (const auto& c : calibrated) {
        ss += (c.norm() - R) * (c.norm() - R);
        const double a = c.squaredNorm() - R * R;
        sa += a * a;
    }
    const double dn = static_cast<double>(calibrated.size());
    const double rms = std::sqrt(ss / dn);
    t.motionCalFitError_pct = R > 0 ? 100.0 * std::sqrt(sa / dn) / (2.0 * R * R) : 0.0;
    t.magnetoNormResidual = rms;
    return t;
}

}  // namespace pednav::calibration
