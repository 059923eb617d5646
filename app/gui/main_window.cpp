#include "main_window.hpp"

#include "pednav/widgets/resources.hpp"

#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QElapsedTimer>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QInputDialog>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPainter>
#include <QPdfWriter>
#include <QProgressBar>
#include <QPushButton>
#include <QSaveFile>
#include <QSettings>
#include <QStatusBar>
#include <QSvgGenerator>
#include <QTabWidget>
#include <QTextStream>
#include <QTimer>
#include <QToolBar>
#include <QtConcurrent>
#include <chrono>

#include <qwt_plot_renderer.h>

#include "calibration_dialog.hpp"
#include "live_window.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/import.hpp"
#include "pednav/widgets/column_mapping_dialog.hpp"
#include "pednav/widgets/recording_view.hpp"
#include "pednav/widgets/review_view.hpp"
#include "pednav/widgets/settings_panel.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"

namespace pednav::app {

namespace {

constexpr int kMaxRecent = 8;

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

ProcessOutcome processRecording(std::shared_ptr<const Recording> rec, PipelineSettings s,
                                int generation, std::shared_ptr<std::atomic<bool>> cancel,
                                std::shared_ptr<std::atomic<int>> progress) {
    ProcessOutcome o;
    o.generation = generation;
    const auto t0 = std::chrono::steady_clock::now();
    try {
        auto res = std::make_shared<ProcessResult>(runPipeline(*rec, s, [&](double f) {
            if (progress) progress->store(static_cast<int>(f * 1000));
            return !cancel->load();
        }));
        o.result = std::move(res);
    } catch (const PipelineCancelled&) {
        o.cancelled = true;
    } catch (const std::exception& e) {
        o.error = QString::fromStdString(rec->meta.sourcePath) + ": " + e.what();
    }
    o.elapsed_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return o;
}

QString summaryText(const Recording& rec) {
    QStringList chans;
    for (const auto& c : rec.channels)
        chans << QString("%1 [%2]").arg(QString::fromStdString(c.name),
                                        QString::fromStdString(c.unit));
    return QObject::tr("%1 · %2 samples · %3 s · %4 Hz · %5 · %6 truth steps")
        .arg(QString::fromStdString(rec.meta.sourceFormat))
        .arg(rec.size())
        .arg(rec.duration_s(), 0, 'f', 1)
        .arg(rec.meanRate_hz(), 0, 'f', 1)
        .arg(chans.join(", "))
        .arg(rec.truth.steps.size());
}

QStringList firstLines(const QString& path, int n) {
    QStringList out;
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly | QIODevice::Text)) return out;
    QTextStream in(&f);
    while (!in.atEnd() && out.size() < n) out << in.readLine();
    return out;
}

}  // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
    widgets::initResources();
    setWindowTitle(tr("PedNav"));
    setWindowIcon(QIcon(":/pednav/pednav.svg"));
    setAcceptDrops(true);
    setObjectName("mainWindow");

    tabs_ = new QTabWidget(this);
    tabs_->setDocumentMode(true);
    review_ = new widgets::ReviewView(tabs_);
    view_ = new widgets::RecordingView(tabs_);
    tabs_->addTab(review_, tr("Review"));
    tabs_->addTab(view_, tr("Raw channels"));
    setCentralWidget(tabs_);

    settingsPanel_ = new widgets::SettingsPanel(this);
    auto* dock = new QDockWidget(tr("Settings"), this);
    dock->setObjectName("settingsDock");
    dock->setWidget(settingsPanel_);
    dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetClosable |
                      QDockWidget::DockWidgetFloatable);
    addDockWidget(Qt::LeftDockWidgetArea, dock);
    resizeDocks({dock}, {settingsPanel_->minimumWidth()}, Qt::Horizontal);

    info_ = new QLabel(this);
    progress_ = new QProgressBar(this);
    progress_->setRange(0, 1000);
    progress_->setMaximumWidth(200);
    progress_->hide();
    cancel_ = new QPushButton(tr("Cancel"), this);
    cancel_->hide();
    connect(cancel_, &QPushButton::clicked, this, &MainWindow::cancelWork);
    statusBar()->addPermanentWidget(info_);
    statusBar()->addPermanentWidget(progress_);
    statusBar()->addPermanentWidget(cancel_);
    statusBar()->showMessage(tr("Open a recording (Ctrl+O) or drop one here"));

    connect(&watcher_, &QFutureWatcher<LoadResult>::finished, this,
            [this] { finishLoad(watcher_.result(), loadingPath_, true); });
    connect(&procWatcher_, &QFutureWatcher<ProcessOutcome>::finished, this,
            [this] { finishProcessing(procWatcher_.result()); });
    auto* poll = new QTimer(this);
    poll->setInterval(100);
    connect(poll, &QTimer::timeout, this, [this] {
        if (progressPermille_ && (watcher_.isRunning() || procWatcher_.isRunning()))
            progress_->setValue(progressPermille_->load());
    });
    poll->start();

    // A settings change re-runs processing shortly after (several edits, one pass).
    rerunTimer_ = new QTimer(this);
    rerunTimer_->setSingleShot(true);
    rerunTimer_->setInterval(40);
    connect(rerunTimer_, &QTimer::timeout, this, &MainWindow::reprocess);
    connect(settingsPanel_, &widgets::SettingsPanel::changed, rerunTimer_,
            qOverload<>(&QTimer::start));
    connect(settingsPanel_, &widgets::SettingsPanel::browseProfileRequested, this, [this] {
        QSettings st;
        const QString f = QFileDialog::getOpenFileName(
            this, tr("Calibration profile"), st.value("lastProfileFolder").toString(),
            tr("Calibration profiles (*.json);;All files (*)"));
        if (f.isEmpty()) return;
        st.setValue("lastProfileFolder", QFileInfo(f).absolutePath());
        settingsPanel_->setProfilePath(f);
        rerunTimer_->start();
    });
    connect(review_, &widgets::ReviewView::cursorMoved, this, [this](double t) {
        if (std::isfinite(t)) statusBar()->showMessage(tr("t = %1 s").arg(t, 0, 'f', 2), 3000);
    });

    buildActions();
    restoreSettings();
}

