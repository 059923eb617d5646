// POSIX serial ports and pseudo-terminals for `emulate` and `record` (docs/protocol.md).
#pragma once

#include <string>

namespace pednav::cli {

/// Puts the terminal `fd` in raw mode (8N1, no echo, no line editing, no CR/LF mapping) at
/// `baud` (0: keep the speed; ptys ignore it). Throws InputError naming `path`.
void setRawTerminal(int fd, long baud, const std::string& path);

/// Opens a serial port or pty slave for reading and writing, non-blocking, raw. Returns -1 and
/// sets `error` (without the path) when it cannot be opened (the caller may retry).
int openPort(const std::string& path, long baud, std::string& error);

/// Seconds on a monotonic clock.
double monotonicSeconds();

}  // namespace pednav::cli
