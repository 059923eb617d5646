// The calibration view (issue 5): what the operator sees while turning the unit.
#pragma once

#include <QWidget>
#include <memory>
#include <vector>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/core/recording.hpp"

class QLabel;
class QPushButton;
class QwtPlot;
class QwtPlotCurve;

namespace pednav::widgets {

/// A ring of sectors (2-D: azimuth sectors; ellipsoid: sphere bins, drawn as
/// bands) that fill as samples arrive.
class CoverageRing : public QWidget {
    Q_OBJECT
  public:
    explicit CoverageRing(QWidget* parent = nullptr);
    void setBins(const std::vector<int>& counts, int minPerBin, int bands);
    int filled() const { return filled_; }
    QSize sizeHint() const override { return {160, 160}; }

  protected:
    void paintEvent(QPaintEvent*) override;

  private:
    std::vector<int> counts_;
    int minPerBin_ = 2, bands_ = 1, filled_ = 0;
};

/// Horizontal field samples (three projections for the ellipsoid) with the
/// fitted ellipse, the coverage ring, metrics, verdict and reasons, and
/// Accept / Retry. Fed by a recording (setRecording) or by a live link through
/// the same addSamples(batch); the result refreshes every `refitEvery` samples, and at
/// least every `refitGrowthFraction` of those received.
class CalibrationView : public QWidget {
    Q_OBJECT
  public:
    explicit CalibrationView(QWidget* parent = nullptr);
    ~CalibrationView() override;

    /// Restarts with new settings (model, thresholds).
    void setSettings(const calibration::CalibrationSettings& settings);
    /// Restarts and feeds every sample of `rec` without intermediate refits,
    /// then refits once: the result equals calibrateRecording(rec, settings).
    void setRecording(const Recording& rec);
    /// Appends a batch (live link); refreshes the display when the fit was refreshed.
    void addSamples(const std::vector<calibration::ImuSample>& batch);
    /// Refit now and refresh.
    void refit();
    void reset();

    const calibration::CalibrationResult& result() const;
    const calibration::Calibrator& calibrator() const { return *calibrator_; }
    // For tests and exports.
    const std::vector<QwtPlot*>& plots() const { return plots_; }
    QPushButton* acceptButton() const { return accept_; }
    QPushButton* retryButton() const { return retry_; }
    QLabel* verdictLabel() const { return verdict_; }
    QLabel* metricsLabel() const { return metrics_; }
    QLabel* reasonsLabel() const { return reasons_; }  ///< why not good, and the warnings
    CoverageRing* coverageRing() const { return ring_; }

  signals:
    /// The operator accepts the current result.
    void accepted(const pednav::calibration::CalibrationResult& result);
    /// The operator wants to start over (the view has already been reset).
    void retryRequested();
    /// A refit refreshed the result.
    void resultChanged();

  private:
    void rebuildPlots();
    void refresh();

    calibration::CalibrationSettings settings_;  ///< as set (live refitEvery)
    std::unique_ptr<calibration::Calibrator> calibrator_;
    std::size_t sinceBatchRefit_ = 0;  ///< live samples since the last refit after a recording
    std::vector<QwtPlot*> plots_;
    std::vector<QwtPlotCurve*> sampleCurves_, fitCurves_;
    QWidget* plotBox_ = nullptr;
    CoverageRing* ring_ = nullptr;
    QLabel* verdict_ = nullptr;
    QLabel* metrics_ = nullptr;
    QLabel* reasons_ = nullptr;
    QPushButton* accept_ = nullptr;
    QPushButton* retry_ = nullptr;
};

}  // namespace pednav::widgets