MainWindow::~MainWindow() {
    if (cancelFlag_) cancelFlag_->store(true);
    if (procCancel_) procCancel_->store(true);
    watcher_.waitForFinished();
    procWatcher_.waitForFinished();
}

void MainWindow::buildActions() {
    auto* file = menuBar()->addMenu(tr("&File"));
    auto* open = file->addAction(QIcon::fromTheme("document-open"), tr("&Open…"), this,
                                 &MainWindow::openDialog, QKeySequence::Open);
    recentMenu_ = file->addMenu(tr("Open &recent"));
    file->addSeparator();
    auto* exPlots = file->addAction(tr("Export &plots (PNG, SVG, PDF)…"), this,
                                    [this] { exportDialog(ExportKind::PlotsImage); });
    exPlots->setShortcut(QKeySequence(tr("Ctrl+E")));
    file->addAction(tr("Export &steps (CSV)…"), this,
                    [this] { exportDialog(ExportKind::StepsCsv); });
    file->addAction(tr("Export &track (CSV)…"), this,
                    [this] { exportDialog(ExportKind::TrackCsv); });
    auto* gpx = file->addAction(tr("Export track as &GPX…"), this,
                                [this] { exportDialog(ExportKind::Gpx); });
    gpx->setShortcut(QKeySequence(tr("Ctrl+Shift+E")));
    file->addAction(tr("Export track as &KML…"), this, [this] { exportDialog(ExportKind::Kml); });
    file->addAction(tr("Export track as Geo&JSON…"), this,
                    [this] { exportDialog(ExportKind::GeoJson); });
    file->addAction(tr("Set start &coordinate…"), this, [this] { askStartCoordinate(); });
    file->addSeparator();
    auto* liveAct = file->addAction(QIcon::fromTheme("network-connect"), tr("Connect to a &unit…"),
                                    this, [this] { openLive(); });
    liveAct->setShortcut(QKeySequence(tr("Ctrl+L")));
    file->addSeparator();
    file->addAction(tr("&Quit"), this, &QWidget::close, QKeySequence::Quit);

    auto* view = menuBar()->addMenu(tr("&View"));
    rawAction_ = view->addAction(tr("&Raw accelerations"));
    rawAction_->setCheckable(true);
    rawAction_->setShortcut(QKeySequence(tr("R")));
    connect(rawAction_, &QAction::toggled, review_, &widgets::ReviewView::setShowRaw);
    auto* fit = view->addAction(tr("Show &all"), review_, [this] {
        review_->fitTime();
        review_->trajectoryPlot()->fit();
    });
    fit->setShortcuts({QKeySequence(Qt::Key_Home), QKeySequence(tr("Ctrl+0"))});
    auto* zin = view->addAction(tr("Zoom &in"), review_, [this] { review_->zoomTime(0.5); });
    zin->setShortcuts(
        {QKeySequence(Qt::Key_Plus), QKeySequence(Qt::Key_Equal), QKeySequence::ZoomIn});
    auto* zout = view->addAction(tr("Zoom &out"), review_, [this] { review_->zoomTime(2.0); });
    zout->setShortcuts({QKeySequence(Qt::Key_Minus), QKeySequence::ZoomOut});
    auto* pl = view->addAction(tr("Pan left"), review_, [this] { review_->panTime(-0.25); });
    pl->setShortcut(QKeySequence(tr("Shift+Left")));
    auto* pr = view->addAction(tr("Pan right"), review_, [this] { review_->panTime(0.25); });
    pr->setShortcut(QKeySequence(tr("Shift+Right")));
    view->addSeparator();
    auto* prev =
        view->addAction(tr("&Previous step"), review_, [this] { review_->selectAdjacentStep(-1); });
    prev->setShortcuts({QKeySequence(Qt::Key_Left), QKeySequence(Qt::Key_Comma)});
    auto* next =
        view->addAction(tr("&Next step"), review_, [this] { review_->selectAdjacentStep(1); });
    next->setShortcuts({QKeySequence(Qt::Key_Right), QKeySequence(Qt::Key_Period)});
    // The review shortcuts act on the review tab only (arrows still edit the settings fields).
    for (QAction* a : {fit, zin, zout, pl, pr, prev, next, rawAction_}) {
        a->setShortcutContext(Qt::WidgetWithChildrenShortcut);
        review_->addAction(a);
    }
    view->addSeparator();
    auto* rerun = view->addAction(tr("Re-process"), this, &MainWindow::reprocess);
    rerun->setShortcut(QKeySequence::Refresh);
    view->addAction(findChild<QDockWidget*>("settingsDock")->toggleViewAction());

    auto* tools = menuBar()->addMenu(tr("&Tools"));
    auto* calib = tools->addAction(tr("&Calibrate compass…"), this, [this] { openCalibration(); });
    calib->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_K));

    auto* help = menuBar()->addMenu(tr("&Help"));
    help->addAction(tr("&Mouse and keys"), this, [this] {
        QMessageBox::information(
            this, tr("Mouse and keys"),
            tr("<b>Time plots</b><br>left click / drag: time cursor (a click on a step selects "
               "it)<br>right or middle drag, Ctrl+drag: pan<br>wheel: zoom time, Ctrl+wheel: "
               "zoom y<br>double click: show all<br><br><b>Trajectory</b><br>drag: pan, wheel: "
               "zoom, click: select the nearest step, double click: fit<br><br><b>Keys</b> "
               "(review tab)<br>← → or , . previous / next step · Shift+← → pan · + − zoom · "
               "Home show all · R raw accelerations · F5 re-process · Ctrl+E export plots · "
               "Ctrl+Shift+E export GPX"));
    });
    help->addAction(tr("&About PedNav"), this, [this] {
        QMessageBox::about(this, tr("About PedNav"),
                           tr("PedNav %1: review recorded pedestrian-navigation walks.")
                               .arg(QApplication::applicationVersion()));
    });

    auto* tb = addToolBar(tr("Main"));
    tb->setObjectName("mainToolBar");
    tb->setMovable(false);
    tb->addAction(open);
    tb->addAction(exPlots);
    tb->addSeparator();
    tb->addAction(rawAction_);
    tb->addAction(fit);
    tb->addAction(prev);
    tb->addAction(next);
    tb->addAction(rerun);
}

