#include "pednav/core/recording.hpp"

#include <cmath>

#include <algorithm>
#include <stdexcept>

namespace pednav {

const char* channelKindName(ChannelKind kind) {
    switch (kind) {
        case ChannelKind::Acceleration:
            return "acc";
        case ChannelKind::AngularRate:
            return "gyro";
        case ChannelKind::MagneticField:
            return "mag";
        case ChannelKind::Pressure:
            return "pressure";
    }
    return "?";
}

std::optional<ChannelKind> channelKindFromName(const std::string& name) {
    if (name == "acc" || name == "accel" || name == "accelerometer")
        return ChannelKind::Acceleration;
    if (name == "gyro" || name == "gyr" || name == "gyroscope") return ChannelKind::AngularRate;
    if (name == "mag" || name == "magnetometer" || name == "compass")
        return ChannelKind::MagneticField;
    if (name == "pressure" || name == "pres" || name == "baro") return ChannelKind::Pressure;
    return std::nullopt;
}

const char* canonicalUnit(ChannelKind kind) {
    switch (kind) {
        case ChannelKind::Acceleration:
            return "m/s^2";
        case ChannelKind::AngularRate:
            return "rad/s";
        case ChannelKind::MagneticField:
            return "uT";
        case ChannelKind::Pressure:
            return "hPa";
    }
    return "";
}

int Channel::axisIndex(const std::string& axis) const {
    for (std::size_t i = 0; i < axisNames.size(); ++i)
        if (axisNames[i] == axis) return static_cast<int>(i);
    return -1;
}

const char* mountingName(Mounting m) {
    switch (m) {
        case Mounting::Auto:
            return "auto";
        case Mounting::PlusX:
            return "+x";
        case Mounting::MinusX:
            return "-x";
        case Mounting::PlusY:
            return "+y";
        case Mounting::MinusY:
            return "-y";
        case Mounting::PlusZ:
            return "+z";
        case Mounting::MinusZ:
            return "-z";
    }
    return "auto";
}

std::optional<Mounting> mountingFromName(const std::string& name) {
    for (Mounting m : {Mounting::Auto, Mounting::PlusX, Mounting::MinusX, Mounting::PlusY,
                       Mounting::MinusY, Mounting::PlusZ, Mounting::MinusZ})
        if (name == mountingName(m)) return m;
    if (name == "x") return Mounting::PlusX;
    if (name == "y") return Mounting::PlusY;
    if (name == "z") return Mounting::PlusZ;
    return std::nullopt;
}

const char* stepTypeName(StepType t) {
    switch (t) {
        case StepType::Forward:
            return "forward";
        case StepType::Backward:
            return "backward";
        case StepType::Left:
            return "left";
        case StepType::Right:
            return "right";
        case StepType::Unknown:
            return "unknown";
    }
    return "unknown";
}

const char* truthStepEventName(TruthStepEvent e) {
    return e == TruthStepEvent::Contact ? "contact" : "start";
}

std::optional<TruthStepEvent> truthStepEventFromName(const std::string& name) {
    for (TruthStepEvent e : {TruthStepEvent::Start, TruthStepEvent::Contact})
        if (name == truthStepEventName(e)) return e;
    return std::nullopt;
}

std::optional<StepType> stepTypeFromName(const std::string& name) {
    for (StepType t : {StepType::Forward, StepType::Backward, StepType::Left, StepType::Right,
                       StepType::Unknown})
        if (name == stepTypeName(t)) return t;
    return std::nullopt;
}

double Recording::meanRate_hz() const {
    double d = duration_s();
    return d > 0 ? static_cast<double>(time_s.size() - 1) / d : 0.0;
}

const Channel* Recording::find(ChannelKind kind) const {
    for (const auto& c : channels)
        if (c.kind == kind) return &c;
    return nullptr;
}

Recording::GyroLayout Recording::gyroLayout() const {
    GyroLayout g;
    g.channel = find(ChannelKind::AngularRate);
    if (!g.channel || g.channel->axisCount() == 0) return {};
    if (g.channel->axisCount() >= 3) {
        g.axes = 3;
    } else {
        g.axes = 1;
        g.zAxis = static_cast<std::size_t>(std::max(0, g.channel->axisIndex("z")));
    }
    return g;
}

Channel* Recording::find(ChannelKind kind) {
    for (auto& c : channels)
        if (c.kind == kind) return &c;
    return nullptr;
}

Channel& Recording::addChannel(ChannelKind kind, const std::string& unit,
                               const std::vector<std::string>& axisNames) {
    Channel* c = find(kind);
    if (!c) {
        channels.emplace_back();
        c = &channels.back();
    }
    c->kind = kind;
    c->name = channelKindName(kind);
    c->unit = unit;
    c->axisNames = axisNames;
    c->axes.assign(axisNames.size(), std::vector<double>(time_s.size(), 0.0));
    return *c;
}

void Recording::validate() const {
    if (!find(ChannelKind::Acceleration))
        throw std::runtime_error("recording has no acceleration channel");
    for (const auto& c : channels) {
        if (c.axes.empty()) throw std::runtime_error("channel " + c.name + " has no axes");
        if (c.axes.size() != c.axisNames.size())
            throw std::runtime_error("channel " + c.name + " has unnamed axes");
        for (const auto& a : c.axes)
            if (a.size() != time_s.size())
                throw std::runtime_error("channel " + c.name + " has " + std::to_string(a.size()) +
                                         " samples, time has " + std::to_string(time_s.size()));
    }
    if (!hostTime_s.empty() && hostTime_s.size() != time_s.size())
        throw std::runtime_error("host time has " + std::to_string(hostTime_s.size()) +
                                 " samples, time has " + std::to_string(time_s.size()));
    for (std::size_t i = 1; i < time_s.size(); ++i)
        if (!(time_s[i] > time_s[i - 1]))
            throw std::runtime_error("time is not strictly increasing at sample " +
                                     std::to_string(i));
}

std::size_t timeOutliersBefore(const std::vector<double>& t, std::size_t end, double tNext,
                               double tNeighbour) {
    if (end == 0 || end > t.size() || tNext > t[end - 1]) return 0;
    std::size_t k = 0;
    while (k < end && !(t[end - 1 - k] < tNext)) ++k;  // the accepted samples at or after tNext
    if (k > kMaxTimeOutliers) return 0;
    const double ahead = t[end - k] - tNext;
    if (k == end) {  // nothing before them: only a neighbour of tNext can tell
        const double spacing = std::abs(tNeighbour - tNext);
        return std::isfinite(tNeighbour) && spacing > 0.0 && tNeighbour < t[end - k] &&
                       ahead > kTimeOutlierRatio * spacing
                   ? k
                   : 0;
    }
    const double progress = tNext - t[end - k - 1];
    return ahead > kTimeOutlierRatio * progress ? k : 0;
}

std::size_t dropNonIncreasing(Recording& rec) {
    const std::size_t n = rec.time_s.size();
    if (!rec.hostTime_s.empty() && rec.hostTime_s.size() != n)
        throw std::invalid_argument("dropNonIncreasing: host time has " +
                                    std::to_string(rec.hostTime_s.size()) + " samples, time has " +
                                    std::to_string(n));
    const bool host = !rec.hostTime_s.empty();
    std::size_t w = 0;
    std::size_t dropped = 0;
    for (std::size_t r = 0; r < n; ++r) {
        if (w > 0 && !(rec.time_s[r] > rec.time_s[w - 1])) {
            const double after = r + 1 < n ? rec.time_s[r + 1] : std::nan("");
            const std::size_t k = timeOutliersBefore(rec.time_s, w, rec.time_s[r], after);
            dropped += k == 0 ? 1 : k;
            if (k == 0) continue;
            w -= k;  // the samples that had jumped ahead go; this one takes their place
        }
        if (w != r) {
            rec.time_s[w] = rec.time_s[r];
            if (host) rec.hostTime_s[w] = rec.hostTime_s[r];
            for (auto& c : rec.channels)
                for (auto& a : c.axes) a[w] = a[r];
        }
        ++w;
    }
    rec.time_s.resize(w);
    if (host) rec.hostTime_s.resize(w);
    for (auto& c : rec.channels)
        for (auto& a : c.axes) a.resize(w);
    return dropped;
}

}  // namespace pednav
