// The live serial link of the GUI (issue 7, docs/protocol.md §GUI link).
#include "serial_link.hpp"

#include <QElapsedTimer>
#include <QMetaObject>
#include <QSerialPort>
#include <QTimer>

#include <chrono>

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

SerialLinkWorker::SerialLinkWorker(LinkPortFactory factory, SerialLinkSettings settings)
    : factory_(std::move(factory)),
      settings_(std::move(settings)),
      decoder_(makeDecoder(settings_.protocol)) {}

SerialLinkWorker::~SerialLinkWorker() {
    if (port_) port_->close();
}

void SerialLinkWorker::start() {
    if (running_) return;
    running_ = true;
    startNs_ = nowNs();
    if (!batchTimer_) {
        batchTimer_ = new QTimer(this);
        batchTimer_->setTimerType(Qt::PreciseTimer);
        connect(batchTimer_, &QTimer::timeout, this, &SerialLinkWorker::emitBatch);
        reconnectTimer_ = new QTimer(this);
        connect(reconnectTimer_, &QTimer::timeout, this, &SerialLinkWorker::tryOpen);
    }
    if (!port_) {
        port_ = factory_();
        connect(port_.get(), &LinkPort::failed, this, &SerialLinkWorker::onFailed);
        connect(port_->device(), &QIODevice::readyRead, this, &SerialLinkWorker::onReadyRead);
    }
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
                   static_cast<std::size_t>(bytes.size()), double(nowNs() - startNs_) * 1e-9,
                   decoded_);
    for (const auto& s : decoded_) pending_.push_back(s);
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
    : QObject(parent) {
    registerTypes();
    worker_ = new SerialLinkWorker(std::move(factory), std::move(settings));
    worker_->moveToThread(&thread_);
    connect(&thread_, &QThread::finished, worker_, &QObject::deleteLater);
    connect(worker_, &SerialLinkWorker::samplesReady, this, &SerialLink::samplesReady);
    connect(worker_, &SerialLinkWorker::countersChanged, this, &SerialLink::countersChanged);
    connect(worker_, &SerialLinkWorker::connectedChanged, this, &SerialLink::connectedChanged);
    connect(worker_, &SerialLinkWorker::errorOccurred, this, &SerialLink::errorOccurred);
    // Direct: QThread::quit is thread-safe, and the owner may be blocked in wait().
    connect(worker_, &SerialLinkWorker::stopped, &thread_, &QThread::quit, Qt::DirectConnection);
    thread_.setObjectName("pednav-serial-link");
    thread_.start();
}

LinkPortFactory SerialLink::serialPortFactory(const QString& portName, qint32 baud) {
    return [portName, baud]() { return std::make_unique<SerialPortAdapter>(portName, baud); };
}

SerialLink::~SerialLink() {
    if (!shutdown(3000)) {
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

bool SerialLink::shutdown(int timeout_ms) {
    if (!thread_.isRunning()) return true;
    QMetaObject::invokeMethod(worker_, "finish", Qt::QueuedConnection);  // stopped → quit
    if (thread_.wait(static_cast<unsigned long>(std::max(0, timeout_ms)))) return true;
    thread_.quit();
    return thread_.wait(200);
}

}  // namespace pednav
