// The Oxford, XSens, GetSensorData and generic CSV importers on small files written at test
// time (docs/formats.md): values, units, time bases, ground truth, and every kind of bad input.
#include <QDir>
#include <QTemporaryDir>
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "pednav/core/import.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {

std::string writeText(const QTemporaryDir& dir, const std::string& name, const std::string& text) {
    const std::string path = dir.filePath(QString::fromStdString(name)).toStdString();
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

/// JSON written with ' for " (keeps the test sources free of raw strings, which moc misreads).
std::string js(std::string s) {
    std::replace(s.begin(), s.end(), '\'', '"');
    return s;
}

/// True when some warning contains all of `parts`.
bool hasWarning(const Recording& r, std::initializer_list<std::string> parts) {
    for (const auto& w : r.warnings) {
        bool all = true;
        for (const auto& p : parts) all = all && w.find(p) != std::string::npos;
        if (all) return true;
    }
    return false;
}

std::string baseName(const std::string& path) {
    return std::filesystem::path(path).filename().string();
}

/// Runs `fn`, which must throw InputError naming `file` (its base name) and `line`
/// ("FILE:LINE: ..." in what()); returns the message for further checks.
std::string expectInputError(const std::function<void()>& fn, const std::string& file,
                             std::size_t line) {
    try {
        fn();
    } catch (const InputError& e) {
        const std::string what = e.what();
        const std::string place =
            line > 0 ? baseName(file) + ":" + std::to_string(line) + ": " : baseName(file) + ": ";
        if (baseName(e.file()) != baseName(file) || e.line() != line ||
            what.find(place) == std::string::npos)
            QTest::qFail(("wrong place in: " + what + " (expected " + place + ")").c_str(),
                         __FILE__, __LINE__);
        return what;
    } catch (const std::exception& e) {
        QTest::qFail((std::string("not an InputError: ") + e.what()).c_str(), __FILE__, __LINE__);
        return {};
    }
    QTest::qFail(("no InputError for " + file).c_str(), __FILE__, __LINE__);
    return {};
}

// Oxford accelerometer.csv rows: timestamp_ns, accuracy, x, y, z, at 100 Hz from t0.
std::string oxfordAcc(int rows, long long t0 = 1000000000000LL) {
    std::string s;
    for (int i = 0; i < rows; ++i)
        s += std::to_string(t0 + 10000000LL * i) + ",3," + std::to_string(0.01 * i) + ",0.5,9.81\n";
    return s;
}

const char* kOxfordSteps =
    "1000000000000,1,1\n"  // first row: sets the state, no step
    "1000100000000,0,1\n"  // foot1 up
    "1000200000000,1,1\n"  // foot1 0→1: step at 1000.2 s
    "1000300000000,1,0\n"  // foot2 up
    "1000400000000,0,1\n"  // foot2 0→1: step at 1000.4 s
    "1000500000000,1,1\n"  // foot1 0→1: step at 1000.5 s
    "1000600000000,0,0\n"
    "1000700000000,1,1\n";  // both 0→1: two steps at 1000.7 s

// A valid XSens export: 100 Hz, packets 0..9 then 12..19 (two dropped).
std::string xsensText(
    const std::string& header =
        "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tMag_X\tMag_Y\tMag_Z") {
    std::string s = "Acquisition frequency: 100 Hz\n" + header + "\n";
    for (int c = 0; c < 20; ++c) {
        if (c == 10 || c == 11) continue;
        s += std::to_string(c) + ".0\t8.2\t0.1\t5.9\t0.01\t0.02\t" + std::to_string(0.001 * c) +
             "\t-0.29\t0.07\t-0.80\n";
    }
    return s;
}

}  // namespace

class TestImporters : public QObject {
    Q_OBJECT

  private slots:
    // ---- Oxford optimisation folder ---------------------------------------------------------
    void oxfordFolderValuesAndSteps() {
        QTemporaryDir dir;
        writeText(dir, "Pixel_Test_Hard_NeckPouch_1/accelerometer.csv", oxfordAcc(100));
        writeText(dir, "Pixel_Test_Hard_NeckPouch_1/stepcounter.csv", kOxfordSteps);
        writeText(dir, "Pixel_Test_Hard_NeckPouch_1/metadata.txt",
                  "accelerometer : BMI160 accelerometer\n");
        const std::string folder = dir.filePath("Pixel_Test_Hard_NeckPouch_1").toStdString();
        Recording r = importOxfordFolder(folder);
        QCOMPARE(r.size(), std::size_t(100));
        QCOMPARE(r.meta.sourceFormat, std::string("oxford-folder"));
        QCOMPARE(r.meta.device, std::string("BMI160 accelerometer"));
        QVERIFY(std::abs(r.time_s.front() - 1000.0) < 1e-9);  // source clock, no offset removed
        QVERIFY(std::abs(r.duration_s() - 0.99) < 1e-9);
        const Channel* acc = r.find(ChannelKind::Acceleration);
        QVERIFY(acc);
        QCOMPARE(acc->unit, std::string("m/s^2"));
        QCOMPARE(acc->axes[0][50], 0.5);
        QCOMPARE(acc->axes[2][7], 9.81);
        QCOMPARE(r.truth.steps.size(), std::size_t(5));
        QVERIFY(r.truth.stepEvent == TruthStepEvent::Contact);  // a foot switch closing
        const double want[] = {1000.2, 1000.4, 1000.5, 1000.7, 1000.7};
        for (int i = 0; i < 5; ++i) {
            QVERIFY(std::abs(r.truth.steps[i].time_s - want[i]) < 1e-9);
            QCOMPARE(r.truth.steps[i].type, StepType::Forward);
        }
        QVERIFY(r.warnings.empty());
        // One of its files, picked in a file dialog, stands for the folder.
        for (const char* member : {"accelerometer.csv", "stepcounter.csv", "metadata.txt"}) {
            const std::string file = folder + "/" + member;
            QCOMPARE(detectFormat(file), std::string("oxford-folder"));
            const Recording m = importRecording(file);
            QCOMPARE(m.meta.sourcePath, folder);
            QCOMPARE(m.time_s, r.time_s);
            QCOMPARE(m.truth.steps.size(), r.truth.steps.size());
        }
        writeText(dir, "Pixel_Test_Hard_NeckPouch_1/notes.txt", "walked twice\n");
        QCOMPARE(detectFormat(folder + "/notes.txt"), std::string());
    }

