#include "starhorizon/astro/star_catalog.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string_view>
#include <system_error>

#include <erfa.h>
#include <erfam.h>

#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon::astro {

namespace {

// The catalog file's columns, in order; the header line must name them exactly.
constexpr std::array<std::string_view, 10> column_names = {"code",
                                                           "name",
                                                           "bayer",
                                                           "hip",
                                                           "ra_deg",
                                                           "dec_deg",
                                                           "pmra_cosdec_mas_per_yr",
                                                           "pmdec_mas_per_yr",
                                                           "parallax_mas",
                                                           "rv_km_s"};
enum Column : std::size_t {
    col_code,
    col_name,
    col_bayer,
    col_hip,
    col_ra,
    col_dec,
    col_pmra,
    col_pmdec,
    col_parallax,
    col_rv
};

using constants::mas_to_rad;
static_assert(constants::mas_to_rad == ERFA_DMAS2R, "the library's milliarcsecond is ERFA's");
constexpr double days_per_julian_year = ERFA_DJY;  // ERFA: 365.25 days

// The Apollo star codes are octal 01..45 (decimal 1..37); 00 is a crew-entered star and 46, 47,
// 50 the Sun, Earth and Moon, none of which is a catalog star.
constexpr int highest_star_code = 37;  // octal 45

using text::all_digits;
using text::lower;
using text::trim;

// A DSKY star code of one or two octal digits in its two-digit form ("1" -> "01"), or nullopt
// when `s` is not one (a non-octal digit, a code outside 01-45, more than two digits).
std::optional<std::string> canonical_code(std::string_view s) {
    if (!all_digits(s) || s.size() > 2) return std::nullopt;
    int value = 0;
    for (const char c : s) {
        if (c > '7') return std::nullopt;
        value = value * 8 + (c - '0');
    }
    if (value < 1 || value > highest_star_code) return std::nullopt;
    const char digits[3] = {static_cast<char>('0' + value / 8), static_cast<char>('0' + value % 8), '\0'};
    return std::string(digits);
}

std::vector<std::string_view> split_tabs(std::string_view line) {
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
        const std::size_t tab = line.find('\t', start);
        fields.push_back(
            line.substr(start, tab == std::string_view::npos ? std::string_view::npos : tab - start));
        if (tab == std::string_view::npos) return fields;
        start = tab + 1;
    }
}

bool means_none(std::string_view field) {
    const std::string_view text = trim(field);
    return text.empty() || text == "-";
}

// Where a value of a catalog file came from, for error messages:
// "stars.tsv line 12, field 6 (dec_deg): '95' ...".
class FieldLocation {
public:
    FieldLocation(const std::string& path, int line) : path_(path), line_(line) {}
    [[nodiscard]] std::string line_prefix() const { return path_ + " line " + std::to_string(line_); }
    [[nodiscard]] Error error(Column column, std::string_view value, const std::string& why) const {
        return Error(ErrorCode::bad_input, line_prefix() + ", field " + std::to_string(column + 1) + " (" +
                                               std::string(column_names[column]) + "): '" +
                                               std::string(value) + "' " + why);
    }

private:
    const std::string& path_;
    int line_;
};

std::string format_number(double value) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.10g", value);
    return buf;
}

// A finite decimal number filling the whole field (blanks around it and one leading '+'
// allowed), or an error naming it.
double parse_number(const FieldLocation& where, Column column, std::string_view field) {
    double value = 0.0;
    switch (text::parse_double(trim(field), value)) {
        case text::NumberStatus::ok:
            return value;
        case text::NumberStatus::not_finite:
            throw where.error(column, field, "is not finite");
        case text::NumberStatus::not_a_number:
        case text::NumberStatus::out_of_range:
            break;
    }
    throw where.error(column, field, "is not a number");
}

int parse_hip(const FieldLocation& where, std::string_view field) {
    const std::string_view text = trim(field);
    if (means_none(text)) return 0;
    int value = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || end != text.data() + text.size() || value < 0) {
        throw where.error(col_hip, field, "is not a Hipparcos number (a non-negative integer, or '-')");
    }
    return value;
}

std::string expected_header() {
    std::string header;
    for (const auto& c : column_names) header += (header.empty() ? "" : "\t") + std::string(c);
    return header;
}

