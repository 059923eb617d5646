#include "cli_common.hpp"

#include <algorithm>
#include <iostream>

namespace pednav::cli {

std::string Args::get(const std::string& name, const std::string& fallback) const {
    auto it = options.find(name);
    return it == options.end() ? fallback : it->second;
}

double Args::getDouble(const std::string& name, double fallback) const {
    auto it = options.find(name);
    if (it == options.end()) return fallback;
    double v;
    if (!parseDouble(it->second, v))
        throw UsageError(name + " needs a number, got '" + it->second + "'");
    return v;
}

long long Args::getInt(const std::string& name, long long fallback) const {
    auto it = options.find(name);
    if (it == options.end()) return fallback;
    std::int64_t v;
    if (!parseInt64(it->second, v))
        throw UsageError(name + " needs an integer, got '" + it->second + "'");
    return static_cast<long long>(v);
}

Args parseArgs(int argc, char** argv, int first, const std::vector<std::string>& valued,
               const std::vector<std::string>& flags) {
    Args a;
    for (int i = first; i < argc; ++i) {
        std::string s = argv[i];
        if (s.size() > 2 && s.compare(0, 2, "--") == 0) {
            std::string value;
            auto eq = s.find('=');
            bool inlineValue = eq != std::string::npos;
            if (inlineValue) {
                value = s.substr(eq + 1);
                s = s.substr(0, eq);
            }
            if (std::find(valued.begin(), valued.end(), s) != valued.end()) {
                if (!inlineValue) {
                    if (i + 1 >= argc) throw UsageError(s + " needs a value");
                    value = argv[++i];
                }
                a.options[s] = value;
            } else if (std::find(flags.begin(), flags.end(), s) != flags.end()) {
                a.options[s] = "";
            } else {
                throw UsageError("unknown option " + s);
            }
        } else {
            a.positional.push_back(s);
        }
    }
    return a;
}

Recording loadInput(const std::string& path, const Args& args) {
    ImportOptions opt;
    opt.format = args.get("--format", "auto");
    opt.mappingPath = args.get("--mapping");
    if (opt.format != "auto") {
        auto names = importerNames();
        if (std::find(names.begin(), names.end(), opt.format) == names.end()) {
            std::string list;
            for (auto& n : names) list += " " + n;
            throw UsageError("unknown --format '" + opt.format + "' (auto" + list + ")");
        }
    }
    return importRecording(path, opt);
}

void printWarnings(const Recording& rec) {
    for (const auto& w : rec.warnings) std::cerr << "warning: " << w << "\n";
}

}  // namespace pednav::cli
