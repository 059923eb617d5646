// What to know about a recording before trusting its steps (docs/validation.md, "Recordings
// that are not a worn walk"): a unit on a foot, a unit turned by hand.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "pednav/core/steps.hpp"
#include "units.hpp"

namespace pednav {

namespace {
constexpr double kRad = M_PI / 180.0;  ///< degrees to radians
}  // namespace

std::string placementWarning(const Recording& rec) {
    for (const auto& [keyAsGiven, value] : rec.meta.extra) {
        const std::string key = asciiLower(keyAsGiven);
        if (key != "position" && key != "placement") continue;
        // Whole words of the value ("left foot", "Right_Ankle"), not parts ("footpath").
        const std::string v = asciiLower(value);
        std::vector<std::string> words(1);
        for (char ch : v) {
            if (std::isalpha(static_cast<unsigned char>(ch)))
                words.back() += ch;
            else if (!words.back().empty())
                words.emplace_back();
        }
        for (const std::string& w : words)
            for (const char* limb : {"foot", "feet", "ankle", "shank", "shoe", "shoes"})
                if (w == limb)
                    return "the unit is on the " + value + " (the recording's " + keyAsGiven +
                           "): the PNS step method expects a unit worn on the trunk (lower "
                           "back, chest, neck pouch); a sensor on a foot sees that foot's "
                           "strides, so the steps, their types and lengths are not the walker's";
    }
    return {};
}

AttitudeSpread attitudeSpread(const Recording& rec, double largeChange_deg) {
    AttitudeSpread out;
    const Channel* acc = rec.find(ChannelKind::Acceleration);
    if (!acc || acc->axisCount() < 3 || rec.size() < 2) return out;
    std::vector<Eigen::Vector3d> dir;  // 1 s mean specific forces, unit
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double t0 = rec.time_s.front();
    for (std::size_t i = 0; i < rec.size(); ++i) {
        sum += Eigen::Vector3d(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
        if (rec.time_s[i] - t0 >= 1.0) {
            if (sum.allFinite() && sum.norm() > 0) dir.push_back(sum.normalized());
            sum.setZero();
            t0 = rec.time_s[i];
        }
    }
    out.seconds = dir.size();
    if (dir.size() < 5) return out;
    auto quantile = [](std::vector<double> v, double q) {
        const std::size_t k = std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()));
        std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
        return v[k];
    };
    auto angle_deg = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) / kRad;
    };
    // The usual direction: the mean of the unit vectors (rotation-invariant). When they
    // cancel (turned every way) there is none: every second counts as 90 degrees from it.
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& d : dir) mean += d;
    mean /= double(dir.size());
    const bool none = mean.norm() < 0.1;
    std::vector<double> from, change;
    for (std::size_t i = 0; i < dir.size(); ++i) {
        from.push_back(none ? 90.0 : angle_deg(dir[i], mean.normalized()));
        if (i > 0) {
            change.push_back(angle_deg(dir[i], dir[i - 1]));
            out.largeChanges += change.back() > largeChange_deg;
        }
    }
    out.medianFromUsual_deg = quantile(from, 0.5);
    out.changeP90_deg = quantile(change, 0.9);
    return out;
}

std::string handTurnedWarning(const Recording& rec, const StepSettings& settings) {
    if (settings.handTurnedMedianTilt_deg <= 0.0) return {};
    const AttitudeSpread a = attitudeSpread(rec, settings.handTurnedChange_deg);
    // Kept changing: a tenth of the second-to-second changes, and at least three, are large
    // (one change, a unit put into a pouch or on a table, is not turning it by hand).
    const std::size_t needed = std::max<std::size_t>(3, (a.seconds + 9) / 10);
    if (!(a.medianFromUsual_deg > settings.handTurnedMedianTilt_deg) || a.largeChanges < needed)
        return {};
    return "the unit's attitude kept changing (half of its 1 s mean specific forces lie more "
           "than " +
           std::to_string(static_cast<long>(std::lround(a.medianFromUsual_deg))) +
           " degrees from their usual direction; a worn unit stays within about 10): it was "
           "turned by hand, as for a compass calibration, so its steps are not a walker's";
}

std::vector<std::string> recordingWarnings(const Recording& rec, const StepSettings& settings) {
    std::vector<std::string> out;
    for (std::string w : {placementWarning(rec), handTurnedWarning(rec, settings)})
        if (!w.empty()) out.push_back(std::move(w));
    return out;
}

}  // namespace pednav
