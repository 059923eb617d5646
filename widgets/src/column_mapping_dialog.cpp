#include "pednav/widgets/column_mapping_dialog.hpp"

#include <QCheckBox>
#include <QComboBox>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHeaderView>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QPushButton>
#include <QRegularExpression>
#include <QTableWidget>
#include <QVBoxLayout>

namespace pednav::widgets {

namespace {
const char* kRoles[] = {"time",   "acc_x",  "acc_y", "acc_z", "gyro_x",
                        "gyro_y", "gyro_z", "mag_x", "mag_y", "mag_z"};
}

ColumnMappingDialog::ColumnMappingDialog(const QString& fileName, const QStringList& previewLines,
                                         QWidget* parent)
    : QDialog(parent) {
    setWindowTitle(tr("Column mapping — %1").arg(fileName));
    for (const QString& l : previewLines)
        if (!l.trimmed().isEmpty() && !l.trimmed().startsWith('#')) lines_ << l;
    auto* v = new QVBoxLayout(this);
    auto* intro = new QLabel(tr("PedNav does not recognise this file. Say which columns hold what "
                                "(acceleration is required), or use an existing mapping file."),
                             this);
    intro->setWordWrap(true);
    v->addWidget(intro);

    auto* top = new QHBoxLayout;
    delimiter_ = new QComboBox(this);
    delimiter_->addItems({tr("auto"), ",", ";", tr("tab"), tr("whitespace")});
    header_ = new QCheckBox(tr("first line names the columns"), this);
    header_->setChecked(true);
    top->addWidget(new QLabel(tr("Delimiter"), this));
    top->addWidget(delimiter_);
    top->addWidget(header_);
    top->addStretch(1);
    v->addLayout(top);

    preview_ = new QTableWidget(this);
    preview_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    preview_->setMinimumHeight(140);
    v->addWidget(preview_, 1);

    auto* g = new QGroupBox(tr("Columns"), this);
    auto* grid = new QGridLayout(g);
    const QString labels[] = {tr("time"),   tr("acc x"),  tr("acc y"), tr("acc z"), tr("gyro x"),
                              tr("gyro y"), tr("gyro z"), tr("mag x"), tr("mag y"), tr("mag z")};
    for (int i = 0; i < 10; ++i) {
        auto* b = new QComboBox(g);
        roles_.push_back({kRoles[i], b});
        const int row = i == 0 ? 0 : 1 + (i - 1) / 3, col = i == 0 ? 0 : (i - 1) % 3;
        grid->addWidget(new QLabel(labels[i], g), row, col * 2);
        grid->addWidget(b, row, col * 2 + 1);
    }
    auto unitBox = [g](const QStringList& items) {
        auto* b = new QComboBox(g);
        b->addItems(items);
        return b;
    };
    timeUnit_ = unitBox({"s", "ms", "us", "ns"});
    accUnit_ = unitBox({"m/s^2", "g"});
    gyroUnit_ = unitBox({"rad/s", "deg/s"});
    magUnit_ = unitBox({"uT", "gauss", "mgauss", "nT"});
    grid->addWidget(new QLabel(tr("unit"), g), 0, 2);
    grid->addWidget(timeUnit_, 0, 3);
    grid->addWidget(new QLabel(tr("units: acc"), g), 4, 0);
    grid->addWidget(accUnit_, 4, 1);
    grid->addWidget(new QLabel(tr("gyro"), g), 4, 2);
    grid->addWidget(gyroUnit_, 4, 3);
    grid->addWidget(new QLabel(tr("mag"), g), 4, 4);
    grid->addWidget(magUnit_, 4, 5);
    v->addWidget(g);

    status_ = new QLabel(this);
    status_->setStyleSheet("color: #a00");
    v->addWidget(status_);

    auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, this);
    auto* useFile = buttons->addButton(tr("Use mapping file…"), QDialogButtonBox::ActionRole);
    v->addWidget(buttons);
    connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
    connect(buttons, &QDialogButtonBox::accepted, this, [this] {
        bool acc = true;
        for (const Role& r : roles_)
            if (r.name.startsWith("acc") && r.box->currentIndex() <= 0) acc = false;
        if (!acc) {
            status_->setText(tr("Choose the three acceleration columns."));
            return;
        }
        accept();
    });
    connect(useFile, &QPushButton::clicked, this, [this] {
        const QString f = QFileDialog::getOpenFileName(this, tr("Column mapping"), QString(),
                                                       tr("Mappings (*.json);;All files (*)"));
        if (f.isEmpty()) return;
        mappingFile_ = f;
        accept();
    });
    connect(delimiter_, qOverload<int>(&QComboBox::currentIndexChanged), this,
            [this] { parsePreview(); });
    connect(header_, &QCheckBox::toggled, this, [this] { parsePreview(); });
    parsePreview();
    resize(720, 520);
}

