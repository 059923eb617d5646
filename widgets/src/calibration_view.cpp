// The calibration view (issue 5; calibration_view.hpp).
#include "pednav/widgets/calibration_view.hpp"

#include <qwt_plot.h>
#include <qwt_plot_curve.h>
#include <qwt_symbol.h>
#include <Eigen/Dense>
#include <QHBoxLayout>
#include <QLabel>
#include <QPainter>
#include <QPainterPath>
#include <QPushButton>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

namespace pednav::widgets {

using namespace pednav::calibration;

namespace {
constexpr double kPi = 3.14159265358979323846;

QColor verdictColour(Verdict v) {
    switch (v) {
        case Verdict::Good:
            return QColor(30, 140, 60);
        case Verdict::Marginal:
            return QColor(200, 140, 0);
        case Verdict::Bad:
            return QColor(190, 30, 30);
    }
    return Qt::gray;
}
}  // namespace

CoverageRing::CoverageRing(QWidget* parent) : QWidget(parent) {
    setMinimumSize(120, 120);
}

void CoverageRing::setBins(const std::vector<int>& counts, int minPerBin, int bands) {
    counts_ = counts;
    minPerBin_ = minPerBin;
    bands_ = std::max(1, bands);
    filled_ = 0;
    for (int c : counts_) filled_ += c >= minPerBin_ ? 1 : 0;
    update();
}

void CoverageRing::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.setRenderHint(QPainter::Antialiasing);
    const int side = std::min(width(), height()) - 8;
    const QRectF outer((width() - side) / 2.0, (height() - side) / 2.0, side, side);
    if (counts_.empty()) {
        p.setPen(Qt::gray);
        p.drawEllipse(outer);
        return;
    }
    const int perBand = static_cast<int>(counts_.size()) / bands_;
    const double ringWidth = side * 0.35 / bands_;
    for (int b = 0; b < bands_; ++b) {
        const double inset = b * ringWidth;
        const QRectF r = outer.adjusted(inset, inset, -inset, -inset);
        for (int k = 0; k < perBand; ++k) {
            const int c = counts_[static_cast<std::size_t>(b * perBand + k)];
            // Sector k spans azimuth [k, k+1)·360/perBand from −180°; north up, clockwise.
            const double a0 = -180.0 + 360.0 * k / perBand;
            QPainterPath path;
            const double start = 90.0 - a0;  // Qt: counter-clockwise from 3 o'clock
            const double span = -360.0 / perBand;
            path.arcMoveTo(r, start);
            path.arcTo(r, start, span);
            const QRectF in = r.adjusted(ringWidth, ringWidth, -ringWidth, -ringWidth);
            path.arcTo(in, start + span, -span);
            path.closeSubpath();
            p.setPen(QPen(Qt::white, 1));
            p.setBrush(c >= minPerBin_ ? QColor(40, 120, 200) : QColor(220, 220, 220));
            p.drawPath(path);
        }
    }
    p.setPen(Qt::black);
    p.drawText(outer, Qt::AlignCenter,
               QString("%1 %").arg(100.0 * filled_ / counts_.size(), 0, 'f', 0));
}

CalibrationView::CalibrationView(QWidget* parent)
    : QWidget(parent), calibrator_(std::make_unique<Calibrator>(settings_)) {
    auto* top = new QHBoxLayout(this);
    plotBox_ = new QWidget(this);
    new QHBoxLayout(plotBox_);
    top->addWidget(plotBox_, 3);
    auto* side = new QVBoxLayout;
    ring_ = new CoverageRing(this);
    verdict_ = new QLabel(this);
    verdict_->setObjectName("verdict");
    QFont f = verdict_->font();
    f.setPointSizeF(f.pointSizeF() * 1.6);
    f.setBold(true);
    verdict_->setFont(f);
    metrics_ = new QLabel(this);
    metrics_->setObjectName("metrics");
    reasons_ = new QLabel(this);
    reasons_->setWordWrap(true);
    accept_ = new QPushButton(tr("Accept"), this);
    retry_ = new QPushButton(tr("Retry"), this);
    auto* buttons = new QHBoxLayout;
    buttons->addWidget(accept_);
    buttons->addWidget(retry_);
    side->addWidget(ring_);
    side->addWidget(verdict_);
    side->addWidget(metrics_);
    side->addWidget(reasons_, 1);
    side->addLayout(buttons);
    top->addLayout(side, 1);
    connect(accept_, &QPushButton::clicked, this, [this] { emit accepted(result()); });
    connect(retry_, &QPushButton::clicked, this, [this] {
        reset();
        emit retryRequested();
    });
    rebuildPlots();
    refresh();
}

CalibrationView::~CalibrationView() = default;

const CalibrationResult& CalibrationView::result() const {
    return calibrator_->result();
}

void CalibrationView::setSettings(const CalibrationSettings& settings) {
    settings_ = settings;
    calibrator_ = std::make_unique<Calibrator>(settings_);
    sinceBatchRefit_ = 0;
    rebuildPlots();
    refresh();
}

void CalibrationView::reset() {
    // Back to the live settings (a recording was fed without intermediate refits).
    calibrator_ = std::make_unique<Calibrator>(settings_);
    sinceBatchRefit_ = 0;
    refresh();
}

void CalibrationView::setRecording(const Recording& rec) {
    const Channel* mag = rec.find(ChannelKind::MagneticField);
    settings_.magUnitIsMicroTesla = !mag || mag->unit == "uT";
    // The whole recording at once, one refit at the end: the same result as
    // calibrateRecording() (and `pednav-cli calibrate`), without the O(N²)
    // intermediate refits or their effect on the verdict hysteresis.
    // Levelling::Auto is decided on the whole recording, as calibrateRecording() does.
    calibrator_ =
        std::make_unique<Calibrator>(Calibrator::fitBatch(samplesFromRecording(rec), settings_));
    sinceBatchRefit_ = 0;
    rebuildPlots();
    refresh();
}

