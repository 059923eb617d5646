#include "test_support.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <vector>

namespace pednav::test {

namespace {
std::string env(const char* name) {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
}
}  // namespace

std::string sharedDataDir() {
    std::string d = env("PEDNAV_SHARED_DATA");
    std::error_code ec;
    if (d.empty() || !std::filesystem::is_directory(d, ec)) return {};
    return d;
}

std::string sourceDir() {
    return env("PEDNAV_SOURCE_DIR");
}
std::string cliPath() {
    return env("PEDNAV_CLI");
}

EdgeFrontal edgeStepFrontal(const Recording& rec, const StepSettings& settings) {
    // The steps from the batch entry point (its rate and resampling decide them); the
    // filtered frontal signal from a detector streamed at that rate.
    const StepDetectionResult res = detectSteps(rec, settings);
    StepDetector det(res.rate_hz, settings);
    const StepInputReader reader(rec);
    std::vector<double> t, f;
    for (std::size_t i = 0; i < rec.size(); ++i) {
        reader.push(det, rec.time_s[i], i);
        t.push_back(det.state().time_s - det.filterDelay_s());  // on the steps' clock
        f.push_back(det.state().frontal_ms2);
    }
    auto meanOver = [&](const Step& s) {
        const auto a = std::lower_bound(t.begin(), t.end(), s.start_s);
        const auto b = std::lower_bound(t.begin(), t.end(), s.end_s);
        double sum = 0.0;
        for (auto it = a; it != b; ++it) sum += f[static_cast<std::size_t>(it - t.begin())];
        return b > a ? sum / double(b - a) : std::numeric_limits<double>::quiet_NaN();
    };
    const auto& s = res.steps;
    auto forward = [&](std::size_t k) {
        return s[k].type == StepType::Forward && s[k].evidence.axis == StepAxis::Frontal;
    };
    auto walking = [&](std::size_t k) {
        return s[k].type == StepType::Forward || s[k].type == StepType::Backward;
    };
    EdgeFrontal out;
    for (std::size_t k = 0; k < s.size(); ++k) {
        if (!forward(k)) continue;
        const bool first = k == 0 || !walking(k - 1) || s[k].start_s - s[k - 1].end_s > 1.0;
        const bool last =
            k + 1 == s.size() || !walking(k + 1) || s[k + 1].start_s - s[k].end_s > 1.0;
        if (first && !last) out.first_ms2.push_back(meanOver(s[k]));
        if (last && !first) out.last_ms2.push_back(meanOver(s[k]));
    }
    return out;
}

double median(std::vector<double> x) {
    if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
    std::sort(x.begin(), x.end());
    const std::size_t n = x.size();
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

Recording withoutChannel(Recording r, ChannelKind kind) {
    r.channels.erase(std::remove_if(r.channels.begin(), r.channels.end(),
                                    [kind](const Channel& c) { return c.kind == kind; }),
                     r.channels.end());
    return r;
}

Recording withAxisReversed(Recording r, ChannelKind kind, std::size_t axis) {
    for (Channel& c : r.channels)
        if (c.kind == kind && axis < c.axes.size())
            for (double& v : c.axes[axis]) v = -v;
    return r;
}

Recording handledCopy(const Recording& worn, double onAt, double offAt, double handle_s) {
    const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.4, 0.2).normalized();
    const Eigen::Vector3d shake = Eigen::Vector3d(0.3, 0.2, 1.0);
    Recording handled = worn;
    Channel* acc = handled.find(ChannelKind::Acceleration);
    for (std::size_t i = 0; i < handled.size(); ++i) {
        const double t = handled.time_s[i];
        double u = 0.0;  // 1: on the table, 0: worn
        if (t < onAt + handle_s) u = std::clamp(1.0 - (t - onAt) / handle_s, 0.0, 1.0);
        if (t > offAt) u = std::clamp((t - offAt) / handle_s, 0.0, 1.0);
        if (u <= 0.0) continue;
        const double w = 0.5 - 0.5 * std::cos(M_PI * u);  // smooth start and stop
        const Eigen::Vector3d f(acc->axes[0][i], acc->axes[1][i], acc->axes[2][i]);
        const Eigen::Vector3d g = Eigen::AngleAxisd(80.0 * M_PI / 180.0 * w, axis) * f +
                                  3.0 * std::sin(M_PI * u) * std::sin(2.0 * M_PI * 1.4 * t) * shake;
        for (int k = 0; k < 3; ++k) acc->axes[static_cast<std::size_t>(k)][i] = g[k];
    }
    return handled;
}

Recording rotatedFrame(Recording r, const Eigen::Matrix3d& R_new_sensor) {
    for (Channel& c : r.channels) {
        if (c.axisCount() != 3) continue;
        for (std::size_t i = 0; i < c.size(); ++i) {
            const Eigen::Vector3d x(c.axes[0][i], c.axes[1][i], c.axes[2][i]);
            const Eigen::Vector3d y = R_new_sensor * x;
            for (int k = 0; k < 3; ++k) c.axes[static_cast<std::size_t>(k)][i] = y[k];
        }
    }
    return r;
}

void makeUpright(sim::GaitSettings& gait) {
    gait.accelerationLean = 0.0;
    gait.decelerationLean = -1.0;
}

}  // namespace pednav::test
