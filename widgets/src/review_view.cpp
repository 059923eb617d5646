#include "pednav/widgets/review_view.hpp"

#include <QDataStream>
#include <QLabel>
#include <QSplitter>
#include <QTextBrowser>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>

#include <qwt_plot_curve.h>
#include <qwt_plot_legenditem.h>
#include <qwt_plot_marker.h>
#include <qwt_scale_draw.h>
#include <qwt_scale_engine.h>

#include "pednav/widgets/plot_items.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"

namespace pednav::widgets {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// First index with a finite value (traces are NaN before the heading is initialised).
std::size_t firstFinite(const std::vector<double>& v) {
    std::size_t i = 0;
    while (i < v.size() && !std::isfinite(v[i])) ++i;
    return i;
}

QString num(double v, int prec) {
    return std::isfinite(v) ? QString::number(v, 'f', prec) : QStringLiteral("–");
}

}  // namespace

ReviewView::ReviewView(QWidget* parent)
    : QWidget(parent), cursor_(std::numeric_limits<double>::quiet_NaN()) {
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(0, 0, 0, 0);
    hsplit_ = new QSplitter(Qt::Horizontal, this);
    timeSplit_ = new QSplitter(Qt::Vertical, hsplit_);
    sideSplit_ = new QSplitter(Qt::Vertical, hsplit_);
    layout->addWidget(hsplit_);

    accPlot_ = new TimePlot(tr("acceleration [m/s²]"), timeSplit_);
    magPlot_ = new TimePlot(tr("field [%1]").arg("µT"), timeSplit_);
    azPlot_ = new TimePlot(tr("azimuth"), timeSplit_);
    azPlot_->setAxisScaleDraw(QwtPlot::yLeft, new AzimuthScaleDraw);
    azPlot_->axisScaleDraw(QwtPlot::yLeft)->setMinimumExtent(44);
    azPlot_->setAxisTitle(QwtPlot::xBottom, tr("time [s]"));
    blankRightAxis(accPlot_);
    blankRightAxis(azPlot_);
    for (TimePlot* p : {accPlot_, magPlot_}) p->enableAxis(QwtPlot::xBottom, true);
    timeSplit_->setStretchFactor(0, 3);
    timeSplit_->setStretchFactor(1, 2);
    timeSplit_->setStretchFactor(2, 2);

    trajPlot_ = new TrajectoryPlot(sideSplit_);
    summary_ = new QTextBrowser(sideSplit_);
    summary_->setOpenLinks(false);
    summary_->setFrameShape(QFrame::NoFrame);
    summary_->viewport()->setAutoFillBackground(false);
    details_ = new QTextBrowser(sideSplit_);
    details_->setOpenLinks(false);
    details_->setPlaceholderText(tr("Click a step to see its evidence."));
    sideSplit_->setStretchFactor(0, 5);
    sideSplit_->setStretchFactor(1, 3);
    sideSplit_->setStretchFactor(2, 1);
    hsplit_->setStretchFactor(0, 3);
    hsplit_->setStretchFactor(1, 2);
    hsplit_->setSizes({600, 400});
    timeSplit_->setSizes({300, 220, 220});
    // The summary's rows need the room more than the evidence panel, empty until a step is
    // picked (a 1400 x 900 window shows all but the filter's second line).
    sideSplit_->setSizes({380, 330, 90});
    // Small minimum sizes: the window fits any screen, the splitters share the rest.
    for (QWidget* w : std::initializer_list<QWidget*>{accPlot_, magPlot_, azPlot_})
        w->setMinimumSize(160, 90);
    trajPlot_->setMinimumSize(160, 140);
    summary_->setMinimumSize(120, 60);
    details_->setMinimumSize(120, 60);
    // Items that live as long as the view.
    stepBands_ = attachStepBands(accPlot_);
    selectedBand_ = new BandItem(tr("selected step"));
    selectedBand_->setOutline(QPen(QColor(0, 0, 0, 120), 1.0));
    selectedBand_->setZ(4);
    selectedBand_->attach(accPlot_);
    flagBands_ = new BandItem(tr("disturbance flags"), 7);
    flagBands_->setLaneLabels(
        {"norm", "norm std", "h-norm std", "azimuth", "rate", "dip", "truth"});
    flagBands_->setZ(3);
    flagBands_->attach(magPlot_);
    updateTicks_ = new TickItem(tr("bias update"), QColor(44, 160, 44));
    updateTicks_->attach(azPlot_);

    for (TimePlot* p : timePlots()) {
        connect(p, &TimePlot::timeRangeRequested, this, &ReviewView::setTimeRange);
        connect(p, &TimePlot::fitRequested, this, &ReviewView::fitTime);
        connect(p, &TimePlot::cursorRequested, this, &ReviewView::setCursorTime);
        connect(p, &TimePlot::clicked, this, [this](double t, double) {
            if (!result_) return;
            const int i = result_->stepAt(t, 0.0);
            if (i >= 0) selectStep(i);
        });
    }
    accPlot_->setToolTipProvider([this](double t, double) { return stepTooltip(t); });
    azPlot_->setToolTipProvider([this](double t, double) { return stepTooltip(t); });
    magPlot_->setToolTipProvider([this](double t, double y) { return flagTooltip(t, y); });
    connect(trajPlot_, &TrajectoryPlot::stepClicked, this, [this](int i) { selectStep(i, true); });
    clear();
}

