// The review window, offscreen (issue 6): steps, trajectories and flag bands
// match the processing result; a setting change re-runs; exports parse back;
// a bad file gives a message, not a crash.
#include <qwt_plot_curve.h>
#include <qwt_plot_marker.h>
#include <qwt_plot_textlabel.h>
#include <QComboBox>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QRegularExpression>
#include <QSignalSpy>
#include <QStandardPaths>
#include <QTemporaryDir>
#include <QXmlStreamReader>
#include <QtTest>

#include <cmath>
#include <fstream>

#include <QDoubleSpinBox>
#include "main_window.hpp"
#include "pednav/core/export.hpp"
#include "pednav/core/import.hpp"
#include "pednav/core/pipeline.hpp"
#include "pednav/widgets/plot_items.hpp"
#include "pednav/widgets/review_view.hpp"
#include "pednav/widgets/settings_panel.hpp"
#include "pednav/widgets/time_plot.hpp"
#include "pednav/widgets/trajectory_plot.hpp"
#include "test_support.hpp"

using namespace pednav;

namespace {
QString sample(const char* name) {
    return QString::fromStdString(test::sourceDir()) + "/samples/" + name + "/recording.csv";
}
/// 10 s of a unit lying still at 100 Hz from t0 (acceleration only).
Recording stillRecording(double t0) {
    Recording rec;
    for (int i = 0; i < 1000; ++i) rec.time_s.push_back(t0 + i * 0.01);
    auto& acc = rec.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
    for (int i = 0; i < 1000; ++i) acc.axes[2][std::size_t(i)] = 9.81;
    return rec;
}
QByteArray readAll(const QString& path) {
    QFile f(path);
    if (!f.open(QIODevice::ReadOnly)) return {};
    return f.readAll();
}
}  // namespace

class TestReviewWindow : public QObject {
    Q_OBJECT
  private slots:
    void initTestCase() {
        QCoreApplication::setOrganizationName("PedNavTest");
        QCoreApplication::setApplicationName("test_review_window");
        QStandardPaths::setTestModeEnabled(true);  // not the user's settings
        QSettings().clear();
    }

    void pipelineMatchesDetectSteps() {
        const Recording rec = importRecording(sample("mixed").toStdString());
        const ProcessResult r = runPipeline(rec);
        StepSettings s;
        s.mounting = rec.meta.mounting;
        if (rec.meta.subjectHeight_m) s.walkerHeight_m = *rec.meta.subjectHeight_m;
        const StepDetectionResult d = detectSteps(rec, s);
        QCOMPARE(r.steps.size(), d.steps.size());
        for (std::size_t i = 0; i < d.steps.size(); ++i) {
            QCOMPARE(r.steps[i].start_s, d.steps[i].start_s);
            QCOMPARE(r.steps[i].type, d.steps[i].type);
        }
        QCOMPARE(r.frontal_ms2.size(), r.samples);
        QVERIFY(r.hasHeading);
        QCOMPARE(r.trajectories[0].size(), r.steps.size() + 1);
        // The mounting check the summary shows ("Mounting?"): the walk's own +x is right, a
        // reversed mounting is not.
        QVERIFY(r.mountingCheck.checked && !r.mountingCheck.mismatch);
        PipelineSettings reversed;
        reversed.steps.mounting = Mounting::MinusX;
        reversed.mountingFromRecording = false;
        const ProcessResult rr = runPipeline(rec, reversed);
        QVERIFY(rr.mountingCheck.mismatch);
        QCOMPARE(rr.mountingCheck.nearest, Mounting::PlusX);
    }

