// pednav-cli emulate: stream a recording as a live unit would (issue 7, docs/protocol.md).
#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <random>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "link_options.hpp"
#include "serial_posix.hpp"

namespace pednav::cli {

namespace {

struct Event {
    double at_s = 0, length_s = 0;  ///< stream time, wall seconds
    bool hangup = false;
};

struct Faults {
    double garbage = 0, corrupt = 0, drop = 0;
    std::vector<Event> events;
};

Faults parseFaults(const std::string& spec) {
    Faults f;
    std::stringstream ss(spec);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        const auto eq = item.find('=');
        if (eq == std::string::npos) throw UsageError("--faults: '" + item + "' is not KEY=VALUE");
        const std::string k = item.substr(0, eq), v = item.substr(eq + 1);
        if (k == "garbage" || k == "corrupt" || k == "drop") {
            double p = 0;
            if (!parseDouble(v, p) || p < 0 || p > 1)
                throw UsageError("--faults: " + k + " must be a probability in [0, 1]");
            (k == "garbage" ? f.garbage : k == "corrupt" ? f.corrupt : f.drop) = p;
        } else if (k == "pause" || k == "hangup") {
            const auto at = v.find('@');
            Event e;
            e.hangup = k == "hangup";
            if (at == std::string::npos || !parseDouble(v.substr(0, at), e.length_s) ||
                !parseDouble(v.substr(at + 1), e.at_s) || e.length_s < 0 || e.at_s < 0)
                throw UsageError("--faults: " + k + " must be SECONDS@STREAM_TIME, e.g. " + k +
                                 "=2@10");
            f.events.push_back(e);
        } else {
            throw UsageError("--faults: unknown fault '" + k +
                             "' (garbage, corrupt, drop, pause, hangup)");
        }
    }
    std::sort(f.events.begin(), f.events.end(),
              [](const Event& a, const Event& b) { return a.at_s < b.at_s; });
    return f;
}

void sleepFor(double s) {
    if (s > 0) std::this_thread::sleep_for(std::chrono::duration<double>(s));
}

/// The link the unit writes to: a pty it owns, or a given port.
class UnitLink {
  public:
    UnitLink(bool pty, std::string port, long baud, std::string link)
        : pty_(pty), port_(std::move(port)), baud_(baud), link_(std::move(link)) {}
    ~UnitLink() { close(); }

    void open() {
        if (pty_) {
            fd_ = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
            if (fd_ < 0 || grantpt(fd_) != 0 || unlockpt(fd_) != 0)
                throw InputError("pty", 0, std::string("cannot create: ") + std::strerror(errno));
            char name[256];
            if (ptsname_r(fd_, name, sizeof name) != 0)
                throw InputError("pty", 0, std::string("ptsname: ") + std::strerror(errno));
            path_ = name;
            // Open the slave once: raw mode for whoever opens it next, and from then on the
            // master reports POLLHUP while no reader has it open.
            std::string err;
            const int s = openPort(path_, 0, err);
            if (s < 0) throw InputError(path_, 0, err);
            ::close(s);
            if (!link_.empty()) {
                const std::string tmp = link_ + ".tmp";
                ::unlink(tmp.c_str());
                if (::symlink(path_.c_str(), tmp.c_str()) != 0 ||
                    ::rename(tmp.c_str(), link_.c_str()) != 0)
                    throw InputError(link_, 0, std::string("cannot link: ") + std::strerror(errno));
            }
        } else {
            std::string err;
            fd_ = openPort(port_, baud_, err);
            if (fd_ < 0) throw InputError(port_, 0, err);
            path_ = port_;
        }
    }
    void close() {
        if (fd_ >= 0) ::close(fd_);
        fd_ = -1;
    }
    /// A hangup: the link name goes first, then the pty. Once closed, its device number is
    /// free for the system to give to another terminal; a reader reopening the link during
    /// the hangup must find nothing there, not that terminal.
    void hangUp() {
        if (pty_ && !link_.empty()) ::unlink(link_.c_str());
        close();
    }
    /// True when someone has the pty slave open (always true for a port).
    bool readerPresent() const {
        if (!pty_ || fd_ < 0) return fd_ >= 0;
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 0);
        return !(p.revents & POLLHUP);
    }
    bool waitReader(double timeout_s) const {
        const double end = monotonicSeconds() + timeout_s;
        while (!readerPresent()) {
            if (monotonicSeconds() >= end) return false;
            sleepFor(0.02);
        }
        return true;
    }
    /// Writes all of `data`; false when the reader is gone or stalls for 2 s (data dropped).
    bool write(const std::string& data) {
        if (!readerPresent()) return false;
        std::size_t done = 0;
        while (done < data.size()) {
            const ssize_t w = ::write(fd_, data.data() + done, data.size() - done);
            if (w > 0) {
                done += static_cast<std::size_t>(w);
                continue;
            }
            if (w < 0 && errno != EAGAIN && errno != EINTR) return false;
            pollfd p{fd_, POLLOUT, 0};
            if (::poll(&p, 1, 2000) <= 0 || (p.revents & (POLLHUP | POLLERR))) return false;
        }
        return true;
    }
    const std::string& path() const { return path_; }

  private:
    bool pty_;
    std::string port_;
    long baud_;
    std::string link_, path_;
    int fd_ = -1;
};

}  // namespace

