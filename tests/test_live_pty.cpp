// End to end on a pseudo-terminal (issue 7, docs/protocol.md): `pednav-cli emulate` streams
// samples/mixed/recording.csv at 20x through a pty, `pednav-cli record` records it, and the
// recording equals the source sample for sample; under injected faults every good frame arrives
// and every bad one is counted; after a hang-up the recorder reconnects and continues. The
// host arrival times go along (host_time_s), and `pednav-cli info` measures the clocks from them.
// Every wait is bounded; the child processes are killed at the end of each test.
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include "pednav/core/import.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {

struct Run {
    QJsonObject emulate, record;
    QJsonObject info;  ///< `pednav-cli info` of the recorded file
    Recording recorded;
};

QJsonObject lastJsonLine(const QByteArray& out) {
    const QList<QByteArray> lines = out.trimmed().split('\n');
    return lines.isEmpty() ? QJsonObject() : QJsonDocument::fromJson(lines.last()).object();
}

/// Runs emulate → record; QVERIFY failures leave `ok` false.
void runLink(const QString& protocol, const QStringList& emulateExtra, Run& run, bool& ok) {
    ok = false;
    const QString cli = QString::fromStdString(test::cliPath());
    const QString source =
        QString::fromStdString(test::sourceDir()) + "/samples/mixed/recording.csv";
    QVERIFY2(QFileInfo::exists(cli), "PEDNAV_CLI is not set to pednav-cli");
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    const QString link = dir.filePath("unit");
    const QString out = dir.filePath("recorded.csv");

    QProcess emulate, record;
    test::ProcessGuard g1{emulate}, g2{record};
    emulate.start(cli, QStringList{"emulate", source, "--protocol", protocol, "--pty", "--speed",
                                   "20", "--link", link, "--wait-reader", "60", "--linger", "2"} +
                           emulateExtra);
    QVERIFY2(emulate.waitForStarted(30000), "emulate did not start");
    // First stdout line: the slave path.
    QByteArray first;
    for (int i = 0; i < 300 && !emulate.canReadLine(); ++i) emulate.waitForReadyRead(100);
    QVERIFY2(emulate.canReadLine(),
             qPrintable("no device path from emulate: " + emulate.readAllStandardError()));
    first = emulate.readLine().trimmed();
    QVERIFY2(first.startsWith("/dev/"), first.constData());

    record.start(cli, QStringList{"record", "--port", link, "--protocol", protocol, "--out", out,
                                  "--duration", "240"});
    QVERIFY2(record.waitForStarted(30000), "record did not start");
    QVERIFY2(emulate.waitForFinished(180000), "emulate did not finish within 180 s");
    QCOMPARE(emulate.exitCode(), 0);
    record.terminate();  // SIGTERM: the recorder finishes the file and prints its counters
    QVERIFY2(record.waitForFinished(60000), "record did not stop on SIGTERM");
    QCOMPARE(record.exitCode(), 0);
    run.emulate = lastJsonLine(emulate.readAllStandardOutput());
    run.record = lastJsonLine(record.readAllStandardOutput());
    QVERIFY2(!run.emulate.isEmpty(), "no JSON from emulate");
    QVERIFY2(!run.record.isEmpty(),
             qPrintable("no JSON from record: " + record.readAllStandardError()));
    qInfo("emulate: %s", QJsonDocument(run.emulate).toJson(QJsonDocument::Compact).constData());
    qInfo("record: %s", QJsonDocument(run.record).toJson(QJsonDocument::Compact).constData());
    run.recorded = importNative(out.toStdString());
    QProcess info;
    test::ProcessGuard g3{info};
    info.start(cli, QStringList{"info", out});
    QVERIFY2(info.waitForFinished(60000), "info did not finish");
    QCOMPARE(info.exitCode(), 0);
    run.info = QJsonDocument::fromJson(info.readAllStandardOutput()).object();
    QVERIFY2(!run.info.isEmpty(), "no JSON from info");
    ok = true;
}

/// Every row has a host arrival time; they never go back (one read's frames share theirs).
void checkHostTimes(const Recording& r, bool& ok) {
    ok = false;
    QCOMPARE(r.hostTime_s.size(), r.size());
    for (std::size_t i = 0; i < r.size(); ++i)
        QVERIFY2(std::isfinite(r.hostTime_s[i]) && r.hostTime_s[i] >= 0 &&
                     (i == 0 || r.hostTime_s[i] >= r.hostTime_s[i - 1]),
                 qPrintable(QString("host time of row %1: %2").arg(i).arg(r.hostTime_s[i])));
    QVERIFY(r.size() < 2 || r.hostTime_s.back() > r.hostTime_s.front());
    ok = true;
}

