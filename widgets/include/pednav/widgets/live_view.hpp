// The live view of a connected unit (issue 7): the review window's plots on
// the rolling traces of a LiveProcessor.
//   - accelerations in the walking frame (filtered), each step as it is
//     confirmed, as a band coloured by its type;
//   - the field norm with its reference and the disturbance flags (one lane
//     per test of pns-method.md §10, plus the overall "disturbed" output);
//   - the compass, gyro and fused azimuths;
//   - the live trajectory (fused, compass-only, gyro-only).
// The time plots follow the last window_s seconds; panning or zooming one
// stops following until a double click. Each refresh copies the window's
// traces (the processor's columns move with every push) and the curves wrap
// that copy, decimated to the canvas width. It only displays: it runs no
// algorithm.
#pragma once

#include <limits>

#include <QWidget>
#include <array>
#include <memory>
#include <vector>

#include "pednav/core/live.hpp"

class QwtPlotCurve;
class QwtPlotMarker;

namespace pednav::widgets {

class BandItem;
class TimePlot;
class TrajectoryPlot;

class LiveView : public QWidget {
    Q_OBJECT
  public:
    explicit LiveView(QWidget* parent = nullptr);
    ~LiveView() override;

    /// Shows the processor's current state: copies its window of traces (≈ 0.1 ms for
    /// a minute at 100 Hz), replots coalesced. The processor is not referenced after
    /// the call.
    void refresh(const LiveProcessor& processor);
    /// Forgets the processor (empty plots).
    void clear();

    /// Follow the newest data (true) or keep the user's time range.
    void setFollowing(bool on);
    bool following() const { return following_; }

    TimePlot* accelerationPlot() const { return accPlot_; }
    TimePlot* magneticPlot() const { return magPlot_; }
    TimePlot* azimuthPlot() const { return azPlot_; }
    std::vector<TimePlot*> timePlots() const { return {accPlot_, magPlot_, azPlot_}; }
    TrajectoryPlot* trajectoryPlot() const { return trajPlot_; }
    /// Step bands drawn (all types) and the flag lanes (lane = DisturbanceTest; 6: disturbed).
    int stepMarkerCount() const;
    const BandItem* flagBands() const { return flagBands_; }
    /// Points of the curve `name` ("frontal", "|B|", "fused", ...) as served to the plot.
    std::size_t curvePoints(const QString& name) const;

  signals:
    void followingChanged(bool on);

  private:
    /// The time plots' label origin (TimeScaleDraw) and the axis title that names it.
    void setTimeOrigin(double origin_s);
    void setTimeRange(double t0, double t1);
    QwtPlotCurve* addCurve(TimePlot* p, const QString& name, const QColor& color, double width,
                           int z);

    TimePlot* accPlot_ = nullptr;
    TimePlot* magPlot_ = nullptr;
    TimePlot* azPlot_ = nullptr;
    TrajectoryPlot* trajPlot_ = nullptr;
    std::vector<QwtPlotCurve*> curves_;  ///< frontal, lateral, vertical, |B|, gyro, compass, fused
    QwtPlotMarker* refNorm_ = nullptr;
    std::array<BandItem*, 5> stepBands_{};
    BandItem* flagBands_ = nullptr;
    std::vector<BandItem*> gapBands_;  ///< one per time plot: the link's dropouts
    bool following_ = true;
    LiveTraces shown_;  ///< what the curves wrap, until the next refresh
    std::size_t trackedSteps_ = ~std::size_t(0);
    double window_s_ = 60.0;
    /// TimeScaleDraw origin of the time labels, fixed by the first sample after clear()
    /// (NaN: none yet): a device clock far from zero gets short labels.
    double timeOrigin_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace pednav::widgets
