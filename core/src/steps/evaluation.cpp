// One-to-one step matching with median offset removal (issue 3).
#include "pednav/core/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace pednav {

double StepEvaluation::typeAccuracyOf(StepType t) const {
    const auto& row = confusion[static_cast<std::size_t>(t)];
    std::size_t total = 0;
    for (auto c : row) total += c;
    return total == 0 ? std::numeric_limits<double>::quiet_NaN()
                      : static_cast<double>(row[static_cast<std::size_t>(t)]) / total;
}

StepEvaluation evaluateSteps(const std::vector<double>& predIn,
                             const std::vector<StepType>& typesIn, const GroundTruth& truth,
                             const EvaluationSettings& cfg) {
    const bool trials = cfg.useTrials && !truth.trials.empty();
    auto inTrials = [&](double t, double margin) {
        if (!trials) return true;
        for (const auto& tr : truth.trials)
            if (t >= tr.start_s - margin && t <= tr.end_s + margin) return true;
        return false;
    };
    std::vector<std::pair<double, StepType>> pred, tru;
    for (std::size_t i = 0; i < predIn.size(); ++i)
        pred.emplace_back(predIn[i], i < typesIn.size() ? typesIn[i] : StepType::Unknown);
    for (const auto& s : truth.steps)
        if (inTrials(s.time_s, 0.0)) tru.emplace_back(s.time_s, s.type);
    std::sort(pred.begin(), pred.end());
    std::sort(tru.begin(), tru.end());
    StepEvaluation ev;
    ev.nTrue = tru.size();
    // Median offset of each detected step (near a trial) to its nearest true step.
    std::vector<double> offs;
    for (const auto& p : pred) {
        if (!inTrials(p.first, cfg.maxOffset_s)) continue;
        auto it =
            std::lower_bound(tru.begin(), tru.end(), std::make_pair(p.first, StepType::Forward),
                             [](const auto& a, const auto& b) { return a.first < b.first; });
        double best = std::numeric_limits<double>::infinity();
        if (it != tru.end()) best = it->first - p.first;
        if (it != tru.begin() && std::abs(std::prev(it)->first - p.first) < std::abs(best))
            best = std::prev(it)->first - p.first;
        if (std::abs(best) <= cfg.maxOffset_s) offs.push_back(best);
    }
    if (!offs.empty()) {
        std::nth_element(offs.begin(), offs.begin() + offs.size() / 2, offs.end());
        ev.offset_s = offs[offs.size() / 2];
    }
    // Scored detections: inside a trial once the offset is removed, or matching
    // a true step of the trial within the tolerance (a step at the trial's very
    // edge is not lost to the offset).
    std::vector<std::pair<double, StepType>> scored;
    for (const auto& p : pred)
        if (inTrials(p.first + ev.offset_s, cfg.tolerance_s)) scored.push_back(p);
    // Greedy one-to-one matching in time order (maximal for a common tolerance).
    std::size_t j = 0, typeOk = 0, unmatchedOutside = 0;
    for (const auto& p : scored) {
        const double t = p.first + ev.offset_s;
        while (j < tru.size() && tru[j].first < t - cfg.tolerance_s) ++j;
        if (j < tru.size() && std::abs(tru[j].first - t) <= cfg.tolerance_s) {
            ++ev.matched;
            ev.confusion[static_cast<std::size_t>(tru[j].second)]
                        [static_cast<std::size_t>(p.second)]++;
            if (tru[j].second == p.second) ++typeOk;
            ++j;
        } else if (!inTrials(t, 0.0)) {
            ++unmatchedOutside;  // beyond the trial and matching nothing: not scored
        }
    }
    ev.nPred = scored.size() - unmatchedOutside;
    ev.countError_pct =
        ev.nTrue ? 100.0 * std::abs(double(ev.nPred) - double(ev.nTrue)) / ev.nTrue : 0.0;
    ev.precision = ev.nPred ? double(ev.matched) / ev.nPred : 0.0;
    ev.recall = ev.nTrue ? double(ev.matched) / ev.nTrue : 0.0;
    ev.f1 = ev.precision + ev.recall > 0 ? 2 * ev.precision * ev.recall / (ev.precision + ev.recall)
                                         : 0.0;
    ev.typeAccuracy = ev.matched ? double(typeOk) / ev.matched : 0.0;
    return ev;
}

StepEvaluation evaluateSteps(const std::vector<Step>& steps, const GroundTruth& truth,
                             const EvaluationSettings& settings) {
    std::vector<double> t;
    std::vector<StepType> ty;
    // A contact (heel strike, foot switch) ends its step: it is the step's end that marks
    // the same event, so the first step of a walk (from the first toe-off) and the last (up
    // to the last contact) pair with their own truth.
    const bool contact = truth.stepEvent == TruthStepEvent::Contact;
    for (const auto& s : steps) {
        t.push_back(contact ? s.end_s : s.start_s);
        ty.push_back(s.type);
    }
    return evaluateSteps(t, ty, truth, settings);
}

}  // namespace pednav