double relDiff(double a, double b) {
    return std::abs(a - b) / std::max(1.0, std::abs(b));
}

/// Index of the source sample of each recorded one (matched by time, in order).
void checkSubsequence(const Recording& got, const Recording& src, double timeTol, double valTol,
                      bool& ok) {
    ok = false;
    std::size_t j = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
        while (j < src.size() && src.time_s[j] < got.time_s[i] - timeTol) ++j;
        QVERIFY2(j < src.size() && std::abs(src.time_s[j] - got.time_s[i]) <= timeTol,
                 qPrintable(QString("recorded sample %1 (t=%2) is not in the source")
                                .arg(i)
                                .arg(got.time_s[i])));
        for (const Channel& c : got.channels) {
            const Channel* s = src.find(c.kind);
            QVERIFY(s);
            for (std::size_t a = 0; a < c.axisCount(); ++a) {
                const int k = s->axisIndex(c.axisNames[a]);
                QVERIFY(k >= 0);
                QVERIFY2(relDiff(c.axes[a][i], s->axes[k][j]) <= valTol,
                         qPrintable(QString("sample %1 %2_%3")
                                        .arg(i)
                                        .arg(QString::fromStdString(c.name),
                                             QString::fromStdString(c.axisNames[a]))));
            }
        }
        ++j;
    }
    ok = true;
}

Recording source() {
    return importNative(test::sourceDir() + "/samples/mixed/recording.csv");
}

}  // namespace

class TestLivePty : public QObject {
    Q_OBJECT
  private slots:
    void cleanStreamEqualsSource_data() {
        QTest::addColumn<QString>("protocol");
        QTest::newRow("pns-ascii") << "pns-ascii";
        QTest::newRow("cobs") << "cobs";
    }
    void cleanStreamEqualsSource() {
        QFETCH(QString, protocol);
        Run run;
        bool ok = false;
        runLink(protocol, {}, run, ok);
        QVERIFY(ok);
        const Recording src = source();
        QCOMPARE(run.recorded.size(), src.size());
        QCOMPARE(run.record["good_frames"].toInt(), int(src.size()));
        QCOMPARE(run.record["bad_checksums"].toInt(), 0);
        QCOMPARE(run.record["bytes_dropped"].toInt(), 0);
        QCOMPARE(run.emulate["frames_sent"].toInt(), int(src.size()));
        const bool binary = protocol == "cobs";  // float32: ~7 digits, time to ~4 µs
        checkSubsequence(run.recorded, src, binary ? 1e-5 : 1e-9, binary ? 1e-6 : 1e-6, ok);
        QVERIFY(ok);
        // At 20x the host clock runs at 1/20 of the device's: host − device drifts by
        // (1/20 − 1)·10⁶ ppm, which info measures from host_time_s.
        checkHostTimes(run.recorded, ok);
        QVERIFY(ok);
        const Recording& r = run.recorded;
        const double ratio = (r.hostTime_s.back() - r.hostTime_s.front()) / r.duration_s();
        // Bounds wide enough for scheduling stalls on a loaded machine (a stall only lengthens
        // the host span); a device-time copy would give 1.
        QVERIFY2(ratio > 0.035 && ratio < 0.10, qPrintable(QString("host/device %1").arg(ratio)));
        const QJsonObject host = run.info["host_time"].toObject();
        QCOMPARE(host["samples"].toInt(), int(src.size()));
        const double drift = host["drift_ppm"].toDouble();
        QVERIFY2(drift > -965000 && drift < -900000,  // (1/20 − 1)·10⁶ = −950,000 ppm
                 qPrintable(QString("drift %1 ppm").arg(drift)));
        // Relative to the first sample the offset falls by 0.95 s per device second.
        const double median = host["offset_median_s"].toDouble();
        QVERIFY2(median < -0.95 * r.duration_s() * 0.3 && median > -0.95 * r.duration_s() * 0.7,
                 qPrintable(QString("median offset %1 s").arg(median)));
        QVERIFY(host["offset_p5_s"].toDouble() < median &&
                median < host["offset_p95_s"].toDouble());
        QVERIFY(host["jitter_s"].toDouble() >= 0 && host["jitter_s"].toDouble() < 1.0);
    }