QStringList MainWindow::recentFiles() const {
    return QSettings().value("recentFiles").toStringList();
}

void MainWindow::addRecent(const QString& path) {
    QSettings st;
    QStringList r = st.value("recentFiles").toStringList();
    const QString abs = QFileInfo(path).absoluteFilePath();
    r.removeAll(abs);
    r.prepend(abs);
    while (r.size() > kMaxRecent) r.removeLast();
    st.setValue("recentFiles", r);
    rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
    recentMenu_->clear();
    const QStringList r = recentFiles();
    int i = 1;
    for (const QString& p : r) {
        auto* a = recentMenu_->addAction(QString("&%1 %2").arg(i++).arg(QFileInfo(p).fileName()),
                                         this, [this, p] { openWithMappingCheck(p); });
        a->setToolTip(p);
        a->setStatusTip(p);
    }
    recentMenu_->setEnabled(!r.isEmpty());
}

void MainWindow::saveSettings() const {
    QSettings st;
    st.setValue("mainWindow/geometry", saveGeometry());
    st.setValue("mainWindow/state", saveState());
    st.setValue("mainWindow/review", review_->saveLayout());
    st.setValue("mainWindow/showRaw", review_->showRaw());
    st.setValue("processing/values", settingsPanel_->values());
    st.setValue(
        "export/start",
        QString("%1, %2").arg(start_.latitude_deg, 0, 'f', 7).arg(start_.longitude_deg, 0, 'f', 7));
}

