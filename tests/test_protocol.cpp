// Frame decoders and encoders of the live link (issue 7, docs/protocol.md): every protocol
// against encoded frames in random chunkings, garbage resynchronisation, exact counters, line
// ends, bounded buffers, golden checksums, and the streaming NativeWriter.
#include <QTemporaryDir>
#include <QtTest>

#include <cmath>
#include <fstream>
#include <random>

#include "pednav/core/import.hpp"
#include "pednav/core/link_recorder.hpp"
#include "pednav/core/protocol.hpp"

using namespace pednav;

namespace {

std::vector<LinkSample> makeSamples(std::size_t n, bool pressure) {
    std::vector<LinkSample> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        LinkSample& s = out[i];
        s.deviceTime_s = 12.5 + 0.01 * double(i);
        const double t = 0.01 * double(i);
        s.values[kAccX] = std::sin(t);
        s.values[kAccY] = 0.25 * std::cos(3 * t);
        s.values[kAccZ] = 9.81 + 0.5 * std::sin(2 * t);
        s.values[kGyroX] = 0.01 * std::sin(t);
        s.values[kGyroY] = -0.02;
        s.values[kGyroZ] = 0.3 * std::cos(t);
        s.values[kMagX] = 21.5;
        s.values[kMagY] = -3.0 + t;
        s.values[kMagZ] = -42.25;
        if (pressure) s.values[kPressure] = 963.5 + 0.001 * double(i);
    }
    return out;
}

/// Feeds `bytes` in random chunks of 1..maxChunk bytes.
std::vector<LinkSample> feedChunked(FrameDecoder& d, const std::string& bytes, unsigned seed,
                                    std::size_t maxChunk) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<std::size_t> len(1, maxChunk);
    std::vector<LinkSample> out;
    std::size_t i = 0;
    double host = 0;
    while (i < bytes.size()) {
        const std::size_t n = std::min(len(rng), bytes.size() - i);
        d.feed(reinterpret_cast<const std::uint8_t*>(bytes.data() + i), n, host, out);
        i += n;
        host += 0.001;
    }
    return out;
}

void compare(const std::vector<LinkSample>& got, const std::vector<LinkSample>& want, double relTol,
             double timeTol) {
    QCOMPARE(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) {
        QVERIFY2(std::abs(got[i].deviceTime_s - want[i].deviceTime_s) <= timeTol,
                 qPrintable(QString("time of sample %1").arg(i)));
        for (std::size_t c = 0; c < kLinkChannelCount; ++c) {
            const double a = got[i].values[c], b = want[i].values[c];
            if (std::isnan(b)) {
                QVERIFY2(std::isnan(a),
                         qPrintable(QString("sample %1 ch %2 absent").arg(i).arg(c)));
                continue;
            }
            QVERIFY2(std::abs(a - b) <= relTol * std::max(1.0, std::abs(b)),
                     qPrintable(QString("sample %1 ch %2: %3 vs %4").arg(i).arg(c).arg(a).arg(b)));
        }
    }
}

std::string writeMapping(const QTemporaryDir& dir) {
    const std::string path = dir.filePath("live.json").toStdString();
    std::ofstream(path) << R"({"schema": "pednav-mapping/1", "delimiter": ",", "header": true,
      "time": {"column": "t_ms", "unit": "ms"},
      "columns": [
        {"column": "ax", "channel": "acc", "axis": "x", "unit": "g"},
        {"column": "ay", "channel": "acc", "axis": "y", "unit": "g"},
        {"column": "az", "channel": "acc", "axis": "z", "unit": "g"},
        {"column": "gz", "channel": "gyro", "axis": "z", "unit": "deg/s"},
        {"column": "mx", "channel": "mag", "axis": "x", "unit": "uT"},
        {"column": "my", "channel": "mag", "axis": "y", "unit": "uT", "scale": 2, "offset": 1},
        {"column": "mz", "channel": "mag", "axis": "z", "unit": "uT"}]})";
    return path;
}

}  // namespace

