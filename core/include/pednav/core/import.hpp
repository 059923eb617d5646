// Importers, auto-detected by content (issue 2, docs/formats.md).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav {

struct ImportOptions {
    /// "auto" (detect by content), or one of importerNames().
    std::string format = "auto";
    /// Column mapping JSON for the generic CSV importer (docs/formats.md §Generic CSV).
    std::string mappingPath;
    ProgressFn progress;
};

/// Names accepted by ImportOptions::format besides "auto".
std::vector<std::string> importerNames();

/// Detects the format of a file or folder by content. Returns one of
/// importerNames(), or an empty string when nothing matches.
std::string detectFormat(const std::string& path);

/// Imports a file or folder. Throws InputError ("FILE:LINE: problem") for
/// input that cannot be used; counted, non-fatal problems end up in
/// Recording::warnings. The result passes Recording::validate().
Recording importRecording(const std::string& path, const ImportOptions& options = {});

// The individual importers (each documented in docs/formats.md).
Recording importNative(const std::string& file, const ProgressFn& progress = {});
Recording importOxfordFolder(const std::string& folder, const ProgressFn& progress = {});
Recording importOxfordValidation(const std::string& file, const ProgressFn& progress = {});
Recording importXsens(const std::string& file, const ProgressFn& progress = {});
Recording importGetSensorData(const std::string& file, const ProgressFn& progress = {});
Recording importGenericCsv(const std::string& path, const std::string& mappingFile,
                           const ProgressFn& progress = {});
/// A folder of the sunsided/sensor-fusion data sets (mpu6050_accelerometer.csv,
/// hmc5883l_compass.csv, optionally mpu6050_gyroscope.csv) through the built-in copy of
/// samples/mappings/sunsided-set2.json.
Recording importSunsidedFolder(const std::string& folder, const ProgressFn& progress = {});

/// Writes `rec` as a native PedNav recording (docs/formats.md), atomically.
void writeNative(const Recording& rec, const std::string& file);
/// The native text of `rec` (what writeNative writes): with the `host_time_s` column when
/// rec.hostTime_s is not empty (throws std::invalid_argument when its size is not rec.size()).
std::string formatNative(const Recording& rec);

/// Streams a native recording (issue 7, docs/protocol.md §Recording): the metadata and column
/// header of a layout first, then rows appended as they come, flushed to the file at least
/// every `flushInterval_s` (on append or flushIfDue()), whole lines only. A file cut by a crash
/// reads back with everything up to its last complete line (the native importer skips a
/// truncated last line with a warning). Not atomic: the file is written in place. The row
/// text is formatNative's (same header, same number formatting); no truth columns.
class NativeWriter {
  public:
    /// Creates (truncates) `file` and writes the header of `layout`'s metadata and channels
    /// (its samples, hostTime_s and truth are ignored). With `withHostTime`, the file has the
    /// `host_time_s` column right after `time_s` (every row then needs a host time). Throws
    /// InputError.
    NativeWriter(const std::string& file, const Recording& layout, double flushInterval_s = 1.0,
                 bool withHostTime = false);
    ~NativeWriter();
    NativeWriter(const NativeWriter&) = delete;
    NativeWriter& operator=(const NativeWriter&) = delete;

    /// One row: the time, one value per axis of the layout's channels, in their order, and with
    /// withHostTime the host arrival time (NaN, the default, is written `nan`, and the importer
    /// skips that row like any other missing number). Throws std::invalid_argument for a wrong
    /// count or for a host time (not NaN) without withHostTime, InputError when writing fails.
    void append(double time_s, const double* values, std::size_t count,
                double hostTime_s = std::numeric_limits<double>::quiet_NaN());
    /// Flushes when the interval has passed since the last flush.
    void flushIfDue();
    void flush();
    /// Flushes, syncs and closes; further appends throw.
    void close();
    std::size_t rows() const { return rows_; }
    std::size_t width() const { return width_; }
    bool hasHostTime() const { return hostTime_; }

  private:
    std::string file_;
    std::FILE* f_ = nullptr;
    std::string buf_;
    std::size_t rows_ = 0, width_ = 0;
    bool hostTime_ = false;
    double flushInterval_s_;
    std::chrono::steady_clock::time_point lastFlush_ = std::chrono::steady_clock::now();
};

}  // namespace pednav
