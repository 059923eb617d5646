// The walk simulator: plan, kinematics, sensors and truth (pns-method.md §1-§6, §10-11).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "pednav/core/sim.hpp"
#include "sim/gait.hpp"

namespace pednav::sim {
namespace {

/// Duration of the rise and fall of the turn rate [s] (shorter turns: half each).
constexpr double kTurnEdge_s = 1.0;
/// GaitSettings::decelerationLean: the trunk's lean passes from its speeding-up share to its
/// slowing-down share over a·v within ±this of zero [m²/s³].
constexpr double kLeanBlend_m2s3 = 0.05;

using detail::Bout;
using detail::GaitSample;
using detail::kDeg;
using detail::kPi;
using detail::PlannedStep;

/// Heading change from t0 to t1: the rate rises and falls with raised-cosine
/// edges of `edge` seconds and is constant in between (zero rate at both ends).
struct AzimuthRamp {
    double t0 = 0.0, t1 = 0.0, psi0 = 0.0, delta = 0.0;  // [s], [rad]

    /// Fraction of the turn done at t, and the rate [rad/s].
    double fraction(double t, double& rate) const {
        const double span = t1 - t0;
        const double edge = std::min(0.5 * span, kTurnEdge_s);
        const double area = span - edge;  // integral of the unit rate profile
        auto rising = [&](double x) {     // integral of the rising edge from 0 to x
            return 0.5 * x - edge / (2.0 * kPi) * std::sin(kPi * x / edge);
        };
        const double x = std::clamp(t - t0, 0.0, span);
        double e = 1.0, integral = 0.0;
        if (x < edge) {
            e = 0.5 * (1.0 - std::cos(kPi * x / edge));
            integral = rising(x);
        } else if (x > span - edge) {
            const double y = span - x;
            e = 0.5 * (1.0 - std::cos(kPi * y / edge));
            integral = area - rising(y);
        } else {
            integral = 0.5 * edge + (x - edge);
        }
        rate = delta * e / area;
        return integral / area;
    }
};

/// Step-start search window around the nominal knot [fraction of the step].
constexpr double kStartSearch = 0.25;
/// Truth azimuth rate [Hz].
constexpr double kAzimuthRate_hz = 10.0;

struct Plan {
    std::vector<Bout> bouts;
    std::vector<AzimuthRamp> ramps;
    std::vector<TimeInterval> trials, turns;
    double startPsi = 0.0;
    double end_s = 0.0;

