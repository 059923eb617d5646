// Streaming text input shared by every importer (issue 2, docs/formats.md).
//
// Files are read in fixed-size chunks, never whole; numbers are parsed with
// std::from_chars. Lines may end in LF, CRLF or CR; a UTF-8 BOM is skipped; a
// last line without a newline is still delivered (the caller decides whether
// it is complete).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace pednav {

/// A fatal input problem, with the place it was found. what() reads
/// "FILE:LINE: message" (or "FILE: message" when line is 0).
class InputError : public std::runtime_error {
  public:
    InputError(std::string file, std::size_t line, const std::string& message);
    const std::string& file() const { return file_; }
    std::size_t line() const { return line_; }
    const std::string& message() const { return message_; }

  private:
    std::string file_;
    std::size_t line_;
    std::string message_;
};

/// Formats "FILE:LINE: message" (line 0 → "FILE: message").
std::string placeMessage(const std::string& file, std::size_t line, const std::string& message);

/// Progress callback: fraction done in [0, 1]; return false to cancel (the
/// reader then throws ImportCancelled).
using ProgressFn = std::function<bool(double fraction)>;

class ImportCancelled : public std::runtime_error {
  public:
    ImportCancelled() : std::runtime_error("import cancelled") {}
};

/// Reads a text file line by line in chunks (1 MiB), without loading it whole.
/// A line longer than 16 MiB is an InputError (binary data, not a recording).
class LineReader {
  public:
    /// Throws InputError when the file cannot be opened.
    explicit LineReader(const std::string& path, ProgressFn progress = {});
    ~LineReader();
    LineReader(const LineReader&) = delete;
    LineReader& operator=(const LineReader&) = delete;

    /// Next line without its terminator; false at end of file. The view is
    /// valid until the next call.
    bool next(std::string_view& line);
    /// 1-based number of the line last returned.
    std::size_t lineNumber() const { return lineNo_; }
    /// True when the line last returned had no terminator (file cut short).
    bool lastLineUnterminated() const { return unterminated_; }
    const std::string& path() const { return path_; }
    std::uint64_t fileSize() const { return fileSize_; }

  private:
    bool fill();

    std::string path_;
    std::FILE* f_ = nullptr;
    ProgressFn progress_;
    std::vector<char> buf_;
    std::size_t begin_ = 0, end_ = 0;
    bool eof_ = false;
    bool first_ = true;
    bool unterminated_ = false;
    bool pendingCr_ = false;  // the last chunk ended in CR: swallow a following LF
    std::size_t lineNo_ = 0;
    std::uint64_t fileSize_ = 0, consumed_ = 0;
    std::string carry_;
};

/// Splits `line` on `delim` into `out` (cleared first). Fields are not trimmed.
void splitFields(std::string_view line, char delim, std::vector<std::string_view>& out);
/// Splits on runs of spaces and tabs (whitespace-separated exports).
void splitWhitespace(std::string_view line, std::vector<std::string_view>& out);
std::string_view trim(std::string_view s);

/// Parses a whole field as a finite double (leading/trailing blanks allowed).
/// Returns false for empty fields, text, NaN or Inf.
bool parseDouble(std::string_view field, double& value);
bool parseInt64(std::string_view field, std::int64_t& value);

/// Guesses the delimiter of a delimited text line: ',', ';', '\t' or ' '.
char guessDelimiter(std::string_view line);

/// Collects counted warnings per kind ("text in a number field: 3 lines, first at FILE:12").
class WarningCounter {
  public:
    void add(const std::string& kind, const std::string& file, std::size_t line);
    /// One summary string per kind, in first-seen order.
    std::vector<std::string> summary() const;
    bool empty() const { return entries_.empty(); }

  private:
    struct Entry {
        std::string kind, file;
        std::size_t firstLine = 0, count = 0;
    };
    std::vector<Entry> entries_;
};

/// Writes `contents` to `path` atomically: a temporary file in the same
/// folder, flushed, then renamed over `path`. Throws InputError on failure.
void writeFileAtomically(const std::string& path, const std::string& contents);

}  // namespace pednav
