// The column mapping of the generic CSV importer (docs/formats.md §Generic CSV, schema
// "pednav-mapping/1"), shared by importGenericCsv and the live `csv` frame decoder
// (core/src/protocol). Private to pednav_core. Pure C++17.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "pednav/core/recording.hpp"

namespace pednav::detail {

struct ColumnRef {
    bool byName = false;
    std::string name;
    std::size_t index = 0;
    std::string text() const { return byName ? "'" + name + "'" : "#" + std::to_string(index); }
};

struct ColumnSpec {
    ColumnRef ref;
    ChannelKind kind = ChannelKind::Acceleration;
    std::string axis;
    std::string sourceUnit;  ///< as written in the mapping
    std::string unit;        ///< unit of the imported channel
    double factor = 1.0;     ///< sourceUnit → unit
    double scale = 1.0, offset = 0.0;
    std::string where;  ///< e.g. "files[1].columns[0]"
};

struct FileSpec {
    std::string file;  ///< as written (files mode) or the input file
    std::string path;  ///< resolved
    std::string delimiter = "auto";
    bool header = true;
    std::size_t skipLines = 0;
    std::string comment = "#";
    std::optional<ColumnRef> time;
    double timeFactor = 1.0;  ///< seconds per time-column unit
    double rate_hz = 0.0;
    std::vector<ColumnSpec> columns;
    std::string where;
};

struct Mapping {
    std::vector<FileSpec> files;
    bool multi = false;
    std::string device;
    std::optional<Mounting> mounting;
    std::optional<double> height_m;
};

/// Reads and checks a mapping file. Throws InputError("MAPPING: where: problem").
Mapping loadMapping(const std::string& mappingFile);
/// Checks the mapping JSON `text`; `mappingFile` names it in the messages.
Mapping parseMapping(const std::string& text, const std::string& mappingFile);

/// The built-in mapping of the sunsided/sensor-fusion folders: the text of
/// samples/mappings/sunsided-set2.json, compiled in (core/CMakeLists.txt generates it).
const char* sunsidedMappingText();
inline constexpr const char* kSunsidedMappingName = "samples/mappings/sunsided-set2.json";

/// Index of `ref` in `header` (by name: exact, then ASCII-case-insensitive). Throws
/// InputError(file, headerLine, ...) when a named column is missing.
std::size_t resolveColumn(const ColumnRef& ref, const std::vector<std::string>& header,
                          const std::string& file, std::size_t headerLine);

}  // namespace pednav::detail
