// The Qt serial link worker with a mock port, no GUI (issue 7, docs/protocol.md §GUI link):
// batches, an error reported once, reconnection after an unplug, bounded shutdown.
#include <QSignalSpy>
#include <QtTest>

#include "mock_link_port.hpp"
#include "pednav/core/protocol.hpp"
#include "serial_link.hpp"

using namespace pednav;

namespace {

QByteArray frames(int first, int count) {
    auto enc = makeEncoder({"pns-ascii", {}, {}});
    std::string out;
    for (int i = first; i < first + count; ++i) {
        LinkSample s;
        s.deviceTime_s = 0.01 * i;
        s.values[kAccX] = i;
        s.values[kAccY] = 0;
        s.values[kAccZ] = 9.81;
        enc->encode(s, out);
    }
    return QByteArray(out.data(), int(out.size()));
}

int total(const QSignalSpy& spy) {
    int n = 0;
    for (const auto& args : spy) n += args.at(0).value<QVector<LinkSample>>().size();
    return n;
}

}  // namespace

class TestSerialLink : public QObject {
    Q_OBJECT
  private slots:
    void samplesArriveInBatches() {
        auto state = std::make_shared<test::MockPortState>();
        SerialLinkSettings settings;
        SerialLink link(test::mockFactory(state), settings);
        QSignalSpy batches(&link, &SerialLink::samplesReady);
        QSignalSpy connected(&link, &SerialLink::connectedChanged);
        link.open();
        QTRY_VERIFY_WITH_TIMEOUT(connected.count() >= 1, 20000);
        QVERIFY(connected.first().at(0).toBool());
        // 200 frames in 200 writes, split mid-frame too.
        const QByteArray bytes = frames(0, 200);
        const int step = bytes.size() / 200 + 3;
        for (int i = 0; i < bytes.size(); i += step) test::injectBytes(*state, bytes.mid(i, step));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 200, 20000);
        QVERIFY2(batches.count() < 200, "samples must be batched, not sent one by one");
        int expected = 0;
        for (const auto& args : batches) {
            const auto b = args.at(0).value<QVector<LinkSample>>();
            QVERIFY(!b.isEmpty());
            for (const auto& s : b) QCOMPARE(s.values[kAccX], double(expected++));
        }
        QVERIFY(link.shutdown(20000));
    }

    void errorReportedOnceAndReconnects() {
        auto state = std::make_shared<test::MockPortState>();
        SerialLinkSettings settings;
        settings.reconnectInterval_ms = 20;
        SerialLink link(test::mockFactory(state), settings);
        QSignalSpy errors(&link, &SerialLink::errorOccurred);
        QSignalSpy connected(&link, &SerialLink::connectedChanged);
        QSignalSpy batches(&link, &SerialLink::samplesReady);
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);
        test::injectBytes(*state, frames(0, 10));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 10, 20000);

        QMetaObject::invokeMethod(state->port.load(), "unplug", Qt::QueuedConnection);
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 2, 20000);
        QCOMPARE(connected.at(1).at(0).toBool(), false);
        // Reconnection attempts keep failing while it is unplugged: still one error.
        const int opensBefore = state->opens;
        QTest::qWait(300);
        QCOMPARE(errors.count(), 1);
        QVERIFY(errors.first().at(0).toString().contains("removed"));
        QCOMPARE(int(state->opens), opensBefore);

        state->present = true;  // plugged back
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 3, 20000);
        QCOMPARE(connected.at(2).at(0).toBool(), true);
        test::injectBytes(*state, frames(10, 10));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 20, 20000);
        QCOMPARE(errors.count(), 1);
        QVERIFY(link.shutdown(20000));
    }

    void openFailureReportedOnce() {
        auto state = std::make_shared<test::MockPortState>();
        state->present = false;
        SerialLinkSettings settings;
        settings.reconnectInterval_ms = 10;
        SerialLink link(test::mockFactory(state), settings);
        QSignalSpy errors(&link, &SerialLink::errorOccurred);
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(errors.count(), 1, 20000);
        QTest::qWait(200);
        QCOMPARE(errors.count(), 1);
        QVERIFY(errors.first().at(0).toString().contains("no such device"));
    }  // the destructor shuts down (bounded)

    void shutdownIsBounded() {
        auto state = std::make_shared<test::MockPortState>();
        auto link = std::make_unique<SerialLink>(test::mockFactory(state), SerialLinkSettings{});
        link->open();
        for (int i = 0; i < 50; ++i) test::injectBytes(*state, frames(i * 20, 20));
        QVERIFY(link->shutdown(20000));
        QVERIFY(!link->isRunning());
        QVERIFY(link->shutdown(0));  // idempotent
        link.reset();
        QVERIFY(state->port.load() == nullptr);  // the port was destroyed on its thread
    }

    void badProtocolThrowsBeforeTheThreadStarts() {
        SerialLinkSettings settings;
        settings.protocol.name = "nmea";
        auto state = std::make_shared<test::MockPortState>();
        QVERIFY_EXCEPTION_THROWN(SerialLink(test::mockFactory(state), settings),
                                 std::invalid_argument);
    }
};

QTEST_GUILESS_MAIN(TestSerialLink)
#include "test_serial_link.moc"