    void opensEachSample_data() {
        QTest::addColumn<QString>("name");
        QTest::newRow("parking-loop") << "parking-loop";
        QTest::newRow("mixed") << "mixed";
    }
    void opensEachSample() {
        QFETCH(QString, name);
        app::MainWindow w;
        w.resize(1400, 900);
        w.show();
        QSignalSpy processed(&w, &app::MainWindow::processed);
        w.openPath(sample(name.toLatin1().constData()));  // background load + processing
        QVERIFY(processed.wait(30000));
        auto r = w.result();
        QVERIFY(r);
        auto* v = w.reviewView();
        QVERIFY(!r->steps.empty());
        // One step marker per detected step, each in the band item of its type.
        QCOMPARE(v->stepMarkerCount(), int(r->steps.size()));
        for (int k = 0; k < 5; ++k)
            QCOMPARE(v->stepBands(StepType(k))->bands().size(), r->stepCounts[std::size_t(k)]);
        // Trajectory curves: the origin plus one point per step.
        auto* tp = v->trajectoryPlot();
        QVERIFY(!tp->emptyNote()->isVisible());  // every sample has a heading
        for (int k = 0; k < 3; ++k) {
            if (r->trajectories[std::size_t(k)].size() == 0) continue;
            QVERIFY(tp->curve(k));
            QCOMPARE(tp->curve(k)->dataSize(), r->steps.size() + 1);
        }
        if (!r->truthTrack.east_m.empty()) QCOMPARE(tp->curve(3)->dataSize(), r->truthTrack.size());
        // Flag lanes: exactly the flag intervals (plus truth disturbances in lane 6).
        const auto& bands = v->flagBands()->bands();
        std::size_t flagBands = 0;
        for (const auto& b : bands) {
            if (b.lane == 6) continue;
            ++flagBands;
            bool found = false;
            for (const FlagInterval& f : r->flags)
                found |= int(f.test) == b.lane && f.start_s == b.start_s && f.end_s == b.end_s;
            QVERIFY2(found, qPrintable(QString("band %1 %2").arg(b.lane).arg(b.start_s)));
        }
        QCOMPARE(flagBands, r->flags.size());
        QCOMPARE(v->biasUpdateTicks()->times().size(), r->biasUpdates_s.size());
        // Summary states the filter, the step counts and the heading's reference period (the
        // simulated stand: still, from 0 s).
        QVERIFY(v->summaryText().contains("exponential"));
        QVERIFY(v->summaryText().contains(QString::number(r->steps.size())));
        QVERIFY(r->heading.reference.ended && r->heading.reference.still);
        QVERIFY2(v->summaryText().contains(QRegularExpression("Reference\\s+\n0\\.0–[0-9.]+ s, "
                                                              "still, gyro bias ")),
                 qPrintable(v->summaryText()));
    }

    void sharedTimeAxisCursorAndSelection() {
        app::MainWindow w;
        w.resize(1400, 900);
        w.show();
        QVERIFY(w.openPathBlocking(sample("parking-loop")));
        w.settle();
        auto* v = w.reviewView();
        auto r = w.result();
        v->setTimeRange(50, 60);
        for (auto* p : v->timePlots()) {
            QCOMPARE(p->timeMin(), 50.0);
            QCOMPARE(p->timeMax(), 60.0);
        }
        // A wheel zoom on one plot zooms them all.
        auto* acc = v->accelerationPlot();
        w.settle();
        QWheelEvent wheel(QPointF(acc->canvas()->width() / 2, 20),
                          acc->canvas()->mapToGlobal(QPoint(acc->canvas()->width() / 2, 20)),
                          QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier, Qt::NoScrollPhase,
                          false);
        QApplication::sendEvent(acc->canvas(), &wheel);
        QVERIFY(v->timeMax() - v->timeMin() < 9.0);
        QCOMPARE(v->magneticPlot()->timeMin(), v->timeMin());
        QCOMPARE(v->azimuthPlot()->timeMax(), v->timeMax());
        // The cursor moves the trajectory marker to the track position at that time.
        v->setCursorTime(100.0);
        for (auto* p : v->timePlots()) QCOMPARE(p->cursorTime(), 100.0);
        double e = 0, n = 0;
        QVERIFY(r->positionAt(100.0, AzimuthSource::Fused, e, n));
        auto* m = v->trajectoryPlot()->cursorMarker();
        QVERIFY(m->isVisible());
        QCOMPARE(m->xValue(), e);
        QCOMPARE(m->yValue(), n);
        // A click on a step in the acceleration plot selects it everywhere.
        const Step& s = r->steps[10];
        const int x = int(acc->canvasMap(QwtPlot::xBottom).transform(0.5 * (s.start_s + s.end_s)));
        v->setTimeRange(s.start_s - 3, s.end_s + 3);
        w.settle();
        const int x2 = int(acc->canvasMap(QwtPlot::xBottom).transform(0.5 * (s.start_s + s.end_s)));
        Q_UNUSED(x);
        QSignalSpy sel(v, &widgets::ReviewView::stepSelected);
        QTest::mouseClick(acc->canvas(), Qt::LeftButton, Qt::NoModifier, QPoint(x2, 30));
        QCOMPARE(v->selectedStep(), 10);
        QCOMPARE(sel.count(), 1);
        QVERIFY(v->stepDetailsText().contains("Step 11 of"));
        auto* sm = v->trajectoryPlot()->selectedMarker();
        QVERIFY(sm->isVisible());
        QCOMPARE(sm->xValue(), r->trajectories[0].east_m[11]);
        // Next step (keyboard action) moves the selection.
        v->selectAdjacentStep(1);
        QCOMPARE(v->selectedStep(), 11);
    }