class TestProtocol : public QObject {
    Q_OBJECT
  private slots:
    void goldenChecksums() {
        const std::string s = "123456789";
        QCOMPARE(int(crc16CcittFalse(reinterpret_cast<const std::uint8_t*>(s.data()), s.size())),
                 0x29B1);
        // The classic NMEA example: $GPGGA,... *47 (XOR of the characters between $ and *).
        const std::string gga = "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,";
        QCOMPARE(int(nmeaChecksum(gga.data(), gga.size())), 0x47);
        // COBS examples from the paper / Wikipedia.
        const std::uint8_t in[] = {0x11, 0x22, 0x00, 0x33};
        std::string enc;
        cobsEncode(in, 4, enc);
        QCOMPARE(enc, std::string("\x03\x11\x22\x02\x33", 5));
        std::vector<std::uint8_t> dec;
        QVERIFY(cobsDecode(reinterpret_cast<const std::uint8_t*>(enc.data()), enc.size(), dec));
        QCOMPARE(dec, std::vector<std::uint8_t>(in, in + 4));
        std::vector<std::uint8_t> big(300);
        for (std::size_t i = 0; i < big.size(); ++i) big[i] = std::uint8_t(i % 255 + 1);
        enc.clear();
        cobsEncode(big.data(), big.size(), enc);
        QVERIFY(enc.find('\0') == std::string::npos);
        QVERIFY(cobsDecode(reinterpret_cast<const std::uint8_t*>(enc.data()), enc.size(), dec));
        QCOMPARE(dec, big);
    }

    void pnsAsciiSentence() {
        auto enc = makeEncoder({"pns-ascii", {}, {}});
        LinkSample s;
        s.deviceTime_s = 1.5;
        s.values[kAccX] = 0.25;
        s.values[kAccY] = -1;
        s.values[kAccZ] = 9.81;
        std::string out;
        enc->encode(s, out);
        const std::string body = "PNS,1.5,0.25,-1,9.81,,,,,,,";
        char hex[3];
        std::snprintf(hex, sizeof hex, "%02X", nmeaChecksum(body.data(), body.size()));
        QCOMPARE(out, "$" + body + "*" + hex + "\r\n");
    }

    void roundTripAllProtocols_data() {
        QTest::addColumn<QString>("protocol");
        QTest::addColumn<int>("maxChunk");
        for (const char* p : {"pns-ascii", "raw", "csv", "cobs"})
            for (int chunk : {1, 7, 64, 4096})
                QTest::newRow(qPrintable(QString("%1/%2").arg(p).arg(chunk))) << p << chunk;
    }
    void roundTripAllProtocols() {
        QFETCH(QString, protocol);
        QFETCH(int, maxChunk);
        QTemporaryDir dir;
        ProtocolOptions o;
        o.name = protocol.toStdString();
        if (o.name == "csv") o.mappingFile = writeMapping(dir);
        o.raw.rate_hz = 100;
        const bool pressure = o.name == "pns-ascii" || o.name == "cobs";
        auto want = makeSamples(500, pressure);
        if (o.name == "csv")
            for (auto& s : want) s.values[kGyroX] = s.values[kGyroY] = NAN;
        auto enc = makeEncoder(o);
        std::string bytes = enc->preamble();
        for (const auto& s : want) enc->encode(s, bytes);
        auto dec = makeDecoder(o);
        auto got = feedChunked(*dec, bytes, 7u + unsigned(maxChunk), std::size_t(maxChunk));
        if (o.name == "raw") {
            for (std::size_t i = 0; i < want.size(); ++i) want[i].deviceTime_s = 0.01 * double(i);
            // Integer counts: each value is within half a count.
            QCOMPARE(got.size(), want.size());
            for (std::size_t i = 0; i < got.size(); ++i)
                for (std::size_t c = 0; c < 9; ++c) {
                    const double scale = c < 3 ? o.raw.acc : c < 6 ? o.raw.gyro : o.raw.mag;
                    QVERIFY(std::abs(got[i].values[c] - want[i].values[c]) <= 0.5 * scale + 1e-12);
                }
        } else {
            compare(got, want, o.name == "cobs" ? 1e-6 : 2e-6, o.name == "cobs" ? 1e-5 : 1e-9);
        }
        const LinkCounters& c = dec->counters();
        QCOMPARE(c.goodFrames, std::uint64_t(want.size()));
        QCOMPARE(c.badChecksums, std::uint64_t(0));
        QCOMPARE(c.malformedFrames, std::uint64_t(0));
        QCOMPARE(c.bytesDropped, std::uint64_t(0));
        QCOMPARE(c.bytesIn, std::uint64_t(bytes.size()));
    }

