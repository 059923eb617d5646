// Records decoded live-link samples to a native recording (issue 7, docs/protocol.md
// §`pednav-cli record`), shared by `pednav-cli record` and the GUI link. Pure C++17, no Qt.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "pednav/core/protocol.hpp"

namespace pednav {

class NativeWriter;

/// Writes LinkSamples to a native recording through NativeWriter (crash-safe: rows appended,
/// flushed at least every `flushInterval_s`, whole lines only). The channels of the file are
/// those present in the frames of the first `layoutWindow_s` of device time (acc always; gyro
/// 3 axes or z only; mag; pressure): a magnetometer slower than the accelerometer, absent
/// from the very first frame, still gets its columns. The file is created when that window
/// is complete (or at close()). A frame without one of the file's sensors repeats its last
/// value received within `hold_s` (the first one, for the frames before it), as the live
/// processing does (LiveSettings::magHold_s); older than that it writes `nan`, and the
/// importer skips that row with a counted warning. The device time is the time column;
/// LinkSample::hostTime_s, the host arrival time, goes to the `host_time_s` column of every row
/// (also in the header-only file of a recording without any sample). Metadata: `source_format:
/// live-PROTOCOL`, `device: serial PORT`, `link_protocol`, `link_port`.
///
/// Not thread-safe: use it from one thread (the GUI link uses it on its worker thread).
class LinkRecorder {
  public:
    /// Does not touch the file yet (see checkWritable()).
    LinkRecorder(std::string outFile, std::string portName, std::string protocolName,
                 double flushInterval_s = 1.0);
    static constexpr double layoutWindow_s = 1.0;  ///< device time that fixes the channels [s]
    static constexpr std::size_t layoutMaxFrames = 512;  ///< or this many frames, first
    /// a missing sensor repeats a value this recent [s]
    static constexpr double hold_s = ChannelHold::kDefaultHold_s;
    /// Closes a file already created, quietly (errors are lost, and no empty file is written
    /// when no sample arrived: call close() for both).
    ~LinkRecorder();
    LinkRecorder(const LinkRecorder&) = delete;
    LinkRecorder& operator=(const LinkRecorder&) = delete;

    /// Throws InputError naming the file when it cannot be created or written. Leaves no file
    /// behind when there was none and keeps an existing one as it was. Optional: lets a caller
    /// fail at once rather than with the first sample.
    void checkWritable() const;
    /// Appends one row (the first sample creates the file and fixes its channels). Throws
    /// InputError naming the file when it cannot be created or written; throws after close().
    void add(const LinkSample& sample);
    void add(const std::vector<LinkSample>& samples);
    /// Flushes the rows when the flush interval has passed since the last flush (call it at
    /// least every interval so that an idle link still gets its last rows on disk).
    void flushIfDue();
    /// Flushes, syncs and closes the file. When no sample arrived, writes an empty but valid
    /// native file (header only, acceleration channels). Returns false in that case ("no frame
    /// received"), true when rows were written. Throws InputError on a write failure. A second
    /// call returns the same answer and does nothing else.
    bool close();

    /// Rows written (one per sample added).
    std::size_t rows() const { return rows_ + pending_.size(); }

  private:
    void openFromPending();
    void writeRow(const LinkSample& s);

    std::string outFile_, portName_, protocolName_;
    double flushInterval_s_;
    std::unique_ptr<NativeWriter> writer_;
    std::vector<std::size_t> slots_;  ///< LinkSample::values index of each column
    std::vector<double> row_;
    std::vector<LinkSample> pending_;  ///< frames of the layout window, before the file
    ChannelHold hold_{hold_s};         ///< a slower sensor's last value
    std::size_t rows_ = 0;
    bool closed_ = false;
};

}  // namespace pednav
