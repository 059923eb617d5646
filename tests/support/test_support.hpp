// Shared helpers for the QTest suites.
#pragma once

#include <QProcess>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"
#include "pednav/core/sim.hpp"
#include "pednav/core/steps.hpp"

namespace pednav::test {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDeg = kPi / 180.0;  ///< radians per degree

/// Kills a child process on scope exit if it is still running (bounded wait).
struct ProcessGuard {
    QProcess& p;
    ~ProcessGuard() {
        if (p.state() != QProcess::NotRunning) {
            p.kill();
            p.waitForFinished(5000);
        }
    }
};

/// The folder of the shared real recordings (env PEDNAV_SHARED_DATA, set by
/// ctest), or an empty string when it is absent.
std::string sharedDataDir();
/// The source tree (env PEDNAV_SOURCE_DIR).
std::string sourceDir();
/// The pednav-cli executable (env PEDNAV_CLI).
std::string cliPath();

/// What the detector's filtered frontal axis reads over the edges of walks
/// (docs/validation.md, "Does the trunk lean into its acceleration?"): over each bout of
/// detected forward steps (less than 1 s apart, two steps or more), the mean filtered frontal
/// acceleration (StepDetector::state()) over its first and over its last step [m/s²].
struct EdgeFrontal {
    std::vector<double> first_ms2, last_ms2;
};
EdgeFrontal edgeStepFrontal(const Recording& rec, const StepSettings& settings);
/// The median (the mean of the middle two of an even count), NaN when empty.
double median(std::vector<double> x);
/// The recording without its channels of this kind (a unit without a gyro, ...).
Recording withoutChannel(Recording r, ChannelKind kind);
/// The recording with one axis of its channels of this kind reversed (a mapping's sign wrong).
Recording withAxisReversed(Recording r, ChannelKind kind, std::size_t axis);
/// StepSettings::handlingTiltChange_deg: `worn` as a unit that is picked up from a table (80°
/// away from its worn attitude) and put on within handle_s from onAt, and taken off and laid
/// down the same way from offAt; the hand moves it by up to 3 m/s² at 1.4 Hz meanwhile.
Recording handledCopy(const Recording& worn, double onAt, double offAt, double handle_s);
/// The same recording seen by a unit mounted another way: every 3-axis channel rotated by
/// R_new_sensor (the motion, the truth and the time base unchanged).
Recording rotatedFrame(Recording r, const Eigen::Matrix3d& R_new_sensor);
/// The simulator's walker before its thirteenth session: an upright trunk, which reads the
/// whole speed change of its starts, stops and reversals (sim::GaitSettings::accelerationLean).
void makeUpright(sim::GaitSettings& gait);

}  // namespace pednav::test

/// Skips the current test function, and only it, when ../shared/data is absent.
/// This is the only skip allowed in the suites (DEVELOPERS.md, Standards).
#define PEDNAV_REQUIRE_SHARED_DATA(dirVar)                      \
    const std::string dirVar = ::pednav::test::sharedDataDir(); \
    if (dirVar.empty())                                         \
    QSKIP("../shared/data is absent (set PEDNAV_SHARED_DATA); data test skipped")
