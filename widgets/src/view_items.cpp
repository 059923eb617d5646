// Pieces shared by the review and the live view (view_items.hpp).
#include "pednav/widgets/view_items.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_scale_draw.h>

namespace pednav::widgets {

QColor stepTypeColor(StepType t) {
    switch (t) {
        case StepType::Forward:
            return QColor(44, 160, 44);
        case StepType::Backward:
            return QColor(214, 39, 40);
        case StepType::Left:
            return QColor(148, 103, 189);
        case StepType::Right:
            return QColor(255, 127, 14);
        case StepType::Unknown:
            break;
    }
    return QColor(150, 150, 150);
}

void appendFlagBands(const std::vector<FlagInterval>& flags, std::vector<Band>& out) {
    const QColor kLanes[kDisturbanceTests] = {QColor(31, 119, 180), QColor(214, 39, 40),
                                              QColor(255, 127, 14), QColor(148, 103, 189),
                                              QColor(140, 86, 75),  QColor(23, 190, 207)};
    for (const FlagInterval& f : flags) {
        Band b;
        b.start_s = f.start_s;
        b.end_s = f.end_s;
        b.lane = static_cast<int>(f.test);
        b.color = kLanes[b.lane];
        b.color.setAlpha(70);
        b.label = QString::fromLatin1(disturbanceTestName(f.test));
        out.push_back(b);
    }
}

std::array<BandItem*, 5> attachStepBands(QwtPlot* plot) {
    std::array<BandItem*, 5> items{};
    for (int k = 0; k < 5; ++k) {
        const auto t = static_cast<StepType>(k);
        auto* b = new BandItem(QString::fromLatin1(stepTypeName(t)));
        b->setLegendColor(stepTypeColor(t));
        b->setVerticalExtent(0.93, 1.0);
        b->setZ(6);
        b->attach(plot);
        items[static_cast<std::size_t>(k)] = b;
    }
    return items;
}

void setStepBands(const std::array<BandItem*, 5>& items, const std::vector<Step>& steps,
                  std::size_t firstIndex, const std::array<std::size_t, 5>& counts,
                  const std::function<QString(std::size_t, const Step&)>& label) {
    std::vector<Band> bands[5];
    for (std::size_t i = 0; i < steps.size(); ++i) {
        const Step& s = steps[i];
        Band b;
        b.start_s = s.start_s;
        b.end_s = s.end_s;
        b.color = stepTypeColor(s.type);
        b.color.setAlpha((firstIndex + i) % 2 ? 150 : 230);
        b.label = label(firstIndex + i, s);
        bands[static_cast<int>(s.type)].push_back(b);
    }
    for (std::size_t k = 0; k < 5; ++k) {
        items[k]->setBands(std::move(bands[k]));
        items[k]->setLegendColor(counts[k] > 0 ? stepTypeColor(static_cast<StepType>(k))
                                               : QColor());
    }
}

int stepBandCount(const std::array<BandItem*, 5>& items) {
    int n = 0;
    for (const BandItem* b : items) n += static_cast<int>(b->bands().size());
    return n;
}

void blankRightAxis(QwtPlot* plot) {
    QwtScaleDraw* d = plot->axisScaleDraw(QwtPlot::yRight);
    d->enableComponent(QwtAbstractScaleDraw::Labels, false);
    d->enableComponent(QwtAbstractScaleDraw::Ticks, false);
    d->enableComponent(QwtAbstractScaleDraw::Backbone, false);
}

void fitAzimuthAxis(QwtPlot* plot, const std::vector<const QwtPlotCurve*>& curves) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const QwtPlotCurve* c : curves) {
        if (!c->data() || c->dataSize() == 0) continue;
        const QRectF b = c->boundingRect();
        lo = std::min(lo, b.top());
        hi = std::max(hi, b.bottom());
    }
    if (lo <= hi) {
        const double a = std::floor(lo / 90.0) * 90.0, b = std::ceil(hi / 90.0) * 90.0;
        const double step = (b - a) > 720 ? 180.0 : ((b - a) > 360 ? 90.0 : 45.0);
        plot->setAxisScale(QwtPlot::yLeft, a, std::max(b, a + 90.0), step);
    }
}

}  // namespace pednav::widgets
