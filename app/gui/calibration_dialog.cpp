#include "calibration_dialog.hpp"

#include <QComboBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QLabel>
#include <QMessageBox>
#include <QSettings>
#include <QVBoxLayout>

#include "pednav/calibration/profile.hpp"
#include "pednav/calibration/walk_calibration.hpp"
#include "pednav/widgets/calibration_view.hpp"

namespace pednav::app {

CalibrationDialog::CalibrationDialog(std::shared_ptr<const Recording> recording, QWidget* parent)
    : QDialog(parent), recording_(std::move(recording)) {
    setWindowTitle(tr("Calibrate compass"));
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
    view_->setSettings(s);
    if (recording_ && recording_->has(ChannelKind::MagneticField)) view_->setRecording(*recording_);
}

bool CalibrationDialog::saveTo(const QString& path, bool force, QString* message) {
    const Channel* mag = recording_ ? recording_->find(ChannelKind::MagneticField) : nullptr;
    calibration::Profile p = calibration::profileFromResult(
        view_->result(), recording_ ? recording_->meta.sourcePath : std::string(),
        mag ? mag->unit : std::string("uT"));
    try {
        if (recording_)  // the same walk gives the step length and the frontal axis (§2, §9)
            calibration::applyWalkCalibration(
                calibration::calibrateWalk(*recording_, view_->result()), p);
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
