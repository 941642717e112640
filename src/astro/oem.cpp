// The CCSDS OEM reader (trajectory_file.hpp; the format as read: docs/trajectory-files.md).
//
// CCSDS 502.0-B-3, KVN: a header (CCSDS_OEM_VERS, CREATION_DATE, ORIGINATOR, ...), then one or
// more segments, each a META_START .. META_STOP block, data lines "epoch x y z vx vy vz [ax ay az]"
// (km, km/s, km/s^2) and optional COVARIANCE_START .. COVARIANCE_STOP blocks (not used).

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <erfa.h>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

/// The largest OEM read (bytes): far above any cislunar arc (a week at 10 s is 4 MB).
constexpr std::size_t max_oem_bytes = std::size_t{1} << 30;
/// The highest interpolation degree accepted (the standard's examples use 5-11).
constexpr int max_degree = 32;

enum class TimeSystem { utc, tai, tt, tdb };
enum class Interpolation { lagrange, hermite };

std::string_view trim(std::string_view s) {
    const auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
    while (!s.empty() && blank(s.front())) s.remove_prefix(1);
    while (!s.empty() && blank(s.back())) s.remove_suffix(1);
    return s;
}

std::string upper(std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    return out;
}

std::vector<std::string_view> words(std::string_view s) {
    std::vector<std::string_view> out;
    std::size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
        const std::size_t j = i;
        while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r') ++i;
        if (i > j) out.push_back(s.substr(j, i - j));
    }
    return out;
}

// The reader's state: the file and the line, for every message.
class Reader {
public:
    explicit Reader(std::string path) : path_(std::move(path)) {}
    const std::string& path() const { return path_; }
    int line = 0;

    [[noreturn]] void fail(const std::string& what) const {
        throw Error(
            ErrorCode::bad_input,
            "OEM file '" + path_ + "'" + (line > 0 ? ", line " + std::to_string(line) : "") + ": " + what);
    }

    double number(std::string_view text, const char* what) const {
        double value = 0.0;
        // from_chars takes no leading '+'; the standard allows one.
        std::string_view t = text;
        if (!t.empty() && t.front() == '+') t.remove_prefix(1);
        const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
        if (ec != std::errc() || end != t.data() + t.size() || t.empty()) {
            fail(std::string(what) + " '" + std::string(text) + "' is not a number");
        }
        if (!std::isfinite(value)) fail(std::string(what) + " '" + std::string(text) + "' is not finite");
        return value;
    }