    void garbageAndCorruptionCountedExactly_data() {
        QTest::addColumn<QString>("protocol");
        for (const char* p : {"pns-ascii", "raw", "cobs"}) QTest::newRow(p) << p;
    }
    void garbageAndCorruptionCountedExactly() {
        QFETCH(QString, protocol);
        ProtocolOptions o;
        o.name = protocol.toStdString();
        auto enc = makeEncoder(o);
        auto samples = makeSamples(2000, true);
        std::mt19937 rng(42);
        std::uniform_real_distribution<double> u(0, 1);
        std::string bytes;
        std::uint64_t good = 0, corrupt = 0, garbage = 0;
        std::vector<std::uint8_t> junk;
        for (const auto& s : samples) {
            if (u(rng) < 0.1) {
                junk.resize(1 + rng() % 16);
                for (auto& b : junk) b = std::uint8_t(rng());
                const std::size_t before = bytes.size();
                enc->garbage(junk.data(), junk.size(), bytes);
                garbage += bytes.size() - before - (o.name == "cobs" ? 1 : 0);
            }
            if (u(rng) < 0.05) {
                const std::size_t before = bytes.size();
                enc->encodeCorrupt(s, bytes);
                ++corrupt;
                // The dropped bytes of a bad frame: all but its terminator(s).
                garbage += bytes.size() - before - (o.name == "cobs" ? 1 : 2);
            } else {
                enc->encode(s, bytes);
                ++good;
            }
        }
        auto dec = makeDecoder(o);
        auto got = feedChunked(*dec, bytes, 3, 50);
        const LinkCounters& c = dec->counters();
        QCOMPARE(c.goodFrames, good);
        QCOMPARE(std::uint64_t(got.size()), good);
        if (o.name == "raw") {
            QCOMPARE(c.malformedFrames, corrupt);  // no checksum: a broken field
        } else {
            QCOMPARE(c.badChecksums, corrupt);
            QCOMPARE(c.malformedFrames, std::uint64_t(0));
        }
        QCOMPARE(c.bytesDropped, garbage);
    }

    void lineEnds_data() {
        QTest::addColumn<QString>("eol");
        QTest::newRow("CR") << "\r";
        QTest::newRow("LF") << "\n";
        QTest::newRow("CRLF") << "\r\n";
    }
    void lineEnds() {
        QFETCH(QString, eol);
        const std::string e = eol.toStdString();
        ProtocolOptions o;
        o.name = "raw";
        o.raw.rate_hz = 50;
        auto dec = makeDecoder(o);
        std::string text;
        for (int i = 0; i < 100; ++i)
            text += "Raw:" + std::to_string(i) + ",-2,8192,16,0,-16,10,20,-30" + e;
        for (std::size_t chunk : {1u, 3u, 1000u}) {
            auto d = makeDecoder(o);
            auto got = feedChunked(*d, text, 1, chunk);
            QCOMPARE(got.size(), std::size_t(100));  // CR-only: every line arrives at its CR
            QCOMPARE(got[99].values[kAccX], 99 * o.raw.acc);
            QCOMPARE(got[10].values[kAccZ], 9.80665);
            QCOMPARE(got[10].values[kGyroX], 16 * o.raw.gyro);
            QCOMPARE(got[10].values[kMagZ], -3.0);
            QCOMPARE(got[99].deviceTime_s, 99 / 50.0);
            QCOMPARE(d->counters().bytesDropped, std::uint64_t(0));
        }
        // pns-ascii too
        auto pe = makeEncoder({"pns-ascii", {}, {}});
        std::string frames;
        for (const auto& s : makeSamples(50, true)) {
            std::string f;
            pe->encode(s, f);
            frames += f.substr(0, f.size() - 2) + e;
        }
        auto pd = makeDecoder({"pns-ascii", {}, {}});
        QCOMPARE(feedChunked(*pd, frames, 2, 5).size(), std::size_t(50));
    }

