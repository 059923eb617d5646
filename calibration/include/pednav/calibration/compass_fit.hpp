// Compass (magnetometer) model fits for the start-of-walk calibration
// (issue 5, pns-method.md §14). Pure C++17 + Eigen, no Qt.
//
// Every model maps a raw sample m to a calibrated one c = W·(m − o), with o
// the hard-iron offset and W a scale / soft-iron matrix, chosen so that |c| is
// constant over the calibration samples:
//   - Ellipse2D         (published PNS model): levelled horizontal field, bias
//                       and scale factor per horizontal axis (W diagonal 2×2);
//   - Ellipse2DRotated  (2-D soft iron): W symmetric 2×2 (rotated ellipse);
//   - Ellipsoid         (hard + soft iron, unit tumbled by hand): W symmetric 3×3.
// W is taken symmetric: the rotation left free by "|c| constant" is not
// observable from the field alone and is fixed to none (a symmetric W maps a
// symmetric distortion back exactly, without a heading offset).
//
// The fits are a closed-form algebraic (conic / quadric) least-squares start,
// trimmed against outliers, then Levenberg-Marquardt on the geometric residual
// r_i = |W·(m_i − o)| − 1 with Tukey biweight re-weighting (iteratively
// reweighted least squares), so a few disturbed samples do not spoil the fit.
// The result is scaled so that the mean calibrated norm equals the geometric
// mean of the fitted semi-axes (volume preserving: the field strength keeps
// the source unit).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace pednav::calibration {

enum class CompassModel { Ellipse2D, Ellipse2DRotated, Ellipsoid, Sphere };

/// "ellipse2d", "ellipse2d-rotated", "ellipsoid", "sphere".
const char* compassModelName(CompassModel model);
std::optional<CompassModel> compassModelFromName(const std::string& name);
/// True for the models fitted on the levelled horizontal field.
inline bool isHorizontalModel(CompassModel m) {
    return m == CompassModel::Ellipse2D || m == CompassModel::Ellipse2DRotated;
}

struct FitSettings {
    int maxIterations = 60;  ///< Levenberg-Marquardt iterations per robust round (default 60)
    int robustRounds = 4;    ///< Tukey re-weighting rounds (default 4)
    double tukeyC = 4.685;   ///< biweight cut-off in robust sigmas (default 4.685, 95 % efficiency)
    double trimSigma = 3.0;  ///< algebraic-stage trimming in robust sigmas (default 3)
    double minSigmaRel =
        1e-4;  ///< floor of the robust sigma, relative to the radius (default 1e-4)
};

/// A fit in its own frame: 2-D (horizontal, levelled) or 3-D (sensor frame).
/// For 2-D models the third row/column of `matrix` is identity and offset.z() = 0.
struct NormFit {
    bool ok = false;
    std::string failure;  ///< why not ok (too few samples, degenerate conic, ...)
    CompassModel model = CompassModel::Ellipsoid;
    Eigen::Vector3d offset = Eigen::Vector3d::Zero();      ///< hard iron o, fit frame
    Eigen::Matrix3d matrix = Eigen::Matrix3d::Identity();  ///< W, calibrated = W·(m − o)
    double radius = 0.0;          ///< mean calibrated norm of inliers (source unit)
    double residualStd = 0.0;     ///< std of calibrated norm over inliers (source unit)
    double residualPct = 0.0;     ///< residualStd / radius · 100
    double residualAllPct = 0.0;  ///< same over every sample, outliers included
    double condition = 0.0;       ///< condition number of the column-normalised LM Jacobian
    std::size_t samples = 0;
    std::size_t inliers = 0;      ///< samples with non-zero final weight
    int iterations = 0;           ///< LM iterations, all rounds
    std::vector<double> weights;  ///< final robust weight per sample, in [0, 1]

    /// Calibrated vector of a raw one (fit frame).
    Eigen::Vector3d apply(const Eigen::Vector3d& raw) const { return matrix * (raw - offset); }
};

/// Fits the levelled horizontal field samples `h` (x, y of the level frame).
/// model is Ellipse2D or Ellipse2DRotated.
NormFit fitEllipse2D(const std::vector<Eigen::Vector2d>& h, CompassModel model,
                     const FitSettings& settings = {});
/// Full 3-D ellipsoid (hard + soft iron) on sensor-frame samples.
NormFit fitEllipsoid(const std::vector<Eigen::Vector3d>& m, const FitSettings& settings = {});
/// Plain sphere (hard iron only, W = I), robust; used as a fallback start and for comparison.
NormFit fitSphere(const std::vector<Eigen::Vector3d>& m, const FitSettings& settings = {});

/// Metrics the way two open tools define them, for comparison (docs/validation-calibration.md).
struct ToolMetrics {
    /// MotionCal / Freescale "fit error" (fFitErrorpc): 100 · sqrt(mean((|c_i|² − B²)²)) / (2·B²),
    /// the RMS algebraic residual of the calibrated points against a sphere of
    /// radius B (here B = mean |c_i|), normalised by 2B²; ≈ the RMS radial error in %.
    double motionCalFitError_pct = 0.0;
    /// Magneto style norm residual: sqrt(mean((|c_i| − R_ref)²)) with R_ref the
    /// reference norm the user enters (here: the mean calibrated norm), source unit.
    double magnetoNormResidual = 0.0;
};
ToolMetrics toolMetrics(const std::vector<Eigen::Vector3d>& calibrated);

}  // namespace pednav::calibration
