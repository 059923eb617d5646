#include "pednav/calibration/walk_calibration.hpp"

#include <algorithm>
#include <cmath>

namespace pednav::calibration {

double truthTrackLength_m(const Recording& rec) {
    double len = 0.0;
    const TruthPosition* prev = nullptr;
    for (const auto& p : rec.truth.positions) {
        if (p.geodetic) continue;
        if (prev) len += std::hypot(p.east_m - prev->east_m, p.north_m - prev->north_m);
        prev = &p;
    }
    return len;
}

WalkCalibration calibrateWalk(const Recording& rec, const CalibrationResult& compass,
                              const WalkCalibrationSettings& settings) {
    WalkCalibration w;
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    if (!acc || acc->axisCount() != 3 || rec.size() < 2) return w;

    // §2: the frontal axis from the walk.
    std::vector<Eigen::Vector3d> a(rec.size());
    for (std::size_t i = 0; i < rec.size(); ++i)
        a[i] = Eigen::Vector3d(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
    w.mounting = estimateMounting(rec.time_s, a, compass.R_level_sensor);
    w.mountingAccepted = w.mounting.ok && w.mounting.signConfidence >= settings.minSignConfidence &&
                         w.mounting.angleToAxis_deg <= settings.maxAngleToAxis_deg;

    // The steps of the walk, with the mounting the walk gives when it is
    // confident, else the one the recording states (auto when none).
    StepSettings ss = settings.steps;
    if (w.mountingAccepted)
        ss.mounting = w.mounting.nearestAxis;
    else if (rec.meta.mounting != Mounting::Auto)
        ss.mounting = rec.meta.mounting;
    const StepDetectionResult det = detectSteps(rec, ss);
    w.steps = det.steps.size();
    KnownWalk walk;
    std::vector<double> forwardRanges;
    for (const Step& s : det.steps) {
        walk.steps.push_back({s.type, s.evidence.verticalRange_ms2, s.evidence.lengthWeight});
        if (s.type == StepType::Forward) forwardRanges.push_back(s.evidence.verticalRange_ms2);
    }

    // §9: K from a walk of known length, else from the height.
    double known = 0.0;
    if (settings.knownLength_m && *settings.knownLength_m > 0) {
        known = *settings.knownLength_m;
        w.lengthSource = "option";
    } else if (const double t = truthTrackLength_m(rec); t > 0) {
        known = t;
        w.lengthSource = "truth";
    }
    if (known > 0 && !walk.steps.empty()) {
        walk.length_m = known;
        w.factors = fitStepFactors(walk, settings.stepLength);
        w.length_m = known;
        return w;
    }
    double median = 0.0;
    if (!forwardRanges.empty()) {
        std::nth_element(forwardRanges.begin(), forwardRanges.begin() + forwardRanges.size() / 2,
                         forwardRanges.end());
        median = forwardRanges[forwardRanges.size() / 2];
    }
    const double h = settings.height_m          ? *settings.height_m
                     : rec.meta.subjectHeight_m ? *rec.meta.subjectHeight_m
                                                : settings.defaultHeight_m;
    w.factors = factorsFromHeight(h, median, settings.stepLength);
    w.lengthSource = "height";
    return w;
}

void applyWalkCalibration(const WalkCalibration& walk, Profile& profile) {
    if (walk.factors.forwardK > 0) {
        profile.stepK = walk.factors.forwardK;
        profile.stepKBackward = walk.factors.backwardK;
        profile.stepKLateral = walk.factors.lateralK;
    }
    if (walk.mountingAccepted) profile.mounting = mountingName(walk.mounting.nearestAxis);
}

}  // namespace pednav::calibration
