// The review window's central view of a processed walk (issue 6):
//   - accelerations in the walking frame (filtered; raw on demand), the
//     detected steps as bands coloured by type;
//   - magnetic field: norm, horizontal norm and their moving stds, one lane
//     per disturbance test showing when its flag was raised;
//   - azimuths: compass, gyro and fused, with the bias-update instants;
//   - the trajectories (equal aspect, scale bar, start/end, current step);
//   - the summary and the selected step's evidence.
// The time plots share one time range and one cursor; the cursor moves a
// marker on the trajectory; a step selected in any view is selected everywhere.
// The view only displays a ProcessResult: it runs no algorithm.
#pragma once

#include <QWidget>
#include <array>
#include <memory>
#include <vector>

#include "pednav/core/pipeline.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/widgets/plot_items.hpp"
#include "pednav/widgets/view_items.hpp"

class QLabel;
class QTextBrowser;
class QSplitter;
class QwtPlotCurve;
class QwtPlotMarker;
class QwtPlot;

namespace pednav::widgets {

class BandItem;
class TickItem;
class TimePlot;
class TrajectoryPlot;

class ReviewView : public QWidget {
    Q_OBJECT
  public:
    explicit ReviewView(QWidget* parent = nullptr);
    ~ReviewView() override;

    /// Shows `result` of processing `recording`. The time range, cursor and
    /// the selected step (by time) are kept when a result replaces another of
    /// the same recording. `filterText` describes the settings (summary).
    void setResult(std::shared_ptr<const Recording> recording,
                   std::shared_ptr<const ProcessResult> result, const QString& filterText = {});
    void clear();
    std::shared_ptr<const ProcessResult> result() const { return result_; }
    std::shared_ptr<const Recording> recording() const { return recording_; }

    // Plots (tests and exports).
    TimePlot* accelerationPlot() const { return accPlot_; }
    TimePlot* magneticPlot() const { return magPlot_; }
    TimePlot* azimuthPlot() const { return azPlot_; }
    std::vector<TimePlot*> timePlots() const { return {accPlot_, magPlot_, azPlot_}; }
    TrajectoryPlot* trajectoryPlot() const { return trajPlot_; }
    /// Step bands drawn on the acceleration plot (all types).
    int stepMarkerCount() const;
    /// The band item of each step type (index: StepType).
    const BandItem* stepBands(StepType t) const { return stepBands_[static_cast<int>(t)]; }
    /// The disturbance-flag lanes (lane = DisturbanceTest; truth disturbances in lane 6).
    const BandItem* flagBands() const { return flagBands_; }
    const TickItem* biasUpdateTicks() const { return updateTicks_; }
    QString summaryText() const;
    QString stepDetailsText() const;

    // Raw acceleration traces (on demand).
    void setShowRaw(bool on);
    bool showRaw() const { return showRaw_; }

    // Shared time range and cursor.
    void setTimeRange(double t0, double t1);
    double timeMin() const;
    double timeMax() const;
    void fitTime();
    void zoomTime(double factor);   ///< around the cursor (or the centre)
    void panTime(double fraction);  ///< by a fraction of the visible range
    void setCursorTime(double t);
    double cursorTime() const { return cursor_; }

    // Step selection.
    void selectStep(int index, bool centre = false);
    int selectedStep() const { return selected_; }
    void selectAdjacentStep(int delta);

    /// Splitter states (QSettings).
    QByteArray saveLayout() const;
    void restoreLayout(const QByteArray& state);

  signals:
    void stepSelected(int index);
    void cursorMoved(double t);
    void timeRangeChanged(double t0, double t1);

  private:
    void buildAcceleration();
    void buildMagnetic();
    void buildAzimuth();
    void updateSummary(const QString& filterText);
    void updateStepDetails();
    QString stepTooltip(double t) const;
    QString flagTooltip(double t, double y) const;
    void clearCurves();

    std::shared_ptr<const Recording> recording_;
    std::shared_ptr<const ProcessResult> result_;
    TimePlot* accPlot_ = nullptr;
    TimePlot* magPlot_ = nullptr;
    TimePlot* azPlot_ = nullptr;
    TrajectoryPlot* trajPlot_ = nullptr;
    QTextBrowser* summary_ = nullptr;
    QTextBrowser* details_ = nullptr;
    QSplitter* hsplit_ = nullptr;
    QSplitter* timeSplit_ = nullptr;
    QSplitter* sideSplit_ = nullptr;
    std::vector<QwtPlotCurve*> curves_;     ///< every data curve of the time plots
    std::vector<QwtPlotCurve*> rawCurves_;  ///< attached only when showRaw_
    std::vector<QwtPlotMarker*> markers_;   ///< reference lines
    std::array<BandItem*, 5> stepBands_{};
    BandItem* selectedBand_ = nullptr;
    BandItem* flagBands_ = nullptr;
    TickItem* updateTicks_ = nullptr;
    bool showRaw_ = false;
    double cursor_;
    int selected_ = -1;
    double dataT0_ = 0.0, dataT1_ = 1.0;
    QString filterText_;
};

}  // namespace pednav::widgets
