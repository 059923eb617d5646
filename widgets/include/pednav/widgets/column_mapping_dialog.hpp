// Column mapping for a delimited text file of an unknown layout (generic CSV,
// docs/formats.md §Generic CSV): shows the first lines, lets the user pick the
// time column and the acceleration / gyro / magnetometer columns with their
// units, and produces the "pednav-mapping/1" JSON the importer reads. An
// existing mapping file can be chosen instead.
#pragma once

#include <QDialog>
#include <QStringList>
#include <vector>

class QComboBox;
class QCheckBox;
class QTableWidget;
class QLabel;

namespace pednav::widgets {

class ColumnMappingDialog : public QDialog {
    Q_OBJECT
  public:
    /// `previewLines`: the first lines of the file (the caller reads them).
    ColumnMappingDialog(const QString& fileName, const QStringList& previewLines,
                        QWidget* parent = nullptr);

    /// The mapping JSON (valid after accept()), or empty when the user chose a file.
    QString mappingJson() const;
    /// An existing mapping file the user chose instead ("" when none).
    QString mappingFile() const { return mappingFile_; }
    /// The column names (header) or "column N" labels found in the preview.
    QStringList columns() const { return columns_; }
    /// For tests: choose column `index` (−1: none) for a role such as "time", "acc_x", "mag_z".
    void setColumn(const QString& role, int index);
    void setUnit(const QString& group, const QString& unit);  ///< group: time, acc, gyro, mag

  private:
    void parsePreview();
    QString delimiterChar() const;

    QStringList lines_;
    QStringList columns_;
    QComboBox* delimiter_ = nullptr;
    QCheckBox* header_ = nullptr;
    QTableWidget* preview_ = nullptr;
    QLabel* status_ = nullptr;
    struct Role {
        QString name;
        QComboBox* box;
    };
    std::vector<Role> roles_;
    QComboBox *timeUnit_ = nullptr, *accUnit_ = nullptr, *gyroUnit_ = nullptr, *magUnit_ = nullptr;
    QString mappingFile_;
};

}  // namespace pednav::widgets