    void savedSettingsFollowNewDefaults() {
        // The panel saves only what differs from the defaults: a session saved before a
        // default changed (exponential update tolerance 0.3° → 0.4°) gets the new default.
        widgets::SettingsPanel panel;
        QVariantMap saved = panel.values();
        QVERIFY(!saved.contains("gyroErrorTolerance_deg"));
        QVERIFY(saved.contains("fusion"));
        panel.spinBox("normStdThreshold_pct")->setValue(20.0);
        saved = panel.values();
        QCOMPARE(saved.value("normStdThreshold_pct").toDouble(), 20.0);
        QVERIFY(!saved.contains("gyroErrorTolerance_deg"));
        widgets::SettingsPanel restored;
        restored.spinBox("gyroErrorTolerance_deg")->setValue(1.5);  // edited, not saved
        restored.setValues(saved);
        QCOMPARE(restored.settings().heading.exponential.gyroErrorTolerance_deg,
                 ExponentialFusionSettings{}.gyroErrorTolerance_deg);
        QCOMPARE(restored.spinBox("normStdThreshold_pct")->value(), 20.0);
    }
    void settingChangeReruns() {
        app::MainWindow w;
        w.resize(1400, 900);
        w.show();
        QVERIFY(w.openPathBlocking(sample("parking-loop")));
        auto before = w.result();
        w.reviewView()->setTimeRange(20, 40);
        QSignalSpy processed(&w, &app::MainWindow::processed);
        // Higher std thresholds: fewer flag intervals; a different cut-off: other steps.
        w.settingsPanel()->spinBox("normStdThreshold_pct")->setValue(20.0);
        w.settingsPanel()->spinBox("hnormStdThreshold_pct")->setValue(20.0);
        QVERIFY(processed.wait(20000));
        while (w.isBusy()) QVERIFY(processed.wait(20000));
        auto after = w.result();
        QVERIFY(after != before);
        // Flagged time of tests 2 and 3 (interval counts are not monotonic: one long interval
        // may split into several short ones).
        auto stdFlagged = [](const ProcessResult& r) {
            double sum = 0;
            for (const auto& f : r.flags)
                if (f.test == DisturbanceTest::NormStd || f.test == DisturbanceTest::HnormStd)
                    sum += f.end_s - f.start_s;
            return sum;
        };
        QVERIFY2(
            stdFlagged(*after) < stdFlagged(*before),
            qPrintable(QString("%1 s -> %2 s").arg(stdFlagged(*before)).arg(stdFlagged(*after))));
        QCOMPARE(w.reviewView()->flagBands()->bands().size() -
                     std::count_if(w.reviewView()->flagBands()->bands().begin(),
                                   w.reviewView()->flagBands()->bands().end(),
                                   [](const widgets::Band& b) { return b.lane == 6; }),
                 after->flags.size());
        // The zoom survives the re-run.
        QCOMPARE(w.reviewView()->timeMin(), 20.0);
        w.settingsPanel()->fusionBox()->setCurrentIndex(1);  // Kalman
        QVERIFY(processed.wait(20000));
        while (w.isBusy()) QVERIFY(processed.wait(20000));
        QCOMPARE(w.result()->fusion, FusionMethod::Kalman);
        QVERIFY(w.reviewView()->summaryText().contains("Kalman"));
    }

