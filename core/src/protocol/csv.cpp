// The `csv` protocol: delimited lines described by a generic-CSV column mapping
// (docs/protocol.md §csv, docs/formats.md §Generic CSV).
#include <algorithm>
#include <vector>

#include "../generic_mapping.hpp"
#include "pednav/core/text_io.hpp"
#include "protocol_support.hpp"

namespace pednav::detail {

namespace {

std::size_t channelIndex(const ColumnSpec& c) {
    if (c.kind == ChannelKind::Pressure) return kPressure;
    const std::size_t axis = c.axis == "x" ? 0 : c.axis == "y" ? 1 : 2;
    const std::size_t base = c.kind == ChannelKind::Acceleration  ? kAccX
                             : c.kind == ChannelKind::AngularRate ? kGyroX
                                                                  : kMagX;
    return base + axis;
}

FileSpec singleFile(const std::string& mappingFile) {
    Mapping m = loadMapping(mappingFile);
    if (m.multi)
        throw InputError(mappingFile, 0,
                         "a live csv stream needs a one-file mapping (\"columns\"), not \"files\"");
    return m.files.front();
}

char delimiterOf(const FileSpec& spec) {
    if (spec.delimiter == "whitespace" || spec.delimiter == " ") return ' ';
    if (spec.delimiter == "tab") return '\t';
    if (spec.delimiter == "auto") return 0;
    return spec.delimiter[0];
}

void split(std::string_view line, char delim, std::vector<std::string_view>& out) {
    if (delim == ' ')
        splitWhitespace(line, out);
    else
        splitFields(line, delim, out);
}

class CsvDecoder : public FrameDecoder {
  public:
    explicit CsvDecoder(FileSpec spec) : spec_(std::move(spec)), delim_(delimiterOf(spec_)) {
        named_ = spec_.time && spec_.time->byName;
        for (const auto& c : spec_.columns) named_ = named_ || c.ref.byName;
        if (!named_) resolve({});
    }

  protected:
    void decode(const std::uint8_t* data, std::size_t n, double host,
                std::vector<LinkSample>& out) override {
        framer_.feed(data, n, counters_, [&](std::string_view line) { onLine(line, host, out); });
    }
    std::size_t pendingBytes() const override { return framer_.pending(); }
    void clearPending() override { framer_.clear(); }

  private:
    /// Resolves the column indices against `header`; false when a named column is missing.
    bool resolve(const std::vector<std::string>& header) {
        try {
            cols_.clear();
            needed_ = 0;
            for (const auto& c : spec_.columns) {
                cols_.push_back(resolveColumn(c.ref, header, "", 0));
                needed_ = std::max(needed_, cols_.back() + 1);
            }
            if (spec_.time) {
                timeCol_ = resolveColumn(*spec_.time, header, "", 0);
                needed_ = std::max(needed_, timeCol_ + 1);
            }
            ready_ = true;
        } catch (const InputError&) {
            return false;
        }
        return true;
    }

    bool tryHeader(std::string_view line) {
        if (!named_) return spec_.header;  // columns by index: a header line is just skipped
        split(line, delim_, fields_);
        std::vector<std::string> header;
        for (auto f : fields_) header.emplace_back(trim(f));
        const bool wasReady = ready_;
        const auto cols = cols_;
        const auto timeCol = timeCol_;
        const auto needed = needed_;
        if (resolve(header)) return true;
        ready_ = wasReady;
        cols_ = cols;
        timeCol_ = timeCol;
        needed_ = needed;
        return false;
    }

    void onLine(std::string_view line, double host, std::vector<LinkSample>& out) {
        const std::string_view t = trim(line);
        if (t.empty()) return;
        if (!spec_.comment.empty() && t.substr(0, spec_.comment.size()) == spec_.comment) return;
        if (delim_ == 0) delim_ = guessDelimiter(line);
        split(line, delim_, fields_);
        double first = 0;
        if (!fields_.empty() && !parseNumber(fields_[0], first) && tryHeader(line)) return;
        if (!ready_) {  // waiting for the header that names the columns
            counters_.bytesDropped += line.size();
            return;
        }
        split(line, delim_, fields_);
        LinkSample s;
        s.hostTime_s = host;
        bool ok = fields_.size() >= needed_;
        for (std::size_t i = 0; ok && i < cols_.size(); ++i) {
            double v = 0;
            ok = parseNumber(fields_[cols_[i]], v);
            const ColumnSpec& c = spec_.columns[i];
            s.values[channelIndex(c)] = (v * c.scale + c.offset) * c.factor;
        }
        if (ok && spec_.time) {
            ok = parseNumber(fields_[timeCol_], s.deviceTime_s);
            s.deviceTime_s *= spec_.timeFactor;
        }
        if (!ok) {
            ++counters_.malformedFrames;
            counters_.bytesDropped += line.size();
            problem("a csv line with a missing or non-numeric field");
            return;
        }
        if (!spec_.time) s.deviceTime_s = static_cast<double>(index_) / spec_.rate_hz;
        ++index_;
        ++counters_.goodFrames;
        out.push_back(s);
    }

