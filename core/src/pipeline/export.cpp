// Geo exports of a dead-reckoned track (export.hpp).
#include "pednav/core/export.hpp"

#include "pednav/core/text_io.hpp"

#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace pednav {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kA = 6378137.0;          // WGS84 semi-major axis [m]
constexpr double kE2 = 6.69437999014e-3;  // WGS84 first eccentricity squared

void radii(double lat_rad, double& M, double& N) {
    const double s = std::sin(lat_rad);
    const double w = std::sqrt(1.0 - kE2 * s * s);
    N = kA / w;
    M = kA * (1.0 - kE2) / (w * w * w);
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}

std::string coord(double v) {
    return fmt("%.8f", v);
}

}  // namespace

GeoPoint makeGeoPoint(double lat, double lon) {
    if (!std::isfinite(lat) || lat < -90.0 || lat > 90.0)
        throw std::invalid_argument("latitude must be within -90..90 degrees");
    if (!std::isfinite(lon) || lon < -180.0 || lon > 180.0)
        throw std::invalid_argument("longitude must be within -180..180 degrees");
    if (std::abs(lat) > 89.9)
        throw std::invalid_argument("a start within 0.1 degree of a pole cannot be used");
    return {lat, lon};
}

std::optional<GeoPoint> parseGeoPoint(const std::string& text) {
    std::string t = text;
    for (char& c : t)
        if (c == ',' || c == ';' || c == '\t') c = ' ';
    std::istringstream in(t);
    double lat = 0, lon = 0;
    if (!(in >> lat >> lon)) return std::nullopt;
    std::string rest;
    if (in >> rest) return std::nullopt;
    try {
        return makeGeoPoint(lat, lon);
    } catch (const std::invalid_argument&) {
        return std::nullopt;
    }
}

GeoPoint placeLocal(const GeoPoint& o, double east_m, double north_m) {
    double M, N;
    const double lat0 = o.latitude_deg * kDeg;
    radii(lat0, M, N);
    GeoPoint p;
    p.latitude_deg = o.latitude_deg + north_m / M / kDeg;
    double lon = o.longitude_deg + east_m / (N * std::cos(lat0)) / kDeg;
    if (lon > 180.0) lon -= 360.0;
    if (lon < -180.0) lon += 360.0;
    p.longitude_deg = lon;
    return p;
}

void localFromGeo(const GeoPoint& o, const GeoPoint& p, double& east_m, double& north_m) {
    double M, N;
    const double lat0 = o.latitude_deg * kDeg;
    radii(lat0, M, N);
    double dlon = p.longitude_deg - o.longitude_deg;
    if (dlon > 180.0) dlon -= 360.0;
    if (dlon < -180.0) dlon += 360.0;
    north_m = (p.latitude_deg - o.latitude_deg) * kDeg * M;
    east_m = dlon * kDeg * N * std::cos(lat0);
}

std::string isoUtc(double epoch_s) {
    const double whole = std::floor(epoch_s);
    const std::time_t tt = static_cast<std::time_t>(whole);
    std::tm tm{};
    gmtime_r(&tt, &tm);
    char buf[64];
    const int ms = static_cast<int>(std::lround((epoch_s - whole) * 1000.0)) % 1000;
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
    return buf;
}

std::string xmlEscape(const std::string& s) {
    std::string o;
    o.reserve(s.size());
    for (char c : s) {
        switch (c) {
            case '&':
                o += "&amp;";
                break;
            case '<':
                o += "&lt;";
                break;
            case '>':
                o += "&gt;";
                break;
            case '"':
                o += "&quot;";
                break;
            case '\'':
                o += "&apos;";
                break;
            default:
                o += c;
        }
    }
    return o;
}

std::string formatGpx(const std::vector<ExportPoint>& pts, const GeoExportOptions& opt) {
    std::ostringstream o;
    o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<gpx version=\"1.1\" creator=\"PedNav\" xmlns=\"http://www.topografix.com/GPX/1/1\">\n"
         "  <trk>\n    <name>"
      << xmlEscape(opt.name) << "</name>\n    <trkseg>\n";
    for (const ExportPoint& p : pts) {
        const GeoPoint g = placeLocal(opt.origin, p.east_m, p.north_m);
        o << "      <trkpt lat=\"" << coord(g.latitude_deg) << "\" lon=\"" << coord(g.longitude_deg)
          << "\">";
        if (opt.epoch_s) o << "<time>" << isoUtc(*opt.epoch_s + p.time_s) << "</time>";
        o << "</trkpt>\n";
    }
    o << "    </trkseg>\n  </trk>\n</gpx>\n";
    return o.str();
}

