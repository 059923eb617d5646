// The main window, offscreen: opens recordings, shows every channel, reports bad files.
#include <qwt_plot.h>
#include <QAbstractSpinBox>
#include <QComboBox>
#include <QScrollArea>
#include <QSettings>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QtTest>

#include <fstream>

#include "main_window.hpp"
#include "pednav/core/import.hpp"
#include "pednav/widgets/recording_view.hpp"
#include "test_support.hpp"

using namespace pednav;

class TestMainWindow : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_main_window");
        QStandardPaths::setTestModeEnabled(true);  // not the user's settings
        QSettings().clear();
    }
    void opensBundledSample() {
        const QString sample =
            QString::fromStdString(test::sourceDir()) + "/samples/parking-loop/recording.csv";
        QVERIFY2(QFileInfo::exists(sample), qPrintable(sample));
        Recording rec = importRecording(sample.toStdString());
        app::MainWindow w;
        w.resize(1200, 800);
        QSignalSpy loaded(&w, &app::MainWindow::recordingLoaded);
        w.openPath(sample);  // background load
        QVERIFY(loaded.wait(20000));
        auto* view = w.recordingView();
        QCOMPARE(view->plots().size(), rec.channels.size());
        int axes = 0;
        for (const auto& c : rec.channels) axes += int(c.axisCount());
        QCOMPARE(view->curveCount(), axes);
        QCOMPARE(view->recording()->size(), rec.size());
        // Truth steps appear as markers on the acceleration plot.
        QCOMPARE(view->plots().front()->itemList(QwtPlotItem::Rtti_PlotMarker).size(),
                 int(rec.truth.steps.size()));
    }
    void badFileShowsError() {
        QTemporaryDir dir;
        const QString path = dir.filePath("broken.csv");
        std::ofstream(path.toStdString()) << "# pednav-recording: 1\ntime_s,acc_x[furlong]\n";
        app::MainWindow w;
        QSignalSpy failed(&w, &app::MainWindow::loadFailed);
        w.openPath(path);
        QVERIFY(failed.wait(10000));
        QVERIFY2(w.lastError().contains("broken.csv:2:"), qPrintable(w.lastError()));
        QVERIFY(w.recordingView()->plots().empty());
    }
    void blockingOpenForScreenshots() {
        QTemporaryDir dir;
        Recording rec;
        for (int i = 0; i < 200; ++i) rec.time_s.push_back(i * 0.01);
        auto& acc = rec.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        for (int i = 0; i < 200; ++i) acc.axes[2][i] = 9.81;
        const std::string path = dir.filePath("tiny.csv").toStdString();
        writeNative(rec, path);
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        QCOMPARE(w.recordingView()->curveCount(), 3);
        QVERIFY(!w.grab().isNull());
    }
    void settingsFieldsAreNotCutOff() {
        // The settings dock opens wide enough for every field: its scroll area has no
        // horizontal scroll bar, so a narrower dock would cut the fields at its right edge.
        app::MainWindow w;
        w.resize(1600, 1000);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        auto* scroll = w.findChild<QScrollArea*>();
        QVERIFY(scroll && scroll->widget());
        const int visible = scroll->viewport()->width();
        int fields = 0;
        for (QWidget* f : scroll->widget()->findChildren<QWidget*>()) {
            if (!qobject_cast<QComboBox*>(f) && !qobject_cast<QAbstractSpinBox*>(f)) continue;
            const int right = f->mapTo(scroll->widget(), QPoint(f->width(), 0)).x();
            QVERIFY2(right <= visible, qPrintable(QString("%1: right edge %2, visible width %3")
                                                      .arg(f->toolTip().left(40))
                                                      .arg(right)
                                                      .arg(visible)));
            ++fields;
        }
        QVERIFY(fields > 10);
    }
};

QTEST_MAIN(TestMainWindow)
#include "test_main_window.moc"