    void oxfordFolderCrlfBomAndBadLines() {
        QTemporaryDir dir;
        std::string acc = oxfordAcc(20);
        std::string crlf = "\xEF\xBB\xBF";
        for (char c : acc) crlf += (c == '\n') ? std::string("\r\n") : std::string(1, c);
        // Bad lines in the middle, a repeated timestamp, then a truncated last line.
        crlf += "1000200000000,3,abc,0.5,9.81\r\n";  // line 21: text
        crlf += "1000210000000,3,NaN,0.5,9.81\r\n";  // line 22: NaN
        crlf += "1000220000000,3,0.1,inf,9.81\r\n";  // line 23: Inf
        crlf += "1000230000000,3,0.1,0.5\r\n";       // line 24: wrong column count
        crlf += "1000190000000,3,0.1,0.5,9.81\r\n";  // line 25: not increasing
        crlf += "1000240000000,3,0.1,0.5,9.81\r\n";  // line 26: fine
        crlf += "1000250000000,3,0.1";               // line 27: cut short
        writeText(dir, "f/accelerometer.csv", crlf);
        writeText(dir, "f/stepcounter.csv", kOxfordSteps);
        Recording r = importOxfordFolder(dir.filePath("f").toStdString());
        QCOMPARE(r.size(), std::size_t(21));
        QVERIFY(hasWarning(r, {"accelerometer.csv:21:", "text in a number field"}));
        QVERIFY(hasWarning(r, {"accelerometer.csv:22:", "NaN or Inf"}));
        QVERIFY(hasWarning(r, {"accelerometer.csv:24:", "wrong column count"}));
        QVERIFY(hasWarning(r, {"accelerometer.csv:25:", "non-increasing"}));
        QVERIFY(hasWarning(r, {"accelerometer.csv:27:", "truncated last line"}));
        QVERIFY(std::abs(r.time_s.front() - 1000.0) < 1e-9);
        QCOMPARE(r.truth.steps.size(), std::size_t(5));
        QVERIFY(r.truth.stepEvent == TruthStepEvent::Contact);  // a foot switch closing
    }

    void oxfordFolderFatal() {
        QTemporaryDir dir;
        const std::string folder = dir.filePath("g").toStdString();
        std::filesystem::create_directories(folder);
        expectInputError([&] { importOxfordFolder(folder); }, folder, 0);  // no accelerometer.csv
        const std::string acc = writeText(dir, "g/accelerometer.csv", "");
        writeText(dir, "g/stepcounter.csv", kOxfordSteps);
        QVERIFY(expectInputError([&] { importOxfordFolder(folder); }, acc, 0).find("empty") !=
                std::string::npos);
        // More than half of the lines unusable: fatal, at the first bad line.
        writeText(dir, "g/accelerometer.csv",
                  "1000000000000,3,0.1,0.5,9.81\n1000010000000,3,x,0.5,9.81\n"
                  "1000020000000,3,0.1,0.5\n");
        QVERIFY(expectInputError([&] { importOxfordFolder(folder); }, acc, 2).find("2 of 3") !=
                std::string::npos);
        // Only blank lines.
        writeText(dir, "g/accelerometer.csv", "\n\n");
        expectInputError([&] { importOxfordFolder(folder); }, acc, 2);
        // A bad step file is fatal too.
        writeText(dir, "g/accelerometer.csv", oxfordAcc(5));
        const std::string steps = writeText(dir, "g/stepcounter.csv", "1,a,b\n2,c,d\n");
        expectInputError([&] { importOxfordFolder(folder); }, steps, 1);
    }

    // ---- Oxford validation file -------------------------------------------------------------
    void oxfordValidationCounts() {
        QTemporaryDir dir;
        const std::string f = writeText(dir, "user7_armband_1506423438471.csv",
                                        "5000000000,0.1,0.2,9.8,0,0,0\n"
                                        "5010000000,0.1,0.2,9.8,1,0,0\n"
                                        "5020000000,0.1,0.2,9.8,1,1,0\n"
                                        "5020000000,0.1,0.2,9.8,1,2,0\n"  // repeated time
                                        "5030000000,0.1,0.2,9.8,2,2,0\n"
                                        "5040000000,0.1,0.2,9.8,3,5,0\n");  // +3 at once
        Recording r = importOxfordValidation(f);
        QCOMPARE(r.size(), std::size_t(5));
        QCOMPARE(r.meta.sourceFormat, std::string("oxford-validation"));
        QCOMPARE(r.truth.steps.size(), std::size_t(5));
        QVERIFY(r.truth.stepEvent == TruthStepEvent::Contact);  // a foot switch closing
        QVERIFY(std::abs(r.truth.steps[0].time_s - 5.02) < 1e-9);
        QVERIFY(std::abs(r.truth.steps[1].time_s - 5.02) < 1e-9);
        QVERIFY(std::abs(r.truth.steps[4].time_s - 5.04) < 1e-9);
        QCOMPARE(r.truth.references.size(), std::size_t(1));  // phone_hw never counts
        QCOMPARE(r.truth.references[0].name, std::string("oxford_algo"));
        QCOMPARE(r.truth.references[0].times_s.size(), std::size_t(3));
        QVERIFY(hasWarning(r, {"user7_armband_1506423438471.csv:4:", "non-increasing"}));
        bool placement = false;
        for (const auto& [k, v] : r.meta.extra)
            placement = placement || (k == "placement" && v == "armband");
        QVERIFY(placement);

        const std::string g = writeText(dir, "v2.csv",
                                        "5000000000,0.1,0.2,9.8,0,0,7\n"
                                        "5010000000,0.1,0.2,9.8,0,1,8\n"
                                        "5020000000,0.1,0.2,9.8,0,2,9\n");
        Recording r2 = importOxfordValidation(g);
        QCOMPARE(r2.truth.steps.size(), std::size_t(2));
        QCOMPARE(r2.truth.references.size(), std::size_t(2));
        QCOMPARE(r2.truth.references[1].name, std::string("phone_hw"));
        QCOMPARE(r2.truth.references[1].times_s.size(), std::size_t(2));
    }