    int whole(std::string_view text, const char* what) const {
        int value = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
            fail(std::string(what) + " '" + std::string(text) + "' is not a whole number");
        }
        return value;
    }

    // An epoch, YYYY-MM-DDThh:mm:ss[.d...][Z] or YYYY-DDDThh:mm:ss[.d...][Z], in `system`, as TDB
    // seconds since J2000.0.
    double epoch_tdb_s(std::string_view text, TimeSystem system) const {
        std::string_view t = text;
        if (!t.empty() && (t.back() == 'Z' || t.back() == 'z')) t.remove_suffix(1);
        const std::size_t tpos = t.find('T');
        const auto bad = [&](const std::string& why) {
            fail("epoch '" + std::string(text) + "' " + why +
                 " (YYYY-MM-DDThh:mm:ss.sss or YYYY-DDDThh:mm:ss.sss)");
        };
        if (tpos == std::string_view::npos) bad("has no 'T'");
        const std::string_view date = t.substr(0, tpos), clock = t.substr(tpos + 1);
        const auto digits = [&](std::string_view s, std::size_t n) {
            if (s.size() != n ||
                !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
                bad("is not a date and time");
            return whole(s, "epoch field");
        };
        int year = 0, month = 0, day = 0;
        if (date.size() == 10 && date[4] == '-' && date[7] == '-') {
            year = digits(date.substr(0, 4), 4);
            month = digits(date.substr(5, 2), 2);
            day = digits(date.substr(8, 2), 2);
        } else if (date.size() == 8 && date[4] == '-') {
            year = digits(date.substr(0, 4), 4);
            const int doy = digits(date.substr(5, 3), 3);
            // Day of year to month and day: the calendar of that year (ERFA does the leap years).
            double jd0 = 0.0, jd1 = 0.0, next0 = 0.0, next1 = 0.0;
            if (eraCal2jd(year, 1, 1, &jd0, &jd1) != 0 || eraCal2jd(year + 1, 1, 1, &next0, &next1) != 0)
                bad("has an invalid year");
            const double days_in_year = (next0 + next1) - (jd0 + jd1);
            if (doy < 1 || doy > days_in_year) bad("has a day of year out of range");
            double f = 0.0;
            eraJd2cal(jd0, jd1 + doy - 1, &year, &month, &day, &f);
        } else {
            bad("is not a date and time");
        }
        if (clock.size() < 8 || clock[2] != ':' || clock[5] != ':') bad("is not a date and time");
        const int hour = digits(clock.substr(0, 2), 2);
        const int minute = digits(clock.substr(3, 2), 2);
        const std::string_view sec = clock.substr(6);
        if (sec.size() < 2 ||
            !std::all_of(sec.begin(), sec.end(), [](char c) { return (c >= '0' && c <= '9') || c == '.'; }))
            bad("is not a date and time");
        const double second = number(sec, "epoch seconds");
        if (hour > 23 || minute > 59 || second >= 61.0) bad("has a time of day out of range");
        const double seconds_of_day = hour * 3600.0 + minute * 60.0 + second;
        double jd0 = 0.0, jd1 = 0.0;
        if (eraCal2jd(year, month, day, &jd0, &jd1) != 0) bad("has an invalid calendar date");
        if (system == TimeSystem::utc) {
            UtcTime utc;
            utc.date = {year, month, day};
            utc.seconds_of_day = seconds_of_day;
            try {
                return tdb_from_tt(tt_from_utc(utc));
            } catch (const Error& e) {
                fail("epoch '" + std::string(text) + "': " + e.what());
            }
        }
        if (second >= 60.0) bad("has a second 60 in a time scale without leap seconds");
        // Seconds since J2000.0 (2000-01-01T12:00:00) of the time scale itself.
        const double days = (jd0 - j2000_jd) + jd1;  // jd0 + jd1 is 0h of the date
        const double s = days * seconds_per_day + seconds_of_day;
        switch (system) {
            case TimeSystem::tai:
                return tdb_from_tt(s + tt_minus_tai_s);
            case TimeSystem::tt:
                return tdb_from_tt(s);
            case TimeSystem::tdb:
            case TimeSystem::utc:
                break;
        }
        return s;
    }

private:
    std::string path_;
};

// One OEM segment: its metadata and states (TDB, GCRS).
struct Segment {
    int meta_line = 0;
    Body center = Body::earth;
    std::string frame, time_system, object;
    Interpolation interpolation = Interpolation::lagrange;
    int degree = 0;
    double start_tdb_s = 0.0, stop_tdb_s = 0.0;  // START_TIME, STOP_TIME
    double usable_start_tdb_s = 0.0, usable_stop_tdb_s = 0.0;
    std::vector<double> tdb_s;
    std::vector<StateVector> states;  // GCRS, km, km/s

    // Points a window takes: degree + 1 (Lagrange), (degree + 1) / 2 (Hermite: p and v at each).
    [[nodiscard]] std::size_t window() const {
        return interpolation == Interpolation::lagrange ? static_cast<std::size_t>(degree) + 1
                                                        : static_cast<std::size_t>(degree + 1) / 2;
    }
    // The covered span: the states' span within the usable one.
    [[nodiscard]] double first_s() const { return std::max(tdb_s.front(), usable_start_tdb_s); }
    [[nodiscard]] double last_s() const { return std::min(tdb_s.back(), usable_stop_tdb_s); }
    [[nodiscard]] bool covers(double t) const { return t >= first_s() && t <= last_s(); }
};

