// Tools ▸ Calibrate compass, offscreen: reachable from the main window, fed by
// the open recording, saves a profile that process can apply, and refuses to
// put a bad calibration over a good one unless forced.
#include <QComboBox>
#include <QLabel>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>

#include "calibration_dialog.hpp"
#include "main_window.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/widgets/calibration_view.hpp"
#include "pednav/widgets/settings_panel.hpp"
#include "test_support.hpp"

using namespace pednav;

class TestCalibrationDialog : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_calibration_dialog");
        QStandardPaths::setTestModeEnabled(true);  // not the user's settings
        QSettings().clear();
    }
    void calibrateFromTheMainWindow() {
        const QString sample =
            QString::fromStdString(test::sourceDir()) + "/samples/calibration-circle/recording.csv";
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(sample));
        app::CalibrationDialog* dlg = w.openCalibration(false);
        QVERIFY(dlg != nullptr);
        const auto& r = dlg->view()->result();
        QVERIFY(r.valid);
        QCOMPARE(r.verdict, calibration::Verdict::Good);
        QVERIFY(r.coveragePct >= 90.0);
        QVERIFY(!dlg->view()->verdictLabel()->text().isEmpty());
        // The dialog refits once over the whole recording: the same result as
        // calibrateRecording (`pednav-cli calibrate`) for the same settings, the levelling
        // chosen alike (Levelling::Auto, the default of both).
        {
            calibration::CalibrationSettings asCli = dlg->view()->calibrator().settings();
            asCli.levelling = calibration::CalibrationSettings{}.levelling;
            QCOMPARE(asCli.levelling, calibration::Levelling::Auto);
            const calibration::CalibrationResult batch =
                calibration::calibrateRecording(*w.recording(), asCli);
            QCOMPARE(r.levelling, batch.levelling);
            QCOMPARE(r.verdict, batch.verdict);
            QCOMPARE(r.samples, batch.samples);
            QCOMPARE(r.inliers, batch.inliers);
            QCOMPARE(r.residualPct, batch.residualPct);
            QCOMPARE(r.coveragePct, batch.coveragePct);
            QCOMPARE(r.fieldNorm, batch.fieldNorm);
            QVERIFY((r.fit.offset - batch.fit.offset).norm() == 0.0);
            QVERIFY((r.fit.matrix - batch.fit.matrix).norm() == 0.0);
            QCOMPARE(r.reasons.size(), batch.reasons.size());
        }

        QTemporaryDir dir;
        const QString good = dir.filePath("unit.json");
        QSignalSpy saved(dlg, &app::CalibrationDialog::profileSaved);
        QString msg;
        QVERIFY2(dlg->saveTo(good, false, &msg), qPrintable(msg));
        QCOMPARE(saved.count(), 1);
        const calibration::Profile p = calibration::loadProfile(good.toStdString());
        QCOMPARE(p.verdict, calibration::Verdict::Good);
        QVERIFY(p.stepK && *p.stepK > 0.2 && *p.stepK < 0.6);  // from the walk's truth length
        QCOMPARE(QString::fromStdString(p.mounting), QString("+x"));
        // The main window now processes with the profile.
        QCOMPARE(w.settingsPanel()->profilePath(), good);
        {
            // The profile's field correction wins over the simulator's hints,
            // and its walk calibration applies as `pednav-cli process --calibration`.
            QString status;
            const PipelineSettings s = w.currentSettings(&status);
            QVERIFY(s.calibrationFromProfile);
            const PipelineSettings e = effectiveSettings(*w.recording(), s);
            QVERIFY((e.heading.magOffset - p.offset).norm() < 1e-12);
            QVERIFY((e.heading.magMatrix - p.matrix).norm() < 1e-12);
            QCOMPARE(e.steps.lengthK, *p.stepK);
            if (p.stepKBackward)
                QCOMPARE(e.steps.backwardLengthFactor, *p.stepKBackward / *p.stepK);
            if (p.stepKLateral) QCOMPARE(e.steps.lateralLengthFactor, *p.stepKLateral / *p.stepK);
            // "auto" mounting: the profile's frontal axis.
            w.settingsPanel()->mountingBox()->setCurrentIndex(1);
            const PipelineSettings a = w.currentSettings();
            QVERIFY(!a.mountingFromRecording);
            QCOMPARE(a.steps.mounting, Mounting::PlusX);
            w.settingsPanel()->mountingBox()->setCurrentIndex(0);
        }
        {
            // A profile in another unit is refused: nothing of it is applied.
            calibration::Profile other = p;
            other.unit = "xsens_norm";
            const QString otherPath = dir.filePath("other_unit.json");
            calibration::saveProfile(other, otherPath.toStdString(), true);
            w.settingsPanel()->setProfilePath(otherPath);
            QString status;
            const PipelineSettings s = w.currentSettings(&status);
            QVERIFY2(status.contains("unit xsens_norm does not match the recording's uT"),
                     qPrintable(status));
            QVERIFY(!s.calibrationFromProfile);
            QVERIFY(s.heading.magOffset.norm() == 0.0);
            QCOMPARE(s.steps.lengthK, 0.0);
            w.settingsPanel()->setProfilePath(good);
        }

        // A bad calibration (ellipsoid from a flat circle: ill-conditioned) is
        // not written over the good profile unless forced.
        dlg->modelBox()->setCurrentIndex(dlg->modelBox()->findText("ellipsoid"));
        if (dlg->view()->result().verdict == calibration::Verdict::Bad) {
            QVERIFY(!dlg->saveTo(good, false, &msg));
            QVERIFY(msg.contains("not written"));
            QCOMPARE(calibration::loadProfile(good.toStdString()).verdict,
                     calibration::Verdict::Good);
            QVERIFY(dlg->saveTo(good, true, &msg));
            QCOMPARE(calibration::loadProfile(good.toStdString()).verdict,
                     calibration::Verdict::Bad);
        } else {
            QFAIL("an ellipsoid from a level circle should be judged bad");
        }
        dlg->close();
    }
    void liveWalkKeepsTheUnitRateWithASlowMagnetometer() {
        // A 100 Hz unit whose magnetometer sends every 4th frame: the compass fit gets the
        // frames with a field, the walk kept for the step calibration every frame (the
        // field held within 0.5 s, as the recorder and the live processing do).
        const auto walk = sim::simulate(sim::scenario("calibration-circle", 1));
        std::vector<LinkSample> all = linkSamplesOf(walk.recording);
        QVector<LinkSample> batch;
        for (std::size_t i = 0; i < all.size(); ++i) {
            LinkSample s = all[i];
            if (i % 4)
                for (int k = int(kMagX); k <= int(kMagZ); ++k) s.values[std::size_t(k)] = NAN;
            batch.push_back(s);
        }
        app::CalibrationDialog dlg;
        dlg.addLiveSamples(batch);
        const Recording& rec = dlg.liveRecording();
        QCOMPARE(rec.size(), all.size());
        const Channel* mag = rec.find(ChannelKind::MagneticField);
        QVERIFY(mag);
        for (std::size_t i = 0; i < rec.size(); ++i)  // the last field, not a new one
            QCOMPARE(mag->axes[0][i], all[i - i % 4].values[kMagX]);
    }
    void noMagnetometerNoDialog() {
        QTemporaryDir dir;
        Recording rec;
        for (int i = 0; i < 300; ++i) rec.time_s.push_back(i * 0.01);
        auto& acc = rec.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        for (int i = 0; i < 300; ++i) acc.axes[2][i] = 9.81;
        const std::string path = dir.filePath("acc_only.csv").toStdString();
        writeNative(rec, path);
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        QTimer::singleShot(200, [] {
            for (QWidget* top : QApplication::topLevelWidgets())
                if (top->inherits("QMessageBox")) top->close();
        });
        QVERIFY(w.openCalibration(false) == nullptr);
    }
};

QTEST_MAIN(TestCalibrationDialog)
#include "test_calibration_dialog.moc"
