// Options shared by `emulate` and `record` (docs/protocol.md, docs/cli.md).
#pragma once

#include <sstream>
#include <string>

#include "cli_common.hpp"
#include "pednav/core/protocol.hpp"

namespace pednav::cli {

/// --protocol P, --mapping FILE (csv), --raw-scale acc=A,gyro=G,mag=M and --rate HZ (raw).
inline ProtocolOptions protocolOptions(const Args& a) {
    ProtocolOptions o;
    o.name = a.get("--protocol");
    if (o.name.empty()) throw UsageError("--protocol P is required (pns-ascii, raw, csv, cobs)");
    bool known = false;
    for (const auto& n : protocolNames()) known = known || n == o.name;
    if (!known) throw UsageError("unknown --protocol '" + o.name + "' (pns-ascii, raw, csv, cobs)");
    o.mappingFile = a.get("--mapping");
    if (o.name == "csv" && o.mappingFile.empty())
        throw UsageError("--protocol csv needs --mapping FILE");
    if (a.has("--raw-scale")) {
        std::stringstream ss(a.get("--raw-scale"));
        std::string item;
        while (std::getline(ss, item, ',')) {
            const auto eq = item.find('=');
            double v = 0;
            if (eq == std::string::npos || !parseDouble(item.substr(eq + 1), v) || !(v > 0))
                throw UsageError("--raw-scale: '" + item + "' is not SENSOR=FACTOR (> 0)");
            const std::string k = item.substr(0, eq);
            if (k == "acc")
                o.raw.acc = v;
            else if (k == "gyro")
                o.raw.gyro = v;
            else if (k == "mag")
                o.raw.mag = v;
            else
                throw UsageError("--raw-scale: unknown sensor '" + k + "' (acc, gyro, mag)");
        }
    }
    o.raw.rate_hz = a.getDouble("--rate", 0.0);
    if (o.raw.rate_hz < 0) throw UsageError("--rate must be >= 0");
    return o;
}

}  // namespace pednav::cli