    void boundedOnEndlessGarbage_data() {
        QTest::addColumn<QString>("protocol");
        for (const char* p : {"pns-ascii", "raw", "cobs"}) QTest::newRow(p) << p;
    }
    void boundedOnEndlessGarbage() {
        QFETCH(QString, protocol);
        ProtocolOptions o;
        o.name = protocol.toStdString();
        auto dec = makeDecoder(o);
        // 4 MB without a terminator (a frame start first, so it is buffered if anything is).
        std::string junk(4096, 'A');
        junk[0] = o.name == "pns-ascii" ? '$' : 'R';
        std::vector<LinkSample> out;
        for (int i = 0; i < 1024; ++i)
            dec->feed(reinterpret_cast<const std::uint8_t*>(junk.data()), junk.size(), 0, out);
        QVERIFY(out.empty());
        const auto& c = dec->counters();
        QCOMPARE(c.bytesIn, std::uint64_t(4096) * 1024);
        // Everything but at most one frame's worth is already counted as dropped.
        QVERIFY(c.bytesDropped + FrameDecoder::kMaxFrame + 1 >= c.bytesIn);
        // And it resynchronises on the next good frame.
        auto enc = makeEncoder(o);
        std::string good = o.name == "cobs" ? std::string(1, '\0') : std::string("\r\n");
        for (const auto& s : makeSamples(3, true)) enc->encode(s, good);
        dec->feed(reinterpret_cast<const std::uint8_t*>(good.data()), good.size(), 0, out);
        QCOMPARE(out.size(), std::size_t(3));
    }

    void badInputNeverCrashes() {
        QTemporaryDir dir;
        std::mt19937 rng(9);
        for (const char* p : {"pns-ascii", "raw", "csv", "cobs"}) {
            ProtocolOptions o;
            o.name = p;
            if (o.name == "csv") o.mappingFile = writeMapping(dir);
            auto dec = makeDecoder(o);
            std::vector<std::uint8_t> bytes(200000);
            for (auto& b : bytes) b = std::uint8_t(rng());
            std::vector<LinkSample> out;
            dec->feed(bytes.data(), bytes.size(), 0, out);
            QCOMPARE(dec->counters().bytesIn, std::uint64_t(bytes.size()));
        }
        QVERIFY_EXCEPTION_THROWN(makeDecoder({"nmea", {}, {}}), std::invalid_argument);
        QVERIFY_EXCEPTION_THROWN(makeDecoder({"csv", {}, {}}), InputError);
    }

    void rawHostClockSpreadsChunks() {
        // 100 Hz frames read 5 at a time every 50 ms, no device rate: the frames of a chunk
        // must not share its arrival time (a live processor would drop all but one).
        ProtocolOptions o;
        o.name = "raw";
        auto enc = makeEncoder(o);
        auto dec = makeDecoder(o);
        std::vector<LinkSample> out;
        for (int c = 0; c < 40; ++c) {
            std::string chunk;
            for (int i = 0; i < 5; ++i) {
                LinkSample s;
                s.values[kAccX] = s.values[kAccY] = 0.0;
                s.values[kAccZ] = 9.80665;
                for (int k = 3; k < 9; ++k) s.values[std::size_t(k)] = 0.0;
                enc->encode(s, chunk);
            }
            dec->feed(reinterpret_cast<const std::uint8_t*>(chunk.data()), chunk.size(),
                      1.0 + 0.05 * c, out);
        }
        QCOMPARE(out.size(), std::size_t(200));
        for (std::size_t i = 1; i < out.size(); ++i)
            QVERIFY2(out[i].deviceTime_s > out[i - 1].deviceTime_s, qPrintable(QString::number(i)));
        // After the first chunks the spacing is the frame period, and the last frame of a
        // chunk carries its arrival time.
        for (std::size_t i = 50; i < out.size(); ++i) {
            const double dt = out[i].deviceTime_s - out[i - 1].deviceTime_s;
            QVERIFY2(std::abs(dt - 0.01) < 0.003,
                     qPrintable(QString("frame %1: %2").arg(i).arg(dt)));
        }
        QCOMPARE(out.back().deviceTime_s, 1.0 + 0.05 * 39);
        QCOMPARE(out.back().hostTime_s, 1.0 + 0.05 * 39);
    }

