// Geo exports of a dead-reckoned track (issue 6): local east/north metres
// placed at a WGS84 start coordinate, written as GPX 1.1, KML 2.2 or GeoJSON
// (RFC 7946). Pure C++17, no Qt.
//
// Placement: the local east/north/up frame is the tangent plane at the start
// (WGS84 ellipsoid, meridian and prime-vertical radii of curvature at the
// start latitude); a point (e, n) maps to
//   lat = lat0 + n / M(lat0),  lon = lon0 + e / (N(lat0) · cos lat0)
// in radians. For the few kilometres of a walk the error of this flat-earth
// step is below a centimetre per 100 m, far under the dead-reckoning error.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace pednav {

struct GeoPoint {
    double latitude_deg = 0.0;
    double longitude_deg = 0.0;
};

/// A start coordinate as entered by the user. Throws std::invalid_argument
/// when latitude is outside [−90, 90] (±89.9 for placement) or longitude
/// outside [−180, 180].
GeoPoint makeGeoPoint(double latitude_deg, double longitude_deg);
/// Parses "46.5191, 6.5668" (comma, semicolon or blanks between), or nothing.
std::optional<GeoPoint> parseGeoPoint(const std::string& text);

/// (east, north) metres from `origin` → WGS84.
GeoPoint placeLocal(const GeoPoint& origin, double east_m, double north_m);
/// WGS84 → (east, north) metres from `origin` (inverse of placeLocal).
void localFromGeo(const GeoPoint& origin, const GeoPoint& p, double& east_m, double& north_m);

/// One exported point: local position and time from the start of the recording.
struct ExportPoint {
    double time_s = 0.0;  ///< seconds on the recording clock
    double east_m = 0.0, north_m = 0.0;
};

struct GeoExportOptions {
    GeoPoint origin;
    std::string name = "PedNav track";
    /// Absolute UTC time of time_s = 0 as seconds since the Unix epoch; when
    /// absent the points carry no time (GPX <time> is optional).
    std::optional<double> epoch_s;
};

/// GPX 1.1: one <trk> with one <trkseg>, a <trkpt> per point.
std::string formatGpx(const std::vector<ExportPoint>& points, const GeoExportOptions& options);
/// KML 2.2: a Placemark with a LineString, plus start and end Placemarks.
std::string formatKml(const std::vector<ExportPoint>& points, const GeoExportOptions& options);
/// GeoJSON FeatureCollection: a LineString feature ([lon, lat] order) with
/// the times in properties.times_s, plus start and end Point features.
std::string formatGeoJson(const std::vector<ExportPoint>& points, const GeoExportOptions& options);

/// Local track CSV: time_s,east_m,north_m,latitude_deg,longitude_deg.
std::string formatLocalTrackCsv(const std::vector<ExportPoint>& points, const GeoPoint& origin);

/// ISO 8601 UTC ("2024-05-01T12:00:00.250Z") of seconds since the epoch.
std::string isoUtc(double epoch_s);
/// XML text escaping (& < > " ').
std::string xmlEscape(const std::string& s);

/// Writes `text` to `path` atomically (temporary file then rename). Throws
/// std::runtime_error "PATH: cannot write" on failure.
void writeTextFile(const std::string& path, const std::string& text);

}  // namespace pednav
