// Scoring detected steps against ground truth (issue 3).
//
// Detected and true steps are matched one-to-one within ±tolerance after
// removing the median time offset between them. A true step marks either its
// start (the simulator) or the foot contact that ends it (heel strike, foot
// switch: GroundTruth::stepEvent); the detected step's start or end is matched
// to it accordingly. When the truth has trial boundaries, only steps inside
// them are scored.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "pednav/core/recording.hpp"
#include "pednav/core/steps.hpp"

namespace pednav {

struct EvaluationSettings {
    double tolerance_s = 0.2;  ///< matching window after offset removal [s]
    double maxOffset_s =
        0.5;                ///< nearest-neighbour offsets beyond this are ignored in the median [s]
    bool useTrials = true;  ///< score inside truth.trials only, when present
};

struct StepEvaluation {
    std::size_t nTrue = 0, nPred = 0, matched = 0;
    double offset_s = 0.0;        ///< median (truth − detected) time offset removed
    double countError_pct = 0.0;  ///< |nPred − nTrue| / nTrue × 100
    double precision = 0.0, recall = 0.0, f1 = 0.0;
    double typeAccuracy = 0.0;  ///< matched steps whose type equals the true type
    /// confusion[true][detected] over matched steps, indexed by StepType.
    std::array<std::array<std::size_t, 5>, 5> confusion{};
    /// Type accuracy among matched steps of true type `t` (NaN when none).
    double typeAccuracyOf(StepType t) const;
};

/// Scores detected step times and types against true ones. The times must mark the same
/// event as the truth's (GroundTruth::stepEvent: the steps' starts, or their ends for
/// contacts); the overload below picks them.
StepEvaluation evaluateSteps(const std::vector<double>& predTimes_s,
                             const std::vector<StepType>& predTypes, const GroundTruth& truth,
                             const EvaluationSettings& settings = {});
/// Same, for detector output: each step's start, or its end when the truth marks foot
/// contacts (GroundTruth::stepEvent).
StepEvaluation evaluateSteps(const std::vector<Step>& steps, const GroundTruth& truth,
                             const EvaluationSettings& settings = {});

}  // namespace pednav
