// pednav-cli record: record a live stream to a native recording (issue 7, docs/protocol.md).
#include <poll.h>
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "link_options.hpp"
#include "pednav/core/link_recorder.hpp"
#include "serial_posix.hpp"

namespace pednav::cli {

namespace {

/// SIGINT/SIGTERM as a file descriptor (no global flag): blocked, then read through poll.
class StopSignals {
  public:
    StopSignals() {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGINT);
        sigaddset(&set, SIGTERM);
        sigprocmask(SIG_BLOCK, &set, &old_);
        fd_ = signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
    }
    ~StopSignals() {
        if (fd_ >= 0) ::close(fd_);
        sigprocmask(SIG_SETMASK, &old_, nullptr);
    }
    int fd() const { return fd_; }

  private:
    int fd_ = -1;
    sigset_t old_;
};

}  // namespace

int cmdRecord(int argc, char** argv) {
    Args a = parseArgs(argc, argv, 2,
                       {"--port", "--protocol", "--out", "--duration", "--baud", "--mapping",
                        "--raw-scale", "--rate"});
    if (!a.positional.empty() || !a.has("--port") || !a.has("--out"))
        throw UsageError(
            "usage: pednav-cli record --port DEV --protocol P --out FILE [--duration S] "
            "[--baud B] [--mapping FILE] [--raw-scale acc=A,gyro=G,mag=M] [--rate HZ]");
    const ProtocolOptions proto = protocolOptions(a);
    const std::string port = a.get("--port"), out = a.get("--out");
    const double duration = a.getDouble("--duration", 0.0);
    const long baud = static_cast<long>(a.getInt("--baud", 115200));
    auto decoder = makeDecoder(proto);

    StopSignals stop;
    std::string err;
    int fd = openPort(port, baud, err);
    if (fd < 0) throw InputError(port, 0, "cannot open the port: " + err);

    const double start = monotonicSeconds();
    double lastTry = start;
    std::uint64_t reconnects = 0;
    LinkRecorder recorder(out, port, proto.name);
    std::vector<LinkSample> batch;
    std::vector<std::uint8_t> buf(1 << 16);
    bool stopping = false;
    while (!stopping) {
        const double now = monotonicSeconds();
        if (duration > 0 && now - start >= duration) break;
        if (fd < 0 && now - lastTry >= 0.25) {  // reconnection attempts, 4 per second
            lastTry = now;
            fd = openPort(port, baud, err);
            if (fd >= 0) {
                ++reconnects;
                std::cerr << "pednav-cli record: " << port << ": reconnected\n";
                err.clear();
            }
        }
        pollfd p[2] = {{stop.fd(), POLLIN, 0}, {fd, POLLIN, 0}};
        const int n = ::poll(p, fd >= 0 ? 2 : 1, 100);
        if (n > 0 && (p[0].revents & POLLIN)) {
            signalfd_siginfo info;
            while (::read(stop.fd(), &info, sizeof info) == sizeof info) {
            }  // consumed: not delivered again when the mask is restored
            stopping = true;
        }
        if (fd >= 0 && n > 0 && (p[1].revents & (POLLIN | POLLHUP | POLLERR))) {
            const ssize_t r = ::read(fd, buf.data(), buf.size());
            if (r > 0) {
                batch.clear();
                decoder->feed(buf.data(), static_cast<std::size_t>(r), monotonicSeconds() - start,
                              batch);
                recorder.add(batch);
            } else if ((r == 0 && (p[1].revents & (POLLHUP | POLLERR))) ||
                       (r < 0 && errno != EAGAIN && errno != EINTR)) {
                // A raw tty (VMIN = VTIME = 0) reads 0 bytes when idle: only a 0 with POLLHUP
                // or POLLERR, or a real error (EIO when unplugged), is a hang-up.
                std::cerr << "pednav-cli record: " << port << ": "
                          << (r == 0 ? "hung up" : std::strerror(errno)) << "; reconnecting\n";
                ::close(fd);
                fd = -1;
                decoder->reset();
                lastTry = monotonicSeconds();
            }
        }
        recorder.flushIfDue();
    }
    if (fd >= 0) ::close(fd);
    if (!recorder.close()) std::cerr << "pednav-cli record: " << port << ": no frame received\n";
    const LinkCounters& c = decoder->counters();
    nlohmann::ordered_json j;
    j["port"] = port;
    j["protocol"] = proto.name;
    j["out"] = out;
    j["good_frames"] = c.goodFrames;
    j["bad_checksums"] = c.badChecksums;
    j["malformed_frames"] = c.malformedFrames;
    j["bytes_dropped"] = c.bytesDropped;
    j["bytes_in"] = c.bytesIn;
    j["samples"] = recorder.rows();
    j["reconnects"] = reconnects;
    j["duration_s"] = monotonicSeconds() - start;
    if (!decoder->lastProblem().empty()) j["last_problem"] = decoder->lastProblem();
    std::cout << j.dump() << std::endl;
    return kOk;
}

}  // namespace pednav::cli
