// Protocol factory, checksums and COBS (docs/protocol.md).
#include "pednav/core/protocol.hpp"
#include "pednav/core/recording.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "protocol_support.hpp"

namespace pednav {

LinkSample::LinkSample() {
    values.fill(std::numeric_limits<double>::quiet_NaN());
}

std::vector<std::string> protocolNames() {
    return {"pns-ascii", "raw", "csv", "cobs"};
}

std::size_t FrameDecoder::feed(const std::uint8_t* data, std::size_t n, double hostTime_s,
                               std::vector<LinkSample>& out) {
    const std::size_t before = out.size();
    if (data == nullptr || n == 0) return 0;
    counters_.bytesIn += n;
    decode(data, n, hostTime_s, out);
    return out.size() - before;
}

void FrameDecoder::reset() {
    counters_.bytesDropped += pendingBytes();
    clearPending();
}

std::unique_ptr<FrameDecoder> makeDecoder(const ProtocolOptions& o) {
    if (o.name == "pns-ascii") return detail::makePnsAsciiDecoder();
    if (o.name == "raw") return detail::makeRawDecoder(o.raw);
    if (o.name == "csv") return detail::makeCsvDecoder(o.mappingFile);
    if (o.name == "cobs") return detail::makeCobsDecoder();
    throw std::invalid_argument("unknown protocol '" + o.name + "' (pns-ascii, raw, csv, cobs)");
}

std::unique_ptr<FrameEncoder> makeEncoder(const ProtocolOptions& o) {
    if (o.name == "pns-ascii") return detail::makePnsAsciiEncoder();
    if (o.name == "raw") return detail::makeRawEncoder(o.raw);
    if (o.name == "csv") return detail::makeCsvEncoder(o.mappingFile);
    if (o.name == "cobs") return detail::makeCobsEncoder();
    throw std::invalid_argument("unknown protocol '" + o.name + "' (pns-ascii, raw, csv, cobs)");
}

std::uint8_t nmeaChecksum(const char* data, std::size_t n) {
    std::uint8_t x = 0;
    for (std::size_t i = 0; i < n; ++i) x ^= static_cast<std::uint8_t>(data[i]);
    return x;
}

std::uint16_t crc16CcittFalse(const std::uint8_t* data, std::size_t n) {
    std::uint16_t crc = 0xFFFF;
    for (std::size_t i = 0; i < n; ++i) {
        crc ^= static_cast<std::uint16_t>(data[i] << 8);
        for (int b = 0; b < 8; ++b)
            crc = (crc & 0x8000) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021)
                                 : static_cast<std::uint16_t>(crc << 1);
    }
    return crc;
}

void cobsEncode(const std::uint8_t* data, std::size_t n, std::string& out) {
    std::size_t codePos = out.size();
    out.push_back('\x01');
    std::uint8_t code = 1;
    for (std::size_t i = 0; i < n; ++i) {
        if (data[i] == 0) {
            out[codePos] = static_cast<char>(code);
            codePos = out.size();
            out.push_back('\x01');
            code = 1;
        } else {
            out.push_back(static_cast<char>(data[i]));
            if (++code == 0xFF) {
                out[codePos] = static_cast<char>(code);
                codePos = out.size();
                out.push_back('\x01');
                code = 1;
            }
        }
    }
    out[codePos] = static_cast<char>(code);
}

bool cobsDecode(const std::uint8_t* data, std::size_t n, std::vector<std::uint8_t>& out) {
    out.clear();
    std::size_t i = 0;
    while (i < n) {
        const std::uint8_t code = data[i++];
        if (code == 0) return false;
        for (std::uint8_t k = 1; k < code; ++k) {
            if (i >= n || data[i] == 0) return false;
            out.push_back(data[i++]);
        }
        if (code != 0xFF && i < n) out.push_back(0);
    }
    return true;
}

std::vector<LinkSample> linkSamplesOf(const Recording& rec) {
    std::vector<LinkSample> out(rec.size());
    auto put = [&](ChannelKind kind, const char* axis, std::size_t slot) {
        const Channel* c = rec.find(kind);
        if (!c) return;
        const int k = c->axisIndex(axis);
        if (k < 0) return;
        const auto& col = c->axes[static_cast<std::size_t>(k)];
        for (std::size_t i = 0; i < out.size(); ++i) out[i].values[slot] = col[i];
    };
    for (std::size_t i = 0; i < out.size(); ++i) {
        out[i].deviceTime_s = rec.time_s[i];
        out[i].hostTime_s = rec.hasHostTime() ? rec.hostTime_s[i] : rec.time_s[i];
    }
    const char* xyz[] = {"x", "y", "z"};
    for (std::size_t a = 0; a < 3; ++a) {
        put(ChannelKind::Acceleration, xyz[a], kAccX + a);
        put(ChannelKind::AngularRate, xyz[a], kGyroX + a);
        put(ChannelKind::MagneticField, xyz[a], kMagX + a);
    }
    put(ChannelKind::Pressure, "p", kPressure);
    return out;
}

void ChannelHold::reset() {
    value_.fill(std::numeric_limits<double>::quiet_NaN());
    time_.fill(std::numeric_limits<double>::quiet_NaN());
}

void ChannelHold::remember(std::size_t k, double value, double t) {
    value_[k] = value;
    time_[k] = t;
}

void ChannelHold::apply(LinkSample& s, double t, std::size_t first, std::size_t last) {
    for (std::size_t k = first; k < last && k < kLinkChannelCount; ++k) {
        if (std::isfinite(s.values[k])) {
            remember(k, s.values[k], t);
        } else if (std::isfinite(time_[k]) && std::abs(t - time_[k]) <= hold_s_) {
            s.values[k] = value_[k];
        }
    }
}

}  // namespace pednav
