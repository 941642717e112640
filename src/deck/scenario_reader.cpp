// The scenario reader (docs/scenario-format.md): strict JSON (no byte-order mark, no key given
// twice, bounded in size and nesting), every problem collected with its JSON key path, and every
// value checked by the deck's own checks (deck/values.hpp). The reader turns the JSON into the
// deck it describes (a Deck whose marks are the planned sightings) and runs the deck reader's own
// checks of meaning on it (deck_checks.hpp): a scenario accepts exactly what a deck does, and a
// mistake gets the same words in both, only the location differs.

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <map>
#include <set>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "deck/card_fields.hpp"
#include "deck/deck_checks.hpp"
#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/deck/values.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon::deck {

namespace {

using detail::Item;
using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Text for messages

/// The most of a value a message shows: a message names a value, it does not copy a 10 MB one.
constexpr std::size_t max_shown_chars = 120;

// `s` for a message: control bytes (and, with ascii_only, every byte >= 0x80) as \xNN, so that a
// message is one line of text; at most `max_chars` of it, then "...". A cut never splits a UTF-8
// character.
std::string shown(std::string_view s, std::size_t max_chars = max_shown_chars, bool ascii_only = false) {
    std::string out;
    for (const char ch : s) {
        if (out.size() >= max_chars) {
            while (!out.empty() && (static_cast<unsigned char>(out.back()) & 0xC0U) == 0x80U) out.pop_back();
            if (!out.empty() && static_cast<unsigned char>(out.back()) >= 0xC0U) out.pop_back();
            return out + "...";
        }
        const auto c = static_cast<unsigned char>(ch);
        if (c < 0x20 || c == 0x7F || (ascii_only && c >= 0x80)) {
            out += fmt::format("\\x{:02X}", static_cast<unsigned>(c));
        } else {
            out += static_cast<char>(c);
        }
    }
    return out;
}

// A value as JSON, for "expected ..., got VALUE".
std::string dumped(const json& j) {
    return shown(j.dump(-1, ' ', true, json::error_handler_t::replace));
}

// A value as the message quotes it: a string as it is, a number in its shortest form, anything
// else as JSON.
std::string raw(const json& j) {
    if (j.is_string()) return shown(j.get<std::string>());
    if (j.is_number() && std::isfinite(j.get<double>())) {
        const double v = j.get<double>();
        return v == std::floor(v) && std::fabs(v) < 1e15 ? fmt::format("{:.0f}", v)
                                                         : text::format_round_trip(v);
    }
    return dumped(j);
}

// The message of a library exception without its "[json.exception.type.N] " prefix.
std::string without_prefix(const std::string& what) {
    const std::size_t close = what.find("] ");
    return what.rfind("[json.exception.", 0) == 0 && close != std::string::npos ? what.substr(close + 2)
                                                                                : what;
}

// "line L, column C" of a byte offset.
std::string position_of(std::string_view text, std::size_t offset) {
    offset = std::min(offset, text.size());
    const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n');
    const std::size_t start = text.rfind('\n', offset == 0 ? 0 : offset - 1);
    const std::size_t column = start == std::string_view::npos || offset == 0 ? offset + 1 : offset - start;
    return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

std::string key_path(const std::string& path, const std::string& key) {
    const std::string k = shown(key, 60);
    return path.empty() ? k : path + "." + k;
}
std::string index_path(const std::string& path, std::size_t k) {
    return path + "[" + std::to_string(k) + "]";
}

// Problems are listed in the scenario's order: the top level, then each batch, then dispersions.
int sort_key(const std::string& path) {
    constexpr std::string_view batches = "batches[";
    if (path.rfind(batches, 0) == 0) {
        long index = 0;
        const std::size_t close = path.find(']');
        if (close != std::string::npos &&
            text::parse_long(std::string_view(path).substr(batches.size(), close - batches.size()), index) ==
                text::NumberStatus::ok &&
            index >= 0 && index < 1000000000L) {
            return 2 + static_cast<int>(index);
        }
    }
    return path.rfind("dispersions", 0) == 0 ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------
// Strict JSON

// The offset of the first '[' or '{' nested deeper than max_scenario_nesting (npos: none).
std::size_t too_deep_at(std::string_view text) {
    std::size_t depth = 0;
    bool in_string = false, escaped = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (in_string) {
            if (escaped) {
                escaped = false;
            } else if (c == '\\') {
                escaped = true;
            } else if (c == '"') {
                in_string = false;
            }
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > max_scenario_nesting) return i;
        } else if ((c == ']' || c == '}') && depth > 0) {
            --depth;
        }
    }
    return std::string_view::npos;
}

// nlohmann's DOM parser (iterative, so no depth overflows its stack), with two rules of its own:
// arrays and objects nest at most max_scenario_nesting deep (a deeper value would overflow the
// stack of whatever walks it recursively, dump() included), and a key given twice in one object
// is recorded by its path (nlohmann keeps the last value silently).
class StrictSax {
public:
    explicit StrictSax(json& result) : dom_(result, true) {}

    bool null() {
        next();
        return dom_.null();
    }
    bool boolean(bool b) {
        next();
        return dom_.boolean(b);
    }
    bool number_integer(json::number_integer_t n) {
        next();
        return dom_.number_integer(n);
    }
    bool number_unsigned(json::number_unsigned_t n) {
        next();
        return dom_.number_unsigned(n);
    }
    bool number_float(json::number_float_t x, const json::string_t& s) {
        next();
        return dom_.number_float(x, s);
    }
    bool string(json::string_t& s) {
        next();
        return dom_.string(s);
    }
    bool binary(json::binary_t& b) {
        next();
        return dom_.binary(b);
    }
    bool start_object(std::size_t n) { return open(false) && dom_.start_object(n); }
    bool key(json::string_t& k) {
        Frame& f = frames_.back();
        if (!f.keys.insert(k).second) duplicates_.push_back(key_path(f.path, k));
        f.key = k;
        return dom_.key(k);
    }
    bool end_object() {
        close();
        return dom_.end_object();
    }
    bool start_array(std::size_t n) { return open(true) && dom_.start_array(n); }
    bool end_array() {
        close();
        return dom_.end_array();
    }
    template <class Exception>
    bool parse_error(std::size_t position, const std::string& token, const Exception& e) {
        return dom_.parse_error(position, token, e);  // throws e
    }