    void recorderKeepsASlowMagnetometer() {
        // A 25 Hz magnetometer beside 100 Hz inertial sensors, absent from the first frames:
        // the file still has its columns, and every row is complete (held values).
        QTemporaryDir dir;
        const std::string path = dir.filePath("slow-mag.csv").toStdString();
        LinkRecorder rec(path, "test", "pns-ascii");
        const int n = 1000;
        for (int i = 0; i < n; ++i) {
            LinkSample s;
            s.deviceTime_s = 0.01 * i;
            s.hostTime_s = 5.0 + 0.01 * i;
            s.values[kAccX] = 0.1 * i;
            s.values[kAccY] = 0.0;
            s.values[kAccZ] = 9.81;
            if (i >= 3 && i % 4 == 3) {
                s.values[kMagX] = 20.0 + i;
                s.values[kMagY] = -3.0;
                s.values[kMagZ] = -40.0;
            }
            rec.add(s);
        }
        QVERIFY(rec.close());
        QCOMPARE(rec.rows(), std::size_t(n));
        const Recording r = importNative(path);
        QCOMPARE(r.size(), std::size_t(n));
        QVERIFY(r.warnings.empty());
        const Channel* m = r.find(ChannelKind::MagneticField);
        QVERIFY(m);
        QCOMPARE(m->axes[0][0], 23.0);  // before the first field: its first value
        QCOMPARE(m->axes[0][6], 23.0);  // held until the next one
        QCOMPARE(m->axes[0][8], 27.0);
        QCOMPARE(m->axes[0][11], 31.0);  // a new value
        QCOMPARE(m->axes[0][999], 1019.0);
        QCOMPARE(r.hostTime_s[10], 5.1);
    }

    void csvWaitsForHeaderAndResets() {
        QTemporaryDir dir;
        ProtocolOptions o;
        o.name = "csv";
        o.mappingFile = writeMapping(dir);
        auto dec = makeDecoder(o);
        std::vector<LinkSample> out;
        const std::string text =
            "1,2,3\r\n"  // before the header: cannot be resolved, dropped
            "t_ms,ax,ay,az,gz,mx,my,mz\r\n"
            "1000,0,0,1,90,10,2,30\r\n"
            "1010,0,0,x,90,10,2,30\r\n";
        dec->feed(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), 0, out);
        QCOMPARE(out.size(), std::size_t(1));
        QCOMPARE(out[0].deviceTime_s, 1.0);
        QCOMPARE(out[0].values[kAccZ], 9.80665);
        QCOMPARE(out[0].values[kMagY], 5.0);  // (2 * 2 + 1)
        QVERIFY(std::abs(out[0].values[kGyroZ] - M_PI / 2) < 1e-12);
        QCOMPARE(dec->counters().malformedFrames, std::uint64_t(1));
        QCOMPARE(dec->counters().bytesDropped, std::uint64_t(5 + 21));
        // A partial line is dropped by reset().
        dec->feed(reinterpret_cast<const std::uint8_t*>("1020,0"), 6, 0, out);
        dec->reset();
        QCOMPARE(dec->counters().bytesDropped, std::uint64_t(5 + 21 + 6));
    }

    void nativeWriterStreamsAndSurvivesCuts() {
        QTemporaryDir dir;
        Recording layout;
        layout.meta.sourceFormat = "live-pns-ascii";
        layout.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        layout.addChannel(ChannelKind::AngularRate, "rad/s", {"z"});
        const std::string path = dir.filePath("live.csv").toStdString();
        Recording full = layout;
        {
            NativeWriter w(path, layout, 0.0);
            for (int i = 0; i < 100; ++i) {
                const double t = 0.01 * i;
                const double v[4] = {std::sin(t), 0.5, 9.81, 0.001 * i};
                w.append(t, v, 4);
                full.time_s.push_back(t);
                for (int k = 0; k < 3; ++k) full.channels[0].axes[k].push_back(v[k]);
                full.channels[1].axes[0].push_back(v[3]);
            }
            // Flushed on every append (interval 0): readable while still open.
            QCOMPARE(importNative(path).size(), std::size_t(100));
            QVERIFY_EXCEPTION_THROWN(w.append(1.0, nullptr, 3), std::invalid_argument);
        }
        std::string text;
        {
            std::ifstream in(path, std::ios::binary);
            text.assign(std::istreambuf_iterator<char>(in), {});
        }
        QCOMPARE(text, formatNative(full));  // same text as formatNative
        // Cut mid-line (a crash): everything up to the last complete line survives.
        const std::string cut = dir.filePath("cut.csv").toStdString();
        std::ofstream(cut, std::ios::binary) << text.substr(0, text.size() - 7);
        Recording r = importNative(cut);
        QCOMPARE(r.size(), std::size_t(99));
        QCOMPARE(r.warnings.size(), std::size_t(1));
    }
};

QTEST_GUILESS_MAIN(TestProtocol)
#include "test_protocol.moc"
