// The built-in scenarios of the walk simulator (pns-method.md §14-§15).
#include <cmath>
#include <random>
#include <stdexcept>

#include "pednav/core/sim.hpp"
#include "sim/gait.hpp"

namespace pednav::sim {
namespace {

using detail::kPi;

/// FNV-1a of the scenario name, so that scenarios sharing a seed draw differently.
std::uint64_t nameHash(const std::string& name) {
    std::uint64_t h = 1469598103934665603ull;
    for (unsigned char c : name) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

Segment walk(StepType type, int steps, double lengthFactor = 1.0) {
    Segment s;
    s.kind = Segment::Kind::Walk;
    s.stepType = type;
    s.steps = steps;
    s.stepLengthFactor = lengthFactor;
    return s;
}

Segment walkedTurn(double deg, int steps, double lengthFactor = 1.0) {
    Segment s;
    s.kind = Segment::Kind::Turn;
    s.turn_deg = deg;
    s.turnWhileWalking = true;
    s.steps = steps;
    s.stepLengthFactor = lengthFactor;
    return s;
}

Segment spotTurn(double deg) {
    Segment s;
    s.kind = Segment::Kind::Turn;
    s.turn_deg = deg;
    s.turnWhileWalking = false;
    return s;
}

Segment stand(double seconds) {
    Segment s;
    s.kind = Segment::Kind::Stand;
    s.duration_s = seconds;
    return s;
}

class Draw {
  public:
    explicit Draw(std::uint64_t seed) : rng_(seed) {}
    double uniform(double a, double b) {
        return std::uniform_real_distribution<double>(a, b)(rng_);
    }
    int integer(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng_); }
    bool coin() { return uniform(0.0, 1.0) < 0.5; }

  private:
    std::mt19937_64 rng_;
};

/// The walker, the unit on the trunk and its power-on errors, from the seed.
void drawCommon(ScenarioSettings& s, Draw& d) {
    s.walkerHeight_m = d.uniform(1.55, 1.95);
    // Tilt of the unit on the trunk: at most 30° in all (pns-method.md §1).
    s.tilt_deg = d.uniform(0.0, 28.0) * (d.coin() ? 1.0 : -1.0);
    s.roll_deg = d.uniform(-5.0, 5.0);
    s.mountingYaw_deg = 0.0;
    s.stepDuration_s = d.uniform(0.50, 0.60);
    s.lateralStepDuration_s = d.uniform(0.85, 0.95);
    const double strength = d.uniform(0.85, 1.15);  // how vigorously this walker walks
    GaitSettings& g = s.gait;
    for (double* a : {&g.forwardFrontal_ms2, &g.forwardVertical_ms2, &g.forwardSway_ms2,
                      &g.backwardFrontal_ms2, &g.backwardVertical_ms2, &g.lateralLateral_ms2,
                      &g.lateralVertical_ms2, &g.lateralFrontal_ms2})
        *a *= strength;
    for (int k = 0; k < 3; ++k) {
        s.mag.hardIron_uT[k] = d.uniform(-30.0, 30.0);
        s.mag.scale[k] = d.uniform(0.92, 1.08);
    }
    s.gyro.bias_dps = d.uniform(-1.0, 1.0);
    s.gyro.biasX_dps = d.uniform(-1.0, 1.0);
    s.gyro.biasY_dps = d.uniform(-1.0, 1.0);
    s.startAzimuth_deg = d.uniform(0.0, 360.0);
}

/// The published experiment (pns-method.md §15): a 100 m × 30 m loop (≈ 260 m)
/// walked clockwise, parked cars along the second 100 m line.
void parkingLoop(ScenarioSettings& s, Draw& d) {
    s.startAzimuth_deg = 0.0;
    s.initialStand_s = 5.0;
    s.finalStand_s = 3.0;
    const double L = s.stepLengthPerHeight * s.walkerHeight_m;
    const int turnSteps = 4;
    // A walked 90° corner of 4 steps is an arc of radius r: the straight parts
    // are shortened so that the loop closes on a 100 m × 30 m rectangle.
    const double r = turnSteps * L / (0.5 * kPi);
    auto steps = [&](double metres) {
        return std::max(1, static_cast<int>(std::lround(metres / L)));
    };
    s.segments = {
        walk(StepType::Forward, steps(100.0 - r + 0.4 * L)),  // 0: first line, north
        walkedTurn(90.0, turnSteps),                          // 1
        walk(StepType::Forward, steps(30.0 - 2.0 * r)),       // 2: east
        walkedTurn(90.0, turnSteps),                          // 3
        walk(StepType::Forward, steps(100.0 - 2.0 * r)),      // 4: second line, south, cars
        walkedTurn(90.0, turnSteps),                          // 5
        walk(StepType::Forward, steps(30.0 - r + 0.4 * L)),   // 6: west, back to the start
        spotTurn(90.0),                                       // 7: face north again
    };
    // A car park row along the second line (pns-method.md §15: "strong
    // disturbances from cars on the second line"): one side of the path, a car
    // every ~5 m (a few empty bays), 1-2.5 m from the path, moments of several
    // hundred A·m². Cars parked side by side in a row share their orientation
    // (long axis across the row: the line heads south, so east-west), so
    // their fields add up and pull the compass systematically (tens of metres
    // of compass-only error over the loop) instead of averaging out.
    const double line2_m = steps(100.0 - 2.0 * r) * L;
    const double side = d.coin() ? 1.0 : -1.0;
    const double rowAzimuth_deg = (d.coin() ? 90.0 : 270.0) + d.uniform(-25.0, 25.0);
    const double rowInclination_deg = d.uniform(-30.0, 30.0);
    for (double a = 6.0 + d.uniform(0.0, 2.0); a < line2_m - 8.0; a += d.uniform(4.5, 5.5)) {
        if (d.uniform(0.0, 1.0) < 0.15) continue;  // empty bay
        Dipole c;
        c.segment = 4;
        c.along_m = a;
        c.side_m = side * d.uniform(1.0, 2.5);
        c.up_m = d.uniform(0.4, 0.8);
        c.moment_Am2 = d.uniform(300.0, 900.0);
        c.azimuth_deg = rowAzimuth_deg + d.uniform(-15.0, 15.0);
        c.inclination_deg = rowInclination_deg + d.uniform(-10.0, 10.0);
        s.dipoles.push_back(c);
    }
}

/// Start-of-walk compass calibration (pns-method.md §14): stand, walk a small
/// circle once or twice turning slowly, then a short straight walk.
void calibrationCircle(ScenarioSettings& s, Draw& d) {
    s.initialStand_s = 5.0;
    s.finalStand_s = 3.0;
    const double lengthFactor = 0.75;  // shorter steps on a tight circle
    const double L = s.stepLengthPerHeight * s.walkerHeight_m * lengthFactor;
    const int turns = d.coin() ? 1 : 2;
    const double radius = d.uniform(2.0, 3.0);
    const int n = static_cast<int>(std::lround(turns * 2.0 * kPi * radius / L));
    s.segments = {
        walkedTurn((d.coin() ? 360.0 : -360.0) * turns, n, lengthFactor),
        walk(StepType::Forward, d.integer(12, 18)),
    };
}

StepType side(bool left) {
    return left ? StepType::Left : StepType::Right;
}

/// Forward walking with sideways bouts to avoid obstacles (pns-method.md §4).
void lateral(ScenarioSettings& s, Draw& d) {
    bool left = d.coin();
    auto fwd = [&] { return walk(StepType::Forward, d.integer(6, 10)); };
    auto sidestep = [&] {
        const Segment seg = walk(side(left), d.integer(3, 6));
        left = !left;
        return seg;
    };
    s.segments = {fwd(),      sidestep(),
                  fwd(),      sidestep(),
                  fwd(),      walkedTurn(90.0, 3),
                  fwd(),      stand(2.0),
                  sidestep(), fwd(),
                  sidestep(), fwd(),
                  sidestep(), walk(StepType::Forward, 8)};
}

/// Forward and backward bouts.
void backward(ScenarioSettings& s, Draw& d) {
    auto n = [&](int a) { return d.integer(a - 2, a + 2); };
    s.segments = {walk(StepType::Forward, n(12)),
                  walk(StepType::Backward, n(6)),
                  walk(StepType::Forward, n(10)),
                  walk(StepType::Backward, n(8)),
                  stand(2.0),
                  walk(StepType::Backward, n(5)),
                  walk(StepType::Forward, n(10)),
                  spotTurn(180.0),
                  walk(StepType::Forward, n(8)),
                  walk(StepType::Backward, n(4)),
                  walk(StepType::Forward, n(6))};
}

/// All four step types interleaved, with walked and on-the-spot turns.
void mixed(ScenarioSettings& s, Draw& d) {
    auto n = [&](int a) { return d.integer(std::max(2, a - 2), a + 2); };
    const bool left = d.coin();
    s.segments = {walk(StepType::Forward, n(10)),
                  walkedTurn(90.0, 3),
                  walk(StepType::Forward, n(6)),
                  walk(side(left), n(4)),
                  walk(StepType::Forward, n(5)),
                  walk(StepType::Backward, n(4)),
                  walk(StepType::Forward, n(4)),
                  walk(side(!left), n(5)),
                  walkedTurn(-120.0, 4),
                  walk(StepType::Forward, n(8)),
                  stand(2.0),
                  walk(side(left), n(3)),
                  walk(side(!left), n(3)),
                  walk(StepType::Forward, n(6)),
                  spotTurn(90.0),
                  walk(StepType::Backward, n(5)),
                  walk(StepType::Forward, n(8))};
}

}  // namespace

std::vector<std::string> scenarioNames() {
    return {"parking-loop", "calibration-circle", "lateral", "backward", "mixed", "stand-still"};
}

ScenarioSettings scenario(const std::string& name, std::uint64_t seed) {
    ScenarioSettings s;
    s.name = name;
    s.seed = seed;
    Draw d(seed ^ nameHash(name));
    drawCommon(s, d);
    if (name == "parking-loop") {
        parkingLoop(s, d);
    } else if (name == "calibration-circle") {
        calibrationCircle(s, d);
    } else if (name == "lateral") {
        lateral(s, d);
    } else if (name == "backward") {
        backward(s, d);
    } else if (name == "mixed") {
        mixed(s, d);
    } else if (name == "stand-still") {
        s.initialStand_s = 60.0;
        s.finalStand_s = 0.0;
    } else {
        throw std::invalid_argument("unknown scenario '" + name + "'");
    }
    return s;
}

}  // namespace pednav::sim
