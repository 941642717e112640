// The scenario reader (docs/scenario-format.md): strict JSON, every problem collected, each named
// by its JSON key path, and every value checked by the deck's own checks (deck_values.hpp), so
// that a scenario accepts exactly what a deck does.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "deck/card_fields.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/deck/values.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon {

namespace {

using nlohmann::json;
namespace values = deck::values;

// The message of a library exception without its "[json.exception.type.N] " prefix.
std::string without_prefix(const std::string& what) {
    const std::size_t close = what.find("] ");
    return what.rfind("[json.exception.", 0) == 0 && close != std::string::npos ? what.substr(close + 2)
                                                                                : what;
}

// "line L, column C" of a byte offset.
std::string position_of(const std::string& text, std::size_t offset) {
    offset = std::min(offset, text.size());
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n');
    const std::size_t start = text.rfind('\n', offset == 0 ? 0 : offset - 1);
    const std::size_t column = start == std::string::npos ? offset + 1 : offset - start;
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// Every problem of a scenario, "SOURCE: path: what", in reading order: the first 100, then a count.
class Problems {
public:
    explicit Problems(std::string source) : source_(std::move(source)) {}
    void add(const std::string& path, const std::string& what) {
        ++count_;
        if (listed_.size() < max_listed)
            listed_.push_back(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
    }
    [[nodiscard]] bool empty() const { return count_ == 0; }
    [[nodiscard]] std::string message() const {
        std::string out;
        for (const auto& p : listed_) out += (out.empty() ? "" : "\n") + p;
        if (count_ > max_listed) {
            out += "\n" + source_ + ": and " + std::to_string(count_ - max_listed) +
                   " more problems (the first " + std::to_string(max_listed) + " are listed)";
        }
        return out;
    }

private:
    static constexpr std::size_t max_listed = 100;
    std::string source_;
    std::vector<std::string> listed_;
    std::size_t count_ = 0;
};

std::string key_path(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
}
std::string index_path(const std::string& path, std::size_t k) {
    return path + "[" + std::to_string(k) + "]";
}

// A value as the message quotes it: a string as it is, a number in its shortest form, anything
// else as JSON.
std::string raw(const json& j) {
    if (j.is_string()) return j.get<std::string>();
    if (j.is_number() && std::isfinite(j.get<double>())) {
        const double v = j.get<double>();
        return v == std::floor(v) && std::fabs(v) < 1e15 ? fmt::format("{:.0f}", v)
                                                         : text::format_round_trip(v);
    }
    return j.dump();
}

// The typed accessors: each reports what is wrong at its path and returns nullopt.
class ScenarioReader {
public:
    ScenarioReader(std::string source, const astro::StarCatalog& catalog)
        : problems_(source), source_(std::move(source)), catalog_(catalog), lookup_(catalog) {}

    Scenario read(const std::string& json_text);

private:
    void fail(const std::string& path, const std::string& what) { problems_.add(path, what); }
    // A deck_values check of a value already read: "'raw' why".
    bool check(const std::string& path, const json& j, const std::string& why) {
        if (!why.empty()) fail(path, "'" + raw(j) + "' " + why);
        return why.empty();
    }

    // Keys outside `allowed` ("comment" is always allowed) are errors, not silently defaults.
    bool object(const json& j, const std::string& path, std::initializer_list<const char*> allowed) {
        if (!j.is_object()) {
            fail(path.empty() ? "scenario" : path, "expected an object, got " + j.dump());
            return false;
        }
        for (auto it = j.begin(); it != j.end(); ++it) {
            bool known = it.key() == "comment";
            for (const char* a : allowed) known = known || it.key() == a;
            if (!known) fail(key_path(path, it.key()), "unknown key");
        }
        return true;
    }
    const json* member(const json& j, const std::string& path, const char* key, bool required = true) {
        if (j.is_object() && j.contains(key)) return &j.at(key);
        if (required) fail(path.empty() ? "scenario" : path, std::string("missing '") + key + "'");
        return nullptr;
    }
    std::optional<double> number(const json& j, const std::string& path) {
        if (!j.is_number()) {
            fail(path, "expected a number, got " + j.dump());
            return std::nullopt;
        }
        const double v = j.get<double>();
        if (!std::isfinite(v)) {
            fail(path, "'" + raw(j) + "' is not a finite number");
            return std::nullopt;
        }
        return v;
    }
    std::optional<double> number(const json& j, const std::string& path, const char* key,
                                 bool required = true) {
        const json* m = member(j, path, key, required);
        return m ? number(*m, key_path(path, key)) : std::nullopt;
    }
    // A whole number: 3 and 3.0, not 2.7.
    std::optional<double> whole(const json& j, const std::string& path, const char* key,
                                bool required = true) {
        const auto v = number(j, path, key, required);
        if (v && *v != std::floor(*v)) {
            fail(key_path(path, key), "'" + raw(j.at(key)) + "' is not a whole number");
            return std::nullopt;
        }
        return v;
    }
    std::optional<bool> boolean(const json& j, const std::string& path, const char* key) {
        const json* m = member(j, path, key, false);
        if (!m) return std::nullopt;
        if (!m->is_boolean()) {
            fail(key_path(path, key), "expected true or false, got " + m->dump());
            return std::nullopt;
        }
        return m->get<bool>();
    }
    std::optional<std::string> text(const json& j, const std::string& path) {
        if (!j.is_string()) {
            fail(path, "expected a string, got " + j.dump());
            return std::nullopt;
        }
        return j.get<std::string>();
    }
    std::optional<std::string> text(const json& j, const std::string& path, const char* key,
                                    bool required = true) {
        const json* m = member(j, path, key, required);
        return m ? text(*m, key_path(path, key)) : std::nullopt;
    }
    std::optional<std::string> word(const json& j, const std::string& path,
                                    std::initializer_list<const char*> words) {
        auto s = text(j, path);
        if (!s) return std::nullopt;
        std::string list;
        for (const char* w : words) {
            if (*s == w) return s;
            list += (list.empty() ? "" : ", ") + std::string(w);
        }
        fail(path, "'" + *s + "' is not one of " + list);
        return std::nullopt;
    }
    std::optional<Eigen::Vector3d> vector3(const json& j, const std::string& path) {
        if (!j.is_array() || j.size() != 3) {
            fail(path, "expected an array of 3 numbers, got " + j.dump());
            return std::nullopt;
        }
        Eigen::Vector3d v;
        bool ok = true;
        for (std::size_t i = 0; i < 3; ++i) {
            const auto x = number(j[i], index_path(path, i));
            ok = ok && x;
            if (x) v[static_cast<long>(i)] = *x;
        }
        return ok ? std::optional<Eigen::Vector3d>(v) : std::nullopt;
    }
    const json* array(const json& j, const std::string& path, const char* key, bool required = false) {
        const json* m = member(j, path, key, required);
        if (m && !m->is_array()) {
            fail(key_path(path, key), "expected an array, got " + m->dump());
            return nullptr;
        }
        return m;
    }
    // hhh:mm:ss.sss, the cards' syntax; a leading '-' only where times are GET.
    std::optional<double> clock(const json& j, const std::string& path, bool negative_allowed) {
        const auto s = text(j, path);
        if (!s) return std::nullopt;
        std::string why;
        const auto reading = deck::detail::parse_clock(*s, why);
        if (!reading) {
            fail(path, "'" + *s + "' " + why);
            return std::nullopt;
        }
        if (reading->negative && !negative_allowed) {
            fail(path, "'" + *s + "' is negative: only GET times (\"times\": \"GET\") may be");
            return std::nullopt;
        }
        return reading->clock_s;
    }

    void read_header(const json& root);
    void read_vector(const json& root);
    void read_vector_uncertainty(const json& root);
    void read_refsmmat(const json& root);
    void read_stars(const json& root);
    void read_batches(const json& root);
    void read_batch(const json& j, const std::string& path, std::size_t index);
    std::optional<deck::EllipsoidSpec> read_ellipsoid(const json& batch, const std::string& path,
                                                      astro::Body body);
    bool read_apriori(const json& j, const std::string& path, deck::AprioriCard& a, std::size_t index);
    void read_sightings(const json& batch, const std::string& path, ScenarioBatch& sb);
    void check_sighting_times(const ScenarioBatch& sb, const std::string& path);
    void read_dispersions(const json& root);
    void read_true_vector_offset(const json& root);

    Problems problems_;
    std::string source_;
    const astro::StarCatalog& catalog_;
    astro::StarCatalog lookup_;  // the catalog and the scenario's user stars
    Scenario sc_;
    bool date_ok_ = false, times_ok_ = true;
    std::vector<bool> batch_methods_ok_;
};

Scenario ScenarioReader::read(const std::string& json_text) {
    json root;
    try {
        root = json::parse(json_text);
    } catch (const json::parse_error& e) {
        (void)e.byte;  // the message gives the line and column
        throw Error(ErrorCode::bad_input, source_ + ": not valid JSON: " + without_prefix(e.what()));
    } catch (const json::exception& e) {
        // A number beyond a double (1e400): name it, and where it is.
        std::string where;
        const std::string what = without_prefix(e.what());
        const std::size_t open = what.find('\''), close = what.rfind('\'');
        if (open != std::string::npos && close > open) {
            const std::size_t at = json_text.find(what.substr(open + 1, close - open - 1));
            if (at != std::string::npos) where = position_of(json_text, at) + ": ";
        }
        throw Error(ErrorCode::bad_input, source_ + ": " + where + what + " (beyond the range of a double)");
    }
    sc_.source = source_;
    sc_.deck.source = source_;
    if (object(root, "",
               {"title", "date", "liftoff", "times", "brcs_year", "earth_radius_km", "ut1_utc_s", "optics",
                "vector", "vector_sigma", "vector_covariance", "refsmmat", "stars", "batches", "dispersions",
                "true_vector_offset"})) {
        read_header(root);
        read_vector(root);
        read_vector_uncertainty(root);
        read_true_vector_offset(root);
        read_refsmmat(root);
        read_stars(root);
        read_batches(root);
        read_dispersions(root);
    }
    if (!problems_.empty()) throw Error(ErrorCode::bad_input, problems_.message());
    return std::move(sc_);
}

void ScenarioReader::read_header(const json& root) {
    deck::Deck& d = sc_.deck;
    if (const auto title = text(root, "", "title", false)) {
        check("title", root.at("title"), values::title(*title));
        d.title = *title;
    }
    if (const json* date = member(root, "", "date")) {
        if (const auto s = text(*date, "date")) {
            std::string why;
            const auto parsed = values::parse_date(*s, why);
            if (parsed) {
                d.date_zero = *parsed;
                date_ok_ = true;
            } else {
                fail("date", "'" + *s + "' " + why);
            }
        }
    }
    if (const json* liftoff = member(root, "", "liftoff", false)) {
        if (const auto clock = this->clock(*liftoff, "liftoff", false); clock && date_ok_) {
            try {
                d.liftoff = deck::CardTime{*clock, deck::TimeBase::gmt,
                                           astro::tt_from_gmt_clock(d.date_zero, *clock)};
            } catch (const Error& e) {
                fail("liftoff", "cannot be converted to TT: " + std::string(e.what()));
            }
        }
    }
    if (const json* times = member(root, "", "times", false)) {
        times_ok_ = false;
        if (const auto t = word(*times, "times", {"GMT", "GET"})) {
            d.times = *t == "GET" ? deck::TimeBase::get : deck::TimeBase::gmt;
            times_ok_ = true;
            if (d.times == deck::TimeBase::get && !root.contains("liftoff")) {
                fail("times", "'GET' needs a liftoff: GET counts from the liftoff GMT");
                times_ok_ = false;
            }
        }
    }
    if (d.times == deck::TimeBase::get && !d.liftoff) times_ok_ = false;
    if (const auto year = number(root, "", "brcs_year", false);
        year && check("brcs_year", root.at("brcs_year"), values::brcs_year(*year))) {
        d.brcs_year = *year;
    }
    if (const auto km = number(root, "", "earth_radius_km", false);
        km && check("earth_radius_km", root.at("earth_radius_km"), values::earth_radius_unit_km(*km))) {
        d.earth_radius_unit_km = *km;
    }
    if (const auto s = number(root, "", "ut1_utc_s", false);
        s && check("ut1_utc_s", root.at("ut1_utc_s"), values::ut1_utc_s(*s))) {
        d.dut1_s = *s;
    }
    d.shaft_offset_rad = constants::optics_shaft_offset_note_rad;
    if (const json* o = member(root, "", "optics", false)) {
        if (o->is_number()) {
            if (const auto deg = number(*o, "optics");
                deg && check("optics", *o, values::shaft_offset_deg(*deg))) {
                d.shaft_offset_rad = *deg * constants::deg_to_rad;
            }
        } else if (const auto w = word(*o, "optics", {"NOTE", "FLIGHT"})) {
            d.shaft_offset_rad = *w == "FLIGHT" ? constants::optics_shaft_offset_flight_rad
                                                : constants::optics_shaft_offset_note_rad;
        }
    }
}

void ScenarioReader::read_vector(const json& root) {
    deck::Deck& d = sc_.deck;
    const json* v = member(root, "", "vector");
    if (!v || !object(*v, "vector", {"time", "body", "r_er", "v_er_per_hr", "r_km", "v_km_s"})) return;
    const bool get = d.times == deck::TimeBase::get;
    if (const json* t = member(*v, "vector", "time")) {
        if (const auto clock = this->clock(*t, "vector.time", get)) {
            d.vector.epoch.clock_s = *clock;
            d.vector.epoch.base = d.times;
            if (date_ok_ && times_ok_) {
                try {
                    d.vector.epoch.tt_s = deck::tt_of_clock(d, *clock);
                } catch (const Error& e) {
                    fail("vector.time", "cannot be converted to TT: " + std::string(e.what()));
                }
            }
        }
    }
    bool body_ok = false;
    if (const json* b = member(*v, "vector", "body")) {
        if (const auto body = word(*b, "vector.body", {"EARTH", "MOON"})) {
            d.vector.body = *body == "MOON" ? astro::Body::moon : astro::Body::earth;
            body_ok = true;
        }
    }
    std::optional<Eigen::Vector3d> r_km, v_km_s;
    const double er = d.earth_radius_unit_km;
    if (v->contains("r_km") || v->contains("v_km_s")) {
        if (v->contains("r_er") || v->contains("v_er_per_hr"))
            fail("vector", "give r_km and v_km_s, or r_er and v_er_per_hr");
        if (const json* r = member(*v, "vector", "r_km")) r_km = vector3(*r, "vector.r_km");
        if (const json* w = member(*v, "vector", "v_km_s")) v_km_s = vector3(*w, "vector.v_km_s");
        if (r_km) d.vector.r_er = *r_km / er;
        if (v_km_s) d.vector.v_er_per_hr = *v_km_s * 3600.0 / er;
    } else {
        if (const json* r = member(*v, "vector", "r_er")) {
            if (const auto x = vector3(*r, "vector.r_er")) {
                d.vector.r_er = *x;
                r_km = *x * er;
            }
        }
        if (const json* w = member(*v, "vector", "v_er_per_hr")) {
            if (const auto x = vector3(*w, "vector.v_er_per_hr")) {
                d.vector.v_er_per_hr = *x;
                v_km_s = *x * (er / 3600.0);
            }
        }
    }
    // As the POSITION and VELOCITY cards: outside the central body, slower than light.
    if (r_km && body_ok) {
        const std::string why = values::csm_position(*r_km, d.vector.body);
        if (!why.empty()) fail("vector", "the position " + why);
    }
    if (v_km_s) {
        const std::string why = values::csm_velocity(*v_km_s);
        if (!why.empty()) fail("vector", "the velocity " + why);
    }
}

// "true_vector_offset": {"position_km": [3], "velocity_km_s": [3]}: the marks are made along the
// vector plus this offset, and the deck carries the vector itself (the a priori a SOLVE VECTOR
// batch corrects).
void ScenarioReader::read_true_vector_offset(const json& root) {
    const json* o = member(root, "", "true_vector_offset", false);
    if (!o) return;
    if (!object(*o, "true_vector_offset", {"position_km", "velocity_km_s"})) return;
    Eigen::Matrix<double, 6, 1> offset;
    const json* r_json = member(*o, "true_vector_offset", "position_km");
    const json* v_json = member(*o, "true_vector_offset", "velocity_km_s");
    if (!r_json || !v_json) return;
    const auto r = vector3(*r_json, key_path("true_vector_offset", "position_km"));
    const auto v = vector3(*v_json, key_path("true_vector_offset", "velocity_km_s"));
    if (!r || !v) return;
    for (int i = 0; i < 3; ++i) {
        if (!(std::fabs((*r)(i)) <= 1e4) || !(std::fabs((*v)(i)) <= 1.0)) {
            fail("true_vector_offset", "the offset must be finite, within 10,000 km and 1 km/s an axis");
            return;
        }
    }
    offset << *r, *v;
    sc_.true_vector_offset = offset;
}

void ScenarioReader::read_vector_uncertainty(const json& root) {
    deck::Deck& d = sc_.deck;
    if (root.contains("vector_sigma") && root.contains("vector_covariance")) {
        fail("vector_covariance", "give vector_sigma or vector_covariance, not both");
        return;
    }
    if (const json* s = member(root, "", "vector_sigma", false)) {
        if (!object(*s, "vector_sigma", {"position_km", "velocity_km_s"})) return;
        Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
        bool ok = true;
        for (const auto& [key, velocity] :
             {std::pair<const char*, bool>{"position_km", false}, {"velocity_km_s", true}}) {
            const json* m = member(*s, "vector_sigma", key, !velocity);
            if (!m) {
                ok = ok && velocity;
                continue;
            }
            const std::string path = key_path("vector_sigma", key);
            const auto sigma = vector3(*m, path);
            ok = ok && sigma;
            if (!sigma) continue;
            for (std::size_t i = 0; i < 3; ++i) {
                const double x = (*sigma)[static_cast<long>(i)];
                ok = check(index_path(path, i), (*m)[i],
                           velocity ? values::velocity_sigma_km_s(x) : values::position_sigma_km(x)) &&
                     ok;
                cov(static_cast<long>(i + (velocity ? 3 : 0)), static_cast<long>(i + (velocity ? 3 : 0))) =
                    x * x;
            }
        }
        if (ok) d.vector_covariance = cov;
    }
    if (const json* m = member(root, "", "vector_covariance", false)) {
        if (!m->is_array() || m->size() != 6) {
            fail("vector_covariance", "expected 6 rows of 6 numbers");
            return;
        }
        Eigen::Matrix<double, 6, 6> cov;
        bool ok = true;
        for (std::size_t i = 0; i < 6; ++i) {
            const std::string p = index_path("vector_covariance", i);
            if (!(*m)[i].is_array() || (*m)[i].size() != 6) {
                fail(p, "expected 6 numbers");
                ok = false;
                continue;
            }
            for (std::size_t k = 0; k < 6; ++k) {
                const auto x = number((*m)[i][k], index_path(p, k));
                ok = ok && x;
                if (x) cov(static_cast<long>(i), static_cast<long>(k)) = *x;
            }
        }
        if (!ok) return;
        const std::string why = values::vector_covariance(cov);
        if (!why.empty()) {
            fail("vector_covariance", "the covariance " + why);
            return;
        }
        d.vector_covariance = cov;
    }
}

void ScenarioReader::read_refsmmat(const json& root) {
    const json* m = member(root, "", "refsmmat", false);
    if (!m) return;
    if (!m->is_array() || m->size() != 3) {
        fail("refsmmat", "expected 3 rows of 3 numbers");
        return;
    }
    Eigen::Matrix3d refsmmat;
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i) {
        const auto row = vector3((*m)[i], index_path("refsmmat", i));
        ok = ok && row;
        if (row) refsmmat.row(static_cast<long>(i)) = row->transpose();
    }
    if (!ok) return;
    const std::string why = values::refsmmat(refsmmat);
    if (!why.empty()) {
        fail("refsmmat", "the matrix " + why);
        return;
    }
    sc_.deck.refsmmat = refsmmat;
}

void ScenarioReader::read_stars(const json& root) {
    const json* stars = array(root, "", "stars");
    if (!stars) return;
    std::set<std::string> names;
    for (std::size_t k = 0; k < stars->size(); ++k) {
        const json& s = (*stars)[k];
        const std::string p = index_path("stars", k);
        if (!object(s, p,
                    {"name", "u_brcs", "ra_deg", "dec_deg", "pmra_cosdec_mas_per_yr", "pmdec_mas_per_yr",
                     "parallax_mas"})) {
            continue;
        }
        deck::StarCard card;
        bool ok = true;
        if (const auto name = text(s, p, "name")) {
            card.star.name = *name;
            if (!check(key_path(p, "name"), s.at("name"), values::user_star_name(*name, catalog_))) {
                ok = false;
            } else if (!names.insert(text::lower(*name)).second) {
                fail(key_path(p, "name"), "'" + *name + "' is the name of another star of the scenario too");
                ok = false;
            }
        } else {
            ok = false;
        }
        if (s.contains("u_brcs")) {
            const auto u = vector3(s.at("u_brcs"), key_path(p, "u_brcs"));
            ok = ok && u && check(key_path(p, "u_brcs"), s.at("u_brcs"), values::star_unit_vector(*u));
            if (u) card.star.u_brcs = *u;
        } else {
            const auto ra = number(s, p, "ra_deg");
            const auto dec = number(s, p, "dec_deg");
            const bool ra_ok =
                ra && check(key_path(p, "ra_deg"), s.at("ra_deg"), values::right_ascension_deg(*ra));
            const bool dec_ok =
                dec && check(key_path(p, "dec_deg"), s.at("dec_deg"), values::declination_deg(*dec));
            const auto pmra = number(s, p, "pmra_cosdec_mas_per_yr", false);
            const auto pmdec = number(s, p, "pmdec_mas_per_yr", false);
            const auto parallax = number(s, p, "parallax_mas", false);
            bool rest_ok = true;
            if (pmra) {
                rest_ok = check(key_path(p, "pmra_cosdec_mas_per_yr"), s.at("pmra_cosdec_mas_per_yr"),
                                values::proper_motion_mas_per_yr(*pmra)) &&
                          rest_ok;
                if (dec_ok && std::fabs(*dec) == 90.0 && *pmra != 0.0) {
                    fail(key_path(p, "pmra_cosdec_mas_per_yr"),
                         "must be 0 at a pole (dRA/dt is undefined there)");
                    rest_ok = false;
                }
            }
            if (pmdec) {
                rest_ok = check(key_path(p, "pmdec_mas_per_yr"), s.at("pmdec_mas_per_yr"),
                                values::proper_motion_mas_per_yr(*pmdec)) &&
                          rest_ok;
            }
            if (parallax)
                rest_ok = check(key_path(p, "parallax_mas"), s.at("parallax_mas"),
                                values::parallax_mas(*parallax)) &&
                          rest_ok;
            ok = ok && ra_ok && dec_ok && rest_ok;
            if (ra_ok && dec_ok) {
                card.star.ra_rad = *ra * constants::deg_to_rad;
                card.star.dec_rad = *dec * constants::deg_to_rad;
                const double pm = pmra.value_or(0.0);
                card.star.pm_ra_rad_per_year =
                    pm == 0.0 ? 0.0 : pm * constants::mas_to_rad / std::cos(card.star.dec_rad);
                card.star.pm_dec_rad_per_year = pmdec.value_or(0.0) * constants::mas_to_rad;
                card.star.parallax_arcsec = parallax.value_or(0.0) / 1000.0;
            }
        }
        if (!ok) continue;
        try {
            lookup_.add(card.star);
        } catch (const Error& e) {
            fail(p, e.what());
            continue;
        }
        sc_.deck.stars.push_back(card);
    }
}

std::optional<deck::EllipsoidSpec> ScenarioReader::read_ellipsoid(const json& batch, const std::string& path,
                                                                  astro::Body body) {
    const json* e = member(batch, path, "ellipsoid", false);
    if (!e) {
        return deck::default_ellipsoid(body);
    }
    const std::string p = key_path(path, "ellipsoid");
    if (e->is_string()) {
        auto named = deck::named_ellipsoid(e->get<std::string>());
        if (!named) {
            fail(p, "'" + e->get<std::string>() + "' is not FISCHER, WGS84, {\"sphere_km\": r} or [a, b, c]");
            return std::nullopt;
        }
        if (body == astro::Body::moon) {
            fail(p, "'" + named->name +
                        "' is an Earth ellipsoid: a MOON batch needs {\"sphere_km\": r} or [a, b, c]");
            return std::nullopt;
        }
        return named;
    }
    if (e->is_object()) {
        if (!object(*e, p, {"sphere_km"})) return std::nullopt;
        const auto r = number(*e, p, "sphere_km");
        if (!r || !check(key_path(p, "sphere_km"), e->at("sphere_km"), values::semi_axis_km(*r)))
            return std::nullopt;
        return deck::EllipsoidSpec{"SPHERE", *r, *r, *r};
    }
    const auto abc = vector3(*e, p);
    if (!abc) return std::nullopt;
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i)
        ok = check(index_path(p, i), (*e)[i], values::semi_axis_km((*abc)[static_cast<long>(i)])) && ok;
    if (!ok) return std::nullopt;
    return deck::EllipsoidSpec{"CUSTOM", abc->x(), abc->y(), abc->z()};
}

bool ScenarioReader::read_apriori(const json& j, const std::string& path, deck::AprioriCard& a,
                                  std::size_t index) {
    if (j.is_string()) {
        if (j.get<std::string>() != "PREVIOUS") {
            fail(path, "'" + j.get<std::string>() + "' is not \"PREVIOUS\" (or an object)");
            return false;
        }
        a.from_previous = true;
    } else if (j.is_object() && j.contains("previous")) {
        if (!object(j, path, {"previous"})) return false;
        a.from_previous = true;
        const auto m = whole(j, path, "previous");
        if (!m) return false;
        if (*m != 1.0 && *m != 2.0) {
            fail(key_path(path, "previous"), "'" + raw(j.at("previous")) + "' is not 1 or 2");
            return false;
        }
        a.previous_method = static_cast<int>(*m);
    } else {
        if (!object(j, path, {"h_km", "bias_mrad", "sigma_h_km", "sigma_bias_mrad", "rho"})) return false;
        const auto h = number(j, path, "h_km");
        const auto b = number(j, path, "bias_mrad");
        const auto sh = number(j, path, "sigma_h_km");
        const auto sb = number(j, path, "sigma_bias_mrad");
        const auto rho = number(j, path, "rho", false);
        const bool h_ok = h && check(key_path(path, "h_km"), j.at("h_km"), values::apriori_h_km(*h));
        const bool b_ok =
            b && check(key_path(path, "bias_mrad"), j.at("bias_mrad"), values::apriori_bias_mrad(*b));
        const bool sh_ok =
            sh && check(key_path(path, "sigma_h_km"), j.at("sigma_h_km"), values::sigma_h_km(*sh));
        const bool sb_ok = sb && check(key_path(path, "sigma_bias_mrad"), j.at("sigma_bias_mrad"),
                                       values::sigma_bias_mrad(*sb));
        bool rho_ok =
            !j.contains("rho") || (rho && check(key_path(path, "rho"), j.at("rho"), values::rho(*rho)));
        if (rho && rho_ok && sh_ok && sb_ok) {
            rho_ok = check(key_path(path, "rho"), j.at("rho"), values::rho_with_sigmas(*rho, *sh, *sb));
        }
        if (!(h_ok && b_ok && sh_ok && sb_ok && rho_ok)) return false;
        a = {false, 0, *h, *b, *sh, *sb, rho.value_or(0.0)};
        return true;
    }
    if (index == 0) {
        fail(path, "PREVIOUS is not possible in the first batch: there is no previous batch");
        return false;
    }
    return true;
}

void ScenarioReader::read_batches(const json& root) {
    const json* batches = member(root, "", "batches");
    if (!batches) return;
    if (!batches->is_array() || batches->empty()) {
        fail("batches", "expected a non-empty array");
        return;
    }
    std::map<std::string, std::size_t> names;
    for (std::size_t b = 0; b < batches->size(); ++b) {
        const std::string p = index_path("batches", b);
        read_batch((*batches)[b], p, b);  // adds the batch, good or not (problems are reported)
        const std::string key = text::lower(sc_.batches.back().batch.name);
        if (!key.empty() && !names.emplace(key, b).second) {
            fail(key_path(p, "name"), "'" + sc_.batches.back().batch.name + "' is the name of batches[" +
                                          std::to_string(names[key]) + "] too");
        }
    }
}

void ScenarioReader::read_batch(const json& j, const std::string& p, std::size_t index) {
    batch_methods_ok_.resize(index + 1, false);
    ScenarioBatch& sb = sc_.batches.emplace_back();
    if (!object(j, p,
                {"name", "body", "ellipsoid", "truth", "noise_mrad", "apriori", "sigma_mrad", "iterations",
                 "method", "limits", "edit_k", "machine_marks", "attitude", "auto_trunnion_deg", "sightings",
                 "plan", "solve", "onboard"})) {
        return;
    }
    deck::Batch& batch = sb.batch;
    bool ok = true;
    if (const auto name = text(j, p, "name")) {
        ok = check(key_path(p, "name"), j.at("name"), values::name(*name)) && ok;
        batch.name = *name;
    } else {
        ok = false;
    }
    bool body_ok = false;
    if (const json* body = member(j, p, "body")) {
        if (const auto w = word(*body, key_path(p, "body"), {"EARTH", "MOON"})) {
            batch.body = *w == "MOON" ? astro::Body::moon : astro::Body::earth;
            body_ok = true;
        }
    }
    ok = ok && body_ok;
    if (body_ok) {
        const auto e = read_ellipsoid(j, p, batch.body);
        ok = ok && e;
        if (e) batch.ellipsoid = *e;
    }
    if (const json* a = member(j, p, "apriori"))
        ok = read_apriori(*a, key_path(p, "apriori"), batch.apriori, index) && ok;
    if (const auto sc = number(j, p, "sigma_mrad")) {
        ok = check(key_path(p, "sigma_mrad"), j.at("sigma_mrad"), values::sigma_sc_mrad(*sc)) && ok;
        batch.trunnion_sigma_mrad = *sc;
    } else {
        ok = false;
    }
    if (const auto n = number(j, p, "iterations")) {
        if (check(key_path(p, "iterations"), j.at("iterations"), values::iterations(*n))) {
            batch.iterations = static_cast<int>(*n);  // (a whole number in 1-100: no overflow)
        } else {
            ok = false;
        }
    } else {
        ok = false;
    }
    bool method_ok = false;
    if (const json* m = member(j, p, "method")) {
        // "1", "2", "BOTH", or the numbers 1 and 2 (not 1.9).
        const std::string path = key_path(p, "method");
        const std::string keyed = m->is_number() ? m->dump() : m->is_string() ? m->get<std::string>() : "";
        if (keyed == "1" || keyed == "2" || keyed == "BOTH") {
            batch.methods = keyed == "1"   ? deck::MethodSelection::trunnion
                            : keyed == "2" ? deck::MethodSelection::line_of_sight
                                           : deck::MethodSelection::both;
            method_ok = true;
            if (batch.methods != deck::MethodSelection::trunnion && !sc_.deck.refsmmat) {
                fail(path, "'" + keyed + "' needs the scenario's refsmmat, and it has none (or a bad one)");
                method_ok = false;
            }
        } else {
            fail(path, "'" + raw(*m) + "' is not 1, 2 or BOTH");
        }
    }
    ok = ok && method_ok;
    batch_methods_ok_[index] = method_ok;
    // APRIORI PREVIOUS m: the previous batch must run method m.
    if (method_ok && batch.apriori.from_previous && batch.apriori.previous_method != 0 && index > 0 &&
        batch_methods_ok_[index - 1]) {
        const deck::MethodSelection previous = sc_.batches[index - 1].batch.methods;
        const bool has = batch.apriori.previous_method == 1 ? previous != deck::MethodSelection::line_of_sight
                                                            : previous != deck::MethodSelection::trunnion;
        if (!has) {
            fail(key_path(key_path(p, "apriori"), "previous"),
                 "'" + std::to_string(batch.apriori.previous_method) +
                     "': the previous batch runs only method " +
                     (previous == deck::MethodSelection::trunnion ? "1" : "2"));
            ok = false;
        }
    }
    if (const json* limits = member(j, p, "limits", false)) {
        const std::string lp = key_path(p, "limits");
        if (object(*limits, lp, {"max_observations", "max_span_hours"})) {
            const auto n = number(*limits, lp, "max_observations");
            const auto h = number(*limits, lp, "max_span_hours");
            const bool n_ok = n && check(key_path(lp, "max_observations"), limits->at("max_observations"),
                                         values::max_observations(*n));
            const bool h_ok = h && check(key_path(lp, "max_span_hours"), limits->at("max_span_hours"),
                                         values::max_span_hours(*h));
            if (n_ok) batch.max_observations = static_cast<int>(*n);
            if (h_ok) batch.max_span_hours = *h;
            ok = ok && n_ok && h_ok;
        } else {
            ok = false;
        }
    }
    if (const auto k = number(j, p, "edit_k", false)) {
        if (check(key_path(p, "edit_k"), j.at("edit_k"), values::edit_k(*k))) {
            batch.edit_k = *k;
        } else {
            ok = false;
        }
    } else if (j.contains("edit_k")) {
        ok = false;
    }
    if (const json* truth = member(j, p, "truth")) {
        const std::string tp = key_path(p, "truth");
        if (object(*truth, tp, {"h_km", "bias_mrad"})) {
            const auto h = number(*truth, tp, "h_km");
            const auto b = number(*truth, tp, "bias_mrad");
            const bool h_ok = h && check(key_path(tp, "h_km"), truth->at("h_km"), values::apriori_h_km(*h));
            const bool b_ok =
                b && check(key_path(tp, "bias_mrad"), truth->at("bias_mrad"), values::apriori_bias_mrad(*b));
            if (h_ok) sb.true_h_km = *h;
            if (b_ok) sb.true_bias_mrad = *b;
            ok = ok && h_ok && b_ok;
        } else {
            ok = false;
        }
    } else {
        ok = false;
    }
    if (const auto noise = number(j, p, "noise_mrad", false)) {
        // As SC: a sextant's noise, 0 for none.
        const std::string why = *noise == 0.0  ? ""
                                : *noise < 0.0 ? "must be >= 0 mrad"
                                               : values::sigma_sc_mrad(*noise);
        ok = check(key_path(p, "noise_mrad"), j.at("noise_mrad"), why) && ok;
        sb.noise_mrad = *noise;
    } else if (j.contains("noise_mrad")) {
        ok = false;
    }
    if (const auto machine = boolean(j, p, "machine_marks")) {
        sb.machine_marks = *machine;
    } else if (j.contains("machine_marks")) {
        ok = false;
    }
    // "solve": what the batch's SOLVE card says, ["H", "BIAS", "VECTOR"] in any order.
    if (const json* list = array(j, p, "solve")) {
        const std::string sp = key_path(p, "solve");
        deck::SolveSet set{false, false, false};
        bool solve_ok = !list->empty();
        if (list->empty()) fail(sp, "must name at least one of H, BIAS, VECTOR");
        for (std::size_t k = 0; k < list->size(); ++k) {
            const auto w = word((*list)[k], index_path(sp, k), {"H", "BIAS", "VECTOR"});
            if (!w) {
                solve_ok = false;
                continue;
            }
            bool& flag = *w == "H" ? set.h : *w == "BIAS" ? set.bias : set.vector;
            if (flag) {
                fail(index_path(sp, k), "'" + *w + "' is named twice");
                solve_ok = false;
            }
            flag = true;
        }
        if (solve_ok && set.vector && !sc_.deck.vector_covariance) {
            fail(sp, "VECTOR needs the vector's a priori covariance: vector_sigma or vector_covariance");
            solve_ok = false;
        } else if (solve_ok && set.vector) {
            if (const std::string why = values::solved_vector_covariance(*sc_.deck.vector_covariance);
                !why.empty()) {
                fail(sp,
                     "VECTOR needs a priori information on every component of the vector, but the vector "
                     "covariance " +
                         why);
                solve_ok = false;
            }
        }
        if (solve_ok) batch.solve = set;
        ok = ok && solve_ok;
    } else if (j.contains("solve")) {
        ok = false;
    }
    // "onboard": the ONBOARD card, {"h_km", "w_position_m", "w_velocity_m_s"}.
    if (const json* onboard = member(j, p, "onboard", false)) {
        const std::string op = key_path(p, "onboard");
        if (object(*onboard, op, {"h_km", "w_position_m", "w_velocity_m_s"})) {
            deck::OnboardCard o;
            const auto h = number(*onboard, op, "h_km");
            bool o_ok =
                h && check(key_path(op, "h_km"), onboard->at("h_km"), values::onboard_altitude_km(*h));
            if (h) o.h_km = *h;
            const bool has_w = onboard->contains("w_position_m") || onboard->contains("w_velocity_m_s");
            if (has_w) {
                const auto wr = number(*onboard, op, "w_position_m");
                const auto wv = number(*onboard, op, "w_velocity_m_s");
                o_ok = wr &&
                       check(key_path(op, "w_position_m"), onboard->at("w_position_m"),
                             values::onboard_w_sigma(*wr)) &&
                       o_ok;
                o_ok = wv &&
                       check(key_path(op, "w_velocity_m_s"), onboard->at("w_velocity_m_s"),
                             values::onboard_w_sigma(*wv)) &&
                       o_ok;
                if (wr) o.w_position_km = *wr / 1000.0;
                if (wv) o.w_velocity_km_s = *wv / 1000.0;
            }
            if (o_ok) batch.onboard = o;
            ok = ok && o_ok;
        } else {
            ok = false;
        }
    }
    if (const json* attitude = member(j, p, "attitude", false)) {
        const std::string ap = key_path(p, "attitude");
        if (object(*attitude, ap, {"shaft_deg"})) {
            const auto sa = number(*attitude, ap, "shaft_deg");
            if (sa &&
                check(key_path(ap, "shaft_deg"), attitude->at("shaft_deg"), values::optics_angle_deg(*sa))) {
                sb.shaft_deg = *sa;
            } else {
                ok = false;
            }
        } else {
            ok = false;
        }
    }
    if (const json* w = member(j, p, "auto_trunnion_deg", false)) {
        const std::string wp = key_path(p, "auto_trunnion_deg");
        if (!w->is_array() || w->size() != 2) {
            fail(wp, "expected [min, max], got " + w->dump());
            ok = false;
        } else {
            const auto lo = number((*w)[0], index_path(wp, 0));
            const auto hi = number((*w)[1], index_path(wp, 1));
            const bool lo_ok = lo && check(index_path(wp, 0), (*w)[0], values::trunnion_deg(*lo));
            const bool hi_ok = hi && check(index_path(wp, 1), (*w)[1], values::trunnion_deg(*hi));
            if (lo_ok && hi_ok && !(*lo < *hi)) {
                fail(wp, "min must be below max");
                ok = false;
            }
            ok = ok && lo_ok && hi_ok;
            if (lo && hi) {
                sb.auto_min_trunnion_deg = *lo;
                sb.auto_max_trunnion_deg = *hi;
            }
        }
    }
    read_sightings(j, p, sb);
    (void)ok;  // every problem is reported; the scenario is rejected as a whole
}

void ScenarioReader::read_sightings(const json& batch, const std::string& path, ScenarioBatch& sb) {
    const bool negative_allowed = sc_.deck.times == deck::TimeBase::get;
    const std::size_t limit = static_cast<std::size_t>(sb.batch.max_observations);
    bool any = false;
    const auto known_star = [&](const std::string& star, const std::string& p) {
        if (star == "AUTO" || lookup_.find(star) != nullptr) return true;
        fail(p, "'" + star +
                    "' is not a star of the catalog or of the scenario (a DSKY star code 01-45, which is "
                    "octal: no "
                    "digit 8 or 9; a catalog name; the name of one of its stars; or AUTO)");
        return false;
    };
    if (const json* list = array(batch, path, "sightings")) {
        any = true;
        if (list->size() > limit) {
            fail(key_path(path, "sightings"),
                 std::to_string(list->size()) + " sightings, more than the batch's limit of " +
                     std::to_string(limit) + " marks; limits.max_observations raises it");
            return;
        }
        for (std::size_t k = 0; k < list->size(); ++k) {
            const std::string p = index_path(key_path(path, "sightings"), k);
            const json& s = (*list)[k];
            if (!object(s, p, {"time", "star", "horizon", "weight"})) continue;
            PlannedSighting planned;
            bool ok = true;
            const json* t = member(s, p, "time");
            const auto clock = t ? this->clock(*t, key_path(p, "time"), negative_allowed) : std::nullopt;
            ok = ok && clock;
            if (clock) planned.clock_s = *clock;
            const auto star = text(s, p, "star");
            ok = ok && star && known_star(*star, key_path(p, "star"));
            if (star) planned.star = *star;
            const json* h = member(s, p, "horizon");
            const auto horizon = h ? word(*h, key_path(p, "horizon"), {"N", "F"}) : std::nullopt;
            ok = ok && horizon;
            if (horizon) planned.horizon = *horizon == "N" ? geometry::Horizon::near : geometry::Horizon::far;
            if (const auto weight = number(s, p, "weight", false)) {
                ok = check(key_path(p, "weight"), s.at("weight"), values::weight_k(*weight)) && ok;
                planned.weight = *weight;
            } else if (s.contains("weight")) {
                ok = false;
            }
            if (ok) sb.sightings.push_back(planned);
        }
    }
    if (const json* plan = member(batch, path, "plan", false)) {
        any = true;
        const std::string p = key_path(path, "plan");
        if (!object(*plan, p, {"start", "interval_s", "count", "stars", "horizons"})) return;
        const json* start_json = member(*plan, p, "start");
        const auto start =
            start_json ? this->clock(*start_json, key_path(p, "start"), negative_allowed) : std::nullopt;
        const auto interval = number(*plan, p, "interval_s");
        const auto count = whole(*plan, p, "count");
        bool ok = start && interval && count;
        if (interval && !(*interval > 0.0)) {
            fail(key_path(p, "interval_s"), "'" + raw(plan->at("interval_s")) + "' must be > 0 s");
            ok = false;
        }
        // The count against the batch's limit before a single sighting is made (1e8 would not fit).
        if (count && !(*count >= 1.0 &&
                       *count + static_cast<double>(sb.sightings.size()) <= static_cast<double>(limit))) {
            fail(key_path(p, "count"), "'" + raw(plan->at("count")) + "' " +
                                           (*count < 1.0 ? std::string("must be >= 1")
                                                         : "makes more sightings than the batch's limit of " +
                                                               std::to_string(limit) +
                                                               " marks; limits.max_observations raises it"));
            ok = false;
        }
        std::vector<std::string> stars{"AUTO"};
        if (const json* list = array(*plan, p, "stars")) {
            stars.clear();
            for (std::size_t k = 0; k < list->size(); ++k) {
                const auto s = text((*list)[k], index_path(key_path(p, "stars"), k));
                ok = ok && s && known_star(*s, index_path(key_path(p, "stars"), k));
                if (s) stars.push_back(*s);
            }
            if (list->empty()) {
                fail(key_path(p, "stars"), "must not be empty");
                ok = false;
            }
        } else if (plan->contains("stars")) {
            ok = false;
        }
        std::vector<geometry::Horizon> horizons{geometry::Horizon::near, geometry::Horizon::far};
        if (const json* list = array(*plan, p, "horizons")) {
            horizons.clear();
            for (std::size_t k = 0; k < list->size(); ++k) {
                const auto h = word((*list)[k], index_path(key_path(p, "horizons"), k), {"N", "F"});
                ok = ok && h;
                if (h) horizons.push_back(*h == "N" ? geometry::Horizon::near : geometry::Horizon::far);
            }
            if (list->empty()) {
                fail(key_path(p, "horizons"), "must not be empty");
                ok = false;
            }
        } else if (plan->contains("horizons")) {
            ok = false;
        }
        if (ok) {
            for (int k = 0; k < static_cast<int>(*count); ++k) {
                sb.sightings.push_back({*start + k * *interval,
                                        stars[static_cast<std::size_t>(k) % stars.size()],
                                        horizons[static_cast<std::size_t>(k) % horizons.size()], 1.0});
            }
        }
    }
    if (!any) fail(path, "a batch needs 'sightings' or a 'plan'");
    check_sighting_times(sb, path);
}

// As the deck's batch checks: no two marks at one time, and the span within the batch's limit.
void ScenarioReader::check_sighting_times(const ScenarioBatch& sb, const std::string& path) {
    if (sb.sightings.empty()) return;
    std::map<double, std::size_t> seen;
    double first = sb.sightings.front().clock_s, last = first;
    for (std::size_t k = 0; k < sb.sightings.size(); ++k) {
        const double t = sb.sightings[k].clock_s;
        const auto [it, added] = seen.emplace(t, k);
        if (!added) {
            fail(path, "sightings " + std::to_string(it->second + 1) + " and " + std::to_string(k + 1) +
                           " are both at " + deck::format_clock(t) +
                           ": two marks of a batch at the same time");
        }
        first = std::min(first, t);
        last = std::max(last, t);
    }
    if (!(std::fabs(last) < deck::detail::max_clock_s && std::fabs(first) < deck::detail::max_clock_s)) {
        fail(path, "a sighting falls 1000000 hours or more from time zero, beyond what a card time holds");
    }
    if (sb.sightings.size() > static_cast<std::size_t>(sb.batch.max_observations)) {
        fail(path, std::to_string(sb.sightings.size()) + " sightings, more than the batch's limit of " +
                       std::to_string(sb.batch.max_observations) +
                       " marks; limits.max_observations raises it");
    }
    const double span_h = (last - first) / 3600.0;
    if (span_h > sb.batch.max_span_hours) {
        fail(path, "the sightings span " + deck::detail::format_for_message(span_h) +
                       " h, more than the batch's limit of " +
                       deck::detail::format_for_message(sb.batch.max_span_hours) +
                       " h; limits.max_span_hours raises it");
    }
}

void ScenarioReader::read_dispersions(const json& root) {
    const json* j = member(root, "", "dispersions", false);
    if (!j || !object(*j, "dispersions", {"truth", "vector"})) return;
    ScenarioDispersions& d = sc_.dispersions;
    if (const json* t = member(*j, "dispersions", "truth", false)) {
        if (t->is_string()) {
            if (const auto w = word(*t, "dispersions.truth", {"FIXED", "APRIORI"})) {
                d.truth =
                    *w == "APRIORI" ? ScenarioDispersions::Truth::apriori : ScenarioDispersions::Truth::fixed;
            }
        } else if (object(*t, "dispersions.truth", {"h_km", "bias_mrad"})) {
            d.truth = ScenarioDispersions::Truth::sigmas;
            const auto h = number(*t, "dispersions.truth", "h_km", false);
            const auto b = number(*t, "dispersions.truth", "bias_mrad", false);
            if (h && check("dispersions.truth.h_km", t->at("h_km"), values::sigma_h_km(*h)))
                d.sigma_h_km = *h;
            if (b && check("dispersions.truth.bias_mrad", t->at("bias_mrad"), values::sigma_bias_mrad(*b))) {
                d.sigma_bias_mrad = *b;
            }
        }
    }
    if (const auto v = boolean(*j, "dispersions", "vector")) {
        d.vector = *v;
        if (d.vector && !sc_.deck.vector_covariance && !root.contains("vector_sigma") &&
            !root.contains("vector_covariance")) {
            fail("dispersions.vector", "needs the scenario's vector_sigma or vector_covariance");
        }
    }
}

}  // namespace

Scenario read_scenario(const std::string& json_text, const std::string& source,
                       const astro::StarCatalog& catalog) {
    return ScenarioReader(source, catalog).read(json_text);
}

Scenario read_scenario_file(const std::string& path, const astro::StarCatalog& catalog) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "cannot read scenario file '" + path + "'");
    // A scenario is a few kilobytes; one of more than 10 MB is no scenario.
    constexpr std::size_t max_bytes = 10000000;
    std::string text(max_bytes + 1, '\0');
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    const std::size_t slash = path.find_last_of('/');
    const std::string source = slash == std::string::npos ? path : path.substr(slash + 1);
    if (text.size() > max_bytes)
        throw Error(ErrorCode::bad_input, source + ": more than 10 MB: no scenario is that large");
    return read_scenario(text, source, catalog);
}

}  // namespace starhorizon
