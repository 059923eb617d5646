#include "pednav/widgets/plot_items.hpp"

#include <QFont>
#include <QPainter>
#include <algorithm>
#include <cmath>
#include <limits>

#include <qwt_scale_map.h>

namespace pednav::widgets {

DecimatedSeries::DecimatedSeries(const double* x, const double* y, std::size_t n,
                                 std::function<int()> canvasWidth)
    : x_(x), y_(y), n_(n), canvasWidth_(std::move(canvasWidth)), i0_(0), i1_(n) {
    computeBounds();
}

void DecimatedSeries::computeBounds() {
    if (n_ == 0) {
        bounds_ = QRectF();
        return;
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < n_; ++i) {
        if (!std::isfinite(y_[i])) continue;
        lo = std::min(lo, y_[i]);
        hi = std::max(hi, y_[i]);
    }
    if (!(lo <= hi)) lo = hi = 0.0;
    bounds_ = QRectF(x_[0], lo, x_[n_ - 1] - x_[0], hi - lo);
}

QPointF DecimatedSeries::sample(std::size_t i) const {
    if (decimated_) return points_[i];
    const std::size_t k = i0_ + i;
    return QPointF(x_[k], y_[k]);
}

void DecimatedSeries::setRectOfInterest(const QRectF& rect) {
    if (n_ == 0) return;
    const double a = rect.left(), b = rect.right();
    const double* first = std::lower_bound(x_, x_ + n_, a);
    const double* last = std::upper_bound(x_, x_ + n_, b);
    i0_ = static_cast<std::size_t>(first - x_);
    i1_ = static_cast<std::size_t>(last - x_);
    if (i0_ > 0) --i0_;  // one sample outside on each side: the line reaches the edge
    if (i1_ < n_) ++i1_;
    const int width = std::max(50, canvasWidth_ ? canvasWidth_() : 1000);
    const std::size_t visible = i1_ - i0_;
    decimated_ = visible > static_cast<std::size_t>(4 * width);
    points_.clear();
    if (!decimated_) return;
    // Min and max per pixel column, in the order they occur, plus the ends.
    const double x0 = x_[i0_], span = x_[i1_ - 1] - x0;
    points_.reserve(static_cast<std::size_t>(2 * width + 4));
    points_.emplace_back(x_[i0_], y_[i0_]);
    std::size_t i = i0_;
    for (int col = 0; col < width && i < i1_; ++col) {
        const double colEnd = x0 + span * (col + 1) / width;
        std::size_t iMin = i, iMax = i;
        for (; i < i1_ && (x_[i] <= colEnd || col == width - 1); ++i) {
            if (y_[i] < y_[iMin]) iMin = i;
            if (y_[i] > y_[iMax]) iMax = i;
        }
        if (iMin == iMax) {
            points_.emplace_back(x_[iMin], y_[iMin]);
        } else if (iMin < iMax) {
            points_.emplace_back(x_[iMin], y_[iMin]);
            points_.emplace_back(x_[iMax], y_[iMax]);
        } else {
            points_.emplace_back(x_[iMax], y_[iMax]);
            points_.emplace_back(x_[iMin], y_[iMin]);
        }
    }
    points_.emplace_back(x_[i1_ - 1], y_[i1_ - 1]);
}

BandItem::BandItem(const QString& title, int lanes)
    : QwtPlotItem(QwtText(title)), lanes_(std::max(1, lanes)) {
    setZ(5);
    setItemAttribute(QwtPlotItem::AutoScale, false);
}

void BandItem::setBands(std::vector<Band> bands) {
    bands_ = std::move(bands);
    bool sorted = true;
    maxLength_ = 0.0;
    for (std::size_t i = 0; i < bands_.size(); ++i) {
        maxLength_ = std::max(maxLength_, bands_[i].end_s - bands_[i].start_s);
        if (i > 0 && bands_[i].start_s < bands_[i - 1].start_s) sorted = false;
    }
    if (!sorted)  // draw() bisects the visible range
        std::stable_sort(bands_.begin(), bands_.end(),
                         [](const Band& a, const Band& b) { return a.start_s < b.start_s; });
    itemChanged();
}

void BandItem::setLegendColor(const QColor& color) {
    legendColor_ = color;
    setItemAttribute(QwtPlotItem::Legend, color.isValid());
    setLegendIconSize(QSize(14, 10));
    legendChanged();
}

QwtGraphic BandItem::legendIcon(int, const QSizeF& size) const {
    QwtGraphic g;
    g.setDefaultSize(size);
    g.setRenderHint(QwtGraphic::RenderPensUnscaled, true);
    QPainter p(&g);
    QColor c = legendColor_;
    c.setAlpha(std::max(c.alpha(), 160));
    p.fillRect(QRectF(0, 0, size.width(), size.height()), c);
    return g;
}

void BandItem::draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap&,
                    const QRectF& canvasRect) const {
    const double top = canvasRect.top() + canvasRect.height() * top_;
    const double height = canvasRect.height() * (bottom_ - top_);
    const double laneH = height / lanes_;
    painter->save();
    painter->setPen(outline_);
    // Visible time range (the scale may be inverted).
    const double ta = xMap.invTransform(canvasRect.left()),
                 tb = xMap.invTransform(canvasRect.right());
    const double t0 = std::min(ta, tb), t1 = std::max(ta, tb);
    const auto first = std::lower_bound(bands_.begin(), bands_.end(), t0 - maxLength_,
                                        [](const Band& b, double t) { return b.start_s < t; });
    for (auto it = first; it != bands_.end(); ++it) {
        const Band& b = *it;
        if (b.start_s > t1) break;
        if (b.end_s < t0 || b.start_s > t1) continue;
        double x0 = xMap.transform(b.start_s), x1 = xMap.transform(b.end_s);
        if (x1 - x0 < 1.0) x1 = x0 + 1.0;  // always visible
        const double y0 = top + laneH * std::clamp(b.lane, 0, lanes_ - 1);
        painter->setBrush(b.color);
        painter->drawRect(QRectF(QPointF(x0, y0), QPointF(x1, y0 + laneH)));
    }
    if (!laneLabels_.isEmpty()) {
        QFont f = painter->font();
        f.setPointSizeF(std::max(6.0, std::min(8.0, laneH * 0.55)));
        painter->setFont(f);
        painter->setPen(QColor(60, 60, 60));
        for (int l = 0; l < lanes_ && l < laneLabels_.size(); ++l) {
            const QRectF r(canvasRect.left() + 3, top + laneH * l, 120, laneH);
            painter->drawText(r, Qt::AlignLeft | Qt::AlignVCenter, laneLabels_[l]);
        }
    }
    painter->restore();
}

