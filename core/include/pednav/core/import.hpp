// Importers, auto-detected by content (issue 2, docs/formats.md).
#pragma once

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

/// Writes `rec` as a native PedNav recording (docs/formats.md), atomically.
void writeNative(const Recording& rec, const std::string& file);
/// The native text of `rec` (what writeNative writes).
std::string formatNative(const Recording& rec);

}  // namespace pednav
