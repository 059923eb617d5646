// Shared helpers for the QTest suites.
#pragma once

#include <QProcess>
#include <string>

namespace pednav::test {

/// Kills a child process on scope exit if it is still running (bounded wait).
struct ProcessGuard {
    QProcess& p;
    ~ProcessGuard() {
        if (p.state() != QProcess::NotRunning) {
            p.kill();
            p.waitForFinished(5000);
        }
    }
};

/// The folder of the shared real recordings (env PEDNAV_SHARED_DATA, set by
/// ctest), or an empty string when it is absent.
std::string sharedDataDir();
/// The source tree (env PEDNAV_SOURCE_DIR).
std::string sourceDir();
/// The pednav-cli executable (env PEDNAV_CLI).
std::string cliPath();

}  // namespace pednav::test

/// Skips the current test function, and only it, when ../shared/data is absent.
/// This is the only skip allowed in the suites (DEVELOPERS.md, Standards).
#define PEDNAV_REQUIRE_SHARED_DATA(dirVar)                      \
    const std::string dirVar = ::pednav::test::sharedDataDir(); \
    if (dirVar.empty())                                         \
    QSKIP("../shared/data is absent (set PEDNAV_SHARED_DATA); data test skipped")
