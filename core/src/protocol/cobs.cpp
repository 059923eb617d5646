// The `cobs` binary protocol: COBS(payload + CRC-16/CCITT-FALSE) 0x00 (docs/protocol.md §cobs).
#include <cstring>
#include <vector>

#include "protocol_support.hpp"

namespace pednav::detail {

namespace {

constexpr std::size_t kPayload = 4 + 4 * kLinkChannelCount;  // time + 10 channels, float32 LE
constexpr std::size_t kFrame = kPayload + 2;                 // + CRC, little-endian

float readF32(const std::uint8_t* p) {
    std::uint32_t u = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
                      std::uint32_t(p[3]) << 24;
    float f;
    std::memcpy(&f, &u, 4);
    return f;
}

void writeF32(std::uint8_t* p, float f) {
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
}

class CobsDecoder : public FrameDecoder {
  protected:
    void decode(const std::uint8_t* data, std::size_t n, double host,
                std::vector<LinkSample>& out) override {
        for (std::size_t i = 0; i < n; ++i) {
            const std::uint8_t b = data[i];
            if (b == 0) {
                if (overflow_)
                    overflow_ = false;
                else if (!buf_.empty())
                    finish(host, out);
                buf_.clear();
                continue;
            }
            if (overflow_) {
                ++counters_.bytesDropped;
                continue;
            }
            if (buf_.size() >= kMaxFrame) {
                counters_.bytesDropped += buf_.size() + 1;
                ++counters_.malformedFrames;
                problem("no frame delimiter within 512 bytes");
                buf_.clear();
                overflow_ = true;
                continue;
            }
            buf_.push_back(b);
        }
    }
    std::size_t pendingBytes() const override { return buf_.size(); }
    void clearPending() override {
        buf_.clear();
        overflow_ = false;
    }

  private:
    void finish(double host, std::vector<LinkSample>& out) {
        // A chunk that does not decode to a whole frame is garbage (or a frame cut by it):
        // its bytes are dropped.
        if (!cobsDecode(buf_.data(), buf_.size(), frame_) || frame_.size() != kFrame) {
            counters_.bytesDropped += buf_.size();
            problem("a delimited chunk is not a frame (" + std::to_string(buf_.size()) + " bytes)");
            return;
        }
        const std::uint16_t want =
            static_cast<std::uint16_t>(frame_[kPayload] | frame_[kPayload + 1] << 8);
        const std::uint16_t got = crc16CcittFalse(frame_.data(), kPayload);
        if (want != got) {
            ++counters_.badChecksums;
            counters_.bytesDropped += buf_.size();
            problem("bad CRC");
            return;
        }
        LinkSample s;
        s.hostTime_s = host;
        s.deviceTime_s = readF32(frame_.data());
        for (std::size_t c = 0; c < kLinkChannelCount; ++c)
            s.values[c] = readF32(frame_.data() + 4 + 4 * c);
        ++counters_.goodFrames;
        out.push_back(s);
    }

    std::vector<std::uint8_t> buf_, frame_;
    bool overflow_ = false;
};

class CobsEncoder : public FrameEncoder {
  public:
    void encode(const LinkSample& s, std::string& out) const override { write(s, out, false); }
    void encodeCorrupt(const LinkSample& s, std::string& out) const override {
        write(s, out, true);
    }
    void garbage(const std::uint8_t* r, std::size_t n, std::string& out) const override {
        for (std::size_t i = 0; i < n; ++i) out.push_back(r[i] == 0 ? '\x55' : char(r[i]));
        out.push_back('\0');  // ends the garbage as a chunk of its own
    }

  private:
    static void write(const LinkSample& s, std::string& out, bool corrupt) {
        std::uint8_t f[kFrame];
        writeF32(f, static_cast<float>(s.deviceTime_s));
        for (std::size_t c = 0; c < kLinkChannelCount; ++c)
            writeF32(f + 4 + 4 * c, static_cast<float>(s.values[c]));
        std::uint16_t crc = crc16CcittFalse(f, kPayload);
        if (corrupt) crc ^= 0x0101;
        f[kPayload] = static_cast<std::uint8_t>(crc & 0xFF);
        f[kPayload + 1] = static_cast<std::uint8_t>(crc >> 8);
        cobsEncode(f, kFrame, out);
        out.push_back('\0');
    }
};

}  // namespace

std::unique_ptr<FrameDecoder> makeCobsDecoder() {
    return std::make_unique<CobsDecoder>();
}
std::unique_ptr<FrameEncoder> makeCobsEncoder() {
    return std::make_unique<CobsEncoder>();
}

}  // namespace pednav::detail