void MainWindow::restoreSettings() {
    QSettings st;
    restoreGeometry(st.value("mainWindow/geometry").toByteArray());
    restoreState(st.value("mainWindow/state").toByteArray());
    review_->restoreLayout(st.value("mainWindow/review").toByteArray());
    rawAction_->setChecked(st.value("mainWindow/showRaw", false).toBool());
    settingsPanel_->setValues(st.value("processing/values").toMap());
    if (auto p = parseGeoPoint(st.value("export/start").toString().toStdString())) start_ = *p;
    rebuildRecentMenu();
}

void MainWindow::closeEvent(QCloseEvent* e) {
    // The live window goes with this one: it asks first when a recording is running.
    if (live_ && (live_->hasLink() || live_->hasVirtualUnit())) {
        // Quitting: a recording stopped now is not opened for review.
        disconnect(live_, &LiveWindow::recordingFinished, this, nullptr);
        if (!live_->close()) {
            connect(live_, &LiveWindow::recordingFinished, this,
                    &MainWindow::openRecordingFromLive);
            e->ignore();
            return;
        }
    }
    saveSettings();
    QMainWindow::closeEvent(e);
}

void MainWindow::openDialog() {
    QSettings settings;
    QString dir = settings.value("lastFolder").toString();
    QString path = QFileDialog::getOpenFileName(
        this, tr("Open recording"), dir, tr("Recordings (*.csv *.txt *.log *.tsv);;All files (*)"));
    if (path.isEmpty()) return;
    settings.setValue("lastFolder", QFileInfo(path).absolutePath());
    openWithMappingCheck(path);
}

void MainWindow::openWithMappingCheck(const QString& path) {
    // An unrecognised text file: ask for a column mapping (generic CSV).
    const QFileInfo fi(path);
    if (fi.isFile() && detectFormat(path.toStdString()).empty()) {
        widgets::ColumnMappingDialog dlg(fi.fileName(), firstLines(path, 30), this);
        if (dlg.exec() != QDialog::Accepted) return;
        QString mapping = dlg.mappingFile();
        if (mapping.isEmpty()) {
            auto failed = [this](const QString& m) {
                statusBar()->showMessage(m, 8000);
                QMessageBox::warning(this, tr("Column mapping"), m);
            };
            if (!mappingDir_.isValid()) {
                failed(tr("Cannot save the column mapping of %1: no temporary folder (%2)")
                           .arg(fi.fileName(), mappingDir_.errorString()));
                return;
            }
            mapping = mappingDir_.filePath(fi.completeBaseName() + ".mapping.json");
            QSaveFile f(mapping);
            const QByteArray json = dlg.mappingJson().toUtf8();
            if (!f.open(QIODevice::WriteOnly) || f.write(json) != json.size() || !f.commit()) {
                failed(tr("Cannot write %1: %2").arg(mapping, f.errorString()));
                return;
            }
        }
        openPath(path, mapping);
        return;
    }
    openPath(path);
}

void MainWindow::showBusy(bool on, const QString& what) {
    progress_->setVisible(on);
    cancel_->setVisible(on);
    if (on) {
        progress_->setValue(0);
        progress_->setFormat(what + " %p%");
    }
}

bool MainWindow::isBusy() const {
    return watcher_.isRunning() || procWatcher_.isRunning();
}

void MainWindow::openPath(const QString& path, const QString& mappingPath) {
    if (watcher_.isRunning()) cancelWork();
    watcher_.waitForFinished();
    cancelFlag_ = std::make_shared<std::atomic<bool>>(false);
    progressPermille_ = std::make_shared<std::atomic<int>>(0);
    loadingPath_ = path;
    showBusy(true, tr("Loading"));
    statusBar()->showMessage(tr("Loading %1…").arg(path));
    watcher_.setFuture(
        QtConcurrent::run(loadRecording, path, mappingPath, cancelFlag_, progressPermille_));
}