    void faultsAreCounted_data() {
        QTest::addColumn<QString>("protocol");
        QTest::newRow("pns-ascii") << "pns-ascii";
        QTest::newRow("cobs") << "cobs";
    }
    void faultsAreCounted() {
        QFETCH(QString, protocol);
        Run run;
        bool ok = false;
        runLink(protocol,
                {"--faults", "garbage=0.02,corrupt=0.02,drop=0.01,pause=0.5@20", "--seed", "5"},
                run, ok);
        QVERIFY(ok);
        const int sent = run.emulate["frames_sent"].toInt();
        QVERIFY(run.emulate["corrupted_sent"].toInt() > 0);
        QVERIFY(run.emulate["dropped"].toInt() > 0);
        QVERIFY(run.emulate["garbage_bytes"].toInt() > 0);
        QCOMPARE(run.emulate["unsent"].toInt(), 0);
        QCOMPARE(run.record["good_frames"].toInt(), sent);
        QCOMPARE(run.record["bad_checksums"].toInt(), run.emulate["corrupted_sent"].toInt());
        QCOMPARE(int(run.recorded.size()), sent);
        QVERIFY(run.record["bytes_dropped"].toInt() >= run.emulate["garbage_bytes"].toInt() / 2);
        checkSubsequence(run.recorded, source(), protocol == "cobs" ? 1e-5 : 1e-9, 1e-6, ok);
        QVERIFY(ok);
        checkHostTimes(run.recorded, ok);
        QVERIFY(ok);
    }

    /// SIGKILL mid-stream: the file holds everything up to its last complete line.
    void killedRecorderLeavesReadableFile() {
        const QString cli = QString::fromStdString(test::cliPath());
        const QString src =
            QString::fromStdString(test::sourceDir()) + "/samples/mixed/recording.csv";
        QVERIFY2(QFileInfo::exists(cli), "PEDNAV_CLI is not set to pednav-cli");
        QTemporaryDir dir;
        const QString link = dir.filePath("unit"), out = dir.filePath("killed.csv");
        QProcess emulate, record;
        test::ProcessGuard g1{emulate}, g2{record};
        emulate.start(cli, {"emulate", src, "--protocol", "pns-ascii", "--pty", "--speed", "5",
                            "--link", link, "--wait-reader", "60"});
        QVERIFY(emulate.waitForStarted(30000));
        for (int i = 0; i < 300 && !emulate.canReadLine(); ++i) emulate.waitForReadyRead(100);
        QVERIFY(emulate.canReadLine());
        record.start(cli, {"record", "--port", link, "--protocol", "pns-ascii", "--out", out,
                           "--duration", "240"});
        QVERIFY(record.waitForStarted(30000));
        // Wait until more than the header is on disk (flushed every second), then kill.
        QTRY_VERIFY_WITH_TIMEOUT(QFileInfo(out).size() > 20000, 60000);
        record.kill();
        QVERIFY(record.waitForFinished(30000));
        const Recording r = importNative(out.toStdString());
        QVERIFY(r.size() > 100);
        bool ok = false;
        checkSubsequence(r, source(), 1e-9, 1e-6, ok);
        QVERIFY(ok);
        QCOMPARE(r.time_s.front(), 0.0);
        for (std::size_t i = 1; i < r.size(); ++i)
            QVERIFY(std::abs(r.time_s[i] - r.time_s[i - 1] - 0.01) < 1e-6);  // no gap
        checkHostTimes(r, ok);
        QVERIFY(ok);
    }

    void hangupReconnects() {
        Run run;
        bool ok = false;
        runLink("pns-ascii", {"--faults", "hangup=1@30"}, run, ok);
        QVERIFY(ok);
        QCOMPARE(run.emulate["hangups"].toInt(), 1);
        QVERIFY(run.record["reconnects"].toInt() >= 1);
        const Recording src = source();
        // Frames in flight when the pty closed may be lost; nothing else.
        QVERIFY2(run.recorded.size() + 50 >= src.size(),
                 qPrintable(QString("%1 of %2 samples").arg(run.recorded.size()).arg(src.size())));
        QVERIFY(run.recorded.time_s.back() > 60.0);  // the recording continued after 30 s
        checkSubsequence(run.recorded, src, 1e-9, 1e-6, ok);
        QVERIFY(ok);
        checkHostTimes(run.recorded, ok);  // the same clock across the reconnection
        QVERIFY(ok);
    }
};

QTEST_GUILESS_MAIN(TestLivePty)
#include "test_live_pty.moc"