ReviewView::~ReviewView() = default;

void ReviewView::clearCurves() {
    for (QwtPlotCurve* c : curves_) delete c;
    for (QwtPlotCurve* c : rawCurves_) delete c;
    for (QwtPlotMarker* m : markers_) delete m;
    curves_.clear();
    rawCurves_.clear();
    markers_.clear();
}

void ReviewView::clear() {
    clearCurves();
    result_.reset();
    recording_.reset();
    for (BandItem* b : stepBands_) b->setBands({});
    selectedBand_->setBands({});
    flagBands_->setBands({});
    updateTicks_->setTimes({});
    trajPlot_->setResult(nullptr);
    selected_ = -1;
    cursor_ = kNaN;
    summary_->setHtml(tr("<i>No recording.</i>"));
    details_->clear();
    for (TimePlot* p : timePlots()) {
        p->setCursorTime(kNaN);
        p->scheduleReplot();
    }
}

void ReviewView::setResult(std::shared_ptr<const Recording> recording,
                           std::shared_ptr<const ProcessResult> result, const QString& filterText) {
    const bool sameRecording = recording_ && recording == recording_ && result_;
    const double keepT0 = timeMin(), keepT1 = timeMax();
    const double keepCursor = cursor_;
    const double keepSelected =
        (sameRecording && selected_ >= 0 && selected_ < int(result_->steps.size()))
            ? result_->steps[std::size_t(selected_)].start_s
            : kNaN;
    clearCurves();
    recording_ = std::move(recording);
    result_ = std::move(result);
    selected_ = -1;
    if (!result_ || result_->samples == 0) {
        clear();
        return;
    }
    dataT0_ = result_->time_s.front();
    dataT1_ = result_->time_s.back();
    // Short time labels on a clock far from zero; the bottom plot shown carries the title.
    const double origin = TimeScaleDraw::originFor(dataT0_);
    for (TimePlot* p : {accPlot_, magPlot_, azPlot_}) {
        p->setTimeOrigin(origin);
        p->setAxisTitle(QwtPlot::xBottom, QString());
    }
    buildAcceleration();
    buildMagnetic();
    buildAzimuth();
    magPlot_->setVisible(result_->hasCompass);
    azPlot_->setVisible(result_->hasHeading);
    TimePlot* bottom = result_->hasHeading ? azPlot_ : result_->hasCompass ? magPlot_ : accPlot_;
    if (result_->hasHeading || origin != 0.0)
        bottom->setAxisTitle(QwtPlot::xBottom, TimeScaleDraw::axisTitle(origin));
    trajPlot_->setResult(result_);
    filterText_ = filterText;
    updateSummary(filterText);
    if (sameRecording) {
        setTimeRange(keepT0, keepT1);
        if (std::isfinite(keepSelected)) selectStep(result_->stepAt(keepSelected, 1.0));
        cursor_ = kNaN;
        setCursorTime(keepCursor);
    } else {
        fitTime();
        cursor_ = kNaN;
        setCursorTime(kNaN);
        updateStepDetails();
    }
}

