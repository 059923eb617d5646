// Live-link samples to a native recording (issue 7, docs/protocol.md §`pednav-cli record`).
#include "pednav/core/link_recorder.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "pednav/core/import.hpp"
#include "pednav/core/recording.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav {

namespace {

/// The header of a recording whose first sample is `first`, and for each value column of the
/// file the LinkSample::values index it comes from.
Recording layoutFor(const LinkSample& first, const std::string& port, const std::string& protocol,
                    std::vector<std::size_t>& slots) {
    Recording header;
    auto has = [&](std::size_t i) { return std::isfinite(first.values[i]); };
    header.meta.sourceFormat = "live-" + protocol;
    header.meta.device = "serial " + port;
    header.meta.extra.emplace_back("link_protocol", protocol);
    header.meta.extra.emplace_back("link_port", port);
    header.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
    slots = {kAccX, kAccY, kAccZ};
    if (has(kGyroX) && has(kGyroY) && has(kGyroZ)) {
        header.addChannel(ChannelKind::AngularRate, "rad/s", {"x", "y", "z"});
        slots.insert(slots.end(), {kGyroX, kGyroY, kGyroZ});
    } else if (has(kGyroZ)) {
        header.addChannel(ChannelKind::AngularRate, "rad/s", {"z"});
        slots.push_back(kGyroZ);
    }
    if (has(kMagX) && has(kMagY) && has(kMagZ)) {
        header.addChannel(ChannelKind::MagneticField, "uT", {"x", "y", "z"});
        slots.insert(slots.end(), {kMagX, kMagY, kMagZ});
    }
    if (has(kPressure)) {
        header.addChannel(ChannelKind::Pressure, "hPa", {"p"});
        slots.push_back(kPressure);
    }
    return header;
}

}  // namespace

LinkRecorder::LinkRecorder(std::string outFile, std::string portName, std::string protocolName,
                           double flushInterval_s)
    : outFile_(std::move(outFile)),
      portName_(std::move(portName)),
      protocolName_(std::move(protocolName)),
      flushInterval_s_(flushInterval_s) {}

LinkRecorder::~LinkRecorder() {
    if (!writer_ || closed_) return;
    try {
        writer_->close();
    } catch (...) {
    }
}

void LinkRecorder::checkWritable() const {
    if (writer_) return;                                       // already created
    if (std::FILE* f = std::fopen(outFile_.c_str(), "r+b")) {  // exists and writable
        std::fclose(f);
        return;
    }
    if (errno != ENOENT)
        throw InputError(outFile_, 0, std::string("cannot write: ") + std::strerror(errno));
    std::FILE* f = std::fopen(outFile_.c_str(), "wb");
    if (!f) throw InputError(outFile_, 0, std::string("cannot create: ") + std::strerror(errno));
    std::fclose(f);
    std::remove(outFile_.c_str());  // created with the first sample
}

void LinkRecorder::openFromPending() {
    // The sensors present in the window, and each slot's first value (for the frames before
    // it: a sensor that starts a few frames late is held back to the start).
    LinkSample present;
    hold_.reset();
    for (const LinkSample& s : pending_)
        for (std::size_t k = 0; k < kLinkChannelCount; ++k)
            if (!std::isfinite(present.values[k]) && std::isfinite(s.values[k])) {
                present.values[k] = s.values[k];
                hold_.remember(k, s.values[k], s.deviceTime_s);
            }
    std::vector<std::size_t> slots;
    const Recording header = layoutFor(present, portName_, protocolName_, slots);
    writer_ = std::make_unique<NativeWriter>(outFile_, header, flushInterval_s_, true);
    slots_ = std::move(slots);
    row_.resize(slots_.size());
    std::vector<LinkSample> frames;
    frames.swap(pending_);
    for (const LinkSample& s : frames) writeRow(s);
}

void LinkRecorder::writeRow(const LinkSample& in) {
    LinkSample s = in;
    hold_.apply(s, s.deviceTime_s);  // a slower sensor: its last value
    for (std::size_t k = 0; k < row_.size(); ++k) row_[k] = s.values[slots_[k]];
    writer_->append(s.deviceTime_s, row_.data(), row_.size(), s.hostTime_s);
    ++rows_;
}

void LinkRecorder::add(const LinkSample& s) {
    if (closed_) throw InputError(outFile_, 0, "recording already closed");
    if (writer_) {
        writeRow(s);
        return;
    }
    pending_.push_back(s);
    const double span = pending_.back().deviceTime_s - pending_.front().deviceTime_s;
    if (span >= layoutWindow_s || !(span >= 0.0) || pending_.size() >= layoutMaxFrames)
        openFromPending();
}

void LinkRecorder::add(const std::vector<LinkSample>& samples) {
    for (const LinkSample& s : samples) add(s);
}

void LinkRecorder::flushIfDue() {
    if (writer_ && !closed_) writer_->flushIfDue();
}

bool LinkRecorder::close() {
    if (closed_) return rows_ > 0;
    if (!writer_ && !pending_.empty()) openFromPending();  // a stream shorter than the window
    closed_ = true;
    if (!writer_) {  // no frame: an empty but valid recording
        std::vector<std::size_t> slots;
        NativeWriter(outFile_, layoutFor(LinkSample{}, portName_, protocolName_, slots),
                     flushInterval_s_, true)
            .close();
        return false;
    }
    writer_->close();
    return rows_ > 0;
}

}  // namespace pednav