    void exportsParseBack() {
        app::MainWindow w;
        w.resize(1400, 900);
        w.show();
        QVERIFY(w.openPathBlocking(sample("parking-loop")));
        w.settle();
        auto r = w.result();
        QTemporaryDir dir;
        const GeoPoint origin{46.5191, 6.5668};
        w.setStartCoordinate(origin);
        QString err;
        for (const char* f : {"plots.png", "plots.svg", "plots.pdf"}) {
            const QString p = dir.filePath(f);
            QVERIFY2(w.exportTo(app::ExportKind::PlotsImage, p, &err), qPrintable(err));
            QVERIFY(QFileInfo(p).size() > 1000);
        }
        QImage img(dir.filePath("plots.png"));
        QVERIFY(!img.isNull());
        QVERIFY(readAll(dir.filePath("plots.svg")).contains("<svg"));
        QVERIFY(readAll(dir.filePath("plots.pdf")).startsWith("%PDF"));
        QVERIFY(w.exportTo(app::ExportKind::StepsCsv, dir.filePath("steps.csv"), &err));
        const QList<QByteArray> rows = readAll(dir.filePath("steps.csv")).trimmed().split('\n');
        QCOMPARE(std::size_t(rows.size()), r->steps.size() + 1);
        // The evidence columns end with the frontal phase, the bout-edge flag, the turn rate,
        // the turning flag, the tilt change, the turn, its length factor and the split flag; the
        // walk's first step starts its bout.
        QVERIFY(
            rows[0].endsWith(",phase_deg,bout_edge,turn_rate_dps,turning,tilt_change_deg,turn_deg,"
                             "turn_length_factor,missed_crossing"));
        const QList<QByteArray> first = rows[1].trimmed().split(',');
        const QList<QByteArray> header = rows[0].trimmed().split(',');
        QCOMPARE(first.size(), header.size());
        QCOMPARE(first[header.indexOf("bout_edge")] == "1", r->steps.front().evidence.boutEdge);
        QCOMPARE(first[header.indexOf("turning")] == "1", r->steps.front().evidence.turning);
        QVERIFY(w.exportTo(app::ExportKind::TrackCsv, dir.filePath("track.csv"), &err));
        QVERIFY(readAll(dir.filePath("track.csv")).size() > 100);

        const TrackXY& f = r->trajectories[0];
        auto checkPoint = [&](double lat, double lon, std::size_t i) {
            double e, n;
            localFromGeo(origin, GeoPoint{lat, lon}, e, n);
            QVERIFY2(std::abs(e - f.east_m[i]) < 0.01 && std::abs(n - f.north_m[i]) < 0.01,
                     qPrintable(QString("point %1: %2,%3 vs %4,%5")
                                    .arg(i)
                                    .arg(e)
                                    .arg(n)
                                    .arg(f.east_m[i])
                                    .arg(f.north_m[i])));
        };
        // GPX (parsed with a validating-enough XML reader: well-formed, namespaced)
        QVERIFY(w.exportTo(app::ExportKind::Gpx, dir.filePath("t.gpx"), &err));
        {
            QXmlStreamReader x(readAll(dir.filePath("t.gpx")));
            std::vector<std::pair<double, double>> pts;
            QString root;
            while (!x.atEnd()) {
                if (x.readNext() != QXmlStreamReader::StartElement) continue;
                if (root.isEmpty()) root = x.name().toString();
                if (x.name() == QLatin1String("trkpt") &&
                    x.namespaceUri() == QLatin1String("http://www.topografix.com/GPX/1/1"))
                    pts.emplace_back(x.attributes().value("lat").toDouble(),
                                     x.attributes().value("lon").toDouble());
            }
            QVERIFY2(!x.hasError(), qPrintable(x.errorString()));
            QCOMPARE(root, QString("gpx"));
            QCOMPARE(pts.size(), f.size());
            QCOMPARE(pts.front().first, origin.latitude_deg);
            checkPoint(pts.back().first, pts.back().second, f.size() - 1);
        }
        // KML
        QVERIFY(w.exportTo(app::ExportKind::Kml, dir.filePath("t.kml"), &err));
        {
            QXmlStreamReader x(readAll(dir.filePath("t.kml")));
            QString coords;
            while (!x.atEnd()) {
                if (x.readNext() != QXmlStreamReader::StartElement) continue;
                if (x.name() == QLatin1String("coordinates") && coords.isEmpty() &&
                    x.namespaceUri() == QLatin1String("http://www.opengis.net/kml/2.2"))
                    coords = x.readElementText().simplified();
            }
            QVERIFY2(!x.hasError(), qPrintable(x.errorString()));
            const QStringList tuples = coords.split(' ');
            QCOMPARE(std::size_t(tuples.size()), f.size());
            const QStringList last = tuples.back().split(',');
            checkPoint(last[1].toDouble(), last[0].toDouble(), f.size() - 1);
        }
        // GeoJSON
        QVERIFY(w.exportTo(app::ExportKind::GeoJson, dir.filePath("t.geojson"), &err));
        QJsonParseError pe;
        const QJsonDocument gj = QJsonDocument::fromJson(readAll(dir.filePath("t.geojson")), &pe);
        QVERIFY2(pe.error == QJsonParseError::NoError, qPrintable(pe.errorString()));
        QCOMPARE(gj.object()["type"].toString(), QString("FeatureCollection"));
        const QJsonObject line = gj.object()["features"].toArray()[0].toObject();
        QCOMPARE(line["geometry"].toObject()["type"].toString(), QString("LineString"));
        const QJsonArray c = line["geometry"].toObject()["coordinates"].toArray();
        QCOMPARE(std::size_t(c.size()), f.size());
        checkPoint(c.last().toArray()[1].toDouble(), c.last().toArray()[0].toDouble(),
                   f.size() - 1);
        // A bad target reports instead of throwing.
        QVERIFY(!w.exportTo(app::ExportKind::Gpx, "/nonexistent-dir/x.gpx", &err));
        QVERIFY2(err.contains("x.gpx"), qPrintable(err));  // names the file
    }

