// The live window (issue 7): a sample walk streamed by `pednav-cli emulate` through a
// pseudo-terminal at 20x, watched and recorded in the GUI through QSerialPort; the recording
// equals the source and opens in the review window after Stop. Live calibration through a mock
// port: the calibration view fed by the link, Accept writes the profile and the live
// processing uses it. Every wait is bounded.
#include <QLabel>
#include <QProcess>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>

#include "calibration_dialog.hpp"
#include "live_test_support.hpp"
#include "live_window.hpp"
#include "main_window.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/live.hpp"
#include "pednav/core/protocol.hpp"
#include "pednav/widgets/calibration_view.hpp"
#include "pednav/widgets/live_view.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"
#include "test_support.hpp"

#include <qwt_plot_curve.h>

using namespace pednav;
using namespace pednav::app;

namespace {

QByteArray encodeAll(const Recording& rec, const std::string& protocol) {
    auto enc = makeEncoder({protocol, {}, {}});
    std::string out = enc->preamble();
    for (const LinkSample& s : linkSamplesOf(rec)) enc->encode(s, out);
    return QByteArray(out.data(), int(out.size()));
}

Recording sample(const char* name) {
    return importNative(test::sourceDir() + "/samples/" + name + "/recording.csv");
}

}  // namespace

class TestLiveWindow : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QStandardPaths::setTestModeEnabled(true);
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_live_window");
        QSettings().clear();
    }

    void ptyWalkIsWatchedRecordedAndReviewed() {
        const QString cli = QString::fromStdString(test::cliPath());
        QVERIFY2(QFileInfo::exists(cli), "PEDNAV_CLI is not set to pednav-cli");
        const QString source =
            QString::fromStdString(test::sourceDir()) + "/samples/parking-loop/recording.csv";
        const Recording src = importNative(source.toStdString());
        QTemporaryDir dir;
        QVERIFY(dir.isValid());
        const QString link = dir.filePath("unit");
        QProcess emulate;
        test::ProcessGuard guard{emulate};
        emulate.start(cli, {"emulate", source, "--protocol", "pns-ascii", "--pty", "--speed", "20",
                            "--link", link, "--wait-reader", "60", "--linger", "2"});
        QVERIFY(emulate.waitForStarted(30000));
        for (int i = 0; i < 300 && !emulate.canReadLine(); ++i) emulate.waitForReadyRead(100);
        QVERIFY2(emulate.canReadLine(), qPrintable(emulate.readAllStandardError()));
        QVERIFY(emulate.readLine().trimmed().startsWith("/dev/"));

        MainWindow mw;
        LiveWindow* lw = mw.openLive();
        QVERIFY(lw);
        QCOMPARE(mw.openLive(), lw);  // one live window
        lw->setRecordFolder(dir.path());
        LinkConfig c;
        c.port = link;
        c.protocol.name = "pns-ascii";
        c.rawLog = true;
        QString err;
        QVERIFY2(lw->connectTo(c, &err), qPrintable(err));
        QTRY_VERIFY_WITH_TIMEOUT(lw->isConnected(), 30000);
        const QString out = dir.filePath("walk.csv");
        QVERIFY2(lw->startRecording(out, &err), qPrintable(err));
        QTRY_VERIFY_WITH_TIMEOUT(lw->isRecording(), 10000);
        QSignalSpy finished(lw, &LiveWindow::recordingFinished);
        QSignalSpy loaded(&mw, &MainWindow::processed);

        // The whole walk arrives; the live processing follows it.
        QTRY_VERIFY_WITH_TIMEOUT(lw->processor().stats().samplesIn >= src.size(), 180000);
        QCOMPARE(lw->processor().stats().samplesIn, std::uint64_t(src.size()));
        QCOMPARE(lw->counters().badChecksums, std::uint64_t(0));
        lw->stopRecording();
        QTRY_COMPARE_WITH_TIMEOUT(finished.count(), 1, 20000);
        QCOMPARE(finished.first().at(0).toString(), out);

        // What the operator saw: steps as bands, traces, trajectory, link status.
        lw->view()->refresh(lw->processor());
        const std::size_t liveSteps = lw->processor().poses().size();
        const std::size_t trueSteps = src.truth.steps.size();
        QVERIFY2(std::abs(double(liveSteps) - double(trueSteps)) <= 0.03 * double(trueSteps),
                 qPrintable(QString("%1 live steps, %2 true").arg(liveSteps).arg(trueSteps)));
        QVERIFY(lw->view()->stepMarkerCount() > 0);
        QVERIFY(lw->view()->curvePoints("frontal") > 100);
        QVERIFY(lw->view()->curvePoints("fused") > 100);
        QVERIFY(lw->view()->trajectoryPlot()->curve(0));
        QCOMPARE(std::size_t(lw->view()->trajectoryPlot()->curve(0)->dataSize()), liveSteps + 1);
        QVERIFY(lw->latency().batches > 0);
        QVERIFY(lw->latency().last_ms >= 0.0);
        QVERIFY2(lw->statusText().contains(QRegularExpression("(^|[^0-9])0 bad frames")),
                 qPrintable(lw->statusText()));
        // The heading's reference period was the walk's still start, and the status says so.
        QVERIFY(lw->processor().headingReference() && lw->processor().headingReference()->still);
        QTRY_VERIFY_WITH_TIMEOUT(lw->statusText().contains(QRegularExpression(
                                     "heading reference: [0-9]+\\.[0-9] s still")),
                                 3000);
        if (qEnvironmentVariableIsSet("PEDNAV_SCREENSHOT_DIR")) {  // docs/images
            lw->resize(1280, 800);
            mw.settle();
            lw->view()->refresh(lw->processor());
            QTest::qWait(300);
            lw->grab().save(qEnvironmentVariable("PEDNAV_SCREENSHOT_DIR") + "/live-window.png");
        }

        // The recording equals the source, and the raw log holds the bytes.
        // Recording started after connecting: from its first row on, the recording is the
        // source, complete to the end.
        const Recording got = importNative(out.toStdString());
        QVERIFY(got.size() > src.size() / 2);
        const auto it =
            std::lower_bound(src.time_s.begin(), src.time_s.end(), got.time_s.front() - 1e-4);
        QVERIFY(it != src.time_s.end());
        const std::size_t off = std::size_t(it - src.time_s.begin());
        QCOMPARE(got.size(), src.size() - off);
        const Channel* ga = got.find(ChannelKind::Acceleration);
        const Channel* sa = src.find(ChannelKind::Acceleration);
        const Channel* gm = got.find(ChannelKind::MagneticField);
        const Channel* sm = src.find(ChannelKind::MagneticField);
        QVERIFY(ga && sa && gm && sm);
        for (std::size_t i = 0; i < got.size(); ++i) {
            QVERIFY(std::abs(got.time_s[i] - src.time_s[off + i]) < 1e-4);
            for (int k = 0; k < 3; ++k) {
                QVERIFY(std::abs(ga->axes[k][i] - sa->axes[k][off + i]) < 1e-4);
                QVERIFY(std::abs(gm->axes[k][i] - sm->axes[k][off + i]) < 1e-3);
            }
        }
        QVERIFY(QFileInfo(dir.filePath("walk.raw")).size() > qint64(src.size()) * 40);

        // After Stop the recording opens in the review window.
        QTRY_VERIFY_WITH_TIMEOUT(mw.result() != nullptr, 60000);
        QCOMPARE(mw.recording()->size(), got.size());
        QVERIFY(!mw.result()->steps.empty());
        lw->disconnectLink();
        QVERIFY(!lw->hasLink());
    }

    void virtualUnitStreamsARecording() {
        // Link ▸ Virtual unit: pednav-cli emulate on a pty, connected by the window itself;
        // at the end of the recording the link closes (the pty is gone).
        const Recording src = sample("mixed");
        LiveWindow lw;
        QString err;
        QVERIFY2(lw.startVirtualUnit(
                     QString::fromStdString(test::sourceDir()) + "/samples/mixed/recording.csv",
                     20.0, &err),
                 qPrintable(err));
        QVERIFY(lw.hasVirtualUnit());
        QTRY_VERIFY_WITH_TIMEOUT(lw.isConnected(), 30000);
        QTRY_COMPARE_WITH_TIMEOUT(lw.processor().stats().samplesIn, std::uint64_t(src.size()),
                                  120000);
        QVERIFY(lw.processor().poses().size() > 10);
        QTRY_VERIFY_WITH_TIMEOUT(!lw.hasVirtualUnit() && !lw.hasLink(), 30000);
        QVERIFY2(lw.statusText().contains("end of the recording"), qPrintable(lw.statusText()));
        // Disconnect during a virtual unit stops it.
        QVERIFY(lw.startVirtualUnit(
            QString::fromStdString(test::sourceDir()) + "/samples/mixed/recording.csv", 1.0, &err));
        QTRY_VERIFY_WITH_TIMEOUT(lw.isConnected(), 30000);
        lw.disconnectLink();
        QVERIFY(!lw.hasVirtualUnit() && !lw.hasLink());
    }

    void deviceClockFarFromZeroGetsShortTimeLabels() {
        // A unit whose clock counts from its boot a day ago: the live plots label their time
        // axis from a round origin fixed by the first sample, named in the axis title; a new
        // session (clear) starts over.
        const Recording src = sample("mixed");
        std::vector<LinkSample> link = linkSamplesOf(src);
        // The first sample 10 s before a round 1000: an origin taken again from the window's
        // first sample later on would move to 187000.
        for (LinkSample& s : link) s.hostTime_s = s.deviceTime_s += 186990.0;
        QVERIFY(link.size() > 3000);  // 64.7 s at 100 Hz
        LiveSettings ls;
        ls.window_s = 20.0;  // the window's first sample passes 187000 s before the end
        LiveProcessor lp(ls);
        lp.push(std::vector<LinkSample>(link.begin(), link.begin() + 500));
        widgets::LiveView view;
        view.refresh(lp);
        QCOMPARE(view.accelerationPlot()->timeOrigin(), 186000.0);
        QVERIFY(view.azimuthPlot()->axisTitle(QwtPlot::xBottom).text().contains("186000"));
        lp.push(std::vector<LinkSample>(link.begin() + 500, link.end()));
        view.refresh(lp);  // the window moves on; the origin stays
        QVERIFY(lp.traces().time_s.front() > 187000.0);
        QCOMPARE(view.accelerationPlot()->timeOrigin(), 186000.0);
        view.clear();
        QCOMPARE(view.accelerationPlot()->timeOrigin(), 0.0);
    }

    void virtualUnitWithoutCliIsAMessage() {
        struct EnvRestore {
            QByteArray v = qgetenv("PEDNAV_CLI");
            ~EnvRestore() { qputenv("PEDNAV_CLI", v); }
        } restore;
        qputenv("PEDNAV_CLI", "/nonexistent/pednav-cli");
        LiveWindow lw;
        QString err;
        QVERIFY(!lw.startVirtualUnit("x.csv", 1.0, &err));
        QVERIFY2(err.contains("not found"), qPrintable(err));
        QVERIFY(!lw.hasVirtualUnit());
    }

    void reviewSettingsApplyLive() {
        // "Mounting from the recording" has no recording live: learnt (auto), unless the
        // profile states the axis.
        LiveWindow lw;
        PipelineSettings s;
        s.mountingFromRecording = true;
        s.steps.walkerHeight_m = 1.62;
        s.heading.declination_deg = 2.5;
        lw.setBaseSettings(s);
        QCOMPARE(lw.processor().settings().pipeline.steps.mounting, Mounting::Auto);
        QCOMPARE(lw.processor().settings().pipeline.steps.walkerHeight_m, 1.62);
        QCOMPARE(lw.processor().settings().pipeline.heading.declination_deg, 2.5);
        QTemporaryDir dir;
        calibration::Profile p;
        p.verdict = calibration::Verdict::Good;
        p.mounting = "-y";
        const QString path = dir.filePath("mounted.json");
        calibration::saveProfile(p, path.toStdString(), true);
        QString err;
        QVERIFY2(lw.setProfile(path, &err), qPrintable(err));
        QCOMPARE(lw.processor().settings().pipeline.steps.mounting, Mounting::MinusY);
        // A mounting chosen in the settings panel wins over the profile's.
        PipelineSettings fixed = s;
        fixed.mountingFromRecording = false;
        fixed.steps.mounting = Mounting::PlusX;
        lw.setBaseSettings(fixed);
        QCOMPARE(lw.processor().settings().pipeline.steps.mounting, Mounting::PlusX);
        lw.setProfile({});
    }

    void liveCalibrationWritesTheProfileInUse() {
        LiveWindow lw;
        const auto state = test::connectToMock(lw);
        QVERIFY(state);
        CalibrationDialog* dlg = lw.openCalibration();
        QVERIFY(dlg && dlg->isLive());
        const Recording circle = sample("calibration-circle");
        const QByteArray bytes = encodeAll(circle, "pns-ascii");
        for (int i = 0; i < bytes.size(); i += 4096) test::injectBytes(*state, bytes.mid(i, 4096));
        QTRY_VERIFY_WITH_TIMEOUT(lw.processor().stats().samplesIn >= circle.size(), 60000);
        QTRY_COMPARE_WITH_TIMEOUT(dlg->liveRecording().size(), circle.size(), 10000);
        dlg->view()->refit();
        const calibration::CalibrationResult& r = dlg->view()->result();
        QVERIFY2(r.verdict == calibration::Verdict::Good,
                 qPrintable(dlg->view()->verdictLabel()->text()));
        // The live feed gives the calibration of the same walk read from its file.
        calibration::CalibrationSettings cs;
        cs.magUnitIsMicroTesla = true;
        const calibration::CalibrationResult fromFile = calibration::calibrateRecording(circle, cs);
        QVERIFY2((r.offset_sensor - fromFile.offset_sensor).norm() <
                     1e-6 * fromFile.offset_sensor.norm() + 1e-9,
                 qPrintable(QString("live offset differs by %1 uT")
                                .arg((r.offset_sensor - fromFile.offset_sensor).norm())));
        QVERIFY(r.headingError_deg < 2.5);
        QTemporaryDir dir;
        const QString profile = dir.filePath("unit.json");
        QString msg;
        QVERIFY2(dlg->saveTo(profile, false, &msg), qPrintable(msg));
        QCOMPARE(lw.profilePath(), profile);
        const calibration::Profile p = calibration::loadProfile(profile.toStdString());
        QVERIFY((lw.processor().settings().pipeline.heading.magOffset - p.offset).norm() < 1e-12);
        QVERIFY(lw.statusText().contains("unit.json"));
        // A bad profile (wrong unit) is refused and the one in use stays.
        calibration::Profile nT = p;
        nT.unit = "nT";
        const QString bad = dir.filePath("nT.json");
        calibration::saveProfile(nT, bad.toStdString(), true);
        QString why;
        QVERIFY(!lw.setProfile(bad, &why));
        QVERIFY2(why.contains("nT"), qPrintable(why));
        QCOMPARE(lw.profilePath(), profile);
        // A walk calibration out of the detector's ranges (a short walk with a few odd
        // steps) is refused with the reason, without taking the live window down.
        calibration::Profile odd = p;
        odd.stepK = 0.5;
        odd.stepKBackward = 5.0;  // backward factor 10: above the detector's 2
        const QString oddPath = dir.filePath("odd.json");
        calibration::saveProfile(odd, oddPath.toStdString(), true);
        QVERIFY(!lw.setProfile(oddPath, &why));
        QVERIFY2(why.contains("odd.json") && why.contains("backward"), qPrintable(why));
        QCOMPARE(lw.profilePath(), profile);
        lw.disconnectLink();
    }

    void wrongProtocolIsSaidInWords() {
        // The unit sends `raw` lines, the operator chose pns-ascii: no frame, and the status
        // says what to check instead of showing zeros.
        LiveWindow lw;
        const auto state = test::connectToMock(lw, "pns-ascii");
        QVERIFY(state);
        test::injectBytes(*state, encodeAll(sample("mixed"), "raw").left(20000));
        QTRY_VERIFY_WITH_TIMEOUT(lw.counters().bytesIn >= 20000, 20000);
        QTRY_VERIFY_WITH_TIMEOUT(lw.statusText().contains("check the protocol"), 5000);
        QCOMPARE(lw.processor().stats().samplesIn, std::uint64_t(0));
        lw.disconnectLink();
    }

    void automaticRecordNamesNeverOverwrite() {
        // Record ▸ Start twice within a second: two files in the record folder, the first
        // one intact (names are to the second; a taken name gets -2, -3, ...).
        QTemporaryDir dir;
        LiveWindow lw;
        lw.setRecordFolder(dir.path());
        const auto state = test::connectToMock(lw);
        QVERIFY(state);
        QSignalSpy finished(&lw, &LiveWindow::recordingFinished);
        const QByteArray bytes = encodeAll(sample("mixed"), "pns-ascii");
        QStringList paths;
        for (int r = 0; r < 2; ++r) {
            QString err;
            QVERIFY2(lw.startRecording({}, &err), qPrintable(err));
            QTRY_VERIFY_WITH_TIMEOUT(lw.isRecording(), 10000);
            test::injectBytes(*state, bytes.left(bytes.size() / 4));  // > 1 s of frames
            QTRY_VERIFY_WITH_TIMEOUT(
                lw.processor().stats().samplesIn >= std::uint64_t(200 * (r + 1)), 20000);
            lw.stopRecording();
            QTRY_COMPARE_WITH_TIMEOUT(finished.count(), r + 1, 20000);
            paths << finished.last().at(0).toString();
        }
        QVERIFY2(paths[0] != paths[1], qPrintable(paths.join(", ")));
        for (const QString& p : paths) {
            QCOMPARE(QFileInfo(p).absolutePath(), QFileInfo(dir.path()).absoluteFilePath());
            QVERIFY(QFileInfo(p).fileName().startsWith("live-"));
            QVERIFY2(importNative(p.toStdString()).size() > 100, qPrintable(p));
        }
        lw.disconnectLink();
    }

    void garbageIsCountedAndRecordingNeedsALink() {
        LiveWindow lw;
        QString err;
        QVERIFY(!lw.startRecording({}, &err));  // not connected
        QVERIFY(err.contains("Connect"));
        const auto state = test::connectToMock(lw);
        QVERIFY(state);
        const Recording walk = sample("mixed");
        QByteArray bytes = encodeAll(walk, "pns-ascii");
        // Corrupt one checksum every 500 lines.
        int line = 0, corrupted = 0;
        for (int i = 0; i < bytes.size(); ++i) {
            if (bytes[i] == '*' && (++line % 500) == 0) {
                bytes[i + 1] = bytes[i + 1] == '0' ? '1' : '0';
                ++corrupted;
            }
        }
        test::injectBytes(*state, bytes);
        QTRY_VERIFY_WITH_TIMEOUT(
            lw.processor().stats().samplesIn + std::uint64_t(corrupted) >= walk.size(), 60000);
        QTRY_COMPARE_WITH_TIMEOUT(lw.counters().badChecksums, std::uint64_t(corrupted), 10000);
        QCOMPARE(lw.processor().stats().samplesIn, std::uint64_t(walk.size() - corrupted));
        QTRY_VERIFY_WITH_TIMEOUT(lw.statusText().contains(QRegularExpression(
                                     QString("(^|[^0-9])%1 bad frames").arg(corrupted))),
                                 5000);
        // An unplug is shown and the link comes back by itself.
        QMetaObject::invokeMethod(state->port.load(), "unplug", Qt::QueuedConnection);
        QTRY_VERIFY_WITH_TIMEOUT(!lw.isConnected(), 10000);
        QVERIFY(lw.statusText().contains("Waiting"));
        state->present = true;
        QTRY_VERIFY_WITH_TIMEOUT(lw.isConnected(), 10000);
        lw.disconnectLink();
    }
};

QTEST_MAIN(TestLiveWindow)
#include "test_live_window.moc"