const Band* BandItem::bandAt(double t, int lane) const {
    for (const Band& b : bands_)
        if (t >= b.start_s && t <= b.end_s && (lane < 0 || b.lane == lane)) return &b;
    return nullptr;
}

TickItem::TickItem(const QString& title, const QColor& color)
    : QwtPlotItem(QwtText(title)), color_(color) {
    setZ(25);
    setItemAttribute(QwtPlotItem::AutoScale, false);
    setItemAttribute(QwtPlotItem::Legend, true);
    setLegendIconSize(QSize(14, 10));
}

void TickItem::setTimes(std::vector<double> times_s) {
    times_ = std::move(times_s);
    itemChanged();
}

void TickItem::draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap&,
                    const QRectF& canvasRect) const {
    const double ta = xMap.invTransform(canvasRect.left()),
                 tb = xMap.invTransform(canvasRect.right());
    auto a = std::lower_bound(times_.begin(), times_.end(), std::min(ta, tb));
    auto b = std::upper_bound(times_.begin(), times_.end(), std::max(ta, tb));
    painter->save();
    painter->setPen(QPen(color_, 1.5));
    const double y1 = canvasRect.bottom() - 1, y0 = y1 - height_;
    double lastX = -1e9;
    for (auto it = a; it != b; ++it) {
        const double x = xMap.transform(*it);
        if (x - lastX < 1.0) continue;  // one tick per pixel column
        painter->drawLine(QPointF(x, y0), QPointF(x, y1));
        lastX = x;
    }
    painter->restore();
}

QwtGraphic TickItem::legendIcon(int, const QSizeF& size) const {
    QwtGraphic g;
    g.setDefaultSize(size);
    QPainter p(&g);
    p.setPen(QPen(color_, 2));
    p.drawLine(QPointF(size.width() / 2, 0), QPointF(size.width() / 2, size.height()));
    return g;
}

double niceLength(double maxLength) {
    if (!(maxLength > 0)) return 0.0;
    const double p = std::pow(10.0, std::floor(std::log10(maxLength)));
    for (double m : {5.0, 2.0, 1.0})
        if (m * p <= maxLength) return m * p;
    return p;
}

ScaleBarItem::ScaleBarItem() {
    setZ(30);
    setItemAttribute(QwtPlotItem::AutoScale, false);
}

void ScaleBarItem::draw(QPainter* painter, const QwtScaleMap& xMap, const QwtScaleMap&,
                        const QRectF& canvasRect) const {
    const double pxPerM = std::abs(xMap.transform(1.0) - xMap.transform(0.0));
    if (!(pxPerM > 0)) return;
    const double len = niceLength(canvasRect.width() * 0.25 / pxPerM);
    lastLength_m_ = len;
    const double px = len * pxPerM;
    const QPointF a(canvasRect.left() + 16, canvasRect.bottom() - 16), b(a.x() + px, a.y());
    painter->save();
    painter->setPen(QPen(Qt::black, 2));
    painter->drawLine(a, b);
    painter->drawLine(a, a - QPointF(0, 5));
    painter->drawLine(b, b - QPointF(0, 5));
    painter->drawText(QRectF(a.x(), a.y() - 22, px, 16), Qt::AlignCenter,
                      len >= 1000 ? QString("%1 km").arg(len / 1000) : QString("%1 m").arg(len));
    painter->restore();
}

QwtText AzimuthScaleDraw::label(double v) const {
    double m = std::fmod(v, 360.0);
    if (m < 0) m += 360.0;
    if (std::abs(m - 360.0) < 1e-6) m = 0.0;
    return QwtText(QString::number(m, 'f', 0) + QChar(0x00B0));
}

}  // namespace pednav::widgets