// The window of m samples for t: centred, m / 2 either side of t for an even m, centred on the
// nearest sample for an odd m; moved inside the samples at the ends.
std::size_t window_start(const std::vector<double>& times, double t, std::size_t m) {
    const std::size_t n = times.size();
    const auto above =
        static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
    std::ptrdiff_t start = 0;
    if (m % 2 == 0) {
        start = static_cast<std::ptrdiff_t>(above) - static_cast<std::ptrdiff_t>(m / 2);
    } else {
        std::size_t nearest = above == 0 ? 0 : above - 1;
        if (above < n && above > 0 && times[above] - t < t - times[above - 1]) nearest = above;
        start = static_cast<std::ptrdiff_t>(nearest) - static_cast<std::ptrdiff_t>((m - 1) / 2);
    }
    start = std::clamp<std::ptrdiff_t>(start, 0, static_cast<std::ptrdiff_t>(n - m));
    return static_cast<std::size_t>(start);
}

// Lagrange interpolation of the m samples from `first` at t: each component of position and of
// velocity interpolated alone (as SPK type 9), time measured from the window's middle.
StateVector lagrange(const Segment& s, std::size_t first, std::size_t m, double t) {
    const double t0 = 0.5 * (s.tdb_s[first] + s.tdb_s[first + m - 1]);
    StateVector out;
    for (std::size_t i = 0; i < m; ++i) {
        double w = 1.0;
        const double ti = s.tdb_s[first + i] - t0;
        for (std::size_t j = 0; j < m; ++j) {
            if (j == i) continue;
            const double tj = s.tdb_s[first + j] - t0;
            w *= ((t - t0) - tj) / (ti - tj);
        }
        out.r_km += w * s.states[first + i].r_km;
        out.v_km_s += w * s.states[first + i].v_km_s;
    }
    return out;
}

// Hermite interpolation of the m samples from `first` at t: the polynomial of degree 2m - 1 that
// takes each sample's position and velocity, by Newton's divided differences on the doubled
// nodes; the position its value, the velocity its derivative (as SPK type 13).
StateVector hermite(const Segment& s, std::size_t first, std::size_t m, double t) {
    const double t0 = 0.5 * (s.tdb_s[first] + s.tdb_s[first + m - 1]);
    const std::size_t n = 2 * m;
    std::array<double, 2 * max_degree + 2> z{};
    std::array<Eigen::Vector3d, 2 * max_degree + 2> q;
    for (std::size_t i = 0; i < m; ++i) {
        z[2 * i] = z[2 * i + 1] = s.tdb_s[first + i] - t0;
        q[2 * i] = q[2 * i + 1] = s.states[first + i].r_km;
    }
    // In place: after level k, q[i] holds f[z_{i-k} .. z_i] for i >= k.
    for (std::size_t k = 1; k < n; ++k) {
        for (std::size_t i = n - 1; i >= k; --i) {
            if (k == 1 && i % 2 == 1) {
                q[i] = s.states[first + i / 2].v_km_s;  // f[z, z] = f'(z)
            } else {
                q[i] = (q[i] - q[i - 1]) / (z[i] - z[i - k]);
            }
        }
    }
    // Horner's scheme on the Newton form, with its derivative.
    const double x = t - t0;
    Eigen::Vector3d p = q[n - 1], dp = Eigen::Vector3d::Zero();
    for (std::size_t k = n - 1; k-- > 0;) {
        dp = dp * (x - z[k]) + p;
        p = p * (x - z[k]) + q[k];
    }
    return {p, dp};
}

class OemFile final : public TrajectoryFile {
public:
    OemFile(std::string path, std::vector<Segment> segments, std::string version)
        : path_(std::move(path)), segments_(std::move(segments)), version_(std::move(version)) {}

    [[nodiscard]] const std::string& path() const override { return path_; }
    [[nodiscard]] Body center() const override { return segments_.front().center; }

