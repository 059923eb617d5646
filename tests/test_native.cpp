// The native PedNav format: round trip, units, metadata, ground truth, bad input, the optional
// host_time_s column (formatNative, NativeWriter, importer, rows dropped together).
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "pednav/core/import.hpp"
#include "pednav/core/resample.hpp"
#include "pednav/core/steps.hpp"

using namespace pednav;

namespace {
std::string readText(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

/// Host arrival times as a link delivers them: chunks of 1-3 frames sharing one arrival time,
/// a latency that jitters, a host clock with an arbitrary origin and digits that need all 17.
std::vector<double> hostTimes(const std::vector<double>& device) {
    std::vector<double> h(device.size());
    for (std::size_t i = 0; i < device.size(); ++i) {
        const std::size_t chunkEnd = std::min(device.size() - 1, i - i % 3 + 2);
        h[i] = 73421.123456789012 + (device[chunkEnd] - device.front()) * (1 + 40e-6) + 0.004 +
               0.003 * std::sin(double(i - i % 3));
    }
    return h;
}

std::string writeText(const QTemporaryDir& dir, const char* name, const std::string& text) {
    std::string path = dir.filePath(name).toStdString();
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

Recording sampleRecording() {
    Recording r;
    const std::size_t n = 250;
    for (std::size_t i = 0; i < n; ++i) r.time_s.push_back(1016752.819830886 + 0.01 * double(i));
    auto& acc = r.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
    auto& gyr = r.addChannel(ChannelKind::AngularRate, "rad/s", {"z"});
    auto& mag = r.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
    auto& pre = r.addChannel(ChannelKind::Pressure, "hPa", {"p"});
    for (std::size_t i = 0; i < n; ++i) {
        double t = 0.01 * double(i);
        acc.axes[0][i] = std::sin(2 * M_PI * 1.8 * t);
        acc.axes[1][i] = 0.3 * std::cos(2 * M_PI * 0.9 * t);
        acc.axes[2][i] = 9.81 + 2 * std::sin(2 * M_PI * 1.8 * t + 0.5);
        gyr.axes[0][i] = 0.01 * t;
        mag.axes[0][i] = 21.3;
        mag.axes[1][i] = -3.5 + t;
        mag.axes[2][i] = -42.0;
        pre.axes[0][i] = 963.25;
    }
    r.meta.sourceFormat = "simulator";
    r.meta.device = "unit 7";
    r.meta.nominalRate_hz = 100;
    r.meta.mounting = Mounting::MinusY;
    r.meta.subjectHeight_m = 1.82;
    r.truth.steps = {{r.time_s[40], StepType::Forward},
                     {r.time_s[95], StepType::Left},
                     {r.time_s[150], StepType::Backward}};
    TruthPosition p;
    p.time_s = r.time_s[100];
    p.east_m = 3.5;
    p.north_m = -1.25;
    r.truth.stepEvent = TruthStepEvent::Contact;
    r.truth.positions.push_back(p);
    r.truth.azimuths.push_back({r.time_s[10], 123.5});
    r.truth.trials.push_back({r.time_s[5], r.time_s[200], "trial"});
    r.truth.disturbances.push_back({r.time_s[60], r.time_s[80], ""});
    r.truth.references.push_back({"oxford_algo", {r.time_s[41], r.time_s[96]}});
    return r;
}
}  // namespace

class TestNative : public QObject {
    Q_OBJECT
  private slots:
    void roundTrip() {
        QTemporaryDir dir;
        Recording a = sampleRecording();
        std::string path = dir.filePath("walk.csv").toStdString();
        writeNative(a, path);
        QCOMPARE(detectFormat(path), std::string("pednav"));
        Recording b = importRecording(path);
        QCOMPARE(b.size(), a.size());
        for (std::size_t i = 0; i < a.size(); ++i) QCOMPARE(b.time_s[i], a.time_s[i]);  // exact
        QCOMPARE(b.channels.size(), a.channels.size());
        for (std::size_t c = 0; c < a.channels.size(); ++c) {
            QCOMPARE(b.channels[c].name, a.channels[c].name);
            QCOMPARE(b.channels[c].unit, a.channels[c].unit);
            QCOMPARE(b.channels[c].axisNames, a.channels[c].axisNames);
            for (std::size_t ax = 0; ax < a.channels[c].axes.size(); ++ax)
                for (std::size_t i = 0; i < a.size(); ++i)
                    QVERIFY(std::abs(b.channels[c].axes[ax][i] - a.channels[c].axes[ax][i]) <=
                            1e-6 * std::max(1.0, std::abs(a.channels[c].axes[ax][i])));
        }
        QCOMPARE(b.meta.device, a.meta.device);
        QCOMPARE(b.meta.nominalRate_hz, 100.0);
        QVERIFY(b.meta.mounting == Mounting::MinusY);
        QCOMPARE(*b.meta.subjectHeight_m, 1.82);
        QCOMPARE(b.truth.steps.size(), std::size_t(3));
        QVERIFY(b.truth.stepEvent == TruthStepEvent::Contact);  // written, read back
        QVERIFY(b.truth.steps[1].type == StepType::Left);
        QCOMPARE(b.truth.steps[2].time_s, a.truth.steps[2].time_s);
        QCOMPARE(b.truth.positions.size(), std::size_t(1));
        QCOMPARE(b.truth.positions[0].north_m, -1.25);
        QCOMPARE(b.truth.azimuths.size(), std::size_t(1));
        QCOMPARE(b.truth.trials.size(), std::size_t(1));
        QCOMPARE(b.truth.disturbances.size(), std::size_t(1));
        QCOMPARE(b.truth.references.size(), std::size_t(1));
        QCOMPARE(b.truth.references[0].times_s.size(), std::size_t(2));
        QVERIFY(b.warnings.empty());
        QVERIFY(!b.hasHostTime());  // no host_time_s column: none invented
        QVERIFY(readText(path).find("host_time_s") == std::string::npos);
    }

    void hostTimeRoundTrip() {
        QTemporaryDir dir;
        Recording a = sampleRecording();
        a.hostTime_s = hostTimes(a.time_s);
        QVERIFY(a.hostTime_s[0] == a.hostTime_s[1]);  // one chunk: equal arrival times
        const std::string path = dir.filePath("host.csv").toStdString();
        writeNative(a, path);
        const std::string text = readText(path);
        QVERIFY2(text.find("\ntime_s,host_time_s,acc_x[m/s^2],") != std::string::npos,
                 text.substr(0, 600).c_str());
        QCOMPARE(detectFormat(path), std::string("pednav"));
        const Recording b = importRecording(path);
        QVERIFY(b.warnings.empty());
        QCOMPARE(b.size(), a.size());
        QCOMPARE(b.hostTime_s.size(), a.size());
        for (std::size_t i = 0; i < a.size(); ++i) {
            QCOMPARE(b.time_s[i], a.time_s[i]);          // exact
            QCOMPARE(b.hostTime_s[i], a.hostTime_s[i]);  // exact too
        }
        QCOMPARE(b.channels.size(), a.channels.size());
        QCOMPARE(b.truth.steps.size(), a.truth.steps.size());
        Recording same = a;
        same.meta.sourceFormat = "pednav";              // what the importer calls it
        QCOMPARE(formatNative(b), formatNative(same));  // and written back the same
        // An inconsistent host time is refused, not written half.
        Recording bad = a;
        bad.hostTime_s.pop_back();
        QVERIFY_EXCEPTION_THROWN(formatNative(bad), std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(bad.validate(), std::runtime_error);
        QVERIFY_EXCEPTION_THROWN(dropNonIncreasing(bad), std::invalid_argument);
        // The resampler does not carry it over.
        a.time_s[7] += 0.003;  // not uniform any more
        const ResampleResult rs = resample(a);
        QVERIFY(!rs.recording.hasHostTime());
        rs.recording.validate();
    }

    void timeThatJumpsAheadAndBack() {
        // timeOutliersBefore: the few samples whose time jumped ahead go, not the rest.
        const std::vector<double> t = {0.0, 0.01, 0.02, 1e8};
        QCOMPARE(timeOutliersBefore(t, 4, 0.03), std::size_t(1));   // 1e8 jumped ahead
        QCOMPARE(timeOutliersBefore(t, 3, 0.015), std::size_t(0));  // jitter: 0.015 goes
        QCOMPARE(timeOutliersBefore(t, 3, 0.02), std::size_t(0));   // a repeated time
        QCOMPARE(timeOutliersBefore(t, 3, -1.0), std::size_t(0));   // back beyond them all
        const std::vector<double> two = {0.0, 0.01, 5e7, 5e7 + 1, 6.0};
        QCOMPARE(timeOutliersBefore(two, 4, 0.02), std::size_t(2));  // two in a row
        const std::vector<double> first = {1e8};
        QCOMPARE(timeOutliersBefore(first, 1, 0.0, 0.01), std::size_t(1));  // the very first
        QCOMPARE(timeOutliersBefore(first, 1, 0.0), std::size_t(0));        // ... read on the fly
        const std::vector<double> start = {5000.0};  // the second one went back instead:
        QCOMPARE(timeOutliersBefore(start, 1, 1000.01, 5000.02), std::size_t(0));
        const std::vector<double> zero = {0.0};  // a repeated first time
        QCOMPARE(timeOutliersBefore(zero, 1, 0.0, 0.01), std::size_t(0));
        const std::vector<double> three = {0.0, 0.01, 9e6, 9e6 + 1, 9e6 + 2};
        QCOMPARE(timeOutliersBefore(three, 5, 0.02), std::size_t(3));  // up to three
        const std::vector<double> four = {0.0, 0.01, 9e6, 9e6 + 1, 9e6 + 2, 9e6 + 3};
        QCOMPARE(timeOutliersBefore(four, 6, 0.02), std::size_t(0));  // four: a clock reset
        const std::vector<double> ten = {0.0, 1.0, 12.0};  // 10 s ahead, 1 s past: not more
        QCOMPARE(timeOutliersBefore(ten, 3, 2.0), std::size_t(0));
        QCOMPARE(timeOutliersBefore(ten, 3, 1.99), std::size_t(1));
        const std::vector<double> slow = {0.0, 0.01, 0.02, 0.1};      // 0.08 ahead, 0.01 past
        QCOMPARE(timeOutliersBefore(slow, 4, 0.03), std::size_t(0));  // not 10 × further

        QTemporaryDir dir;
        std::string text = "# pednav-recording: 1\ntime_s,acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2]\n";
        for (int i = 0; i < 300; ++i) {
            const std::string ts = i == 146 ? "1.e8" : std::to_string(i * 0.01);  // line 149
            text += ts + ",0,0,9.81\n";
        }
        const std::string path = writeText(dir, "jump.csv", text);
        const Recording r = importRecording(path);
        QCOMPARE(r.size(), std::size_t(299));  // the corrupted sample alone
        QCOMPARE(r.time_s.back(), 2.99);
        QString all;
        for (auto& w : r.warnings) all += QString::fromStdString(w) + "\n";
        QVERIFY2(all.contains("1 sample(s) dropped for their time"), qPrintable(all));
        QVERIFY(detectSteps(r, StepSettings{}).steps.empty());  // and it processes (standing)

        // The jump as the last sample: nothing after it shows it up. It is a gap of three
        // years, which the resampler refuses to fill, naming it.
        std::string tail = "# pednav-recording: 1\ntime_s,acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2]\n";
        for (int i = 0; i < 200; ++i) tail += std::to_string(i * 0.01) + ",0,0,9.81\n";
        tail += "1e8,0,0,9.81\n";
        const Recording end = importRecording(writeText(dir, "jump_end.csv", tail));
        QCOMPARE(end.size(), std::size_t(201));
        try {
            detectSteps(end, StepSettings{});
            QFAIL("a gap of 1e8 s was filled");
        } catch (const std::invalid_argument& e) {
            QVERIFY2(QString(e.what()).contains("the time jumps by") &&
                         QString(e.what()).contains("from sample 200 to sample 201") &&
                         QString(e.what()).contains("t = 1.99 s to 100000000 s"),
                     e.what());
        }
        // Many shorter gaps that add up (a ms time column read as s: 10 s per sample) are
        // refused too, before memory runs out.
        std::string ms = "# pednav-recording: 1\ntime_s,acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2]\n";
        for (int i = 0; i < 3000; ++i) ms += std::to_string(i * 10) + ",0,0,9.81\n";
        const Recording msAsS = importRecording(writeText(dir, "ms.csv", ms));
        try {
            detectSteps(msAsS, StepSettings{});
            QFAIL("3000 samples over 8 h were filled at 100 Hz");
        } catch (const std::invalid_argument& e) {
            QVERIFY2(QString(e.what()).contains("not a continuous recording"), e.what());
        }
    }

    void hostTimeBadCellsAreCountedAndRowsStayAligned() {
        QTemporaryDir dir;
        std::string text =
            "# pednav-recording: 1\ntime_s,host_time_s,acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2]\n";
        for (int i = 0; i < 20; ++i)
            text += std::to_string(i * 0.01) + "," + std::to_string(500 + i) + ",0,0,9.81\n";
        text += "0.2,abc,0,0,9.81\n";   // text in the host time, line 23
        text += "0.21,,0,0,9.81\n";     // empty host time
        text += "0.22,nan,0,0,9.81\n";  // NaN host time (what NativeWriter writes for NaN)
        text += "0.15,999,0,0,9.81\n";  // non-increasing device time: dropped with its host time
        text += "0.23,523,0,0,9.81\n";
        text += "0.24,524,0,0,9.81\n";
        text += "0.25,525,0,0";  // truncated last line
        const Recording r = importRecording(writeText(dir, "bad_host.csv", text));
        QCOMPARE(r.size(), std::size_t(22));
        QCOMPARE(r.hostTime_s.size(), r.size());
        for (std::size_t i = 0; i < 20; ++i) QCOMPARE(r.hostTime_s[i], 500.0 + double(i));
        QCOMPARE(r.time_s[20], 0.23);
        QCOMPARE(r.hostTime_s[20], 523.0);
        QCOMPARE(r.hostTime_s[21], 524.0);
        QString all;
        for (auto& w : r.warnings) all += QString::fromStdString(w) + "\n";
        // Lines 23-25: one kind of warning, counted (3 lines), naming the first.
        QVERIFY2(all.contains("bad_host.csv:23: a cell is empty, not a number, NaN or Inf; line "
                              "skipped (3 lines, first here)"),
                 qPrintable(all));
        QVERIFY2(all.contains("truncated"), qPrintable(all));
        QVERIFY2(all.contains("1 sample(s) dropped for their time"), qPrintable(all));
        // A second host_time_s column is an error naming the header line.
        try {
            importNative(writeText(dir, "twice.csv",
                                   "# pednav-recording: 1\ntime_s,host_time_s,host_time_s,"
                                   "acc_x[g],acc_y[g],acc_z[g]\n0,1,1,0,0,1\n"));
            QFAIL("two host_time_s columns accepted");
        } catch (const InputError& e) {
            QVERIFY2(QString(e.what()).contains("twice.csv:2:"), e.what());
        }
    }

    void nativeWriterHostTime() {
        QTemporaryDir dir;
        Recording layout;
        layout.meta.sourceFormat = "live-pns-ascii";
        layout.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        const std::string path = dir.filePath("live.csv").toStdString();
        Recording full = layout;
        {
            NativeWriter w(path, layout, 0.0, true);
            QVERIFY(w.hasHostTime());
            for (int i = 0; i < 50; ++i) {
                const double t = 0.01 * i, host = 1234.5678901234567 + 0.0101 * i;
                const double v[3] = {std::sin(t), 0.5, 9.81};
                w.append(t, v, 3, host);
                full.time_s.push_back(t);
                full.hostTime_s.push_back(host);
                for (int k = 0; k < 3; ++k) full.channels[0].axes[k].push_back(v[k]);
            }
        }
        QCOMPARE(readText(path), formatNative(full));  // same text as formatNative
        const Recording r = importNative(path);
        QVERIFY(r.warnings.empty());
        QCOMPARE(r.hostTime_s, full.hostTime_s);
        // Without the flag: no column, and a host time is a caller's mistake.
        const std::string plain = dir.filePath("plain.csv").toStdString();
        NativeWriter w(plain, layout, 0.0);
        QVERIFY(!w.hasHostTime());
        const double v[3] = {0, 0, 9.81};
        w.append(0.0, v, 3);
        QVERIFY_EXCEPTION_THROWN(w.append(0.01, v, 3, 5.0), std::invalid_argument);
        w.close();
        QVERIFY(readText(plain).find("host_time_s") == std::string::npos);
        QVERIFY(!importNative(plain).hasHostTime());
    }
    void unitsAreConverted() {
        QTemporaryDir dir;
        auto p = writeText(dir, "u.csv",
                           "# pednav-recording: 1\n"
                           "time_s,acc_x[g],acc_y[g],acc_z[g],gyro_z[deg/"
                           "s],mag_x[gauss],mag_y[gauss],mag_z[gauss],pressure[Pa]\n"
                           "0,0,0,1,180,0.2,0,-0.4,96325\n"
                           "0.01,0,0,1,180,0.2,0,-0.4,96325\n");
        Recording r = importRecording(p);
        QCOMPARE(r.find(ChannelKind::Acceleration)->axes[2][0], 9.80665);
        QVERIFY(std::abs(r.find(ChannelKind::AngularRate)->axes[0][0] - M_PI) < 1e-12);
        QCOMPARE(r.find(ChannelKind::MagneticField)->unit, std::string("uT"));
        QVERIFY(std::abs(r.find(ChannelKind::MagneticField)->axes[0][0] - 20.0) < 1e-9);
        QVERIFY(std::abs(r.find(ChannelKind::Pressure)->axes[0][0] - 963.25) < 1e-9);
    }
    void wrongUnitNamesTheLine() {
        QTemporaryDir dir;
        auto p = writeText(
            dir, "bad_unit.csv",
            "# pednav-recording: 1\n# device: x\ntime_s,acc_x[km],acc_y[g],acc_z[g]\n0,0,0,1\n");
        try {
            importRecording(p);
            QFAIL("no error for a wrong unit");
        } catch (const InputError& e) {
            QCOMPARE(e.line(), std::size_t(3));
            QVERIFY(QString(e.what()).contains("bad_unit.csv:3:"));
            QVERIFY(QString(e.what()).contains("km"));
        }
    }
    void badLinesAreCountedNotFatal() {
        QTemporaryDir dir;
        std::string text =
            "\xEF\xBB\xBF# pednav-recording: "
            "1\r\ntime_s,acc_x[m/s^2],acc_y[m/s^2],acc_z[m/s^2]\r\n";
        for (int i = 0; i < 20; ++i) text += std::to_string(i * 0.01) + ",0,0,9.81\r\n";
        text += "0.2,abc,0,9.81\r\n";   // text in a number field, line 23
        text += "0.21,nan,0,9.81\r\n";  // NaN
        text += "0.22,0,9.81\r\n";      // wrong column count
        text += "0.15,0,0,9.81\r\n";    // non-increasing time
        text += "0.23,0,0,9.81\r\n";
        text += "0.24,0,0";  // truncated last line
        Recording r = importRecording(writeText(dir, "bad_lines.csv", text));
        QCOMPARE(r.size(), std::size_t(21));
        QVERIFY(r.warnings.size() >= 4);
        QString all;
        for (auto& w : r.warnings) all += QString::fromStdString(w) + "\n";
        QVERIFY2(all.contains("bad_lines.csv:23:"), qPrintable(all));
        QVERIFY2(all.contains("truncated"), qPrintable(all));
        QVERIFY2(all.contains("non-increasing"), qPrintable(all));
    }
    void fatalInput() {
        QTemporaryDir dir;
        auto expectError = [&](const char* name, const std::string& text, const char* needle) {
            try {
                importNative(writeText(dir, name, text));
                QFAIL(name);
            } catch (const InputError& e) {
                QVERIFY2(QString(e.what()).contains(name) && QString(e.what()).contains(needle),
                         e.what());
            }
        };
        expectError("empty.csv", "", "empty");
        expectError("noacc.csv", "# pednav-recording: 1\ntime_s,gyro_z[rad/s]\n0,1\n",
                    "acceleration");
        expectError("notime.csv", "# pednav-recording: 1\nacc_x[g],acc_y[g],acc_z[g]\n0,0,1\n",
                    "time_s");
        expectError("version.csv", "# pednav-recording: 9\ntime_s,acc_x[g],acc_y[g],acc_z[g]\n",
                    "version");
        std::string garbage = "# pednav-recording: 1\ntime_s,acc_x[g],acc_y[g],acc_z[g]\n";
        for (int i = 0; i < 10; ++i) garbage += "x,y,z,w\n";
        expectError("garbage.csv", garbage, "unusable");
        {
            // Written before truth_step_event existed: a converted XSens (IPOL) file's truth
            // is heel strikes, said in a warning; a simulated walk's stays at the starts.
            const std::string body =
                "time_s,acc_x[g],acc_y[g],acc_z[g],truth_step\n0,0,0,1,\n"
                "0.01,0,0,1,forward\n0.02,0,0,1,\n";
            const Recording x = importNative(writeText(
                dir, "old_xsens.csv", "# pednav-recording: 1\n# source_format: xsens\n" + body));
            QVERIFY(x.truth.stepEvent == TruthStepEvent::Contact);
            QCOMPARE(x.warnings.size(), std::size_t(1));
            QVERIFY(QString::fromStdString(x.warnings[0]).contains("truth_step_event"));
            const Recording s = importNative(writeText(
                dir, "old_sim.csv", "# pednav-recording: 1\n# source_format: simulator\n" + body));
            QVERIFY(s.truth.stepEvent == TruthStepEvent::Start);
            QVERIFY(s.warnings.empty());
        }
        expectError("event.csv",
                    "# pednav-recording: 1\n# truth_step_event: heel\ntime_s,acc_x[g],acc_y[g],"
                    "acc_z[g]\n",
                    "truth_step_event");
        // unknown format
        try {
            importRecording(writeText(dir, "what.txt", "hello world\nthis is not data\n"));
            QFAIL("unknown format accepted");
        } catch (const InputError& e) {
            QVERIFY(QString(e.what()).contains("what.txt: unrecognised format"));
        }
    }
};

QTEST_APPLESS_MAIN(TestNative)
#include "test_native.moc"
