#include "units.hpp"

#include <cmath>
#include <initializer_list>

namespace pednav {

namespace {

constexpr double kStandardGravity = 9.80665;  // m/s² per g (CGPM 1901)
constexpr double kPi = 3.14159265358979323846;

struct Alias {
    const char* name;
    double factor;
};

std::optional<double> lookup(const std::string& unit, std::initializer_list<Alias> table) {
    const std::string u = asciiLower(unit);
    for (const Alias& a : table)
        if (u == a.name) return a.factor;
    return std::nullopt;
}

}  // namespace

std::string asciiLower(const std::string& s) {
    std::string out = s;
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    return out;
}

std::optional<double> unitFactor(ChannelKind kind, const std::string& unit) {
    if (unit.empty()) return 1.0;
    // "\xc2\xb5" is U+00B5 MICRO SIGN, "\xce\xbc" U+03BC GREEK SMALL LETTER MU.
    switch (kind) {
        case ChannelKind::Acceleration:
            return lookup(unit, {{"m/s^2", 1.0},
                                 {"m/s2", 1.0},
                                 {"m/s\xc2\xb2", 1.0},
                                 {"m s^-2", 1.0},
                                 {"mps2", 1.0},
                                 {"g", kStandardGravity},
                                 {"g0", kStandardGravity},
                                 {"gee", kStandardGravity},
                                 {"mg", kStandardGravity * 1e-3},
                                 {"cm/s^2", 0.01},
                                 {"cm/s2", 0.01}});
        case ChannelKind::AngularRate:
            return lookup(unit, {{"rad/s", 1.0},
                                 {"mrad/s", 1e-3},
                                 {"deg/s", kPi / 180.0},
                                 {"degree/s", kPi / 180.0},
                                 {"degrees/s", kPi / 180.0},
                                 {"dps", kPi / 180.0},
                                 {"\xc2\xb0/s", kPi / 180.0},
                                 {"mdeg/s", kPi / 180.0e3},
                                 {"mdps", kPi / 180.0e3},
                                 {"rpm", 2.0 * kPi / 60.0}});
        case ChannelKind::MagneticField:
            return lookup(unit, {{"ut", 1.0},
                                 {"\xc2\xb5t", 1.0},
                                 {"\xce\xbct", 1.0},
                                 {"microtesla", 1.0},
                                 {"nt", 1e-3},
                                 {"mt", 1e3},
                                 {"t", 1e6},
                                 {"tesla", 1e6},
                                 {"gauss", 100.0},
                                 {"g", 100.0},
                                 {"gs", 100.0},
                                 {"mg", 0.1},
                                 {"mgauss", 0.1},
                                 {"milligauss", 0.1}});
        case ChannelKind::Pressure:
            return lookup(unit, {{"hpa", 1.0},
                                 {"mbar", 1.0},
                                 {"millibar", 1.0},
                                 {"pa", 0.01},
                                 {"kpa", 10.0},
                                 {"bar", 1000.0},
                                 {"atm", 1013.25},
                                 {"mmhg", 1.333223874},
                                 {"psi", 68.94757293}});
    }
    return std::nullopt;
}

std::optional<double> timeUnitFactor(const std::string& unit) {
    return lookup(unit, {{"s", 1.0},
                         {"sec", 1.0},
                         {"seconds", 1.0},
                         {"ms", 1e-3},
                         {"us", 1e-6},
                         {"\xc2\xb5s", 1e-6},
                         {"\xce\xbcs", 1e-6},
                         {"ns", 1e-9},
                         {"min", 60.0}});
}

}  // namespace pednav