    [[nodiscard]] std::vector<TrajectorySpan> coverage() const override {
        std::vector<TrajectorySpan> spans;
        spans.reserve(segments_.size());
        for (const Segment& s : segments_) spans.push_back({s.first_s(), s.last_s()});
        std::sort(spans.begin(), spans.end(), [](const TrajectorySpan& a, const TrajectorySpan& b) {
            return a.start_tdb_s < b.start_tdb_s;
        });
        std::vector<TrajectorySpan> merged;
        for (const TrajectorySpan& s : spans) {
            if (!merged.empty() && s.start_tdb_s <= merged.back().end_tdb_s) {
                merged.back().end_tdb_s = std::max(merged.back().end_tdb_s, s.end_tdb_s);
            } else {
                merged.push_back(s);
            }
        }
        return merged;
    }

    [[nodiscard]] std::string description() const override {
        const Segment& s = segments_.front();
        const bool same = std::all_of(segments_.begin(), segments_.end(), [&](const Segment& o) {
            return o.frame == s.frame && o.time_system == s.time_system &&
                   o.interpolation == s.interpolation && o.degree == s.degree;
        });
        std::string out = "CCSDS OEM " + version_ + ", " + std::to_string(segments_.size()) +
                          (segments_.size() == 1 ? " segment" : " segments") + ", " + s.object + ", " +
                          s.frame + ", " + s.time_system + ", " +
                          (s.interpolation == Interpolation::lagrange ? "Lagrange" : "Hermite") + " degree " +
                          std::to_string(s.degree);
        return same ? out : out + " (first segment; others differ)";
    }

    [[nodiscard]] StateVector state_gcrs(double tdb_s) const override {
        // Where segments overlap, the later one in the file wins (SPICE's rule for SPK segments).
        for (auto it = segments_.rbegin(); it != segments_.rend(); ++it) {
            if (!it->covers(tdb_s)) continue;
            const std::size_t m = it->window();
            const std::size_t first = window_start(it->tdb_s, tdb_s, m);
            return it->interpolation == Interpolation::lagrange ? lagrange(*it, first, m, tdb_s)
                                                                : hermite(*it, first, m, tdb_s);
        }
        throw Error(ErrorCode::bad_input, "OEM file '" + path_ + "' does not cover " +
                                              format_utc(tt_from_tdb(tdb_s)) + " (it covers " +
                                              describe_coverage(*this) + ")");
    }

private:
    std::string path_;
    std::vector<Segment> segments_;
    std::string version_;
};

// The metadata of a segment as keyed, until META_STOP.
struct Meta {
    std::map<std::string, std::pair<std::string, int>> values;  // keyword -> value, line
};