bool MainWindow::openPathBlocking(const QString& path, const QString& mappingPath) {
    auto r = loadRecording(path, mappingPath, std::make_shared<std::atomic<bool>>(false),
                           std::make_shared<std::atomic<int>>(0));
    finishLoad(r, path, false);
    if (!r.recording) return false;
    rerunPending_ = false;
    if (procWatcher_.isRunning()) {
        procCancel_->store(true);
        procWatcher_.waitForFinished();
    }
    return reprocessBlocking();
}

void MainWindow::cancelWork() {
    if (cancelFlag_) cancelFlag_->store(true);
    if (procCancel_) procCancel_->store(true);
    rerunPending_ = false;
}

void MainWindow::finishLoad(const LoadResult& r, const QString& path, bool startProcess) {
    showBusy(false, {});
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
    recording_ = r.recording;
    currentPath_ = path;
    result_.reset();
    review_->clear();
    view_->setRecording(r.recording);
    addRecent(path);
    setWindowTitle(tr("PedNav — %1").arg(QFileInfo(path).fileName()));
    info_->setText(summaryText(*r.recording));
    statusBar()->clearMessage();
    if (!r.recording->warnings.empty())
        statusBar()->showMessage(tr("%1 import warning(s): %2")
                                     .arg(r.recording->warnings.size())
                                     .arg(QString::fromStdString(r.recording->warnings.front())));
    emit recordingLoaded();
    if (startProcess) startProcessing();  // a background load processes in the background too
}

PipelineSettings MainWindow::currentSettings(QString* profileError) const {
    PipelineSettings s = settingsPanel_->settings();
    const QString profile = settingsPanel_->profilePath();
    if (!profile.isEmpty()) {
        try {
            const calibration::Profile p = calibration::loadProfile(profile.toStdString());
            // A profile in another unit than the recording's magnetometer would
            // correct the field with the wrong scale: refuse it, apply nothing.
            const Channel* mag =
                recording_ ? recording_->find(ChannelKind::MagneticField) : nullptr;
            if (mag && !calibration::profileUnitMismatch(p, mag->unit).empty()) {
                if (profileError)
                    *profileError = tr("%1: unit %2 does not match the recording's %3")
                                        .arg(QFileInfo(profile).fileName())
                                        .arg(QString::fromStdString(p.unit))
                                        .arg(QString::fromStdString(mag->unit));
                return s;
            }
            // The profile is in charge of the field correction (the recording's own hints,
            // simulator hard iron and scale, must not override it) and of the unit's walk
            // calibration (step length, frontal axis), as `pednav-cli process
            // --calibration` applies it.
            const bool recordingStatesNone =
                !recording_ || recording_->meta.mounting == Mounting::Auto;
            const bool automatic =
                s.mountingFromRecording ? recordingStatesNone : s.steps.mounting == Mounting::Auto;
            if (calibration::applyProfile(p, s, automatic)) s.mountingFromRecording = false;
            if (profileError)
                *profileError =
                    tr("%1, %2 (%3)")
                        .arg(QString::fromStdString(calibration::verdictName(p.verdict)))
                        .arg(QString::fromStdString(calibration::compassModelName(p.model)))
                        .arg(QString::fromStdString(p.created));
        } catch (const std::exception& e) {
            if (profileError) *profileError = tr("not used: %1").arg(e.what());
        }
    } else if (profileError) {
        *profileError = tr("raw magnetometer (no calibration)");
    }
    return s;
}

QString MainWindow::filterDescription(const PipelineSettings& s) const {
    const HeadingSettings& h = s.heading;
    QString f = h.fusion == FusionMethod::Kalman ? tr("Kalman (§13), compass σ %1°, every %2 s")
                                                       .arg(h.kalman.compassSigma_deg)
                                                       .arg(h.kalman.observationInterval_s)
                                                 : tr("exponential (§12), α = %1, tolerance %2°")
                                                       .arg(h.exponential.alpha)
                                                       .arg(h.exponential.gyroErrorTolerance_deg);
    f += tr("; low-pass %1 Hz").arg(s.steps.lowPassCutoff_hz);
    if (!settingsPanel_->profilePath().isEmpty())
        f += tr("; profile %1").arg(QFileInfo(settingsPanel_->profilePath()).fileName());
    return f;
}

