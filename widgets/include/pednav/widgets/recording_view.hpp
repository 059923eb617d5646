// A stack of time plots, one per channel of a recording, sharing one x axis.
#pragma once

#include <QWidget>
#include <memory>
#include <vector>

#include "pednav/core/recording.hpp"

class QwtPlot;

namespace pednav::widgets {

/// Shows every channel of a recording (raw values) as its own plot, with
/// ground-truth steps as vertical markers. The curves wrap the recording's
/// columns without copying them: the view keeps the recording alive.
class RecordingView : public QWidget {
    Q_OBJECT
  public:
    explicit RecordingView(QWidget* parent = nullptr);
    ~RecordingView() override;

    void setRecording(std::shared_ptr<const Recording> recording);
    std::shared_ptr<const Recording> recording() const { return recording_; }
    /// The plots, top to bottom (for tests and exports).
    const std::vector<QwtPlot*>& plots() const { return plots_; }
    /// Number of curves across all plots.
    int curveCount() const;

  private:
    void clearPlots();
    void syncX(QwtPlot* source);

    std::shared_ptr<const Recording> recording_;
    std::vector<QwtPlot*> plots_;
    bool syncing_ = false;
};

}  // namespace pednav::widgets
