#include "test_support.hpp"

#include <cstdlib>
#include <filesystem>

namespace pednav::test {

namespace {
std::string env(const char* name) {
    const char* v = std::getenv(name);
    return v ? std::string(v) : std::string();
}
}  // namespace

std::string sharedDataDir() {
    std::string d = env("PEDNAV_SHARED_DATA");
    std::error_code ec;
    if (d.empty() || !std::filesystem::is_directory(d, ec)) return {};
    return d;
}

std::string sourceDir() {
    return env("PEDNAV_SOURCE_DIR");
}
std::string cliPath() {
    return env("PEDNAV_CLI");
}

}  // namespace pednav::test
