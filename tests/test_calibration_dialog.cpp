// Tools ▸ Calibrate compass, offscreen: reachable from the main window, fed by
// the open recording, saves a profile that process can apply, and refuses to
// put a bad calibration over a good one unless forced.
#include <QComboBox>
#include <QLabel>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include "calibration_dialog.hpp"
#include "main_window.hpp"
#include "pednav/calibration/profile.hpp"
#include "pednav/core/import.hpp"
#include "pednav/widgets/settings_panel.hpp"
#include "pednav/widgets/calibration_view.hpp"
#include "test_support.hpp"

using namespace pednav;

class TestCalibrationDialog : public QObject {
    Q_OBJECT
private slots:
    void initTestCase() {
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_calibration_dialog");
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
