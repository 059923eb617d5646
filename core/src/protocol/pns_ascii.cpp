// The `pns-ascii` protocol: $PNS,<time_s>,<10 fields>*HH CRLF (docs/protocol.md §pns-ascii).
#include <cstdio>
#include <vector>

#include "protocol_support.hpp"

namespace pednav::detail {

namespace {

constexpr std::string_view kTalker = "PNS";
const char* kHex = "0123456789ABCDEF";

int hexValue(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

class PnsAsciiDecoder : public FrameDecoder {
  protected:
    void decode(const std::uint8_t* data, std::size_t n, double host,
                std::vector<LinkSample>& out) override {
        for (std::size_t i = 0; i < n; ++i) {
            const char ch = static_cast<char>(data[i]);
            if (ch == '$') {
                if (inFrame_) {  // a new start inside a frame: the old one is lost
                    ++counters_.malformedFrames;
                    counters_.bytesDropped += frame_.size() + 1;
                    problem("frame cut by a new '$'");
                }
                inFrame_ = true;
                frame_.clear();
                continue;
            }
            if (!inFrame_) {
                if (ch != '\r' && ch != '\n') ++counters_.bytesDropped;
                continue;
            }
            if (ch == '\r' || ch == '\n') {
                finish(host, out);
                continue;
            }
            if (frame_.size() >= kMaxFrame) {
                ++counters_.malformedFrames;
                counters_.bytesDropped += frame_.size() + 2;
                problem("frame longer than 512 bytes");
                inFrame_ = false;
                frame_.clear();
                continue;
            }
            frame_.push_back(ch);
        }
    }
    std::size_t pendingBytes() const override { return inFrame_ ? frame_.size() + 1 : 0; }
    void clearPending() override {
        inFrame_ = false;
        frame_.clear();
    }

  private:
    void bad(const std::string& why) {
        ++counters_.malformedFrames;
        counters_.bytesDropped += frame_.size() + 1;
        problem(why);
    }

    void finish(double host, std::vector<LinkSample>& out) {
        inFrame_ = false;
        const std::string_view f(frame_);
        const std::size_t star = f.rfind('*');
        if (star == std::string_view::npos || star + 3 != f.size()) {
            bad("no *HH checksum at the end of the frame");
            return;
        }
        const int hi = hexValue(f[star + 1]), lo = hexValue(f[star + 2]);
        if (hi < 0 || lo < 0) {
            bad("checksum is not two hex digits");
            return;
        }
        const std::uint8_t want = static_cast<std::uint8_t>(hi * 16 + lo);
        const std::uint8_t got = nmeaChecksum(f.data(), star);
        if (want != got) {
            ++counters_.badChecksums;
            counters_.bytesDropped += frame_.size() + 1;
            char buf[64];
            std::snprintf(buf, sizeof buf, "bad checksum %02X (computed %02X)", want, got);
            problem(buf);
            return;
        }
        std::string_view body = f.substr(0, star);
        // Fields: PNS, time, 10 values.
        std::size_t field = 0;
        LinkSample s;
        s.hostTime_s = host;
        while (true) {
            const std::size_t comma = body.find(',');
            const std::string_view v = body.substr(0, comma);
            if (field == 0) {
                if (v != kTalker) {
                    bad("not a $PNS sentence");
                    return;
                }
            } else if (field == 1) {
                if (!parseNumber(v, s.deviceTime_s)) {
                    bad("bad time field");
                    return;
                }
            } else if (field - 2 < kLinkChannelCount) {
                if (!v.empty() && !parseNumber(v, s.values[field - 2])) {
                    bad("bad number in field " + std::to_string(field));
                    return;
                }
            } else {
                bad("too many fields");
                return;
            }
            ++field;
            if (comma == std::string_view::npos) break;
            body.remove_prefix(comma + 1);
        }
        if (field != 2 + kLinkChannelCount) {
            bad("expected 12 fields, got " + std::to_string(field));
            return;
        }
        ++counters_.goodFrames;
        out.push_back(s);
    }

    std::string frame_;  // between '$' and the terminator
    bool inFrame_ = false;
};

class PnsAsciiEncoder : public FrameEncoder {
  public:
    void encode(const LinkSample& s, std::string& out) const override { write(s, out, false); }
    void encodeCorrupt(const LinkSample& s, std::string& out) const override {
        write(s, out, true);
    }
    void garbage(const std::uint8_t* r, std::size_t n, std::string& out) const override {
        for (std::size_t i = 0; i < n; ++i) {
            const char c = static_cast<char>(r[i]);
            out.push_back(c == '$' || c == '\r' || c == '\n' ? '#' : c);
        }
    }

  private:
    static void write(const LinkSample& s, std::string& out, bool corrupt) {
        out.push_back('$');
        const std::size_t begin = out.size();
        out += kTalker;
        out.push_back(',');
        appendNumber(out, s.deviceTime_s, 0);
        for (double v : s.values) {
            out.push_back(',');
            if (std::isfinite(v)) appendNumber(out, v, 7);
        }
        std::uint8_t c = nmeaChecksum(out.data() + begin, out.size() - begin);
        if (corrupt) c ^= 0x5A;
        out.push_back('*');
        out.push_back(kHex[c >> 4]);
        out.push_back(kHex[c & 15]);
        out += "\r\n";
    }
};

}  // namespace

std::unique_ptr<FrameDecoder> makePnsAsciiDecoder() {
    return std::make_unique<PnsAsciiDecoder>();
}
std::unique_ptr<FrameEncoder> makePnsAsciiEncoder() {
    return std::make_unique<PnsAsciiEncoder>();
}

}  // namespace pednav::detail