void MainWindow::reprocess() {
    if (!recording_) return;
    if (procWatcher_.isRunning()) {
        // The newest settings win: cancel the running pass, start again when it ends.
        procCancel_->store(true);
        rerunPending_ = true;
        return;
    }
    startProcessing();
}

void MainWindow::startProcessing() {
    if (!recording_) return;
    QString status;
    const PipelineSettings s = currentSettings(&status);
    settingsPanel_->setProfileStatus(status);
    // A pass still running (a new recording was loaded meanwhile) is cancelled,
    // not orphaned; its late result carries an old generation and is ignored.
    if (procWatcher_.isRunning() && procCancel_) procCancel_->store(true);
    procCancel_ = std::make_shared<std::atomic<bool>>(false);
    progressPermille_ = std::make_shared<std::atomic<int>>(0);
    rerunPending_ = false;
    ++generation_;
    // A quick re-run (a setting changed) shows no progress bar unless it takes a while.
    QTimer::singleShot(result_ ? 300 : 0, this, [this, g = generation_] {
        if (procWatcher_.isRunning() && g == generation_) showBusy(true, tr("Processing"));
    });
    statusBar()->showMessage(tr("Processing…"));
    procWatcher_.setFuture(QtConcurrent::run(processRecording, recording_, s, generation_,
                                             procCancel_, progressPermille_));
}

bool MainWindow::reprocessBlocking() {
    if (!recording_) return false;
    if (procWatcher_.isRunning()) {
        procCancel_->store(true);
        procWatcher_.waitForFinished();
    }
    QString status;
    const PipelineSettings s = currentSettings(&status);
    settingsPanel_->setProfileStatus(status);
    rerunPending_ = false;  // this pass already uses the newest settings
    ++generation_;
    const ProcessOutcome o = processRecording(recording_, s, generation_,
                                              std::make_shared<std::atomic<bool>>(false), nullptr);
    finishProcessing(o);
    return o.result != nullptr;
}

void MainWindow::finishProcessing(const ProcessOutcome& o) {
    if (o.generation != generation_) return;  // superseded: a stale result
    if (rerunPending_) {
        startProcessing();
        return;
    }
    showBusy(false, {});
    if (o.cancelled) {
        statusBar()->showMessage(tr("Processing cancelled"), 5000);
        return;
    }
    if (!o.result) {
        lastError_ = o.error;
        statusBar()->showMessage(o.error);
        if (isVisible()) QMessageBox::warning(this, tr("Cannot process recording"), o.error);
        emit processingFailed(o.error);
        return;
    }
    lastProcessing_ms_ = o.elapsed_ms;
    showResult(o.result);
    statusBar()->showMessage(tr("Processed in %1 ms: %2 steps, %3 m")
                                 .arg(o.elapsed_ms, 0, 'f', 0)
                                 .arg(o.result->steps.size())
                                 .arg(o.result->distance_m, 0, 'f', 1),
                             8000);
    emit processed();
}

void MainWindow::showResult(std::shared_ptr<const ProcessResult> r) {
    result_ = r;
    review_->setResult(recording_, std::move(r), filterDescription(settingsPanel_->settings()));
}

void MainWindow::settle() {
    for (int i = 0; i < 4; ++i) {
        QApplication::sendPostedEvents();
        QApplication::processEvents();
    }
}

bool MainWindow::askStartCoordinate() {
    bool ok = false;
    const QString cur =
        QString("%1, %2").arg(start_.latitude_deg, 0, 'f', 7).arg(start_.longitude_deg, 0, 'f', 7);
    const QString t =
        QInputDialog::getText(this, tr("Start coordinate"),
                              tr("Latitude, longitude of the start (WGS84, decimal degrees):"),
                              QLineEdit::Normal, cur, &ok);
    if (!ok) return false;
    const auto p = parseGeoPoint(t.toStdString());
    if (!p) {
        QMessageBox::warning(
            this, tr("Start coordinate"),
            tr("\"%1\" is not a latitude, longitude pair (e.g. 46.5191, 6.5668).").arg(t));
        return false;
    }
    start_ = *p;
    QSettings().setValue(
        "export/start",
        QString("%1, %2").arg(start_.latitude_deg, 0, 'f', 7).arg(start_.longitude_deg, 0, 'f', 7));
    return true;
}

