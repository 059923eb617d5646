// The PedNav main window (the review window; issue 2 shows the raw channels).
#pragma once

#include <QFutureWatcher>
#include <QMainWindow>
#include <atomic>
#include <memory>

#include "pednav/core/recording.hpp"

class QLabel;
class QProgressBar;
class QPushButton;

namespace pednav::widgets {
class RecordingView;
}

namespace pednav::app {

/// Result of a background load: the recording or the importer's message.
struct LoadResult {
    std::shared_ptr<Recording> recording;
    QString error;
    bool cancelled = false;
};

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(QWidget* parent = nullptr);
    ~MainWindow() override;

    /// Starts loading `path` off the GUI thread (progress bar, Cancel).
    void openPath(const QString& path, const QString& mappingPath = {});
    /// Loads synchronously (for --screenshot and tests). Returns false on error.
    bool openPathBlocking(const QString& path, const QString& mappingPath = {});
    QString lastError() const { return lastError_; }
    widgets::RecordingView* recordingView() const { return view_; }

signals:
    void recordingLoaded();
    void loadFailed(const QString& message);

private:
    void openDialog();
    void cancelLoad();
    void finishLoad(const LoadResult& r, const QString& path);
    void dragEnterEvent(class QDragEnterEvent* e) override;
    void dropEvent(class QDropEvent* e) override;

    widgets::RecordingView* view_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QPushButton* cancel_ = nullptr;
    QLabel* info_ = nullptr;
    QFutureWatcher<LoadResult> watcher_;
    std::shared_ptr<std::atomic<bool>> cancelFlag_;
    std::shared_ptr<std::atomic<int>> progressPermille_;
    QString loadingPath_;
    QString lastError_;
};

}  // namespace pednav::app
