#include "importer_support.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>

namespace pednav::detail {

const char* badFieldKind(std::string_view field) {
    std::string_view f = trim(field);
    if (f.empty()) return "empty number field";
    if (f.front() == '+' || f.front() == '-') f.remove_prefix(1);
    std::string low(f);
    for (char& c : low)
        if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (low == "nan" || low == "inf" || low == "infinity" || low == "1.#inf" || low == "1.#qnan")
        return "NaN or Inf in a number field";
    double v = 0;
    // from_chars accepts huge exponents as out-of-range: call those infinite too.
    if (!parseDouble(field, v) && low.find_first_not_of("0123456789.e+-") == std::string::npos)
        return "number out of range (Inf) in a number field";
    return "text in a number field";
}

void LineStats::bad(const LineReader& reader, const std::string& kind) {
    ++bad_;
    const std::string k =
        reader.lastLineUnterminated() ? "truncated last line (" + kind + ")" : kind;
    if (firstBad_ == 0) {
        firstBad_ = reader.lineNumber();
        firstKind_ = k;
    }
    warnings_.add(k, file_, reader.lineNumber());
}

void LineStats::check(std::size_t lastLine) const {
    if (lastLine == 0) throw InputError(file_, 0, "empty file");
    if (good_ == 0 && bad_ == 0) throw InputError(file_, lastLine, "no data lines");
    if (good_ == 0)
        throw InputError(file_, firstBad_,
                         "no usable data line (first problem: " + firstKind_ + ")");
    if (bad_ > good_)
        throw InputError(file_, firstBad_,
                         std::to_string(bad_) + " of " + std::to_string(bad_ + good_) +
                             " data lines are unusable (first problem: " + firstKind_ + ")");
}

ProgressFn subProgress(const ProgressFn& progress, double from, double to) {
    if (!progress) return {};
    return [progress, from, to](double f) { return progress(from + (to - from) * f); };
}

std::string readSmallFile(const std::string& path, std::size_t maxBytes) {
    LineReader reader(path);
    if (reader.fileSize() > maxBytes)
        throw InputError(
            path, 0,
            "too large for a sidecar file (" + std::to_string(reader.fileSize()) + " bytes)");
    std::string text;
    std::string_view line;
    while (reader.next(line)) {
        text.append(line.data(), line.size());
        text.push_back('\n');
        if (text.size() > maxBytes) throw InputError(path, reader.lineNumber(), "file too large");
    }
    return text;
}

nlohmann::json parseJsonLenient(const std::string& text, const std::string& file) {
    // Replace the bare words NaN / Infinity / -Infinity outside strings by null. Only columns
    // shift ("NaN" is one byte shorter than "null"); line numbers stay those of `text`.
    std::string clean;
    clean.reserve(text.size() + 64);
    bool inString = false;
    auto isWordChar = [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
    };
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (inString) {
            clean.push_back(c);
            if (c == '\\' && i + 1 < text.size())
                clean.push_back(text[++i]);
            else if (c == '"')
                inString = false;
            continue;
        }
        if (c == '"') {
            inString = true;
            clean.push_back(c);
            continue;
        }
        bool replaced = false;
        for (const char* word : {"-Infinity", "Infinity", "NaN"}) {
            const std::size_t len = std::char_traits<char>::length(word);
            if (text.compare(i, len, word) == 0 &&
                (i + len >= text.size() || !isWordChar(text[i + len])) &&
                (i == 0 || !isWordChar(text[i - 1]))) {
                clean += "null";
                i += len - 1;
                replaced = true;
                break;
            }
        }
        if (!replaced) clean.push_back(c);
    }
    try {
        return nlohmann::json::parse(clean);
    } catch (const nlohmann::json::parse_error& e) {
        // e.byte is the 1-based index of the last character read.
        std::size_t pos = std::min<std::size_t>(e.byte > 0 ? e.byte - 1 : 0, clean.size());
        if (pos == clean.size() && pos > 0 && clean.back() == '\n') --pos;  // unexpected end
        std::size_t line =
            1 + static_cast<std::size_t>(std::count(clean.begin(), clean.begin() + pos, '\n'));
        std::string what = e.what();
        auto colon = what.find("syntax error");
        throw InputError(
            file, line,
            "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon)));
    }
}

std::size_t interpolateOnto(const std::vector<double>& t, const std::vector<double>& v,
                            const std::vector<double>& dst, std::vector<double>& out) {
    out.resize(dst.size());
    std::size_t outside = 0;
    const std::size_t n = t.size();
    std::size_t j = 0;
    for (std::size_t i = 0; i < dst.size(); ++i) {
        const double x = dst[i];
        if (n == 0) {
            out[i] = 0.0;
            ++outside;
            continue;
        }
        if (x <= t.front()) {
            out[i] = v.front();
            outside += (x < t.front());
            continue;
        }
        if (x >= t.back()) {
            out[i] = v.back();
            outside += (x > t.back());
            continue;
        }
        while (j + 1 < n && t[j + 1] < x) ++j;
        // t[j] < x <= t[j+1]
        const double w = (x - t[j]) / (t[j + 1] - t[j]);
        out[i] = v[j] + w * (v[j + 1] - v[j]);
    }
    return outside;
}

std::vector<std::vector<double>> resampleSeries(const Series& s, const std::vector<double>& dst,
                                                double maxGap_s,
                                                std::vector<std::string>& warnings) {
    std::vector<std::vector<double>> out(s.axes.size());
    for (std::size_t a = 0; a < s.axes.size(); ++a) interpolateOnto(s.t, s.axes[a], dst, out[a]);
    // Like a gap, a hold at either end of up to maxGap_s passes silently (two streams started
    // and stopped together never line up exactly); only longer holds are reported.
    const double tol = maxGap_s;
    std::size_t outside = 0;
    if (!s.t.empty())
        for (double x : dst) outside += (x < s.t.front() - tol || x > s.t.back() + tol);
    if (outside > 0 && !s.t.empty() && !dst.empty()) {
        warnings.push_back(
            placeMessage(s.file, 0,
                         s.name + " covers " + formatNumber(s.t.front()) + ".." +
                             formatNumber(s.t.back()) + " s but the time base covers " +
                             formatNumber(dst.front()) + ".." + formatNumber(dst.back()) +
                             " s: " + std::to_string(outside) + " samples more than " +
                             formatNumber(maxGap_s) + " s outside held at the nearest value"));
    }
    if (!dst.empty() && s.t.size() >= 2) {
        std::size_t gaps = 0;
        double longest = 0.0, at = 0.0;
        for (std::size_t i = 1; i < s.t.size(); ++i) {
            const double g = s.t[i] - s.t[i - 1];
            if (g > maxGap_s && s.t[i] > dst.front() && s.t[i - 1] < dst.back()) {
                ++gaps;
                if (g > longest) {
                    longest = g;
                    at = s.t[i - 1];
                }
            }
        }
        if (gaps > 0)
            warnings.push_back(placeMessage(
                s.file, 0,
                s.name + " has " + std::to_string(gaps) + " gap(s) longer than " +
                    formatNumber(maxGap_s) + " s (longest " + formatNumber(longest) +
                    " s after t=" + formatNumber(at) + " s), interpolated linearly across"));
    }
    return out;
}

std::string formatNumber(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

}  // namespace pednav::detail