void MainWindow::exportDialog(ExportKind kind) {
    if (!result_) {
        statusBar()->showMessage(tr("Nothing to export: open a recording first"), 5000);
        return;
    }
    if ((kind == ExportKind::Gpx || kind == ExportKind::Kml || kind == ExportKind::GeoJson) &&
        !askStartCoordinate())
        return;
    QSettings st;
    const QString base = QFileInfo(currentPath_).completeBaseName();
    QString filter, suffix;
    switch (kind) {
        case ExportKind::PlotsImage:
            filter = tr("PNG image (*.png);;SVG drawing (*.svg);;PDF document (*.pdf)");
            suffix = "png";
            break;
        case ExportKind::StepsCsv:
            filter = tr("CSV (*.csv)");
            suffix = "steps.csv";
            break;
        case ExportKind::TrackCsv:
            filter = tr("CSV (*.csv)");
            suffix = "track.csv";
            break;
        case ExportKind::Gpx:
            filter = tr("GPX (*.gpx)");
            suffix = "gpx";
            break;
        case ExportKind::Kml:
            filter = tr("KML (*.kml)");
            suffix = "kml";
            break;
        case ExportKind::GeoJson:
            filter = tr("GeoJSON (*.geojson *.json)");
            suffix = "geojson";
            break;
    }
    const QString dir =
        st.value("lastExportFolder", QFileInfo(currentPath_).absolutePath()).toString();
    QString selected;
    QString path = QFileDialog::getSaveFileName(this, tr("Export"), dir + "/" + base + "." + suffix,
                                                filter, &selected);
    if (path.isEmpty()) return;
    if (kind == ExportKind::PlotsImage && QFileInfo(path).suffix().isEmpty()) {
        if (selected.contains("svg"))
            path += ".svg";
        else if (selected.contains("pdf"))
            path += ".pdf";
        else
            path += ".png";
    }
    st.setValue("lastExportFolder", QFileInfo(path).absolutePath());
    QString err;
    if (exportTo(kind, path, &err))
        statusBar()->showMessage(tr("Wrote %1").arg(path), 6000);
    else
        QMessageBox::warning(this, tr("Export failed"), err);
}