int cmdEmulate(int argc, char** argv) {
    Args a = parseArgs(
        argc, argv, 2,
        {"--protocol", "--port", "--speed", "--baud", "--faults", "--duration", "--mapping",
         "--raw-scale", "--rate", "--link", "--wait-reader", "--seed", "--linger"},
        {"--pty"});
    const char* usage =
        "usage: pednav-cli emulate FILE --protocol P (--pty | --port DEV) [--speed X] "
        "[--baud B] [--faults SPEC] [--duration S] [--link PATH] [--wait-reader S] [--seed N]";
    if (a.positional.size() != 1) throw UsageError(usage);
    if (a.has("--pty") == a.has("--port")) throw UsageError("give one of --pty or --port DEV");
    const ProtocolOptions proto = protocolOptions(a);
    const double speed = a.getDouble("--speed", 1.0);
    if (!(speed > 0)) throw UsageError("--speed must be > 0");
    const long baud = static_cast<long>(a.getInt("--baud", 115200));
    const double duration = a.getDouble("--duration", 0.0);
    const double waitReader = a.getDouble("--wait-reader", 0.0);
    const double linger = a.getDouble("--linger", 1.0);
    const Faults faults = parseFaults(a.get("--faults"));

    ImportOptions io;
    const Recording rec = importRecording(a.positional[0], io);
    printWarnings(rec);
    const std::vector<LinkSample> samples = linkSamplesOf(rec);
    auto encoder = makeEncoder(proto);

    UnitLink link(a.has("--pty"), a.get("--port"), baud, a.get("--link"));
    link.open();
    std::cout << link.path() << std::endl;  // first line, flushed
    if (waitReader > 0 && !link.waitReader(waitReader))
        std::cerr << "pednav-cli emulate: no reader on " << link.path() << " after " << waitReader
                  << " s; streaming anyway\n";

    std::mt19937_64 rng(static_cast<std::uint64_t>(a.getInt("--seed", 1)));
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    std::uniform_int_distribution<int> garbageLen(1, 16), byte(0, 255);
    std::uint64_t sent = 0, corrupted = 0, dropped = 0, garbageBytes = 0, unsent = 0, hangups = 0,
                  pauses = 0;
    std::string batch = encoder->preamble();
    std::uint64_t batchGood = 0, batchCorrupt = 0;
    auto flushBatch = [&]() {
        if (batch.empty()) return;
        if (link.write(batch)) {
            sent += batchGood;
            corrupted += batchCorrupt;
        } else {
            unsent += batchGood + batchCorrupt;
        }
        batch.clear();
        batchGood = batchCorrupt = 0;
    };

    const double t0 = samples.empty() ? 0.0 : samples.front().deviceTime_s;
    double wallStart = monotonicSeconds(), shifted = 0.0;
    std::size_t nextEvent = 0;
    std::vector<std::uint8_t> junk;
    for (std::size_t i = 0; i < samples.size(); ++i) {
        const double st = samples[i].deviceTime_s - t0;
        if (duration > 0 && st > duration) break;
        while (nextEvent < faults.events.size() && st >= faults.events[nextEvent].at_s) {
            const Event& e = faults.events[nextEvent++];
            flushBatch();
            if (e.hangup) {
                ++hangups;
                link.hangUp();
                std::cerr << "pednav-cli emulate: hung up " << link.path() << " for " << e.length_s
                          << " s\n";
                sleepFor(e.length_s);
                const std::string old = link.path();
                link.open();
                std::cerr << "pednav-cli emulate: reopened as " << link.path()
                          << (link.path() == old ? " (same path)" : " (new path)") << "\n";
                if (waitReader > 0) link.waitReader(waitReader);
                batch = encoder->preamble();
            } else {
                ++pauses;
                sleepFor(e.length_s);
            }
            shifted = monotonicSeconds() - wallStart - st / speed;
        }
        const double due = wallStart + shifted + st / speed;
        const double now = monotonicSeconds();
        if (due > now + 0.002) {
            flushBatch();
            sleepFor(due - now);
        }
        if (u01(rng) < faults.drop) {
            ++dropped;
            continue;
        }
        if (u01(rng) < faults.garbage) {
            junk.resize(static_cast<std::size_t>(garbageLen(rng)));
            for (auto& b : junk) b = static_cast<std::uint8_t>(byte(rng));
            const std::size_t before = batch.size();
            encoder->garbage(junk.data(), junk.size(), batch);
            garbageBytes += batch.size() - before;
        }
        if (u01(rng) < faults.corrupt) {
            encoder->encodeCorrupt(samples[i], batch);
            ++batchCorrupt;
        } else {
            encoder->encode(samples[i], batch);
            ++batchGood;
        }
        if (batch.size() > 4096) flushBatch();
    }
    flushBatch();
    sleepFor(linger);  // let the reader drain the link before hanging up
    link.close();
    nlohmann::ordered_json j;
    j["path"] = link.path();
    j["protocol"] = proto.name;
    j["frames_sent"] = sent;
    j["corrupted_sent"] = corrupted;
    j["dropped"] = dropped;
    j["unsent"] = unsent;
    j["garbage_bytes"] = garbageBytes;
    j["pauses"] = pauses;
    j["hangups"] = hangups;
    std::cout << j.dump() << std::endl;
    return kOk;
}

}  // namespace pednav::cli
