// The Qt serial link worker with a mock port, no GUI (issue 7, docs/protocol.md §GUI link):
// batches, an error reported once, reconnection after an unplug, bounded shutdown, recording
// on the worker thread (native file, raw byte log, across a reconnection, failures), the host
// clock shared with the GUI.
#include <QFile>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include "mock_link_port.hpp"
#include "pednav/core/import.hpp"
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

/// A sample with every sensor, values that use the 7 significant digits of the text formats.
LinkSample fullSample(int i) {
    LinkSample s;
    s.deviceTime_s = 12.5 + 0.01 * i;
    s.values[kAccX] = 0.1234567 * i - 3.25;
    s.values[kAccY] = -0.2 + 1e-4 * i;
    s.values[kAccZ] = 9.80665 + 0.001 * (i % 7);
    s.values[kGyroX] = 0.0012345 * (i % 11);
    s.values[kGyroY] = -0.5 + 0.01 * i;
    s.values[kGyroZ] = 1.0 / (i + 3);
    s.values[kMagX] = 21.1 + 0.1 * i;
    s.values[kMagY] = -1.9;
    s.values[kMagZ] = -42.3 - 0.01 * i;
    s.values[kPressure] = 963.2 + 0.001 * i;
    return s;
}

QByteArray fullFrames(int first, int count) {
    auto enc = makeEncoder({"pns-ascii", {}, {}});
    std::string out;
    for (int i = first; i < first + count; ++i) enc->encode(fullSample(i), out);
    return QByteArray(out.data(), int(out.size()));
}

/// Injects `bytes` in uneven chunks (frames split anywhere).
void injectChunked(test::MockPortState& state, const QByteArray& bytes) {
    for (int i = 0, k = 0; i < bytes.size(); i += 17 + (k++ % 5) * 23)
        test::injectBytes(state, bytes.mid(i, 17 + (k % 5) * 23));
}

QByteArray fileBytes(const QString& path) {
    QFile f(path);
    return f.open(QIODevice::ReadOnly) ? f.readAll() : QByteArray();
}

/// The samples of every batch of `spy` (samplesReady), in order.
QVector<LinkSample> arrived(const QSignalSpy& spy) {
    QVector<LinkSample> all;
    for (const auto& args : spy) all += args.at(0).value<QVector<LinkSample>>();
    return all;
}

