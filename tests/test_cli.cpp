// pednav-cli end to end: exit codes, JSON output, convert round trip, simulate,
// and `info` on every folder and file of ../shared/data.
#include <QDirIterator>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>

#include <filesystem>
#include <fstream>

#include "test_support.hpp"

namespace {

struct Run {
    int exitCode = -1;
    bool crashed = false;
    QByteArray out, err;
};

Run cli(const QStringList& args, int timeoutMs = 120000) {
    QProcess p;
    p.start(QString::fromStdString(pednav::test::cliPath()), args);
    Run r;
    if (!p.waitForFinished(timeoutMs)) {
        p.kill();
        p.waitForFinished();
        r.crashed = true;
        return r;
    }
    r.crashed = p.exitStatus() != QProcess::NormalExit;
    r.exitCode = p.exitCode();
    r.out = p.readAllStandardOutput();
    r.err = p.readAllStandardError();
    return r;
}

QJsonObject json(const QByteArray& bytes) {
    QJsonParseError e;
    auto doc = QJsonDocument::fromJson(bytes, &e);
    if (e.error != QJsonParseError::NoError)
        qWarning() << "bad JSON:" << e.errorString() << bytes.left(400);
    return doc.object();
}

}  // namespace

class TestCli : public QObject {
    Q_OBJECT
  private slots:
    void usageErrors() {
        QCOMPARE(cli({}).exitCode, 1);
        QCOMPARE(cli({"frobnicate"}).exitCode, 1);
        QCOMPARE(cli({"info"}).exitCode, 1);
        QCOMPARE(cli({"info", "x", "--bogus"}).exitCode, 1);
        QCOMPARE(cli({"simulate", "no-such-scenario", "--out", "/tmp/x"}).exitCode, 1);
        QCOMPARE(cli({"simulate", "mixed", "--lean", "1.5", "--out", "/tmp/x"}).exitCode, 1);
        QCOMPARE(cli({"simulate", "mixed", "--lean", "0.5,2", "--out", "/tmp/x"}).exitCode, 1);
        QCOMPARE(cli({"simulate", "mixed", "--lean", "0.5,", "--out", "/tmp/x"}).exitCode, 1);
        QCOMPARE(cli({"simulate", "mixed", "--smoothing", "-1", "--out", "/tmp/x"}).exitCode, 1);
        QCOMPARE(cli({"--help"}).exitCode, 0);
    }
    void badInputIsExitTwoWithPlace() {
        QTemporaryDir dir;
        const QString f = dir.filePath("bad.csv");
        std::ofstream(f.toStdString())
            << "# pednav-recording: 1\ntime_s,acc_x[m/s^2],acc_y[m/s^2]\n";
        Run r = cli({"info", f});
        QVERIFY(!r.crashed);
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains("bad.csv:2:"), r.err.constData());
        r = cli({"info", dir.filePath("missing.csv")});
        QCOMPARE(r.exitCode, 2);
        QVERIFY(r.err.contains("missing.csv"));
        // binary garbage
        const QString g = dir.filePath("garbage.bin");
        std::ofstream gs(g.toStdString(), std::ios::binary);
        for (int i = 0; i < 100000; ++i) gs.put(char((i * 7919) & 0xff));
        gs.close();
        r = cli({"info", g});
        QVERIFY(!r.crashed);
        QCOMPARE(r.exitCode, 2);
        // a 2 GB file (sparse) is refused quickly with a message, no crash
        const QString huge = dir.filePath("huge.csv");
        {
            std::ofstream hs(huge.toStdString(), std::ios::binary);
            hs << "time_s,acc_x[g]";
        }
        std::filesystem::resize_file(huge.toStdString(), std::uintmax_t(2) << 30);
        r = cli({"info", huge});
        QVERIFY(!r.crashed);
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.contains("huge.csv"), r.err.constData());
    }
    void simulateLeaningWalker() {
        // --lean: the same steps and truth, another trunk attitude (and its metadata);
        // --smoothing: the same steps, a gentler speed-up.
        QTemporaryDir dir;
        for (const char* lean : {"0", "0.8"}) {
            const Run r = cli({"simulate", "backward", "--seed", "2", "--lean", lean, "--out",
                               dir.filePath(QString("l") + lean)});
            QVERIFY2(r.exitCode == 0, r.err.constData());
        }
        auto read = [&](const QString& f) {
            QFile file(dir.filePath(f));
            return file.open(QIODevice::ReadOnly) ? file.readAll() : QByteArray();
        };
        QCOMPARE(read("l0/truth_steps.csv"), read("l0.8/truth_steps.csv"));
        QVERIFY(!read("l0/truth_steps.csv").isEmpty());
        const QByteArray upright = read("l0/recording.csv"), leaning = read("l0.8/recording.csv");
        QVERIFY(upright != leaning);
        QVERIFY(!upright.contains("# acceleration_lean:"));
        QVERIFY2(leaning.contains("# acceleration_lean: 0.80"), leaning.left(600).constData());
        QVERIFY(!leaning.contains("# deceleration_lean:"));  // the same while slowing down
        const Run two = cli({"simulate", "backward", "--seed", "2", "--lean", "0.84,0.61", "--out",
                             dir.filePath("two")});
        QVERIFY2(two.exitCode == 0, two.err.constData());
        const QByteArray asym = read("two/recording.csv");
        QVERIFY(asym.contains("# acceleration_lean: 0.84") &&
                asym.contains("# deceleration_lean: 0.61"));
        // The default walker is that one, IPOL's lower back.
        const Run def =
            cli({"simulate", "backward", "--seed", "2", "--out", dir.filePath("default")});
        QVERIFY2(def.exitCode == 0, def.err.constData());
        QCOMPARE(read("default/recording.csv"), asym);
        const Run r = cli({"simulate", "backward", "--seed", "2", "--smoothing", "0.4", "--out",
                           dir.filePath("s")});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        // The same steps: a truth step's time is the minimum of the kinematic acceleration
        // near its double support, which the gentler speed-up moves by milliseconds.
        auto types = [&](const QString& f) {
            QStringList out;
            for (const QString& row : QString(read(f)).trimmed().split('\n'))
                out << row.section(',', 1);
            return out;
        };
        QCOMPARE(types("s/truth_steps.csv"), types("l0/truth_steps.csv"));
        QVERIFY(read("s/recording.csv").contains("# path_smoothing_s: 0.40"));
    }
    void wrongMountingIsSaid() {
        // process --mounting: a mounting the walk contradicts (the bundled walk is worn with
        // +x forward) is a warning on stderr and summary.json's mounting_check; the right
        // one, or auto, is silent.
        QTemporaryDir dir;
        const QString sample = QString::fromStdString(pednav::test::sourceDir()) +
                               "/samples/parking-loop/recording.csv";
        auto run = [&](const char* mounting) {
            const QString out = dir.filePath(mounting);
            const Run r = cli({"process", sample, "--out", out, "--mounting", mounting});
            QFile f(out + "/summary.json");
            const QJsonObject j = f.open(QIODevice::ReadOnly) ? json(f.readAll()) : QJsonObject();
            return std::make_pair(r, j);
        };
        for (const char* wrong : {"+y", "-x"}) {
            const auto [r, j] = run(wrong);
            QVERIFY2(r.exitCode == 0, r.err.constData());
            QVERIFY2(r.err.contains("frontal axis is nearest +x"), r.err.constData());
            QVERIFY(j["mounting_check"].toObject()["mismatch"].toBool());
            QCOMPARE(j["mounting_check"].toObject()["learnt_nearest"].toString(), QString("+x"));
        }
        const auto [right, jr] = run("+x");
        QVERIFY(!right.err.contains("frontal axis"));
        QVERIFY(!jr["mounting_check"].toObject()["mismatch"].toBool());
        QVERIFY(jr["mounting_check"].toObject()["angle_deg"].toDouble() < 10.0);
        const auto [autoRun, ja] = run("auto");
        QVERIFY(!autoRun.err.contains("frontal axis"));
        QVERIFY(!ja.contains("mounting_check"));  // nothing to check: the walk's axis is used
    }
    void aFootSensorOrAHandTurnedUnitIsSaid() {
        // process on IPOL 1-1's foot sensors (the file names say "_lf" / "_rf"): a warning on
        // stderr and in summary.json's recording_warnings; the lower-back unit is silent.
        PEDNAV_REQUIRE_SHARED_DATA(data);
        QTemporaryDir dir;
        const QString gait = QString::fromStdString(data) + "/ipol-lowerback-gait/GaitData/";
        for (const char* name : {"1-1_lf.txt", "1-1_rf.txt", "1-1_lb.txt"}) {
            const QString out = dir.filePath(name);
            const Run r = cli({"process", gait + name, "--out", out});
            QVERIFY2(r.exitCode == 0, r.err.constData());
            QFile f(out + "/summary.json");
            QVERIFY(f.open(QIODevice::ReadOnly));
            const QJsonObject j = json(f.readAll());
            const bool foot = QString(name).contains("_lb") == false;
            const QString where = QString(name).contains("_lf") ? "left foot" : "right foot";
            QCOMPARE(r.err.contains("expects a unit worn on the trunk"), foot);
            const QJsonArray w = j["recording_warnings"].toArray();
            QVERIFY(j["recording_warnings"].isArray());
            QCOMPARE(w.size(), foot ? 1 : 0);
            if (foot) {
                QVERIFY2(r.err.contains(where.toUtf8()), r.err.constData());
                QVERIFY(w[0].toString().contains(where));
            }
        }
        // A hand-turned magnetometer rotation (magcal-sunsided-set2): told.
        const QString sphere = QString::fromStdString(data) + "/magcal-sunsided-set2/full-sphere";
        const Run r = cli({"process", sphere, "--out", dir.filePath("sphere")});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        QVERIFY2(r.err.contains("turned by hand"), r.err.constData());
        QFile f(dir.filePath("sphere") + "/summary.json");
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QJsonArray w = json(f.readAll())["recording_warnings"].toArray();
        QCOMPARE(w.size(), 1);
        QVERIFY(w[0].toString().contains("turned by hand"));
    }
    void aWalkWithoutStillSecondsIsSaid() {
        // A simulated walk, and the same walk from its 5th second on (the unit already
        // walking when the recording starts): only the second has no still reference period,
        // and process says so (stderr, recording_warnings, heading.reference).
        QTemporaryDir dir;
        Run r = cli({"simulate", "mixed", "--seed", "3", "--out", dir.filePath("sim")});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        QFile in(dir.filePath("sim/recording.csv"));
        QVERIFY(in.open(QIODevice::ReadOnly));
        QFile cut(dir.filePath("walking.csv"));
        QVERIFY(cut.open(QIODevice::WriteOnly));
        bool header = true;
        int kept = 0;
        while (!in.atEnd()) {
            const QByteArray line = in.readLine();
            if (line.startsWith('#') || header) {
                header = line.startsWith('#');  // the column header follows the comments
                cut.write(line);
                continue;
            }
            if (line.left(line.indexOf(',')).toDouble() >= 5.0) {
                cut.write(line);
                ++kept;
            }
        }
        cut.close();
        QVERIFY(kept > 1000);
        for (const char* name : {"sim/recording.csv", "walking.csv"}) {
            const bool walking = QString(name) == "walking.csv";
            const QString out = dir.filePath(QString(name) + ".out");
            r = cli({"process", dir.filePath(name), "--out", out});
            QVERIFY2(r.exitCode == 0, r.err.constData());
            QCOMPARE(r.err.contains("no still second before the walk"), walking);
            QFile f(out + "/summary.json");
            QVERIFY(f.open(QIODevice::ReadOnly));
            const QJsonObject j = json(f.readAll());
            const QJsonObject ref = j["heading"].toObject()["reference"].toObject();
            QVERIFY(ref["ended"].toBool());
            QCOMPARE(ref["still"].toBool(), !walking);
            QCOMPARE(j["recording_warnings"].toArray().size(), walking ? 1 : 0);
            if (walking) {
                QVERIFY(ref["start_s"].toDouble() >= 10.0);  // after the 5 s search
                QCOMPARE(ref["gyro_bias_dps"].toDouble(), 0.0);
            } else {
                QCOMPARE(ref["start_s"].toDouble(), 0.0);  // the simulated stand
                QVERIFY(ref["end_s"].toDouble() > 2.0);
            }
        }
    }
    void simulateInfoConvert() {
        QTemporaryDir dir;
        Run r = cli({"simulate", "mixed", "--seed", "3", "--out", dir.filePath("sim")});
        QVERIFY2(r.exitCode == 0, r.err.constData());
        for (const char* f :
             {"recording.csv", "truth_steps.csv", "truth_track.csv", "truth_disturbances.csv"})
            QVERIFY2(QFileInfo::exists(dir.filePath("sim/") + f), f);
        r = cli({"info", dir.filePath("sim/recording.csv")});
        QCOMPARE(r.exitCode, 0);
        QJsonObject o = json(r.out);
        QCOMPARE(o["format"].toString(), QString("pednav"));
        QVERIFY(o["samples"].toInt() > 1000);
        QVERIFY(std::abs(o["rate_hz"].toDouble() - 100.0) < 0.5);
        QVERIFY(o["ground_truth"].toObject()["present"].toBool());
        QVERIFY(o["ground_truth"].toObject()["steps"].toInt() > 10);
        // truth_steps.csv has one row per truth step
        QFile steps(dir.filePath("sim/truth_steps.csv"));
        QVERIFY(steps.open(QIODevice::ReadOnly));
        int rows = QString(steps.readAll()).trimmed().split('\n').size() - 1;
        QCOMPARE(rows, o["ground_truth"].toObject()["steps"].toInt());
        // convert round trip keeps samples and truth
        r = cli({"convert", dir.filePath("sim/recording.csv"), dir.filePath("copy.csv")});
        QCOMPARE(r.exitCode, 0);
        QJsonObject o2 = json(cli({"info", dir.filePath("copy.csv")}).out);
        QCOMPARE(o2["samples"].toInt(), o["samples"].toInt());
        QCOMPARE(o2["ground_truth"].toObject()["steps"].toInt(),
                 o["ground_truth"].toObject()["steps"].toInt());
        // determinism: same seed, same bytes
        QVERIFY(cli({"simulate", "mixed", "--seed", "3", "--out", dir.filePath("sim2")}).exitCode ==
                0);
        QFile a(dir.filePath("sim/recording.csv")), b(dir.filePath("sim2/recording.csv"));
        QVERIFY(a.open(QIODevice::ReadOnly) && b.open(QIODevice::ReadOnly));
        QVERIFY(a.readAll() == b.readAll());
    }
    void samplesAreRegeneratedByTheirCommand() {
        // samples/README.md gives each sample's command; the files must match it byte for byte.
        struct S {
            const char* scenario;
            const char* seed;
            const char* rate;
        };
        const S samples[] = {
            {"parking-loop", "1", "50"}, {"mixed", "1", "100"}, {"calibration-circle", "1", "50"}};
        QTemporaryDir dir;
        const QString src = QString::fromStdString(pednav::test::sourceDir()) + "/samples/";
        for (const S& s : samples) {
            const QString out = dir.filePath(s.scenario);
            Run r = cli({"simulate", s.scenario, "--seed", s.seed, "--rate", s.rate, "--out", out});
            QVERIFY2(r.exitCode == 0, r.err.constData());
            for (const char* f : {"recording.csv", "truth_steps.csv", "truth_track.csv",
                                  "truth_disturbances.csv"}) {
                QFile a(out + "/" + f), b(src + s.scenario + "/" + f);
                QVERIFY2(a.open(QIODevice::ReadOnly) && b.open(QIODevice::ReadOnly),
                         qPrintable(b.fileName()));
                QVERIFY2(a.readAll() == b.readAll(),
                         qPrintable(QString("%1 differs from its command's output: regenerate it "
                                            "(samples/README.md)")
                                        .arg(b.fileName())));
            }
        }
    }
    void calibrateChoosesTheLevelling() {
        // pednav-cli calibrate (docs/cli.md): the bundled walked circle keeps the walk's one
        // tilt and is good; the levelling options are checked; the profile records it.
        QTemporaryDir dir;
        const QString sample =
            QString::fromStdString(pednav::test::sourceDir()) + "/samples/calibration-circle/";
        const QString profile = dir.filePath("unit.json");
        Run r = cli({"calibrate", sample + "recording.csv", "--model", "ellipse2d-rotated", "--out",
                     profile});
        QVERIFY2(!r.crashed && r.exitCode == 0, r.err.constData());
        QVERIFY2(r.err.contains("verdict good") && r.err.contains("levelling walk"),
                 r.err.constData());
        QFile f(profile);
        QVERIFY(f.open(QIODevice::ReadOnly));
        const QJsonObject p = json(f.readAll());
        QCOMPARE(p["levelling"].toString(), QString("walk"));
        QCOMPARE(p["verdict"].toString(), QString("good"));
        const QStringList base = {"calibrate", sample + "recording.csv",
                                  "--model",   "ellipse2d-rotated",
                                  "--out",     profile};
        QCOMPARE(cli(base + QStringList{"--levelling", "tilted"}).exitCode, 1);
        QCOMPARE(cli(base + QStringList{"--levelling", "walk", "--level-each-sample"}).exitCode, 1);
        QCOMPARE(cli(base + QStringList{"--each-sample-lowpass", "0"}).exitCode, 1);
        QCOMPARE(cli(base + QStringList{"--gravity-lowpass", "inf"}).exitCode, 1);
        // Asked for, each sample's own gravity: the walked circle comes out worse (and the
        // marginal result does not overwrite the good profile).
        Run e = cli(base + QStringList{"--levelling", "each-sample"});
        QVERIFY2(e.exitCode == 0 && !e.err.contains("calibrate: levelling"), e.err.constData());
        QVERIFY2(!e.err.contains("verdict good"), e.err.constData());
    }

    void calibrateAHandTurnedUnitWithoutOptions() {
        // magcal-sunsided-set2 (EUPL-1.2): two turns by hand, the folder given as it is.
        PEDNAV_REQUIRE_SHARED_DATA(data);
        QTemporaryDir dir;
        const QString folder =
            QString::fromStdString(data) + "/magcal-sunsided-set2/rotate-ccw-around-z-pointing-up";
        Run r = cli({"calibrate", folder, "--model", "ellipse2d", "--out", dir.filePath("p.json")});
        QVERIFY2(!r.crashed && r.exitCode == 0, r.err.constData());
        QVERIFY2(r.err.contains("verdict good") && r.err.contains("levelling each-sample"),
                 r.err.constData());
    }

    void infoOnEverySharedRecording() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const QString root = QString::fromStdString(data);
        const QString mapping = QString::fromStdString(pednav::test::sourceDir()) +
                                "/samples/mappings/sunsided-set2.json";
        QStringList inputs;
        for (const char* d :
             {"oxford-step-counter/optimisation/data/Pixel_Jamie_Hard_NeckPouch_1",
              "oxford-step-counter/optimisation/data/Samsung_Carmelo_Hard_NeckPouch_1"})
            inputs << root + "/" + d;
        QDirIterator v(root + "/oxford-step-counter/validation", {"*.csv"});
        while (v.hasNext()) inputs << v.next();
        QDirIterator g(root + "/ipol-lowerback-gait/GaitData",
                       {"*_lb.txt", "*_lf.txt", "*_rf.txt"});
        while (g.hasNext()) inputs << g.next();
        QVERIFY(inputs.size() >= 25);
        for (const QString& in : inputs) {
            Run r = cli({"info", in});
            QVERIFY2(!r.crashed && r.exitCode == 0, qPrintable(in + ": " + r.err));
            QJsonObject o = json(r.out);
            QVERIFY2(o["samples"].toInt() > 1000, qPrintable(in));
            QVERIFY2(o["ground_truth"].toObject()["steps"].toInt() > 20, qPrintable(in));
            // Worn units have nothing to say; IPOL's foot sensors (the _lf / _rf files) do.
            const bool foot = in.endsWith("_lf.txt") || in.endsWith("_rf.txt");
            QVERIFY2(o["recording_warnings"].isArray(), qPrintable(in));
            QCOMPARE(o["recording_warnings"].toArray().size(), foot ? 1 : 0);
        }
        QDirIterator m(root + "/magcal-sunsided-set2", QDir::Dirs | QDir::NoDotAndDotDot);
        int sets = 0;
        while (m.hasNext()) {
            QString folder = m.next();
            Run r = cli({"info", folder, "--mapping", mapping});
            QVERIFY2(!r.crashed && r.exitCode == 0, qPrintable(folder + ": " + r.err));
            QJsonObject o = json(r.out);
            QCOMPARE(o["channels"].toArray().size(), 3);
            // Recognised without the mapping (its built-in copy).
            Run a = cli({"info", folder});
            QVERIFY2(!a.crashed && a.exitCode == 0, qPrintable(folder + ": " + a.err));
            QJsonObject ao = json(a.out);
            QCOMPARE(ao["format"].toString(), QString("sunsided-folder"));
            QCOMPARE(ao["samples"].toInt(), o["samples"].toInt());
            QCOMPARE(ao["channels"].toArray().size(), 3);
            ++sets;
        }
        QCOMPARE(sets, 6);
    }
};

QTEST_GUILESS_MAIN(TestCli)
#include "test_cli.moc"