    double azimuth(double t, double* rate = nullptr) const {
        if (rate) *rate = 0.0;
        auto it = std::upper_bound(ramps.begin(), ramps.end(), t,
                                   [](double v, const AzimuthRamp& r) { return v < r.t0; });
        if (it == ramps.begin()) return startPsi;
        const AzimuthRamp& r = *(it - 1);
        if (t >= r.t1) return r.psi0 + r.delta;
        double rr = 0.0;
        const double fr = r.fraction(t, rr);
        if (rate) *rate = rr;
        return r.psi0 + r.delta * fr;
    }
};

double clampedNormal(std::mt19937_64& rng, double sigma) {
    if (sigma <= 0.0) return 0.0;
    std::normal_distribution<double> n(0.0, sigma);
    return std::clamp(n(rng), -3.0 * sigma, 3.0 * sigma);
}

std::string fmt(double v, int decimals = 3) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
    return buf;
}

std::string typeLabel(StepType t) {
    return stepTypeName(t);
}

/// Turns the scripted segments into bouts of steps and heading ramps.
Plan makePlan(const ScenarioSettings& s, std::mt19937_64& rng) {
    Plan plan;
    plan.startPsi = s.startAzimuth_deg * kDeg;
    double t = std::max(0.0, s.initialStand_s);
    double psi = plan.startPsi;
    if (t > 0.0) plan.trials.push_back({0.0, t, "stand"});
    bool open = false;
    std::uniform_real_distribution<double> coin(0.0, 1.0);
    const double forwardLength = s.stepLengthPerHeight * s.walkerHeight_m;
    // The walker starts and stops with shorter steps: at both ends of a bout and
    // around a change of the direction of motion (e.g. forward to backward), where
    // the mean path comes to rest at the double support (see Bout::finalize).
    auto closeBout = [&] {
        if (!open) return;
        open = false;
        auto& steps = plan.bouts.back().steps;
        const double f = s.boutEndLengthFactor, f2 = 0.5 * (1.0 + s.boutEndLengthFactor);
        std::vector<double> factor(steps.size(), 1.0);
        auto taper = [&](long k, double v) {
            if (k >= 0 && k < static_cast<long>(steps.size()))
                factor[static_cast<std::size_t>(k)] =
                    std::min(factor[static_cast<std::size_t>(k)], v);
        };
        const long n = static_cast<long>(steps.size());
        for (long k = 0; k <= n; ++k) {
            const bool stop = k == 0 || k == n ||
                              detail::isDirectionChange(steps[static_cast<std::size_t>(k - 1)].type,
                                                        steps[static_cast<std::size_t>(k)].type);
            if (!stop) continue;
            taper(k - 1, f);
            taper(k, f);
            taper(k - 2, f2);
            taper(k + 1, f2);
        }
        for (std::size_t k = 0; k < steps.size(); ++k) steps[k].length_m *= factor[k];
    };
    for (std::size_t i = 0; i < s.segments.size(); ++i) {
        const Segment& seg = s.segments[i];
        const bool walkedTurn = seg.kind == Segment::Kind::Turn && seg.turnWhileWalking;
        const std::string prefix = "segment " + std::to_string(i) + ": ";
        if (seg.kind == Segment::Kind::Stand) {
            closeBout();
            const double d = std::max(0.0, seg.duration_s);
            plan.trials.push_back({t, t + d, prefix + "stand"});
            t += d;
        } else if (seg.kind == Segment::Kind::Turn && !walkedTurn) {
            closeBout();
            const double delta = seg.turn_deg * kDeg;
            double d = seg.duration_s;
            if (d <= 0.0)
                d = std::max(1.0, std::abs(seg.turn_deg) / std::max(1.0, s.spotTurnRate_dps));
            plan.ramps.push_back({t, t + d, psi, delta});
            psi += delta;
            const std::string label = "turn on the spot " + fmt(seg.turn_deg, 1);
            plan.turns.push_back({t, t + d, label});
            plan.trials.push_back({t, t + d, prefix + label});
            t += d;
        } else {
            const StepType type = walkedTurn ? StepType::Forward : seg.stepType;
            if (type == StepType::Unknown)
                throw std::invalid_argument("a walk segment needs a step type");
            int n = seg.steps;
            if (walkedTurn && n <= 0)
                n = std::max(2, static_cast<int>(std::ceil(std::abs(seg.turn_deg) / 30.0)));
            if (n <= 0) continue;
            if (!open) {
                plan.bouts.emplace_back();
                plan.bouts.back().swaySign = coin(rng) < 0.5 ? -1.0 : 1.0;
                open = true;
            }
            const double t0 = t;
            double meanDuration = s.stepDuration_s;
            double length = forwardLength * seg.stepLengthFactor;
            if (type == StepType::Backward) {
                meanDuration *= s.backwardDurationFactor;
                length *= s.backwardLengthFactor;
            } else if (type == StepType::Left || type == StepType::Right) {
                meanDuration = s.lateralStepDuration_s;
                length *= s.lateralLengthFactor;
            }
            for (int j = 0; j < n; ++j) {
                PlannedStep st;
                st.start_s = t;
                st.duration_s = meanDuration * (1.0 + clampedNormal(rng, s.durationVariation));
                st.type = type;
                // Longer-lasting steps are longer: the speed varies by
                // lengthVariation only, much less than the duration. The
                // vertical amplitude follows that length factor to the 4th power
                // (L ∝ range^¼, pns-method.md §9).
                const double ell = 1.0 + clampedNormal(rng, s.lengthVariation);
                st.length_m = length * ell * (st.duration_s / meanDuration);
                st.ampH =
                    std::clamp((1.0 + clampedNormal(rng, s.amplitudeVariation)) * ell, 0.4, 1.8);
                st.ampV = std::clamp(
                    std::pow(ell, 4.0) * (1.0 + clampedNormal(rng, s.amplitudeVariation / 3.0)),
                    0.4, 1.8);
                st.segment = static_cast<int>(i);
                plan.bouts.back().steps.push_back(st);
                t += st.duration_s;
            }
            std::string label = "walk " + typeLabel(type) + " " + std::to_string(n);
            if (walkedTurn) {
                const double delta = seg.turn_deg * kDeg;
                plan.ramps.push_back({t0, t, psi, delta});
                psi += delta;
                label = "turn walking " + fmt(seg.turn_deg, 1);
                plan.turns.push_back({t0, t, label});
            }
            plan.trials.push_back({t0, t, prefix + label});
        }
    }
    closeBout();
    const double fin = std::max(0.0, s.finalStand_s);
    if (fin > 0.0) plan.trials.push_back({t, t + fin, "stand"});
    plan.end_s = t + fin;
    return plan;
}

Eigen::Matrix3d rotX(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rotY(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d rotZ(double a) {
    return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

/// Walking frame to ENU for body azimuth psi (x frontal → (sin ψ, cos ψ, 0)).
Eigen::Matrix3d bodyToWorld(double psi) {
    return rotZ(0.5 * kPi - psi);
}

Mounting mountingFromYaw(double yawDeg) {
    double y = std::fmod(yawDeg, 360.0);
    if (y < 0) y += 360.0;
    auto near = [&](double v) { return std::abs(y - v) < 1e-9 || std::abs(y - v - 360.0) < 1e-9; };
    if (near(0.0)) return Mounting::PlusX;
    if (near(90.0)) return Mounting::PlusY;
    if (near(180.0)) return Mounting::MinusX;
    if (near(270.0)) return Mounting::MinusY;
    return Mounting::Auto;
}

/// The kinematics of the whole walk at any instant.
class Kinematics {
  public:
    Kinematics(const ScenarioSettings& s, const Plan& plan) : s_(s), plan_(plan) {
        // Sensor to body: mounting yaw first (in the sensor plane), then tilt.
        sensorToBody_ =
            rotY(s.tilt_deg * kDeg) * rotX(s.roll_deg * kDeg) * rotZ(-s.mountingYaw_deg * kDeg);
    }

    /// Mean-path position of the walker (ENU horizontal).
    void path(double t, Eigen::Vector2d& p, Eigen::Vector2d& v, Eigen::Vector2d& a) const {
        p.setZero();
        v.setZero();
        a.setZero();
        const auto& bouts = plan_.bouts;
        const double h = s_.gait.pathSmoothing_s;
        if (h > 0.0 && !bouts.empty()) {
            p = bouts.front().knotPosition(0);
            Eigen::Vector2d dp, dv, da;
            for (const auto& b : bouts) {
                b.smoothDisplacement(t, h, dp, dv, da);
                p += dp;
                v += dv;
                a += da;
            }
            return;
        }
        auto it = std::upper_bound(bouts.begin(), bouts.end(), t,
                                   [](double x, const Bout& b) { return x < b.start(); });
        if (it == bouts.begin()) {
            if (!bouts.empty()) p = bouts.front().knotPosition(0);
            return;
        }
        (it - 1)->meanPath(t, p, v, a);
    }

    GaitSample gait(double t) const {
        GaitSample g;
        for (const auto& b : plan_.bouts) {
            if (t < b.influenceStart()) break;
            if (t > b.influenceEnd()) continue;
            const GaitSample x = b.gait(t, s_.gait, s_.rate_hz);
            g.acc += x.acc;
            g.heel += x.heel;
            g.pitch += x.pitch;
            g.roll += x.roll;
            g.yaw += x.yaw;
        }
        return g;
    }

    /// Kinematic acceleration in the walking frame, with or without the heel strikes.
    Eigen::Vector3d walkingAcc(double t, bool heel) const {
        Eigen::Vector2d p, v, a;
        path(t, p, v, a);
        const double psi = plan_.azimuth(t);
        const Eigen::Vector3d meanAcc =
            bodyToWorld(psi).transpose() * Eigen::Vector3d(a.x(), a.y(), 0.0);
        const GaitSample g = gait(t);
        return meanAcc + g.acc + (heel ? g.heel : Eigen::Vector3d::Zero());
    }

    /// Sensor to ENU.
    Eigen::Matrix3d attitude(double t) const {
        const GaitSample g = gait(t);
        return attitude(t, g);
    }
    Eigen::Matrix3d attitude(double t, const GaitSample& g) const {
        Eigen::Vector2d p, v, a;
        path(t, p, v, a);
        return attitude(t, g, v, a);
    }
    /// The same with the mean path's velocity v and acceleration a at t already known.
    Eigen::Matrix3d attitude(double t, const GaitSample& g, const Eigen::Vector2d& v,
                             const Eigen::Vector2d& a) const {
        const double psi = plan_.azimuth(t);
        const Eigen::Matrix3d trunk =
            rotZ(g.yaw) * rotY(g.pitch + leanPitch(psi, v, a)) * rotX(g.roll);
        return bodyToWorld(psi) * trunk * sensorToBody_;
    }

    /// The trunk's pitch into the mean path's frontal acceleration [rad]
    /// (GaitSettings::accelerationLean, decelerationLean): a = g·tan(lean) for 1. Part of the
    /// attitude only: the walking-frame accelerations do not depend on it.
    /// psi: the walking azimuth; v, a: the mean path's velocity and acceleration (ENU).
    double leanPitch(double psi, const Eigen::Vector2d& v, const Eigen::Vector2d& a) const {
        const double cUp = s_.gait.accelerationLean,
                     cDown = s_.gait.decelerationLean < 0.0 ? cUp : s_.gait.decelerationLean;
        if (!(cUp > 0.0 || cDown > 0.0)) return 0.0;
        const Eigen::Matrix3d toBody = bodyToWorld(psi).transpose();
        const double af = (toBody * Eigen::Vector3d(a.x(), a.y(), 0.0)).x();
        const double vf = (toBody * Eigen::Vector3d(v.x(), v.y(), 0.0)).x();
        // Slowing down when a·v < 0; blended over ±kLeanBlend_m2s3 (no jump in attitude
        // where the speed passes through zero with an acceleration, as in a reversal).
        const double slowing = 0.5 * (1.0 - std::tanh(af * vf / kLeanBlend_m2s3));
        const double c = cUp + (cDown - cUp) * slowing;
        return std::atan(c * af / s_.acc.gravity_ms2);
    }

    /// Mean angular rate in the sensor frame between two attitudes (sensor to ENU) dt apart
    /// [rad/s]. A gyro sample is its rate averaged over the sample period (its anti-alias
    /// filter); a point sample of the rate would alias the kinks the trunk's lean takes from
    /// the mean path's jerk, and the integrated attitude would drift from the simulated one
    /// (docs/validation.md, "The simulated gyro").
    static Eigen::Vector3d meanRate(const Eigen::Matrix3d& R0, const Eigen::Matrix3d& R1,
                                    double dt) {
        const Eigen::AngleAxisd d(R0.transpose() * R1);
        return d.axis() * (d.angle() / dt);
    }

  private:
    const ScenarioSettings& s_;
    const Plan& plan_;
    Eigen::Matrix3d sensorToBody_;
};

Eigen::Vector3d earthField(const MagneticSettings& m) {
    const double inc = m.inclination_deg * kDeg, dec = m.declination_deg * kDeg;
    const double h = m.fieldIntensity_uT * std::cos(inc);
    return {h * std::sin(dec), h * std::cos(dec), -m.fieldIntensity_uT * std::sin(inc)};
}

/// Places route-relative dipoles on the simulated mean path.
std::vector<Dipole> resolveDipoles(const ScenarioSettings& s, const Plan& plan) {
    std::vector<Dipole> out = s.dipoles;
    for (auto& d : out) {
        if (d.segment < 0) continue;
        std::vector<Eigen::Vector2d> poly;
        for (const auto& b : plan.bouts) {
            for (int k = 0; k < b.stepCount(); ++k) {
                if (b.steps[static_cast<std::size_t>(k)].segment != d.segment) continue;
                if (poly.empty()) poly.push_back(b.knotPosition(k));
                poly.push_back(b.knotPosition(k + 1));
            }
        }
        if (poly.size() < 2)
            throw std::invalid_argument("dipole on segment " + std::to_string(d.segment) +
                                        ", which has no steps");
        double remaining = std::max(0.0, d.along_m);
        Eigen::Vector2d at = poly.back(), dir = (poly.back() - poly[poly.size() - 2]).normalized();
        for (std::size_t i = 1; i < poly.size(); ++i) {
            const Eigen::Vector2d seg = poly[i] - poly[i - 1];
            const double len = seg.norm();
            if (len <= 0.0) continue;
            if (remaining <= len) {
                dir = seg / len;
                at = poly[i - 1] + remaining * dir;
                remaining = -1.0;
                break;
            }
            remaining -= len;
        }
        const Eigen::Vector2d right(dir.y(), -dir.x());
        const Eigen::Vector2d pos = at + d.side_m * right;
        d.east_m = pos.x();
        d.north_m = pos.y();
        d.segment = -1;
    }
    return out;
}

void checkSettings(const ScenarioSettings& s) {
    auto positive = [](double v, const char* what) {
        if (!(v > 0.0) || !std::isfinite(v))
            throw std::invalid_argument(std::string(what) + " must be positive");
    };
    positive(s.rate_hz, "rate_hz");
    positive(s.walkerHeight_m, "walkerHeight_m");
    positive(s.stepDuration_s, "stepDuration_s");
    positive(s.lateralStepDuration_s, "lateralStepDuration_s");
    positive(s.backwardDurationFactor, "backwardDurationFactor");
    if (s.durationVariation < 0.0 || s.durationVariation > 0.3)
        throw std::invalid_argument("durationVariation must be in [0, 0.3]");
    const auto& g = s.gait;
    if (!(g.forwardFrontalPeakPhase > 0.5 && g.forwardFrontalPeakPhase < 1.0) ||
        !(g.forwardVerticalPeakPhase > 0.5 && g.forwardVerticalPeakPhase < 1.0) ||
        !(g.lateralPeakPhase > 0.0 && g.lateralPeakPhase < 0.5))
        throw std::invalid_argument("gait peak phases out of range");
    if (!(g.accelerationLean >= 0.0 && g.accelerationLean <= 1.0))
        throw std::invalid_argument("accelerationLean must be in [0, 1]");
    if (!(g.decelerationLean <= 1.0) || std::isnan(g.decelerationLean))
        throw std::invalid_argument(
            "decelerationLean must be in [0, 1] (negative: accelerationLean)");
    if (!(g.pathSmoothing_s >= 0.0 && g.pathSmoothing_s <= 2.0))
        throw std::invalid_argument("pathSmoothing_s must be in [0, 2] s");
    if (s.rate_hz * (s.initialStand_s + s.finalStand_s) < 1.0 && s.segments.empty())
        throw std::invalid_argument("empty walk");
}

/// Where the §5 detector puts the start of a step: the minimum of the gait
/// acceleration (frontal for forward/backward steps, lateral for left steps, the
/// mirrored lateral for right ones, whose start is a lateral maximum) near the
/// double-support knot, on the noise-free kinematic signal in the
/// walking frame without the heel-strike transient. Falls back to the knot when
/// the minimum lies on the edge of the search window.
double stepStartTruth(const Kinematics& kin, const PlannedStep& st, double prevDuration) {
    const int axis = (st.type == StepType::Left || st.type == StepType::Right) ? 1 : 0;
    const double sign = st.type == StepType::Right ? -1.0 : 1.0;
    const double half = kStartSearch * std::min(st.duration_s, prevDuration);
    const double dt = 0.0005;
    const int m = static_cast<int>(std::ceil(half / dt));
    double best = 0.0, bestV = 1e300;
    int bestI = 0;
    std::vector<double> vals(static_cast<std::size_t>(2 * m + 1));
    for (int i = -m; i <= m; ++i) {
        const double t = st.start_s + i * dt;
        const double v = sign * kin.walkingAcc(t, false)[axis];
        vals[static_cast<std::size_t>(i + m)] = v;
        if (v < bestV) {
            bestV = v;
            best = t;
            bestI = i;
        }
    }
    if (bestI == -m || bestI == m) return st.start_s;
    // Parabolic refinement.
    const double a = vals[static_cast<std::size_t>(bestI + m - 1)];
    const double b = vals[static_cast<std::size_t>(bestI + m)];
    const double c = vals[static_cast<std::size_t>(bestI + m + 1)];
    const double den = a - 2.0 * b + c;
    if (den > 0.0) best += 0.5 * dt * (a - c) / den;
    return best;
}

double wrapDeg(double deg) {
    double d = std::fmod(deg, 360.0);
    if (d < 0.0) d += 360.0;
    return d;
}

std::string triple(const double v[3], int decimals) {
    return fmt(v[0], decimals) + " " + fmt(v[1], decimals) + " " + fmt(v[2], decimals);
}

}  // namespace

std::array<double, 3> dipoleField_uT(const Dipole& d, double east_m, double north_m, double up_m) {
    const Eigen::Vector3d r(east_m - d.east_m, north_m - d.north_m, up_m - d.up_m);
    const double dist = r.norm();
    if (dist < 1e-6) return {0.0, 0.0, 0.0};
    const double az = d.azimuth_deg * kDeg, inc = d.inclination_deg * kDeg;
    const Eigen::Vector3d m =
        d.moment_Am2 *
        Eigen::Vector3d(std::cos(inc) * std::sin(az), std::cos(inc) * std::cos(az), -std::sin(inc));
    const Eigen::Vector3d rh = r / dist;
    // μ0/(4π) = 1e-7 T·m/A = 0.1 µT·m/A.
    const Eigen::Vector3d b = 0.1 * (3.0 * m.dot(rh) * rh - m) / (dist * dist * dist);
    return {b.x(), b.y(), b.z()};
}

SimulatedWalk simulate(const ScenarioSettings& s) {
    checkSettings(s);
    std::mt19937_64 master(s.seed);
    std::mt19937_64 planRng(master());
    std::mt19937_64 noiseRng(master());

    Plan plan = makePlan(s, planRng);
    {
        Eigen::Vector2d pos = Eigen::Vector2d::Zero();
        for (auto& b : plan.bouts) {
            b.finalize(pos, [&](double t) { return plan.azimuth(t); });
            pos = b.knotPosition(b.stepCount());
        }
    }
    const Kinematics kin(s, plan);

    SimulatedWalk walk;
    walk.dipoles = resolveDipoles(s, plan);
    Recording& rec = walk.recording;
    const std::size_t n = static_cast<std::size_t>(std::floor(plan.end_s * s.rate_hz + 1e-9)) + 1;
    rec.time_s.resize(n);
    for (std::size_t i = 0; i < n; ++i) rec.time_s[i] = static_cast<double>(i) / s.rate_hz;
    Channel& acc = rec.addChannel(ChannelKind::Acceleration,
                                  canonicalUnit(ChannelKind::Acceleration), {"x", "y", "z"});
    Channel& gyr = rec.addChannel(ChannelKind::AngularRate, canonicalUnit(ChannelKind::AngularRate),
                                  {"x", "y", "z"});
    Channel& mag = rec.addChannel(ChannelKind::MagneticField,
                                  canonicalUnit(ChannelKind::MagneticField), {"x", "y", "z"});
    // addChannel may reallocate the channel vector: take the columns afterwards.
    auto& accCols = rec.find(ChannelKind::Acceleration)->axes;
    auto& gyrCols = rec.find(ChannelKind::AngularRate)->axes;
    auto& magCols = rec.find(ChannelKind::MagneticField)->axes;
    (void)acc;
    (void)gyr;
    (void)mag;

    std::normal_distribution<double> unit(0.0, 1.0);
    const Eigen::Vector3d earth = earthField(s.mag);
    const double sensorUp = s.sensorHeightPerHeight * s.walkerHeight_m;
    const double dt = 1.0 / s.rate_hz;
    Eigen::Vector3d bias(s.gyro.biasX_dps * kDeg, s.gyro.biasY_dps * kDeg, s.gyro.bias_dps * kDeg);
    const double walkStep = s.gyro.biasRandomWalk_dps_per_sqrt_s * kDeg * std::sqrt(dt);
    walk.track.resize(n);
    std::vector<bool> disturbed(n, false);
    // The attitude one sample period before the first sample, then the previous sample's.
    Eigen::Matrix3d Rprev = n > 0 ? kin.attitude(rec.time_s[0] - dt) : Eigen::Matrix3d::Identity();
    for (std::size_t i = 0; i < n; ++i) {
        const double t = rec.time_s[i];
        Eigen::Vector2d p, v, a;
        kin.path(t, p, v, a);
        const double psi = plan.azimuth(t);
        const GaitSample g = kin.gait(t);
        const Eigen::Matrix3d rwb = bodyToWorld(psi);
        const Eigen::Vector3d walkAcc =
            rwb.transpose() * Eigen::Vector3d(a.x(), a.y(), 0.0) + g.acc + g.heel;
        const Eigen::Matrix3d R = kin.attitude(t, g, v, a);
        // Specific force: kinematic acceleration minus gravity (g points down).
        const Eigen::Vector3d f =
            R.transpose() * (rwb * walkAcc + Eigen::Vector3d(0.0, 0.0, s.acc.gravity_ms2));
        // The gyro: the mean rate over the sample period ending at t.
        const Eigen::Vector3d w =
            Kinematics::meanRate(Rprev, R, i > 0 ? t - rec.time_s[i - 1] : dt);
        Rprev = R;
        Eigen::Vector3d b = earth;
        Eigen::Vector3d dist = Eigen::Vector3d::Zero();
        for (const auto& d : walk.dipoles) {
            const auto x = dipoleField_uT(d, p.x(), p.y(), sensorUp);
            dist += Eigen::Vector3d(x[0], x[1], x[2]);
        }
        b += dist;
        const Eigen::Vector3d bs = R.transpose() * b;
        for (int k = 0; k < 3; ++k) {
            const std::size_t kk = static_cast<std::size_t>(k);
            accCols[kk][i] = f[k] + s.acc.noise_ms2 * unit(noiseRng);
            gyrCols[kk][i] = w[k] + bias[k] + s.gyro.noise_dps * kDeg * unit(noiseRng);
            magCols[kk][i] =
                s.mag.scale[k] * bs[k] + s.mag.hardIron_uT[k] + s.mag.noise_uT * unit(noiseRng);
        }
        TruthTrackPoint& tp = walk.track[i];
        tp.time_s = t;
        tp.east_m = p.x();
        tp.north_m = p.y();
        tp.azimuth_deg = wrapDeg(psi / kDeg);
        const Eigen::Quaterniond q(R);
        tp.attitude[0] = q.w();
        tp.attitude[1] = q.x();
        tp.attitude[2] = q.y();
        tp.attitude[3] = q.z();
        for (int k = 0; k < 3; ++k) {
            tp.gyroBias_rps[k] = bias[k];
            tp.walkAcc_ms2[k] = walkAcc[k];
        }
        tp.disturbance_uT = dist.norm();
        disturbed[i] = tp.disturbance_uT > s.mag.disturbanceThreshold_uT;
        for (int k = 0; k < 3; ++k) bias[k] += walkStep * unit(noiseRng);
    }

    // Truth.
    GroundTruth& truth = rec.truth;
    truth.stepEvent = TruthStepEvent::Start;  // each truth step is the time its step starts
    truth.positions.push_back(
        {0.0, false, walk.track.front().east_m, walk.track.front().north_m, 0, 0, "start"});
    for (const auto& b : plan.bouts) {
        for (int k = 0; k < b.stepCount(); ++k) {
            const PlannedStep& st = b.steps[static_cast<std::size_t>(k)];
            const double prev =
                k > 0 ? b.steps[static_cast<std::size_t>(k - 1)].duration_s : st.duration_s;
            const double ts = stepStartTruth(kin, st, prev);
            truth.steps.push_back({ts, st.type});
            Eigen::Vector2d p, v, a;
            kin.path(ts, p, v, a);
            truth.positions.push_back({ts, false, p.x(), p.y(), 0, 0, ""});
        }
    }
    truth.positions.push_back({rec.time_s.back(), false, walk.track.back().east_m,
                               walk.track.back().north_m, 0, 0, "end"});
    for (double t = 0.0; t <= rec.time_s.back() + 1e-9; t += 1.0 / kAzimuthRate_hz)
        truth.azimuths.push_back({t, wrapDeg(plan.azimuth(t) / kDeg)});
    for (std::size_t i = 0; i < n; ++i) {
        if (!disturbed[i]) continue;
        std::size_t j = i;
        while (j + 1 < n && disturbed[j + 1]) ++j;
        walk.disturbances.push_back({rec.time_s[i], rec.time_s[j], "dipole"});
        i = j;
    }
    truth.disturbances = walk.disturbances;
    truth.trials = plan.trials;
    truth.turns = plan.turns;

    Metadata& meta = rec.meta;
    meta.sourceFormat = "simulator";
    meta.device = "PedNav simulator (" + s.name + ", seed " + std::to_string(s.seed) + ")";
    meta.nominalRate_hz = s.rate_hz;
    meta.mounting = mountingFromYaw(s.mountingYaw_deg);
    meta.subjectHeight_m = s.walkerHeight_m;
    double bias0[3] = {s.gyro.biasX_dps, s.gyro.biasY_dps, s.gyro.bias_dps};
    meta.extra = {
        {"scenario", s.name},
        {"seed", std::to_string(s.seed)},
        {"tilt_deg", fmt(s.tilt_deg)},
        {"roll_deg", fmt(s.roll_deg)},
        {"mounting_yaw_deg", fmt(s.mountingYaw_deg)},
        {"start_azimuth_deg", fmt(s.startAzimuth_deg)},
        {"gravity_ms2", fmt(s.acc.gravity_ms2, 5)},
        {"field_intensity_uT", fmt(s.mag.fieldIntensity_uT)},
        {"field_inclination_deg", fmt(s.mag.inclination_deg)},
        {"field_declination_deg", fmt(s.mag.declination_deg)},
        {"hard_iron_uT", triple(s.mag.hardIron_uT, 3)},
        {"mag_scale", triple(s.mag.scale, 4)},
        {"gyro_bias_dps", triple(bias0, 4)},
        {"disturbance_threshold_uT", fmt(s.mag.disturbanceThreshold_uT)},
    };
    if (s.gait.accelerationLean > 0.0)
        meta.extra.emplace_back("acceleration_lean", fmt(s.gait.accelerationLean, 2));
    if (s.gait.decelerationLean >= 0.0)
        meta.extra.emplace_back("deceleration_lean", fmt(s.gait.decelerationLean, 2));
    if (s.gait.pathSmoothing_s > 0.0)
        meta.extra.emplace_back("path_smoothing_s", fmt(s.gait.pathSmoothing_s, 2));
    return walk;
}

}  // namespace pednav::sim
