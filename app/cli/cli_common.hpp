// Shared pieces of pednav-cli: argument parsing, exit codes, input loading.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "pednav/core/import.hpp"

namespace pednav::cli {

/// Exit status of every command (docs/cli.md): 0 success, 1 usage error,
/// 2 bad input (message on stderr).
enum ExitCode { kOk = 0, kUsage = 1, kBadInput = 2 };

/// A usage error: wrong or missing arguments.
class UsageError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// Parsed arguments: positionals, and --name value / --flag options.
struct Args {
    std::vector<std::string> positional;
    std::map<std::string, std::string> options;  ///< "--out" -> "DIR"; flags map to ""

    bool has(const std::string& name) const { return options.count(name) > 0; }
    std::string get(const std::string& name, const std::string& fallback = {}) const;
    double getDouble(const std::string& name, double fallback) const;
    long long getInt(const std::string& name, long long fallback) const;
};

/// Parses argv[first..]. `valued` lists the options that take a value; `flags`
/// those that do not. Unknown options are a UsageError.
Args parseArgs(int argc, char** argv, int first, const std::vector<std::string>& valued,
               const std::vector<std::string>& flags = {});

/// Imports INPUT honouring --format and --mapping.
Recording loadInput(const std::string& path, const Args& args);

/// Prints each import warning to stderr ("warning: FILE:LINE: ...").
void printWarnings(const Recording& rec);

// Commands. Each returns an ExitCode and may throw UsageError or InputError.
int cmdInfo(int argc, char** argv);
int cmdConvert(int argc, char** argv);
int cmdSimulate(int argc, char** argv);
int cmdProcess(int argc, char** argv);    ///< steps.csv + summary.json (issue 3)
int cmdCalibrate(int argc, char** argv);  ///< calibration profile JSON (issue 5)
int cmdEmulate(int argc, char** argv);    ///< stream a recording as a live unit (issue 7)
int cmdRecord(int argc, char** argv);     ///< record a live stream (issue 7)

}  // namespace pednav::cli