// One catalog row -> a Star, every field checked.
Star parse_row(const FieldLocation& where, const std::vector<std::string_view>& f) {
    Star star;
    if (!means_none(f[col_code])) {
        const auto c = canonical_code(trim(f[col_code]));
        if (!c) throw where.error(col_code, f[col_code], "is not an Apollo star code (octal 01-45, or '-')");
        star.code = *c;
    }
    star.name = std::string(trim(f[col_name]));
    if (star.name.empty()) throw where.error(col_name, f[col_name], "is empty: every star needs a name");
    if (all_digits(star.name)) {
        throw where.error(col_name, f[col_name], "is all digits: it would read as a star code");
    }
    if (!means_none(f[col_bayer])) star.bayer = std::string(trim(f[col_bayer]));
    star.hip = parse_hip(where, f[col_hip]);

    const double ra_deg = parse_number(where, col_ra, f[col_ra]);
    if (!(ra_deg >= 0.0 && ra_deg < 360.0)) throw where.error(col_ra, f[col_ra], "is outside [0, 360) deg");
    const double dec_deg = parse_number(where, col_dec, f[col_dec]);
    if (!(std::fabs(dec_deg) <= 90.0)) throw where.error(col_dec, f[col_dec], "is outside [-90, 90] deg");
    const double pmra_cosdec_mas = parse_number(where, col_pmra, f[col_pmra]);
    if (std::fabs(dec_deg) == 90.0 && pmra_cosdec_mas != 0.0) {
        throw where.error(col_pmra, f[col_pmra], "must be 0 at a pole (dRA/dt is undefined there)");
    }
    const double pmdec_mas = parse_number(where, col_pmdec, f[col_pmdec]);
    const double parallax_mas = parse_number(where, col_parallax, f[col_parallax]);
    if (parallax_mas < 0.0) throw where.error(col_parallax, f[col_parallax], "is negative");
    const double rv_km_s = means_none(f[col_rv]) ? 0.0 : parse_number(where, col_rv, f[col_rv]);

    star.ra_rad = ra_deg * constants::deg_to_rad;
    star.dec_rad = dec_deg * constants::deg_to_rad;
    // Hipparcos' mu_alpha* = dRA/dt cos(dec); ERFA takes dRA/dt.
    star.pm_ra_rad_per_year =
        pmra_cosdec_mas == 0.0 ? 0.0 : pmra_cosdec_mas * mas_to_rad / std::cos(star.dec_rad);
    star.pm_dec_rad_per_year = pmdec_mas * mas_to_rad;
    star.parallax_arcsec = parallax_mas / 1e3;
    star.rv_km_s = rv_km_s;
    return star;
}

std::string describe(const Star& star) {
    return "star '" + star.name + "'" + (star.code.empty() ? "" : " (code " + star.code + ")");
}

[[noreturn]] void reject(const Star& star, const std::string& why) {
    throw Error(ErrorCode::bad_input, describe(star) + ": " + why);
}

void check_astrometry(const Star& star) {
    const auto check_finite = [&](double value, const char* quantity) {
        if (!std::isfinite(value))
            reject(star, std::string(quantity) + " " + format_number(value) + " is not finite");
    };
    check_finite(star.ra_rad, "right ascension (rad)");
    check_finite(star.dec_rad, "declination (rad)");
    check_finite(star.pm_ra_rad_per_year, "proper motion dRA/dt (rad/yr)");
    check_finite(star.pm_dec_rad_per_year, "proper motion dDec/dt (rad/yr)");
    check_finite(star.parallax_arcsec, "parallax (arcsec)");
    check_finite(star.rv_km_s, "radial velocity (km/s)");
    if (std::fabs(star.dec_rad) > constants::pi / 2.0) {
        reject(star, "declination " + format_number(star.dec_rad * constants::rad_to_deg) +
                         " deg is outside [-90, 90] deg");
    }
    if (star.parallax_arcsec < 0.0) {
        reject(star, "parallax " + format_number(star.parallax_arcsec) + " arcsec is negative");
    }
}

Eigen::Vector3d to_eigen(const double v[3]) {
    return {v[0], v[1], v[2]};
}

}  // namespace

StarCatalog StarCatalog::load(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw Error(ErrorCode::io, "cannot open star catalog '" + path + "'");
    StarCatalog catalog;
    std::map<std::string, int> line_of_code;  // for duplicate messages
    std::map<std::string, int> line_of_name;  // lower-case names
    bool header_seen = false;
    int line_number = 0;
    std::string line;
    while (std::getline(in, line)) {
        ++line_number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (trim(line).empty() || line.front() == '#') continue;
        const FieldLocation where(path, line_number);
        if (!header_seen) {
            if (line != expected_header()) {
                throw Error(ErrorCode::bad_input, where.line_prefix() + ": expected the column header '" +
                                                      expected_header() + "' (tab-separated), got '" + line +
                                                      "'");
            }
            header_seen = true;
            continue;
        }
        const auto fields = split_tabs(line);
        if (fields.size() != column_names.size()) {
            throw Error(ErrorCode::bad_input, where.line_prefix() + ": " + std::to_string(fields.size()) +
                                                  " tab-separated fields, expected " +
                                                  std::to_string(column_names.size()) + " ('" + line + "')");
        }
        Star star = parse_row(where, fields);
        if (!star.code.empty()) {
            if (const auto [it, added] = line_of_code.emplace(star.code, line_number); !added) {
                throw where.error(col_code, fields[col_code],
                                  "duplicates the code of line " + std::to_string(it->second));
            }
        }
        if (const auto [it, added] = line_of_name.emplace(lower(star.name), line_number); !added) {
            throw where.error(col_name, fields[col_name],
                              "duplicates the name of line " + std::to_string(it->second) +
                                  " (names are compared case-insensitively)");
        }
        catalog.stars_.push_back(std::move(star));
    }
    if (in.bad()) throw Error(ErrorCode::io, "error reading star catalog '" + path + "'");
    if (!header_seen) {
        throw Error(ErrorCode::bad_input,
                    path + ": no column header line (expected '" + expected_header() + "')");
    }
    return catalog;
}

