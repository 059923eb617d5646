// The connect dialog of the live link (issue 7, docs/protocol.md §Connect dialog).
#include "connect_dialog.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QFile>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSerialPortInfo>
#include <QSettings>
#include <QVBoxLayout>

#include <cmath>
#include <exception>

namespace pednav::app {

namespace {

constexpr const char* kGroup = "link";

/// Shortest text that reads back to the same double.
QString numberText(double v) {
    return QString::number(v, 'g', QLocale::FloatingPointShortest);
}

/// `text` as a finite number, `fallback` otherwise (`ok` false).
double parseNumber(const QString& text, double fallback, bool& ok) {
    const double v = text.trimmed().toDouble(&ok);  // C locale: '.' decimal point
    ok = ok && std::isfinite(v);
    return ok ? v : fallback;
}

QString protocolDescription(const QString& name) {
    if (name == "pns-ascii") return "PedNav $PNS sentences (NMEA checksum)";
    if (name == "raw") return "Raw:ax,ay,az,gx,gy,gz,mx,my,mz integer lines (MotionCal sketches)";
    if (name == "csv") return "Delimited lines described by a column mapping (JSON)";
    if (name == "cobs") return "COBS binary frames with CRC-16 (high rates)";
    return {};
}

}  // namespace

ConnectDialog::ConnectDialog(QWidget* parent) : QDialog(parent) {
    setWindowTitle("Connect to a unit");

    port_ = new QComboBox(this);
    port_->setEditable(true);
    port_->setInsertPolicy(QComboBox::NoInsert);
    port_->setMinimumContentsLength(28);
    port_->lineEdit()->setPlaceholderText("/dev/ttyUSB0, /dev/pts/3, ...");
    port_->setToolTip(
        "Serial port: pick a detected one or type a device path (a pseudo-terminal of "
        "pednav-cli emulate --pty, a symbolic link from --link).");
    refresh_ = new QPushButton("Refresh", this);
    refresh_->setToolTip("List the serial ports again.");

    baud_ = new QComboBox(this);
    baud_->setEditable(true);
    baud_->setInsertPolicy(QComboBox::NoInsert);
    for (int b : {9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1000000, 2000000})
        baud_->addItem(QString::number(b));
    baud_->setToolTip("Bits per second (8N1, no flow control). Ignored by USB CDC and ptys.");

    protocol_ = new QComboBox(this);
    for (const std::string& n : protocolNames()) {
        const QString name = QString::fromStdString(n);
        protocol_->addItem(name);
        protocol_->setItemData(protocol_->count() - 1, protocolDescription(name), Qt::ToolTipRole);
    }
    protocol_->setToolTip("Framing of the stream (docs/protocol.md).");

    mapping_ = new QLineEdit(this);
    mapping_->setPlaceholderText("column mapping JSON (csv protocol)");
    mapping_->setToolTip(
        "Column mapping of the generic CSV importer, one-file form (\"columns\"); see "
        "docs/formats.md §Generic CSV.");
    browse_ = new QPushButton("Browse...", this);

    rawGroup_ = new QGroupBox("Raw scales (raw protocol)", this);
    rawAcc_ = new QLineEdit(rawGroup_);
    rawAcc_->setToolTip(
        "Accelerometer: m/s² per count (default 9.80665/8192, MotionCal's 8192 counts per g).");
    rawGyro_ = new QLineEdit(rawGroup_);
    rawGyro_->setToolTip("Gyroscope: rad/s per count (default π/2880, 16 counts per °/s).");
    rawMag_ = new QLineEdit(rawGroup_);
    rawMag_->setToolTip("Magnetometer: µT per count (default 0.1).");
    rawRate_ = new QLineEdit(rawGroup_);
    rawRate_->setToolTip(
        "Sample rate in Hz: > 0 makes the device time frame index / rate; 0 uses the host "
        "arrival time (the frames carry no time).");
    auto* rawForm = new QFormLayout(rawGroup_);
    rawForm->addRow("Acceleration [m/s² per count]", rawAcc_);
    rawForm->addRow("Gyroscope [rad/s per count]", rawGyro_);
    rawForm->addRow("Magnetometer [µT per count]", rawMag_);
    rawForm->addRow("Sample rate [Hz, 0: host time]", rawRate_);

    rawLog_ = new QCheckBox("Raw byte log", this);
    rawLog_->setToolTip(
        "While recording, also write every byte read from the port, unmodified, to a second "
        "file (for replaying or debugging a unit).");

    error_ = new QLabel(this);
    error_->setWordWrap(true);
    error_->setStyleSheet("color: #b00020;");
    error_->setTextInteractionFlags(Qt::TextSelectableByMouse);

    buttons_ = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    buttons_->button(QDialogButtonBox::Ok)->setText("Connect");

    auto* portRow = new QHBoxLayout;
    portRow->addWidget(port_, 1);
    portRow->addWidget(refresh_);
    auto* mappingRow = new QHBoxLayout;
    mappingRow->addWidget(mapping_, 1);
    mappingRow->addWidget(browse_);
    auto* form = new QFormLayout;
    form->addRow("Port", portRow);
    form->addRow("Baud rate", baud_);
    form->addRow("Protocol", protocol_);
    form->addRow("Column mapping", mappingRow);
    auto* layout = new QVBoxLayout(this);
    layout->addLayout(form);
    layout->addWidget(rawGroup_);
    layout->addWidget(rawLog_);
    layout->addWidget(error_);
    layout->addWidget(buttons_);

    connect(refresh_, &QPushButton::clicked, this, &ConnectDialog::refreshPorts);
    connect(browse_, &QPushButton::clicked, this, &ConnectDialog::browseMapping);
    connect(protocol_, qOverload<int>(&QComboBox::currentIndexChanged), this,
            &ConnectDialog::updateEnabled);
    connect(buttons_, &QDialogButtonBox::accepted, this, &ConnectDialog::accept);
    connect(buttons_, &QDialogButtonBox::rejected, this, &ConnectDialog::reject);

    refreshPorts();
    setConfig(loadSettings());
}

QString ConnectDialog::currentPort() const {
    const QString text = port_->currentText().trimmed();
    const int i = port_->findText(text);
    if (i >= 0) {
        const QString location = port_->itemData(i).toString();
        if (!location.isEmpty()) return location;  // "LOCATION — description" shown
    }
    return text;
}

void ConnectDialog::setPort(const QString& port) {
    const int i = port.isEmpty() ? -1 : port_->findData(port);
    if (i >= 0) {
        port_->setCurrentIndex(i);
    } else {
        port_->setCurrentIndex(-1);
        port_->setEditText(port);
    }
}

void ConnectDialog::refreshPorts() {
    const QString keep = currentPort();
    port_->clear();
    for (const QSerialPortInfo& info : QSerialPortInfo::availablePorts()) {
        QString details = info.description();
        if (!info.manufacturer().isEmpty())
            details += (details.isEmpty() ? "" : ", ") + info.manufacturer();
        const QString location = info.systemLocation();
        port_->addItem(details.isEmpty() ? location : location + " — " + details, location);
    }
    setPort(keep);
}

void ConnectDialog::browseMapping() {
    const QString start =
        mapping_->text().isEmpty() ? QString() : QFileInfo(mapping_->text()).path();
    const QString file = QFileDialog::getOpenFileName(this, "Column mapping", start,
                                                      "Column mapping (*.json);;All files (*)");
    if (!file.isEmpty()) mapping_->setText(file);
}

void ConnectDialog::updateEnabled() {
    const QString p = protocol_->currentText();
    mapping_->setEnabled(p == "csv");
    browse_->setEnabled(p == "csv");
    rawGroup_->setEnabled(p == "raw");
}

bool ConnectDialog::read(LinkConfig& out, QString* message) const {
    bool good = true;
    auto fail = [&](const QString& what) {
        if (good && message) *message = what;
        good = false;
    };
    out = LinkConfig{};
    out.port = currentPort();
    if (out.port.isEmpty()) fail("Port: choose or type a serial port (e.g. /dev/ttyUSB0).");

    bool ok = false;
    const QString baudText = baud_->currentText().trimmed();
    const qint32 baud = baudText.toInt(&ok);
    if (ok && baud > 0)
        out.baud = baud;
    else
        fail("Baud rate: '" + baudText + "' is not a positive whole number.");

    out.protocol.name = protocol_->currentText().toStdString();
    const bool isCsv = out.protocol.name == "csv", isRaw = out.protocol.name == "raw";
    const QString mapping = mapping_->text().trimmed();
    out.protocol.mappingFile = QFile::encodeName(mapping).toStdString();
    if (isCsv) {
        if (mapping.isEmpty())
            fail("Column mapping: the csv protocol needs a column mapping file (JSON).");
        else if (!QFileInfo(mapping).isFile())
            fail("Column mapping: " + mapping + ": no such file.");
    }

    const RawScales defaults;
    struct Field {
        QLineEdit* edit;
        double RawScales::*member;
        const char* what;
        bool zeroAllowed;
    };
    const Field fields[] = {
        {rawAcc_, &RawScales::acc, "Acceleration scale", false},
        {rawGyro_, &RawScales::gyro, "Gyroscope scale", false},
        {rawMag_, &RawScales::mag, "Magnetometer scale", false},
        {rawRate_, &RawScales::rate_hz, "Sample rate", true},
    };
    for (const Field& f : fields) {
        const double v = parseNumber(f.edit->text(), defaults.*f.member, ok);
        const bool inRange = ok && (f.zeroAllowed ? v >= 0 : v > 0);
        out.protocol.raw.*f.member = inRange ? v : defaults.*f.member;
        if (isRaw && !inRange)
            fail(QString(f.what) + ": '" + f.edit->text().trimmed() + "' is not a number " +
                 (f.zeroAllowed ? "≥ 0." : "> 0."));
    }
    out.rawLog = rawLog_->isChecked();
    return good;
}

LinkConfig ConnectDialog::config() const {
    LinkConfig c;
    read(c, nullptr);
    return c;
}

bool ConnectDialog::validate(QString* message) const {
    LinkConfig c;
    return validated(c, message);
}

bool ConnectDialog::validated(LinkConfig& out, QString* message) const {
    if (!read(out, message)) return false;
    try {
        makeDecoder(out.protocol);  // a bad mapping file, an unknown protocol
    } catch (const std::exception& e) {
        if (message)
            *message =
                "Protocol " + protocol_->currentText() + ": " + QString::fromLocal8Bit(e.what());
        return false;
    }
    return true;
}

void ConnectDialog::setConfig(const LinkConfig& c) {
    setPort(c.port);
    baud_->setEditText(QString::number(c.baud));
    const int p = protocol_->findText(QString::fromStdString(c.protocol.name));
    protocol_->setCurrentIndex(p >= 0 ? p : 0);
    mapping_->setText(QFile::decodeName(c.protocol.mappingFile.c_str()));
    rawAcc_->setText(numberText(c.protocol.raw.acc));
    rawGyro_->setText(numberText(c.protocol.raw.gyro));
    rawMag_->setText(numberText(c.protocol.raw.mag));
    rawRate_->setText(numberText(c.protocol.raw.rate_hz));
    rawLog_->setChecked(c.rawLog);
    error_->clear();
    updateEnabled();
}

LinkConfig ConnectDialog::loadSettings() {
    QSettings st;
    st.beginGroup(kGroup);
    LinkConfig c;
    c.port = st.value("port").toString();
    bool ok = false;
    const int baud = st.value("baud").toInt(&ok);
    if (ok && baud > 0) c.baud = baud;
    const std::string protocol = st.value("protocol").toString().toStdString();
    for (const std::string& n : protocolNames())
        if (n == protocol) c.protocol.name = protocol;
    c.protocol.mappingFile = QFile::encodeName(st.value("mapping").toString()).toStdString();
    const RawScales defaults;
    auto number = [&](const char* key, double fallback, bool zeroAllowed) {
        bool good = false;
        const double v = parseNumber(st.value(key).toString(), fallback, good);
        return good && (zeroAllowed ? v >= 0 : v > 0) ? v : fallback;
    };
    c.protocol.raw.acc = number("rawAcc", defaults.acc, false);
    c.protocol.raw.gyro = number("rawGyro", defaults.gyro, false);
    c.protocol.raw.mag = number("rawMag", defaults.mag, false);
    c.protocol.raw.rate_hz = number("rawRate", defaults.rate_hz, true);
    c.rawLog = st.value("rawLog", false).toBool();
    return c;
}

void ConnectDialog::saveSettings(const LinkConfig& c) {
    QSettings st;
    st.beginGroup(kGroup);
    st.setValue("port", c.port);
    st.setValue("baud", c.baud);
    st.setValue("protocol", QString::fromStdString(c.protocol.name));
    st.setValue("mapping", QFile::decodeName(c.protocol.mappingFile.c_str()));
    // As text: the shortest form that reads back to the same double.
    st.setValue("rawAcc", numberText(c.protocol.raw.acc));
    st.setValue("rawGyro", numberText(c.protocol.raw.gyro));
    st.setValue("rawMag", numberText(c.protocol.raw.mag));
    st.setValue("rawRate", numberText(c.protocol.raw.rate_hz));
    st.setValue("rawLog", c.rawLog);
}

void ConnectDialog::accept() {
    QString message;
    LinkConfig c;
    if (!validated(c, &message)) {
        error_->setText(message);
        return;  // stays open
    }
    error_->clear();
    saveSettings(c);
    QDialog::accept();
}

}  // namespace pednav::app