    void oxfordValidationBad() {
        QTemporaryDir dir;
        const std::string f = writeText(dir, "bad.csv",
                                        "5000000000,0.1,0.2,9.8,0,0,0\n"
                                        "5010000000,0.1,0.2,9.8,0,0\n"  // 6 columns
                                        "5020000000,0.1,0.2,9.8,0,0,0\n"
                                        "5030000000,0.1,0.2,9.8,0,0,0");  // unterminated but whole
        Recording r = importOxfordValidation(f);
        QCOMPARE(r.size(), std::size_t(3));
        QVERIFY(hasWarning(r, {"bad.csv:2:", "wrong column count (expected 7)"}));
        QVERIFY(!hasWarning(r, {"truncated"}));
        // A nanosecond time stamp with a corrupted digit (5 → 9) jumps ahead by 40 s: that
        // sample goes, the ones after it stay.
        const std::string j = writeText(dir, "jump.csv",
                                        "5000000000,0.1,0.2,9.8,0,0,0\n"
                                        "5010000000,0.1,0.2,9.8,0,0,0\n"
                                        "9020000000,0.1,0.2,9.8,0,1,0\n"  // 3: jumped ahead
                                        "5030000000,0.1,0.2,9.8,0,1,0\n"
                                        "5040000000,0.1,0.2,9.8,0,1,0\n");
        Recording rj = importOxfordValidation(j);
        QCOMPARE(rj.size(), std::size_t(4));
        QCOMPARE(rj.time_s.back() - rj.time_s.front(), 0.04);
        QVERIFY(hasWarning(rj, {"jump.csv:4:", "jumped ahead"}));
        // The step counted on the jumped row is counted at the next row's time, inside the
        // recording, not 4 s after its end.
        QCOMPARE(rj.truth.steps.size(), std::size_t(1));
        QVERIFY(std::abs(rj.truth.steps[0].time_s - 5.03) < 1e-9);
        const std::string e = writeText(dir, "empty.csv", "");
        expectInputError([&] { importOxfordValidation(e); }, e, 0);
        const std::string t = writeText(dir, "text.csv", "timestamp,x,y,z,a,b,c\n");
        expectInputError([&] { importOxfordValidation(t); }, t, 1);
        expectInputError([&] { importOxfordValidation(dir.filePath("missing.csv").toStdString()); },
                         "missing.csv", 0);
    }

    // ---- XSens ------------------------------------------------------------------------------
    void xsensValuesGapsAndTruth() {
        QTemporaryDir dir;
        const std::string f = writeText(dir, "3-2_lb.txt", xsensText());
        writeText(
            dir, "3-2.json",
            "{\"Subject\": 3, \"Height\": 172.0, \"Weight\": NaN, \"TrialBoundaries\": [2, 18],"
            " \"UTurnBoundaries\": [8, 12], \"LeftFootEvents\": [[2, 5], [9, 14]],"
            " \"RightFootEvents\": [[6, 9], [15, 18]]}");
        Recording r = importXsens(f);
        QCOMPARE(r.size(), std::size_t(18));
        QCOMPARE(r.meta.nominalRate_hz, 100.0);
        QCOMPARE(r.meta.device, std::string("XSens MTw Awinda"));
        QVERIFY(std::abs(r.time_s[9] - 0.09) < 1e-12);
        QVERIFY(std::abs(r.time_s[10] - 0.12) < 1e-12);  // the gap: PacketCounter, not row
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        const Channel* mag = r.find(ChannelKind::MagneticField);
        QVERIFY(gyr && mag);
        QCOMPARE(gyr->axisCount(), std::size_t(3));
        QCOMPARE(gyr->unit, std::string("rad/s"));
        QVERIFY(std::abs(gyr->axes[2][10] - 0.012) < 1e-12);
        QCOMPARE(mag->unit, std::string("xsens_norm"));
        QCOMPARE(mag->axes[2][0], -0.80);
        QCOMPARE(r.truth.steps.size(), std::size_t(4));
        QVERIFY(r.truth.stepEvent == TruthStepEvent::Contact);  // heel strikes end their steps
        const double want[] = {0.05, 0.09, 0.14, 0.18};
        for (int i = 0; i < 4; ++i) QVERIFY(std::abs(r.truth.steps[i].time_s - want[i]) < 1e-12);
        QCOMPARE(r.truth.trials.size(), std::size_t(1));
        QVERIFY(std::abs(r.truth.trials[0].end_s - 0.18) < 1e-12);
        QCOMPARE(r.truth.turns.size(), std::size_t(1));
        QVERIFY(std::abs(r.truth.turns[0].start_s - 0.08) < 1e-12);
        QVERIFY(r.meta.subjectHeight_m && std::abs(*r.meta.subjectHeight_m - 1.72) < 1e-12);
        QVERIFY(r.warnings.empty());

        // The foot sensors use the same truth file.
        const std::string lf = writeText(dir, "3-2_lf.txt", xsensText());
        QCOMPARE(importXsens(lf).truth.steps.size(), std::size_t(4));
    }

