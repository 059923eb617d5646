// A time plot of the review window: x is time in seconds, shared with the
// other time plots (ReviewView keeps them on one range), a time cursor drawn
// on an overlay (moving it repaints no curve), coalesced replots and the
// mouse conventions of instrument software:
//   left click / drag   move the time cursor (a click on a step selects it)
//   right or middle drag, Ctrl+left drag   pan
//   wheel               zoom time around the mouse (Ctrl+wheel: zoom y)
//   double click        show everything
#pragma once

#include <QPointer>
#include <functional>
#include <limits>

#include <qwt_plot.h>
#include <qwt_scale_draw.h>

class QwtPlotLegendItem;
class QwtWidgetOverlay;

namespace pednav::widgets {

/// Time axis labels: seconds on the input's own clock, less a round origin when that clock
/// is far from zero (a phone's boot clock, a Unix time: 1016752.8 s would print as 1.01675e+06),
/// so that the labels stay short and round. The data keep their times.
class TimeScaleDraw : public QwtScaleDraw {
  public:
    void setOrigin(double origin_s);
    double origin() const { return origin_; }
    QwtText label(double value) const override;
    /// The origin for a clock whose first sample is at t0: 0 when |t0| < 10⁵ s, else t0
    /// rounded down to a multiple of 1000 s.
    static double originFor(double t0);
    /// "time [s]", or "time [s] − ORIGIN" with an origin.
    static QString axisTitle(double origin_s);

  private:
    double origin_ = 0.0;
};

class TimePlot : public QwtPlot {
    Q_OBJECT
  public:
    explicit TimePlot(const QString& yTitle, QWidget* parent = nullptr);
    ~TimePlot() override;

    /// Replots once when control returns to the event loop (many calls, one replot).
    void scheduleReplot();
    /// Sets the visible time range (no signal).
    void setTimeRange(double t0, double t1);
    /// The time axis labels are the times less this (TimeScaleDraw::originFor of the first
    /// sample); 0: the times as they are.
    void setTimeOrigin(double origin_s);
    double timeOrigin() const;
    double timeMin() const;
    double timeMax() const;
    /// The cursor (NaN: hidden). Repaints only the overlay.
    void setCursorTime(double t);
    double cursorTime() const { return cursor_; }
    /// Tooltip text for a point of the canvas (time, left-axis value); empty: none.
    void setToolTipProvider(std::function<QString(double t, double y)> f) {
        tooltip_ = std::move(f);
    }
    /// The in-canvas legend.
    QwtPlotLegendItem* legendItem() const { return legend_; }
    /// Number of replots done (for tests and benchmarks).
    int replotCount() const { return replots_; }
    void replot() override;

  signals:
    /// The user moved the cursor to `t` (click or drag).
    void cursorRequested(double t);
    /// The user clicked (no drag) at time `t`.
    void clicked(double t, double y);
    /// The user panned or zoomed: the whole group should show [t0, t1].
    void timeRangeRequested(double t0, double t1);
    /// Double click: show everything.
    void fitRequested();

  protected:
    bool eventFilter(QObject* o, QEvent* e) override;

  private:
    double timeAtPixel(int x) const;

    QwtWidgetOverlay* overlay_ = nullptr;
    QwtPlotLegendItem* legend_ = nullptr;
    std::function<QString(double, double)> tooltip_;
    double cursor_;
    double t0_ = std::numeric_limits<double>::quiet_NaN(), t1_ = t0_;
    bool replotPending_ = false;
    int replots_ = 0;
    // mouse state
    enum class Drag { None, Cursor, Pan } drag_ = Drag::None;
    QPoint pressPos_;
    bool moved_ = false;
    double panT0_ = 0.0, panT1_ = 0.0;
};

}  // namespace pednav::widgets