/// The native file `path` holds exactly the samples fullSample(0 .. count-1), with every
/// channel, within the 7 significant digits of the text, and the host arrival time of each:
/// those of `samples` (the samples the link delivered, row for row) exactly.
void verifyRecorded(const QString& path, int count, const QVector<LinkSample>& samples) {
    const Recording rec = importNative(QFile::encodeName(path).toStdString());
    QCOMPARE(int(rec.size()), count);
    QVERIFY(rec.warnings.empty());
    QCOMPARE(int(rec.hostTime_s.size()), count);
    QVERIFY(samples.size() >= count);
    for (int i = 0; i < count; ++i) {
        // Seconds since the SerialLink's construction, never going back (one chunk's frames
        // share their arrival time).
        QVERIFY2(std::isfinite(rec.hostTime_s[i]) && rec.hostTime_s[i] >= 0 &&
                     (i == 0 || rec.hostTime_s[i] >= rec.hostTime_s[i - 1]),
                 qPrintable(QString("host time of row %1: %2").arg(i).arg(rec.hostTime_s[i])));
        QCOMPARE(rec.time_s[i], samples[i].deviceTime_s);     // the same sample
        QVERIFY2(rec.hostTime_s[i] == samples[i].hostTime_s,  // exact: shortest round trip
                 qPrintable(QString("host time of row %1: %2 != %3")
                                .arg(i)
                                .arg(rec.hostTime_s[i], 0, 'g', 17)
                                .arg(samples[i].hostTime_s, 0, 'g', 17)));
    }
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    const Channel* gyro = rec.find(ChannelKind::AngularRate);
    const Channel* mag = rec.find(ChannelKind::MagneticField);
    const Channel* pressure = rec.find(ChannelKind::Pressure);
    QVERIFY(acc && gyro && mag && pressure);
    QCOMPARE(int(gyro->axisCount()), 3);
    auto meta = [&](const std::string& key) {
        for (const auto& [k, v] : rec.meta.extra)
            if (k == key) return QString::fromStdString(v);
        return QString();
    };
    QCOMPARE(meta("original_format"), QString("live-pns-ascii"));
    QCOMPARE(meta("link_port"), QString("mock"));
    QCOMPARE(meta("link_protocol"), QString("pns-ascii"));
    auto close = [](double got, double want) {
        return std::abs(got - want) <= 1e-6 * std::abs(want) + 1e-12;
    };
    for (int i = 0; i < count; ++i) {
        const LinkSample s = fullSample(i);
        QVERIFY2(std::abs(rec.time_s[i] - s.deviceTime_s) <= 1e-9,
                 qPrintable(QString("time of row %1").arg(i)));
        const double got[] = {acc->axes[0][i],     acc->axes[1][i],  acc->axes[2][i],
                              gyro->axes[0][i],    gyro->axes[1][i], gyro->axes[2][i],
                              mag->axes[0][i],     mag->axes[1][i],  mag->axes[2][i],
                              pressure->axes[0][i]};
        for (std::size_t k = 0; k < kLinkChannelCount; ++k)
            QVERIFY2(close(got[k], s.values[k]), qPrintable(QString("row %1 channel %2: %3 != %4")
                                                                .arg(i)
                                                                .arg(k)
                                                                .arg(got[k], 0, 'g', 17)
                                                                .arg(s.values[k], 0, 'g', 17)));
    }
}

/// verifyRecorded, ending the test function at its first failure.
#define VERIFY_RECORDED(path, count, samples)   \
    do {                                        \
        verifyRecorded(path, count, samples);   \
        if (QTest::currentTestFailed()) return; \
    } while (false)

int total(const QSignalSpy& spy) {
    int n = 0;
    for (const auto& args : spy) n += args.at(0).value<QVector<LinkSample>>().size();
    return n;
}

