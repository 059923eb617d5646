// The live serial link of the GUI (issue 7, docs/protocol.md §GUI link), after QGroundControl's
// SerialLink: a worker QObject on its own QThread owns the port and the frame decoder; the GUI
// reaches it only through queued calls (SerialLink's methods) and signals. Samples reach the
// GUI in batches (every batchInterval_ms); an error is reported once per episode; a vanished
// port (QSerialPort::ResourceError, e.g. unplugged) is closed and reopened automatically when
// it comes back; shutdown is bounded (quit + wait with a timeout). Recording (a native file
// through LinkRecorder, optionally a raw byte log) also runs on the worker thread, so disk I/O
// never blocks the GUI.
#pragma once

#include <QIODevice>
#include <QMetaType>
#include <QObject>
#include <QString>
#include <QThread>
#include <QVector>

#include <functional>
#include <memory>

#include "pednav/core/link_recorder.hpp"
#include "pednav/core/protocol.hpp"

Q_DECLARE_METATYPE(pednav::LinkSample)
Q_DECLARE_METATYPE(QVector<pednav::LinkSample>)
Q_DECLARE_METATYPE(pednav::LinkCounters)

class QFile;
class QSerialPort;
class QTimer;

namespace pednav {

/// The port as the worker sees it: a QIODevice that can be opened and closed and reports
/// failures. QSerialPort in production (SerialPortAdapter), a mock device in tests. Created,
/// used and destroyed on the worker thread.
class LinkPort : public QObject {
    Q_OBJECT
  public:
    using QObject::QObject;
    ~LinkPort() override = default;
    virtual QIODevice* device() = 0;
    /// Opens the port; false with `error` set when it cannot be opened (yet).
    virtual bool open(QString& error) = 0;
    virtual void close() = 0;
    virtual QString name() const = 0;

  signals:
    /// A failure of the open port. `lost`: the port is gone (unplugged): close and reconnect.
    void failed(const QString& message, bool lost);
};

/// QSerialPort behind LinkPort: raw 8N1 at `baud`, no flow control.
class SerialPortAdapter : public LinkPort {
    Q_OBJECT
  public:
    SerialPortAdapter(QString portName, qint32 baud, QObject* parent = nullptr);
    QIODevice* device() override;
    bool open(QString& error) override;
    void close() override;
    QString name() const override { return portName_; }

  private:
    QSerialPort* port_;
    QString portName_;
    qint32 baud_;
};

/// Makes the port on the worker thread.
using LinkPortFactory = std::function<std::unique_ptr<LinkPort>()>;

struct SerialLinkSettings {
    ProtocolOptions protocol;
    int batchInterval_ms = 33;  ///< ~30 Hz: arrival → batch stays under 50 ms with jitter
    int reconnectInterval_ms = 500;
};

/// Lives on the link thread. Use through SerialLink.
class SerialLinkWorker : public QObject {
    Q_OBJECT
  public:
    /// `originNs`: steady-clock nanoseconds of host time 0 (LinkSample::hostTime_s).
    SerialLinkWorker(LinkPortFactory factory, SerialLinkSettings settings, qint64 originNs);
    ~SerialLinkWorker() override;

  public slots:
    void start();   ///< open the port, keep reopening it while absent
    void stop();    ///< close the port, flush the last batch, stop a recording
    void finish();  ///< stop, destroy the port, then emit stopped() (the thread quits)
    /// Records every decoded sample to the native file `path` and, when `rawLogPath` is not
    /// empty, every byte read to that file. A recording in progress is stopped first.
    void startRecording(const QString& path, const QString& rawLogPath);
    /// Flushes and closes the files; emits recordingStopped. No-op when not recording.
    void stopRecording();

