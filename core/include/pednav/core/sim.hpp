// The walk simulator: physically grounded walks with exact ground truth (issue 2).
// Gait morphology follows pns-method.md §4; sensors follow §1 and §10-11.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"

namespace pednav::sim {

/// Earth field and unit errors. Defaults: Lausanne-like field (2020 model
/// values rounded): 47.5 µT total, inclination 63°, declination +2.5°.
struct MagneticSettings {
    double fieldIntensity_uT = 47.5;
    double inclination_deg = 63.0;
    double declination_deg = 2.5;
    double hardIron_uT[3] = {0.0, 0.0, 0.0};  ///< power-on bias in the sensor frame
    double scale[3] = {1.0, 1.0, 1.0};        ///< per-axis scale factor
    double noise_uT = 0.3;                    ///< white noise std per axis [µT]
};

struct GyroSettings {
    double bias_dps = 0.5;             ///< initial bias [°/s]
    double biasRandomWalk_dps_per_sqrt_s = 0.005;  ///< bias drift density [°/s/√s]
    double noise_dps = 0.1;            ///< white noise std per sample [°/s]
};

struct AccelSettings {
    double noise_ms2 = 0.05;  ///< white noise std per axis [m/s²]
};

/// A magnetic dipole along the route (a car): field falls as 1/r³.
struct Dipole {
    double east_m = 0.0, north_m = 0.0, up_m = 0.5;
    double moment_Am2 = 200.0;  ///< magnetic moment [A·m²]
    double azimuth_deg = 0.0, inclination_deg = 0.0;  ///< moment direction
};

/// One segment of a scripted walk.
struct Segment {
    enum class Kind { Walk, Turn, Stand };
    Kind kind = Kind::Walk;
    StepType stepType = StepType::Forward;  ///< for Walk
    int steps = 0;                          ///< for Walk
    double turn_deg = 0.0;                  ///< for Turn (clockwise positive), walked or on the spot
    bool turnWhileWalking = true;           ///< for Turn: spread over forward steps
    double duration_s = 0.0;                ///< for Stand
};

struct ScenarioSettings {
    std::uint64_t seed = 1;
    double rate_hz = 100.0;           ///< output sample rate [Hz]
    double walkerHeight_m = 1.75;
    double tilt_deg = 15.0;           ///< unit tilt on the trunk (pitch) [°]
    double roll_deg = 3.0;            ///< unit roll [°]
    double mountingYaw_deg = 0.0;     ///< which sensor axis is frontal (0: +x)
    double startAzimuth_deg = 0.0;    ///< initial body azimuth, clockwise from north
    double stepDuration_s = 0.55;     ///< mean forward step duration [s]
    double durationVariation = 0.08;  ///< relative std of step duration
    double amplitudeVariation = 0.15; ///< relative std of step amplitude
    double initialStand_s = 3.0;      ///< stand still before walking (for tilt and references) [s]
    AccelSettings acc;
    GyroSettings gyro;
    MagneticSettings mag;
    std::vector<Dipole> dipoles;
    std::vector<Segment> segments;
};

struct TruthTrackPoint {
    double time_s = 0.0, east_m = 0.0, north_m = 0.0, azimuth_deg = 0.0;
};

struct SimulatedWalk {
    Recording recording;  ///< native-ready; recording.truth has steps, azimuths, disturbances
    std::vector<TruthTrackPoint> track;  ///< at every sample
    std::vector<TimeInterval> disturbances;
};

/// Names of the built-in scenarios: "parking-loop", "calibration-circle",
/// "lateral", "backward", "mixed", "stand-still".
std::vector<std::string> scenarioNames();

/// The scripted settings of a named scenario for `seed` (throws
/// std::invalid_argument for an unknown name). Random parts (hard iron, tilt,
/// walker) are drawn from the seed, so the same seed gives the same walk.
ScenarioSettings scenario(const std::string& name, std::uint64_t seed);

/// Generates the walk. Deterministic for the same settings.
SimulatedWalk simulate(const ScenarioSettings& settings);

/// Writes recording.csv, truth_steps.csv, truth_track.csv and
/// truth_disturbances.csv into `folder` (created if needed), atomically.
void writeSimulation(const SimulatedWalk& walk, const std::string& folder);

}  // namespace pednav::sim
