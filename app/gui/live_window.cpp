#include "live_window.hpp"

#include <QAction>
#include <QCloseEvent>
#include <QCoreApplication>
#include <QDateTime>
#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QGuiApplication>
#include <QLabel>
#include <QMenuBar>
#include <QMessageBox>
#include <QProcess>
#include <QSettings>
#include <QStandardPaths>
#include <QStatusBar>
#include <QTimer>
#include <QToolBar>

#include <algorithm>
#include <cmath>

#include "calibration_dialog.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/widgets/live_view.hpp"

namespace pednav::app {

LiveWindow::LiveWindow(QWidget* parent) : QMainWindow(parent) {
    setWindowTitle(tr("PedNav live"));
    view_ = new widgets::LiveView(this);
    setCentralWidget(view_);
    portMaker_ = [](const LinkConfig& c) { return SerialLink::serialPortFactory(c.port, c.baud); };
    linkLabel_ = new QLabel(this);
    rateLabel_ = new QLabel(this);
    recordLabel_ = new QLabel(this);
    for (QLabel* l : {linkLabel_, rateLabel_, recordLabel_}) l->setContentsMargins(6, 0, 6, 0);
    statusBar()->addWidget(linkLabel_, 1);
    statusBar()->addPermanentWidget(rateLabel_);
    statusBar()->addPermanentWidget(recordLabel_);
    refreshTimer_ = new QTimer(this);
    refreshTimer_->setSingleShot(true);
    connect(refreshTimer_, &QTimer::timeout, this, [this] { view_->refresh(processor_); });
    statusTimer_ = new QTimer(this);
    connect(statusTimer_, &QTimer::timeout, this, [this] {
        const std::uint64_t n = processor_.stats().samplesIn;
        samplesPerSecond_ = n >= lastSamples_ ? double(n - lastSamples_) : double(n);
        lastSamples_ = n;
        latency_.max_ms = latencyWindowMax_ms_;
        latencyWindowMax_ms_ = 0.0;
        updateStatus();
    });
    statusTimer_->start(1000);
    buildActions();
    QString err;
    processor_.setSettings(liveSettings(&err));
    QSettings st;
    const QString profile = st.value("live/profile").toString();
    // A remembered profile that no longer loads is said so, not dropped silently.
    if (!profile.isEmpty() && !setProfile(profile, &err))
        profileStatus_ = tr("%1 not used (%2)").arg(QFileInfo(profile).fileName(), err);
    resize(1100, 720);
    updateActions();
    updateStatus();
}

LiveWindow::~LiveWindow() {
    // Bounded; closes a recording and stops a virtual unit before the members go.
    closeLink();
    if (emulator_) {
        QProcess* p = emulator_;
        emulator_ = nullptr;
        p->disconnect(this);
        p->kill();
        p->waitForFinished(1000);
    }
}

void LiveWindow::buildActions() {
    auto* linkMenu = menuBar()->addMenu(tr("&Link"));
    connectAct_ = linkMenu->addAction(QIcon::fromTheme("network-connect"), tr("&Connect…"), this,
                                      &LiveWindow::connectDialog);
    connectAct_->setShortcut(QKeySequence(tr("Ctrl+L")));
    disconnectAct_ = linkMenu->addAction(QIcon::fromTheme("network-disconnect"), tr("&Disconnect"),
                                         this, &LiveWindow::disconnectLink);
    linkMenu->addAction(tr("&Virtual unit (demo)…"), this, [this] {
        QSettings st;
        QString start = st.value("live/virtualUnitFile").toString();
        if (start.isEmpty()) {  // the bundled sample walk, from the build or install tree
            for (const char* rel : {"/../samples", "/../../samples", "/../share/pednav/samples"}) {
                const QString d = QCoreApplication::applicationDirPath() + QLatin1String(rel);
                if (QFileInfo::exists(d + "/parking-loop/recording.csv")) {
                    start = QFileInfo(d + "/parking-loop/recording.csv").absoluteFilePath();
                    break;
                }
            }
        }
        const QString f =
            QFileDialog::getOpenFileName(this, tr("Recording for the virtual unit"), start,
                                         tr("Recordings (*.csv *.txt *.log);;All files (*)"));
        if (f.isEmpty()) return;
        st.setValue("live/virtualUnitFile", f);
        QString err;
        if (!startVirtualUnit(f, 1.0, &err)) QMessageBox::warning(this, tr("Virtual unit"), err);
    });
    linkMenu->addSeparator();
    linkMenu->addAction(tr("&Close window"), this, &QWidget::close, QKeySequence::Close);

    auto* rec = menuBar()->addMenu(tr("&Record"));
    recordAct_ =
        rec->addAction(QIcon::fromTheme("media-record"), tr("&Start recording"), this, [this] {
            QString err;
            if (!startRecording({}, &err)) QMessageBox::warning(this, tr("Cannot record"), err);
        });
    recordAct_->setShortcut(QKeySequence(tr("Ctrl+R")));
    stopAct_ = rec->addAction(QIcon::fromTheme("media-playback-stop"), tr("S&top recording"), this,
                              &LiveWindow::stopRecording);
    stopAct_->setShortcut(QKeySequence(tr("Ctrl+T")));
    rec->addAction(tr("Record &folder…"), this, [this] {
        const QString d =
            QFileDialog::getExistingDirectory(this, tr("Record folder"), recordFolder());
        if (!d.isEmpty()) setRecordFolder(d);
    });

    auto* tools = menuBar()->addMenu(tr("&Tools"));
    calibrateAct_ =
        tools->addAction(tr("&Calibrate compass (live)…"), this, [this] { openCalibration(); });
    calibrateAct_->setShortcut(QKeySequence(tr("Ctrl+K")));
    tools->addAction(tr("Use calibration &profile…"), this, [this] {
        const QString f = QFileDialog::getOpenFileName(
            this, tr("Calibration profile"), QFileInfo(profile_).absolutePath(),
            tr("Calibration profiles (*.json);;All files (*)"));
        if (f.isEmpty()) return;
        QString err;
        if (!setProfile(f, &err)) QMessageBox::warning(this, tr("Profile not used"), err);
    });
    tools->addAction(tr("&No calibration profile"), this, [this] { setProfile({}); });

    auto* view = menuBar()->addMenu(tr("&View"));
    followAct_ = view->addAction(tr("&Follow the newest data"));
    followAct_->setCheckable(true);
    followAct_->setChecked(true);
    followAct_->setShortcut(QKeySequence(tr("F")));
    connect(followAct_, &QAction::toggled, view_, [this](bool on) {
        view_->setFollowing(on);
        view_->refresh(processor_);
    });
    connect(view_, &widgets::LiveView::followingChanged, followAct_, &QAction::setChecked);
    view->addAction(tr("&Reset session"), this, &LiveWindow::resetSession);

    auto* tb = addToolBar(tr("Live"));
    tb->setObjectName("liveToolbar");
    for (QAction* a :
         {connectAct_, disconnectAct_, recordAct_, stopAct_, calibrateAct_, followAct_})
        tb->addAction(a);
}

void LiveWindow::setBaseSettings(const PipelineSettings& sIn) {
    PipelineSettings s = sIn;
    // "Mounting from the recording" has no recording here: the axis is learnt (auto),
    // unless the profile states it (as the review window does for a recording without one).
    if (s.mountingFromRecording) {
        s.steps.mounting = Mounting::Auto;
        s.mountingFromRecording = false;
    }
    try {
        validateStepSettings(s.steps);
    } catch (const std::exception& e) {
        lastError_ = tr("settings not used: %1").arg(e.what());
        updateStatus();
        return;
    }
    base_ = s;
    QString err;
    LiveSettings ls = liveSettings(&err);
    if (!err.isEmpty()) {  // the profile no longer applies on top: run without it
        profileStatus_ = tr("%1 not used (%2)").arg(QFileInfo(profile_).fileName(), err);
        profile_.clear();
        profileData_.reset();
        ls = liveSettings(nullptr);
    }
    try {
        processor_.setSettings(ls);
    } catch (const std::exception& e) {
        lastError_ = tr("settings not used: %1").arg(e.what());
    }
    view_->clear();
    updateStatus();
}

LiveSettings LiveWindow::liveSettings(QString* error) const {
    LiveSettings ls;
    ls.pipeline = base_;
    if (profileData_) {
        try {
            const calibration::Profile& p = *profileData_;
            if (const std::string why = calibration::profileUnitMismatch(p, "uT"); !why.empty())
                throw std::invalid_argument(why);  // the link's field is in uT
            LiveSettings withProfile = ls;
            calibration::applyProfile(p, withProfile.pipeline,
                                      withProfile.pipeline.steps.mounting == Mounting::Auto);
            // A walk calibration out of the detector's ranges (a short walk) must not
            // take the live processing down: refuse the profile with the reason.
            validateStepSettings(withProfile.pipeline.steps);
            ls = withProfile;
        } catch (const std::exception& e) {
            if (error) *error = QFileInfo(profile_).fileName() + ": " + e.what();
        }
    }
    return ls;
}

bool LiveWindow::setProfile(const QString& path, QString* error) {
    const QString old = profile_;
    std::optional<calibration::Profile> oldData = std::move(profileData_);
    auto restore = [&] {
        profile_ = old;
        profileData_ = std::move(oldData);
    };
    profile_ = path;
    profileData_.reset();
    if (!path.isEmpty()) {
        try {  // read once: the live settings and the status use it from here
            profileData_ = calibration::loadProfile(path.toStdString());
        } catch (const std::exception& e) {
            restore();
            if (error) *error = QFileInfo(path).fileName() + ": " + e.what();
            return false;
        }
    }
    QString err;
    const LiveSettings ls = liveSettings(&err);
    if (!err.isEmpty()) {
        restore();
        if (error) *error = err;
        return false;
    }
    try {
        processor_.setSettings(ls);
    } catch (const std::exception& e) {
        restore();
        if (error) *error = QFileInfo(path).fileName() + ": " + e.what();
        return false;
    }
    QSettings().setValue("live/profile", profile_);
    profileStatus_.clear();
    if (profileData_) {
        profileStatus_ = QFileInfo(profile_).fileName();
        // The verdict in the status: a bad calibration in use must be visible.
        if (profileData_->verdict != calibration::Verdict::Good)
            profileStatus_ += tr(" (%1)").arg(
                QString::fromLatin1(calibration::verdictName(profileData_->verdict)));
    }
    lastSamples_ = 0;
    view_->clear();
    updateStatus();
    return true;
}

void LiveWindow::resetSession() {
    processor_.reset();
    lastSamples_ = 0;
    view_->clear();
    updateStatus();
}

void LiveWindow::connectDialog() {
    ConnectDialog dlg(this);  // shows the remembered settings, saves them when accepted
    if (dlg.exec() != QDialog::Accepted) return;
    const LinkConfig c = dlg.config();
    disconnectLink();  // a virtual unit too
    QString err;
    if (!connectTo(c, &err)) QMessageBox::warning(this, tr("Cannot connect"), err);
}

bool LiveWindow::connectTo(const LinkConfig& config, QString* error) {
    closeLink();  // a virtual unit stays: this may be the connection to it
    SerialLinkSettings s;
    s.protocol = config.protocol;
    try {
        link_ = std::make_unique<SerialLink>(portMaker_(config), s);
    } catch (const std::exception& e) {
        if (error) *error = QString::fromStdString(e.what());
        return false;
    }
    config_ = config;
    lastError_.clear();
    counters_ = LinkCounters{};
    SerialLink* l = link_.get();
    connect(l, &SerialLink::samplesReady, this, &LiveWindow::onSamples);
    connect(l, &SerialLink::countersChanged, this, &LiveWindow::onCounters);
    connect(l, &SerialLink::connectedChanged, this, [this](bool on) {
        connected_ = on;
        if (on) lastError_.clear();
        updateActions();
        updateStatus();
        emit connectedChanged(on);
    });
    connect(l, &SerialLink::errorOccurred, this, [this](const QString& m) {
        lastError_ = m;  // the link reports an error once per episode (with its hints)
        updateStatus();
    });
    connect(l, &SerialLink::recordingStarted, this, [this](const QString& path) {
        recording_ = true;
        recordPath_ = path;
        recordRows_ = 0;
        recordStart_s_ = link_ ? link_->hostTimeNow() : 0.0;
        updateActions();
        updateStatus();
    });
    connect(l, &SerialLink::recordingStopped, this, &LiveWindow::onRecordingStopped);
    resetSession();
    link_->open();
    setWindowTitle(tr("PedNav live — %1 (%2)")
                       .arg(config.port)
                       .arg(QString::fromStdString(config.protocol.name)));
    updateActions();
    return true;
}

QString LiveWindow::cliPath() {
    const QString env = qEnvironmentVariable("PEDNAV_CLI");
    if (!env.isEmpty()) return env;
    return QCoreApplication::applicationDirPath() + "/pednav-cli";
}

bool LiveWindow::startVirtualUnit(const QString& recording, double speed, QString* error) {
    disconnectLink();
    const QString cli = cliPath();
    if (!QFileInfo(cli).isExecutable()) {
        if (error) *error = tr("%1: pednav-cli not found (set PEDNAV_CLI)").arg(cli);
        return false;
    }
    emulator_ = new QProcess(this);
    emulator_->setProcessChannelMode(QProcess::SeparateChannels);
    QProcess* p = emulator_;
    connect(p, &QProcess::readyReadStandardOutput, this, [this, p] {
        if (p != emulator_ || link_ || !p->canReadLine()) return;
        const QString dev = QString::fromLocal8Bit(p->readLine()).trimmed();
        LinkConfig c;
        c.port = dev;
        c.protocol.name = "pns-ascii";
        QString err;
        if (!connectTo(c, &err)) lastError_ = err;
        updateStatus();
    });
    connect(p, qOverload<int, QProcess::ExitStatus>(&QProcess::finished), this,
            [this, p](int code, QProcess::ExitStatus status) {
                if (p != emulator_) return;
                const QString why = QString::fromLocal8Bit(p->readAllStandardError()).trimmed();
                // Its pty is gone: close the link (a recording too), or the worker would keep
                // reopening a device number the system may give to another terminal.
                closeLink();  // delivers the worker's last queued signals after its shutdown
                emulator_ = nullptr;
                p->deleteLater();
                lastError_ = status == QProcess::NormalExit && code == 0
                                 ? tr("virtual unit: end of the recording")
                                 : tr("virtual unit stopped: %1").arg(why.section('\n', -1));
                updateStatus();
            });
    connect(p, &QProcess::errorOccurred, this, [this, p, cli](QProcess::ProcessError e) {
        if (p != emulator_ || e != QProcess::FailedToStart) return;
        emulator_ = nullptr;
        p->deleteLater();
        lastError_ = tr("%1: cannot start: %2").arg(cli, p->errorString());
        updateStatus();
    });
    // It waits for this window to open the device, then streams at the recording's rate.
    p->start(cli, {"emulate", recording, "--protocol", "pns-ascii", "--pty", "--speed",
                   QString::number(speed), "--wait-reader", "30", "--linger", "1"});
    return true;  // failures to start arrive through errorOccurred
}

void LiveWindow::stopVirtualUnit() {
    if (!emulator_) return;
    QProcess* p = emulator_;
    emulator_ = nullptr;
    p->disconnect(this);
    // Without waiting on the GUI thread: SIGTERM, SIGKILL after 2 s if still there.
    connect(p, qOverload<int, QProcess::ExitStatus>(&QProcess::finished), p, &QObject::deleteLater);
    if (p->state() == QProcess::NotRunning) {
        p->deleteLater();
        return;
    }
    p->terminate();
    QTimer::singleShot(2000, p, [p] { p->kill(); });
}

void LiveWindow::disconnectLink() {
    closeLink();
    stopVirtualUnit();
}

void LiveWindow::closeLink() {
    if (!link_) return;
    // Queued close then a bounded shutdown (at most ~3.2 s, then the thread is terminated):
    // a recording is closed (recordingStopped).
    QGuiApplication::setOverrideCursor(Qt::WaitCursor);
    const bool stopped = link_->shutdown(3000);
    QGuiApplication::restoreOverrideCursor();
    if (!stopped)
        lastError_ = tr("%1: the link did not stop within 3 s (driver hung)").arg(config_.port);
    // The worker's last signals (batch, recordingStopped) are queued to the SerialLink.
    QCoreApplication::sendPostedEvents(link_.get(), QEvent::MetaCall);
    processor_.flush();
    view_->refresh(processor_);
    link_.reset();
    connected_ = false;
    recording_ = false;
    updateActions();
    updateStatus();
    emit connectedChanged(false);
}

QString LiveWindow::recordFolder() const {
    const QString def =
        QStandardPaths::writableLocation(QStandardPaths::DocumentsLocation) + "/PedNav recordings";
    return QSettings().value("live/recordFolder", def).toString();
}

void LiveWindow::setRecordFolder(const QString& folder) {
    QSettings().setValue("live/recordFolder", folder);
    updateStatus();
}

bool LiveWindow::startRecording(const QString& pathIn, QString* error) {
    if (!link_) {
        if (error) *error = tr("Connect to a unit first (Link ▸ Connect…).");
        return false;
    }
    QString path = pathIn;
    if (path.isEmpty()) {
        const QString dir = recordFolder();
        if (!QDir().mkpath(dir)) {
            if (error) *error = tr("%1: cannot create the record folder").arg(dir);
            return false;
        }
        // Never over an existing recording (Stop then Start within a second).
        const QString stem = "live-" + QDateTime::currentDateTime().toString("yyyyMMdd-HHmmss");
        path = QDir(dir).filePath(stem + ".csv");
        for (int k = 2;
             QFileInfo::exists(path) ||
             QFileInfo::exists(QDir(dir).filePath(QFileInfo(path).completeBaseName() + ".raw"));
             ++k)
            path = QDir(dir).filePath(stem + QString("-%1.csv").arg(k));
    }
    const QString raw =
        config_.rawLog ? QFileInfo(path).path() + "/" + QFileInfo(path).completeBaseName() + ".raw"
                       : QString();
    link_->startRecording(path, raw);  // recordingStarted / recordingStopped(error) follow
    return true;
}

void LiveWindow::stopRecording() {
    if (link_ && recording_) link_->stopRecording();
}

void LiveWindow::onRecordingStopped(const QString& path, qulonglong rows, const QString& error) {
    recording_ = false;
    recordRows_ = rows;
    updateActions();
    if (!error.isEmpty()) {
        lastError_ = error;
        updateStatus();
        QMessageBox::warning(this, tr("Recording stopped"), error);
        return;
    }
    lastSaved_ = tr("saved %1 (%2)").arg(QFileInfo(path).fileName()).arg(rows);
    updateStatus();
    if (rows > 0) emit recordingFinished(path);
}

void LiveWindow::onSamples(const QVector<LinkSample>& batch) {
    if (batch.isEmpty()) return;
    for (const LinkSample& s : batch) processor_.push(s);
    if (link_) {
        // Arrival of the batch's first frame → now: the worst latency of the batch.
        const double ms = (link_->hostTimeNow() - batch.front().hostTime_s) * 1000.0;
        latency_.last_ms = ms;
        latencyWindowMax_ms_ = std::max(latencyWindowMax_ms_, ms);
        ++latency_.batches;
    }
    if (recording_) recordRows_ += qulonglong(batch.size());
    if (calibration_) calibration_->addLiveSamples(batch);
    if (!refreshTimer_->isActive()) refreshTimer_->start(refreshInterval_ms);
    emit samplesProcessed(batch.size());
}

void LiveWindow::onCounters(const LinkCounters& c) {
    counters_ = c;
}

CalibrationDialog* LiveWindow::openCalibration() {
    if (!calibration_) {
        calibration_ = new CalibrationDialog(this);
        calibration_->setAttribute(Qt::WA_DeleteOnClose);
        connect(calibration_, &CalibrationDialog::profileSaved, this, [this](const QString& p) {
            QString err;
            if (!setProfile(p, &err)) QMessageBox::warning(this, tr("Profile not used"), err);
        });
    }
    calibration_->show();
    calibration_->raise();
    return calibration_;
}

void LiveWindow::updateActions() {
    disconnectAct_->setEnabled(link_ != nullptr);
    recordAct_->setEnabled(link_ != nullptr && !recording_);
    stopAct_->setEnabled(recording_);
}

QString LiveWindow::statusText() const {
    return linkLabel_->text() + " | " + rateLabel_->text() + " | " + recordLabel_->text();
}

void LiveWindow::updateStatus() {
    const LiveStats& st = processor_.stats();
    QString link;
    if (!link_) {
        link = tr("Not connected (Link ▸ Connect…)");
    } else {
        const QString port =
            config_.port.startsWith("/dev/") && !config_.port.startsWith("/dev/pts")
                ? config_.port.mid(5)
                : QFileInfo(config_.port).fileName();
        link = (connected_ ? tr("Connected: %1") : tr("Waiting for %1")).arg(port);
        link += tr(" (%1)").arg(QString::fromStdString(config_.protocol.name));
    }
    link += profileStatus_.isEmpty() ? tr(" · no calibration")
                                     : tr(" · calibration %1").arg(profileStatus_);
    if (!lastError_.isEmpty()) link += " · " + lastError_;
    // The heading's reference period (docs/heading.md): what the operator must do, or did.
    if (const HeadingSample* h = processor_.headingSample(); link_ && h) {
        const HeadingReference* ref = processor_.headingReference();
        if (!h->initialised)
            link += tr(" · heading: keep the unit still (reference period)");
        else if (ref && ref->ended && ref->still)
            link +=
                tr(" · heading reference: %1 s still").arg(ref->end_s - ref->start_s, 0, 'f', 1);
        else if (ref && ref->ended)
            link += processor_.hasGyro()
                        ? tr(" · heading started in motion: no gyro bias estimate, stand still "
                             "2-3 s before walking")
                        : tr(" · heading started in motion: stand still 2-3 s before walking");
    }
    // Bytes but never a frame: the usual wrong protocol or baud rate, said in words.
    if (link_ && connected_ && counters_.goodFrames == 0 && counters_.bytesIn >= kNoFrameBytes)
        link += tr(" · %1 bytes received but no %2 frame: check the protocol and the baud rate")
                    .arg(counters_.bytesIn)
                    .arg(QString::fromStdString(config_.protocol.name));
    linkLabel_->setText(link);
    linkLabel_->setToolTip(link_ ? tr("%1 at %2 baud").arg(config_.port).arg(config_.baud) : link);
    const std::uint64_t bad = counters_.badChecksums + counters_.malformedFrames;
    rateLabel_->setText(tr("%1 samples/s · %2 bad frames · %3 B dropped · %4 gaps · "
                           "latency %5/%6 ms")
                            .arg(samplesPerSecond_, 0, 'f', 0)
                            .arg(bad)
                            .arg(counters_.bytesDropped)
                            .arg(st.gaps)
                            .arg(latency_.last_ms, 0, 'f', 0)
                            .arg(latency_.max_ms, 0, 'f', 0));
    rateLabel_->setToolTip(
        tr("latency: frame arrival to the live buffer, last batch (worst of the last second)\n"
           "device rate %1 Hz, processed at %2 Hz; %3 steps, %4 m; %5 rejected, %6 out of "
           "order, %7 restarts")
            .arg(st.deviceRate_hz, 0, 'f', 1)
            .arg(st.processingRate_hz, 0, 'f', 1)
            .arg(processor_.poses().size())
            .arg(processor_.distance_m(), 0, 'f', 1)
            .arg(st.rejected)
            .arg(st.outOfOrder)
            .arg(st.restarts));
    if (recording_) {
        recordLabel_->setText(
            tr("● REC %1 · %2 samples · %3 s")
                .arg(QFileInfo(recordPath_).fileName())
                .arg(recordRows_)
                .arg(link_ ? link_->hostTimeNow() - recordStart_s_ : 0.0, 0, 'f', 0));
        recordLabel_->setStyleSheet("color: #c00; font-weight: bold");
    } else {
        recordLabel_->setText(lastSaved_.isEmpty() ? tr("not recording") : lastSaved_);
        recordLabel_->setToolTip(tr("record folder: %1").arg(recordFolder()));
        recordLabel_->setStyleSheet({});
    }
}

void LiveWindow::closeEvent(QCloseEvent* e) {
    if (recording_ &&
        QMessageBox::question(this, tr("Stop recording?"),
                              tr("A recording is in progress. Stop it and close the window?")) !=
            QMessageBox::Yes) {
        e->ignore();
        return;
    }
    disconnectLink();
    e->accept();
}

}  // namespace pednav::app
