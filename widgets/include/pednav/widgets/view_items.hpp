// The pieces the review and the live view share (issue 6, 7): the trace and step-type
// colours, the step markers and disturbance lanes as bands, the hidden right axis and the
// azimuth axis scale.
#pragma once

#include <QColor>
#include <QString>
#include <array>
#include <cstddef>
#include <functional>
#include <vector>

#include "pednav/core/pipeline.hpp"
#include "pednav/core/steps.hpp"
#include "pednav/widgets/plot_items.hpp"

class QwtPlot;
class QwtPlotCurve;

namespace pednav::widgets {

/// Trace colours of every view.
inline const QColor kFrontalColor(31, 119, 180), kLateralColor(214, 39, 40),
    kVerticalColor(150, 150, 150);
inline const QColor kFusedColor(31, 119, 180), kCompassColor(255, 127, 14),
    kGyroColor(127, 127, 127);

/// Colour of a step type in every view.
QColor stepTypeColor(StepType t);
/// The disturbance tests' raised intervals as bands, one lane per test (lane =
/// DisturbanceTest), coloured per test, labelled with the test's name; appended to `out`.
void appendFlagBands(const std::vector<FlagInterval>& flags, std::vector<Band>& out);
/// Bands of `intervals` (anything with start_s and end_s) in one lane, one colour and label,
/// appended to `out` (BandItem::setBands sorts them by start).
template <class Interval>
void appendLaneBands(const std::vector<Interval>& intervals, int lane, const QColor& color,
                     const QString& label, std::vector<Band>& out) {
    for (const Interval& i : intervals) {
        Band b;
        b.start_s = i.start_s;
        b.end_s = i.end_s;
        b.lane = lane;
        b.color = color;
        b.label = label;
        out.push_back(b);
    }
}
/// One band item per step type (index: StepType) along the top of `plot`'s canvas, with
/// the type's colour in the legend: the step markers of the review and live views.
std::array<BandItem*, 5> attachStepBands(QwtPlot* plot);
/// Fills the step markers of attachStepBands: steps[i] is step number firstIndex + i
/// (alternating shade, so that consecutive steps of one type stay apart), labelled
/// label(firstIndex + i, steps[i]); a type gets a legend entry only when counts says it
/// occurs.
void setStepBands(const std::array<BandItem*, 5>& items, const std::vector<Step>& steps,
                  std::size_t firstIndex, const std::array<std::size_t, 5>& counts,
                  const std::function<QString(std::size_t, const Step&)>& label);
/// Step markers drawn by items (all types).
int stepBandCount(const std::array<BandItem*, 5>& items);
/// A hidden right axis that still takes its width (the canvases of a view align).
void blankRightAxis(QwtPlot* plot);
/// Azimuth ticks every 45, 90 or 180° over what `curves` show (labels modulo 360).
void fitAzimuthAxis(QwtPlot* plot, const std::vector<const QwtPlotCurve*>& curves);

}  // namespace pednav::widgets