void ReviewView::buildAcceleration() {
    const ProcessResult& r = *result_;
    const int n = static_cast<int>(r.samples);
    TimePlot* p = accPlot_;
    auto width = [p] { return p->canvas()->width(); };
    const std::vector<double>* filtered[3] = {&r.frontal_ms2, &r.lateral_ms2, &r.vertical_ms2};
    const std::vector<double>* raw[3] = {&r.rawFrontal_ms2, &r.rawLateral_ms2, &r.rawVertical_ms2};
    const QString names[3] = {tr("frontal"), tr("lateral"), tr("vertical")};
    const QColor colors[3] = {kFrontalColor, kLateralColor, kVerticalColor};
    for (int k = 0; k < 3; ++k) {
        auto* c = new QwtPlotCurve(names[k]);
        c->setPen(colors[k], 1.0);
        c->setData(new DecimatedSeries(r.filteredTime_s.data(), filtered[k]->data(), std::size_t(n),
                                       width));
        c->setZ(22 - k);  // vertical (largest) underneath
        c->attach(p);
        curves_.push_back(c);
        auto* rc = new QwtPlotCurve(names[k] + tr(" (raw)"));
        QColor rcol = colors[k];
        rcol.setAlpha(90);
        rc->setPen(rcol, 1.0);
        rc->setData(new DecimatedSeries(r.time_s.data(), raw[k]->data(), std::size_t(n), width));
        rc->setZ(10 + k);
        if (showRaw_) rc->attach(p);
        rawCurves_.push_back(rc);
    }
    // Step bands, labelled with the step's index (the selection reads it back).
    setStepBands(stepBands_, r.steps, 0, r.stepCounts,
                 [](std::size_t i, const Step&) { return QString::number(i); });
    selectedBand_->setBands({});
    p->setAxisAutoScale(QwtPlot::yLeft, true);
    p->scheduleReplot();
}

void ReviewView::buildMagnetic() {
    const ProcessResult& r = *result_;
    TimePlot* p = magPlot_;
    std::vector<Band> bands;
    if (r.hasCompass && !r.magNorm.empty()) {
        const std::size_t n = r.magNorm.size();
        auto width = [p] { return p->canvas()->width(); };
        const QString unit =
            recording_ && recording_->find(ChannelKind::MagneticField)
                ? QString::fromStdString(recording_->find(ChannelKind::MagneticField)->unit)
                : QString("uT");
        const QString u = unit == "uT" ? QString("µT") : unit;
        QwtText lt(tr("field [%1]").arg(u));
        QFont lf = lt.font();
        lf.setPointSizeF(8.5);
        lt.setFont(lf);
        p->setAxisTitle(QwtPlot::yLeft, lt);
        // The stds are on the right axis (named in the legend: the axes stay aligned).

        struct Def {
            const std::vector<double>* v;
            QString name;
            QColor color;
            int axis;
            Qt::PenStyle style;
        };
        const Def defs[4] = {
            {&r.magNorm, tr("|B|"), QColor(31, 119, 180), QwtPlot::yLeft, Qt::SolidLine},
            {&r.magHnorm, tr("|B_h|"), QColor(23, 190, 207), QwtPlot::yLeft, Qt::SolidLine},
            {&r.magNormStd, tr("std |B| (right)"), QColor(214, 39, 40), QwtPlot::yRight,
             Qt::SolidLine},
            {&r.magHnormStd, tr("std |B_h| (right)"), QColor(255, 127, 14), QwtPlot::yRight,
             Qt::SolidLine}};
        for (const Def& d : defs) {
            auto* c = new QwtPlotCurve(d.name);
            c->setPen(QPen(d.color, 1.0, d.style));
            c->setYAxis(d.axis);
            c->setData(new DecimatedSeries(r.time_s.data(), d.v->data(), n, width));
            c->setZ(20);
            c->attach(p);
            curves_.push_back(c);
        }
        // Reference norm and the std thresholds: what the tests compare with.
        // Labels at three places along the line: the three lines are often close.
        auto hline = [&](double y, int axis, const QColor& color, const QString& label,
                         Qt::Alignment align) {
            if (!(std::isfinite(y) && y > 0)) return;
            auto* m = new QwtPlotMarker(label);
            m->setLineStyle(QwtPlotMarker::HLine);
            m->setLinePen(QPen(color, 1.0, Qt::DashLine));
            m->setYAxis(axis);
            m->setYValue(y);
            QwtText t(label);
            QFont f = t.font();
            f.setPointSizeF(7);
            t.setFont(f);
            t.setColor(color);
            m->setLabel(t);
            m->setLabelAlignment(align);
            m->setZ(15);
            m->attach(p);
            markers_.push_back(m);
        };
        hline(r.referenceNorm, QwtPlot::yLeft, QColor(31, 119, 180), tr("reference |B|"),
              Qt::AlignRight | Qt::AlignBottom);
        if (r.normStdThreshold > 0)
            hline(r.normStdThreshold, QwtPlot::yRight, QColor(214, 39, 40), tr("std |B| threshold"),
                  Qt::AlignRight | Qt::AlignTop);
        if (r.hnormStdThreshold > 0)
            hline(r.hnormStdThreshold, QwtPlot::yRight, QColor(255, 127, 14),
                  tr("std |B_h| threshold"), Qt::AlignHCenter | Qt::AlignTop);
        appendFlagBands(r.flags, bands);
        if (recording_)
            appendLaneBands(recording_->truth.disturbances, 6, QColor(0, 0, 0, 45),
                            tr("truth disturbance"), bands);
        p->setAxisAutoScale(QwtPlot::yLeft, true);
        p->setAxisAutoScale(QwtPlot::yRight, true);
    }
    flagBands_->setBands(std::move(bands));
    p->scheduleReplot();
}

