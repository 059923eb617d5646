#include "pednav/widgets/live_view.hpp"

#include <QSplitter>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include <qwt_plot_curve.h>
#include <qwt_plot_marker.h>
#include <qwt_scale_draw.h>

#include "pednav/widgets/plot_items.hpp"
#include "pednav/widgets/review_view.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"

namespace pednav::widgets {

namespace {

enum Curve { Frontal, Lateral, Vertical, Norm, Gyro, Compass, Fused, CurveCount };

/// Start of the trailing finite run of `v` (after the last NaN): a restart or the
/// reference period leaves NaN, which a polyline must not contain.
std::size_t trailingFiniteStart(const std::vector<double>& v) {
    std::size_t i = v.size();
    while (i > 0 && std::isfinite(v[i - 1])) --i;
    return i;
}

}  // namespace

LiveView::LiveView(QWidget* parent) : QWidget(parent) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    auto* hsplit = new QSplitter(Qt::Horizontal, this);
    auto* timeSplit = new QSplitter(Qt::Vertical, hsplit);
    layout->addWidget(hsplit);
    accPlot_ = new TimePlot(tr("acceleration [m/s²]"), timeSplit);
    magPlot_ = new TimePlot(tr("field [µT]"), timeSplit);
    azPlot_ = new TimePlot(tr("azimuth"), timeSplit);
    azPlot_->setAxisScaleDraw(QwtPlot::yLeft, new AzimuthScaleDraw);
    azPlot_->axisScaleDraw(QwtPlot::yLeft)->setMinimumExtent(44);
    azPlot_->setAxisTitle(QwtPlot::xBottom, tr("device time [s]"));
    for (TimePlot* p : timePlots()) {
        p->setMinimumSize(160, 90);
        blankRightAxis(p);  // no right axis here
    }
    trajPlot_ = new TrajectoryPlot(hsplit);
    trajPlot_->setMinimumSize(160, 140);
    hsplit->setStretchFactor(0, 3);
    hsplit->setStretchFactor(1, 2);
    hsplit->setSizes({600, 400});

    curves_.resize(CurveCount);
    curves_[Frontal] = addCurve(accPlot_, tr("frontal"), kFrontalColor, 1.0, 22);
    curves_[Lateral] = addCurve(accPlot_, tr("lateral"), kLateralColor, 1.0, 21);
    curves_[Vertical] = addCurve(accPlot_, tr("vertical"), kVerticalColor, 1.0, 20);
    curves_[Norm] = addCurve(magPlot_, tr("|B|"), QColor(31, 119, 180), 1.0, 20);
    curves_[Gyro] = addCurve(azPlot_, tr("gyro"), kGyroColor, 1.0, 20);
    curves_[Compass] = addCurve(azPlot_, tr("compass"), kCompassColor, 1.0, 21);
    curves_[Fused] = addCurve(azPlot_, tr("fused"), kFusedColor, 1.6, 22);

    stepBands_ = attachStepBands(accPlot_);
    flagBands_ = new BandItem(tr("disturbance flags"), 7);
    flagBands_->setLaneLabels(
        {"norm", "norm std", "h-norm std", "azimuth", "rate", "dip", "disturbed"});
    flagBands_->setZ(3);
    flagBands_->attach(magPlot_);
    // Dropouts of the link, on every time plot: what the plots bridge is not data.
    for (TimePlot* p : timePlots()) {
        auto* g = new BandItem(tr("no data"));
        g->setLegendColor(QColor());
        g->setZ(2);
        g->attach(p);
        gapBands_.push_back(g);
    }
    refNorm_ = new QwtPlotMarker(tr("reference |B|"));
    refNorm_->setLineStyle(QwtPlotMarker::HLine);
    refNorm_->setLinePen(QPen(QColor(31, 119, 180), 1.0, Qt::DashLine));
    refNorm_->setZ(15);
    refNorm_->setVisible(false);
    refNorm_->attach(magPlot_);

    for (TimePlot* p : timePlots()) {
        connect(p, &TimePlot::timeRangeRequested, this, [this](double t0, double t1) {
            setFollowing(false);
            setTimeRange(t0, t1);
        });
        connect(p, &TimePlot::fitRequested, this, [this] { setFollowing(true); });
    }
    clear();
}

LiveView::~LiveView() = default;

QwtPlotCurve* LiveView::addCurve(TimePlot* p, const QString& name, const QColor& color,
                                 double width, int z) {
    auto* c = new QwtPlotCurve(name);
    c->setPen(color, width);
    c->setZ(z);
    c->attach(p);
    return c;
}

void LiveView::setFollowing(bool on) {
    if (on == following_) return;
    following_ = on;
    emit followingChanged(on);
}

void LiveView::setTimeRange(double t0, double t1) {
    for (TimePlot* p : timePlots()) {
        p->setTimeRange(t0, t1);
        p->scheduleReplot();
    }
}

void LiveView::setTimeOrigin(double origin_s) {
    for (TimePlot* p : timePlots()) p->setTimeOrigin(origin_s);
    azPlot_->setAxisTitle(QwtPlot::xBottom,
                          tr("device %1").arg(TimeScaleDraw::axisTitle(origin_s)));
}