    void xsensColumnSubsetAndWrap() {
        QTemporaryDir dir;
        std::string s =
            "Acquisition frequency: 50 Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_Z\tStatus\n";
        for (int c : {65534, 65535, 0, 1}) s += std::to_string(c) + "\t1\t2\t3\t0.5\tok\n";
        const std::string f = writeText(dir, "wrap.txt", s);
        Recording r = importXsens(f);
        QCOMPARE(r.size(), std::size_t(4));
        QVERIFY(std::abs(r.time_s[2] - 65536.0 / 50) < 1e-9);
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        QVERIFY(gyr);
        QCOMPARE(gyr->axisNames, std::vector<std::string>{"z"});
        QVERIFY(!r.has(ChannelKind::MagneticField));
        QVERIFY(r.truth.empty());  // no json

        // A counter with a corrupted digit (1203 → 51203) is not taken for a wrap: the sample
        // goes, and the ones after it keep their time.
        std::string j =
            "Acquisition frequency: 50 Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_Z\tStatus\n";
        for (int c : {1200, 1201, 1202, 51203, 1204, 1205, 1206})
            j += std::to_string(c) + "\t1\t2\t3\t0.5\tok\n";
        Recording rj = importXsens(writeText(dir, "jump.txt", j));
        QCOMPARE(rj.size(), std::size_t(6));
        QVERIFY(std::abs(rj.time_s.back() - 1206.0 / 50) < 1e-9);
        QVERIFY(hasWarning(rj, {"jump.txt:7:", "jumped ahead"}));
        auto counters = [&](const char* name, std::initializer_list<int> cs) {
            std::string t = "Acquisition frequency: 50 Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n";
            for (int c : cs) t += std::to_string(c) + "\t1\t2\t3\n";
            return importXsens(writeText(dir, name, t));
        };
        // Jumped ahead just before a real wrap: that sample goes, the wrap is kept.
        Recording w = counters("jumpwrap.txt", {65530, 65531, 65532, 65533, 95534, 0, 1, 2});
        QCOMPARE(w.size(), std::size_t(7));
        QVERIFY(std::abs(w.time_s.back() - w.time_s.front() - 8.0 / 50) < 1e-9);
        // Four samples jumped ahead (more than timeOutliersBefore drops): the later ones go,
        // as before, and the file still imports in order.
        Recording four = counters(
            "four.txt", {1200, 1201, 1202, 1203, 80000, 80001, 80002, 80003, 1208, 1209, 80004});
        QCOMPARE(four.size(), std::size_t(9));
        four.validate();
        // A counter corrupted backward is not a wrap: no 655 s shift of the rest.
        Recording back = counters("back.txt", {40000, 40001, 40002, 4003, 40004, 40005});
        QCOMPARE(back.size(), std::size_t(5));
        QVERIFY(std::abs(back.time_s.back() - 40005.0 / 50) < 1e-9);
        QVERIFY(hasWarning(back, {"back.txt:6:", "non-increasing PacketCounter"}));
        // A counter near the top of the range with a digit lost (55003 → 5500) looks like a
        // wrap; the next counter carries on from before it, so that sample goes instead.
        Recording top = counters("top.txt", {55000, 55001, 55002, 5500, 55004, 55005});
        QCOMPARE(top.size(), std::size_t(5));
        QVERIFY(std::abs(top.time_s.back() - 55005.0 / 50) < 1e-9);
        QVERIFY(hasWarning(top, {"top.txt:7:", "jumped ahead"}));
        // A jumped first counter: the two after it tell (9000, then 1001, 1002, ...).
        Recording firstJump = counters("first.txt", {9000, 1001, 1002, 1003, 1004});
        QCOMPARE(firstJump.size(), std::size_t(3));  // 1001 is the neighbour that told
        QVERIFY(std::abs(firstJump.time_s.front() - 1002.0 / 50) < 1e-9);
    }

    void xsensBadInput() {
        QTemporaryDir dir;
        std::string s = xsensText();
        s += "20.0\t8.2\tabc\t5.9\t0.01\t0.02\t0.0\t-0.29\t0.07\t-0.80\n";  // line 21
        s += "21.0\t8.2\t0.1\t5.9\t0.01\t0.02\t0.0\t-0.29\t0.07\n";         // line 22
        s += "21.0\t8.2\t0.1\t5.9\t0.01\t0.02\t0.0\t-0.29\t0.07\tnan\n";    // line 23
        s += "19.0\t8.2\t0.1\t5.9\t0.01\t0.02\t0.0\t-0.29\t0.07\t-0.80\n";  // line 24: repeat
        s += "22.0\t8.2\t0.1\t5.";                                          // line 25: cut
        const std::string f = writeText(dir, "bad_lb.txt", s);
        writeText(dir, "bad.json", "{\"LeftFootEvents\": [[1, 2], [3");  // broken truth
        Recording r = importXsens(f);
        QCOMPARE(r.size(), std::size_t(18));
        QVERIFY(hasWarning(r, {"bad_lb.txt:21:", "text in a number field"}));
        QVERIFY(hasWarning(r, {"bad_lb.txt:22:", "wrong column count"}));
        QVERIFY(hasWarning(r, {"bad_lb.txt:23:", "NaN"}));
        QVERIFY(hasWarning(r, {"bad_lb.txt:24:", "non-increasing PacketCounter"}));
        QVERIFY(hasWarning(r, {"bad_lb.txt:25:", "truncated last line"}));
        QVERIFY(hasWarning(r, {"bad.json:1:", "ground truth not loaded"}));

        const std::string noRate =
            writeText(dir, "norate.txt", "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n0\t1\t2\t3\n");
        expectInputError([&] { importXsens(noRate); }, noRate, 1);
        const std::string noAcc =
            writeText(dir, "noacc.txt",
                      "Acquisition frequency: 100 Hz\nPacketCounter\tAcc_X\tAcc_Y\n0\t1\t2\n");
        expectInputError([&] { importXsens(noAcc); }, noAcc, 2);
        const std::string noCounter = writeText(
            dir, "nocount.txt", "Acquisition frequency: 100 Hz\nAcc_X\tAcc_Y\tAcc_Z\n1\t2\t3\n");
        expectInputError([&] { importXsens(noCounter); }, noCounter, 2);
        const std::string badRate =
            writeText(dir, "badrate.txt", "Acquisition frequency: fast\nPacketCounter\tAcc_X\n");
        expectInputError([&] { importXsens(badRate); }, badRate, 1);
        const std::string empty = writeText(dir, "empty.txt", "");
        expectInputError([&] { importXsens(empty); }, empty, 0);
        const std::string headerOnly =
            writeText(dir, "header.txt",
                      "Acquisition frequency: 100 Hz\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n");
        expectInputError([&] { importXsens(headerOnly); }, headerOnly, 2);
    }