void ReviewView::buildAzimuth() {
    const ProcessResult& r = *result_;
    TimePlot* p = azPlot_;
    if (r.hasHeading) {
        auto width = [p] { return p->canvas()->width(); };
        struct Def {
            const std::vector<double>* v;
            QString name;
            QColor color;
            double w;
        };
        const Def defs[3] = {{&r.gyro_deg, tr("gyro"), kGyroColor, 1.0},
                             {&r.compass_deg, tr("compass"), kCompassColor, 1.0},
                             {&r.fused_deg, tr("fused"), kFusedColor, 1.6}};
        int z = 20;
        for (const Def& d : defs) {
            const std::size_t i0 = firstFinite(*d.v);
            if (i0 >= d.v->size()) continue;
            auto* c = new QwtPlotCurve(d.name);
            c->setPen(d.color, d.w);
            c->setData(new DecimatedSeries(r.time_s.data() + i0, d.v->data() + i0, d.v->size() - i0,
                                           width));
            c->setZ(z++);
            c->attach(p);
            curves_.push_back(c);
        }
        std::vector<const QwtPlotCurve*> shown;
        for (const QwtPlotCurve* c : curves_)
            if (c->plot() == p) shown.push_back(c);
        fitAzimuthAxis(p, shown);
    }
    updateTicks_->setTimes(r.hasHeading ? r.biasUpdates_s : std::vector<double>{});
    p->scheduleReplot();
}

int ReviewView::stepMarkerCount() const {
    return stepBandCount(stepBands_);
}

void ReviewView::setShowRaw(bool on) {
    if (on == showRaw_) return;
    showRaw_ = on;
    for (QwtPlotCurve* c : rawCurves_) {
        if (on)
            c->attach(accPlot_);
        else
            c->detach();
    }
    accPlot_->scheduleReplot();
}

void ReviewView::setTimeRange(double t0, double t1) {
    if (!(t1 > t0)) return;
    // Keep the range within the data (with a little margin) and at least 0.2 s wide.
    const double span = std::max(dataT1_ - dataT0_, 0.2);
    double w = std::clamp(t1 - t0, 0.2, span * 1.05);
    double c = 0.5 * (t0 + t1);
    c = std::clamp(c, dataT0_ - 0.025 * span + w / 2, dataT1_ + 0.025 * span - w / 2);
    if (w >= span * 1.05) c = 0.5 * (dataT0_ + dataT1_);
    for (TimePlot* p : timePlots()) p->setTimeRange(c - w / 2, c + w / 2);
    emit timeRangeChanged(c - w / 2, c + w / 2);
}

double ReviewView::timeMin() const {
    return accPlot_->timeMin();
}
double ReviewView::timeMax() const {
    return accPlot_->timeMax();
}

void ReviewView::fitTime() {
    const double span = std::max(dataT1_ - dataT0_, 0.2);
    setTimeRange(dataT0_ - 0.01 * span, dataT1_ + 0.01 * span);
}

void ReviewView::zoomTime(double factor) {
    const double t0 = timeMin(), t1 = timeMax();
    const double c =
        std::isfinite(cursor_) && cursor_ >= t0 && cursor_ <= t1 ? cursor_ : 0.5 * (t0 + t1);
    setTimeRange(c - (c - t0) * factor, c + (t1 - c) * factor);
}