/// A link on a mock port with spies on its signals (the recording tests).
struct SpiedLink {
    explicit SpiedLink(const SerialLinkSettings& settings = {})
        : state(std::make_shared<test::MockPortState>()),
          link(test::mockFactory(state), settings),
          connected(&link, &SerialLink::connectedChanged),
          batches(&link, &SerialLink::samplesReady),
          started(&link, &SerialLink::recordingStarted),
          stopped(&link, &SerialLink::recordingStopped) {}
    std::shared_ptr<test::MockPortState> state;
    SerialLink link;
    QSignalSpy connected, batches, started, stopped;
};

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

    void recordsNativeFileAndRawLog() {
        QTemporaryDir dir;
        const QString out = dir.filePath("live.csv"), raw = dir.filePath("live.bytes");
        SpiedLink spied;
        auto& [state, link, connected, batches, started, stopped] = spied;
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);
        link.startRecording(out, raw);
        QTRY_COMPARE_WITH_TIMEOUT(started.count(), 1, 20000);
        QCOMPARE(started.first().at(0).toString(), out);

        // Garbage and a bad checksum too: the raw log keeps every byte, the file the frames.
        QByteArray bytes = "noise\r\n" + fullFrames(0, 150);
        bytes += "$PNS,1,2,3,4,,,,,,,*00\r\n";
        bytes += fullFrames(150, 150);
        injectChunked(*state, bytes);
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 300, 20000);
        // Flushed while recording (at least every second), not only on stop.
        QTRY_VERIFY_WITH_TIMEOUT(fileBytes(raw) == bytes, 5000);
        QTRY_VERIFY_WITH_TIMEOUT(fileBytes(out).count('\n') > 300, 5000);

        link.stopRecording();
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 1, 20000);
        QCOMPARE(stopped.first().at(0).toString(), out);
        QCOMPARE(stopped.first().at(1).toULongLong(), 300ull);
        QCOMPARE(stopped.first().at(2).toString(), QString());
        VERIFY_RECORDED(out, 300, arrived(batches));
        QCOMPARE(fileBytes(raw), bytes);

        // Not recording any more: later frames reach the GUI, not the files.
        test::injectBytes(*state, fullFrames(300, 5));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 305, 20000);
        QTest::qWait(100);
        VERIFY_RECORDED(out, 300, arrived(batches));
        QCOMPARE(fileBytes(raw), bytes);
        QCOMPARE(stopped.count(), 1);
        QVERIFY(link.shutdown(20000));
    }

    void recordingContinuesAcrossReconnection() {
        QTemporaryDir dir;
        const QString out = dir.filePath("replug.csv"), raw = dir.filePath("replug.bytes");
        SerialLinkSettings settings;
        settings.reconnectInterval_ms = 20;
        SpiedLink spied(settings);
        auto& [state, link, connected, batches, started, stopped] = spied;
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);
        link.startRecording(out, raw);
        QTRY_COMPARE_WITH_TIMEOUT(started.count(), 1, 20000);
        const QByteArray before = fullFrames(0, 40);
        injectChunked(*state, before);
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 40, 20000);

        QMetaObject::invokeMethod(state->port.load(), "unplug", Qt::QueuedConnection);
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 2, 20000);
        QTest::qWait(100);  // a few failed reopen attempts
        state->present = true;
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 3, 20000);
        const QByteArray after = fullFrames(40, 60);
        injectChunked(*state, after);
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 100, 20000);
        QCOMPARE(stopped.count(), 0);  // the unplug did not end the recording

        link.close();  // stopping the link closes the recording
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 1, 20000);
        QCOMPARE(stopped.first().at(1).toULongLong(), 100ull);
        QCOMPARE(stopped.first().at(2).toString(), QString());
        QCOMPARE(started.count(), 1);
        VERIFY_RECORDED(out, 100, arrived(batches));
        QCOMPARE(fileBytes(raw), before + after);
        QVERIFY(link.shutdown(20000));
    }

    void shutdownClosesTheRecording() {
        QTemporaryDir dir;
        const QString out = dir.filePath("shutdown.csv");
        SpiedLink spied;
        auto& [state, link, connected, batches, started, stopped] = spied;
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);
        link.startRecording(out);
        QTRY_COMPARE_WITH_TIMEOUT(started.count(), 1, 20000);
        test::injectBytes(*state, fullFrames(0, 25));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 25, 20000);
        QVERIFY(link.shutdown(20000));
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 1, 20000);  // queued before the thread quit
        QCOMPARE(stopped.first().at(1).toULongLong(), 25ull);
        QCOMPARE(stopped.first().at(2).toString(), QString());
        VERIFY_RECORDED(out, 25, arrived(batches));
        QVERIFY(!QFile::exists(dir.filePath("shutdown.bytes")));  // no raw log asked for
    }

    void emptyRecordingIsAValidFile() {
        QTemporaryDir dir;
        const QString out = dir.filePath("empty.csv");
        auto state = std::make_shared<test::MockPortState>();
        SerialLink link(test::mockFactory(state), SerialLinkSettings{});
        QSignalSpy started(&link, &SerialLink::recordingStarted);
        QSignalSpy stopped(&link, &SerialLink::recordingStopped);
        link.open();
        link.startRecording(out);
        QTRY_COMPARE_WITH_TIMEOUT(started.count(), 1, 20000);
        link.stopRecording();
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 1, 20000);
        QCOMPARE(stopped.first().at(1).toULongLong(), 0ull);
        QCOMPARE(stopped.first().at(2).toString(), QString());
        const QByteArray text = fileBytes(out);
        QVERIFY2(text.startsWith("# pednav-recording"), text.constData());
        QVERIFY(text.contains("link_port: mock"));
        QVERIFY(text.contains("\ntime_s,host_time_s,acc_x"));
        QVERIFY(link.shutdown(20000));
    }

    void unwritableRecordingIsReported() {
        QTemporaryDir dir;
        SpiedLink spied;
        auto& [state, link, connected, batches, started, stopped] = spied;
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);

        // A folder that does not exist: refused at once, naming the file.
        const QString missing = dir.filePath("no-such-folder/live.csv");
        link.startRecording(missing);
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 1, 20000);
        QCOMPARE(stopped.at(0).at(0).toString(), missing);
        QCOMPARE(stopped.at(0).at(1).toULongLong(), 0ull);
        QVERIFY2(stopped.at(0).at(2).toString().contains(missing),
                 qPrintable(stopped.at(0).at(2).toString()));
        QCOMPARE(started.count(), 0);

        // The raw log cannot be created: refused, naming it; no native file left behind.
        const QString out = dir.filePath("ok.csv"), badRaw = dir.filePath("nope/raw.bytes");
        link.startRecording(out, badRaw);
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 2, 20000);
        QVERIFY2(stopped.at(1).at(2).toString().contains(badRaw),
                 qPrintable(stopped.at(1).at(2).toString()));
        QCOMPARE(started.count(), 0);
        QVERIFY(!QFile::exists(out));

        // A write failure (a full disk): the recording stops with the error, reported once,
        // and the link goes on.
        link.startRecording("/dev/full");
        QTRY_COMPARE_WITH_TIMEOUT(started.count(), 1, 20000);
        // (The file is written once LinkRecorder::layoutWindow_s of frames has arrived: 1.2 s.)
        test::injectBytes(*state, fullFrames(0, 120));
        QTRY_COMPARE_WITH_TIMEOUT(stopped.count(), 3, 20000);
        const QString error = stopped.at(2).at(2).toString();
        QVERIFY2(error.contains("/dev/full") && error.contains("write failed"), qPrintable(error));
        test::injectBytes(*state, fullFrames(120, 10));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 130, 20000);
        link.stopRecording();
        QTest::qWait(200);
        QCOMPARE(stopped.count(), 3);
        QVERIFY(link.shutdown(20000));
        QCOMPARE(stopped.count(), 3);  // nothing left to close
    }

    void hostTimeIsTheSamplesClock() {
        auto state = std::make_shared<test::MockPortState>();
        SerialLink link(test::mockFactory(state), SerialLinkSettings{});
        QSignalSpy connected(&link, &SerialLink::connectedChanged);
        QSignalSpy batches(&link, &SerialLink::samplesReady);
        QTest::qWait(300);  // the origin is the SerialLink's construction, not open()
        const double beforeOpen = link.hostTimeNow();
        QVERIFY(beforeOpen >= 0.29);
        link.open();
        QTRY_COMPARE_WITH_TIMEOUT(connected.count(), 1, 20000);
        const double sent = link.hostTimeNow();
        test::injectBytes(*state, frames(0, 5));
        QTRY_COMPARE_WITH_TIMEOUT(total(batches), 5, 20000);
        const double received = link.hostTimeNow();
        for (const auto& args : batches)
            for (const LinkSample& s : args.at(0).value<QVector<LinkSample>>()) {
                QVERIFY2(s.hostTime_s >= sent && s.hostTime_s <= received,
                         qPrintable(QString("host time %1 outside [%2, %3]")
                                        .arg(s.hostTime_s)
                                        .arg(sent)
                                        .arg(received)));
                const double latency = received - s.hostTime_s;
                QVERIFY(latency >= 0 && latency < 20);
            }
        QVERIFY(link.shutdown(20000));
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
