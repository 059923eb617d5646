// The live window (issue 7, docs/protocol.md §Live window): a unit connected
// over a serial port, watched as it works.
//   Link ▸ Connect…     the connect dialog (ports, baud, protocol, mapping)
//   Record ▸ Start      a native recording (written on the link thread,
//                       flushed every second) plus an optional raw byte log;
//                       after Stop it opens in the review window
//   Tools ▸ Calibrate   the calibration view fed by the link; Accept writes
//                       the profile, which the live processing then uses
// The status bar shows the link (connected, samples/s, bad frames, bytes
// dropped, gaps, latency) and the recording (file, rows, time).
// The samples reach this window in batches from the link's worker thread;
// processing a batch (LiveProcessor) costs microseconds, and the plots are
// refreshed at most refreshInterval_ms apart.
#pragma once

#include <QMainWindow>
#include <QPointer>
#include <QVector>

#include <functional>
#include <memory>
#include <optional>

#include "calibration_dialog.hpp"
#include "connect_dialog.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/live.hpp"
#include "serial_link.hpp"

class QAction;
class QLabel;
class QProcess;
class QTimer;

namespace pednav::widgets {
class LiveView;
}

namespace pednav::app {

/// Latency from a frame's arrival at the port to its sample in the live buffer.
struct LatencyStats {
    double last_ms = 0.0;
    double max_ms = 0.0;  ///< over the last second
    std::uint64_t batches = 0;
};

class LiveWindow : public QMainWindow {
    Q_OBJECT
  public:
    /// Makes the port of a configuration (tests substitute a mock or a pty).
    using PortFactoryMaker = std::function<LinkPortFactory(const LinkConfig&)>;

    explicit LiveWindow(QWidget* parent = nullptr);
    ~LiveWindow() override;

    void setPortFactoryMaker(PortFactoryMaker maker) { portMaker_ = std::move(maker); }
    /// Connects without the dialog. False with `error` for bad protocol options.
    bool connectTo(const LinkConfig& config, QString* error = nullptr);
    void disconnectLink();
    /// Link ▸ Virtual unit: `pednav-cli emulate RECORDING --pty --speed X` streams a recording
    /// as a unit would (pns-ascii) and the window connects to it, for demos and training
    /// without hardware. Asynchronous: connects when the emulator prints its device. False
    /// with `error` when pednav-cli cannot be found or started.
    bool startVirtualUnit(const QString& recording, double speed = 1.0, QString* error = nullptr);
    bool hasVirtualUnit() const { return emulator_ != nullptr; }
    /// pednav-cli: $PEDNAV_CLI, else beside this executable.
    static QString cliPath();
    bool isConnected() const { return connected_; }
    bool hasLink() const { return link_ != nullptr; }

    /// Starts recording to `path` (empty: a new time-stamped file in the record
    /// folder); the raw byte log beside it when the configuration asks for one.
    bool startRecording(const QString& path = {}, QString* error = nullptr);
    void stopRecording();
    bool isRecording() const { return recording_; }
    QString recordFolder() const;
    void setRecordFolder(const QString& folder);
    /// Uses a calibration profile for the live processing (the session restarts).
    /// Empty: no profile. False with `error` when it cannot be used.
    bool setProfile(const QString& path, QString* error = nullptr);
    QString profilePath() const { return profile_; }
    /// The settings a profile is applied on top of (the review window's settings panel:
    /// mounting, walker height, declination, fusion, ...); the session restarts.
    void setBaseSettings(const PipelineSettings& s);
    const PipelineSettings& baseSettings() const { return base_; }
    /// Restarts the live processing (plots, steps and trajectory start over).
    void resetSession();

    const LiveProcessor& processor() const { return processor_; }
    widgets::LiveView* view() const { return view_; }
    SerialLink* link() const { return link_.get(); }
    const LinkCounters& counters() const { return counters_; }
    const LatencyStats& latency() const { return latency_; }
    /// The open live calibration dialog, if any.
    CalibrationDialog* calibrationDialog() const { return calibration_; }
    CalibrationDialog* openCalibration();
    QString statusText() const;
    int refreshInterval_ms = 100;  ///< plots refresh at most this often [ms] (default 100)
    /// Bytes without a single good frame after which the status suggests checking the
    /// protocol and the baud rate (default 2,000: a few seconds of any unit's output).
    static constexpr std::uint64_t kNoFrameBytes = 2000;

  signals:
    /// A recording was stopped and closed cleanly: the review window opens it.
    void recordingFinished(const QString& path);
    void connectedChanged(bool connected);
    /// Samples were processed (tests, benchmarks).
    void samplesProcessed(int count);

  protected:
    void closeEvent(class QCloseEvent* e) override;

  private:
    void buildActions();
    void connectDialog();
    void onSamples(const QVector<pednav::LinkSample>& batch);
    void onCounters(const pednav::LinkCounters& c);
    void onRecordingStopped(const QString& path, qulonglong rows, const QString& error);
    void updateStatus();
    void updateActions();
    LiveSettings liveSettings(QString* error) const;

    void stopVirtualUnit();
    void closeLink();  ///< the link only (disconnectLink also stops a virtual unit)

    PortFactoryMaker portMaker_;
    QProcess* emulator_ = nullptr;
    std::unique_ptr<SerialLink> link_;
    LinkConfig config_;
    PipelineSettings base_;
    LiveProcessor processor_;
    widgets::LiveView* view_ = nullptr;
    QPointer<CalibrationDialog> calibration_;
    QTimer* refreshTimer_ = nullptr;
    QTimer* statusTimer_ = nullptr;
    LinkCounters counters_;
    LatencyStats latency_;
    double latencyWindowMax_ms_ = 0.0;
    std::uint64_t lastSamples_ = 0;
    double samplesPerSecond_ = 0.0;
    bool connected_ = false, recording_ = false;
    QString recordPath_, lastError_, profile_, profileStatus_, lastSaved_;
    std::optional<calibration::Profile> profileData_;  ///< profile_ as read by setProfile
    qulonglong recordRows_ = 0;
    double recordStart_s_ = 0.0;
    QLabel* linkLabel_ = nullptr;
    QLabel* rateLabel_ = nullptr;
    QLabel* recordLabel_ = nullptr;
    QAction *connectAct_ = nullptr, *disconnectAct_ = nullptr, *recordAct_ = nullptr,
            *stopAct_ = nullptr, *calibrateAct_ = nullptr, *followAct_ = nullptr;
};

}  // namespace pednav::app
