// The main processing settings of pns-method.md as a form (issue 6). It
// edits a PipelineSettings and says when it changed; it runs nothing.
#pragma once

#include <QVariantMap>
#include <QWidget>
#include <functional>
#include <vector>

#include "pednav/core/pipeline.hpp"

class QComboBox;
class QFormLayout;
class QDoubleSpinBox;
class QLineEdit;
class QLabel;

namespace pednav::widgets {

class SettingsPanel : public QWidget {
    Q_OBJECT
  public:
    explicit SettingsPanel(QWidget* parent = nullptr);
    ~SettingsPanel() override;

    /// The settings as edited (the non-edited fields come from the last setSettings()).
    PipelineSettings settings() const;
    void setSettings(const PipelineSettings& s);  ///< no changed() signal
    /// Calibration profile file ("" = none).
    QString profilePath() const;
    void setProfilePath(const QString& path);    ///< no changed() signal
    void setProfileStatus(const QString& text);  ///< e.g. "good, ellipse 2-D" or an error

    /// Values by key, for QSettings: the fields that differ from the defaults
    /// (PipelineSettings{}), so a saved session follows a later change of a default it
    /// never touched; fusion, mounting and profile always.
    QVariantMap values() const;
    /// The inverse: a field absent from `v` takes its default. No changed() signal.
    void setValues(const QVariantMap& v);

    /// For tests: the spin box of a key (nullptr when unknown), e.g. "lowPassCutoff_hz".
    QDoubleSpinBox* spinBox(const QString& key) const;
    QComboBox* fusionBox() const { return fusion_; }
    QComboBox* mountingBox() const { return mounting_; }

  signals:
    void changed();
    void browseProfileRequested();

  private:
    struct Field {
        QString key;
        QDoubleSpinBox* box;
        std::function<double&(PipelineSettings&)> ref;
    };
    void addField(QFormLayout* form, const QString& key, const QString& label, const QString& tip,
                  double min, double max, double step, int decimals,
                  std::function<double&(PipelineSettings&)> ref);
    void applyToWidgets(const PipelineSettings& s);
    void emitChanged();

    PipelineSettings base_;
    std::vector<Field> fields_;
    QComboBox* fusion_ = nullptr;
    QComboBox* mounting_ = nullptr;
    QLineEdit* profile_ = nullptr;
    QLabel* profileStatus_ = nullptr;
    bool updating_ = false;
};

}  // namespace pednav::widgets
