// The connect dialog of the live link (issue 7, docs/protocol.md §Connect dialog): port, baud,
// protocol and its options (csv mapping, raw scales and rate), the raw byte log. Remembered in
// QSettings (group "link"), validated on OK (the decoder must build).
#pragma once

#include <QDialog>
#include <QString>

#include "pednav/core/protocol.hpp"

class QCheckBox;
class QComboBox;
class QDialogButtonBox;
class QGroupBox;
class QLabel;
class QLineEdit;
class QPushButton;

namespace pednav::app {

/// What the connect dialog produces: enough for SerialLink::serialPortFactory(port, baud) and
/// SerialLinkSettings::protocol.
struct LinkConfig {
    QString port;  ///< system location, e.g. "/dev/ttyUSB0" or "/dev/pts/3"
    qint32 baud = 115200;
    ProtocolOptions protocol;
    bool rawLog = false;  ///< also log every byte read (SerialLink::startRecording)
};

class ConnectDialog : public QDialog {
    Q_OBJECT
  public:
    /// Lists the ports and restores the values remembered in QSettings (group "link").
    explicit ConnectDialog(QWidget* parent = nullptr);

    /// The values shown. A number field that does not parse gives its default (validate()
    /// reports it).
    LinkConfig config() const;
    void setConfig(const LinkConfig& config);

    /// Checks the values shown: a port, a positive baud, numbers in range, for csv an existing
    /// mapping file, and that makeDecoder accepts the options. False with `message` set when
    /// they cannot be used.
    bool validate(QString* message) const;

    /// The remembered configuration (QSettings group "link"; defaults where absent).
    static LinkConfig loadSettings();
    static void saveSettings(const LinkConfig& config);

    /// Lists the serial ports again (QSerialPortInfo::availablePorts()), keeping the port shown.
    void refreshPorts();

    /// Validates; on success remembers the values and closes, otherwise shows the problem in
    /// errorLabel() and stays open.
    void accept() override;

    // The child widgets, for tests.
    QComboBox* portBox() const { return port_; }
    QPushButton* refreshButton() const { return refresh_; }
    QComboBox* baudBox() const { return baud_; }
    QComboBox* protocolBox() const { return protocol_; }
    QLineEdit* mappingEdit() const { return mapping_; }
    QPushButton* browseButton() const { return browse_; }
    QGroupBox* rawGroup() const { return rawGroup_; }
    QLineEdit* rawAccEdit() const { return rawAcc_; }
    QLineEdit* rawGyroEdit() const { return rawGyro_; }
    QLineEdit* rawMagEdit() const { return rawMag_; }
    QLineEdit* rawRateEdit() const { return rawRate_; }
    QCheckBox* rawLogBox() const { return rawLog_; }
    QLabel* errorLabel() const { return error_; }
    QDialogButtonBox* buttonBox() const { return buttons_; }

  private:
    /// Parses the fields into `out`; false with `message` at the first bad one.
    bool read(LinkConfig& out, QString* message) const;
    /// read(), then checks that makeDecoder accepts the protocol options.
    bool validated(LinkConfig& out, QString* message) const;
    QString currentPort() const;
    void setPort(const QString& port);
    void browseMapping();
    void updateEnabled();

    QComboBox* port_ = nullptr;
    QPushButton* refresh_ = nullptr;
    QComboBox* baud_ = nullptr;
    QComboBox* protocol_ = nullptr;
    QLineEdit* mapping_ = nullptr;
    QPushButton* browse_ = nullptr;
    QGroupBox* rawGroup_ = nullptr;
    QLineEdit* rawAcc_ = nullptr;
    QLineEdit* rawGyro_ = nullptr;
    QLineEdit* rawMag_ = nullptr;
    QLineEdit* rawRate_ = nullptr;
    QCheckBox* rawLog_ = nullptr;
    QLabel* error_ = nullptr;
    QDialogButtonBox* buttons_ = nullptr;
};

}  // namespace pednav::app
