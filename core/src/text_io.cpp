#include "pednav/core/text_io.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <sys/stat.h>
#include <unistd.h>

namespace pednav {

std::string placeMessage(const std::string& file, std::size_t line, const std::string& message) {
    if (line == 0) return file + ": " + message;
    return file + ":" + std::to_string(line) + ": " + message;
}

InputError::InputError(std::string file, std::size_t line, const std::string& message)
    : std::runtime_error(placeMessage(file, line, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

namespace {
constexpr std::size_t kChunk = 1 << 20;
constexpr std::size_t kMaxLineBytes = 16u << 20;  // longer lines are not text records
}  // namespace

LineReader::LineReader(const std::string& path, ProgressFn progress)
    : path_(path), progress_(std::move(progress)), buf_(kChunk) {
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw InputError(path, 0, "is a folder, not a file");
    f_ = std::fopen(path.c_str(), "rb");
    if (!f_) throw InputError(path, 0, std::string("cannot open: ") + std::strerror(errno));
    auto size = std::filesystem::file_size(path, ec);
    fileSize_ = ec ? 0 : size;
}

LineReader::~LineReader() {
    if (f_) std::fclose(f_);
}

bool LineReader::fill() {
    if (eof_) return false;
    std::size_t n = std::fread(buf_.data(), 1, buf_.size(), f_);
    if (n < buf_.size()) {
        if (std::ferror(f_)) throw InputError(path_, lineNo_ + 1, "read error");
        eof_ = true;
    }
    begin_ = 0;
    end_ = n;
    consumed_ += n;
    if (first_ && n >= 3 && static_cast<unsigned char>(buf_[0]) == 0xEF &&
        static_cast<unsigned char>(buf_[1]) == 0xBB && static_cast<unsigned char>(buf_[2]) == 0xBF)
        begin_ = 3;  // UTF-8 byte order mark
    first_ = false;
    if (progress_ && fileSize_ > 0) {
        if (!progress_(std::min(1.0, static_cast<double>(consumed_) / fileSize_)))
            throw ImportCancelled();
    }
    return n > 0;
}

bool LineReader::next(std::string_view& line) {
    carry_.clear();
    bool haveCarry = false;
    for (;;) {
        if (begin_ >= end_) {
            if (!fill()) {
                if (haveCarry) {
                    ++lineNo_;
                    unterminated_ = true;
                    line = carry_;
                    return true;
                }
                return false;
            }
        }
        if (pendingCr_) {
            pendingCr_ = false;
            if (begin_ < end_ && buf_[begin_] == '\n') ++begin_;
            if (begin_ >= end_) continue;
        }
        const char* start = buf_.data() + begin_;
        const char* stop = buf_.data() + end_;
        const char* p = start;
        while (p < stop && *p != '\n' && *p != '\r') ++p;
        if (p == stop) {
            if (carry_.size() + static_cast<std::size_t>(p - start) > kMaxLineBytes)
                throw InputError(path_, lineNo_ + 1,
                                 "a line longer than 16 MiB: not a text recording (binary data?)");
            carry_.append(start, p);
            haveCarry = true;
            begin_ = end_;
            continue;
        }
        std::size_t len = static_cast<std::size_t>(p - start);
        if (*p == '\r') {
            if (p + 1 < stop) {
                begin_ += len + (p[1] == '\n' ? 2 : 1);
            } else {
                begin_ += len + 1;
                pendingCr_ = true;
            }
        } else {
            begin_ += len + 1;
        }
        ++lineNo_;
        unterminated_ = false;
        if (haveCarry) {
            carry_.append(start, len);
            line = carry_;
        } else {
            line = std::string_view(start, len);
        }
        return true;
    }
}

void splitFields(std::string_view line, char delim, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t pos = 0;
    for (;;) {
        std::size_t q = line.find(delim, pos);
        if (q == std::string_view::npos) {
            out.push_back(line.substr(pos));
            return;
        }
        out.push_back(line.substr(pos, q - pos));
        pos = q + 1;
    }
}

void splitWhitespace(std::string_view line, std::vector<std::string_view>& out) {
    out.clear();
    std::size_t i = 0, n = line.size();
    while (i < n) {
        while (i < n && (line[i] == ' ' || line[i] == '\t')) ++i;
        if (i >= n) break;
        std::size_t j = i;
        while (j < n && line[j] != ' ' && line[j] != '\t') ++j;
        out.push_back(line.substr(i, j - i));
        i = j;
    }
}

std::string_view trim(std::string_view s) {
    std::size_t a = 0, b = s.size();
    while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '"')) ++a;
    while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '"')) --b;
    return s.substr(a, b - a);
}

bool parseDouble(std::string_view field, double& value) {
    field = trim(field);
    if (field.empty()) return false;
    const char* first = field.data();
    const char* last = first + field.size();
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last) return false;
    return std::isfinite(value);
}

bool parseInt64(std::string_view field, std::int64_t& value) {
    field = trim(field);
    if (field.empty()) return false;
    const char* first = field.data();
    const char* last = first + field.size();
    if (*first == '+') ++first;
    auto [ptr, ec] = std::from_chars(first, last, value);
    return ec == std::errc() && ptr == last;
}

char guessDelimiter(std::string_view line) {
    std::size_t best = 0;
    char bestDelim = ',';
    for (char d : {',', ';', '\t'}) {
        std::size_t n = 0;
        for (char c : line) n += (c == d);
        if (n > best) {
            best = n;
            bestDelim = d;
        }
    }
    if (best == 0) return ' ';
    return bestDelim;
}

void WarningCounter::add(const std::string& kind, const std::string& file, std::size_t line) {
    for (auto& e : entries_) {
        if (e.kind == kind && e.file == file) {
            ++e.count;
            return;
        }
    }
    entries_.push_back({kind, file, line, 1});
}

std::vector<std::string> WarningCounter::summary() const {
    std::vector<std::string> out;
    for (const auto& e : entries_) {
        std::string s = placeMessage(e.file, e.firstLine, e.kind);
        if (e.count > 1) s += " (" + std::to_string(e.count) + " lines, first here)";
        out.push_back(std::move(s));
    }
    return out;
}

void writeFileAtomically(const std::string& path, const std::string& contents) {
    namespace fs = std::filesystem;
    fs::path target(path);
    fs::path dir = target.parent_path();
    if (dir.empty()) dir = ".";
    std::string tmpl = (dir / ("." + target.filename().string() + ".tmpXXXXXX")).string();
    std::vector<char> name(tmpl.begin(), tmpl.end());
    name.push_back('\0');
    int fd = ::mkstemp(name.data());
    if (fd < 0)
        throw InputError(path, 0,
                         std::string("cannot create a temporary file: ") + std::strerror(errno));
    const char* p = contents.data();
    std::size_t left = contents.size();
    while (left > 0) {
        ssize_t w = ::write(fd, p, left);
        if (w < 0) {
            if (errno == EINTR) continue;
            int err = errno;
            ::close(fd);
            ::unlink(name.data());
            throw InputError(path, 0, std::string("write failed: ") + std::strerror(err));
        }
        p += w;
        left -= static_cast<std::size_t>(w);
    }
    if (::fsync(fd) != 0 || ::close(fd) != 0) {
        int err = errno;
        ::unlink(name.data());
        throw InputError(path, 0, std::string("write failed: ") + std::strerror(err));
    }
    ::chmod(name.data(), 0644);
    std::error_code ec;
    fs::rename(name.data(), target, ec);
    if (ec) {
        ::unlink(name.data());
        throw InputError(path, 0, "cannot rename the temporary file: " + ec.message());
    }
}

}  // namespace pednav
