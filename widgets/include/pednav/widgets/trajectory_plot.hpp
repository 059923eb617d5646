// The trajectories of a processed walk on an equal-aspect east/north plot:
// fused, compass-only, gyro-only and ground truth, start and end markers, a
// scale bar, the selected step and the time cursor's position. Wheel zooms,
// drag pans, double click fits. It displays a ProcessResult; it computes nothing.
#pragma once

#include <memory>

#include <qwt_plot.h>

#include "pednav/core/pipeline.hpp"

class QwtPlotCurve;
class QwtPlotMarker;
class QwtPlotLegendItem;
class QwtPlotTextLabel;

namespace pednav::widgets {

class ScaleBarItem;

class TrajectoryPlot : public QwtPlot {
    Q_OBJECT
  public:
    explicit TrajectoryPlot(QWidget* parent = nullptr);
    ~TrajectoryPlot() override;

    void setResult(std::shared_ptr<const ProcessResult> result);
    /// Highlights step `index` (its end position on the fused track), −1: none.
    void setSelectedStep(int index);
    /// Moves the cursor marker to the position at time t (NaN: hidden).
    void setCursorTime(double t);
    /// Shows the whole trajectory.
    void fit();

    /// The curves, for tests: fused, compass, gyro, truth (nullptr when absent).
    QwtPlotCurve* curve(int which) const { return curves_[which]; }
    QwtPlotMarker* cursorMarker() const { return cursor_; }
    QwtPlotMarker* selectedMarker() const { return selected_; }
    const ScaleBarItem* scaleBar() const { return scaleBar_; }
    /// The note shown instead of a trajectory when a result has none (no heading), for tests.
    const QwtPlotTextLabel* emptyNote() const { return emptyNote_; }
    void scheduleReplot();

  signals:
    /// A click near a step end position on the fused track.
    void stepClicked(int index);

  protected:
    bool eventFilter(QObject* o, QEvent* e) override;
    void resizeEvent(QResizeEvent* e) override;

  private:
    void applyView();
    std::shared_ptr<const ProcessResult> result_;
    QwtPlotCurve* curves_[4] = {nullptr, nullptr, nullptr, nullptr};
    QwtPlotMarker *start_ = nullptr, *end_ = nullptr, *cursor_ = nullptr, *selected_ = nullptr;
    ScaleBarItem* scaleBar_ = nullptr;
    QwtPlotLegendItem* legend_ = nullptr;
    QwtPlotTextLabel* emptyNote_ = nullptr;
    // view: centre and metres per pixel (equal on both axes)
    double cx_ = 0.0, cy_ = 0.0, mPerPx_ = 0.1;
    bool replotPending_ = false;
    bool autoFit_ = true;  ///< fit on resize until the user pans or zooms
    QPoint pressPos_;
    bool panning_ = false, moved_ = false;
    double pressCx_ = 0.0, pressCy_ = 0.0;
};

}  // namespace pednav::widgets