    // ---- GetSensorData (committed files in tests/data/getsensordata) -------------------------
    void getSensorDataInterpolation() {
        const std::string f = test::sourceDir() + "/tests/data/getsensordata/walk_small.txt";
        Recording r = importGetSensorData(f);
        QCOMPARE(r.meta.sourceFormat, std::string("getsensordata"));
        QCOMPARE(r.size(), std::size_t(200));  // ACCE at 50 Hz is the time base
        QVERIFY(std::abs(r.time_s.front() - 0.01) < 1e-12);
        QVERIFY(std::abs(r.meanRate_hz() - 50.0) < 1e-6);
        const Channel* acc = r.find(ChannelKind::Acceleration);
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        const Channel* mag = r.find(ChannelKind::MagneticField);
        const Channel* pre = r.find(ChannelKind::Pressure);
        QVERIFY(acc && gyr && mag && pre);
        QCOMPARE(pre->unit, std::string("hPa"));
        QCOMPARE(mag->unit, std::string("uT"));
        for (std::size_t i = 0; i < r.size(); ++i) {
            const double t = r.time_s[i];
            QVERIFY(std::abs(acc->axes[0][i] - 0.5 * t) < 1e-5);
            QVERIFY(std::abs(gyr->axes[2][i] - 0.1 * t) < 1e-5);  // linear: exact
            QVERIFY(std::abs(pre->axes[0][i] - (1013.25 - 0.1 * t)) < 1e-4);
            const double m = std::min(std::max(t, 0.8), 3.9);  // held outside 0.8..3.9
            QVERIFY(std::abs(mag->axes[0][i] - (20 + m)) < 1e-4);
        }
        QVERIFY(hasWarning(
            r, {"walk_small.txt", "MAGN covers 0.8..3.9 s", "held at the nearest value"}));
        QVERIFY(hasWarning(r, {"walk_small.txt", "MAGN has 1 gap", "0.8 s"}));
        QCOMPARE(r.truth.positions.size(), std::size_t(3));
        QVERIFY(r.truth.positions[1].geodetic);
        QVERIFY(std::abs(r.truth.positions[1].latitude_deg - 40.313390) < 1e-9);
        QVERIFY(std::abs(r.truth.positions[1].longitude_deg + 3.4835) < 1e-9);
        QCOMPARE(r.truth.positions[1].label, std::string("floor 1 / building 0"));
        bool ignored = false;
        for (const auto& [k, v] : r.meta.extra)
            ignored = ignored || (k == "ignored_records" && v == "LIGH: 8, WIFI: 2");
        QVERIFY(ignored);
    }

    void getSensorDataMalformed() {
        const std::string f = test::sourceDir() + "/tests/data/getsensordata/malformed.txt";
        Recording r = importGetSensorData(f);  // BOM, CRLF, bad lines: usable
        QCOMPARE(r.size(), std::size_t(200));
        QVERIFY(hasWarning(r, {"malformed.txt:101:", "text in a number field"}));
        QVERIFY(hasWarning(r, {"malformed.txt:117:", "NaN or Inf"}));
        QVERIFY(hasWarning(r, {"malformed.txt:196:", "wrong column count"}));
        QVERIFY(hasWarning(r, {"malformed.txt:237:", "non-increasing ACCE"}));
        QVERIFY(hasWarning(r, {"malformed.txt:280:", "not a TYPE"}));
        QVERIFY(hasWarning(r, {"malformed.txt:375:", "truncated last line"}));
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        QVERIFY(gyr);
        for (std::size_t i = 0; i < r.size(); ++i)
            QVERIFY(std::abs(gyr->axes[2][i] - 0.1 * r.time_s[i]) < 1e-5);

        const std::string bad = test::sourceDir() + "/tests/data/getsensordata/mostly_bad.txt";
        QVERIFY(expectInputError([&] { importGetSensorData(bad); }, bad, 3).find("6 of 10") !=
                std::string::npos);
    }

    void getSensorDataFatal() {
        QTemporaryDir dir;
        const std::string e = writeText(dir, "e.txt", "");
        expectInputError([&] { importGetSensorData(e); }, e, 0);
        const std::string c = writeText(dir, "c.txt", "% only\n% comments\n");
        expectInputError([&] { importGetSensorData(c); }, c, 2);
        const std::string g = writeText(dir, "g.txt", "GYRO;0.1;1;0;0;0;3\nGYRO;0.2;1;0;0;0;3\n");
        QVERIFY(expectInputError([&] { importGetSensorData(g); }, g, 2).find("ACCE") !=
                std::string::npos);
        // A single GYRO sample is held constant, with a warning.
        const std::string one = writeText(dir, "one.txt",
                                          "ACCE;0.1;1;0;0;9.8;3\nGYRO;0.15;1;0;0;0.3;3\n"
                                          "ACCE;0.2;1;0;0;9.8;3\nACCE;0.3;1;0;0;9.8\n");
        Recording r = importGetSensorData(one);
        QCOMPARE(r.size(), std::size_t(3));
        QCOMPARE(r.find(ChannelKind::AngularRate)->axes[2][2], 0.3);
        QVERIFY(hasWarning(r, {"one.txt", "single sample"}));
    }

    // ---- Generic CSV ------------------------------------------------------------------------
    void sunsidedFolderIsRecognised() {
        // A folder of the sunsided/sensor-fusion layout imports without a mapping, through the
        // built-in copy of samples/mappings/sunsided-set2.json: the same values as with it.
        QTemporaryDir dir;
        writeText(dir, "rot/mpu6050_accelerometer.csv",
                  "t_s,acc_x,acc_y,acc_z\n0.00,0.01,-0.02,-1.0\n0.01,0.02,-0.02,-0.99\n"
                  "0.02,0.01,-0.01,-1.01\n0.03,0.0,0.0,-1.0\n");
        writeText(dir, "rot/mpu6050_gyroscope.csv",
                  "t_s,gyro_x,gyro_y,gyro_z\n0.00,4.5,0,1.1\n0.01,4.5,0,1.1\n"
                  "0.02,4.5,0,1.1\n0.03,4.5,0,1.1\n");
        writeText(dir, "rot/hmc5883l_compass.csv",
                  "t_s,mag_x,mag_y,mag_z\n0.000,0.2,-0.1,-0.4\n0.013,0.2,-0.1,-0.4\n"
                  "0.026,0.2,-0.1,-0.4\n");
        const std::string folder = dir.filePath("rot").toStdString();
        QCOMPARE(detectFormat(folder), std::string("sunsided-folder"));
        const Recording r = importRecording(folder);
        QCOMPARE(r.meta.sourceFormat, std::string("sunsided-folder"));
        QCOMPARE(r.size(), std::size_t(4));
        const Channel* acc = r.find(ChannelKind::Acceleration);
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        const Channel* mag = r.find(ChannelKind::MagneticField);
        QVERIFY(acc && gyr && mag);
        // The source reports gravity (-1 g with z up) and a clockwise-positive gyro x.
        QVERIFY(std::abs(acc->axes[2][0] - 9.80665) < 1e-9);
        QVERIFY(std::abs(gyr->axes[0][0] + 4.5 * M_PI / 180.0) < 1e-12);
        QCOMPARE(mag->unit, std::string("uT"));
        QVERIFY(std::abs(mag->axes[0][0] - 20.0) < 1e-9);  // 0.2 G
        ImportOptions withMapping;
        withMapping.mappingPath = test::sourceDir() + "/samples/mappings/sunsided-set2.json";
        const Recording m = importRecording(folder, withMapping);
        QCOMPARE(m.meta.sourceFormat, std::string("generic-csv"));
        QCOMPARE(m.time_s, r.time_s);
        for (std::size_t c = 0; c < r.channels.size(); ++c) {
            QCOMPARE(m.channels[c].kind, r.channels[c].kind);
            QCOMPARE(m.channels[c].axes, r.channels[c].axes);
        }
        const Recording member = importRecording(folder + "/hmc5883l_compass.csv");
        QCOMPARE(member.meta.sourceFormat, std::string("sunsided-folder"));
        QCOMPARE(member.time_s, r.time_s);
        {
            // A bare file name, from inside the folder; and --format naming the layout.
            const QString cwd = QDir::currentPath();
            QVERIFY(QDir::setCurrent(QString::fromStdString(folder)));
            const Recording bare = importRecording("mpu6050_gyroscope.csv");
            ImportOptions named;
            named.format = "sunsided-folder";
            const Recording forced = importRecording("hmc5883l_compass.csv", named);
            QVERIFY(QDir::setCurrent(cwd));
            QCOMPARE(bare.time_s, r.time_s);
            QCOMPARE(forced.time_s, r.time_s);
        }
        // The gyroscope is optional; the accelerometer and the compass name the folder.
        std::filesystem::remove(dir.filePath("rot/mpu6050_gyroscope.csv").toStdString());
        const Recording noGyro = importRecording(folder);
        QVERIFY(!noGyro.has(ChannelKind::AngularRate) && noGyro.has(ChannelKind::MagneticField));
        std::filesystem::remove(dir.filePath("rot/hmc5883l_compass.csv").toStdString());
        QCOMPARE(detectFormat(folder), std::string());
        const std::string why = expectInputError([&] { importRecording(folder); }, folder, 0);
        QVERIFY2(why.find("hmc5883l_compass.csv") != std::string::npos, why.c_str());
        ImportOptions forced;
        forced.format = "sunsided-folder";
        const std::string named =
            expectInputError([&] { importRecording(folder, forced); }, folder, 0);
        QVERIFY2(named.find("needs hmc5883l_compass.csv") != std::string::npos, named.c_str());
    }