bool MainWindow::exportTo(ExportKind kind, const QString& path, QString* error) {
    auto fail = [&](const QString& m) {
        if (error) *error = m;
        statusBar()->showMessage(m, 8000);
        return false;
    };
    if (!result_) return fail(tr("Nothing to export: no processed recording"));
    const ProcessResult& r = *result_;
    try {
        if (kind == ExportKind::PlotsImage) {
            // The visible time plots stacked on the left, the trajectory on the right.
            std::vector<QwtPlot*> plots;
            for (widgets::TimePlot* p : review_->timePlots())
                if (p->isVisibleTo(review_)) plots.push_back(p);
            const QSizeF size(1600, 300.0 * std::max<std::size_t>(plots.size(), 2));
            const QString sfx = QFileInfo(path).suffix().toLower();
            QwtPlotRenderer renderer;
            renderer.setDiscardFlag(QwtPlotRenderer::DiscardBackground, false);
            renderer.setDiscardFlag(QwtPlotRenderer::DiscardCanvasBackground, false);
            auto paint = [&](QPainter& p, const QSizeF& s) {
                p.fillRect(QRectF(QPointF(0, 0), s), Qt::white);
                const double leftW = s.width() * 0.62, h = s.height() / plots.size();
                for (std::size_t i = 0; i < plots.size(); ++i)
                    renderer.render(plots[i], &p, QRectF(0, h * i, leftW, h));
                renderer.render(review_->trajectoryPlot(), &p,
                                QRectF(leftW, 0, s.width() - leftW, s.height()));
            };
            // Written to a temporary file, renamed over `path` only when complete.
            if (sfx != "svg" && sfx != "pdf" && sfx != "png" && sfx != "jpg" && sfx != "jpeg")
                return fail(tr("%1: unknown image type (use .png, .svg or .pdf)").arg(path));
            QSaveFile file(path);
            if (!file.open(QIODevice::WriteOnly))
                return fail(tr("%1: cannot write: %2").arg(path, file.errorString()));
            if (sfx == "svg") {
                QSvgGenerator gen;
                gen.setOutputDevice(&file);
                gen.setSize(size.toSize());
                gen.setViewBox(QRectF(QPointF(0, 0), size));
                gen.setTitle("PedNav");
                QPainter p;
                if (!p.begin(&gen)) return fail(tr("%1: cannot write").arg(path));
                paint(p, size);
                p.end();
            } else if (sfx == "pdf") {
                QPdfWriter pdf(&file);
                pdf.setPageSize(QPageSize(QPageSize::A4));
                pdf.setPageOrientation(QPageLayout::Landscape);
                pdf.setResolution(150);
                QPainter p;
                if (!p.begin(&pdf)) return fail(tr("%1: cannot write").arg(path));
                const QRect vp = p.viewport();
                const double k = std::min(vp.width() / size.width(), vp.height() / size.height());
                p.scale(k, k);
                paint(p, size);
                p.end();  // finishes the PDF
            } else {
                QImage img(size.toSize(), QImage::Format_ARGB32);
                img.fill(Qt::white);
                {
                    QPainter p(&img);
                    paint(p, size);
                }
                if (!img.save(&file, sfx == "png" ? "PNG" : "JPG"))
                    return fail(tr("%1: cannot write: %2").arg(path, file.errorString()));
            }
            if (!file.commit())
                return fail(tr("%1: cannot write: %2").arg(path, file.errorString()));
            return true;
        }
        std::string text;
        if (kind == ExportKind::StepsCsv) {
            text = formatStepsCsv(r.steps, r.hasHeading ? &r.heading : nullptr);
        } else {
            if (!r.hasHeading || r.trajectories[0].size() == 0)
                return fail(
                    tr("No trajectory: the recording has neither a magnetometer nor a gyro"));
            if (kind == ExportKind::TrackCsv) {
                text = formatTrackCsv(r.heading);
            } else {
                // One point per step end (the origin at the first step's start).
                std::vector<ExportPoint> pts;
                const TrackXY& f = r.trajectories[0];
                for (std::size_t i = 0; i < f.size(); ++i) {
                    ExportPoint p;
                    p.time_s = i == 0
                                   ? (r.steps.empty() ? r.time_s.front() : r.steps.front().start_s)
                                   : r.steps[i - 1].end_s;
                    p.east_m = f.east_m[i];
                    p.north_m = f.north_m[i];
                    pts.push_back(p);
                }
                GeoExportOptions opt;
                opt.origin = start_;
                opt.name = "PedNav " + QFileInfo(currentPath_).completeBaseName().toStdString();
                text = kind == ExportKind::Gpx   ? formatGpx(pts, opt)
                       : kind == ExportKind::Kml ? formatKml(pts, opt)
                                                 : formatGeoJson(pts, opt);
            }
        }
        writeTextFile(path.toStdString(), text);
        return true;
    } catch (const std::exception& e) {
        return fail(QString::fromStdString(e.what()));
    }
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
    if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
    const auto urls = e->mimeData()->urls();
    if (!urls.isEmpty() && urls.front().isLocalFile())
        openWithMappingCheck(urls.front().toLocalFile());
}

}  // namespace pednav::app

namespace pednav::app {

CalibrationDialog* MainWindow::openCalibration(bool modal) {
    if (!recording_ || !recording_->has(ChannelKind::MagneticField)) {
        QMessageBox::information(this, tr("Calibrate compass"),
                                 tr("Open a recording with a magnetometer first."));
        return nullptr;
    }
    auto* dlg = new CalibrationDialog(recording_, this);
    dlg->setAttribute(Qt::WA_DeleteOnClose);
    connect(dlg, &CalibrationDialog::profileSaved, this, [this](const QString& path) {
        settingsPanel_->setProfilePath(path);
        statusBar()->showMessage(tr("Calibration saved to %1; re-processing with it").arg(path),
                                 8000);
        reprocess();
    });
    if (modal)
        dlg->open();
    else
        dlg->show();
    return dlg;
}

void MainWindow::openRecordingFromLive(const QString& path) {
    openPath(path);
    raise();
    activateWindow();
}

LiveWindow* MainWindow::openLive() {
    if (!live_) {
        live_ = new LiveWindow(this);
        live_->setWindowFlag(Qt::Window);
        connect(live_, &LiveWindow::recordingFinished, this, &MainWindow::openRecordingFromLive);
    }
    // The review window's settings (mounting, walker height, declination, fusion) apply
    // live too, unless a session is running (changing them restarts it).
    if (!live_->hasLink()) live_->setBaseSettings(settingsPanel_->settings());
    live_->show();
    live_->raise();
    return live_;
}

}  // namespace pednav::app
