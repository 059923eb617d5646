// The importers on the real recordings in ../shared/data (see its README.md for sources and
// licences): Oxford step counter data set (CC BY 4.0), IPOL lower-back gait data set
// (Voisard et al., IPOL 2023, AGPL-3.0), sunsided/sensor-fusion data set 2 (EUPL-1.2).
#include <QtTest>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "pednav/core/import.hpp"
#include "test_support.hpp"

using namespace pednav;
namespace fs = std::filesystem;

namespace {

double maxGap(const Recording& r) {
    double g = 0;
    for (std::size_t i = 1; i < r.size(); ++i) g = std::max(g, r.time_s[i] - r.time_s[i - 1]);
    return g;
}

std::string extra(const Recording& r, const std::string& key) {
    for (const auto& [k, v] : r.meta.extra)
        if (k == key) return v;
    return {};
}

/// Mean of |v| over samples [from, to) of a 3-axis channel.
double meanNorm(const Channel& c, std::size_t from, std::size_t to) {
    double s = 0;
    for (std::size_t i = from; i < to; ++i)
        s += std::sqrt(c.axes[0][i] * c.axes[0][i] + c.axes[1][i] * c.axes[1][i] +
                       c.axes[2][i] * c.axes[2][i]);
    return s / double(to - from);
}

/// Heel strikes in an IPOL json, counted independently of the importer: the [a, b] pairs.
std::size_t countPairs(const std::string& jsonFile) {
    std::ifstream in(jsonFile);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    static const std::regex pair(R"(\[\s*\d+(\.\d*)?\s*,\s*\d+(\.\d*)?\s*\])");
    std::size_t n =
        std::distance(std::sregex_iterator(text.begin(), text.end(), pair), std::sregex_iterator());
    return n - 2;  // TrialBoundaries and UTurnBoundaries are pairs too
}

}  // namespace

class TestImportersReal : public QObject {
    Q_OBJECT

  private slots:
    // Oxford step counter data set (CC BY 4.0), optimisation folders.
    void oxfordOptimisationFolders() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string base = data + "/oxford-step-counter/optimisation/data/";
        Recording p = importRecording(base + "Pixel_Jamie_Hard_NeckPouch_1");
        QCOMPARE(p.meta.sourceFormat, std::string("oxford-folder"));
        QCOMPARE(p.size(), std::size_t(53811));
        QCOMPARE(p.truth.steps.size(), std::size_t(248));
        QCOMPARE(p.meta.device, std::string("BMI160 accelerometer"));
        QVERIFY(std::abs(p.duration_s() - 132.84) < 0.01);
        QVERIFY(p.meanRate_hz() > 400 && p.meanRate_hz() < 410);  // about 405 Hz
        QVERIFY(p.time_s.front() > 1.0e6);                        // source clock kept
        QVERIFY(p.truth.steps.front().time_s >= p.time_s.front());
        QVERIFY(p.truth.steps.back().time_s <= p.time_s.back());
        QVERIFY(p.warnings.empty());
        const Channel* acc = p.find(ChannelKind::Acceleration);
        const double g = meanNorm(*acc, 0, acc->size());
        QVERIFY2(g > 9.3 && g < 10.6, std::to_string(g).c_str());