    void genericSingleFileUnits() {
        QTemporaryDir dir;
        const std::string data = writeText(dir, "log.csv",
                                           "# exported by a logger\n"
                                           "time_ms,ax,ay,az,gz,mx,my,mz,p\n"
                                           "1000,0,0,1,90,400,0,-300,101.325\n"
                                           "1010,0.5,0,1,-90,410,0,-300,101.3\n"
                                           "1020,0,0.25,1,180,420,0,-300,101.3\n");
        const std::string map =
            writeText(dir, "map.json",
                      js("{ "
                         "'schema': 'pednav-mapping/1', 'device': 'test logger', 'mounting': '-y', "
                         "'delimiter': 'auto', 'header': true, 'comment': '#', "
                         "'time': {'column': 'time_ms', 'unit': 'ms'}, "
                         "'columns': [ "
                         "{'column': 'ax', 'channel': 'acc', 'axis': 'x', 'unit': 'g'}, "
                         "{'column': 'ay', 'channel': 'acc', 'axis': 'y', 'unit': 'g'}, "
                         "{'column': 'az', 'channel': 'acc', 'axis': 'z', 'unit': 'g'}, "
                         "{'column': 'gz', 'channel': 'gyro', 'axis': 'z', 'unit': 'deg/s'}, "
                         "{'column': 'mz', 'channel': 'mag', 'axis': 'z', 'unit': 'mG'}, "
                         "{'column': 'mx', 'channel': 'mag', 'axis': 'x', 'unit': 'mG', 'scale': "
                         "2, 'offset': -10}, "
                         "{'column': 'p', 'channel': 'pressure', 'unit': 'kPa'} "
                         "]}"));
        Recording r = importGenericCsv(data, map);
        QCOMPARE(r.size(), std::size_t(3));
        QCOMPARE(r.meta.sourceFormat, std::string("generic-csv"));
        QCOMPARE(r.meta.device, std::string("test logger"));
        QCOMPARE(r.meta.mounting, Mounting::MinusY);
        QVERIFY(std::abs(r.time_s[1] - 1.01) < 1e-12);
        const Channel* acc = r.find(ChannelKind::Acceleration);
        QVERIFY(std::abs(acc->axes[0][1] - 0.5 * 9.80665) < 1e-12);
        QVERIFY(std::abs(acc->axes[2][0] - 9.80665) < 1e-12);
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        QCOMPARE(gyr->axisNames, std::vector<std::string>{"z"});
        QVERIFY(std::abs(gyr->axes[0][2] - M_PI) < 1e-12);
        const Channel* mag = r.find(ChannelKind::MagneticField);
        QCOMPARE(mag->unit, std::string("uT"));
        QCOMPARE(mag->axisNames, (std::vector<std::string>{"x", "z"}));  // sorted x, y, z
        QVERIFY(std::abs(mag->axes[0][0] - (400 * 2 - 10) * 0.1) < 1e-12);
        QVERIFY(std::abs(mag->axes[1][0] + 30.0) < 1e-12);
        const Channel* pre = r.find(ChannelKind::Pressure);
        QVERIFY(std::abs(pre->axes[0][0] - 1013.25) < 1e-9);
        QVERIFY(r.warnings.empty());
    }

