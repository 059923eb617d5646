// The connect dialog of the live link, offscreen (issue 7, docs/protocol.md §Connect dialog):
// values remembered in QSettings and restored, validation on OK (the dialog stays open with a
// message), the configuration builds the decoder it describes.
#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QGroupBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSettings>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <fstream>
#include <functional>

#include "connect_dialog.hpp"
#include "pednav/core/protocol.hpp"
#include "test_support.hpp"

using namespace pednav;
using app::ConnectDialog;
using app::LinkConfig;

namespace {

QString writeMapping(const QTemporaryDir& dir) {
    const QString path = dir.filePath("live.json");
    std::ofstream(path.toStdString()) << R"({"schema": "pednav-mapping/1", "delimiter": ",",
      "header": true, "time": {"column": "t_ms", "unit": "ms"},
      "columns": [
        {"column": "ax", "channel": "acc", "axis": "x", "unit": "g"},
        {"column": "ay", "channel": "acc", "axis": "y", "unit": "g"},
        {"column": "az", "channel": "acc", "axis": "z", "unit": "g"}]})";
    return path;
}

/// Clicks OK (Connect) as a user would.
void clickOk(ConnectDialog& dlg) {
    QTest::mouseClick(dlg.buttonBox()->button(QDialogButtonBox::Ok), Qt::LeftButton);
}

std::vector<LinkSample> decode(const ProtocolOptions& o, const std::string& bytes) {
    auto d = makeDecoder(o);
    std::vector<LinkSample> out;
    d->feed(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), 0.0, out);
    return out;
}

}  // namespace

