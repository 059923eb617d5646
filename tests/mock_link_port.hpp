// A mock LinkPort for the serial link tests and benchmark (issue 7): a QIODevice fed from the
// test thread through queued calls, which can be unplugged (ResourceError-like failure, open
// refused) and plugged back.
#pragma once

#include <QIODevice>
#include <QMetaObject>
#include <QMutex>

#include <atomic>
#include <memory>

#include "serial_link.hpp"

namespace pednav::test {

/// State shared between the test thread and the port on the link thread.
struct MockPortState {
    std::atomic<bool> present{true};
    std::atomic<int> opens{0};
    std::atomic<QObject*> port{nullptr};  ///< the live MockLinkPort, for queued calls
};

class MockDevice : public QIODevice {
  public:
    void push(const QByteArray& b) {
        data_.append(b);
        emit readyRead();
    }
    qint64 bytesAvailable() const override { return data_.size() + QIODevice::bytesAvailable(); }
    bool isSequential() const override { return true; }

  protected:
    qint64 readData(char* out, qint64 max) override {
        const qint64 n = std::min<qint64>(max, data_.size());
        std::copy(data_.constData(), data_.constData() + n, out);
        data_.remove(0, int(n));
        return n;
    }
    qint64 writeData(const char*, qint64 n) override { return n; }

  private:
    QByteArray data_;
};

class MockLinkPort : public LinkPort {
    Q_OBJECT
  public:
    explicit MockLinkPort(std::shared_ptr<MockPortState> s) : state_(std::move(s)) {
        state_->port = this;
    }
    ~MockLinkPort() override { state_->port = nullptr; }
    QIODevice* device() override { return &dev_; }
    bool open(QString& error) override {
        if (!state_->present) {
            error = "mock: no such device";
            return false;
        }
        ++state_->opens;
        return dev_.open(QIODevice::ReadWrite);
    }
    void close() override { dev_.close(); }
    QString name() const override { return "mock"; }

  public slots:
    void inject(const QByteArray& bytes) {
        if (dev_.isOpen()) dev_.push(bytes);
    }
    void unplug() {
        state_->present = false;
        emit failed("mock: the device has been removed (ResourceError)", true);
    }

  private:
    std::shared_ptr<MockPortState> state_;
    MockDevice dev_;
};

inline LinkPortFactory mockFactory(std::shared_ptr<MockPortState> s) {
    return [s]() { return std::make_unique<MockLinkPort>(s); };
}

/// Queues `bytes` into the live mock port (no-op when there is none).
inline void injectBytes(MockPortState& s, const QByteArray& bytes) {
    if (QObject* p = s.port.load())
        QMetaObject::invokeMethod(p, "inject", Qt::QueuedConnection, Q_ARG(QByteArray, bytes));
}

}  // namespace pednav::test