void CalibrationView::addSamples(const std::vector<ImuSample>& batch) {
    bool refreshed = calibrator_->addBatch(batch);
    // After a recording the calibrator refits only on demand: keep the live
    // cadence of `refitEvery` here.
    if (calibrator_->settings().refitEvery == 0 && settings_.refitEvery > 0) {
        sinceBatchRefit_ += batch.size();
        if (Calibrator::refitDue(settings_, sinceBatchRefit_, calibrator_->sampleCount())) {
            calibrator_->refit();
            sinceBatchRefit_ = 0;
            refreshed = true;
        }
    }
    if (refreshed) refresh();
}

void CalibrationView::refit() {
    calibrator_->refit();
    refresh();
}

void CalibrationView::rebuildPlots() {
    for (auto* p : plots_) delete p;
    plots_.clear();
    sampleCurves_.clear();
    fitCurves_.clear();
    const bool horizontal = isHorizontalModel(calibrator_->settings().model);
    const QStringList titles =
        horizontal ? QStringList{"level x / y"} : QStringList{"x / y", "x / z", "y / z"};
    for (const QString& t : titles) {
        auto* plot = new QwtPlot(plotBox_);
        plot->setTitle(t);
        plot->setCanvasBackground(Qt::white);
        auto* dots = new QwtPlotCurve("samples");
        dots->setStyle(QwtPlotCurve::Dots);
        dots->setPen(QPen(QColor(40, 120, 200), 2));
        dots->attach(plot);
        auto* fit = new QwtPlotCurve("fit");
        fit->setPen(QPen(QColor(190, 30, 30), 2));
        fit->attach(plot);
        plotBox_->layout()->addWidget(plot);
        plots_.push_back(plot);
        sampleCurves_.push_back(dots);
        fitCurves_.push_back(fit);
    }
}

void CalibrationView::refresh() {
    const CalibrationResult& r = calibrator_->result();
    const bool horizontal = isHorizontalModel(calibrator_->settings().model);
    const auto& samples = calibrator_->samples();
    const int axes[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (std::size_t p = 0; p < plots_.size(); ++p) {
        QVector<double> xs, ys;
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const ImuSample& s = samples[i];
            if (!s.mag.allFinite()) continue;
            const Eigen::Vector3d v =
                horizontal ? Eigen::Vector3d(calibrator_->levellingOfSample(i) * s.mag) : s.mag;
            xs.push_back(v[axes[p][0]]);
            ys.push_back(v[axes[p][1]]);
        }
        sampleCurves_[p]->setSamples(xs, ys);
        QVector<double> fx, fy;
        if (r.valid) {
            // Points of the fitted surface: o + W⁻¹·R·u, u on a unit circle of the plot plane.
            const Eigen::Matrix3d Winv = r.fit.matrix.inverse();
            for (int k = 0; k <= 180; ++k) {
                const double a = 2 * kPi * k / 180;
                Eigen::Vector3d u = Eigen::Vector3d::Zero();
                u[axes[p][0]] = std::cos(a);
                u[axes[p][1]] = std::sin(a);
                const Eigen::Vector3d v = r.fit.offset + Winv * (r.fit.radius * u);
                fx.push_back(v[axes[p][0]]);
                fy.push_back(v[axes[p][1]]);
            }
        }
        fitCurves_[p]->setSamples(fx, fy);
        plots_[p]->replot();
    }
    const auto& st = calibrator_->settings();
    ring_->setBins(r.binCounts, st.minSamplesPerBin, horizontal ? 1 : st.sphereBands);
    verdict_->setText(r.samples == 0 ? tr("waiting for samples")
                                     : QString(verdictName(r.verdict)).toUpper());
    verdict_->setStyleSheet(QString("color: %1").arg(verdictColour(r.verdict).name()));
    const QString residual = std::isfinite(r.swayFreeResidualPct)
                                 ? tr("%1 % (%2 % beyond the sway)")
                                       .arg(r.residualPct, 0, 'f', 2)
                                       .arg(r.swayFreeResidualPct, 0, 'f', 2)
                                 : QString("%1 %").arg(r.residualPct, 0, 'f', 2);
    const QString model = horizontal ? QString("%1, levelled %2")
                                           .arg(compassModelName(r.model))
                                           .arg(r.levelling == Levelling::EachSample
                                                    ? tr("sample by sample (a hand-turned unit)")
                                                    : tr("by the walk's one tilt"))
                                     : QString(compassModelName(r.model));
    metrics_->setText(QString("model %1\nresidual %2\ncoverage %3 %\nfield %4 (dip %5°)\n"
                              "heading error ≈ %6°\ncondition %7\nsamples %8 (inliers %9)")
                          .arg(model)
                          .arg(residual)
                          .arg(r.coveragePct, 0, 'f', 0)
                          .arg(r.fieldNorm, 0, 'f', 1)
                          .arg(r.dip_deg, 0, 'f', 1)
                          .arg(r.headingError_deg, 0, 'f', 2)
                          .arg(r.condition, 0, 'g', 3)
                          .arg(static_cast<qulonglong>(r.samples))
                          .arg(static_cast<qulonglong>(r.inliers)));
    QStringList why;
    for (const auto& m : r.reasons) why << QString::fromStdString("• " + m);
    for (const auto& m : r.warnings) why << QString::fromStdString("⚠ " + m);
    reasons_->setText(why.join("\n"));
    accept_->setEnabled(r.valid && r.verdict != Verdict::Bad);
    emit resultChanged();
}

}  // namespace pednav::widgets