    [[nodiscard]] bool too_deep() const { return too_deep_; }
    /// The key paths of the keys given twice, in reading order.
    [[nodiscard]] const std::vector<std::string>& duplicates() const { return duplicates_; }

private:
    struct Frame {
        bool array = false;
        std::size_t index = 0;  // arrays: the next element's
        std::string path;
        std::string key;  // objects: the last key read
        std::set<std::string> keys;
    };
    // A value of the innermost array ends: the next one is the next index.
    void next() {
        if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    }
    bool open(bool array) {
        if (frames_.size() >= max_scenario_nesting) {
            too_deep_ = true;
            return false;
        }
        std::string path;
        if (!frames_.empty()) {
            const Frame& f = frames_.back();
            path = f.array ? index_path(f.path, f.index) : key_path(f.path, f.key);
        }
        frames_.push_back({array, 0, std::move(path), {}, {}});
        return true;
    }
    void close() {
        frames_.pop_back();
        next();
    }

    nlohmann::detail::json_sax_dom_parser<json> dom_;
    std::vector<Frame> frames_;
    std::vector<std::string> duplicates_;
    bool too_deep_ = false;
};

// The bytes of a UTF-8 byte-order mark.
constexpr std::string_view byte_order_mark = "\xEF\xBB\xBF";

// ---------------------------------------------------------------------------------------------
// The reader

// What the reader could read of a batch besides its Batch and ScenarioBatch.
struct BatchRead {
    detail::BatchFacts facts;  // facts.marks: one a planned sighting, in ScenarioBatch order
    std::size_t listed = 0;    // sightings from the "sightings" list (those of "plan" follow)
    bool sightings_key = false;
    bool plan_key = false;
};

// The span of the bundled ephemeris (TT s since J2000.0): the simulator predicts every time of a
// scenario with it.
std::pair<double, double> bundled_coverage() {
    static const std::pair<double, double> span = [] {
        const astro::SolarSystemEphemeris e = astro::SolarSystemEphemeris::bundled();
        return std::pair<double, double>{e.start_tt_s(), e.end_tt_s()};
    }();
    return span;
}

// The typed accessors: each reports what is wrong at its path and returns nullopt.
class ScenarioReader {
public:
    ScenarioReader(std::string source, const astro::StarCatalog& catalog, std::string folder = "")
        : problems_(source),
          source_(std::move(source)),
          folder_(std::move(folder)),
          catalog_(catalog),
          lookup_(catalog) {}

    Scenario read(const std::string& json_text);

private:
    class KeySites;

    void fail(const std::string& path, const std::string& what) { problems_.at(sort_key(path), path, what); }
    // A values:: check of a value already read: "'raw' why".
    bool check(const std::string& path, const json& j, const std::string& why) {
        if (!why.empty()) fail(path, "'" + raw(j) + "' " + why);
        return why.empty();
    }

    // Keys outside `allowed` ("comment" is always allowed) are errors, not silently defaults.
    bool object(const json& j, const std::string& path, std::initializer_list<const char*> allowed) {
        if (!j.is_object()) {
            fail(path.empty() ? "scenario" : path, "expected an object, got " + dumped(j));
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
            fail(path, "expected a number, got " + dumped(j));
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
            fail(key_path(path, key), "expected true or false, got " + dumped(*m));
            return std::nullopt;
        }
        return m->get<bool>();
    }
    std::optional<std::string> text(const json& j, const std::string& path) {
        if (!j.is_string()) {
            fail(path, "expected a string, got " + dumped(j));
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
        fail(path, "'" + shown(*s) + "' is not one of " + list);
        return std::nullopt;
    }
    std::optional<Eigen::Vector3d> vector3(const json& j, const std::string& path) {
        if (!j.is_array() || j.size() != 3) {
            fail(path, "expected an array of 3 numbers, got " + dumped(j));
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
            fail(key_path(path, key), "expected an array, got " + dumped(*m));
            return nullptr;
        }
        return m;
    }
    // hhh:mm:ss.sss, the cards' syntax; a leading '-' only where times are GET.
    std::optional<double> clock(const json& j, const std::string& path, bool negative_allowed) {
        const auto s = text(j, path);
        if (!s) return std::nullopt;
        std::string why;
        const auto reading = detail::parse_clock(*s, why);
        if (!reading) {
            fail(path, "'" + shown(*s) + "' " + why);
            return std::nullopt;
        }
        if (reading->negative && !negative_allowed) {
            fail(path, "'" + shown(*s) + "' is negative: only GET times (\"times\": \"GET\") may be");
            return std::nullopt;
        }
        return reading->clock_s;
    }

    json parse(const std::string& json_text);
    void read_header(const json& root);
    void read_vector(const json& root);
    void read_vector_uncertainty(const json& root);
    void read_refsmmat(const json& root);
    void read_stars(const json& root);
    void read_batches(const json& root);
    void read_batch(const json& j, const std::string& path);
    std::optional<EllipsoidSpec> read_ellipsoid(const json& e, const std::string& path);
    bool read_apriori(const json& j, const std::string& path, AprioriCard& a);
    void read_solve(const json& list, const std::string& sp, Batch& batch, BatchRead& br);
    void read_onboard(const json& onboard, const std::string& op, Batch& batch);
    bool known_star(const std::string& star, const std::string& path);
    void read_sightings(const json& batch, const std::string& path, ScenarioBatch& sb, BatchRead& br);
    void read_plan(const json& plan, const std::string& path, ScenarioBatch& sb, BatchRead& br);
    void read_dispersions(const json& root);
    void read_true_vector_offset(const json& root);

    Deck planned_deck();
    [[nodiscard]] detail::DeckFacts facts() const;
    void check_meaning();
    void check_ephemeris_span(const Deck& planned, const detail::DeckFacts& facts);
    void check_true_vector(const Deck& planned, const detail::DeckFacts& facts);

    detail::Problems problems_;
    std::string source_;
    std::string folder_;  // a relative trajectory path is resolved against it
    const astro::StarCatalog& catalog_;
    astro::StarCatalog lookup_;  // the catalog and the scenario's user stars
    Scenario sc_;
    std::vector<BatchRead> batch_reads_;  // parallel to sc_.batches
    bool date_ok_ = false, times_ok_ = true, time_base_given_ = false, liftoff_given_ = false;
    bool eradius_ok_ = true;
    bool vector_body_ok_ = false, epoch_tt_ok_ = false;
    bool position_read_ = false, velocity_read_ = false;  // read, in km (or in e.r. with eradius_ok_)
    bool refsmmat_given_ = false, vector_covariance_given_ = false;
};

// Each site of check_deck at its key path.
class ScenarioReader::KeySites : public detail::Sites {
public:
    explicit KeySites(ScenarioReader& reader) : reader_(reader) {}

