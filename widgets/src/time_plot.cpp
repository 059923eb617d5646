#include "pednav/widgets/time_plot.hpp"

#include <QHelpEvent>
#include <QMouseEvent>
#include <QPainter>
#include <QTimer>
#include <QToolTip>
#include <QWheelEvent>
#include <cmath>
#include <limits>

#include <qwt_plot_canvas.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_legenditem.h>
#include <qwt_scale_div.h>
#include <qwt_scale_draw.h>
#include <qwt_scale_map.h>
#include <qwt_widget_overlay.h>

namespace pednav::widgets {

void TimeScaleDraw::setOrigin(double origin_s) {
    origin_ = std::isfinite(origin_s) ? origin_s : 0.0;
    invalidateCache();
}

QwtText TimeScaleDraw::label(double value) const {
    // Ticks at round absolute times minus a round origin: round labels; the rounding hides
    // the −0 and 1e-10 of a subtraction.
    const double v = value - origin_;
    return QwtScaleDraw::label(std::abs(v) < 1e-9 ? 0.0 : v);
}

double TimeScaleDraw::originFor(double t0) {
    if (!std::isfinite(t0) || std::abs(t0) < 1e5) return 0.0;
    return std::floor(t0 / 1000.0) * 1000.0;
}

QString TimeScaleDraw::axisTitle(double origin_s) {
    if (origin_s == 0.0) return QObject::tr("time [s]");
    return origin_s > 0.0 ? QObject::tr("time [s] − %1").arg(QString::number(origin_s, 'f', 0))
                          : QObject::tr("time [s] + %1").arg(QString::number(-origin_s, 'f', 0));
}

namespace {

/// Draws the time cursor over the canvas without touching the cached plot.
class CursorOverlay : public QwtWidgetOverlay {
  public:
    CursorOverlay(QWidget* canvas, const TimePlot* plot) : QwtWidgetOverlay(canvas), plot_(plot) {
        setMaskMode(QwtWidgetOverlay::NoMask);
        setRenderMode(QwtWidgetOverlay::AutoRenderMode);
    }

  protected:
    void drawOverlay(QPainter* p) const override {
        const double t = plot_->cursorTime();
        if (!std::isfinite(t)) return;
        const QwtScaleMap m = plot_->canvasMap(QwtPlot::xBottom);
        const double x = m.transform(t);
        if (x < 0 || x > width()) return;
        p->setPen(QPen(QColor(200, 0, 120), 1.0));
        p->drawLine(QPointF(x, 0), QPointF(x, height()));
    }