    void geoPlacementRoundTrip() {
        const GeoPoint o = makeGeoPoint(-33.9, 151.2);
        const GeoPoint p = placeLocal(o, 1000.0, -500.0);
        double e, n;
        localFromGeo(o, p, e, n);
        QVERIFY(std::abs(e - 1000.0) < 1e-6 && std::abs(n + 500.0) < 1e-6);
        // 1000 m north is about 0.009 degrees of latitude.
        QVERIFY(std::abs(placeLocal(o, 0, 1000).latitude_deg - o.latitude_deg - 0.00902) < 0.0001);
        QVERIFY(parseGeoPoint("46.5, 6.5").has_value());
        QVERIFY(!parseGeoPoint("95, 6.5").has_value());
        QVERIFY(!parseGeoPoint("abc").has_value());
        QVERIFY(xmlEscape("a<b&\"") == "a&lt;b&amp;&quot;");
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
        QVERIFY(!w.result());
        QVERIFY(!w.openPathBlocking(path));
        // Exports without a result report, they do not crash.
        QString err;
        QVERIFY(!w.exportTo(app::ExportKind::Gpx, dir.filePath("x.gpx"), &err));
        QVERIFY(!err.isEmpty());
    }

    void accelerationOnlyRecording() {
        // No magnetometer and no gyro: steps only, no heading plots, no trajectory.
        QTemporaryDir dir;
        const Recording rec = stillRecording(0.0);
        const std::string path = dir.filePath("still.csv").toStdString();
        writeNative(rec, path);
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        QVERIFY(!w.result()->hasHeading);
        QCOMPARE(w.reviewView()->stepMarkerCount(), int(w.result()->steps.size()));
        // The map says why it is empty (and shows no scale bar).
        auto* tp = w.reviewView()->trajectoryPlot();
        for (int k = 0; k < 4; ++k) QVERIFY(!tp->curve(k));
        QVERIFY(tp->emptyNote()->isVisible());
        QVERIFY(tp->emptyNote()->text().text().contains("no gyroscope"));
        QString err;
        QVERIFY(!w.exportTo(app::ExportKind::Gpx, dir.filePath("x.gpx"), &err));
        QVERIFY(err.contains("trajectory"));
        QVERIFY(!w.grab().isNull());
    }
    void summarySaysWhatWasNotCountedAndAWrongMounting() {
        // The bundled parking loop, its unit handled in the standing seconds before and after
        // the walk (turned by 80° within 1.5 s, shaken by the hand), and stated as mounted -x
        // (reversed): the summary says how many steps the handling test left out, and that the
        // mounting contradicts the walk.
        const Recording walk = importRecording(sample("parking-loop").toStdString());
        Recording rec =
            test::handledCopy(walk, walk.time_s.front() + 0.3, walk.time_s.back() - 1.8, 1.5);
        rec.meta.mounting = Mounting::MinusX;
        QTemporaryDir dir;
        const std::string path = dir.filePath("handled.csv").toStdString();
        writeNative(rec, path);
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        const QString text = w.reviewView()->summaryText();
        QVERIFY(w.result()->mountingCheck.mismatch);
        QVERIFY2(text.contains("Mounting?") && text.contains("nearest +x"), qPrintable(text));
        QVERIFY(w.result()->handlingDropped > 0);
        QVERIFY2(text.contains("Not counted") && text.contains("20°"), qPrintable(text));
        // The walk as recorded: neither row.
        app::MainWindow plain;
        QVERIFY(plain.openPathBlocking(sample("parking-loop")));
        QVERIFY(!plain.reviewView()->summaryText().contains("Mounting?"));
        QVERIFY(!plain.reviewView()->summaryText().contains("Not counted"));
    }
    void summarySaysTheRecordingIsNotAWornWalk() {
        // recordingWarnings: a unit stated to be on a foot, a unit turned by hand; the walk as
        // recorded has no such row.
        QTemporaryDir dir;
        Recording foot = importRecording(sample("parking-loop").toStdString());
        foot.meta.extra.emplace_back("position", "left foot");
        Recording hand;
        Channel& acc = hand.addChannel(ChannelKind::Acceleration, "m/s^2", {"x", "y", "z"});
        for (int i = 0; i < 3000; ++i) {  // 30 s turned about x at 40 deg/s
            const double a = 0.4 * i * 3.14159265358979 / 180.0;
            hand.time_s.push_back(0.01 * i);
            acc.axes[0].push_back(0.0);
            acc.axes[1].push_back(9.81 * std::sin(a));
            acc.axes[2].push_back(9.81 * std::cos(a));
        }
        for (const auto& [rec, says] :
             {std::pair<const Recording*, const char*>{&foot, "left foot"},
              {&hand, "turned by hand"}}) {
            const std::string path = dir.filePath(QString("%1.csv").arg(says)).toStdString();
            writeNative(*rec, path);
            app::MainWindow w;
            QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
            const QString text = w.reviewView()->summaryText();
            QVERIFY2(text.contains("Recording?") && text.contains(says), qPrintable(text));
        }
        app::MainWindow plain;
        QVERIFY(plain.openPathBlocking(sample("parking-loop")));
        QVERIFY(!plain.reviewView()->summaryText().contains("Recording?"));
    }
    void clockFarFromZeroGetsShortTimeLabels() {
        // A phone's boot clock (the Oxford files start near 1016752.8 s): the time axis labels
        // count from a round origin, named in the bottom plot's axis title; the data and the
        // steps keep the input's clock.
        QCOMPARE(widgets::TimeScaleDraw::originFor(1016752.8), 1016000.0);
        QCOMPARE(widgets::TimeScaleDraw::originFor(-250123.4), -251000.0);
        QCOMPARE(widgets::TimeScaleDraw::originFor(12.5), 0.0);
        widgets::TimeScaleDraw d;
        d.setOrigin(1016000.0);
        QCOMPARE(d.label(1016760.0).text(), QString("760"));
        QCOMPARE(d.label(1016000.0).text(), QString("0"));
        QVERIFY(widgets::TimeScaleDraw::axisTitle(1016000.0).contains("− 1016000"));
        QVERIFY(widgets::TimeScaleDraw::axisTitle(-251000.0).contains("+ 251000"));
        QTemporaryDir dir;
        Recording rec = stillRecording(1016752.8);
        const std::string path = dir.filePath("boot_clock.csv").toStdString();
        writeNative(rec, path);
        app::MainWindow w;
        QVERIFY(w.openPathBlocking(QString::fromStdString(path)));
        widgets::TimePlot* p = w.reviewView()->accelerationPlot();
        QCOMPARE(p->timeOrigin(), 1016000.0);
        QVERIFY(p->axisTitle(QwtPlot::xBottom).text().contains("1016000"));
        QVERIFY(p->timeMin() > 1016700.0);  // the plotted times are the input's
        // A clock near zero: the labels are the times themselves.
        const std::string near0 = dir.filePath("near_zero.csv").toStdString();
        for (double& t : rec.time_s) t -= 1016752.8;
        writeNative(rec, near0);
        QVERIFY(w.openPathBlocking(QString::fromStdString(near0)));
        QCOMPARE(p->timeOrigin(), 0.0);
    }
};

QTEST_MAIN(TestReviewWindow)
#include "test_review_window.moc"
