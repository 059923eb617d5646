#include "pednav/widgets/settings_panel.hpp"

#include <cmath>

#include <QComboBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QScrollArea>
#include <QScrollBar>
#include <QToolButton>
#include <QVBoxLayout>

namespace pednav::widgets {

namespace {
const char* kMountings[] = {"from recording", "auto", "+x", "-x", "+y", "-y", "+z", "-z"};
}

SettingsPanel::SettingsPanel(QWidget* parent) : QWidget(parent) {
    auto* outer = new QVBoxLayout(this);
    outer->setContentsMargins(0, 0, 0, 0);
    auto* scroll = new QScrollArea(this);
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    scroll->setMinimumHeight(80);
    auto* inner = new QWidget(scroll);
    auto* v = new QVBoxLayout(inner);
    v->setContentsMargins(4, 4, 4, 4);
    scroll->setWidget(inner);
    outer->addWidget(scroll);

    auto group = [&](const QString& title) {
        auto* g = new QGroupBox(title, inner);
        auto* f = new QFormLayout(g);
        f->setFieldGrowthPolicy(QFormLayout::AllNonFixedFieldsGrow);
        f->setContentsMargins(6, 6, 6, 6);
        f->setVerticalSpacing(3);
        v->addWidget(g);
        return f;
    };

    // Frames and pre-processing (§2-3).
    QFormLayout* pre = group(tr("Pre-processing (§2–3)"));
    mounting_ = new QComboBox(inner);
    for (const char* m : kMountings) mounting_->addItem(tr(m));
    mounting_->setToolTip(
        tr("Which sensor axis points forward; \"from recording\" uses the "
           "file's mounting (auto when it states none), as pednav-cli does."));
    pre->addRow(tr("Mounting"), mounting_);
    connect(mounting_, qOverload<int>(&QComboBox::currentIndexChanged), this,
            &SettingsPanel::emitChanged);
    addField(pre, "lowPassCutoff_hz", tr("Low-pass cut-off [Hz]"),
             tr("Butterworth cut-off of the acceleration (published: 4 Hz)"), 0.5, 20, 0.5, 1,
             [](PipelineSettings& s) -> double& { return s.steps.lowPassCutoff_hz; });
    addField(pre, "gravityCutoff_hz", tr("Gravity low-pass [Hz]"),
             tr("Slow low-pass giving the vertical (§2)"), 0.01, 2, 0.05, 2,
             [](PipelineSettings& s) -> double& { return s.steps.gravityCutoff_hz; });

    // Steps (§5-9).
    QFormLayout* st = group(tr("Steps (§5–9)"));
    addField(st, "lateralWindow_s", tr("Lateral window [s]"),
             tr("Centred sliding-minimum window, typical lateral step duration"), 0.2, 3, 0.05, 2,
             [](PipelineSettings& s) -> double& { return s.steps.lateralWindow_s; });
    addField(st, "verticalHysteresisFraction", tr("Vertical hysteresis"),
             tr("Mean-crossing hysteresis, fraction of the recent mean |vertical|"), 0.0, 1.0, 0.05,
             2, [](PipelineSettings& s) -> double& { return s.steps.verticalHysteresisFraction; });
    addField(st, "minStepDuration_s", tr("Min step duration [s]"),
             tr("Shorter steps are degenerate"), 0.05, 1.5, 0.05, 2,
             [](PipelineSettings& s) -> double& { return s.steps.minStepDuration_s; });
    addField(st, "maxStepDuration_s", tr("Max step duration [s]"),
             tr("Longer \"steps\" are pauses"), 0.5, 5, 0.1, 2,
             [](PipelineSettings& s) -> double& { return s.steps.maxStepDuration_s; });
    addField(st, "areaDensityFactor", tr("Area density factor"),
             tr("Frontal double detections: keep when density ≥ factor × recent mean (§7)"), 0.0,
             1.0, 0.05, 2,
             [](PipelineSettings& s) -> double& { return s.steps.areaDensityFactor; });
    addField(st, "lateralMinRange_ms2", tr("Lateral min range [m/s²]"),
             tr("Minimum lateral range of a lateral step (§7)"), 0.0, 5, 0.1, 2,
             [](PipelineSettings& s) -> double& { return s.steps.lateralMinRange_ms2; });
    addField(st, "lengthK", tr("Step length K"),
             tr("L = K·(a_max − a_min)^¼; 0: from the walker height (§9)"), 0.0, 2.0, 0.01, 3,
             [](PipelineSettings& s) -> double& { return s.steps.lengthK; });

    // Disturbance tests (§10), after the reference period that gives their references.
    QFormLayout* dt = group(tr("Disturbance tests (§10)"));
    addField(dt, "referenceWindow_s", tr("Reference, at most [s]"),
             tr("The still stretch before the walk gives the gyro bias, the vertical and the "
                "field references; motion ends it, at the latest after this (docs/heading.md)"),
             0.5, 60, 0.5, 1,
             [](PipelineSettings& s) -> double& { return s.heading.referenceWindow_s; });
    addField(dt, "referenceMotionMargin_s", tr("Reference margin [s]"),
             tr("Left out of the reference before the motion that ends it (the trunk turns "
                "before the first step shows)"),
             0.0, 2.0, 0.1, 2,
             [](PipelineSettings& s) -> double& { return s.heading.referenceMotionMargin_s; });
    addField(dt, "stillGyroTolerance_dps", tr("Still, gyro [°/s]"),
             tr("Motion when the angular rate differs from its mean over the stretch by more "
                "than this; 0: off"),
             0.0, 200, 1.0, 1,
             [](PipelineSettings& s) -> double& { return s.heading.stillGyroTolerance_dps; });
    addField(dt, "stdWindow_s", tr("Std window [s]"), tr("Moving window of tests 2 and 3"), 0.1, 10,
             0.1, 2,
             [](PipelineSettings& s) -> double& { return s.heading.disturbance.stdWindow_s; });
    addField(
        dt, "normTolerance_pct", tr("1 norm tolerance [%]"),
        tr("Flag when ||B| − ref| exceeds this % of the reference norm"), 0.1, 50, 0.5, 1,
        [](PipelineSettings& s) -> double& { return s.heading.disturbance.normTolerance_pct; });
    addField(
        dt, "normStdThreshold_pct", tr("2 norm std [%]"),
        tr("Flag when std(|B|) exceeds this % of the reference norm"), 0.1, 50, 0.1, 2,
        [](PipelineSettings& s) -> double& { return s.heading.disturbance.normStdThreshold_pct; });
    addField(
        dt, "hnormStdThreshold_pct", tr("3 h-norm std [%]"),
        tr("Flag when std(|B_h|) exceeds this % of the reference horizontal norm"), 0.1, 50, 0.1, 2,
        [](PipelineSettings& s) -> double& { return s.heading.disturbance.hnormStdThreshold_pct; });
    addField(dt, "azimuthBase_deg", tr("4 azimuth base [°]"),
             tr("Compass vs gyro change threshold = base + factor·σ_gyro"), 0.1, 45, 0.5, 1,
             [](PipelineSettings& s) -> double& { return s.heading.disturbance.azimuthBase_deg; });
    addField(
        dt, "rateThreshold_dps", tr("5 rate [°/s]"),
        tr("Flag when the compass and gyro rates differ by more than this"), 0.1, 90, 0.5, 1,
        [](PipelineSettings& s) -> double& { return s.heading.disturbance.rateThreshold_dps; });
    addField(dt, "dipTolerance_deg", tr("6 dip tolerance [°]"),
             tr("Flag when the dip differs from the reference by more than this"), 0.1, 45, 0.5, 1,
             [](PipelineSettings& s) -> double& { return s.heading.disturbance.dipTolerance_deg; });

    // Fusion (§11-13).
    QFormLayout* fu = group(tr("Fusion (§11–13)"));
    fusion_ = new QComboBox(inner);
    fusion_->addItem(tr("exponential (§12)"));
    fusion_->addItem(tr("Kalman (§13)"));
    fu->addRow(tr("Filter"), fusion_);
    connect(fusion_, qOverload<int>(&QComboBox::currentIndexChanged), this,
            &SettingsPanel::emitChanged);
    addField(fu, "alpha", tr("α (exponential)"),
             tr("Exponential correlation of the bias update, 0..1 (1: ignore the compass)"), 0.0,
             1.0, 0.05, 2,
             [](PipelineSettings& s) -> double& { return s.heading.exponential.alpha; });
    addField(fu, "gyroErrorTolerance_deg", tr("Update tolerance [°]"),
             tr("Exponential: update when the propagated gyro std exceeds this"), 0.01, 10, 0.05, 2,
             [](PipelineSettings& s) -> double& {
                 return s.heading.exponential.gyroErrorTolerance_deg;
             });
    addField(fu, "kalmanCompassSigma_deg", tr("Compass σ, Kalman [°]"),
             tr("Observation std of the smoothed compass"), 0.1, 30, 0.5, 1,
             [](PipelineSettings& s) -> double& { return s.heading.kalman.compassSigma_deg; });
    addField(fu, "kalmanObservationInterval_s", tr("Observation interval [s]"),
             tr("Kalman: one compass observation every this"), 0.05, 10, 0.1, 2,
             [](PipelineSettings& s) -> double& { return s.heading.kalman.observationInterval_s; });
    addField(fu, "declination_deg", tr("Declination [°]"),
             tr("True = magnetic + declination (the recording's value when it states one)"), -180,
             180, 0.5, 1, [](PipelineSettings& s) -> double& { return s.heading.declination_deg; });

    // Calibration profile (§14).
    auto* cg = new QGroupBox(tr("Calibration profile"), inner);
    auto* cl = new QVBoxLayout(cg);
    cl->setContentsMargins(6, 6, 6, 6);
    auto* row = new QHBoxLayout;
    profile_ = new QLineEdit(cg);
    profile_->setPlaceholderText(tr("none (raw magnetometer)"));
    profile_->setClearButtonEnabled(true);
    auto* browse = new QToolButton(cg);
    browse->setText(tr("…"));
    browse->setToolTip(tr("Choose a calibration profile (JSON)"));
    row->addWidget(profile_, 1);
    row->addWidget(browse);
    cl->addLayout(row);
    profileStatus_ = new QLabel(cg);
    profileStatus_->setWordWrap(true);
    profileStatus_->setStyleSheet("color: #555");
    cl->addWidget(profileStatus_);
    v->addWidget(cg);
    connect(browse, &QToolButton::clicked, this, &SettingsPanel::browseProfileRequested);
    connect(profile_, &QLineEdit::editingFinished, this, &SettingsPanel::emitChanged);
    connect(profile_, &QLineEdit::textChanged, this, [this](const QString& t) {
        if (t.isEmpty()) emitChanged();
    });

    auto* reset = new QPushButton(tr("Restore defaults"), inner);
    connect(reset, &QPushButton::clicked, this, [this] {
        setSettings(PipelineSettings{});
        mounting_->setCurrentIndex(0);
        emitChanged();
    });
    v->addWidget(reset);
    v->addStretch(1);
    applyToWidgets(base_);
    // Wide enough for every label and field: the horizontal scroll bar is off, so a
    // narrower panel would cut the fields off at its right edge.
    setMinimumWidth(inner->minimumSizeHint().width() +
                    scroll->verticalScrollBar()->sizeHint().width() + 2);
}

SettingsPanel::~SettingsPanel() = default;

void SettingsPanel::addField(QFormLayout* form, const QString& key, const QString& label,
                             const QString& tip, double min, double max, double step, int decimals,
                             std::function<double&(PipelineSettings&)> ref) {
    auto* b = new QDoubleSpinBox(this);
    b->setRange(min, max);
    b->setSingleStep(step);
    b->setDecimals(decimals);
    b->setKeyboardTracking(false);  // typing re-runs once, on Enter or focus out
    b->setToolTip(tip);
    b->setObjectName(key);
    form->addRow(label, b);
    connect(b, qOverload<double>(&QDoubleSpinBox::valueChanged), this, &SettingsPanel::emitChanged);
    fields_.push_back({key, b, std::move(ref)});
}

void SettingsPanel::emitChanged() {
    if (!updating_) emit changed();
}

PipelineSettings SettingsPanel::settings() const {
    PipelineSettings s = base_;
    for (const Field& f : fields_) f.ref(s) = f.box->value();
    s.heading.fusion =
        fusion_->currentIndex() == 1 ? FusionMethod::Kalman : FusionMethod::Exponential;
    const int m = mounting_->currentIndex();
    s.mountingFromRecording = m == 0;
    if (m > 0) s.steps.mounting = mountingFromName(kMountings[m]).value_or(Mounting::Auto);
    return s;
}

void SettingsPanel::applyToWidgets(const PipelineSettings& s) {
    updating_ = true;
    PipelineSettings c = s;
    for (const Field& f : fields_) f.box->setValue(f.ref(c));
    fusion_->setCurrentIndex(s.heading.fusion == FusionMethod::Kalman ? 1 : 0);
    int m = 0;
    if (!s.mountingFromRecording)
        for (int i = 1; i < 8; ++i)
            if (mountingFromName(kMountings[i]) == s.steps.mounting) m = i;
    mounting_->setCurrentIndex(m);
    updating_ = false;
}

void SettingsPanel::setSettings(const PipelineSettings& s) {
    base_ = s;
    applyToWidgets(s);
}

QString SettingsPanel::profilePath() const {
    return profile_->text().trimmed();
}

void SettingsPanel::setProfilePath(const QString& path) {
    updating_ = true;
    profile_->setText(path);
    updating_ = false;
}

void SettingsPanel::setProfileStatus(const QString& text) {
    profileStatus_->setText(text);
}

QVariantMap SettingsPanel::values() const {
    QVariantMap v;
    // Only what differs from the defaults, at the box's precision: a saved session then
    // follows a later change of a default it never touched.
    PipelineSettings defaults;
    for (const Field& f : fields_) {
        const double tolerance = 0.5 * std::pow(10.0, -f.box->decimals());
        if (std::abs(f.box->value() - f.ref(defaults)) > tolerance) v[f.key] = f.box->value();
    }
    v["fusion"] = fusion_->currentIndex() == 1 ? "kalman" : "exponential";
    v["mounting"] = QString(kMountings[mounting_->currentIndex()]);
    v["profile"] = profilePath();
    return v;
}

void SettingsPanel::setValues(const QVariantMap& v) {
    updating_ = true;
    PipelineSettings defaults;
    for (const Field& f : fields_)
        f.box->setValue(v.contains(f.key) ? v.value(f.key).toDouble() : f.ref(defaults));
    if (v.contains("fusion")) fusion_->setCurrentIndex(v.value("fusion").toString() == "kalman");
    if (v.contains("mounting")) {
        const QString m = v.value("mounting").toString();
        for (int i = 0; i < 8; ++i)
            if (m == kMountings[i]) mounting_->setCurrentIndex(i);
    }
    if (v.contains("profile")) profile_->setText(v.value("profile").toString());
    updating_ = false;
}

QDoubleSpinBox* SettingsPanel::spinBox(const QString& key) const {
    for (const Field& f : fields_)
        if (f.key == key) return f.box;
    return nullptr;
}

}  // namespace pednav::widgets