    void report(const detail::Site& site, const std::string& what) override {
        reader_.fail(path(site), what);
    }

    [[nodiscard]] std::string path(const detail::Site& site) const {
        switch (site.item) {
            case Item::position:
            case Item::velocity:
                return "vector";
            case Item::time_base:
                return "times";
            default:
                break;
        }
        std::string batch = index_path("batches", site.batch);
        const BatchRead& br = reader_.batch_reads_.at(site.batch);
        const std::string plan = key_path(batch, "plan");
        const std::string sightings = key_path(batch, "sightings");
        switch (site.item) {
            case Item::marks:
                return br.sightings_key ? sightings : br.plan_key ? plan : batch;
            case Item::ellipsoid:
                return key_path(batch, "ellipsoid");
            case Item::apriori:
                return key_path(batch, "apriori");
            case Item::previous_method:
                return key_path(key_path(batch, "apriori"), "previous");
            case Item::method:
                return key_path(batch, "method");
            case Item::solve:
            case Item::solve_at:
                return key_path(batch, "solve");
            case Item::mark:
                return site.mark < br.listed ? index_path(sightings, site.mark) : plan;
            case Item::mark_time:
                return site.mark < br.listed ? key_path(index_path(sightings, site.mark), "time") : plan;
            default:
                return batch;
        }
    }

private:
    ScenarioReader& reader_;
};

// The JSON, or Error(bad_input) naming where it is not strict JSON.
json ScenarioReader::parse(const std::string& json_text) {
    if (json_text.size() > max_scenario_bytes) {
        throw Error(ErrorCode::bad_input, source_ + ": more than " +
                                              std::to_string(max_scenario_bytes / 1000000) +
                                              " MB: no scenario is that large");
    }
    if (json_text.rfind(byte_order_mark, 0) == 0) {
        throw Error(ErrorCode::bad_input,
                    source_ + ": line 1, column 1: " + detail::byte_order_mark_problem());
    }
    json root;
    StrictSax sax(root);
    try {
        (void)json::sax_parse(json_text, &sax);
    } catch (const json::parse_error& e) {
        (void)e.byte;  // the message gives the line and column
        throw Error(ErrorCode::bad_input,
                    source_ + ": not valid JSON: " + shown(without_prefix(e.what()), 300, true));
    } catch (const json::exception& e) {
        // A number beyond a double (1e400): name it, and where it is.
        std::string where;
        const std::string what = without_prefix(e.what());
        const std::size_t open = what.find('\''), close = what.rfind('\'');
        if (open != std::string::npos && close > open) {
            const std::size_t at = json_text.find(what.substr(open + 1, close - open - 1));
            if (at != std::string::npos) where = position_of(json_text, at) + ": ";
        }
        throw Error(ErrorCode::bad_input,
                    source_ + ": " + where + shown(what, 300, true) + " (beyond the range of a double)");
    }
    if (sax.too_deep()) {
        throw Error(ErrorCode::bad_input,
                    source_ + ": " + position_of(json_text, too_deep_at(json_text)) +
                        ": arrays and objects nested more than " + std::to_string(max_scenario_nesting) +
                        " deep: no scenario nests that deep (a batch's sightings are 5 deep)");
    }
    if (!sax.duplicates().empty()) {
        for (const std::string& path : sax.duplicates()) {
            fail(path,
                 "the key is given twice in its object: a second value would silently replace the first");
        }
        throw Error(ErrorCode::bad_input, problems_.message());
    }
    return root;
}

Scenario ScenarioReader::read(const std::string& json_text) {
    const json root = parse(json_text);
    sc_.source = source_;
    sc_.deck.source = source_;
    if (object(root, "",
               {"title", "date", "liftoff", "times", "brcs_year", "earth_radius_km", "ut1_utc_s", "optics",
                "vector", "vector_sigma", "vector_covariance", "refsmmat", "stars", "batches", "dispersions",
                "true_vector_offset", "trajectory"})) {
        read_header(root);
        read_vector(root);
        read_vector_uncertainty(root);
        read_true_vector_offset(root);
        read_refsmmat(root);
        read_stars(root);
        read_batches(root);
        read_dispersions(root);
        check_meaning();
    }
    if (!problems_.empty()) throw Error(ErrorCode::bad_input, problems_.message());
    return std::move(sc_);
}

void ScenarioReader::read_header(const json& root) {
    Deck& d = sc_.deck;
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
                fail("date", "'" + shown(*s) + "' " + why);
            }
        }
    }
    liftoff_given_ = root.contains("liftoff");
    if (const json* liftoff = member(root, "", "liftoff", false)) {
        if (const auto clock = this->clock(*liftoff, "liftoff", false); clock && date_ok_) {
            try {
                d.liftoff = CardTime{*clock, TimeBase::gmt, astro::tt_from_gmt_clock(d.date_zero, *clock)};
            } catch (const Error& e) {
                fail("liftoff", "cannot be converted to TT: " + std::string(e.what()));
            }
        }
    }
    if (const json* times = member(root, "", "times", false)) {
        times_ok_ = false;
        if (const auto t = word(*times, "times", {"GMT", "GET"})) {
            d.times = *t == "GET" ? TimeBase::get : TimeBase::gmt;
            times_ok_ = true;
            time_base_given_ = true;
        }
    }
    // GET without a liftoff is a check of meaning (check_meaning); its times cannot be converted.
    if (d.times == TimeBase::get && !d.liftoff) times_ok_ = false;
    if (const auto year = number(root, "", "brcs_year", false);
        year && check("brcs_year", root.at("brcs_year"), values::brcs_year(*year))) {
        d.brcs_year = year;
    }
    if (root.contains("earth_radius_km")) {
        eradius_ok_ = false;
        if (const auto km = number(root, "", "earth_radius_km", false);
            km && check("earth_radius_km", root.at("earth_radius_km"), values::earth_radius_unit_km(*km))) {
            d.earth_radius_unit_km = *km;
            eradius_ok_ = true;
        }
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
    Deck& d = sc_.deck;
    // "trajectory": a trajectory file gives the CSM's states (the TRAJECTORY card); the vector is
    // then optional and gives only the epoch of a solved vector and its body.
    if (const json* t = member(root, "", "trajectory", false)) {
        if (!t->is_string() || t->get<std::string>().empty()) {
            fail("trajectory", "must be the path of a trajectory file (a CCSDS OEM or an SPK), a string");
        } else {
            d.trajectory_path = detail::resolved_path(folder_, t->get<std::string>());
            d.vector.state_given = false;
        }
    }
    const bool on_file = root.contains("trajectory");
    const json* v = member(root, "", "vector", !on_file);
    if (on_file) {
        d.vector.given = v != nullptr;
        if (!v || !object(*v, "vector", {"time", "body"})) return;
    } else if (!v || !object(*v, "vector", {"time", "body", "r_er", "v_er_per_hr", "r_km", "v_km_s"})) {
        return;
    }
    const bool get = d.times == TimeBase::get;
    if (const json* t = member(*v, "vector", "time")) {
        if (const auto clock = this->clock(*t, "vector.time", get)) {
            d.vector.epoch.clock_s = *clock;
            d.vector.epoch.base = d.times;
            if (date_ok_ && times_ok_) {
                try {
                    d.vector.epoch.tt_s = tt_of_clock(d, *clock);
                    epoch_tt_ok_ = true;
                } catch (const Error& e) {
                    fail("vector.time", "cannot be converted to TT: " + std::string(e.what()));
                }
            }
        }
    }
    if (const json* b = member(*v, "vector", "body")) {
        if (const auto body = word(*b, "vector.body", {"EARTH", "MOON"})) {
            d.vector.body = *body == "MOON" ? astro::Body::moon : astro::Body::earth;
            vector_body_ok_ = true;
        }
    }
    if (on_file) return;  // the file gives the states
    // The deck keeps e.r. and e.r./hour: a vector in km is converted with the e.r. unit (a good
    // one or the default, which the conversion back undoes).
    const double er = d.earth_radius_unit_km;
    if (v->contains("r_km") || v->contains("v_km_s")) {
        if (v->contains("r_er") || v->contains("v_er_per_hr"))
            fail("vector", "give r_km and v_km_s, or r_er and v_er_per_hr");
        if (const json* r = member(*v, "vector", "r_km")) {
            if (const auto x = vector3(*r, "vector.r_km")) {
                d.vector.r_er = *x / er;
                position_read_ = true;
            }
        }
        if (const json* w = member(*v, "vector", "v_km_s")) {
            if (const auto x = vector3(*w, "vector.v_km_s")) {
                d.vector.v_er_per_hr = *x * (3600.0 / er);
                velocity_read_ = true;
            }
        }
    } else {
        if (const json* r = member(*v, "vector", "r_er")) {
            if (const auto x = vector3(*r, "vector.r_er")) {
                d.vector.r_er = *x;
                position_read_ = eradius_ok_;
            }
        }
        if (const json* w = member(*v, "vector", "v_er_per_hr")) {
            if (const auto x = vector3(*w, "vector.v_er_per_hr")) {
                d.vector.v_er_per_hr = *x;
                velocity_read_ = eradius_ok_;
            }
        }
    }
}

