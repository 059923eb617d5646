#include "main_window.hpp"

#include <QApplication>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QStatusBar>
#include <QTimer>
#include <QtConcurrent>

#include "pednav/core/import.hpp"
#include "pednav/widgets/recording_view.hpp"

namespace pednav::app {

namespace {

LoadResult loadRecording(const QString& path, const QString& mapping,
                         std::shared_ptr<std::atomic<bool>> cancel,
                         std::shared_ptr<std::atomic<int>> progress) {
    LoadResult r;
    try {
        ImportOptions opt;
        opt.mappingPath = mapping.toStdString();
        opt.progress = [cancel, progress](double f) {
            progress->store(static_cast<int>(f * 1000));
            return !cancel->load();
        };
        r.recording = std::make_shared<Recording>(importRecording(path.toStdString(), opt));
    } catch (const ImportCancelled&) {
        r.cancelled = true;
    } catch (const std::exception& e) {
        r.error = QString::fromStdString(e.what());
    }
    return r;
}

QString summaryText(const Recording& rec) {
    QStringList chans;
    for (const auto& c : rec.channels) chans << QString("%1 [%2]").arg(QString::fromStdString(c.name), QString::fromStdString(c.unit));
    return QObject::tr("%1 · %2 samples · %3 s · %4 Hz · %5 · %6 truth steps")
        .arg(QString::fromStdString(rec.meta.sourceFormat))
        .arg(rec.size())
        .arg(rec.duration_s(), 0, 'f', 1)
        .arg(rec.meanRate_hz(), 0, 'f', 1)
        .arg(chans.join(", "))
        .arg(rec.truth.steps.size());
}

}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
    setWindowTitle(tr("PedNav"));
    setWindowIcon(QIcon(":/pednav/pednav.svg"));
    setAcceptDrops(true);
    view_ = new widgets::RecordingView(this);
    setCentralWidget(view_);

    auto* file = menuBar()->addMenu(tr("&File"));
    file->addAction(tr("&Open…"), this, &MainWindow::openDialog, QKeySequence::Open);
    file->addSeparator();
    file->addAction(tr("&Quit"), qApp, &QApplication::quit, QKeySequence::Quit);

    info_ = new QLabel(this);
    progress_ = new QProgressBar(this);
    progress_->setRange(0, 1000);
    progress_->setMaximumWidth(200);
    progress_->hide();
    cancel_ = new QPushButton(tr("Cancel"), this);
    cancel_->hide();
    connect(cancel_, &QPushButton::clicked, this, &MainWindow::cancelLoad);
    statusBar()->addWidget(info_, 1);
    statusBar()->addPermanentWidget(progress_);
    statusBar()->addPermanentWidget(cancel_);
    statusBar()->showMessage(tr("Open a recording (Ctrl+O) or drop one here"));

    connect(&watcher_, &QFutureWatcher<LoadResult>::finished, this,
            [this] { finishLoad(watcher_.result(), loadingPath_); });
    auto* poll = new QTimer(this);
    poll->setInterval(100);
    connect(poll, &QTimer::timeout, this, [this] {
        if (progressPermille_ && watcher_.isRunning()) progress_->setValue(progressPermille_->load());
    });
    poll->start();
    QSettings settings;
    restoreGeometry(settings.value("mainWindow/geometry").toByteArray());
}

MainWindow::~MainWindow() {
    QSettings().setValue("mainWindow/geometry", saveGeometry());
    if (cancelFlag_) cancelFlag_->store(true);
    watcher_.waitForFinished();
}

void MainWindow::openDialog() {
    QSettings settings;
    QString dir = settings.value("lastFolder").toString();
    QString path = QFileDialog::getOpenFileName(this, tr("Open recording"), dir,
                                                tr("Recordings (*.csv *.txt *.log);;All files (*)"));
    if (path.isEmpty()) return;
    settings.setValue("lastFolder", QFileInfo(path).absolutePath());
    openPath(path);
}

void MainWindow::openPath(const QString& path, const QString& mappingPath) {
    if (watcher_.isRunning()) cancelLoad();
    watcher_.waitForFinished();
    cancelFlag_ = std::make_shared<std::atomic<bool>>(false);
    progressPermille_ = std::make_shared<std::atomic<int>>(0);
    loadingPath_ = path;
    progress_->setValue(0);
    progress_->show();
    cancel_->show();
    statusBar()->showMessage(tr("Loading %1…").arg(path));
    watcher_.setFuture(QtConcurrent::run(loadRecording, path, mappingPath, cancelFlag_, progressPermille_));
}

bool MainWindow::openPathBlocking(const QString& path, const QString& mappingPath) {
    auto r = loadRecording(path, mappingPath, std::make_shared<std::atomic<bool>>(false),
                           std::make_shared<std::atomic<int>>(0));
    finishLoad(r, path);
    return r.recording != nullptr;
}

void MainWindow::cancelLoad() {
    if (cancelFlag_) cancelFlag_->store(true);
}

void MainWindow::finishLoad(const LoadResult& r, const QString& path) {
    progress_->hide();
    cancel_->hide();
    if (r.cancelled) {
        statusBar()->showMessage(tr("Loading %1 cancelled").arg(path), 5000);
        return;
    }
    if (!r.recording) {
        lastError_ = r.error;
        statusBar()->showMessage(r.error);
        if (isVisible()) QMessageBox::warning(this, tr("Cannot open recording"), r.error);
        emit loadFailed(r.error);
        return;
    }
    lastError_.clear();
    view_->setRecording(r.recording);
    setWindowTitle(tr("PedNav — %1").arg(QFileInfo(path).fileName()));
    info_->setText(summaryText(*r.recording));
    statusBar()->clearMessage();
    if (!r.recording->warnings.empty())
        statusBar()->showMessage(tr("%1 import warning(s): %2")
                                     .arg(r.recording->warnings.size())
                                     .arg(QString::fromStdString(r.recording->warnings.front())));
    emit recordingLoaded();
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
    if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
    const auto urls = e->mimeData()->urls();
    if (!urls.isEmpty() && urls.front().isLocalFile()) openPath(urls.front().toLocalFile());
}

}  // namespace pednav::app
