// Frame decoders and encoders of the live serial link (issue 7, docs/protocol.md).
// Pure C++17, no Qt.
//
// A decoder is fed the byte stream in chunks of any size (feed()), each with the host time at
// which it arrived, and appends the samples of the frames completed by that chunk. It keeps its
// own state (no globals), buffers at most one frame (bounded: longer runs of bytes are dropped
// and counted), resynchronises on the next frame start after garbage, and counts good frames,
// bad checksums, malformed frames and dropped bytes. Each protocol also has an encoder, used by
// `pednav-cli emulate` and the tests.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pednav {

/// The ten channels a frame may carry, in frame order; absent ones are NaN.
enum LinkChannel : std::size_t {
    kAccX,
    kAccY,
    kAccZ,  ///< m/s²
    kGyroX,
    kGyroY,
    kGyroZ,  ///< rad/s
    kMagX,
    kMagY,
    kMagZ,      ///< µT
    kPressure,  ///< hPa
    kLinkChannelCount
};

struct LinkSample {
    double deviceTime_s = 0.0;  ///< from the frame (or derived, see docs/protocol.md)
    double hostTime_s = 0.0;    ///< arrival time of the chunk that completed the frame
    std::array<double, kLinkChannelCount> values;  ///< NaN where the sensor is absent
    LinkSample();
};

struct LinkCounters {
    std::uint64_t bytesIn = 0;          ///< every byte fed
    std::uint64_t goodFrames = 0;       ///< frames decoded into a sample
    std::uint64_t badChecksums = 0;     ///< well-formed frames whose checksum/CRC is wrong
    std::uint64_t malformedFrames = 0;  ///< frames that started but could not be parsed
    std::uint64_t bytesDropped = 0;     ///< bytes that did not end in a good frame
};

/// Scale factors of the `raw` protocol (value = integer × factor) and its sample clock.
struct RawScales {
    double acc = 9.80665 / 8192.0;                  ///< m/s² per count (MotionCal: 8192 counts/g)
    double gyro = 3.14159265358979323846 / 2880.0;  ///< rad/s per count (16 counts per °/s)
    double mag = 0.1;                               ///< µT per count
    double rate_hz = 0.0;  ///< > 0: device time = frame index / rate; 0: host arrival time
};

struct ProtocolOptions {
    std::string name = "pns-ascii";  ///< one of protocolNames()
    std::string mappingFile;         ///< csv: column mapping (docs/formats.md §Generic CSV)
    RawScales raw;
};

/// "pns-ascii", "raw", "csv", "cobs".
std::vector<std::string> protocolNames();

/// Sample-and-hold for sensors slower than the frame rate (a 25 Hz magnetometer beside 100 Hz
/// inertial sensors): a channel absent (NaN) from a frame takes the last value received at most
/// `hold_s` away in device time. Used by the recorder (LinkRecorder) and the live processing
/// (LiveProcessor), so that a file and the live view see the same field.
/// Appended to the error of a serial port that cannot be opened for lack of permission (the
/// usual first-time trap on Linux: serial ports belong to the dialout group); the CLI and
/// the GUI link say the same.
inline constexpr const char* kSerialPermissionHint =
    " (add yourself to the dialout group: sudo usermod -aG dialout $USER, then log in again)";

class ChannelHold {
  public:
    /// How recent a held value may be by default [s]: the recorder, the live processing and
    /// the live calibration all use it.
    static constexpr double kDefaultHold_s = 0.5;
    explicit ChannelHold(double hold_s = kDefaultHold_s) : hold_s_(hold_s) { reset(); }
    void reset();
    /// Remembers `value` of channel `k` at time `t` (a later remember() replaces it).
    void remember(std::size_t k, double value, double t);
    /// Fills the absent channels in [first, last) of `s` (its time: `t`) from values held
    /// within hold_s; remembers the present ones.
    void apply(LinkSample& s, double t, std::size_t first = 0,
               std::size_t last = kLinkChannelCount);

  private:
    double hold_s_;
    std::array<double, kLinkChannelCount> value_{}, time_{};
};

class Recording;
/// The samples of a recording as a unit would stream them (device time = the recording's
/// time, channels by axis name, NaN where absent): what `pednav-cli emulate` sends.
std::vector<LinkSample> linkSamplesOf(const Recording& rec);

class FrameDecoder {
  public:
    virtual ~FrameDecoder() = default;
    /// Decodes `n` bytes that arrived at `hostTime_s`; appends one sample per good frame
    /// completed by them to `out`. Returns how many were appended. Never throws on bad input.
    std::size_t feed(const std::uint8_t* data, std::size_t n, double hostTime_s,
                     std::vector<LinkSample>& out);
    /// Forgets a partial frame (counted as dropped), e.g. after a reconnection.
    void reset();
    const LinkCounters& counters() const { return counters_; }
    /// The most recent problem ("bad checksum 3F (computed 3E)", ...), empty if none.
    const std::string& lastProblem() const { return lastProblem_; }
    /// Longest frame buffered; a longer run without a frame end is dropped.
    static constexpr std::size_t kMaxFrame = 512;

  protected:
    virtual void decode(const std::uint8_t* data, std::size_t n, double hostTime_s,
                        std::vector<LinkSample>& out) = 0;
    virtual std::size_t pendingBytes() const = 0;
    virtual void clearPending() = 0;
    void problem(std::string what) { lastProblem_ = std::move(what); }

    LinkCounters counters_;
    std::string lastProblem_;
};

class FrameEncoder {
  public:
    virtual ~FrameEncoder() = default;
    /// Bytes sent once after (re)opening the link, e.g. a CSV header line; often empty.
    virtual std::string preamble() const { return {}; }
    /// Appends the frame of `s` to `out`.
    virtual void encode(const LinkSample& s, std::string& out) const = 0;
    /// Appends a frame of `s` with a wrong checksum (protocols without one: a broken field).
    virtual void encodeCorrupt(const LinkSample& s, std::string& out) const = 0;
    /// Appends garbage made from `random` that can sit between two frames without harming
    /// either (the decoder drops it; see docs/protocol.md §Faults).
    virtual void garbage(const std::uint8_t* random, std::size_t n, std::string& out) const = 0;
};

/// Throws std::invalid_argument for an unknown protocol and pednav::InputError for a bad
/// mapping file.
std::unique_ptr<FrameDecoder> makeDecoder(const ProtocolOptions& options);
std::unique_ptr<FrameEncoder> makeEncoder(const ProtocolOptions& options);

// Checksums (docs/protocol.md).
/// NMEA checksum: XOR of the bytes.
std::uint8_t nmeaChecksum(const char* data, std::size_t n);
/// CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no final XOR.
std::uint16_t crc16CcittFalse(const std::uint8_t* data, std::size_t n);
/// COBS encoding of `n` bytes (without the 0x00 delimiter).
void cobsEncode(const std::uint8_t* data, std::size_t n, std::string& out);
/// COBS decoding; false when the input is not valid COBS.
bool cobsDecode(const std::uint8_t* data, std::size_t n, std::vector<std::uint8_t>& out);

}  // namespace pednav
