// pednav: the PedNav desktop application.
#include <QApplication>
#include <QCommandLineParser>
#include <QScreen>
#include <QTimer>
#include <cstdio>

#include "main_window.hpp"

int main(int argc, char** argv) {
    QApplication app(argc, argv);
    QApplication::setOrganizationName("PedNav");
    QApplication::setApplicationName("PedNav");
    QApplication::setApplicationVersion("0.1.0");

    QCommandLineParser parser;
    parser.setApplicationDescription("PedNav: review recorded pedestrian-navigation walks");
    parser.addHelpOption();
    parser.addVersionOption();
    QCommandLineOption screenshot(
        "screenshot", "Open FILE, render the main window to OUT.png and exit.", "OUT.png");
    QCommandLineOption size("size", "Window size for --screenshot (default 1400x900).", "WxH",
                            "1400x900");
    QCommandLineOption mapping("mapping", "Column mapping JSON for a generic CSV input.", "FILE");
    parser.addOption(screenshot);
    parser.addOption(size);
    parser.addOption(mapping);
    parser.addPositionalArgument("FILE", "Recording to open.");
    parser.process(app);

    pednav::app::MainWindow w;
    const QStringList files = parser.positionalArguments();
    if (parser.isSet(screenshot)) {
        if (files.isEmpty()) {
            std::fprintf(stderr, "pednav: --screenshot needs a FILE\n");
            return 1;
        }
        QStringList wh = parser.value(size).split('x');
        if (wh.size() != 2 || wh[0].toInt() < 200 || wh[1].toInt() < 150) {
            std::fprintf(stderr, "pednav: --size must be WxH, e.g. 1400x900\n");
            return 1;
        }
        w.resize(wh[0].toInt(), wh[1].toInt());
        if (!w.openPathBlocking(files.front(), parser.value(mapping))) {
            std::fprintf(stderr, "pednav: %s\n", qPrintable(w.lastError()));
            return 2;
        }
        w.show();
        w.settle();  // layout, coalesced replots, the trajectory's fit
        QPixmap pm = w.grab();
        if (!pm.save(parser.value(screenshot))) {
            std::fprintf(stderr, "pednav: cannot write %s\n", qPrintable(parser.value(screenshot)));
            return 2;
        }
        return 0;
    }
    w.resize(1400, 900);
    w.show();
    if (!files.isEmpty()) {
        if (parser.value(mapping).isEmpty())
            w.openWithMappingCheck(files.front());
        else
            w.openPath(files.front(), parser.value(mapping));
    }
    return app.exec();
}