  signals:
    void samplesReady(const QVector<pednav::LinkSample>& batch);
    void countersChanged(const pednav::LinkCounters& counters);
    void connectedChanged(bool connected);
    void errorOccurred(const QString& message);
    void recordingStarted(const QString& path);
    /// `error`: empty on success, else what failed, naming the file.
    void recordingStopped(const QString& path, qulonglong rows, const QString& error);
    void stopped();

  private:
    void ensurePort();
    void tryOpen();
    void onReadyRead();
    void onFailed(const QString& message, bool lost);
    void emitBatch();
    void reportOnce(const QString& message);
    void record(const QByteArray& bytes);  ///< raw log + the samples in decoded_
    void flushRecording();
    /// Closes the files; emits recordingStopped with `error`, or the close error if any.
    void endRecording(QString error);

    LinkPortFactory factory_;
    SerialLinkSettings settings_;
    std::unique_ptr<LinkPort> port_;
    std::unique_ptr<FrameDecoder> decoder_;
    QTimer* batchTimer_ = nullptr;
    QTimer* reconnectTimer_ = nullptr;
    std::vector<LinkSample> decoded_;
    QVector<LinkSample> pending_;
    qint64 originNs_;
    std::unique_ptr<LinkRecorder> recorder_;
    std::unique_ptr<QFile> rawLog_;  ///< made on the worker thread
    QString recordPath_;
    bool connected_ = false, errorReported_ = false, running_ = false;
    std::uint64_t lastGood_ = ~0ull, lastDropped_ = ~0ull;
};

/// The GUI side: owns the thread. All calls are queued to the worker; signals arrive on the
/// thread that created the SerialLink.
class SerialLink : public QObject {
    Q_OBJECT
  public:
    /// Throws what makeDecoder throws for bad protocol options (checked before the thread
    /// starts).
    SerialLink(LinkPortFactory factory, SerialLinkSettings settings, QObject* parent = nullptr);
    /// A QSerialPort named `portName` (e.g. "/dev/ttyUSB0").
    static LinkPortFactory serialPortFactory(const QString& portName, qint32 baud);
    ~SerialLink() override;

    void open();   ///< queued: open the port (and keep reopening it while it is absent)
    void close();  ///< queued: close the port, flush the last batch
    /// Stops the worker and the thread, waiting at most `timeout_ms`. True when it stopped.
    /// A recording is closed first (recordingStopped).
    bool shutdown(int timeout_ms = 3000);
    bool isRunning() const { return thread_.isRunning(); }

    /// Queued: records every decoded sample to the native recording `path` (the channels of
    /// its first sample; LinkRecorder), and, when `rawLogPath` is not empty, every byte read
    /// from the port, unmodified, to that file. Both are written on the link thread and flushed
    /// at least every second; a reconnection keeps recording into the same files. Emits
    /// recordingStarted(path), or recordingStopped with the error when a file cannot be
    /// created. A recording in progress is stopped first.
    void startRecording(const QString& path, const QString& rawLogPath = {});
    /// Queued: closes the recording (recordingStopped). close() and shutdown() do it too.
    void stopRecording();

    /// Now, in seconds on the clock of LinkSample::hostTime_s (steady clock, origin at the
    /// construction of this SerialLink): latency = hostTimeNow() - sample.hostTime_s.
    /// Thread-safe.
    double hostTimeNow() const;

  signals:
    void samplesReady(const QVector<pednav::LinkSample>& batch);
    void countersChanged(const pednav::LinkCounters& counters);
    void connectedChanged(bool connected);
    void errorOccurred(const QString& message);
    void recordingStarted(const QString& path);
    /// Once per recording: `rows` samples written to `path`; `error` empty on success, else
    /// the failure (naming the file) that stopped it.
    void recordingStopped(const QString& path, qulonglong rows, const QString& error);

  private:
    const qint64 originNs_;  ///< steady-clock ns of host time 0
    QThread thread_;
    SerialLinkWorker* worker_;
    bool shutdownTimedOut_ = false;  ///< the destructor then terminates without waiting again
};

}  // namespace pednav
