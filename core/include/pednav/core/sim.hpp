// The walk simulator: physically grounded walks with exact ground truth (issue 2).
// Gait morphology follows pns-method.md §4-§6; sensors follow §1 and §10-11.
//
// Frames (pns-method.md §2). World: local east/north/up (ENU) in metres, origin
// at the start of the walk. Walking (body) frame: x frontal, y lateral
// (positive to the left), z up. Azimuth: clockwise from north. Sensor frame:
// the unit's own axes; it is turned on the body by the mounting yaw, then tilted
// (pitch about the body's lateral axis, roll about its frontal axis). All
// sensors are right-handed: a clockwise turn (azimuth increasing) gives a
// negative rate about the up axis.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"

namespace pednav::sim {

/// Earth field and unit errors. Defaults: Lausanne-like field (2020 model
/// values rounded): 47.5 µT total, inclination 63°, declination +2.5°.
/// Measured field = scale ∘ (field in the sensor frame) + hardIron + noise.
struct MagneticSettings {
    double fieldIntensity_uT = 47.5;
    double inclination_deg = 63.0;            ///< dip, positive downward
    double declination_deg = 2.5;             ///< magnetic north east of true north
    double hardIron_uT[3] = {0.0, 0.0, 0.0};  ///< power-on bias in the sensor frame
    double scale[3] = {1.0, 1.0, 1.0};        ///< per-axis scale factor
    double noise_uT = 0.3;                    ///< white noise std per axis [µT]
    /// A sample is disturbed when the summed dipole field at the sensor exceeds
    /// this norm [µT] (default 2 µT); gives truth.disturbances.
    double disturbanceThreshold_uT = 2.0;
};

/// 3-axis gyroscope in the sensor frame, scale factor 1 (pns-method.md §11).
struct GyroSettings {
    double bias_dps = 0.5;                         ///< initial bias about the sensor z axis [°/s]
    double biasX_dps = 0.0;                        ///< initial bias about the sensor x axis [°/s]
    double biasY_dps = 0.0;                        ///< initial bias about the sensor y axis [°/s]
    double biasRandomWalk_dps_per_sqrt_s = 0.005;  ///< bias drift density [°/s/√s], each axis
    double noise_dps = 0.1;                        ///< white noise std per sample [°/s]
};

struct AccelSettings {
    double noise_ms2 = 0.05;       ///< white noise std per axis and sample [m/s²]
    double gravity_ms2 = 9.80665;  ///< local gravity [m/s²] (default: standard gravity)
};

/// Shape and size of the gait signals (pns-method.md §4, §6). Amplitudes are
/// peak values of the unit waveforms for a step of mean amplitude; the
/// per-step variation multiplies them. Phases are fractions of the step,
/// counted from the step start (frontal or lateral minimum at double support).
struct GaitSettings {
    double forwardFrontal_ms2 = 1.7;    ///< forward step, frontal oscillation [m/s²]
    double forwardVertical_ms2 = 2.5;   ///< forward step, vertical oscillation [m/s²]
    double forwardSway_ms2 = 0.5;       ///< forward/backward, lateral sway once per stride [m/s²]
    double backwardFrontal_ms2 = 1.4;   ///< backward step, frontal [m/s²]
    double backwardVertical_ms2 = 2.0;  ///< backward step, vertical [m/s²]
    double lateralLateral_ms2 = 1.4;    ///< lateral step, lateral oscillation [m/s²]
    double lateralVertical_ms2 = 1.3;   ///< lateral step, vertical (two rises per step) [m/s²]
    double lateralFrontal_ms2 = 0.2;    ///< lateral step, residual frontal [m/s²]
    /// Forward step: phase of the frontal maximum (push before heel strike);
    /// the frontal rises slowly from the start and falls steeply to the next start.
    double forwardFrontalPeakPhase = 0.78;
    /// Forward step: phase of the vertical maximum (loading, just before the
    /// frontal minimum). Backward steps are the time reverse: 1 − these phases.
    double forwardVerticalPeakPhase = 0.94;
    double pushOffBump = 0.2;  ///< relative push-off shoulder after the start (phase 0.14)
    /// Left step: phase of the lateral maximum (steep rise, slow fall). Right
    /// steps are the time reverse (slow rise to 1 − this, steep fall).
    double lateralPeakPhase = 0.25;
    double heelStrike_ms2 = 1.2;  ///< vertical heel-strike transient at each double support [m/s²]
    double trunkPitch_deg = 1.0;  ///< trunk pitch oscillation, once per step [°]
    double trunkRoll_deg = 1.5;   ///< trunk roll oscillation [°]
    double trunkYaw_deg = 2.0;    ///< trunk yaw oscillation, once per stride [°]
    /// The trunk pitches into the frontal acceleration a of the mean path (starting,
    /// stopping, reversing) by atan(accelerationLean · a / g): 1 is a rigid inverted pendulum,
    /// whose frontal accelerometer does not see its own acceleration; 0 keeps the trunk
    /// upright. The default, 0.84, is what IPOL's lower backs lean at their starts (0.61 at
    /// their stops: decelerationLean; docs/validation.md, "Does the trunk lean into its
    /// acceleration?" and "The leaning walker as the default"); lateral accelerations
    /// (turns, sidesteps) keep the trunk upright [fraction, 0-1].
    double accelerationLean = 0.84;
    /// The same while the walker slows down (the frontal acceleration against the motion);
    /// negative: accelerationLean. Default 0.61, IPOL's stops [fraction, 0-1, or negative].
    double decelerationLean = 0.61;
    /// 0: the mean path is a quintic through the step boundaries, at rest at the bout's ends
    /// and at direction changes, with no acceleration at any step boundary. > 0: each step's
    /// mean velocity smoothed by a raised-cosine kernel of this half-width, so the walker
    /// starts moving this long before the first step (the weight shift) and the speed builds
    /// up over the first steps [s].
    double pathSmoothing_s = 0.0;
};

/// A magnetic dipole along the route (a car): B = μ0/(4π)·(3(m·r̂)r̂ − m)/r³.
/// Either at an absolute position (segment < 0) or route-relative: `along_m`
/// metres along walking segment `segment` of the actual simulated path and
/// `side_m` to the right of the direction of motion (negative: left).
struct Dipole {
    double east_m = 0.0, north_m = 0.0, up_m = 0.5;
    double moment_Am2 = 200.0;  ///< magnetic moment [A·m²]
    double azimuth_deg = 0.0,
           inclination_deg = 0.0;  ///< moment direction (inclination positive down)
    int segment = -1;              ///< route-relative placement when >= 0 (index into segments)
    double along_m = 0.0;          ///< distance along that segment [m]
    double side_m = 0.0;           ///< offset to the right of the motion [m]
};

/// One segment of a scripted walk. Consecutive Walk and walked Turn segments
/// form one continuous bout; Stand and on-the-spot Turn segments stop it.
struct Segment {
    enum class Kind { Walk, Turn, Stand };
    Kind kind = Kind::Walk;
    StepType stepType = StepType::Forward;  ///< for Walk
    /// Walk: number of steps. Walked Turn: forward steps over which the turn is
    /// spread (0: one step per 30°, at least 2).
    int steps = 0;
    double turn_deg = 0.0;         ///< for Turn (clockwise positive), walked or on the spot
    bool turnWhileWalking = true;  ///< for Turn: spread over forward steps
    /// Stand: duration. On-the-spot Turn: duration (0: from spotTurnRate_dps, at least 1 s).
    double duration_s = 0.0;
    double stepLengthFactor = 1.0;  ///< scales the step length of this segment
};

struct ScenarioSettings {
    std::string name = "custom";  ///< scenario name, for the metadata
    std::uint64_t seed = 1;
    double rate_hz = 100.0;  ///< output sample rate [Hz]
    double walkerHeight_m = 1.75;
    double tilt_deg = 15.0;  ///< unit tilt on the trunk (pitch, positive leaning forward) [°]
    double roll_deg = 3.0;   ///< unit roll [°]
    double mountingYaw_deg = 0.0;  ///< which sensor axis is frontal: (cos, sin) of it in the sensor
                                   ///< x-y plane (0: +x, 90: +y)
    double startAzimuth_deg = 0.0;         ///< initial body azimuth, clockwise from north
    double stepDuration_s = 0.55;          ///< mean forward step duration [s]
    double backwardDurationFactor = 1.15;  ///< backward step duration / forward
    double lateralStepDuration_s = 0.9;    ///< mean lateral step duration [s] (pns-method.md §5)
    double durationVariation = 0.08;       ///< relative std of step duration
    double amplitudeVariation = 0.15;      ///< relative std of step amplitude (independent part)
    /// Relative std of step length. The vertical amplitude also scales with
    /// (L/L̄)^4, so that L ∝ (a_max − a_min)^(1/4) holds (pns-method.md §9).
    double lengthVariation = 0.04;
    double stepLengthPerHeight = 0.41;  ///< forward step length / walker height
    double backwardLengthFactor = 0.6;  ///< backward step length / forward
    double lateralLengthFactor = 0.5;   ///< lateral step length / forward
    /// First and last step of a bout, and the steps on either side of a change of
    /// direction of motion, are this much shorter; their neighbours half as much.
    double boutEndLengthFactor = 0.45;
    double sensorHeightPerHeight = 0.55;  ///< unit height above ground / walker height
    double spotTurnRate_dps = 60.0;       ///< mean rate of an on-the-spot turn [°/s]
    double initialStand_s = 3.0;  ///< stand still before walking (for tilt and references) [s]
    double finalStand_s = 2.0;    ///< stand still after the last segment [s]
    AccelSettings acc;
    GyroSettings gyro;
    MagneticSettings mag;
    GaitSettings gait;
    std::vector<Dipole> dipoles;
    std::vector<Segment> segments;
};

/// Truth at one sample.
struct TruthTrackPoint {
    double time_s = 0.0, east_m = 0.0, north_m = 0.0, azimuth_deg = 0.0;
    /// Attitude of the sensor: the unit quaternion (w, x, y, z) rotating sensor
    /// vectors into ENU.
    double attitude[4] = {1.0, 0.0, 0.0, 0.0};
    double gyroBias_rps[3] = {0.0, 0.0, 0.0};  ///< true gyro bias in the sensor frame [rad/s]
    /// Kinematic acceleration of the trunk in the walking frame (frontal,
    /// lateral, up), without gravity, trunk tilt and noise [m/s²].
    double walkAcc_ms2[3] = {0.0, 0.0, 0.0};
    double disturbance_uT = 0.0;  ///< norm of the dipole field at the sensor [µT]
};

struct SimulatedWalk {
    Recording
        recording;  ///< native-ready; recording.truth has steps, positions, azimuths, disturbances
    std::vector<TruthTrackPoint> track;  ///< at every sample
    std::vector<TimeInterval> disturbances;
    std::vector<Dipole> dipoles;  ///< the dipoles with their resolved absolute positions
};

/// Names of the built-in scenarios: "parking-loop", "calibration-circle",
/// "lateral", "backward", "mixed", "stand-still".
std::vector<std::string> scenarioNames();

/// The scripted settings of a named scenario for `seed` (throws
/// std::invalid_argument for an unknown name). Random parts (hard iron, tilt,
/// walker) are drawn from the seed, so the same seed gives the same walk.
ScenarioSettings scenario(const std::string& name, std::uint64_t seed);

/// Generates the walk. Deterministic for the same settings. Throws
/// std::invalid_argument for unusable settings.
SimulatedWalk simulate(const ScenarioSettings& settings);

/// The field of `dipole` (at its absolute position) at the ENU point `p` [µT, ENU].
std::array<double, 3> dipoleField_uT(const Dipole& dipole, double east_m, double north_m,
                                     double up_m);

/// Writes recording.csv, truth_steps.csv, truth_track.csv and
/// truth_disturbances.csv into `folder` (created if needed), atomically.
void writeSimulation(const SimulatedWalk& walk, const std::string& folder);

}  // namespace pednav::sim