class TestConnectDialog : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QVERIFY(settingsDir_.isValid());
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_connect_dialog");
        QStandardPaths::setTestModeEnabled(true);  // not the user's settings
        QSettings::setPath(QSettings::NativeFormat, QSettings::UserScope, settingsDir_.path());
        QSettings::setPath(QSettings::IniFormat, QSettings::UserScope, settingsDir_.path());
        QVERIFY2(QSettings().fileName().startsWith(settingsDir_.path()),
                 qPrintable(QSettings().fileName()));
    }
    void init() { QSettings().clear(); }

    void defaultsWithoutSettings() {
        ConnectDialog dlg;
        const LinkConfig c = dlg.config();
        QCOMPARE(c.baud, 115200);
        QCOMPARE(c.protocol.name, std::string("pns-ascii"));
        QCOMPARE(c.rawLog, false);
        const RawScales d;
        QCOMPARE(c.protocol.raw.acc, d.acc);  // exact: the text reads back to the same double
        QCOMPARE(c.protocol.raw.gyro, d.gyro);
        QCOMPARE(c.protocol.raw.mag, d.mag);
        QCOMPARE(c.protocol.raw.rate_hz, d.rate_hz);
        QCOMPARE(dlg.protocolBox()->count(), int(protocolNames().size()));
        QVERIFY(!dlg.mappingEdit()->isEnabled());  // pns-ascii: no mapping, no raw scales
        QVERIFY(!dlg.browseButton()->isEnabled());
        QVERIFY(!dlg.rawGroup()->isEnabled());
        QVERIFY(dlg.baudBox()->isEditable());
        QVERIFY(dlg.portBox()->isEditable());
        QVERIFY(dlg.baudBox()->findText("921600") >= 0);
        QVERIFY(!dlg.rawAccEdit()->toolTip().isEmpty());
        QVERIFY(dlg.rawAccEdit()->toolTip().contains("m/s²"));
        QVERIFY(dlg.rawGyroEdit()->toolTip().contains("rad/s"));
        QVERIFY(dlg.rawMagEdit()->toolTip().contains("µT"));
        QVERIFY(dlg.rawRateEdit()->toolTip().contains("Hz"));

        dlg.protocolBox()->setCurrentText("csv");
        QVERIFY(dlg.mappingEdit()->isEnabled());
        QVERIFY(dlg.browseButton()->isEnabled());
        QVERIFY(!dlg.rawGroup()->isEnabled());
        dlg.protocolBox()->setCurrentText("raw");
        QVERIFY(!dlg.mappingEdit()->isEnabled());
        QVERIFY(dlg.rawGroup()->isEnabled());
    }

    void valuesAreRememberedAndRestored() {
        {
            ConnectDialog dlg;
            dlg.show();
            // Typed by hand, as a user would for a pseudo-terminal.
            dlg.portBox()->setEditText("/dev/pts/3");
            dlg.baudBox()->setEditText("921600");
            dlg.protocolBox()->setCurrentText("raw");
            dlg.rawAccEdit()->setText("0.0023");
            dlg.rawGyroEdit()->setText("0.00106526443603");
            dlg.rawMagEdit()->setText("0.15");
            dlg.rawRateEdit()->setText("104.5");
            dlg.rawLogBox()->setChecked(true);
            clickOk(dlg);
            QCOMPARE(dlg.result(), int(QDialog::Accepted));
            QVERIFY2(dlg.errorLabel()->text().isEmpty(), qPrintable(dlg.errorLabel()->text()));
        }
        {
            QSettings st;
            st.beginGroup("link");
            QCOMPARE(st.value("port").toString(), QString("/dev/pts/3"));
            QCOMPARE(st.value("protocol").toString(), QString("raw"));
        }
        {
            ConnectDialog dlg;  // a new dialog restores them
            const LinkConfig c = dlg.config();
            QCOMPARE(c.port, QString("/dev/pts/3"));
            QCOMPARE(dlg.portBox()->currentText(), QString("/dev/pts/3"));
            QCOMPARE(c.baud, 921600);
            QCOMPARE(c.protocol.name, std::string("raw"));
            QCOMPARE(c.protocol.raw.acc, 0.0023);
            QCOMPARE(c.protocol.raw.gyro, 0.00106526443603);
            QCOMPARE(c.protocol.raw.mag, 0.15);
            QCOMPARE(c.protocol.raw.rate_hz, 104.5);
            QCOMPARE(c.rawLog, true);
            QVERIFY(dlg.rawGroup()->isEnabled());
        }

        // setConfig → OK → loadSettings: the csv mapping too, and full double precision.
        QTemporaryDir dir;
        LinkConfig want;
        want.port = "/dev/ttyUSB7";
        want.baud = 57600;
        want.protocol.name = "csv";
        want.protocol.mappingFile = writeMapping(dir).toStdString();
        want.protocol.raw.acc = 1.0 / 3.0;  // not shown for csv, remembered all the same
        want.rawLog = false;
        {
            ConnectDialog dlg;
            dlg.setConfig(want);
            dlg.show();
            clickOk(dlg);
            QCOMPARE(dlg.result(), int(QDialog::Accepted));
        }
        const LinkConfig got = ConnectDialog::loadSettings();
        QCOMPARE(got.port, want.port);
        QCOMPARE(got.baud, want.baud);
        QCOMPARE(got.protocol.name, want.protocol.name);
        QCOMPARE(got.protocol.mappingFile, want.protocol.mappingFile);
        QCOMPARE(got.protocol.raw.acc, 1.0 / 3.0);
        QCOMPARE(got.protocol.raw.gyro, RawScales{}.gyro);
        QCOMPARE(got.rawLog, false);
        ConnectDialog again;
        QCOMPARE(again.mappingEdit()->text(), QString::fromStdString(want.protocol.mappingFile));
        QVERIFY(again.mappingEdit()->isEnabled());
    }

    void validationKeepsTheDialogOpen() {
        QTemporaryDir dir;
        LinkConfig good;
        good.port = "/dev/pts/9";
        ConnectDialog::saveSettings(good);

        struct Case {
            const char* name;
            std::function<void(ConnectDialog&)> edit;
            QString expect;  ///< part of the message
        };
        const QString missing = dir.filePath("absent.json");
        const QString files =
            QString::fromStdString(test::sourceDir()) + "/samples/mappings/sunsided-set2.json";
        const std::vector<Case> cases = {
            {"empty port", [](ConnectDialog& d) { d.portBox()->setEditText("  "); }, "Port"},
            {"bad baud", [](ConnectDialog& d) { d.baudBox()->setEditText("fast"); }, "'fast'"},
            {"zero baud", [](ConnectDialog& d) { d.baudBox()->setEditText("0"); }, "Baud"},
            {"csv without mapping",
             [](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("csv");
                 d.mappingEdit()->clear();
             },
             "needs a column mapping"},
            {"csv with a missing mapping",
             [&](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("csv");
                 d.mappingEdit()->setText(missing);
             },
             missing},
            {"csv with a folder mapping (the decoder refuses it)",
             [&](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("csv");
                 d.mappingEdit()->setText(files);
             },
             "one-file mapping"},
            {"raw scale not a number",
             [](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("raw");
                 d.rawGyroEdit()->setText("abc");
             },
             "Gyroscope scale: 'abc'"},
            {"raw scale zero",
             [](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("raw");
                 d.rawMagEdit()->setText("0");
             },
             "Magnetometer scale"},
            {"negative rate",
             [](ConnectDialog& d) {
                 d.protocolBox()->setCurrentText("raw");
                 d.rawRateEdit()->setText("-5");
             },
             "Sample rate"},
        };
        for (const Case& c : cases) {
            ConnectDialog dlg;
            dlg.show();
            QVERIFY(QTest::qWaitForWindowExposed(&dlg));
            QVERIFY(dlg.validate(nullptr));  // the remembered config is good
            c.edit(dlg);
            QString message;
            QVERIFY2(!dlg.validate(&message), c.name);
            QVERIFY2(message.contains(c.expect), qPrintable(QString(c.name) + ": " + message));
            clickOk(dlg);
            QVERIFY2(dlg.isVisible(), c.name);  // stays open
            QVERIFY2(dlg.result() != QDialog::Accepted, c.name);
            QCOMPARE(dlg.errorLabel()->text(), message);
            QCOMPARE(ConnectDialog::loadSettings().port, good.port);  // nothing saved
            QCOMPARE(ConnectDialog::loadSettings().protocol.name, std::string("pns-ascii"));
        }
        // Garbage in a field the protocol does not use is not a reason to refuse.
        ConnectDialog dlg;
        dlg.rawAccEdit()->setText("abc");
        QVERIFY(dlg.validate(nullptr));
        QCOMPARE(dlg.config().protocol.raw.acc, RawScales{}.acc);
    }

    void configBuildsItsDecoder() {
        // raw: the scales and the rate shown are those of the decoder.
        ConnectDialog dlg;
        dlg.portBox()->setEditText("/dev/pts/3");
        dlg.protocolBox()->setCurrentText("raw");
        dlg.rawAccEdit()->setText("0.5");
        dlg.rawGyroEdit()->setText("0.25");
        dlg.rawMagEdit()->setText("2");
        dlg.rawRateEdit()->setText("50");
        QString message;
        QVERIFY2(dlg.validate(&message), qPrintable(message));
        const auto raw = decode(dlg.config().protocol,
                                "Raw:2,4,6,8,10,12,14,16,18\r\n"
                                "Raw:1,1,1,1,1,1,1,1,1\r\n");
        QCOMPARE(int(raw.size()), 2);
        QCOMPARE(raw[0].values[kAccX], 1.0);
        QCOMPARE(raw[0].values[kAccZ], 3.0);
        QCOMPARE(raw[0].values[kGyroX], 2.0);
        QCOMPARE(raw[0].values[kMagZ], 36.0);
        QCOMPARE(raw[1].deviceTime_s - raw[0].deviceTime_s, 1.0 / 50);

        // csv: the mapping chosen is the one decoded with.
        QTemporaryDir dir;
        dlg.protocolBox()->setCurrentText("csv");
        dlg.mappingEdit()->setText(writeMapping(dir));
        QVERIFY2(dlg.validate(&message), qPrintable(message));
        const auto csv = decode(dlg.config().protocol, "t_ms,ax,ay,az\n10,0,0,1\n20,0.5,0,1\n");
        QCOMPARE(int(csv.size()), 2);
        QVERIFY(std::abs(csv[1].deviceTime_s - 0.02) < 1e-12);
        QVERIFY(std::abs(csv[1].values[kAccX] - 0.5 * 9.80665) < 1e-9);

        // Every protocol with its defaults builds.
        for (const std::string& p : protocolNames()) {
            if (p == "csv") continue;
            dlg.protocolBox()->setCurrentText(QString::fromStdString(p));
            QVERIFY2(dlg.validate(&message), qPrintable(message));
            QCOMPARE(dlg.config().protocol.name, p);
            QVERIFY(makeDecoder(dlg.config().protocol) != nullptr);
        }
    }

    void detectedPortsShowTheirDevice() {
        // The machine may have no serial port: the list is what QSerialPortInfo reports, and a
        // listed entry maps back to its system location.
        ConnectDialog dlg;
        dlg.refreshButton()->click();
        for (int i = 0; i < dlg.portBox()->count(); ++i) {
            dlg.portBox()->setCurrentIndex(i);
            const QString location = dlg.portBox()->itemData(i).toString();
            QVERIFY(!location.isEmpty());
            QVERIFY(dlg.portBox()->itemText(i).startsWith(location));
            QCOMPARE(dlg.config().port, location);
        }
        dlg.portBox()->setEditText("/dev/pts/42");
        dlg.refreshButton()->click();  // keeps a hand-typed port
        QCOMPARE(dlg.config().port, QString("/dev/pts/42"));
    }

  private:
    QTemporaryDir settingsDir_;
};

QTEST_MAIN(TestConnectDialog)
#include "test_connect_dialog.moc"