void ReviewView::panTime(double fraction) {
    const double d = (timeMax() - timeMin()) * fraction;
    setTimeRange(timeMin() + d, timeMax() + d);
}

void ReviewView::setCursorTime(double t) {
    if (t == cursor_) return;
    cursor_ = t;
    for (TimePlot* p : timePlots()) p->setCursorTime(t);
    trajPlot_->setCursorTime(t);
    emit cursorMoved(t);
}

void ReviewView::selectStep(int index, bool centre) {
    if (!result_ || index < 0 || index >= int(result_->steps.size())) index = -1;
    selected_ = index;
    if (index >= 0) {
        const Step& s = result_->steps[std::size_t(index)];
        Band b;
        b.start_s = s.start_s;
        b.end_s = s.end_s;
        b.color = stepTypeColor(s.type);
        b.color.setAlpha(45);
        selectedBand_->setBands({b});
        if (centre) {
            const double w = timeMax() - timeMin();
            const double c = 0.5 * (s.start_s + s.end_s);
            if (c < timeMin() || c > timeMax()) setTimeRange(c - w / 2, c + w / 2);
            setCursorTime(s.end_s);
        }
    } else {
        selectedBand_->setBands({});
    }
    accPlot_->scheduleReplot();
    trajPlot_->setSelectedStep(index);
    updateStepDetails();
    emit stepSelected(index);
}

void ReviewView::selectAdjacentStep(int delta) {
    if (!result_ || result_->steps.empty()) return;
    int i = selected_;
    if (i < 0) {
        // From the cursor (or the start of the visible range).
        const double t = std::isfinite(cursor_) ? cursor_ : timeMin();
        i = result_->stepAt(t, 1e9);
        if (i < 0) i = 0;
    } else {
        i += delta;
    }
    selectStep(std::clamp(i, 0, int(result_->steps.size()) - 1), true);
}

QString ReviewView::stepTooltip(double t) const {
    if (!result_) return {};
    const int i = result_->stepAt(t, 0.0);
    if (i < 0) return {};
    const Step& s = result_->steps[std::size_t(i)];
    return tr("<b>step %1</b>: %2, %3–%4 s, %5 m<br>axis %6, area density %7 (threshold %8) "
              "m/s²<br>click to select")
        .arg(i + 1)
        .arg(stepTypeName(s.type))
        .arg(s.start_s, 0, 'f', 2)
        .arg(s.end_s, 0, 'f', 2)
        .arg(s.length_m, 0, 'f', 2)
        .arg(stepAxisName(s.evidence.axis))
        .arg(s.evidence.areaDensity_ms2, 0, 'f', 3)
        .arg(s.evidence.areaThreshold_ms2, 0, 'f', 3);
}

QString ReviewView::flagTooltip(double t, double) const {
    if (!result_) return {};
    QStringList raised;
    for (const Band& b : flagBands_->bands())
        if (t >= b.start_s && t <= b.end_s) raised << b.label;
    QString s;
    // The field values under the mouse.
    const auto& ts = result_->time_s;
    if (!result_->magNorm.empty() && !ts.empty()) {
        const auto it = std::lower_bound(ts.begin(), ts.end(), t);
        const std::size_t k = std::min<std::size_t>(std::size_t(it - ts.begin()), ts.size() - 1);
        s = tr("t %1 s: |B| %2, |B_h| %3, std %4 / %5")
                .arg(ts[k], 0, 'f', 2)
                .arg(result_->magNorm[k], 0, 'f', 2)
                .arg(result_->magHnorm[k], 0, 'f', 2)
                .arg(result_->magNormStd[k], 0, 'f', 3)
                .arg(result_->magHnormStd[k], 0, 'f', 3);
    }
    if (!raised.isEmpty()) s += tr("<br>raised: <b>%1</b>").arg(raised.join(", "));
    return s;
}