void LiveView::clear() {
    for (QwtPlotCurve* c : curves_) c->setSamples(QVector<QPointF>{});
    shown_ = LiveTraces{};
    for (BandItem* b : stepBands_) b->setBands({});
    flagBands_->setBands({});
    for (BandItem* g : gapBands_) g->setBands({});
    refNorm_->setVisible(false);
    trajPlot_->setResult(nullptr);
    trackedSteps_ = ~std::size_t(0);
    timeOrigin_ = std::numeric_limits<double>::quiet_NaN();
    setTimeOrigin(0.0);
    for (TimePlot* p : timePlots()) {
        p->setTimeRange(0.0, window_s_);
        p->scheduleReplot();
    }
}

void LiveView::refresh(const LiveProcessor& lp) {
    // A copy the curves can wrap until the next refresh: the processor's columns reallocate
    // and shift (trimming) with every push, and Qt may repaint at any time in between.
    // Assignment reuses the capacity: ~8,000 rows × 9 columns, a memcpy per refresh.
    shown_ = lp.traces();
    const LiveTraces& traces = shown_;
    window_s_ = lp.settings().window_s;
    const std::size_t n = traces.size();
    if (!std::isfinite(timeOrigin_) && n > 0) {
        timeOrigin_ = TimeScaleDraw::originFor(traces.time_s.front());
        setTimeOrigin(timeOrigin_);
    }
    auto wrap = [n](TimePlot* p, QwtPlotCurve* c, const std::vector<double>& x,
                    const std::vector<double>& y, bool trailingOnly) {
        const std::size_t i0 = trailingOnly ? trailingFiniteStart(y) : 0;
        auto width = [p] { return p->canvas()->width(); };
        c->setData(new DecimatedSeries(x.data() + i0, y.data() + i0, n - i0, width));
    };
    wrap(accPlot_, curves_[Frontal], traces.filteredTime_s, traces.frontal_ms2, false);
    wrap(accPlot_, curves_[Lateral], traces.filteredTime_s, traces.lateral_ms2, false);
    wrap(accPlot_, curves_[Vertical], traces.filteredTime_s, traces.vertical_ms2, false);
    wrap(magPlot_, curves_[Norm], traces.time_s, traces.magNorm, true);
    wrap(azPlot_, curves_[Gyro], traces.time_s, traces.gyro_deg, true);
    wrap(azPlot_, curves_[Compass], traces.time_s, traces.compass_deg, true);
    wrap(azPlot_, curves_[Fused], traces.time_s, traces.fused_deg, true);

    fitAzimuthAxis(azPlot_, {curves_[Gyro], curves_[Compass], curves_[Fused]});

    // Steps as they are confirmed (numbered over the whole session).
    setStepBands(stepBands_, lp.steps(), lp.poses().size() - lp.steps().size(), lp.stepCounts(),
                 [this](std::size_t i, const Step& s) {
                     return tr("step %1 (%2)").arg(i).arg(stepTypeName(s.type));
                 });

    // Flags: one lane per test, the overall output in the last lane.
    std::vector<Band> flags;
    appendFlagBands(lp.flagIntervals(), flags);
    appendLaneBands(lp.disturbedIntervals(), 6, QColor(0, 0, 0, 60),
                    tr("disturbed: compass not used"), flags);
    flagBands_->setBands(std::move(flags));
    std::vector<Band> gaps;
    for (const TimeInterval& g : lp.gaps()) {
        Band b;
        b.start_s = g.start_s;
        b.end_s = g.end_s;
        b.color = QColor(120, 120, 120, 60);
        b.label = g.label == "restart" ? tr("no data: the link was silent (processing restarted)")
                  : g.label == "restart_heading_kept"
                      ? tr("no data: the link was silent (steps restarted, heading kept)")
                      : tr("no data: bridged by interpolation");
        gaps.push_back(b);
    }
    // The acceleration traces are on the step clock (filter delay removed): so is their gap.
    std::vector<Band> accGaps = gaps;
    for (Band& b : accGaps) {
        b.start_s -= lp.filterDelay_s();
        b.end_s -= lp.filterDelay_s();
    }
    gapBands_[0]->setBands(std::move(accGaps));
    for (std::size_t i = 1; i < gapBands_.size(); ++i) gapBands_[i]->setBands(gaps);
    const double ref = lp.referenceNorm();
    refNorm_->setVisible(std::isfinite(ref) && ref > 0.0);
    if (refNorm_->isVisible()) refNorm_->setYValue(ref);
    magPlot_->setVisible(lp.hasCompass() || n == 0);

    // The trajectory: rebuilt only when a step was added (one point per step).
    if (lp.poses().size() != trackedSteps_) {
        trackedSteps_ = lp.poses().size();
        auto r = std::make_shared<ProcessResult>();
        r->trajectories = lp.trajectories();
        if (!lp.hasCompass()) r->trajectories[1] = TrackXY{};
        if (!lp.hasGyro()) r->trajectories[2] = TrackXY{};
        r->hasHeading = lp.hasCompass() || lp.hasGyro();
        r->hasCompass = lp.hasCompass();
        r->hasGyro = lp.hasGyro();
        trajPlot_->setResult(std::move(r));
    }

    if (following_ && n > 0) {
        const double t1 = std::max(traces.time_s.back(), traces.time_s.front() + window_s_);
        setTimeRange(t1 - window_s_, t1);
    } else {
        for (TimePlot* p : timePlots()) p->scheduleReplot();
    }
}

int LiveView::stepMarkerCount() const {
    return stepBandCount(stepBands_);
}

std::size_t LiveView::curvePoints(const QString& name) const {
    for (const QwtPlotCurve* c : curves_)
        if (c->title().text() == name) return c->data() ? c->data()->size() : 0;
    return 0;
}

}  // namespace pednav::widgets
