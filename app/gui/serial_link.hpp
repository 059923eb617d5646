// The live serial link of the GUI (issue 7, docs/protocol.md §GUI link), after QGroundControl's
// SerialLink: a worker QObject on its own QThread owns the port and the frame decoder; the GUI
// reaches it only through queued calls (SerialLink's methods) and signals. Samples reach the
// GUI in batches (every batchInterval_ms); an error is reported once per episode; a vanished
// port (QSerialPort::ResourceError, e.g. unplugged) is closed and reopened automatically when
// it comes back; shutdown is bounded (quit + wait with a timeout).
#pragma once

#include <QIODevice>
#include <QMetaType>
#include <QObject>
#include <QString>
#include <QThread>
#include <QVector>

#include <functional>
#include <memory>

#include "pednav/core/protocol.hpp"

Q_DECLARE_METATYPE(pednav::LinkSample)
Q_DECLARE_METATYPE(QVector<pednav::LinkSample>)
Q_DECLARE_METATYPE(pednav::LinkCounters)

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
    SerialLinkWorker(LinkPortFactory factory, SerialLinkSettings settings);
    ~SerialLinkWorker() override;

  public slots:
    void start();   ///< open the port, keep reopening it while absent
    void stop();    ///< close the port, flush the last batch
    void finish();  ///< stop, destroy the port, then emit stopped() (the thread quits)

  signals:
    void samplesReady(const QVector<pednav::LinkSample>& batch);
    void countersChanged(const pednav::LinkCounters& counters);
    void connectedChanged(bool connected);
    void errorOccurred(const QString& message);
    void stopped();

  private:
    void tryOpen();
    void onReadyRead();
    void onFailed(const QString& message, bool lost);
    void emitBatch();
    void reportOnce(const QString& message);

    LinkPortFactory factory_;
    SerialLinkSettings settings_;
    std::unique_ptr<LinkPort> port_;
    std::unique_ptr<FrameDecoder> decoder_;
    QTimer* batchTimer_ = nullptr;
    QTimer* reconnectTimer_ = nullptr;
    std::vector<LinkSample> decoded_;
    QVector<LinkSample> pending_;
    qint64 startNs_ = 0;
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
    bool shutdown(int timeout_ms = 3000);
    bool isRunning() const { return thread_.isRunning(); }

  signals:
    void samplesReady(const QVector<pednav::LinkSample>& batch);
    void countersChanged(const pednav::LinkCounters& counters);
    void connectedChanged(bool connected);
    void errorOccurred(const QString& message);

  private:
    QThread thread_;
    SerialLinkWorker* worker_;
};

}  // namespace pednav
