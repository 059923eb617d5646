#include "pednav/widgets/recording_view.hpp"

#include "pednav/widgets/time_plot.hpp"

#include <qwt_legend.h>
#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_plot_grid.h>
#include <qwt_plot_magnifier.h>
#include <qwt_plot_marker.h>
#include <qwt_plot_panner.h>
#include <qwt_plot_zoomer.h>
#include <qwt_scale_div.h>
#include <qwt_scale_draw.h>
#include <qwt_scale_widget.h>
#include <QVBoxLayout>

namespace pednav::widgets {

namespace {

const QColor kAxisColors[] = {QColor(214, 39, 40), QColor(44, 160, 44), QColor(31, 119, 180)};

QString channelTitle(const Channel& c) {
    switch (c.kind) {
        case ChannelKind::Acceleration:
            return QObject::tr("Acceleration [%1]").arg(QString::fromStdString(c.unit));
        case ChannelKind::AngularRate:
            return QObject::tr("Angular rate [%1]").arg(QString::fromStdString(c.unit));
        case ChannelKind::MagneticField:
            return QObject::tr("Magnetic field [%1]").arg(QString::fromStdString(c.unit));
        case ChannelKind::Pressure:
            return QObject::tr("Pressure [%1]").arg(QString::fromStdString(c.unit));
    }
    return QString::fromStdString(c.name);
}

}  // namespace

RecordingView::RecordingView(QWidget* parent) : QWidget(parent) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    layout->setSpacing(2);
}

RecordingView::~RecordingView() = default;

void RecordingView::clearPlots() {
    for (QwtPlot* p : plots_) delete p;
    plots_.clear();
}

int RecordingView::curveCount() const {
    int n = 0;
    for (const QwtPlot* p : plots_) n += p->itemList(QwtPlotItem::Rtti_PlotCurve).size();
    return n;
}

void RecordingView::setRecording(std::shared_ptr<const Recording> recording) {
    clearPlots();
    recording_ = std::move(recording);
    if (!recording_ || recording_->size() == 0) return;
    const Recording& rec = *recording_;
    const double* t = rec.time_s.data();
    const int n = static_cast<int>(rec.size());
    const double origin = TimeScaleDraw::originFor(rec.time_s.front());  // short time labels
    for (const Channel& ch : rec.channels) {
        auto* plot = new QwtPlot(this);
        plot->setMinimumSize(160, 80);  // the window fits small screens
        plot->setCanvasBackground(Qt::white);
        plot->setAxisTitle(QwtPlot::yLeft, channelTitle(ch));
        auto* timeDraw = new TimeScaleDraw;
        timeDraw->setOrigin(origin);
        plot->setAxisScaleDraw(QwtPlot::xBottom, timeDraw);
        plot->setAxisTitle(QwtPlot::xBottom, TimeScaleDraw::axisTitle(origin));
        plot->insertLegend(new QwtLegend(), QwtPlot::RightLegend);
        plot->axisScaleDraw(QwtPlot::yLeft)->setMinimumExtent(48);  // aligned x axes
        auto* grid = new QwtPlotGrid;
        grid->setPen(QColor(220, 220, 220), 0.0, Qt::DotLine);
        grid->attach(plot);
        for (std::size_t a = 0; a < ch.axes.size(); ++a) {
            auto* curve = new QwtPlotCurve(QString::fromStdString(ch.name + "_" + ch.axisNames[a]));
            curve->setPen(kAxisColors[a % 3], 1.0);
            curve->setRenderHint(QwtPlotItem::RenderAntialiased, false);
            curve->setPaintAttribute(QwtPlotCurve::FilterPoints, true);
            curve->setRawSamples(t, ch.axes[a].data(), n);  // wraps, does not copy
            curve->attach(plot);
        }
        if (ch.kind == ChannelKind::Acceleration) {
            for (const TruthStep& s : rec.truth.steps) {
                auto* m = new QwtPlotMarker;
                m->setLineStyle(QwtPlotMarker::VLine);
                m->setLinePen(QColor(120, 120, 120, 160), 0.0, Qt::DashLine);
                m->setXValue(s.time_s);
                m->attach(plot);
            }
        }
        auto* panner = new QwtPlotPanner(plot->canvas());
        panner->setMouseButton(Qt::MiddleButton);
        new QwtPlotMagnifier(plot->canvas());
        auto* zoomer = new QwtPlotZoomer(plot->canvas());
        zoomer->setTrackerMode(QwtPicker::AlwaysOn);
        connect(plot->axisWidget(QwtPlot::xBottom), &QwtScaleWidget::scaleDivChanged, this,
                [this, plot] { syncX(plot); });
        plot->setAxisScale(QwtPlot::xBottom, rec.time_s.front(), rec.time_s.back());
        layout()->addWidget(plot);
        plots_.push_back(plot);
    }
}

void RecordingView::syncX(QwtPlot* source) {
    if (syncing_) return;
    syncing_ = true;
    const QwtScaleDiv& div = source->axisScaleDiv(QwtPlot::xBottom);
    for (QwtPlot* p : plots_) {
        if (p == source) continue;
        p->setAxisScale(QwtPlot::xBottom, div.lowerBound(), div.upperBound());
        p->replot();
    }
    syncing_ = false;
}

}  // namespace pednav::widgets
