// The PedNav main window: the review window for recorded walks (issue 6).
//
// Loading and processing run off the GUI thread (QtConcurrent) with a
// progress bar and Cancel; a settings change re-runs the pipeline in the
// background (a running pass is cancelled, the newest settings win) and the
// views keep their zoom, cursor and selected step.
#pragma once

#include <QFutureWatcher>
#include <QMainWindow>
#include <QPointer>
#include <QTemporaryDir>
#include <atomic>
#include <memory>

#include "pednav/core/export.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/core/recording.hpp"

class QAction;
class QLabel;
class QMenu;
class QProgressBar;
class QPushButton;
class QTabWidget;
class QTimer;

namespace pednav::widgets {
class RecordingView;
class ReviewView;
class SettingsPanel;
}  // namespace pednav::widgets

namespace pednav::app {
class CalibrationDialog;
class LiveWindow;

/// Result of a background load: the recording or the importer's message.
struct LoadResult {
    std::shared_ptr<Recording> recording;
    QString error;
    bool cancelled = false;
};

/// Result of a background processing pass.
struct ProcessOutcome {
    std::shared_ptr<const ProcessResult> result;
    QString error;
    bool cancelled = false;
    double elapsed_ms = 0.0;
    int generation = 0;
};

enum class ExportKind { PlotsImage, StepsCsv, TrackCsv, Gpx, Kml, GeoJson };

class MainWindow : public QMainWindow {
    Q_OBJECT
  public:
    explicit MainWindow(QWidget* parent = nullptr);
    ~MainWindow() override;

    /// Starts loading `path` off the GUI thread (progress bar, Cancel), then processing.
    void openPath(const QString& path, const QString& mappingPath = {});
    /// Opens `path`, asking for a column mapping first when its format is not recognised.
    void openWithMappingCheck(const QString& path);
    /// Loads and processes synchronously (for --screenshot and tests). False on error.
    bool openPathBlocking(const QString& path, const QString& mappingPath = {});
    QString lastError() const { return lastError_; }
    widgets::RecordingView* recordingView() const { return view_; }
    widgets::ReviewView* reviewView() const { return review_; }
    widgets::SettingsPanel* settingsPanel() const { return settingsPanel_; }
    std::shared_ptr<const ProcessResult> result() const { return result_; }
    std::shared_ptr<const Recording> recording() const { return recording_; }
    /// The settings the next processing pass uses (panel + calibration profile).
    PipelineSettings currentSettings(QString* profileError = nullptr) const;
    /// Re-runs processing now in the background (F5).
    void reprocess();
    /// Tools ▸ Calibrate compass on the open recording (nullptr without a
    /// magnetometer). The dialog deletes itself when closed.
    CalibrationDialog* openCalibration(bool modal = true);
    /// File ▸ Connect to a unit: the live window (one per main window, created on
    /// first use). A recording stopped there opens here.
    LiveWindow* openLive();
    /// A recording stopped in the live window: open it here and come to the front.
    void openRecordingFromLive(const QString& path);
    /// Re-runs processing synchronously (tests, screenshots).
    bool reprocessBlocking();
    bool isBusy() const;
    /// Milliseconds of the last processing pass (worker thread).
    double lastProcessing_ms() const { return lastProcessing_ms_; }

    /// Writes an export without dialogs. The plots image format follows the
    /// suffix (.png, .svg, .pdf). False with `error` set on failure.
    bool exportTo(ExportKind kind, const QString& path, QString* error = nullptr);
    void setStartCoordinate(const GeoPoint& p) { start_ = p; }
    GeoPoint startCoordinate() const { return start_; }
    QStringList recentFiles() const;
    /// Lets pending replots and layout passes run (screenshots).
    void settle();

  signals:
    void recordingLoaded();
    void loadFailed(const QString& message);
    void processed();
    void processingFailed(const QString& message);

  protected:
    void closeEvent(class QCloseEvent* e) override;
    void dragEnterEvent(class QDragEnterEvent* e) override;
    void dropEvent(class QDropEvent* e) override;

  private:
    void buildActions();
    void openDialog();
    void cancelWork();
    void finishLoad(const LoadResult& r, const QString& path, bool startProcess);
    void startProcessing();
    void finishProcessing(const ProcessOutcome& o);
    void showResult(std::shared_ptr<const ProcessResult> r);
    void exportDialog(ExportKind kind);
    bool askStartCoordinate();
    void addRecent(const QString& path);
    void rebuildRecentMenu();
    void saveSettings() const;
    void restoreSettings();
    void showBusy(bool on, const QString& what);
    QString filterDescription(const PipelineSettings& s) const;

    widgets::RecordingView* view_ = nullptr;
    widgets::ReviewView* review_ = nullptr;
    widgets::SettingsPanel* settingsPanel_ = nullptr;
    QTabWidget* tabs_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QPushButton* cancel_ = nullptr;
    QLabel* info_ = nullptr;
    QMenu* recentMenu_ = nullptr;
    QAction* rawAction_ = nullptr;
    QTimer* rerunTimer_ = nullptr;
    QFutureWatcher<LoadResult> watcher_;
    QFutureWatcher<ProcessOutcome> procWatcher_;
    std::shared_ptr<std::atomic<bool>> cancelFlag_;
    std::shared_ptr<std::atomic<bool>> procCancel_;
    std::shared_ptr<std::atomic<int>> progressPermille_;
    std::shared_ptr<const Recording> recording_;
    std::shared_ptr<const ProcessResult> result_;
    QString loadingPath_, currentPath_;
    QString lastError_;
    bool rerunPending_ = false;
    int generation_ = 0;
    double lastProcessing_ms_ = 0.0;
    GeoPoint start_{46.5191, 6.5668};  // EPFL, Lausanne: a visible default
    QTemporaryDir mappingDir_;
    LiveWindow* live_ = nullptr;
};

}  // namespace pednav::app