std::string formatKml(const std::vector<ExportPoint>& pts, const GeoExportOptions& opt) {
    std::ostringstream o;
    o << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n  <Document>\n    <name>"
      << xmlEscape(opt.name)
      << "</name>\n"
         "    <Style id=\"track\"><LineStyle><color>ff1f77b4</color><width>3</width></LineStyle>"
         "</Style>\n"
         "    <Placemark>\n      <name>"
      << xmlEscape(opt.name)
      << "</name>\n      <styleUrl>#track</styleUrl>\n      <LineString>\n"
         "        <tessellate>1</tessellate>\n        <coordinates>\n";
    for (const ExportPoint& p : pts) {
        const GeoPoint g = placeLocal(opt.origin, p.east_m, p.north_m);
        o << "          " << coord(g.longitude_deg) << "," << coord(g.latitude_deg) << ",0\n";
    }
    o << "        </coordinates>\n      </LineString>\n    </Placemark>\n";
    auto point = [&](const char* name, const ExportPoint& p) {
        const GeoPoint g = placeLocal(opt.origin, p.east_m, p.north_m);
        o << "    <Placemark>\n      <name>" << name << "</name>\n      <Point><coordinates>"
          << coord(g.longitude_deg) << "," << coord(g.latitude_deg)
          << ",0</coordinates></Point>\n    </Placemark>\n";
    };
    if (!pts.empty()) {
        point("start", pts.front());
        point("end", pts.back());
    }
    o << "  </Document>\n</kml>\n";
    return o.str();
}

std::string formatGeoJson(const std::vector<ExportPoint>& pts, const GeoExportOptions& opt) {
    std::ostringstream o;
    std::string name;
    for (char c : opt.name) {
        if (c == '"' || c == '\\') name += '\\';
        if (static_cast<unsigned char>(c) >= 0x20) name += c;
    }
    o << "{\n  \"type\": \"FeatureCollection\",\n  \"features\": [\n"
         "    {\n      \"type\": \"Feature\",\n      \"properties\": {\"name\": \""
      << name << "\", \"times_s\": [";
    for (std::size_t i = 0; i < pts.size(); ++i) o << (i ? "," : "") << fmt("%.3f", pts[i].time_s);
    o << "]},\n      \"geometry\": {\"type\": \"LineString\", \"coordinates\": [";
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const GeoPoint g = placeLocal(opt.origin, pts[i].east_m, pts[i].north_m);
        o << (i ? "," : "") << "[" << coord(g.longitude_deg) << "," << coord(g.latitude_deg) << "]";
    }
    o << "]}\n    }";
    auto point = [&](const char* role, const ExportPoint& p) {
        const GeoPoint g = placeLocal(opt.origin, p.east_m, p.north_m);
        o << ",\n    {\"type\": \"Feature\", \"properties\": {\"role\": \"" << role
          << "\"}, \"geometry\": {\"type\": \"Point\", \"coordinates\": [" << coord(g.longitude_deg)
          << "," << coord(g.latitude_deg) << "]}}";
    };
    if (!pts.empty()) {
        point("start", pts.front());
        point("end", pts.back());
    }
    o << "\n  ]\n}\n";
    return o.str();
}

std::string formatLocalTrackCsv(const std::vector<ExportPoint>& pts, const GeoPoint& origin) {
    std::ostringstream o;
    o << "time_s,east_m,north_m,latitude_deg,longitude_deg\n";
    char buf[160];
    for (const ExportPoint& p : pts) {
        const GeoPoint g = placeLocal(origin, p.east_m, p.north_m);
        std::snprintf(buf, sizeof buf, "%.3f,%.3f,%.3f,%.8f,%.8f\n", p.time_s, p.east_m, p.north_m,
                      g.latitude_deg, g.longitude_deg);
        o << buf;
    }
    return o.str();
}

void writeTextFile(const std::string& path, const std::string& text) {
    writeFileAtomically(path, text);  // temporary file, fsync, rename (text_io.hpp)
}

}  // namespace pednav
