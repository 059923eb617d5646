// Shared pieces of the frame decoders (docs/protocol.md). Private to pednav_core.
#pragma once

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "pednav/core/protocol.hpp"

namespace pednav::detail {

/// Splits a byte stream into lines ended by CR, LF or CRLF (any mix, any chunking; empty
/// lines are skipped), at most FrameDecoder::kMaxFrame bytes each: a longer run is dropped
/// and counted, and the line resumes after the next terminator.
class LineFramer {
  public:
    /// Calls `onLine(std::string_view)` for each complete non-empty line.
    template <typename F>
    void feed(const std::uint8_t* data, std::size_t n, LinkCounters& c, F&& onLine) {
        for (std::size_t i = 0; i < n; ++i) {
            const char ch = static_cast<char>(data[i]);
            if (ch == '\r' || ch == '\n') {
                if (overflow_) {
                    overflow_ = false;
                    continue;
                }
                if (!line_.empty()) {
                    onLine(std::string_view(line_));
                    line_.clear();
                }
                continue;
            }
            if (overflow_) {
                ++c.bytesDropped;
                continue;
            }
            if (line_.size() >= FrameDecoder::kMaxFrame) {
                c.bytesDropped += line_.size() + 1;
                line_.clear();
                overflow_ = true;
                continue;
            }
            line_.push_back(ch);
        }
    }
    std::size_t pending() const { return line_.size(); }
    void clear() {
        line_.clear();
        overflow_ = false;
    }

  private:
    std::string line_;
    bool overflow_ = false;
};

/// Parses a whole field as a finite double (no blanks). Empty → false.
inline bool parseNumber(std::string_view f, double& v) {
    while (!f.empty() && (f.front() == ' ' || f.front() == '\t')) f.remove_prefix(1);
    while (!f.empty() && (f.back() == ' ' || f.back() == '\t')) f.remove_suffix(1);
    if (f.empty()) return false;
    if (f.front() == '+') f.remove_prefix(1);
    auto r = std::from_chars(f.data(), f.data() + f.size(), v);
    return r.ec == std::errc() && r.ptr == f.data() + f.size() && std::isfinite(v);
}

/// Appends `v` as text: shortest round-trip when precision is 0, else `precision` digits.
inline void appendNumber(std::string& out, double v, int precision) {
    char buf[64];
    auto r = precision > 0
                 ? std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision)
                 : std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

std::unique_ptr<FrameDecoder> makePnsAsciiDecoder();
std::unique_ptr<FrameEncoder> makePnsAsciiEncoder();
std::unique_ptr<FrameDecoder> makeRawDecoder(const RawScales& s);
std::unique_ptr<FrameEncoder> makeRawEncoder(const RawScales& s);
std::unique_ptr<FrameDecoder> makeCsvDecoder(const std::string& mappingFile);
std::unique_ptr<FrameEncoder> makeCsvEncoder(const std::string& mappingFile);
std::unique_ptr<FrameDecoder> makeCobsDecoder();
std::unique_ptr<FrameEncoder> makeCobsEncoder();

}  // namespace pednav::detail