Segment segment_from(const Meta& meta, Reader& r, int meta_line) {
    const auto get = [&](const char* key, bool required) -> const std::pair<std::string, int>* {
        const auto it = meta.values.find(key);
        if (it == meta.values.end()) {
            if (required) {
                r.line = meta_line;
                r.fail(std::string("the segment's metadata has no ") + key);
            }
            return nullptr;
        }
        r.line = it->second.second;
        return &it->second;
    };
    Segment s;
    s.meta_line = meta_line;
    s.object = get("OBJECT_NAME", true)->first;
    get("OBJECT_ID", true);
    const std::string center = upper(get("CENTER_NAME", true)->first);
    if (center == "EARTH") {
        s.center = Body::earth;
    } else if (center == "MOON") {
        s.center = Body::moon;
    } else {
        r.fail("CENTER_NAME '" + get("CENTER_NAME", true)->first +
               "': the CSM's states must be relative to the EARTH or the MOON");
    }
    s.frame = upper(get("REF_FRAME", true)->first);
    if (s.frame != "EME2000" && s.frame != "ICRF" && s.frame != "GCRF") {
        r.fail("REF_FRAME '" + s.frame + "' is not read (EME2000, ICRF or GCRF)");
    }
    s.time_system = upper(get("TIME_SYSTEM", true)->first);
    TimeSystem system = TimeSystem::utc;
    if (s.time_system == "UTC") {
        system = TimeSystem::utc;
    } else if (s.time_system == "TAI") {
        system = TimeSystem::tai;
    } else if (s.time_system == "TT") {
        system = TimeSystem::tt;
    } else if (s.time_system == "TDB") {
        system = TimeSystem::tdb;
    } else {
        r.fail("TIME_SYSTEM '" + s.time_system + "' is not read (UTC, TAI, TT or TDB)");
    }
    const auto epoch = [&](const char* key, bool required, double fallback) {
        const auto* v = get(key, required);
        return v ? r.epoch_tdb_s(v->first, system) : fallback;
    };
    s.start_tdb_s = epoch("START_TIME", true, 0.0);
    s.stop_tdb_s = epoch("STOP_TIME", true, 0.0);
    if (!(s.stop_tdb_s >= s.start_tdb_s)) r.fail("STOP_TIME is before START_TIME");
    s.usable_start_tdb_s = epoch("USEABLE_START_TIME", false, s.start_tdb_s);
    s.usable_stop_tdb_s = epoch("USEABLE_STOP_TIME", false, s.stop_tdb_s);
    if (s.usable_start_tdb_s < s.start_tdb_s || s.usable_stop_tdb_s > s.stop_tdb_s ||
        s.usable_stop_tdb_s < s.usable_start_tdb_s) {
        r.fail("the useable span is not inside START_TIME .. STOP_TIME");
    }
    const auto* interpolation = get("INTERPOLATION", false);
    if (interpolation == nullptr) {
        r.line = meta_line;
        r.fail(
            "the segment has no INTERPOLATION: say how its states are interpolated (LAGRANGE or HERMITE, "
            "with INTERPOLATION_DEGREE)");
    }
    const std::string method = upper(interpolation->first);
    if (method == "LAGRANGE") {
        s.interpolation = Interpolation::lagrange;
    } else if (method == "HERMITE") {
        s.interpolation = Interpolation::hermite;
    } else {
        r.fail("INTERPOLATION '" + interpolation->first + "' is not read (LAGRANGE or HERMITE)");
    }
    const auto* degree = get("INTERPOLATION_DEGREE", true);
    s.degree = r.whole(degree->first, "INTERPOLATION_DEGREE");
    if (s.degree < 1 || s.degree > max_degree) {
        r.fail("INTERPOLATION_DEGREE " + degree->first + " is outside 1-" + std::to_string(max_degree));
    }
    if (s.interpolation == Interpolation::hermite && s.degree % 2 == 0) {
        r.fail("INTERPOLATION_DEGREE " + degree->first +
               " for HERMITE must be odd (2n - 1 for n states, each with its position and velocity)");
    }
    return s;
}

TimeSystem time_system_of(const Segment& s) {
    if (s.time_system == "TAI") return TimeSystem::tai;
    if (s.time_system == "TT") return TimeSystem::tt;
    if (s.time_system == "TDB") return TimeSystem::tdb;
    return TimeSystem::utc;
}

