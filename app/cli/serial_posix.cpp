// POSIX serial helpers (docs/protocol.md).
#include "serial_posix.hpp"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "pednav/core/protocol.hpp"
#include "pednav/core/text_io.hpp"

namespace pednav::cli {

namespace {

bool speedOf(long baud, speed_t& s) {
    switch (baud) {
        case 9600:
            s = B9600;
            return true;
        case 19200:
            s = B19200;
            return true;
        case 38400:
            s = B38400;
            return true;
        case 57600:
            s = B57600;
            return true;
        case 115200:
            s = B115200;
            return true;
        case 230400:
            s = B230400;
            return true;
        case 460800:
            s = B460800;
            return true;
        case 921600:
            s = B921600;
            return true;
        case 1000000:
            s = B1000000;
            return true;
        case 2000000:
            s = B2000000;
            return true;
        default:
            return false;
    }
}

}  // namespace

void setRawTerminal(int fd, long baud, const std::string& path) {
    termios t{};
    if (tcgetattr(fd, &t) != 0)
        throw InputError(path, 0, std::string("not a terminal: ") + std::strerror(errno));
    cfmakeraw(&t);
    t.c_cflag |= CLOCAL | CREAD;
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    if (baud > 0) {
        speed_t s;
        if (!speedOf(baud, s))
            throw InputError(path, 0, "unsupported baud rate " + std::to_string(baud));
        cfsetispeed(&t, s);
        cfsetospeed(&t, s);
    }
    if (tcsetattr(fd, TCSANOW, &t) != 0)
        throw InputError(path, 0, std::string("cannot set raw mode: ") + std::strerror(errno));
}

int openPort(const std::string& path, long baud, std::string& error) {
    const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        error = std::strerror(e);
        if (e == EACCES) error += kSerialPermissionHint;
        return -1;
    }
    try {
        setRawTerminal(fd, baud, path);
    } catch (const InputError& e) {
        ::close(fd);
        error = e.message();
        return -1;
    }
    return fd;
}

double monotonicSeconds() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

}  // namespace pednav::cli