StarCatalog StarCatalog::bundled() {
    return load(data_file("stars/apollo-navigation-stars.tsv"));
}

const Star* StarCatalog::find(const std::string& code_or_name) const {
    const std::string_view key = trim(code_or_name);
    if (all_digits(key)) {
        const auto c = canonical_code(key);
        if (!c) return nullptr;
        const auto it =
            std::find_if(stars_.begin(), stars_.end(), [&](const Star& s) { return s.code == *c; });
        return it == stars_.end() ? nullptr : &*it;
    }
    const std::string wanted = lower(key);
    const auto it =
        std::find_if(stars_.begin(), stars_.end(), [&](const Star& s) { return lower(s.name) == wanted; });
    return it == stars_.end() ? nullptr : &*it;
}

void StarCatalog::add(Star star) {
    star.name = std::string(trim(star.name));
    if (star.name.empty()) throw Error(ErrorCode::bad_input, "a star needs a name (got an empty one)");
    if (all_digits(star.name)) reject(star, "a name of digits only would read as a star code");
    if (!star.code.empty()) {
        const auto c = canonical_code(trim(star.code));
        if (!c) reject(star, "'" + star.code + "' is not an Apollo star code (octal 01-45)");
        star.code = *c;
        if (find(star.code) != nullptr) reject(star, "code " + star.code + " is already in the catalog");
    }
    if (find(star.name) != nullptr)
        reject(star, "the name is already in the catalog (names are case-insensitive)");
    if (star.hip < 0) reject(star, "Hipparcos number " + std::to_string(star.hip) + " is negative");
    if (star.u_brcs) {
        const double norm = star.u_brcs->norm();
        if (!(std::isfinite(norm) && norm > 0.0)) {
            reject(star,
                   "BRCS direction must be a finite non-zero vector (norm " + format_number(norm) + ")");
        }
        *star.u_brcs /= norm;
    }
    check_astrometry(star);
    star.ra_rad = eraAnp(star.ra_rad);
    stars_.push_back(std::move(star));
}

Eigen::Vector3d star_direction_gcrs(const Star& star, double tt_s,
                                    const Eigen::Vector3d& observer_barycentric_km,
                                    const Eigen::Matrix3d& brcs_from_gcrs) {
    if (star.u_brcs) {
        const Eigen::Vector3d u_gcrs = brcs_from_gcrs.transpose() * *star.u_brcs;
        const double norm = u_gcrs.norm();
        if (!(std::isfinite(norm) && norm > 0.0)) {
            throw Error(ErrorCode::invalid_argument,
                        describe(star) + ": BRCS direction must be a finite non-zero vector (norm " +
                            format_number(norm) + ")");
        }
        return u_gcrs / norm;
    }
    if (!std::isfinite(tt_s)) {
        throw Error(ErrorCode::non_finite_input,
                    "star direction: time tt_s must be finite, got " + format_number(tt_s));
    }
    if (!observer_barycentric_km.allFinite()) {
        throw Error(ErrorCode::non_finite_input,
                    "star direction: observer barycentric position (km) must be finite");
    }
    // eraPmpx: space motion over pmt Julian years from the catalog epoch J2000.0, then parallax
    // for an observer at pob (au), giving the unit vector pco (ICRS axes).
    const double pmt_years = tt_s / seconds_per_day / days_per_julian_year;
    double pob_au[3];
    for (int i = 0; i < 3; ++i) pob_au[i] = observer_barycentric_km[i] / constants::au_km;
    double pco[3];
    eraPmpx(star.ra_rad, star.dec_rad, star.pm_ra_rad_per_year, star.pm_dec_rad_per_year,
            star.parallax_arcsec, star.rv_km_s, pmt_years, pob_au, pco);
    return to_eigen(pco);
}

}  // namespace starhorizon::astro
