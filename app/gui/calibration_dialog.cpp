#include "calibration_dialog.hpp"

#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QSettings>
#include <QVBoxLayout>

#include <cmath>

#include "pednav/calibration/profile.hpp"
#include "pednav/calibration/walk_calibration.hpp"
#include "pednav/widgets/calibration_view.hpp"

namespace pednav::app {

CalibrationDialog::CalibrationDialog(std::shared_ptr<const Recording> recording, QWidget* parent)
    : QDialog(parent), recording_(std::move(recording)) {
    build();
}

CalibrationDialog::CalibrationDialog(QWidget* parent) : QDialog(parent), live_(true) {
    build();
}

void CalibrationDialog::build() {
    setWindowTitle(live_ ? tr("Calibrate compass (live)") : tr("Calibrate compass"));
    auto* layout = new QVBoxLayout(this);
    auto* top = new QHBoxLayout;
    top->addWidget(new QLabel(tr("Model:"), this));
    model_ = new QComboBox(this);
    for (auto m : {calibration::CompassModel::Ellipse2DRotated,
                   calibration::CompassModel::Ellipse2D, calibration::CompassModel::Ellipsoid})
        model_->addItem(QString::fromLatin1(calibration::compassModelName(m)), static_cast<int>(m));
    model_->setToolTip(
        tr("ellipse2d-rotated: levelled horizontal field, soft iron (default)\n"
           "ellipse2d: bias and scale per axis (published)\n"
           "ellipsoid: full 3-D fit, for a unit tumbled by hand"));
    top->addWidget(model_);
    top->addStretch(1);
    layout->addLayout(top);
    view_ = new widgets::CalibrationView(this);
    layout->addWidget(view_, 1);
    connect(model_, qOverload<int>(&QComboBox::currentIndexChanged), this,
            &CalibrationDialog::rerun);
    connect(view_, &widgets::CalibrationView::retryRequested, this, &CalibrationDialog::rerun);
    connect(view_, &widgets::CalibrationView::accepted, this, &CalibrationDialog::onAccepted);
    resize(900, 640);
    rerun();
}

void CalibrationDialog::rerun() {
    calibration::CalibrationSettings s;
    s.model = static_cast<calibration::CompassModel>(model_->currentData().toInt());
    if (recording_) {
        const Channel* mag = recording_->find(ChannelKind::MagneticField);
        s.magUnitIsMicroTesla = mag && mag->unit == "uT";
    }
    if (live_) {
        s.magUnitIsMicroTesla = true;  // docs/protocol.md: the link's field is in µT
        liveRec_ = Recording{};        // a new walk starts with the new settings
        magHold_.reset();
    }
    view_->setSettings(s);
    if (recording_ && recording_->has(ChannelKind::MagneticField)) view_->setRecording(*recording_);
}

void CalibrationDialog::addLiveSamples(const QVector<LinkSample>& batch) {
    if (!live_ || batch.isEmpty()) return;
    // imu: the frames with a field of their own (the compass fit); walk: every frame with
    // an acceleration, a slower magnetometer's last field held within 0.5 s (ChannelHold,
    // as the recorder and the live processing do), so that the walk keeps the unit's rate.
    std::vector<calibration::ImuSample> imu, walk;
    imu.reserve(std::size_t(batch.size()));
    walk.reserve(std::size_t(batch.size()));
    for (const LinkSample& raw : batch) {
        LinkSample s = raw;
        magHold_.apply(s, s.deviceTime_s, kMagX, kMagZ + 1);
        calibration::ImuSample m;
        m.time_s = s.deviceTime_s;
        m.acc_mps2 = {s.values[kAccX], s.values[kAccY], s.values[kAccZ]};
        m.mag = {s.values[kMagX], s.values[kMagY], s.values[kMagZ]};
        const Eigen::Vector3d g(s.values[kGyroX], s.values[kGyroY], s.values[kGyroZ]);
        if (g.allFinite()) {
            m.gyro_rps = g;
        } else if (std::isfinite(g.z())) {
            m.gyro_rps = {0.0, 0.0, g.z()};
            m.gyroVerticalOnly = true;
        }
        if (!m.acc_mps2.allFinite() || !m.mag.allFinite()) continue;
        walk.push_back(m);
        if (std::isfinite(raw.values[kMagX]) && std::isfinite(raw.values[kMagY]) &&
            std::isfinite(raw.values[kMagZ]))
            imu.push_back(m);
    }
    if (walk.empty()) return;
    // The walk as a recording, for the step calibration at Accept (§9, walk_calibration.hpp).
    if (liveRec_.channels.empty()) {
        const bool gyro3 = walk.front().gyro_rps.allFinite() && !walk.front().gyroVerticalOnly;
        const bool gyroZ = walk.front().gyroVerticalOnly;
        liveRec_.meta.sourceFormat = "live";
        liveRec_.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        if (gyro3) liveRec_.addChannel(ChannelKind::AngularRate, "rad/s", {"x", "y", "z"});
        if (gyroZ) liveRec_.addChannel(ChannelKind::AngularRate, "rad/s", {"z"});
        liveRec_.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
    }
    const double firstT = liveRec_.time_s.empty() ? walk.front().time_s : liveRec_.time_s.front();
    for (const calibration::ImuSample& m : walk) {
        if (m.time_s - firstT > maxLiveSeconds) break;
        if (!liveRec_.time_s.empty() && !(m.time_s > liveRec_.time_s.back())) continue;
        liveRec_.time_s.push_back(m.time_s);
        for (Channel& c : liveRec_.channels) {
            const Eigen::Vector3d& v = c.kind == ChannelKind::Acceleration  ? m.acc_mps2
                                       : c.kind == ChannelKind::AngularRate ? m.gyro_rps
                                                                            : m.mag;
            if (c.axisCount() == 1) {
                c.axes[0].push_back(v.z());
            } else {
                for (int k = 0; k < 3; ++k) c.axes[std::size_t(k)].push_back(v[k]);
            }
        }
    }
    if (!imu.empty()) view_->addSamples(imu);
}

bool CalibrationDialog::saveTo(const QString& path, bool force, QString* message) {
    const Recording* walk = live_ ? &liveRec_ : recording_.get();
    const Channel* mag = walk ? walk->find(ChannelKind::MagneticField) : nullptr;
    calibration::Profile p = calibration::profileFromResult(
        view_->result(), live_ ? std::string("live link") : (walk ? walk->meta.sourcePath : ""),
        mag ? mag->unit : std::string("uT"));
    try {
        // The same walk gives the step length and the frontal axis (§2, §9).
        if (walk && walk->size() > 1) {
            try {
                calibration::applyWalkCalibration(
                    calibration::calibrateWalk(*walk, view_->result()), p);
            } catch (const std::exception&) {
                if (!live_) throw;  // live: a short walk simply gives no step calibration
            }
        }
        if (calibration::saveProfile(p, path.toStdString(), force) ==
            calibration::SaveOutcome::KeptExisting) {
            if (message)
                *message = tr("%1 holds a good calibration; this one is bad and was not written.")
                               .arg(path);
            return false;
        }
    } catch (const std::exception& e) {
        if (message) *message = QString::fromStdString(e.what());
        return false;
    }
    saved_ = path;
    emit profileSaved(path);
    return true;
}

void CalibrationDialog::onAccepted() {
    QSettings st;
    const QString path = QFileDialog::getSaveFileName(this, tr("Save calibration profile"),
                                                      st.value("lastProfileFolder").toString(),
                                                      tr("Calibration profiles (*.json)"));
    if (path.isEmpty()) return;
    st.setValue("lastProfileFolder", QFileInfo(path).absolutePath());
    QString msg;
    if (saveTo(path, false, &msg)) {
        accept();
        return;
    }
    if (msg.contains("was not written") &&
        QMessageBox::question(this, tr("Overwrite a good calibration?"),
                              msg + "\n" + tr("Overwrite it anyway?")) == QMessageBox::Yes &&
        saveTo(path, true, &msg)) {
        accept();
        return;
    }
    QMessageBox::warning(this, tr("Calibration not saved"), msg);
}

}  // namespace pednav::app