void ReviewView::updateSummary(const QString& filterText) {
    const ProcessResult& r = *result_;
    QString h = "<table cellspacing=0 cellpadding=1>";
    auto row = [&h](const QString& k, const QString& v) {
        h += "<tr><td><b>" + k + "</b>&nbsp;&nbsp;</td><td>" + v + "</td></tr>";
    };
    row(tr("Duration"), tr("%1 s (%2 samples at %3 Hz%4)")
                            .arg(r.duration_s, 0, 'f', 1)
                            .arg(r.samples)
                            .arg(r.rate_hz, 0, 'f', 1)
                            .arg(r.resampled ? tr(", resampled") : QString()));
    row(tr("Distance"), tr("%1 m").arg(r.distance_m, 0, 'f', 1));
    row(tr("Steps"), tr("%1: %2 forward, %3 backward, %4 left, %5 right")
                         .arg(r.steps.size())
                         .arg(r.stepCounts[0])
                         .arg(r.stepCounts[1])
                         .arg(r.stepCounts[2])
                         .arg(r.stepCounts[3]));
    if (r.mountingCheck.mismatch)
        row(tr("Mounting?"),
            tr("<b>%1</b>: steps may be typed sideways or backward. Check Mounting (auto learns "
               "the axis) and, with a calibration profile, its frontal axis.")
                .arg(QString::fromStdString(mountingCheckMessage(r.mountingCheck, r.mounting))
                         .toHtmlEscaped()));
    for (const std::string& w : r.recordingWarnings)
        row(tr("Recording?"), tr("%1.").arg(QString::fromStdString(w).toHtmlEscaped()));
    if (r.handlingDropped > 0)
        row(tr("Not counted"),
            (r.handlingDropped == 1 ? tr("1 step") : tr("%1 steps").arg(r.handlingDropped)) +
                tr(" at a walk's edge: the unit was being handled (it tilted by more than "
                   "%1° within the step)")
                    .arg(r.handlingTiltChange_deg, 0, 'f', 0));
    if (r.hasHeading) {
        row(tr("Disturbed"), r.hasCompass ? tr("%1 % of the time after the reference period")
                                                .arg(100.0 * r.heading.disturbedFraction, 0, 'f', 1)
                                          : tr("no magnetometer"));
        const HeadingReference& ref = r.heading.reference;
        if (ref.ended)
            row(tr("Reference"),
                tr("%1–%2 s, %3%4")
                    .arg(ref.start_s, 0, 'f', 1)
                    .arg(ref.end_s, 0, 'f', 1)
                    .arg(ref.still ? tr("still") : tr("<b>in motion</b>"))
                    .arg(std::isfinite(ref.gyroBias_dps)
                             ? tr(", gyro bias %1 °/s").arg(ref.gyroBias_dps, 0, 'f', 2)
                             : QString()));
        row(tr("Bias updates"), QString::number(r.biasUpdates_s.size()));
        row(tr("End (fused)"), tr("%1 m E, %2 m N")
                                   .arg(num(r.heading.end_east_m[0], 1))
                                   .arg(num(r.heading.end_north_m[0], 1)));
        const HeadingEvaluation& ev = r.heading.evaluation;
        if (ev.hasPositions)
            row(tr("End error"), tr("fused %1 m, compass %2 m, gyro %3 m (truth path %4 m)")
                                     .arg(num(ev.endError_m[0], 2))
                                     .arg(num(ev.endError_m[1], 2))
                                     .arg(num(ev.endError_m[2], 2))
                                     .arg(num(ev.distance_m, 1)));
    } else {
        row(tr("Heading"), tr("no magnetometer and no gyro: steps only"));
    }
    row(tr("Filter"), filterText.isEmpty() ? QString(fusionMethodName(r.fusion)) : filterText);
    h += "</table>";
    summary_->setHtml(h);
}

QString ReviewView::summaryText() const {
    return summary_->toPlainText();
}
QString ReviewView::stepDetailsText() const {
    return details_->toPlainText();
}

