// Unit conversion to PedNav's canonical units (docs/formats.md §Units).
// Private to pednav_core. Pure C++17.
#pragma once

#include <optional>
#include <string>

#include "pednav/core/recording.hpp"

namespace pednav {

/// Factor that converts a value in `unit` to canonicalUnit(kind), e.g. "g" → 9.80665 for
/// acceleration, "deg/s" → π/180 for angular rate, "gauss" → 100 for the magnetic field,
/// "Pa" → 0.01 for pressure. Unit names are matched ASCII-case-insensitively within the kind
/// (so "G" is gravity for acc and gauss for mag); "" means the canonical unit. Returns nullopt
/// for a unit that is unknown for this kind (the caller decides: the magnetic field keeps an
/// unknown unit as-is, see docs/formats.md §Generic CSV).
std::optional<double> unitFactor(ChannelKind kind, const std::string& unit);

/// Seconds per `unit` for time columns: "s", "ms", "us"/"µs", "ns" (also "sec", "min").
std::optional<double> timeUnitFactor(const std::string& unit);

/// ASCII lower-case copy (bytes ≥ 0x80 untouched, so "µT" stays intact).
std::string asciiLower(const std::string& s);

}  // namespace pednav