    void genericNoHeaderRateAndDelimiters() {
        QTemporaryDir dir;
        // No header, no time column, ';' found automatically, two preamble lines skipped.
        const std::string semi = writeText(dir, "s.txt",
                                           "device 12\nstarted somewhere\n"
                                           "0.1;0.2;9.8;5\n0.1;0.2;9.8;5\n% note\n0.1;0.2;9.8;5\n");
        const std::string map = writeText(
            dir, "m.json",
            js("{ "
               "'schema': 'pednav-mapping/1', 'header': false, 'skip_lines': 2, 'comment': '%', "
               "'rate_hz': 50, "
               "'columns': [{'column': 0, 'channel': 'acc', 'axis': 'x'}, "
               "{'column': 1, 'channel': 'acc', 'axis': 'y'}, "
               "{'column': 2, 'channel': 'acc', 'axis': 'z', 'unit': 'm/s^2'}, "
               "{'column': 3, 'channel': 'mag', 'axis': 'x', 'unit': 'counts'}]}"));
        Recording r = importGenericCsv(semi, map);
        QCOMPARE(r.size(), std::size_t(3));
        QCOMPARE(r.meta.nominalRate_hz, 50.0);
        QVERIFY(std::abs(r.time_s[2] - 0.04) < 1e-12);
        QCOMPARE(r.find(ChannelKind::MagneticField)->unit, std::string("counts"));  // kept
        QCOMPARE(r.find(ChannelKind::Acceleration)->axes[2][0], 9.8);

        // Whitespace-separated with a tab/space mix.
        const std::string ws = writeText(dir, "w.txt", "t ax ay az\n0.0  1 2\t3\n0.5 1  2 3\n");
        const std::string wmap =
            writeText(dir, "w.json",
                      js("{ "
                         "'schema': 'pednav-mapping/1', 'delimiter': 'whitespace', 'time': 't', "
                         "'columns': [{'column': 'ax', 'channel': 'acc', 'axis': 'x'}, "
                         "{'column': 'ay', 'channel': 'acc', 'axis': 'y'}, "
                         "{'column': 'az', 'channel': 'acc', 'axis': 'z'}]}"));
        Recording w = importGenericCsv(ws, wmap);
        QCOMPARE(w.size(), std::size_t(2));
        QCOMPARE(w.time_s[1], 0.5);
        QCOMPARE(w.find(ChannelKind::Acceleration)->axes[2][1], 3.0);
    }

    void genericFolderInterpolation() {
        QTemporaryDir dir;
        std::string acc = "t_s,x,y,z\n", mag = "t_s,x,y,z\n";
        for (int i = 0; i < 100; ++i) acc += std::to_string(0.01 * i) + ",0,0,1\n";
        for (int i = 0; i < 40; ++i)  // 40 Hz, a line in t: interpolation is exact
            mag += std::to_string(0.025 * i) + "," + std::to_string(0.25 + 0.025 * i) + ",0,-0.4\n";
        writeText(dir, "set/acc.csv", acc);
        writeText(dir, "set/mag.csv", mag);
        const std::string map =
            writeText(dir, "set.json",
                      js("{ "
                         "'schema': 'pednav-mapping/1', 'time': {'column': 't_s', 'unit': 's'}, "
                         "'files': [ "
                         "{'file': 'mag.csv', 'columns': [ "
                         "{'column': 'x', 'channel': 'mag', 'axis': 'x', 'unit': 'gauss'}, "
                         "{'column': 'y', 'channel': 'mag', 'axis': 'y', 'unit': 'gauss'}, "
                         "{'column': 'z', 'channel': 'mag', 'axis': 'z', 'unit': 'gauss'}]}, "
                         "{'file': 'acc.csv', 'columns': [ "
                         "{'column': 'x', 'channel': 'acc', 'axis': 'x', 'unit': 'g'}, "
                         "{'column': 'y', 'channel': 'acc', 'axis': 'y', 'unit': 'g'}, "
                         "{'column': 'z', 'channel': 'acc', 'axis': 'z', 'unit': 'g'}]}]}"));
        const std::string folder = dir.filePath("set").toStdString();
        Recording r = importGenericCsv(folder, map);
        QCOMPARE(r.size(), std::size_t(100));  // the acc file is the time base
        const Channel* m = r.find(ChannelKind::MagneticField);
        QVERIFY(m);
        for (std::size_t i = 0; i < r.size(); ++i) {
            const double t = std::min(r.time_s[i], 0.975);  // held after the last mag sample
            QVERIFY(std::abs(m->axes[0][i] - 100 * (0.25 + t)) < 1e-6);
            QVERIFY(std::abs(m->axes[2][i] + 40) < 1e-9);
        }
        // 0.98, 0.99 lie within two mag intervals (0.025 s) of its end: no warning.
        QVERIFY(r.warnings.empty());
        // A file path of the set stands for its folder.
        QCOMPARE(importGenericCsv(dir.filePath("set/acc.csv").toStdString(), map).size(),
                 std::size_t(100));
        // A folder with a single-file mapping is an error.
        const std::string single = writeText(
            dir, "single.json",
            js("{'schema': 'pednav-mapping/1', "
               "'time': 't_s', 'columns': [{'column': 'x', 'channel': 'acc', 'axis': 'x'}, "
               "{'column': 'y', 'channel': 'acc', 'axis': 'y'}, {'column': 'z', 'channel': 'acc', "
               "'axis': 'z'}]}"));
        expectInputError([&] { importGenericCsv(folder, single); }, folder, 0);
        // A listed file that does not exist.
        std::filesystem::remove(dir.filePath("set/mag.csv").toStdString());
        expectInputError([&] { importGenericCsv(folder, map); }, "mag.csv", 0);
    }

