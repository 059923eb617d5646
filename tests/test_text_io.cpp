// LineReader, number parsing and atomic writes (core/text_io.hpp).
#include <QTemporaryDir>
#include <QtTest>

#include <filesystem>
#include <fstream>

#include "pednav/core/text_io.hpp"

using namespace pednav;

namespace {
std::string writeBytes(const QTemporaryDir& dir, const char* name, const std::string& bytes) {
    std::string path = dir.filePath(name).toStdString();
    std::ofstream(path, std::ios::binary) << bytes;
    return path;
}
std::vector<std::string> readAll(const std::string& path, bool* lastUnterminated = nullptr) {
    LineReader r(path);
    std::vector<std::string> lines;
    std::string_view l;
    while (r.next(l)) {
        lines.emplace_back(l);
        if (lastUnterminated) *lastUnterminated = r.lastLineUnterminated();
    }
    return lines;
}
}  // namespace

class TestTextIo : public QObject {
    Q_OBJECT
  private slots:
    void lineEndingsAndBom() {
        QTemporaryDir dir;
        bool cut = false;
        auto lines = readAll(writeBytes(dir, "a.csv",
                                        "\xEF\xBB\xBF"
                                        "a,b\r\n1,2\r3,4\n5,6"),
                             &cut);
        QCOMPARE(lines.size(), std::size_t(4));
        QCOMPARE(QString::fromStdString(lines[0]), QString("a,b"));
        QCOMPARE(QString::fromStdString(lines[1]), QString("1,2"));
        QCOMPARE(QString::fromStdString(lines[2]), QString("3,4"));
        QCOMPARE(QString::fromStdString(lines[3]), QString("5,6"));
        QVERIFY(cut);
        lines = readAll(writeBytes(dir, "b.csv", "x\n\ny\n"), &cut);
        QCOMPARE(lines.size(), std::size_t(3));
        QVERIFY(lines[1].empty());
        QVERIFY(!cut);
    }
    void linesAcrossChunks() {
        // Lines longer than and straddling the 1 MiB chunk, with CRLF split across chunks.
        QTemporaryDir dir;
        std::string big(1 << 20, 'x');
        std::string content = "head\r\n" + big.substr(0, (1 << 20) - 7) + "\r\n" + big + "\r\nend";
        auto lines = readAll(writeBytes(dir, "c.csv", content));
        QCOMPARE(lines.size(), std::size_t(4));
        QCOMPARE(lines[1].size(), std::size_t((1 << 20) - 7));
        QCOMPARE(lines[2].size(), std::size_t(1 << 20));
        QCOMPARE(QString::fromStdString(lines[3]), QString("end"));
    }
    void lineNumbersAndErrors() {
        QTemporaryDir dir;
        std::string p = writeBytes(dir, "d.csv", "a\nb\nc\n");
        LineReader r(p);
        std::string_view l;
        r.next(l);
        r.next(l);
        QCOMPARE(r.lineNumber(), std::size_t(2));
        bool thrown = false;
        try {
            LineReader bad(dir.filePath("missing.csv").toStdString());
        } catch (const InputError& e) {
            thrown = true;
            QVERIFY(QString(e.what()).contains("missing.csv"));
        }
        QVERIFY(thrown);
        InputError e("f.csv", 12, "text in a number field");
        QCOMPARE(QString(e.what()), QString("f.csv:12: text in a number field"));
    }
    void hugeBinaryFileFailsFast() {
        // A 2 GB file without line breaks (sparse: no disk used) is refused
        // after 16 MiB with the file and line named, not read into memory.
        QTemporaryDir dir;
        const std::string p = dir.filePath("huge.bin").toStdString();
        std::ofstream(p, std::ios::binary).put('x');
        std::filesystem::resize_file(p, std::uintmax_t(2) << 30);
        LineReader r(p);
        std::string_view l;
        try {
            while (r.next(l)) {
            }
            QFAIL("no error for a 2 GB line");
        } catch (const InputError& e) {
            QVERIFY2(QString(e.what()).contains("huge.bin:1: a line longer than 16 MiB"), e.what());
        }
    }
    void numbers() {
        double v = 0;
        QVERIFY(parseDouble(" 1.5e3 ", v));
        QCOMPARE(v, 1500.0);
        QVERIFY(parseDouble("+2", v));
        QCOMPARE(v, 2.0);
        QVERIFY(parseDouble("-0.25", v));
        QCOMPARE(v, -0.25);
        QVERIFY(!parseDouble("", v));
        QVERIFY(!parseDouble("abc", v));
        QVERIFY(!parseDouble("1.5x", v));
        QVERIFY(!parseDouble("nan", v));
        QVERIFY(!parseDouble("inf", v));
        QVERIFY(!parseDouble("1e999", v));
        std::int64_t i = 0;
        QVERIFY(parseInt64("1016752819830886", i));
        QCOMPARE(i, std::int64_t(1016752819830886));
        QVERIFY(!parseInt64("1.5", i));
    }
    void fieldsAndDelimiters() {
        std::vector<std::string_view> f;
        splitFields("a,,b,", ',', f);
        QCOMPARE(f.size(), std::size_t(4));
        QVERIFY(f[1].empty() && f[3].empty());
        splitWhitespace("  1\t 2   3 ", f);
        QCOMPARE(f.size(), std::size_t(3));
        QCOMPARE(guessDelimiter("1;2;3"), ';');
        QCOMPARE(guessDelimiter("1\t2\t3"), '\t');
        QCOMPARE(guessDelimiter("1,2,3"), ',');
        QCOMPARE(guessDelimiter("1 2 3"), ' ');
    }
    void warningsAreCounted() {
        WarningCounter w;
        w.add("text in a number field", "f.csv", 7);
        w.add("text in a number field", "f.csv", 9);
        w.add("wrong number of columns", "f.csv", 11);
        auto s = w.summary();
        QCOMPARE(s.size(), std::size_t(2));
        QVERIFY(QString::fromStdString(s[0]).startsWith("f.csv:7: text in a number field"));
        QVERIFY(QString::fromStdString(s[0]).contains("2 lines"));
    }
    void atomicWrite() {
        QTemporaryDir dir;
        std::string p = dir.filePath("out.csv").toStdString();
        writeFileAtomically(p, "first\n");
        writeFileAtomically(p, "second\n");
        auto lines = readAll(p);
        QCOMPARE(lines.size(), std::size_t(1));
        QCOMPARE(QString::fromStdString(lines[0]), QString("second"));
        QCOMPARE(QDir(dir.path()).entryList(QDir::Files | QDir::Hidden).size(), 1);
        bool thrown = false;
        try {
            writeFileAtomically(dir.filePath("no/such/dir/x.csv").toStdString(), "x");
        } catch (const InputError&) {
            thrown = true;
        }
        QVERIFY(thrown);
    }
};

QTEST_APPLESS_MAIN(TestTextIo)
#include "test_text_io.moc"
