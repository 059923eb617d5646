// Tools ▸ Calibrate compass: the calibration view (issue 5) fed by the open
// recording; Accept saves a profile (atomically, never a bad one over a good
// one unless the operator confirms) and hands it to the main window.
#pragma once

#include <QDialog>
#include <memory>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/core/recording.hpp"

class QComboBox;

namespace pednav::widgets {
class CalibrationView;
}

namespace pednav::app {

class CalibrationDialog : public QDialog {
    Q_OBJECT
  public:
    CalibrationDialog(std::shared_ptr<const Recording> recording, QWidget* parent = nullptr);

    widgets::CalibrationView* view() const { return view_; }
    QComboBox* modelBox() const { return model_; }
    /// The profile written by the last Accept ("" when none).
    QString savedProfile() const { return saved_; }
    /// Saves the current result to `path` (as Accept does, without the file
    /// dialog). `force`: write even a bad result over a good profile.
    /// Returns false with `message` when nothing was written.
    bool saveTo(const QString& path, bool force, QString* message);

  signals:
    void profileSaved(const QString& path);

  private:
    void rerun();
    void onAccepted();

    std::shared_ptr<const Recording> recording_;
    widgets::CalibrationView* view_ = nullptr;
    QComboBox* model_ = nullptr;
    QString saved_;
};

}  // namespace pednav::app