        Recording s = importOxfordFolder(base + "Samsung_Carmelo_Hard_NeckPouch_1");
        QCOMPARE(s.size(), std::size_t(33993));
        QCOMPARE(s.truth.steps.size(), std::size_t(282));
        QCOMPARE(s.meta.device, std::string("MPU6500 Acceleration Sensor"));
        QVERIFY(s.meanRate_hz() > 220 && s.meanRate_hz() < 228);  // about 224 Hz
        QVERIFY(std::abs(s.duration_s() - 151.95) < 0.01);
        // About 1.9 steps/s while walking.
        const double cadence = double(s.truth.steps.size()) /
                               (s.truth.steps.back().time_s - s.truth.steps.front().time_s);
        QVERIFY2(cadence > 1.5 && cadence < 2.3, std::to_string(cadence).c_str());
    }

    // Oxford step counter data set (CC BY 4.0), validation files.
    void oxfordValidationFiles() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string base = data + "/oxford-step-counter/validation/";
        Recording n = importRecording(base + "user1_neckpouch_1506422851785.csv");
        QCOMPARE(n.meta.sourceFormat, std::string("oxford-validation"));
        QCOMPARE(n.size(), std::size_t(19963));  // 19965 rows, 2 repeated timestamps dropped
        QCOMPARE(n.truth.steps.size(), std::size_t(346));
        QCOMPARE(n.truth.references.size(), std::size_t(1));  // phone_hw is always 0 for user1
        QCOMPARE(n.truth.references[0].name, std::string("oxford_algo"));
        QCOMPARE(n.truth.references[0].times_s.size(), std::size_t(344));
        QCOMPARE(n.warnings.size(), std::size_t(1));
        QVERIFY(n.warnings[0].find("non-increasing") != std::string::npos);
        QVERIFY(std::abs(n.duration_s() - 200.0) < 0.1);
        QVERIFY(n.meanRate_hz() > 99 && n.meanRate_hz() < 101);
        QVERIFY2(maxGap(n) > 0.2, std::to_string(maxGap(n)).c_str());  // gaps of about 220 ms

        Recording a = importOxfordValidation(base + "user1_armband_1506423438471.csv");
        QCOMPARE(a.size(), std::size_t(19296));
        QCOMPARE(a.truth.steps.size(), std::size_t(335));
        QCOMPARE(a.truth.references[0].times_s.size(), std::size_t(316));
        QCOMPARE(extra(a, "placement"), std::string("armband"));
        QVERIFY(std::abs(a.duration_s() - 193.14) < 0.01);
        QVERIFY(maxGap(a) > 0.2);
    }

    // IPOL lower-back gait data set (Voisard et al., IPOL 2023, AGPL-3.0).
    void ipolAllSubjects() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string base = data + "/ipol-lowerback-gait/GaitData/";
        std::size_t files = 0, withGaps = 0;
        for (int subject = 1; subject <= 19; ++subject) {
            const std::string stem = base + std::to_string(subject) + "-1";
            Recording r = importRecording(stem + "_lb.txt");
            const std::string id = std::to_string(subject) + "-1";
            QCOMPARE(r.meta.sourceFormat, std::string("xsens"));
            QCOMPARE(r.meta.nominalRate_hz, 100.0);
            QVERIFY2(r.truth.steps.size() == countPairs(stem + ".json"), id.c_str());
            QVERIFY2(r.truth.steps.size() >= 27 && r.truth.steps.size() <= 45, id.c_str());
            QVERIFY(std::is_sorted(
                r.truth.steps.begin(), r.truth.steps.end(),
                [](const TruthStep& x, const TruthStep& y) { return x.time_s < y.time_s; }));
            QCOMPARE(r.truth.trials.size(), std::size_t(1));
            QCOMPARE(r.truth.turns.size(), std::size_t(1));
            const auto& trial = r.truth.trials[0];
            const auto& turn = r.truth.turns[0];
            QVERIFY2(r.time_s.front() <= trial.start_s && trial.end_s <= r.time_s.back(),
                     id.c_str());
            QVERIFY2(trial.start_s < turn.start_s && turn.end_s < trial.end_s, id.c_str());
            // Heel strikes start with the trial; in 4-1, 7-1, 16-1 and 18-1 some come after
            // the stated trial end, but all lie within the recording.
            QVERIFY(r.truth.steps.front().time_s >= trial.start_s - 1e-9);
            QVERIFY2(r.truth.steps.back().time_s <= r.time_s.back(), id.c_str());
            QVERIFY(r.has(ChannelKind::AngularRate) && r.has(ChannelKind::MagneticField));
            QCOMPARE(r.find(ChannelKind::MagneticField)->unit, std::string("xsens_norm"));
            // Standing still first: gravity mostly along +X, field norm about 0.85 (not µT).
            const Channel* acc = r.find(ChannelKind::Acceleration);
            double ax = 0;
            for (std::size_t i = 0; i < 100; ++i) ax += acc->axes[0][i] / 100;
            QVERIFY2(ax > 6.0, (id + " acc x at rest " + std::to_string(ax)).c_str());
            const double g = meanNorm(*acc, 0, 100);
            QVERIFY2(std::abs(g - 9.81) < 0.5, id.c_str());
            const double m = meanNorm(*r.find(ChannelKind::MagneticField), 0, 100);
            QVERIFY2(m > 0.6 && m < 1.1, (id + " |m| " + std::to_string(m)).c_str());
            withGaps += maxGap(r) > 0.015;
            ++files;
        }
        QCOMPARE(files, std::size_t(19));
        QVERIFY2(withGaps >= 12, std::to_string(withGaps).c_str());  // dropped packets are common
    }

    void ipolTrialOneDetails() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string base = data + "/ipol-lowerback-gait/GaitData/";
        Recording r = importXsens(base + "1-1_lb.txt");
        QCOMPARE(r.size(), std::size_t(2913));
        QCOMPARE(r.truth.steps.size(), std::size_t(35));
        QCOMPARE(extra(r, "packet_gaps"), std::string("82"));
        QVERIFY(std::abs(r.time_s.back() - 30.36) < 1e-9);  // PacketCounter 3036 / 100 Hz
        QVERIFY(r.meta.subjectHeight_m && std::abs(*r.meta.subjectHeight_m - 1.75) < 1e-9);
        QVERIFY(std::abs(r.truth.trials[0].start_s - 4.59) < 1e-9);
        QVERIFY(std::abs(r.truth.turns[0].end_s - 14.74) < 1e-9);
        // Height is NaN for subject 10: no height, no failure.
        QVERIFY(!importXsens(base + "10-1_lb.txt").meta.subjectHeight_m);
        // The repeated PacketCounter 308 in 11-1 is dropped with a warning.
        Recording r11 = importXsens(base + "11-1_lb.txt");
        QCOMPARE(r11.size(), std::size_t(2414));
        QCOMPARE(r11.warnings.size(), std::size_t(1));
        // The foot sensors of trial 1-1 share the truth file.
        for (const char* foot : {"1-1_lf.txt", "1-1_rf.txt"}) {
            Recording f = importXsens(base + foot);
            QCOMPARE(f.truth.steps.size(), std::size_t(35));
            QCOMPARE(f.size(), std::size_t(2913));
        }
    }

    // sunsided/sensor-fusion data set 2 (EUPL-1.2) through samples/mappings/sunsided-set2.json.
    void sunsidedAllFolders() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string map = test::sourceDir() + "/samples/mappings/sunsided-set2.json";
        const std::string base = data + "/magcal-sunsided-set2/";
        std::size_t folders = 0;
        for (const auto& entry : fs::directory_iterator(base)) {
            if (!entry.is_directory()) continue;
            const std::string name = entry.path().filename().string();
            ImportOptions opt;
            opt.mappingPath = map;
            Recording r = importRecording(entry.path().string(), opt);
            QCOMPARE(r.meta.sourceFormat, std::string("generic-csv"));
            QVERIFY(r.has(ChannelKind::AngularRate) && r.has(ChannelKind::MagneticField));
            QCOMPARE(r.find(ChannelKind::MagneticField)->unit, std::string("uT"));
            QVERIFY2(r.meanRate_hz() > 97 && r.meanRate_hz() < 101, name.c_str());
            QVERIFY2(std::stod(extra(r, "gyro_rate_hz")) > 97, name.c_str());
            const double magRate = std::stod(extra(r, "mag_rate_hz"));
            QVERIFY2(magRate > 74 && magRate < 80, (name + " " + std::to_string(magRate)).c_str());
            QVERIFY2(r.warnings.empty(), name.c_str());
            const Channel* mag = r.find(ChannelKind::MagneticField);
            const double m = meanNorm(*mag, 0, mag->size());
            QVERIFY2(m > 38 && m < 70, (name + " |m| " + std::to_string(m)).c_str());
            // Without the mapping the folder is recognised and read the same way.
            const Recording a = importRecording(entry.path().string());
            QCOMPARE(a.meta.sourceFormat, std::string("sunsided-folder"));
            QCOMPARE(a.time_s, r.time_s);
            QCOMPARE(a.channels.size(), r.channels.size());
            for (std::size_t c = 0; c < r.channels.size(); ++c)
                QVERIFY2(a.channels[c].kind == r.channels[c].kind &&
                             a.channels[c].axes == r.channels[c].axes,
                         name.c_str());
            ++folders;
        }
        QCOMPARE(folders, std::size_t(6));
    }

    void sunsidedUnmovedAndZRotation() {
        PEDNAV_REQUIRE_SHARED_DATA(data);
        const std::string map = test::sourceDir() + "/samples/mappings/sunsided-set2.json";
        const std::string base = data + "/magcal-sunsided-set2/";
        Recording r = importGenericCsv(base + "unmoved-with-x-pointing-forward", map);
        QCOMPARE(r.size(), std::size_t(12243));
        QCOMPARE(extra(r, "mag_samples"), std::string("9486"));
        QVERIFY(std::abs(r.duration_s() - 123.19) < 0.01);
        const Channel* mag = r.find(ChannelKind::MagneticField);
        const Channel* acc = r.find(ChannelKind::Acceleration);
        const Channel* gyr = r.find(ChannelKind::AngularRate);
        const double m = meanNorm(*mag, 0, r.size());
        QVERIFY2(std::abs(m - 40.0) < 1.5, std::to_string(m).c_str());  // 0.40 G at rest
        const double g = meanNorm(*acc, 0, r.size());
        // Specific force points up: the mapping flips the source's gravity sign (z up here).
        double az = 0;
        for (std::size_t i = 0; i < r.size(); ++i) az += acc->axes[2][i] / double(r.size());
        QVERIFY2(az > 9.0, std::to_string(az).c_str());
        QVERIFY2(std::abs(g - 1.03 * 9.80665) < 0.3, std::to_string(g).c_str());
        double bx = 0, bz = 0;
        for (std::size_t i = 0; i < r.size(); ++i) {
            bx += gyr->axes[0][i] / double(r.size());
            bz += gyr->axes[2][i] / double(r.size());
        }
        const double degPerRad = 180.0 / M_PI;
        // The source's X gyro is flipped (its README); the mapping turns it
        // into PedNav's right-handed convention, so its +4.5 °/s bias reads -4.5.
        QVERIFY2(std::abs(bx * degPerRad + 4.5) < 0.3, std::to_string(bx * degPerRad).c_str());
        QVERIFY2(std::abs(bz * degPerRad - 1.1) < 0.3, std::to_string(bz * degPerRad).c_str());

        // Two full turns about the vertical: the bias-corrected gyro z integrates to ~720°.
        Recording z = importGenericCsv(base + "rotate-ccw-around-z-pointing-up", map);
        const Channel* gz = z.find(ChannelKind::AngularRate);
        double angle = 0;
        for (std::size_t i = 1; i < z.size(); ++i)
            angle += (gz->axes[2][i] - bz) * (z.time_s[i] - z.time_s[i - 1]);
        angle *= degPerRad;
        QVERIFY2(std::abs(std::abs(angle) - 720.0) < 40.0, std::to_string(angle).c_str());
    }
};

QTEST_APPLESS_MAIN(TestImportersReal)
#include "test_importers_real.moc"
