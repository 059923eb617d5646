// The `raw` protocol: Raw:ax,ay,az,gx,gy,gz,mx,my,mz integer lines (docs/protocol.md §raw).
#include <cmath>
#include <vector>

#include "protocol_support.hpp"

namespace pednav::detail {

namespace {

constexpr std::string_view kPrefix = "Raw:";

double scaleOf(const RawScales& s, std::size_t ch) {
    return ch < 3 ? s.acc : ch < 6 ? s.gyro : s.mag;
}

class RawDecoder : public FrameDecoder {
  public:
    explicit RawDecoder(const RawScales& s) : scales_(s) {}

  protected:
    void decode(const std::uint8_t* data, std::size_t n, double host,
                std::vector<LinkSample>& out) override {
        const std::size_t first = out.size();
        framer_.feed(data, n, counters_, [&](std::string_view line) { onLine(line, host, out); });
        if (scales_.rate_hz <= 0.0) hostClock(host, out, first);
    }
    std::size_t pendingBytes() const override { return framer_.pending(); }
    void clearPending() override { framer_.clear(); }

  private:
    /// Without a device rate the time is the host's, but one read often completes several
    /// frames (a USB serial adapter delivers 1-16 ms of bytes at once): the `k` frames of a
    /// chunk arriving at `host` are spread back from it at the frame period (a running
    /// estimate from the arrivals), and kept strictly increasing (docs/protocol.md §raw).
    void hostClock(double host, std::vector<LinkSample>& out, std::size_t first) {
        const std::size_t k = out.size() - first;
        if (k == 0) return;
        if (std::isfinite(lastHost_) && host > lastHost_) {
            const double observed = (host - lastHost_) / double(k);
            if (!(period_ > 0.0)) {
                if (observed < kMaxPeriod_s) period_ = observed;  // not from a start-up pause
            } else if (observed < 10.0 * period_) {               // a pause is not a slower unit
                period_ += 0.05 * (observed - period_);
            }
        }
        lastHost_ = host;
        const double p = period_ > 0.0 ? period_ : 0.0;
        // Spread back from the arrival; when that would reach the previous chunk's frames,
        // spread evenly over the time since them instead: never after the arrival.
        const bool room = !std::isfinite(lastTime_) || host - double(k - 1) * p > lastTime_;
        for (std::size_t i = 0; i < k; ++i) {
            double t = room ? host - double(k - 1 - i) * p
                            : lastTime_ + double(i + 1) * (host - lastTime_) / double(k);
            if (std::isfinite(lastTime_) && !(t > lastTime_)) t = lastTime_ + 1e-6;  // same arrival
            out[first + i].deviceTime_s = t;
            lastTime_ = t;
        }
    }

    void onLine(std::string_view line, double host, std::vector<LinkSample>& out) {
        const std::size_t at = line.find(kPrefix);
        if (at == std::string_view::npos) {  // another kind of line (e.g. "Uni:"), or garbage
            counters_.bytesDropped += line.size();
            return;
        }
        counters_.bytesDropped += at;
        std::string_view body = line.substr(at + kPrefix.size());
        LinkSample s;
        s.hostTime_s = host;
        std::size_t field = 0;
        bool ok = true;
        while (ok) {
            const std::size_t comma = body.find(',');
            std::string_view v = body.substr(0, comma);
            double x = 0;
            std::int64_t k = 0;
            if (field >= 9 || !parseNumber(v, x) || std::floor(x) != x) {
                ok = false;
                break;
            }
            k = static_cast<std::int64_t>(x);
            s.values[field] = static_cast<double>(k) * scaleOf(scales_, field);
            ++field;
            if (comma == std::string_view::npos) break;
            body.remove_prefix(comma + 1);
        }
        if (!ok || field != 9) {
            ++counters_.malformedFrames;
            counters_.bytesDropped += line.size() - at;
            problem("a Raw: line needs 9 integers");
            return;
        }
        s.deviceTime_s = scales_.rate_hz > 0 ? static_cast<double>(index_) / scales_.rate_hz : host;
        ++index_;
        ++counters_.goodFrames;
        out.push_back(s);
    }

    RawScales scales_;
    LineFramer framer_;
    std::uint64_t index_ = 0;
    double lastHost_ = NAN, lastTime_ = NAN, period_ = 0.0;  // host clock (rate_hz = 0)
    static constexpr double kMaxPeriod_s = 1.0;  ///< a first interval above this is a pause
};

class RawEncoder : public FrameEncoder {
  public:
    explicit RawEncoder(const RawScales& s) : scales_(s) {}
    void encode(const LinkSample& s, std::string& out) const override { write(s, out, false); }
    void encodeCorrupt(const LinkSample& s, std::string& out) const override {
        write(s, out, true);
    }
    void garbage(const std::uint8_t* r, std::size_t n, std::string& out) const override {
        static constexpr char kAlphabet[] = "abcdefghijklmnopqstuvwxyz!?#%&";
        for (std::size_t i = 0; i < n; ++i) out.push_back(kAlphabet[r[i] % (sizeof kAlphabet - 1)]);
    }

  private:
    void write(const LinkSample& s, std::string& out, bool corrupt) const {
        out += kPrefix;
        for (std::size_t i = 0; i < 9; ++i) {
            if (i) out.push_back(',');
            const double v = s.values[i];
            const long long k = std::isfinite(v) ? std::llround(v / scaleOf(scales_, i)) : 0LL;
            if (corrupt && i == 4) out.push_back('x');
            out += std::to_string(k);
        }
        out += "\r\n";
    }
    RawScales scales_;
};

}  // namespace

std::unique_ptr<FrameDecoder> makeRawDecoder(const RawScales& s) {
    return std::make_unique<RawDecoder>(s);
}
std::unique_ptr<FrameEncoder> makeRawEncoder(const RawScales& s) {
    return std::make_unique<RawEncoder>(s);
}

}  // namespace pednav::detail
