// The live serial link of the GUI (issue 7, docs/protocol.md §GUI link).
#include "serial_link.hpp"

#include <QElapsedTimer>
#include <QFile>
#include <QMetaObject>
#include <QSerialPort>
#include <QTimer>

#include <chrono>
#include <exception>

namespace pednav {

namespace {

void registerTypes() {
    qRegisterMetaType<pednav::LinkSample>("pednav::LinkSample");
    qRegisterMetaType<QVector<pednav::LinkSample>>("QVector<pednav::LinkSample>");
    qRegisterMetaType<pednav::LinkCounters>("pednav::LinkCounters");
}

qint64 nowNs() {
    using namespace std::chrono;
    return duration_cast<nanoseconds>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace

// SerialPortAdapter -----------------------------------------------------------------------------

SerialPortAdapter::SerialPortAdapter(QString portName, qint32 baud, QObject* parent)
    : LinkPort(parent), port_(new QSerialPort(this)), portName_(std::move(portName)), baud_(baud) {
    connect(port_, &QSerialPort::errorOccurred, this, [this](QSerialPort::SerialPortError e) {
        if (e == QSerialPort::NoError || e == QSerialPort::TimeoutError) return;
        if (!port_->isOpen()) return;  // open() reports its own failures
        const bool lost = e == QSerialPort::ResourceError || e == QSerialPort::PermissionError ||
                          e == QSerialPort::DeviceNotFoundError;
        emit failed(portName_ + ": " + port_->errorString(), lost);
    });
}

QIODevice* SerialPortAdapter::device() {
    return port_;
}

bool SerialPortAdapter::open(QString& error) {
    port_->setPortName(portName_);
    if (!port_->open(QIODevice::ReadWrite)) {
        error = portName_ + ": " + port_->errorString();
        if (port_->error() == QSerialPort::PermissionError)
            error += QString::fromLatin1(kSerialPermissionHint);
        port_->clearError();
        return false;
    }
    if (!port_->setBaudRate(baud_) || !port_->setDataBits(QSerialPort::Data8) ||
        !port_->setParity(QSerialPort::NoParity) || !port_->setStopBits(QSerialPort::OneStop) ||
        !port_->setFlowControl(QSerialPort::NoFlowControl)) {
        error = portName_ + ": cannot configure: " + port_->errorString();
        port_->close();
        port_->clearError();
        return false;
    }
    return true;
}

void SerialPortAdapter::close() {
    if (port_->isOpen()) port_->close();
    port_->clearError();
}

// SerialLinkWorker ------------------------------------------------------------------------------

SerialLinkWorker::SerialLinkWorker(LinkPortFactory factory, SerialLinkSettings settings,
                                   qint64 originNs)
    : factory_(std::move(factory)),
      settings_(std::move(settings)),
      decoder_(makeDecoder(settings_.protocol)),
      originNs_(originNs) {}

SerialLinkWorker::~SerialLinkWorker() {
    // A recording still open here (the thread was terminated) is closed quietly by the
    // destructors of LinkRecorder and QFile.
    if (port_) port_->close();
}

void SerialLinkWorker::ensurePort() {
    if (port_) return;
    port_ = factory_();
    connect(port_.get(), &LinkPort::failed, this, &SerialLinkWorker::onFailed);
    connect(port_->device(), &QIODevice::readyRead, this, &SerialLinkWorker::onReadyRead);
}

void SerialLinkWorker::start() {
    if (running_) return;
    running_ = true;
    if (!batchTimer_) {
        batchTimer_ = new QTimer(this);
        batchTimer_->setTimerType(Qt::PreciseTimer);
        connect(batchTimer_, &QTimer::timeout, this, &SerialLinkWorker::emitBatch);
        reconnectTimer_ = new QTimer(this);
        connect(reconnectTimer_, &QTimer::timeout, this, &SerialLinkWorker::tryOpen);
    }
    ensurePort();
    batchTimer_->start(settings_.batchInterval_ms);
    tryOpen();
}

void SerialLinkWorker::stop() {
    if (running_) {
        running_ = false;
        if (reconnectTimer_) reconnectTimer_->stop();
        if (batchTimer_) batchTimer_->stop();
        if (port_) port_->close();
        if (connected_) {
            connected_ = false;
            emit connectedChanged(false);
        }
        emitBatch();
    }
    endRecording({});
}

void SerialLinkWorker::finish() {
    stop();
    port_.reset();  // destroyed on this thread
    emit stopped();
}

void SerialLinkWorker::tryOpen() {
    if (!running_ || connected_) return;
    QString error;
    if (port_->open(error)) {
        reconnectTimer_->stop();
        decoder_->reset();  // a partial frame from before is worthless
        connected_ = true;
        errorReported_ = false;
        emit connectedChanged(true);
        onReadyRead();  // bytes that arrived before the signal was connected
        return;
    }
    reportOnce(error);
    if (!reconnectTimer_->isActive()) reconnectTimer_->start(settings_.reconnectInterval_ms);
}

void SerialLinkWorker::onReadyRead() {
    if (!connected_) return;
    const QByteArray bytes = port_->device()->readAll();
    if (bytes.isEmpty()) return;
    decoded_.clear();
    decoder_->feed(reinterpret_cast<const std::uint8_t*>(bytes.constData()),
                   static_cast<std::size_t>(bytes.size()), double(nowNs() - originNs_) * 1e-9,
                   decoded_);
    if (recorder_) record(bytes);
    for (const auto& s : decoded_) pending_.push_back(s);
}

void SerialLinkWorker::startRecording(const QString& path, const QString& rawLogPath) {
    endRecording({});
    ensurePort();  // for its name in the metadata
    auto rec = std::make_unique<LinkRecorder>(QFile::encodeName(path).toStdString(),
                                              port_->name().toStdString(), settings_.protocol.name);
    try {
        rec->checkWritable();  // fail now, not with the first frame
    } catch (const std::exception& e) {
        emit recordingStopped(path, 0, QString::fromLocal8Bit(e.what()));
        return;
    }
    std::unique_ptr<QFile> raw;
    if (!rawLogPath.isEmpty()) {
        raw = std::make_unique<QFile>(rawLogPath);
        if (!raw->open(QIODevice::WriteOnly | QIODevice::Truncate)) {
            emit recordingStopped(
                path, 0, rawLogPath + ": cannot create the raw log: " + raw->errorString());
            return;
        }
    }
    recorder_ = std::move(rec);
    rawLog_ = std::move(raw);
    recordPath_ = path;
    emit recordingStarted(path);
}

void SerialLinkWorker::stopRecording() {
    endRecording({});
}

void SerialLinkWorker::record(const QByteArray& bytes) {
    if (rawLog_ && rawLog_->write(bytes) != bytes.size()) {
        endRecording(rawLog_->fileName() + ": cannot write the raw log: " + rawLog_->errorString());
        return;
    }
    try {
        recorder_->add(decoded_);
    } catch (const std::exception& e) {
        endRecording(QString::fromLocal8Bit(e.what()));
    }
}

void SerialLinkWorker::flushRecording() {
    if (!recorder_) return;
    try {
        recorder_->flushIfDue();  // at least every second
    } catch (const std::exception& e) {
        endRecording(QString::fromLocal8Bit(e.what()));
        return;
    }
    // The raw log is flushed on every batch tick (a no-op when nothing was written).
    if (rawLog_ && !rawLog_->flush())
        endRecording(rawLog_->fileName() + ": cannot write the raw log: " + rawLog_->errorString());
}

void SerialLinkWorker::endRecording(QString error) {
    if (!recorder_) return;
    std::unique_ptr<LinkRecorder> rec = std::move(recorder_);
    std::unique_ptr<QFile> raw = std::move(rawLog_);
    const QString path = recordPath_;
    recordPath_.clear();
    if (raw) {
        if (!raw->flush() && error.isEmpty())
            error = raw->fileName() + ": cannot write the raw log: " + raw->errorString();
        raw->close();
    }
    try {
        rec->close();  // no frame: an empty but valid recording
    } catch (const std::exception& e) {
        if (error.isEmpty()) error = QString::fromLocal8Bit(e.what());
    }
    emit recordingStopped(path, qulonglong(rec->rows()), error);
}

void SerialLinkWorker::onFailed(const QString& message, bool lost) {
    reportOnce(message);
    if (!lost) return;
    port_->close();
    if (connected_) {
        connected_ = false;
        emit connectedChanged(false);
    }
    if (running_ && !reconnectTimer_->isActive())
        reconnectTimer_->start(settings_.reconnectInterval_ms);
}

void SerialLinkWorker::reportOnce(const QString& message) {
    if (errorReported_) return;
    errorReported_ = true;
    emit errorOccurred(message);
}

void SerialLinkWorker::emitBatch() {
    flushRecording();
    if (!pending_.isEmpty()) {
        QVector<LinkSample> batch;
        batch.swap(pending_);
        emit samplesReady(batch);
    }
    const LinkCounters& c = decoder_->counters();
    if (c.goodFrames != lastGood_ || c.bytesDropped != lastDropped_) {
        lastGood_ = c.goodFrames;
        lastDropped_ = c.bytesDropped;
        emit countersChanged(c);
    }
}

// SerialLink ------------------------------------------------------------------------------------

SerialLink::SerialLink(LinkPortFactory factory, SerialLinkSettings settings, QObject* parent)
    : QObject(parent), originNs_(nowNs()) {
    registerTypes();
    worker_ = new SerialLinkWorker(std::move(factory), std::move(settings), originNs_);
    worker_->moveToThread(&thread_);
    connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
    connect(worker_, &SerialLinkWorker::samplesReady, this, &SerialLink::samplesReady);
    connect(worker_, &SerialLinkWorker::countersChanged, this, &SerialLink::countersChanged);
    connect(worker_, &SerialLinkWorker::connectedChanged, this, &SerialLink::connectedChanged);
    connect(worker_, &SerialLinkWorker::errorOccurred, this, &SerialLink::errorOccurred);
    connect(worker_, &SerialLinkWorker::recordingStarted, this, &SerialLink::recordingStarted);
    connect(worker_, &SerialLinkWorker::recordingStopped, this, &SerialLink::recordingStopped);
    // Direct: QThread::quit is thread-safe, and the owner may be blocked in wait().
    connect(worker_, &SerialLinkWorker::stopped, &thread_, &QThread::quit, Qt::DirectConnection);
    thread_.setObjectName("pednav-serial-link");
    thread_.start();
}

LinkPortFactory SerialLink::serialPortFactory(const QString& portName, qint32 baud) {
    return [portName, baud]() { return std::make_unique<SerialPortAdapter>(portName, baud); };
}

SerialLink::~SerialLink() {
    // After a shutdown that timed out, do not wait a second time.
    if (shutdownTimedOut_ || !shutdown(3000)) {
        // The worker is stuck (a blocking driver call): do not wait forever on exit.
        thread_.terminate();
        thread_.wait(1000);
    }
}

void SerialLink::open() {
    if (thread_.isRunning()) QMetaObject::invokeMethod(worker_, "start", Qt::QueuedConnection);
}

void SerialLink::close() {
    if (thread_.isRunning()) QMetaObject::invokeMethod(worker_, "stop", Qt::QueuedConnection);
}

void SerialLink::startRecording(const QString& path, const QString& rawLogPath) {
    if (!thread_.isRunning()) {
        emit recordingStopped(path, 0, path + ": cannot record: the link is shut down");
        return;
    }
    QMetaObject::invokeMethod(worker_, "startRecording", Qt::QueuedConnection, Q_ARG(QString, path),
                              Q_ARG(QString, rawLogPath));
}

void SerialLink::stopRecording() {
    if (thread_.isRunning())
        QMetaObject::invokeMethod(worker_, "stopRecording", Qt::QueuedConnection);
}

double SerialLink::hostTimeNow() const {
    return double(nowNs() - originNs_) * 1e-9;
}

bool SerialLink::shutdown(int timeout_ms) {
    if (!thread_.isRunning()) return true;
    QMetaObject::invokeMethod(worker_, "finish", Qt::QueuedConnection);  // stopped → quit
    if (thread_.wait(static_cast<unsigned long>(std::max(0, timeout_ms)))) return true;
    thread_.quit();
    const bool ok = thread_.wait(200);
    shutdownTimedOut_ = !ok;
    return ok;
}

}  // namespace pednav