void ReviewView::updateStepDetails() {
    if (!result_ || selected_ < 0) {
        details_->setHtml(QString());
        return;
    }
    const Step& s = result_->steps[std::size_t(selected_)];
    const StepEvidence& e = s.evidence;
    QString h = tr("<b style='color:%1'>Step %2 of %3: %4</b><br>")
                    .arg(stepTypeColor(s.type).darker(130).name())
                    .arg(selected_ + 1)
                    .arg(result_->steps.size())
                    .arg(stepTypeName(s.type));
    h += "<table cellspacing=0 cellpadding=1>";
    auto row = [&h](const QString& k, const QString& v) {
        h += "<tr><td>" + k + "&nbsp;&nbsp;</td><td>" + v + "</td></tr>";
    };
    row(tr("time"), tr("%1 – %2 s (%3 s)")
                        .arg(s.start_s, 0, 'f', 3)
                        .arg(s.end_s, 0, 'f', 3)
                        .arg(s.end_s - s.start_s, 0, 'f', 3));
    row(tr("length"), tr("%1 m, direction offset %2°")
                          .arg(s.length_m, 0, 'f', 3)
                          .arg(s.directionOffset_deg, 0, 'f', 0));
    if (e.boutEdge) row(tr("bout edge"), tr("first or last step of its bout (shorter, §9)"));
    if (std::isfinite(e.turn_deg))
        row(tr("turn"), e.turnLengthFactor < 1.0
                            ? tr("%1° over the step: length × %2 (a turning step covers less "
                                 "ground)")
                                  .arg(e.turn_deg, 0, 'f', 0)
                                  .arg(e.turnLengthFactor, 0, 'f', 2)
                            : tr("%1° over the step").arg(e.turn_deg, 0, 'f', 0));
    row(tr("segmented on"), stepAxisName(e.axis));
    if (e.missedCrossing)
        row(tr("segmentation"),
            tr("a vertical window split in two: a mean crossing the hysteresis missed"));
    row(tr("area density"), tr("%1 m/s² (threshold %2)")
                                .arg(e.areaDensity_ms2, 0, 'f', 3)
                                .arg(e.areaThreshold_ms2, 0, 'f', 3));
    row(tr("frontal lead"), tr("%1 s").arg(e.frontalLead_s, 0, 'f', 3));
    if (std::isfinite(e.phase_deg)) row(tr("frontal phase"), tr("%1°").arg(e.phase_deg, 0, 'f', 1));
    if (std::isfinite(e.turnRate_dps))
        row(tr("turn rate"), e.turning ? tr("%1 °/s: a turning step, forward whatever its phase")
                                             .arg(e.turnRate_dps, 0, 'f', 0)
                                       : tr("%1 °/s").arg(e.turnRate_dps, 0, 'f', 0));
    row(tr("tilt change"), tr("%1° across the step").arg(e.tiltChange_deg, 0, 'f', 1));
    row(tr("slopes"), tr("rise %1, fall %2 m/s³")
                          .arg(e.riseSlope_ms3, 0, 'f', 2)
                          .arg(e.fallSlope_ms3, 0, 'f', 2));
    row(tr("slope method says"), stepTypeName(e.slopeType));
    row(tr("max position"), QString::number(e.maxPosition, 'f', 2));
    row(tr("ranges f/l/v"), tr("%1 / %2 / %3 m/s²")
                                .arg(e.frontalRange_ms2, 0, 'f', 2)
                                .arg(e.lateralRange_ms2, 0, 'f', 2)
                                .arg(e.verticalRange_ms2, 0, 'f', 2));
    row(tr("strength"), QString::number(e.strength, 'f', 2));
    row(tr("correction"), stepCorrectionName(e.correction));
    if (result_->hasHeading && std::size_t(selected_) < result_->heading.steps.size()) {
        const StepPose& p = result_->heading.steps[std::size_t(selected_)];
        row(tr("azimuth"), tr("fused %1°, compass %2°, gyro %3°")
                               .arg(num(p.azimuth_deg[0], 1))
                               .arg(num(p.azimuth_deg[1], 1))
                               .arg(num(p.azimuth_deg[2], 1)));
        row(tr("position"),
            tr("%1 m E, %2 m N").arg(num(p.east_m[0], 2)).arg(num(p.north_m[0], 2)));
    }
    h += "</table>";
    details_->setHtml(h);
}

QByteArray ReviewView::saveLayout() const {
    QByteArray out;
    QDataStream ds(&out, QIODevice::WriteOnly);
    ds << hsplit_->saveState() << timeSplit_->saveState() << sideSplit_->saveState();
    return out;
}

void ReviewView::restoreLayout(const QByteArray& state) {
    if (state.isEmpty()) return;
    QDataStream ds(state);
    QByteArray a, b, c;
    ds >> a >> b >> c;
    if (ds.status() != QDataStream::Ok) return;
    hsplit_->restoreState(a);
    timeSplit_->restoreState(b);
    sideSplit_->restoreState(c);
}

}  // namespace pednav::widgets
