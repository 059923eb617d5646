// Tools ▸ Calibrate compass: the calibration view (issue 5) fed by the open
// recording, or live by a connected unit (issue 7); Accept saves a profile
// (atomically, never a bad one over a good one unless the operator confirms)
// and hands it to the window that opened it.
#pragma once

#include <QDialog>
#include <memory>

#include <QVector>

#include "pednav/calibration/calibrator.hpp"
#include "pednav/core/protocol.hpp"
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
    /// Live: empty until addLiveSamples() feeds it (the field in µT, as the link gives it).
    explicit CalibrationDialog(QWidget* parent = nullptr);

    /// Live: one batch of the link. The samples are also kept (at most
    /// maxLiveSeconds) as the recording of the walk for its step calibration.
    void addLiveSamples(const QVector<pednav::LinkSample>& batch);
    bool isLive() const { return live_; }
    /// The walk kept in live mode (empty otherwise).
    const Recording& liveRecording() const { return liveRec_; }
    static constexpr double maxLiveSeconds = 600.0;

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
    void build();
    void rerun();
    void onAccepted();

    std::shared_ptr<const Recording> recording_;
    bool live_ = false;
    Recording liveRec_;    ///< live: the samples received since the last (re)start
    ChannelHold magHold_;  ///< live: a slower magnetometer's last field, for liveRec_
    widgets::CalibrationView* view_ = nullptr;
    QComboBox* model_ = nullptr;
    QString saved_;
};

}  // namespace pednav::app
