// Plot building blocks shared by the review window's views.
#pragma once

#include <QColor>
#include <QPen>
#include <QString>
#include <QStringList>
#include <QWidget>
#include <functional>
#include <vector>

#include <qwt_graphic.h>
#include <qwt_plot_item.h>
#include <qwt_scale_draw.h>
#include <qwt_series_data.h>

namespace pednav::widgets {

/// Wraps two columns (x increasing, y) without copying them, and serves the
/// curve at most two points (min and max) per pixel column of the visible x
/// range, so that drawing cost follows the canvas width, not the sample count.
/// The columns must outlive the series.
class DecimatedSeries : public QwtSeriesData<QPointF> {
  public:
    /// `canvasWidth` returns the pixel width to decimate to (the plot canvas).
    DecimatedSeries(const double* x, const double* y, std::size_t n,
                    std::function<int()> canvasWidth);

    std::size_t size() const override { return decimated_ ? points_.size() : (i1_ - i0_); }
    QPointF sample(std::size_t i) const override;
    QRectF boundingRect() const override { return bounds_; }
    void setRectOfInterest(const QRectF& rect) override;

    std::size_t sourceSize() const { return n_; }
    bool isDecimated() const { return decimated_; }

  private:
    void computeBounds();

    const double* x_;
    const double* y_;
    std::size_t n_;
    std::function<int()> canvasWidth_;
    std::size_t i0_ = 0, i1_ = 0;  // visible index range [i0, i1)
    bool decimated_ = false;
    std::vector<QPointF> points_;
    QRectF bounds_;
};

/// One interval to shade (time in seconds).
struct Band {
    double start_s = 0.0;
    double end_s = 0.0;
    QColor color;
    int lane = 0;   ///< which horizontal lane (0 = top) when lanes > 1
    QString label;  ///< tooltip text
};

/// Shades time intervals across the canvas, optionally in horizontal lanes
/// (one lane per disturbance test, for instance).
class BandItem : public QwtPlotItem {
  public:
    explicit BandItem(const QString& title = {}, int lanes = 1);
    int rtti() const override { return Rtti; }
    static constexpr int Rtti = QwtPlotItem::Rtti_PlotUserItem + 11;

    /// The bands, in any order (kept sorted by start: drawing bisects the visible range).
    void setBands(std::vector<Band> bands);
    const std::vector<Band>& bands() const { return bands_; }
    void setLanes(int lanes) { lanes_ = std::max(1, lanes); }
    int lanes() const { return lanes_; }
    void draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap& yMap,
              const QRectF& canvasRect) const override;
    /// The band under time `t` in lane `lane` (or any lane when -1), or nullptr.
    const Band* bandAt(double t, int lane = -1) const;

    /// Shows the item in legends with a swatch of `color` (invalid: no legend entry).
    void setLegendColor(const QColor& color);
    QwtGraphic legendIcon(int index, const QSizeF& size) const override;
    /// Outline drawn around every band (Qt::NoPen: none, the default).
    void setOutline(const QPen& pen) { outline_ = pen; }
    /// Labels drawn at the left edge of each lane (one per lane, may be empty).
    void setLaneLabels(const QStringList& labels) { laneLabels_ = labels; }
    /// Restricts the bands to the vertical fraction [top, bottom] of the canvas (0 = top).
    void setVerticalExtent(double top, double bottom) {
        top_ = top;
        bottom_ = bottom;
    }

  private:
    std::vector<Band> bands_;
    int lanes_ = 1;
    QColor legendColor_;
    QPen outline_ = QPen(Qt::NoPen);
    QStringList laneLabels_;
    double top_ = 0.0, bottom_ = 1.0;
    double maxLength_ = 0.0;
};

/// Short vertical ticks at given instants along the bottom of the canvas
/// (events such as the fusion's bias updates). The times must be sorted.
class TickItem : public QwtPlotItem {
  public:
    explicit TickItem(const QString& title = {}, const QColor& color = Qt::black);
    int rtti() const override { return Rtti; }
    static constexpr int Rtti = QwtPlotItem::Rtti_PlotUserItem + 13;
    void setTimes(std::vector<double> times_s);
    const std::vector<double>& times() const { return times_; }
    void setTickHeight(double px) { height_ = px; }
    void draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap& yMap,
              const QRectF& canvasRect) const override;
    QwtGraphic legendIcon(int index, const QSizeF& size) const override;

  private:
    std::vector<double> times_;
    QColor color_;
    double height_ = 10.0;
};

/// Draws a scale bar (a round length in metres) in the bottom-left corner of
/// an equal-aspect plot.
class ScaleBarItem : public QwtPlotItem {
  public:
    ScaleBarItem();
    int rtti() const override { return QwtPlotItem::Rtti_PlotUserItem + 12; }
    void draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap& yMap,
              const QRectF& canvasRect) const override;
    /// The length drawn the last time (metres), for tests.
    double lastLength_m() const { return lastLength_m_; }

  private:
    mutable double lastLength_m_ = 0.0;
};

/// Azimuth axis labels modulo 360 (the traces are unwrapped), in degrees.
class AzimuthScaleDraw : public QwtScaleDraw {
  public:
    QwtText label(double v) const override;
};

/// A "nice" round length (1, 2 or 5 × 10^k) not above `maxLength`.
double niceLength(double maxLength);

}  // namespace pednav::widgets