QString ColumnMappingDialog::delimiterChar() const {
    switch (delimiter_->currentIndex()) {
        case 1:
            return ",";
        case 2:
            return ";";
        case 3:
            return "\t";
        case 4:
            return " ";
        default:
            break;
    }
    // Guess as the importer does: the first of , ; tab found in the first line, else whitespace.
    const QString first = lines_.isEmpty() ? QString() : lines_.front();
    for (const QString& d : {QString(","), QString(";"), QString("\t")})
        if (first.contains(d)) return d;
    return " ";
}

static QStringList splitLine(const QString& line, const QString& d) {
    if (d == " ") return line.trimmed().split(QRegularExpression("\\s+"));
    QStringList out = line.split(d);
    for (QString& s : out) s = s.trimmed();
    return out;
}

void ColumnMappingDialog::parsePreview() {
    const QString d = delimiterChar();
    columns_.clear();
    int ncol = 0;
    for (const QString& l : lines_) ncol = std::max(ncol, int(splitLine(l, d).size()));
    const bool header = header_->isChecked() && !lines_.isEmpty();
    if (header) {
        columns_ = splitLine(lines_.front(), d);
        while (columns_.size() < ncol) columns_ << tr("column %1").arg(columns_.size() + 1);
    } else {
        for (int i = 0; i < ncol; ++i) columns_ << tr("column %1").arg(i + 1);
    }
    preview_->clear();
    preview_->setColumnCount(ncol);
    preview_->setHorizontalHeaderLabels(columns_);
    const int first = header ? 1 : 0;
    const int rows = std::min<int>(lines_.size() - first, 8);
    preview_->setRowCount(std::max(0, rows));
    for (int r = 0; r < rows; ++r) {
        const QStringList cells = splitLine(lines_[first + r], d);
        for (int c = 0; c < cells.size() && c < ncol; ++c)
            preview_->setItem(r, c, new QTableWidgetItem(cells[c]));
    }
    preview_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    // Guess the roles from the names.
    for (const Role& role : roles_) {
        role.box->clear();
        role.box->addItem(tr("(none)"));
        role.box->addItems(columns_);
        int guess = 0;
        const QString n = role.name;  // e.g. acc_x
        const QString kind = n.section('_', 0, 0), axis = n.section('_', 1, 1);
        for (int c = 0; c < columns_.size(); ++c) {
            const QString h = columns_[c].toLower();
            if (n == "time" && (h.startsWith("t") || h.contains("time"))) {
                guess = c + 1;
                break;
            }
            const bool kindMatch = (kind == "acc" && (h.startsWith("a") || h.contains("acc"))) ||
                                   (kind == "gyro" && (h.startsWith("g") || h.contains("gyr"))) ||
                                   (kind == "mag" && (h.startsWith("m") || h.contains("mag")));
            if (kind != "time" && kindMatch && h.endsWith(axis)) {
                guess = c + 1;
                break;
            }
        }
        role.box->setCurrentIndex(guess);
    }
}

void ColumnMappingDialog::setColumn(const QString& role, int index) {
    for (const Role& r : roles_)
        if (r.name == role) r.box->setCurrentIndex(index + 1);
}

void ColumnMappingDialog::setUnit(const QString& group, const QString& unit) {
    QComboBox* b = group == "time"   ? timeUnit_
                   : group == "acc"  ? accUnit_
                   : group == "gyro" ? gyroUnit_
                                     : magUnit_;
    const int i = b->findText(unit);
    if (i >= 0) b->setCurrentIndex(i);
}

QString ColumnMappingDialog::mappingJson() const {
    if (!mappingFile_.isEmpty()) return {};
    QJsonObject o;
    o["schema"] = "pednav-mapping/1";
    o["description"] = "made by the PedNav column-mapping dialog";
    const int di = delimiter_->currentIndex();
    o["delimiter"] =
        di == 0 ? "auto" : (di == 3 ? "tab" : (di == 4 ? "whitespace" : delimiter_->currentText()));
    o["header"] = header_->isChecked();
    const bool header = header_->isChecked();
    auto colRef = [&](int c) -> QJsonValue {
        // By name with a header, by 0-based index otherwise.
        return header ? QJsonValue(columns_[c]) : QJsonValue(c);
    };
    QJsonArray cols;
    for (const Role& r : roles_) {
        const int c = r.box->currentIndex() - 1;
        if (c < 0) continue;
        if (r.name == "time") {
            o["time"] = QJsonObject{{"column", colRef(c)}, {"unit", timeUnit_->currentText()}};
            continue;
        }
        const QString kind = r.name.section('_', 0, 0), axis = r.name.section('_', 1, 1);
        const QString unit = kind == "acc"    ? accUnit_->currentText()
                             : kind == "gyro" ? gyroUnit_->currentText()
                                              : magUnit_->currentText();
        cols.append(
            QJsonObject{{"column", colRef(c)}, {"channel", kind}, {"axis", axis}, {"unit", unit}});
    }
    o["columns"] = cols;
    return QString::fromUtf8(QJsonDocument(o).toJson(QJsonDocument::Indented));
}

}  // namespace pednav::widgets