    FileSpec spec_;
    char delim_;
    bool named_ = false, ready_ = false;
    std::vector<std::size_t> cols_;
    std::size_t timeCol_ = 0, needed_ = 0;
    std::vector<std::string_view> fields_;
    LineFramer framer_;
    std::uint64_t index_ = 0;
};

class CsvEncoder : public FrameEncoder {
  public:
    explicit CsvEncoder(FileSpec spec) : spec_(std::move(spec)) {
        const char d = delimiterOf(spec_);
        delim_ = d == 0 ? ',' : d;
        // Indexed columns go where they say; named ones after them, in mapping order.
        std::size_t next = 0;
        auto place = [&](const ColumnRef& r) {
            if (!r.byName) next = std::max(next, r.index + 1);
        };
        if (spec_.time) place(*spec_.time);
        for (const auto& c : spec_.columns) place(c.ref);
        auto pos = [&](const ColumnRef& r) { return r.byName ? next++ : r.index; };
        if (spec_.time) timePos_ = pos(*spec_.time);
        for (const auto& c : spec_.columns) colPos_.push_back(pos(c.ref));
        width_ = next;
        for (std::size_t p : colPos_) width_ = std::max(width_, p + 1);
        if (spec_.time) width_ = std::max(width_, timePos_ + 1);
        names_.resize(width_);
        for (std::size_t i = 0; i < width_; ++i) names_[i] = "c" + std::to_string(i);
        if (spec_.time && spec_.time->byName) names_[timePos_] = spec_.time->name;
        for (std::size_t i = 0; i < colPos_.size(); ++i)
            if (spec_.columns[i].ref.byName) names_[colPos_[i]] = spec_.columns[i].ref.name;
    }
    std::string preamble() const override {
        if (!spec_.header) return {};
        std::string out;
        for (std::size_t i = 0; i < width_; ++i) {
            if (i) out.push_back(delim_);
            out += names_[i];
        }
        return out + "\r\n";
    }
    void encode(const LinkSample& s, std::string& out) const override { write(s, out, false); }
    void encodeCorrupt(const LinkSample& s, std::string& out) const override {
        write(s, out, true);
    }
    void garbage(const std::uint8_t* r, std::size_t n, std::string& out) const override {
        for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<char>('a' + r[i] % 26));
        out += "\n";
    }

  private:
    void write(const LinkSample& s, std::string& out, bool corrupt) const {
        std::vector<std::string> cells(width_, "0");
        if (spec_.time) {
            cells[timePos_].clear();
            appendNumber(cells[timePos_], s.deviceTime_s / spec_.timeFactor, 0);
        }
        for (std::size_t i = 0; i < colPos_.size(); ++i) {
            const ColumnSpec& c = spec_.columns[i];
            const double v = s.values[channelIndex(c)];
            std::string& cell = cells[colPos_[i]];
            cell.clear();
            appendNumber(cell, std::isfinite(v) ? (v / c.factor - c.offset) / c.scale : 0.0, 7);
        }
        if (corrupt && !colPos_.empty()) cells[colPos_[0]] = "x";
        for (std::size_t i = 0; i < width_; ++i) {
            if (i) out.push_back(delim_);
            out += cells[i];
        }
        out += "\r\n";
    }

    FileSpec spec_;
    char delim_ = ',';
    std::size_t timePos_ = 0, width_ = 0;
    std::vector<std::size_t> colPos_;
    std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<FrameDecoder> makeCsvDecoder(const std::string& mappingFile) {
    if (mappingFile.empty())
        throw InputError("csv", 0, "the csv protocol needs a column mapping (--mapping FILE)");
    return std::make_unique<CsvDecoder>(singleFile(mappingFile));
}
std::unique_ptr<FrameEncoder> makeCsvEncoder(const std::string& mappingFile) {
    if (mappingFile.empty())
        throw InputError("csv", 0, "the csv protocol needs a column mapping (--mapping FILE)");
    return std::make_unique<CsvEncoder>(singleFile(mappingFile));
}

}  // namespace pednav::detail