    void genericBadMapping() {
        QTemporaryDir dir;
        const std::string data = writeText(dir, "d.csv", "t,x,y,z\n0,1,2,3\n1,1,2,3\n");
        const std::string cols =
            js("'columns': [{'column': 'x', 'channel': 'acc', 'axis': 'x'}, "
               "{'column': 'y', 'channel': 'acc', 'axis': 'y'}, {'column': 'z', 'channel': 'acc', "
               "'axis': 'z'}]");
        auto bad = [&](const std::string& name, const std::string& json, std::size_t line,
                       const std::string& what) {
            const std::string map = writeText(dir, name, json);
            const std::string msg =
                expectInputError([&] { importGenericCsv(data, map); }, map, line);
            if (msg.find(what) == std::string::npos)
                QTest::qFail(("'" + what + "' not in: " + msg).c_str(), __FILE__, __LINE__);
        };
        bad("syntax.json", "{\n\"schema\": \"pednav-mapping/1\",\n\"time\": ,\n}", 3,
            "invalid JSON");
        bad("schema.json", "{\"schema\": \"other/2\", \"time\": \"t\", " + cols + "}", 0, "schema");
        bad("key.json", "{\"schema\": \"pednav-mapping/1\", \"tim\": \"t\", " + cols + "}", 0,
            "unknown key 'tim'");
        bad("notime.json", "{\"schema\": \"pednav-mapping/1\", " + cols + "}", 0, "rate_hz");
        bad("unit.json",
            js("{'schema': 'pednav-mapping/1', 'time': 't', 'columns': [ "
               "{'column': 'x', 'channel': 'acc', 'axis': 'x', 'unit': 'furlong'}, "
               "{'column': 'y', 'channel': 'acc', 'axis': 'y'}, {'column': 'z', 'channel': 'acc', "
               "'axis': 'z'}]}"),
            0, "columns[0]: unknown acc unit 'furlong'");
        bad("noz.json",
            js("{'schema': 'pednav-mapping/1', 'time': 't', 'columns': [ "
               "{'column': 'x', 'channel': 'acc', 'axis': 'x'}, {'column': 'y', 'channel': 'acc', "
               "'axis': 'y'}]}"),
            0, "acc axis z is not mapped");
        bad("twice.json",
            js("{'schema': 'pednav-mapping/1', 'time': 't', 'columns': [ "
               "{'column': 'x', 'channel': 'acc', 'axis': 'x'}, {'column': 'y', 'channel': 'acc', "
               "'axis': 'x'}, "
               "{'column': 'z', 'channel': 'acc', 'axis': 'z'}]}"),
            0, "mapped twice");
        bad("channel.json",
            js("{'schema': 'pednav-mapping/1', 'time': 't', 'columns': [ "
               "{'column': 'x', 'channel': 'accel2', 'axis': 'x'}]}"),
            0, "unknown channel");
        bad("named.json",
            "{\"schema\": \"pednav-mapping/1\", \"header\": false, \"time\": 0, " + cols + "}", 0,
            "named but \"header\" is false");
        // A column the header does not have: the data file's header line.
        const std::string map =
            writeText(dir, "missing.json",
                      js("{'schema': 'pednav-mapping/1', "
                         "'time': 't', 'columns': [{'column': 'x', 'channel': 'acc', 'axis': 'x'}, "
                         "{'column': 'y', 'channel': 'acc', 'axis': 'y'}, {'column': 'w', "
                         "'channel': 'acc', 'axis': 'z'}]}"));
        QVERIFY(expectInputError([&] { importGenericCsv(data, map); }, data, 1).find("'w'") !=
                std::string::npos);
        expectInputError([&] { importGenericCsv(data, dir.filePath("nomap.json").toStdString()); },
                         "nomap.json", 0);
    }

    void genericBadData() {
        QTemporaryDir dir;
        const std::string map =
            writeText(dir, "m.json",
                      js("{'schema': 'pednav-mapping/1', "
                         "'time': 't', 'columns': [{'column': 'x', 'channel': 'acc', 'axis': 'x'}, "
                         "{'column': 'y', 'channel': 'acc', 'axis': 'y'}, {'column': 'z', "
                         "'channel': 'acc', 'axis': 'z'}]}"));
        const std::string data = writeText(dir, "d.csv",
                                           "\xEF\xBB\xBFt,x,y,z\r\n"
                                           "0,1,2,3\r\n"
                                           "1,1,two,3\r\n"  // 3: text
                                           "2,1,2,3\r\n"
                                           "3,1,2\r\n"       // 5: wrong column count
                                           "4,1,2,-inf\r\n"  // 6: Inf
                                           "5,1,2,3\r\n"
                                           "5,1,2,3\r\n"  // 8: not increasing
                                           "6,1,2,3\r\n"
                                           "7,1,2,3\r\n"
                                           "8,1,");  // 11: cut short
        Recording r = importGenericCsv(data, map);
        QCOMPARE(r.size(), std::size_t(5));
        QVERIFY(hasWarning(r, {"d.csv:3:", "text in a number field"}));
        QVERIFY(hasWarning(r, {"d.csv:5:", "wrong column count (expected 4)"}));
        QVERIFY(hasWarning(r, {"d.csv:6:", "NaN or Inf"}));
        QVERIFY(hasWarning(r, {"d.csv:8:", "non-increasing time"}));
        QVERIFY(hasWarning(r, {"d.csv:11:", "truncated last line"}));
        // A time that jumped ahead (a corrupted digit) goes, not the samples after it.
        const std::string jump = writeText(dir, "j.csv",
                                           "t,x,y,z\n0,1,2,3\n0.01,1,2,3\n0.02,1,2,3\n"
                                           "2e7,1,2,3\n"  // 5: jumped ahead
                                           "0.03,1,2,3\n0.04,1,2,3\n0.05,1,2,3\n");
        Recording rj = importGenericCsv(jump, map);
        QCOMPARE(rj.size(), std::size_t(6));
        QCOMPARE(rj.time_s.back(), 0.05);
        QVERIFY(hasWarning(rj, {"j.csv:6:", "jumped ahead"}));
        // The very first time jumped: the sample after it is refused, the next one tells.
        std::string firstText = "t,x,y,z\n2e7,1,2,3\n";
        for (int i = 0; i < 200; ++i) firstText += std::to_string(i * 0.01) + ",1,2,3\n";
        Recording rf = importGenericCsv(writeText(dir, "f.csv", firstText), map);
        QCOMPARE(rf.size(), std::size_t(199));
        QCOMPARE(rf.time_s.front(), 0.01);

        const std::string half = writeText(dir, "h.csv", "t,x,y,z\n0,1,2,3\n1,a,2,3\n2,1,2\n");
        expectInputError([&] { importGenericCsv(half, map); }, half, 3);
        const std::string empty = writeText(dir, "e.csv", "");
        expectInputError([&] { importGenericCsv(empty, map); }, empty, 0);
        const std::string header = writeText(dir, "o.csv", "t,x,y,z\n");
        expectInputError([&] { importGenericCsv(header, map); }, header, 1);
        const std::string comments = writeText(dir, "c.csv", "# nothing\n# here\n");
        expectInputError([&] { importGenericCsv(comments, map); }, comments, 2);
    }

    void dispatchThroughImportRecording() {
        QTemporaryDir dir;
        const std::string f = writeText(dir, "x_lb.txt", xsensText());
        ImportOptions opt;
        double last = -1;
        opt.progress = [&](double p) {
            last = p;
            return true;
        };
        Recording r = importRecording(f, opt);
        QCOMPARE(r.meta.sourceFormat, std::string("xsens"));
        QVERIFY(last > 0.99);
        // Cancelling from the progress callback stops the import.
        opt.progress = [](double) { return false; };
        QVERIFY_EXCEPTION_THROWN(importRecording(f, opt), ImportCancelled);
    }
};

QTEST_APPLESS_MAIN(TestImporters)
#include "test_importers.moc"