  private:
    const TimePlot* plot_;
};

}  // namespace

TimePlot::TimePlot(const QString& yTitle, QWidget* parent)
    : QwtPlot(parent), cursor_(std::numeric_limits<double>::quiet_NaN()) {
    setAutoReplot(false);
    setCanvasBackground(Qt::white);
    auto* c = qobject_cast<QwtPlotCanvas*>(canvas());
    if (c) {
        c->setFrameStyle(QFrame::Box | QFrame::Plain);
        c->setLineWidth(1);
        c->setPaintAttribute(QwtPlotCanvas::BackingStore, true);
    }
    QwtText yt(yTitle);
    QFont f = yt.font();
    f.setPointSizeF(8.5);
    yt.setFont(f);
    setAxisTitle(QwtPlot::yLeft, yt);
    // Equal axis extents on every time plot keep the canvases aligned in x.
    axisScaleDraw(QwtPlot::yLeft)->setMinimumExtent(44);
    enableAxis(QwtPlot::yRight, true);
    axisScaleDraw(QwtPlot::yRight)->setMinimumExtent(44);
    setAxisScaleDraw(QwtPlot::xBottom, new TimeScaleDraw);
    for (int a : {int(QwtPlot::yLeft), int(QwtPlot::yRight), int(QwtPlot::xBottom)}) {
        QFont af = axisFont(a);
        af.setPointSizeF(8);
        setAxisFont(a, af);
    }
    auto* grid = new QwtPlotGrid;
    grid->setPen(QColor(225, 225, 225), 0.0, Qt::DotLine);
    grid->attach(this);
    legend_ = new QwtPlotLegendItem;
    legend_->setAlignment(Qt::AlignTop | Qt::AlignRight);
    legend_->setMaxColumns(8);
    legend_->setBackgroundMode(QwtPlotLegendItem::LegendBackground);
    legend_->setBackgroundBrush(QColor(255, 255, 255, 210));
    legend_->setBorderPen(QPen(QColor(200, 200, 200)));
    legend_->setBorderRadius(3);
    legend_->setMargin(2);
    legend_->setSpacing(4);
    legend_->setItemMargin(0);
    QFont lf = legend_->font();
    lf.setPointSizeF(7.5);
    legend_->setFont(lf);
    legend_->setZ(100);
    legend_->attach(this);
    overlay_ = new CursorOverlay(canvas(), this);
    canvas()->installEventFilter(this);
    canvas()->setMouseTracking(false);
    canvas()->setFocusPolicy(Qt::ClickFocus);
}

TimePlot::~TimePlot() = default;

void TimePlot::scheduleReplot() {
    if (replotPending_) return;
    replotPending_ = true;
    QTimer::singleShot(0, this, [this] {
        if (replotPending_) replot();
    });
}

void TimePlot::replot() {
    replotPending_ = false;
    ++replots_;
    QwtPlot::replot();
    if (overlay_) overlay_->updateOverlay();
}

void TimePlot::setTimeRange(double t0, double t1) {
    t0_ = t0;
    t1_ = t1;
    setAxisScale(QwtPlot::xBottom, t0, t1);
    scheduleReplot();
}

void TimePlot::setTimeOrigin(double origin_s) {
    static_cast<TimeScaleDraw*>(axisScaleDraw(QwtPlot::xBottom))->setOrigin(origin_s);
    updateAxes();
    scheduleReplot();
}

double TimePlot::timeOrigin() const {
    return static_cast<const TimeScaleDraw*>(axisScaleDraw(QwtPlot::xBottom))->origin();
}

// The range as set (the scale division itself is only rebuilt at the next replot).
double TimePlot::timeMin() const {
    return std::isfinite(t0_) ? t0_ : axisScaleDiv(QwtPlot::xBottom).lowerBound();
}
double TimePlot::timeMax() const {
    return std::isfinite(t1_) ? t1_ : axisScaleDiv(QwtPlot::xBottom).upperBound();
}

void TimePlot::setCursorTime(double t) {
    if (t == cursor_ || (std::isnan(t) && std::isnan(cursor_))) return;
    cursor_ = t;
    if (overlay_) overlay_->updateOverlay();
}

double TimePlot::timeAtPixel(int x) const {
    return canvasMap(QwtPlot::xBottom).invTransform(x);
}

bool TimePlot::eventFilter(QObject* o, QEvent* e) {
    if (o != canvas()) return QwtPlot::eventFilter(o, e);
    switch (e->type()) {
        case QEvent::MouseButtonPress: {
            auto* me = static_cast<QMouseEvent*>(e);
            pressPos_ = me->pos();
            moved_ = false;
            const bool pan =
                me->button() == Qt::RightButton || me->button() == Qt::MiddleButton ||
                (me->button() == Qt::LeftButton && (me->modifiers() & Qt::ControlModifier));
            if (pan) {
                drag_ = Drag::Pan;
                panT0_ = timeMin();
                panT1_ = timeMax();
            } else if (me->button() == Qt::LeftButton) {
                drag_ = Drag::Cursor;
                emit cursorRequested(timeAtPixel(me->pos().x()));
            }
            return true;
        }
        case QEvent::MouseMove: {
            auto* me = static_cast<QMouseEvent*>(e);
            if ((me->pos() - pressPos_).manhattanLength() > 3) moved_ = true;
            if (drag_ == Drag::Cursor) {
                emit cursorRequested(timeAtPixel(me->pos().x()));
            } else if (drag_ == Drag::Pan && moved_) {
                const double w = canvas()->width();
                if (w > 0) {
                    const double dt = (me->pos().x() - pressPos_.x()) / w * (panT1_ - panT0_);
                    emit timeRangeRequested(panT0_ - dt, panT1_ - dt);
                }
            }
            return true;
        }
        case QEvent::MouseButtonRelease: {
            auto* me = static_cast<QMouseEvent*>(e);
            if (drag_ != Drag::None && !moved_ && me->button() == Qt::LeftButton)
                emit clicked(timeAtPixel(me->pos().x()),
                             canvasMap(QwtPlot::yLeft).invTransform(me->pos().y()));
            drag_ = Drag::None;
            return true;
        }
        case QEvent::MouseButtonDblClick:
            emit fitRequested();
            return true;
        case QEvent::Wheel: {
            auto* we = static_cast<QWheelEvent*>(e);
            const double steps = we->angleDelta().y() / 120.0;
            if (steps == 0) return true;
            const double f = std::pow(0.8, steps);
            if (we->modifiers() & Qt::ControlModifier) {
                const QwtScaleMap m = canvasMap(QwtPlot::yLeft);
                const double y = m.invTransform(we->position().y());
                const double y0 = axisScaleDiv(QwtPlot::yLeft).lowerBound();
                const double y1 = axisScaleDiv(QwtPlot::yLeft).upperBound();
                setAxisScale(QwtPlot::yLeft, y - (y - y0) * f, y + (y1 - y) * f);
                scheduleReplot();
            } else {
                const double t = timeAtPixel(static_cast<int>(we->position().x()));
                const double t0 = timeMin(), t1 = timeMax();
                emit timeRangeRequested(t - (t - t0) * f, t + (t1 - t) * f);
            }
            return true;
        }
        case QEvent::ToolTip: {
            auto* he = static_cast<QHelpEvent*>(e);
            QString text;
            if (tooltip_)
                text = tooltip_(timeAtPixel(he->pos().x()),
                                canvasMap(QwtPlot::yLeft).invTransform(he->pos().y()));
            if (text.isEmpty())
                QToolTip::hideText();
            else
                QToolTip::showText(he->globalPos(), text, canvas());
            return true;
        }
        default:
            break;
    }
    return QwtPlot::eventFilter(o, e);
}

}  // namespace pednav::widgets
