#include "pednav/widgets/trajectory_plot.hpp"

#include <QMouseEvent>
#include <QTimer>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <limits>

#include <qwt_plot_canvas.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_legenditem.h>
#include <qwt_plot_marker.h>
#include <qwt_plot_textlabel.h>
#include <qwt_scale_draw.h>
#include <qwt_scale_map.h>
#include <qwt_symbol.h>

#include "pednav/widgets/plot_items.hpp"

namespace pednav::widgets {

namespace {
const QColor kFused(31, 119, 180), kCompass(255, 127, 14), kGyro(127, 127, 127), kTruth(20, 20, 20);
}

TrajectoryPlot::TrajectoryPlot(QWidget* parent) : QwtPlot(parent) {
    setAutoReplot(false);
    setCanvasBackground(Qt::white);
    setAxisTitle(QwtPlot::xBottom, tr("east [m]"));
    setAxisTitle(QwtPlot::yLeft, tr("north [m]"));
    for (int a : {int(QwtPlot::yLeft), int(QwtPlot::xBottom)}) {
        QFont f = axisFont(a);
        f.setPointSizeF(8);
        setAxisFont(a, f);
        QwtText t = axisTitle(a);
        QFont tf = t.font();
        tf.setPointSizeF(8.5);
        t.setFont(tf);
        setAxisTitle(a, t);
    }
    if (auto* c = qobject_cast<QwtPlotCanvas*>(canvas())) {
        c->setFrameStyle(QFrame::Box | QFrame::Plain);
        c->setPaintAttribute(QwtPlotCanvas::BackingStore, true);
    }
    auto* grid = new QwtPlotGrid;
    grid->setPen(QColor(225, 225, 225), 0.0, Qt::DotLine);
    grid->attach(this);
    scaleBar_ = new ScaleBarItem;
    scaleBar_->attach(this);
    legend_ = new QwtPlotLegendItem;
    legend_->setAlignment(Qt::AlignTop | Qt::AlignRight);
    legend_->setBackgroundMode(QwtPlotLegendItem::LegendBackground);
    legend_->setBackgroundBrush(QColor(255, 255, 255, 210));
    legend_->setBorderPen(QPen(QColor(200, 200, 200)));
    legend_->setMaxColumns(1);
    QFont lf = legend_->font();
    lf.setPointSizeF(7.5);
    legend_->setFont(lf);
    legend_->setZ(100);
    legend_->attach(this);
    emptyNote_ = new QwtPlotTextLabel;
    emptyNote_->setZ(110);
    emptyNote_->setVisible(false);
    emptyNote_->attach(this);

    auto marker = [this](QwtSymbol::Style st, const QColor& fill, int size, const QString& title) {
        auto* m = new QwtPlotMarker(title);
        m->setSymbol(new QwtSymbol(st, QBrush(fill), QPen(Qt::black, 1), QSize(size, size)));
        m->setZ(40);
        m->setVisible(false);
        m->attach(this);
        return m;
    };
    start_ = marker(QwtSymbol::Ellipse, QColor(44, 160, 44), 11, tr("start"));
    end_ = marker(QwtSymbol::Rect, QColor(214, 39, 40), 10, tr("end"));
    selected_ = marker(QwtSymbol::Diamond, QColor(255, 215, 0), 13, tr("selected step"));
    cursor_ = marker(QwtSymbol::XCross, QColor(200, 0, 120), 14, tr("cursor"));
    cursor_->setSymbol(
        new QwtSymbol(QwtSymbol::XCross, QBrush(), QPen(QColor(200, 0, 120), 2.5), QSize(14, 14)));
    selected_->setZ(41);
    cursor_->setZ(42);
    canvas()->installEventFilter(this);
    canvas()->setFocusPolicy(Qt::ClickFocus);
}

TrajectoryPlot::~TrajectoryPlot() = default;

void TrajectoryPlot::scheduleReplot() {
    if (replotPending_) return;
    replotPending_ = true;
    QTimer::singleShot(0, this, [this] {
        if (!replotPending_) return;
        replotPending_ = false;
        replot();
    });
}

void TrajectoryPlot::setResult(std::shared_ptr<const ProcessResult> result) {
    const bool hadResult = result_ != nullptr;
    for (auto*& c : curves_) {
        delete c;
        c = nullptr;
    }
    result_ = std::move(result);
    emptyNote_->setVisible(false);
    scaleBar_->setVisible(true);
    start_->setVisible(false);
    end_->setVisible(false);
    selected_->setVisible(false);
    cursor_->setVisible(false);
    if (!result_) {
        scheduleReplot();
        return;
    }
    const ProcessResult& r = *result_;
    const QString names[4] = {tr("fused"), tr("compass only"), tr("gyro only"), tr("truth")};
    const QColor colors[4] = {kFused, kCompass, kGyro, kTruth};
    const Qt::PenStyle styles[4] = {Qt::SolidLine, Qt::SolidLine, Qt::DashLine, Qt::DotLine};
    const double widths[4] = {2.0, 1.3, 1.2, 1.6};
    for (int k = 0; k < 4; ++k) {
        const TrackXY& t = k < 3 ? r.trajectories[static_cast<std::size_t>(k)] : r.truthTrack;
        if (t.size() == 0) continue;
        auto* c = new QwtPlotCurve(names[k]);
        c->setPen(QPen(colors[k], widths[k], styles[k]));
        c->setRenderHint(QwtPlotItem::RenderAntialiased, true);
        c->setRawSamples(t.east_m.data(), t.north_m.data(), static_cast<int>(t.size()));
        c->setZ(k == 0 ? 22 : (k == 3 ? 21 : 20));
        c->setLegendAttribute(QwtPlotCurve::LegendShowLine, true);
        c->attach(this);
        curves_[k] = c;
    }
    // No heading, no trajectory (the live view's track then holds its origin alone); a track
    // with a heading but no step yet (a live session's start) is not empty for this.
    if (!r.hasHeading && !curves_[3]) {
        // Nothing to draw: say why, rather than an empty map with a scale bar.
        // Explicit line breaks: the label centres its text's natural size (no wrapping).
        QwtText note(!r.hasCompass && !r.hasGyro
                         ? tr("No trajectory:\nthis recording has no gyroscope\nand no "
                              "magnetometer, so no heading\n(steps only)")
                         : tr("No trajectory:\nno heading was computed"));
        note.setRenderFlags(Qt::AlignCenter);
        note.setColor(QColor(90, 90, 90));
        emptyNote_->setText(note);
        emptyNote_->setVisible(true);
        scaleBar_->setVisible(false);
    }
    const TrackXY& f = r.trajectories[0];
    if (f.size() > 0) {
        start_->setValue(f.east_m.front(), f.north_m.front());
        end_->setValue(f.east_m.back(), f.north_m.back());
        start_->setVisible(true);
        end_->setVisible(true);
    }
    if (!hadResult) autoFit_ = true;
    if (autoFit_)
        fit();
    else
        applyView();
}

void TrajectoryPlot::setSelectedStep(int index) {
    if (!result_ || index < 0 || result_->trajectories[0].size() <= std::size_t(index) + 1) {
        selected_->setVisible(false);
    } else {
        const TrackXY& f = result_->trajectories[0];
        selected_->setValue(f.east_m[std::size_t(index) + 1], f.north_m[std::size_t(index) + 1]);
        selected_->setVisible(true);
    }
    scheduleReplot();
}

void TrajectoryPlot::setCursorTime(double t) {
    double e = 0, n = 0;
    if (result_ && std::isfinite(t) && result_->positionAt(t, AzimuthSource::Fused, e, n)) {
        cursor_->setValue(e, n);
        cursor_->setVisible(true);
    } else {
        cursor_->setVisible(false);
    }
    scheduleReplot();
}

void TrajectoryPlot::fit() {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    if (result_) {
        auto add = [&](const TrackXY& t) {
            for (std::size_t i = 0; i < t.size(); ++i) {
                x0 = std::min(x0, t.east_m[i]);
                x1 = std::max(x1, t.east_m[i]);
                y0 = std::min(y0, t.north_m[i]);
                y1 = std::max(y1, t.north_m[i]);
            }
        };
        for (const auto& t : result_->trajectories) add(t);
        add(result_->truthTrack);
    }
    if (!(x0 <= x1)) x0 = -5, x1 = 5, y0 = -5, y1 = 5;
    cx_ = (x0 + x1) / 2;
    cy_ = (y0 + y1) / 2;
    const double w = std::max(1, canvas()->width() - 20), h = std::max(1, canvas()->height() - 20);
    mPerPx_ = std::max({(x1 - x0 + 2.0) / w, (y1 - y0 + 2.0) / h, 1e-3});
    applyView();
}

void TrajectoryPlot::applyView() {
    const double w = std::max(1, canvas()->width()), h = std::max(1, canvas()->height());
    setAxisScale(QwtPlot::xBottom, cx_ - w / 2 * mPerPx_, cx_ + w / 2 * mPerPx_);
    setAxisScale(QwtPlot::yLeft, cy_ - h / 2 * mPerPx_, cy_ + h / 2 * mPerPx_);
    scheduleReplot();
}

void TrajectoryPlot::resizeEvent(QResizeEvent* e) {
    QwtPlot::resizeEvent(e);
    // The canvas gets its size in the layout pass: keep the aspect equal afterwards.
    QTimer::singleShot(0, this, [this] { autoFit_ ? fit() : applyView(); });
}

bool TrajectoryPlot::eventFilter(QObject* o, QEvent* e) {
    if (o != canvas()) return QwtPlot::eventFilter(o, e);
    switch (e->type()) {
        case QEvent::Resize:
            QTimer::singleShot(0, this, [this] { autoFit_ ? fit() : applyView(); });
            break;
        case QEvent::MouseButtonPress: {
            auto* me = static_cast<QMouseEvent*>(e);
            pressPos_ = me->pos();
            panning_ = true;
            moved_ = false;
            pressCx_ = cx_;
            pressCy_ = cy_;
            return true;
        }
        case QEvent::MouseMove: {
            if (!panning_) break;
            auto* me = static_cast<QMouseEvent*>(e);
            const QPoint d = me->pos() - pressPos_;
            if (d.manhattanLength() > 3) moved_ = true;
            if (moved_) {
                autoFit_ = false;
                cx_ = pressCx_ - d.x() * mPerPx_;
                cy_ = pressCy_ + d.y() * mPerPx_;
                applyView();
            }
            return true;
        }
        case QEvent::MouseButtonRelease: {
            auto* me = static_cast<QMouseEvent*>(e);
            if (panning_ && !moved_ && result_ && me->button() == Qt::LeftButton) {
                // The nearest step end on the fused track within 12 px.
                const TrackXY& f = result_->trajectories[0];
                const QwtScaleMap mx = canvasMap(QwtPlot::xBottom), my = canvasMap(QwtPlot::yLeft);
                int best = -1;
                double bestD = 12.0 * 12.0;
                for (std::size_t i = 1; i < f.size(); ++i) {
                    const double dx = mx.transform(f.east_m[i]) - me->pos().x();
                    const double dy = my.transform(f.north_m[i]) - me->pos().y();
                    if (dx * dx + dy * dy < bestD) {
                        bestD = dx * dx + dy * dy;
                        best = static_cast<int>(i) - 1;
                    }
                }
                if (best >= 0) emit stepClicked(best);
            }
            panning_ = false;
            return true;
        }
        case QEvent::MouseButtonDblClick:
            autoFit_ = true;
            fit();
            return true;
        case QEvent::Wheel: {
            auto* we = static_cast<QWheelEvent*>(e);
            const double steps = we->angleDelta().y() / 120.0;
            if (steps == 0) return true;
            const double f = std::pow(0.8, steps);
            const QwtScaleMap mx = canvasMap(QwtPlot::xBottom), my = canvasMap(QwtPlot::yLeft);
            const double px = mx.invTransform(we->position().x());
            const double py = my.invTransform(we->position().y());
            cx_ = px + (cx_ - px) * f;
            cy_ = py + (cy_ - py) * f;
            mPerPx_ = std::clamp(mPerPx_ * f, 1e-4, 1e4);
            autoFit_ = false;
            applyView();
            return true;
        }
        default:
            break;
    }
    return QwtPlot::eventFilter(o, e);
}

}  // namespace pednav::widgets