// "true_vector_offset": {"position_km": [3], "velocity_km_s": [3]}: the marks are made along the
// vector plus this offset, and the deck carries the vector itself (the a priori a SOLVE VECTOR
// batch corrects).
void ScenarioReader::read_true_vector_offset(const json& root) {
    const json* o = member(root, "", "true_vector_offset", false);
    if (!o) return;
    if (root.contains("trajectory") && !root.contains("vector")) {
        fail("true_vector_offset",
             "with a trajectory file, needs a vector with its time: the epoch the offset is applied at");
        return;
    }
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
    Deck& d = sc_.deck;
    vector_covariance_given_ = root.contains("vector_sigma") || root.contains("vector_covariance");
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
        if (ok) {
            d.vector_covariance = cov;
            d.vector_covariance_source = "the scenario's vector_covariance";
            d.vector_covariance_source = "the scenario's vector_sigma";
        }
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
    refsmmat_given_ = root.contains("refsmmat");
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
        StarCard card;
        bool ok = true;
        if (const auto name = text(s, p, "name")) {
            card.star.name = *name;
            if (!check(key_path(p, "name"), s.at("name"), values::user_star_name(*name, catalog_))) {
                ok = false;
            } else if (!names.insert(text::lower(*name)).second) {
                fail(key_path(p, "name"),
                     "'" + shown(*name) + "' is the name of another star of the scenario too");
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

// The ELLIPSOID card's key, as given (whether a MOON batch may have it is a check of meaning).
std::optional<EllipsoidSpec> ScenarioReader::read_ellipsoid(const json& e, const std::string& p) {
    if (e.is_string()) {
        auto named = named_ellipsoid(e.get<std::string>());
        if (!named) {
            fail(p, "'" + raw(e) + "' is not FISCHER, WGS84, {\"sphere_km\": r} or [a, b, c]");
            return std::nullopt;
        }
        return named;
    }
    if (e.is_object()) {
        if (!object(e, p, {"sphere_km"})) return std::nullopt;
        const auto r = number(e, p, "sphere_km");
        if (!r || !check(key_path(p, "sphere_km"), e.at("sphere_km"), values::semi_axis_km(*r)))
            return std::nullopt;
        return EllipsoidSpec{"SPHERE", *r, *r, *r};
    }
    const auto abc = vector3(e, p);
    if (!abc) return std::nullopt;
    bool ok = true;
    for (std::size_t i = 0; i < 3; ++i)
        ok = check(index_path(p, i), e[i], values::semi_axis_km((*abc)[static_cast<long>(i)])) && ok;
    if (!ok) return std::nullopt;
    return EllipsoidSpec{"CUSTOM", abc->x(), abc->y(), abc->z()};
}

// The APRIORI card's key (whether a PREVIOUS may be is a check of meaning).
bool ScenarioReader::read_apriori(const json& j, const std::string& path, AprioriCard& a) {
    if (j.is_string()) {
        if (j.get<std::string>() != "PREVIOUS") {
            fail(path, "'" + raw(j) + "' is not \"PREVIOUS\" (or an object)");
            return false;
        }
        a.from_previous = true;
        return true;
    }
    if (j.is_object() && j.contains("previous")) {
        if (!object(j, path, {"previous"})) return false;
        a.from_previous = true;
        const auto m = whole(j, path, "previous");
        if (!m) return false;
        if (*m != 1.0 && *m != 2.0) {
            fail(key_path(path, "previous"), "'" + raw(j.at("previous")) + "' is not 1 or 2");
            return false;
        }
        a.previous_method = static_cast<int>(*m);
        return true;
    }
    if (!object(j, path, {"h_km", "bias_mrad", "sigma_h_km", "sigma_bias_mrad", "rho"})) return false;
    const auto h = number(j, path, "h_km");
    const auto b = number(j, path, "bias_mrad");
    const auto sh = number(j, path, "sigma_h_km");
    const auto sb = number(j, path, "sigma_bias_mrad");
    const auto rho = number(j, path, "rho", false);
    const bool h_ok = h && check(key_path(path, "h_km"), j.at("h_km"), values::apriori_h_km(*h));
    const bool b_ok =
        b && check(key_path(path, "bias_mrad"), j.at("bias_mrad"), values::apriori_bias_mrad(*b));
    const bool sh_ok = sh && check(key_path(path, "sigma_h_km"), j.at("sigma_h_km"), values::sigma_h_km(*sh));
    const bool sb_ok =
        sb && check(key_path(path, "sigma_bias_mrad"), j.at("sigma_bias_mrad"), values::sigma_bias_mrad(*sb));
    bool rho_ok = !j.contains("rho") || (rho && check(key_path(path, "rho"), j.at("rho"), values::rho(*rho)));
    if (rho && rho_ok && sh_ok && sb_ok) {
        rho_ok = check(key_path(path, "rho"), j.at("rho"), values::rho_with_sigmas(*rho, *sh, *sb));
    }
    if (!(h_ok && b_ok && sh_ok && sb_ok && rho_ok)) return false;
    a = {false, 0, *h, *b, *sh, *sb, rho.value_or(0.0)};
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
        read_batch((*batches)[b], p);  // adds the batch, good or not (problems are reported)
        const std::string key = text::lower(sc_.batches.back().batch.name);
        if (!key.empty() && !names.emplace(key, b).second) {
            fail(key_path(p, "name"), "'" + shown(sc_.batches.back().batch.name) +
                                          "' is the name of batches[" + std::to_string(names[key]) + "] too");
        }
    }
}

void ScenarioReader::read_batch(const json& j, const std::string& p) {
    ScenarioBatch& sb = sc_.batches.emplace_back();
    BatchRead& br = batch_reads_.emplace_back();
    br.facts.marks_known = false;
    if (!object(j, p,
                {"name", "body", "ellipsoid", "truth", "noise_mrad", "apriori", "sigma_mrad", "iterations",
                 "method", "limits", "edit_k", "machine_marks", "attitude", "auto_trunnion_deg", "sightings",
                 "plan", "solve", "onboard"})) {
        return;
    }
    Batch& batch = sb.batch;
    if (const auto name = text(j, p, "name")) {
        br.facts.name_ok = check(key_path(p, "name"), j.at("name"), values::name(*name));
        batch.name = *name;
    }
    if (const json* body = member(j, p, "body")) {
        if (const auto w = word(*body, key_path(p, "body"), {"EARTH", "MOON"})) {
            batch.body = *w == "MOON" ? astro::Body::moon : astro::Body::earth;
            br.facts.body_ok = true;
        }
    }
    if (const json* e = member(j, p, "ellipsoid", false)) {
        if (const auto ellipsoid = read_ellipsoid(*e, key_path(p, "ellipsoid"))) {
            batch.ellipsoid = *ellipsoid;
            br.facts.ellipsoid_given = true;
        }
    } else {
        batch.ellipsoid = default_ellipsoid(batch.body);
    }
    if (const json* a = member(j, p, "apriori"))
        (void)read_apriori(*a, key_path(p, "apriori"), batch.apriori);
    if (const auto sc = number(j, p, "sigma_mrad")) {
        check(key_path(p, "sigma_mrad"), j.at("sigma_mrad"), values::sigma_sc_mrad(*sc));
        batch.trunnion_sigma_mrad = *sc;
    }
    if (const auto n = number(j, p, "iterations")) {
        if (check(key_path(p, "iterations"), j.at("iterations"), values::iterations(*n))) {
            batch.iterations = static_cast<int>(*n);  // (a whole number in 1-100: no overflow)
        }
    }
    if (const json* m = member(j, p, "method")) {
        // "1", "2", "BOTH", or the numbers 1 and 2 (not 1.9).
        const std::string keyed = m->is_number() ? m->dump() : m->is_string() ? m->get<std::string>() : "";
        if (keyed == "1" || keyed == "2" || keyed == "BOTH") {
            batch.methods = keyed == "1"   ? MethodSelection::trunnion
                            : keyed == "2" ? MethodSelection::line_of_sight
                                           : MethodSelection::both;
            br.facts.method_ok = true;
        } else {
            fail(key_path(p, "method"), "'" + raw(*m) + "' is not 1, 2 or BOTH");
        }
    }
    if (const json* limits = member(j, p, "limits", false)) {
        const std::string lp = key_path(p, "limits");
        br.facts.limits_ok = false;
        if (object(*limits, lp, {"max_observations", "max_span_hours"})) {
            const auto n = number(*limits, lp, "max_observations");
            const auto h = number(*limits, lp, "max_span_hours");
            const bool n_ok = n && check(key_path(lp, "max_observations"), limits->at("max_observations"),
                                         values::max_observations(*n));
            const bool h_ok = h && check(key_path(lp, "max_span_hours"), limits->at("max_span_hours"),
                                         values::max_span_hours(*h));
            if (n_ok) batch.max_observations = static_cast<int>(*n);
            if (h_ok) batch.max_span_hours = *h;
            br.facts.limits_ok = n_ok && h_ok;
        }
    }
    if (const auto k = number(j, p, "edit_k", false)) {
        if (check(key_path(p, "edit_k"), j.at("edit_k"), values::edit_k(*k))) batch.edit_k = k;
    }
    if (const json* truth = member(j, p, "truth")) {
        const std::string tp = key_path(p, "truth");
        if (object(*truth, tp, {"h_km", "bias_mrad"})) {
            const auto h = number(*truth, tp, "h_km");
            const auto b = number(*truth, tp, "bias_mrad");
            if (h && check(key_path(tp, "h_km"), truth->at("h_km"), values::apriori_h_km(*h)))
                sb.true_h_km = *h;
            if (b &&
                check(key_path(tp, "bias_mrad"), truth->at("bias_mrad"), values::apriori_bias_mrad(*b))) {
                sb.true_bias_mrad = *b;
            }
        }
    }
    if (const auto noise = number(j, p, "noise_mrad", false)) {
        // As SC: a sextant's noise, 0 for none.
        const std::string why = *noise == 0.0  ? ""
                                : *noise < 0.0 ? "must be >= 0 mrad"
                                               : values::sigma_sc_mrad(*noise);
        check(key_path(p, "noise_mrad"), j.at("noise_mrad"), why);
        sb.noise_mrad = *noise;
    }
    if (const auto machine = boolean(j, p, "machine_marks")) sb.machine_marks = *machine;
    if (const json* list = array(j, p, "solve")) read_solve(*list, key_path(p, "solve"), batch, br);
    if (const json* onboard = member(j, p, "onboard", false))
        read_onboard(*onboard, key_path(p, "onboard"), batch);
    if (const json* attitude = member(j, p, "attitude", false)) {
        const std::string ap = key_path(p, "attitude");
        if (object(*attitude, ap, {"shaft_deg"})) {
            const auto sa = number(*attitude, ap, "shaft_deg");
            if (sa &&
                check(key_path(ap, "shaft_deg"), attitude->at("shaft_deg"), values::optics_angle_deg(*sa))) {
                sb.shaft_deg = sa;
            }
        }
    }
    if (const json* w = member(j, p, "auto_trunnion_deg", false)) {
        const std::string wp = key_path(p, "auto_trunnion_deg");
        if (!w->is_array() || w->size() != 2) {
            fail(wp, "expected [min, max], got " + dumped(*w));
        } else {
            const auto lo = number((*w)[0], index_path(wp, 0));
            const auto hi = number((*w)[1], index_path(wp, 1));
            const bool lo_ok = lo && check(index_path(wp, 0), (*w)[0], values::trunnion_deg(*lo));
            const bool hi_ok = hi && check(index_path(wp, 1), (*w)[1], values::trunnion_deg(*hi));
            if (lo_ok && hi_ok && !(*lo < *hi)) fail(wp, "min must be below max");
            if (lo && hi) {
                sb.auto_min_trunnion_deg = *lo;
                sb.auto_max_trunnion_deg = *hi;
            }
        }
    }
    read_sightings(j, p, sb, br);
}

// "solve": what the batch's SOLVE card says, ["H", "BIAS", "VECTOR"] in any order (whether the
// vector's covariance allows VECTOR is a check of meaning).
void ScenarioReader::read_solve(const json& list, const std::string& sp, Batch& batch, BatchRead& br) {
    SolveSet set{false, false, false};
    bool solve_ok = !list.empty();
    if (list.empty()) fail(sp, "must name at least one of H, BIAS, VECTOR");
    for (std::size_t k = 0; k < list.size(); ++k) {
        const auto w = word(list[k], index_path(sp, k), {"H", "BIAS", "VECTOR"});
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
    if (!solve_ok) return;
    batch.solve = set;
    br.facts.solve_given = true;
}

// "onboard": the ONBOARD card, {"h_km", "w_position_m", "w_velocity_m_s"}.
void ScenarioReader::read_onboard(const json& onboard, const std::string& op, Batch& batch) {
    if (!object(onboard, op, {"h_km", "w_position_m", "w_velocity_m_s"})) return;
    OnboardCard o;
    const auto h = number(onboard, op, "h_km");
    bool o_ok = h && check(key_path(op, "h_km"), onboard.at("h_km"), values::onboard_altitude_km(*h));
    if (h) o.h_km = *h;
    if (onboard.contains("w_position_m") || onboard.contains("w_velocity_m_s")) {
        const auto wr = number(onboard, op, "w_position_m");
        const auto wv = number(onboard, op, "w_velocity_m_s");
        o_ok =
            wr &&
            check(key_path(op, "w_position_m"), onboard.at("w_position_m"), values::onboard_w_sigma(*wr)) &&
            o_ok;
        o_ok = wv &&
               check(key_path(op, "w_velocity_m_s"), onboard.at("w_velocity_m_s"),
                     values::onboard_w_sigma(*wv)) &&
               o_ok;
        if (wr) o.w_position_km = *wr / 1000.0;
        if (wv) o.w_velocity_km_s = *wv / 1000.0;
    }
    if (o_ok) batch.onboard = o;
}

// The batch's planned marks: its "sightings", then its "plan"'s. Every listed sighting becomes a
// planned mark, good or not (br.facts.marks says what of it was read), so that a check of meaning
// names it by its index.
void ScenarioReader::read_sightings(const json& batch, const std::string& path, ScenarioBatch& sb,
                                    BatchRead& br) {
    const bool negative_allowed = sc_.deck.times == TimeBase::get;
    br.sightings_key = batch.contains("sightings");
    br.plan_key = batch.contains("plan");
    br.facts.marks_known = br.sightings_key || br.plan_key;
    if (br.sightings_key) {
        const json* list = array(batch, path, "sightings");
        if (list == nullptr) br.facts.marks_known = false;
        for (std::size_t k = 0; list != nullptr && k < list->size(); ++k) {
            const std::string p = index_path(key_path(path, "sightings"), k);
            const json& s = (*list)[k];
            PlannedSighting& planned = sb.sightings.emplace_back();
            detail::MarkFacts& facts = br.facts.marks.emplace_back();
            if (!object(s, p, {"time", "star", "horizon", "weight"})) continue;
            const json* t = member(s, p, "time");
            if (const auto clock =
                    t ? this->clock(*t, key_path(p, "time"), negative_allowed) : std::nullopt) {
                planned.clock_s = *clock;
                facts.clock_ok = true;
            }
            if (const auto star = text(s, p, "star")) {
                (void)known_star(*star, key_path(p, "star"));
                planned.star = *star;
            }
            const json* h = member(s, p, "horizon");
            if (const auto horizon = h ? word(*h, key_path(p, "horizon"), {"N", "F"}) : std::nullopt) {
                planned.horizon = *horizon == "N" ? geometry::Horizon::near : geometry::Horizon::far;
            }
            if (const auto weight = number(s, p, "weight", false)) {
                check(key_path(p, "weight"), s.at("weight"), values::weight_k(*weight));
                planned.weight = *weight;
            }
        }
        br.listed = sb.sightings.size();
    }
    if (const json* plan = member(batch, path, "plan", false))
        read_plan(*plan, key_path(path, "plan"), sb, br);
    if (!br.sightings_key && !br.plan_key) fail(path, "a batch needs 'sightings' or a 'plan'");
    for (std::size_t k = 0; k < sb.sightings.size(); ++k) {
        if (br.facts.marks[k].clock_ok && !(std::fabs(sb.sightings[k].clock_s) < detail::max_clock_s)) {
            fail(path,
                 "a sighting falls 1000000 hours or more from time zero, beyond what a card time holds");
            break;
        }
    }
}

// A sighting's star: AUTO, or a star of the catalog or of the scenario.
bool ScenarioReader::known_star(const std::string& star, const std::string& path) {
    if (star == "AUTO" || lookup_.find(star) != nullptr) return true;
    fail(path,
         "'" + shown(star) +
             "' is not a star of the catalog or of the scenario (a DSKY star code 01-45, which is octal: "
             "no digit 8 or 9; a catalog name; the name of one of its stars; or AUTO)");
    return false;
}

// "plan": a regular plan, {"start", "interval_s", "count", "stars", "horizons"}.
void ScenarioReader::read_plan(const json& plan, const std::string& p, ScenarioBatch& sb, BatchRead& br) {
    const bool negative_allowed = sc_.deck.times == TimeBase::get;
    const auto limit = static_cast<std::size_t>(sb.batch.max_observations);
    br.facts.marks_known = false;  // until the plan is read
    if (!object(plan, p, {"start", "interval_s", "count", "stars", "horizons"})) return;
    const json* start_json = member(plan, p, "start");
    const auto start =
        start_json ? this->clock(*start_json, key_path(p, "start"), negative_allowed) : std::nullopt;
    const auto interval = number(plan, p, "interval_s");
    const auto count = whole(plan, p, "count");
    bool ok = start && interval && count;
    if (interval && !(*interval > 0.0)) {
        fail(key_path(p, "interval_s"), "'" + raw(plan.at("interval_s")) + "' must be > 0 s");
        ok = false;
    }
    // The count against the batch's limit before a single sighting is made (1e8 would not fit).
    if (count &&
        !(*count >= 1.0 && *count + static_cast<double>(sb.sightings.size()) <= static_cast<double>(limit))) {
        fail(key_path(p, "count"),
             "'" + raw(plan.at("count")) + "' " +
                 (*count < 1.0 ? std::string("must be >= 1")
                               : "makes more sightings than the batch's limit of " + std::to_string(limit) +
                                     " marks; limits.max_observations raises it"));
        ok = false;
    }
    std::vector<std::string> stars{"AUTO"};
    if (const json* list = array(plan, p, "stars")) {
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
    } else if (plan.contains("stars")) {
        ok = false;
    }
    std::vector<geometry::Horizon> horizons{geometry::Horizon::near, geometry::Horizon::far};
    if (const json* list = array(plan, p, "horizons")) {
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
    } else if (plan.contains("horizons")) {
        ok = false;
    }
    if (!ok) return;
    for (int k = 0; k < static_cast<int>(*count); ++k) {
        sb.sightings.push_back({*start + k * *interval, stars[static_cast<std::size_t>(k) % stars.size()],
                                horizons[static_cast<std::size_t>(k) % horizons.size()], 1.0});
        br.facts.marks.push_back({true, false, false});
    }
    br.facts.marks_known = true;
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
        if (d.vector && !vector_covariance_given_) {
            fail("dispersions.vector", "needs the scenario's vector_sigma or vector_covariance");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The deck the scenario describes, checked as a deck

// The scenario's deck with its batches, each with a mark at each planned sighting (no reading
// yet: the simulator makes those), its times converted to TT where they can be.
Deck ScenarioReader::planned_deck() {
    Deck d = sc_.deck;
    const bool convertible = date_ok_ && times_ok_;
    for (std::size_t i = 0; i < sc_.batches.size(); ++i) {
        Batch& b = d.batches.emplace_back(sc_.batches[i].batch);
        BatchRead& br = batch_reads_[i];
        const auto& sightings = sc_.batches[i].sightings;
        for (std::size_t k = 0; k < sightings.size(); ++k) {
            Mark& m = b.marks.emplace_back();
            detail::MarkFacts& facts = br.facts.marks[k];
            m.time.clock_s = sightings[k].clock_s;
            m.time.base = d.times;
            m.star = sightings[k].star;
            m.horizon = sightings[k].horizon;
            m.weight = sightings[k].weight;
            if (convertible && facts.clock_ok && std::fabs(m.time.clock_s) < detail::max_clock_s) {
                try {
                    m.time.tt_s = tt_of_clock(d, m.time.clock_s);
                    facts.tt_ok = true;
                } catch (const Error&) {
                    // outside ERFA's calendar: checked as keyed
                }
            }
        }
    }
    return d;
}

detail::DeckFacts ScenarioReader::facts() const {
    detail::DeckFacts f;
    f.position_ok = position_read_ && vector_body_ok_;
    f.velocity_ok = velocity_read_;
    f.time_base_given = time_base_given_;
    f.liftoff_given = liftoff_given_;
    f.refsmmat_given = refsmmat_given_;
    f.vector_covariance_given = vector_covariance_given_;
    for (const BatchRead& br : batch_reads_) f.batches.push_back(br.facts);
    return f;
}

void ScenarioReader::check_meaning() {
    const Deck planned = planned_deck();
    const detail::DeckFacts f = facts();
    KeySites sites(*this);
    detail::check_deck(planned, f, sites);
    check_ephemeris_span(planned, f);
    check_true_vector(planned, f);
}

// The simulator predicts every time of a scenario with the bundled ephemeris: a scenario whose
// vector epoch or sightings fall outside it is bad input (a deck may name its own ephemeris,
// which the processor checks when it opens it).
void ScenarioReader::check_ephemeris_span(const Deck& planned, const detail::DeckFacts& facts) {
    const auto [start, end] = bundled_coverage();
    const auto outside = [&, start = start, end = end](double clock_s, double tt_s) -> std::string {
        if (tt_s >= start && tt_s <= end) return "";
        std::string utc;
        try {
            utc = " (" + astro::format_utc(tt_s) + ")";
        } catch (const Error&) {
            // beyond ERFA's calendar: the clock alone
        }
        return format_clock(clock_s) + utc + " is outside the bundled ephemeris, " +
               astro::format_utc(start) + " to " + astro::format_utc(end) +
               ": the simulator predicts every time of a scenario with it";
    };
    if (epoch_tt_ok_) {
        const std::string why = outside(planned.vector.epoch.clock_s, planned.vector.epoch.tt_s);
        if (!why.empty()) fail("vector.time", "the epoch " + why);
    }
    KeySites sites(*this);
    for (std::size_t i = 0; i < planned.batches.size(); ++i) {
        const auto& marks = planned.batches[i].marks;
        for (std::size_t k = 0; k < marks.size(); ++k) {
            if (!facts.batches[i].marks[k].tt_ok) continue;
            const std::string why = outside(marks[k].time.clock_s, marks[k].time.tt_s);
            if (why.empty()) continue;
            sites.report({Item::mark_time, i, k}, "the sighting at " + why);
            break;  // the first of the batch
        }
    }
}

// The marks are made along the vector plus true_vector_offset: that vector too outside the body
// and slower than light.
void ScenarioReader::check_true_vector(const Deck& planned, const detail::DeckFacts& facts) {
    if (!sc_.true_vector_offset) return;
    const VectorCards& v = planned.vector;
    const double er = planned.earth_radius_unit_km;
    const Eigen::Vector3d r_km = v.r_er * er;
    const Eigen::Vector3d v_km_s = v.v_er_per_hr * (er / 3600.0);
    if (facts.position_ok && values::csm_position(r_km, v.body).empty()) {
        const std::string why = values::csm_position(r_km + sc_.true_vector_offset->head<3>(), v.body);
        if (!why.empty())
            fail("true_vector_offset", "the true position (the vector's plus this offset) " + why);
    }
    if (facts.velocity_ok && values::csm_velocity(v_km_s).empty()) {
        const std::string why = values::csm_velocity(v_km_s + sc_.true_vector_offset->tail<3>());
        if (!why.empty())
            fail("true_vector_offset", "the true velocity (the vector's plus this offset) " + why);
    }
}

}  // namespace

Scenario read_scenario(const std::string& json_text, const std::string& source,
                       const astro::StarCatalog& catalog, const std::string& folder) {
    return ScenarioReader(source, catalog, folder).read(json_text);
}

Scenario read_scenario_file(const std::string& path, const astro::StarCatalog& catalog) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "cannot read scenario file '" + path + "'");
    const std::size_t slash = path.find_last_of('/');
    const std::string source = slash == std::string::npos ? path : path.substr(slash + 1);
    // A block at a time, and no more than the limit and a byte: memory and time stay bounded
    // whatever the file is (/dev/zero, a pipe of endless blanks).
    std::string text;
    std::vector<char> block(1 << 16);
    while (in && text.size() <= max_scenario_bytes) {
        const std::size_t want = std::min(block.size(), max_scenario_bytes + 1 - text.size());
        in.read(block.data(), static_cast<std::streamsize>(want));
        text.append(block.data(), static_cast<std::size_t>(in.gcount()));
    }
    if (in.bad()) throw Error(ErrorCode::io, "error reading scenario file '" + path + "'");
    return read_scenario(text, source, catalog, slash == std::string::npos ? "" : path.substr(0, slash));
}

}  // namespace starhorizon::deck