std::shared_ptr<const TrajectoryFile> parse_oem(const std::string& text, const std::string& path) {
    Reader r(path);
    const Eigen::Matrix3d gcrs_from_eme2000 = eme2000_from_gcrs().transpose();
    std::vector<Segment> segments;
    std::string version;
    enum class Where { header, meta, data, covariance } where = Where::header;
    Meta meta;
    int meta_line = 0;
    bool seen_version = false;
    const std::vector<std::string> header_keys = {"CREATION_DATE", "ORIGINATOR", "MESSAGE_ID",
                                                  "CLASSIFICATION"};
    const std::vector<std::string> meta_keys = {"OBJECT_NAME", "OBJECT_ID",          "CENTER_NAME",
                                                "REF_FRAME",   "REF_FRAME_EPOCH",    "TIME_SYSTEM",
                                                "START_TIME",  "USEABLE_START_TIME", "USEABLE_STOP_TIME",
                                                "STOP_TIME",   "INTERPOLATION",      "INTERPOLATION_DEGREE"};
    std::size_t pos = 0;
    r.line = 0;
    while (pos < text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string::npos) end = text.size();
        const std::string_view raw(text.data() + pos, end - pos);
        pos = end + 1;
        ++r.line;
        const std::string_view line = trim(raw);
        if (line.empty()) continue;
        if (std::any_of(line.begin(), line.end(), [](char c) {
                const auto u = static_cast<unsigned char>(c);
                return (u < 0x20 && c != '\t') || u > 0x7e;
            })) {
            r.fail("the line holds a byte that is not printable ASCII (a KVN message is text)");
        }
        const std::vector<std::string_view> w = words(line);
        const std::string first = upper(w.front());
        if (first == "COMMENT") continue;
        if (!seen_version) {
            const std::size_t eq = line.find('=');
            if (eq == std::string_view::npos || upper(trim(line.substr(0, eq))) != "CCSDS_OEM_VERS") {
                r.fail("an OEM starts with CCSDS_OEM_VERS (is this a CCSDS OEM in KVN?)");
            }
            version = std::string(trim(line.substr(eq + 1)));
            if (version != "1.0" && version != "2.0" && version != "3.0") {
                r.fail("CCSDS_OEM_VERS '" + version + "' is not read (1.0, 2.0 or 3.0)");
            }
            seen_version = true;
            continue;
        }
        if (first == "META_START") {
            if (where == Where::meta) r.fail("META_START inside a metadata block");
            if (where == Where::covariance) r.fail("META_START inside a covariance block");
            if (!segments.empty() && segments.back().tdb_s.empty()) {
                r.line = segments.back().meta_line;
                r.fail("the segment has no states");
            }
            where = Where::meta;
            meta = Meta{};
            meta_line = r.line;
            continue;
        }
        if (first == "META_STOP") {
            if (where != Where::meta) r.fail("META_STOP without META_START");
            const int here = r.line;
            segments.push_back(segment_from(meta, r, meta_line));
            r.line = here;
            where = Where::data;
            continue;
        }
        if (first == "COVARIANCE_START") {
            if (where != Where::data) r.fail("COVARIANCE_START outside a segment's data");
            where = Where::covariance;
            continue;
        }
        if (first == "COVARIANCE_STOP") {
            if (where != Where::covariance) r.fail("COVARIANCE_STOP without COVARIANCE_START");
            where = Where::data;
            continue;
        }
        if (where == Where::covariance) continue;  // covariances are not used (docs/trajectory-files.md)
        if (where == Where::header || where == Where::meta) {
            const std::size_t eq = line.find('=');
            if (eq == std::string_view::npos) {
                r.fail(where == Where::header ? "expected KEYWORD = value in the header, or META_START"
                                              : "expected KEYWORD = value in the metadata, or META_STOP");
            }
            const std::string key = upper(trim(line.substr(0, eq)));
            const std::string value(trim(line.substr(eq + 1)));
            const auto& keys = where == Where::header ? header_keys : meta_keys;
            if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
                r.fail("keyword '" + key + "' is not an OEM " +
                       (where == Where::header ? "header" : "metadata") + " keyword");
            }
            if (value.empty()) r.fail(key + " has no value");
            if (where == Where::meta) {
                if (meta.values.count(key) != 0) r.fail(key + " is given twice in one segment");
                meta.values[key] = {value, r.line};
            }
            continue;
        }
        // A data line: epoch x y z vx vy vz [ax ay az].
        Segment& s = segments.back();
        if (w.size() != 7 && w.size() != 10) {
            r.fail(
                "a state is an epoch and 6 numbers (x y z km, vx vy vz km/s), or 9 with the "
                "accelerations; this line has " +
                std::to_string(w.size()) + " fields");
        }
        const double t = r.epoch_tdb_s(w[0], time_system_of(s));
        static const std::array<const char*, 6> names = {"x", "y", "z", "x_dot", "y_dot", "z_dot"};
        std::array<double, 6> v{};
        for (std::size_t k = 0; k < 6; ++k) v[k] = r.number(w[k + 1], names[k]);
        for (std::size_t k = 7; k < w.size(); ++k) r.number(w[k], "acceleration");
        if (!s.tdb_s.empty() && !(t > s.tdb_s.back())) r.fail("the epochs of a segment must increase");
        // The standard allows states only inside START_TIME .. STOP_TIME (a microsecond for rounding).
        if (t < s.start_tdb_s - 1e-6 || t > s.stop_tdb_s + 1e-6)
            r.fail("the state lies outside START_TIME .. STOP_TIME");
        StateVector state{Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5])};
        if (s.frame == "EME2000") {
            // r_gcrs = eme2000_from_gcrs' * r_eme2000
            state.r_km = gcrs_from_eme2000 * state.r_km;
            state.v_km_s = gcrs_from_eme2000 * state.v_km_s;
        }
        s.tdb_s.push_back(t);
        s.states.push_back(state);
    }
    ++r.line;
    if (!seen_version) r.fail("the file is empty (an OEM starts with CCSDS_OEM_VERS)");
    if (where == Where::meta) r.fail("the file ends inside a metadata block (no META_STOP)");
    if (where == Where::covariance) r.fail("the file ends inside a covariance block (no COVARIANCE_STOP)");
    if (segments.empty()) r.fail("the file has no segment (META_START .. META_STOP and states)");
    for (const Segment& s : segments) {
        r.line = s.meta_line;
        if (s.tdb_s.empty()) r.fail("the segment has no states");
        if (s.tdb_s.size() < s.window()) {
            r.fail("the segment has " + std::to_string(s.tdb_s.size()) +
                   " states, fewer than its interpolation of degree " + std::to_string(s.degree) +
                   " needs (" + std::to_string(s.window()) + ")");
        }
        if (s.center != segments.front().center)
            r.fail("the segments' CENTER_NAME differ (one center a file)");
        if (!(s.first_s() <= s.last_s())) r.fail("the segment's states lie outside its useable span");
    }
    return std::make_shared<const OemFile>(path, std::move(segments), version);
}

std::string read_whole(const std::string& path, const char* what, std::size_t limit) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, std::string(what) + " '" + path + "' cannot be opened");
    in.seekg(0, std::ios::end);
    const std::streamoff size = in.tellg();
    if (size < 0) throw Error(ErrorCode::io, std::string(what) + " '" + path + "' cannot be read");
    if (static_cast<std::size_t>(size) > limit) {
        throw Error(ErrorCode::bad_input, std::string(what) + " '" + path + "' is larger than " +
                                              std::to_string(limit >> 20) + " MiB");
    }
    in.seekg(0);
    std::string text(static_cast<std::size_t>(size), '\0');
    if (!in.read(text.data(), size))
        throw Error(ErrorCode::io, std::string(what) + " '" + path + "' cannot be read");
    return text;
}

}  // namespace

bool covers(const TrajectoryFile& file, double tdb_s) {
    const std::vector<TrajectorySpan> spans = file.coverage();
    return std::any_of(spans.begin(), spans.end(), [&](const TrajectorySpan& s) {
        return tdb_s >= s.start_tdb_s && tdb_s <= s.end_tdb_s;
    });
}

std::string describe_coverage(const TrajectoryFile& file) {
    std::string out;
    for (const TrajectorySpan& s : file.coverage()) {
        if (!out.empty()) out += " and ";
        out += format_utc(tt_from_tdb(s.start_tdb_s)) + " to " + format_utc(tt_from_tdb(s.end_tdb_s));
    }
    return out;
}

std::shared_ptr<const TrajectoryFile> read_oem(const std::string& text, const std::string& source) {
    return parse_oem(text, source);
}

std::shared_ptr<const TrajectoryFile> read_oem_file(const std::string& path) {
    return parse_oem(read_whole(path, "OEM file", max_oem_bytes), path);
}

std::shared_ptr<const TrajectoryFile> read_trajectory_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "trajectory file '" + path + "' cannot be opened");
    std::array<char, 4096> head{};
    in.read(head.data(), head.size());
    const std::string start(head.data(), static_cast<std::size_t>(in.gcount()));
    if (start.rfind("DAF/SPK", 0) == 0) return read_spk_trajectory(path);
    // A KVN OEM names its version on its first line that is not blank.
    if (start.find("CCSDS_OEM_VERS") != std::string::npos) return read_oem_file(path);
    throw Error(
        ErrorCode::bad_input,
        "trajectory file '" + path + "' is neither an SPK (DAF/SPK) nor a CCSDS OEM in KVN (CCSDS_OEM_VERS)");
}

}  // namespace starhorizon::astro
