// The deck writer (docs/deck-format.md, "Writing decks"): canonical cards that read_deck reads
// back to the same Deck.
//
// Every number is written in the shortest form that reads back exactly. A card has only 80
// columns, though, and an OBS card with nine fields of 17 significant digits does not fit: then
// the numbers with the most digits lose one at a time until the card fits, and a comment card
// before it says so. Values the simulator rounds to a sensible resolution (or machine marks,
// written as CDU counts) round-trip exactly.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "deck/card_fields.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon::deck {

namespace {

using constants::mas_to_rad;
constexpr int max_time_decimals = 12;  // ps: a card time round-trips to 1e-12 s
constexpr int min_time_decimals = 3;   // ms, as hhh:mm:ss.sss, unless a card cannot fit otherwise
// When a card must be shortened, the digits go first where they matter least: a mark's weight
// K, then the shaft and gimbal angles (which method 2 reads to far better than their CDU count
// of 0.011 deg), then its time, last its trunnion angle, the measurement itself. The numbers are
// the digits a field keeps ahead of a field of priority 0.
constexpr int weight_priority = -2;
constexpr int time_priority = 2;
constexpr int trunnion_priority = 3;

[[noreturn]] void cannot_write(const std::string& what) {
    throw Error(ErrorCode::invalid_argument, "write_deck: " + what);
}

// Drops the '+' and the leading zeros of an exponent: "1e+05" -> "1e5", "2.5e-07" -> "2.5e-7".
std::string compact_exponent(std::string s) {
    const std::size_t e = s.find('e');
    if (e == std::string::npos) return s;
    const std::string exponent = s.substr(e + 1);
    const bool negative = exponent.front() == '-';
    std::size_t i = (exponent.front() == '+' || negative) ? 1 : 0;
    while (i + 1 < exponent.size() && exponent[i] == '0') ++i;
    return s.substr(0, e + 1) + (negative ? "-" : "") + exponent.substr(i);
}

// `value` rounded to `digits` significant digits, in the shortest of fixed and exponent form
// (fixed on a tie: "10", "0.05", "1e-7", "1.2e5"); with `bare`, a fraction loses its leading
// zero (".5"), the last resort of a card that does not fit.
std::string compact_number(double value, int digits, bool bare) {
    char buf[64];
    auto r = std::to_chars(buf, buf + sizeof buf, value, std::chars_format::scientific, digits - 1);
    const std::string scientific(buf, r.ptr);
    double rounded = value;
    text::parse_double(scientific, rounded);
    const int exponent = std::stoi(scientific.substr(scientific.find('e') + 1));
    std::string s = compact_exponent(text::format_significant(value, digits));
    if (std::abs(exponent) <= 20) {
        r = std::to_chars(buf, buf + sizeof buf, rounded, std::chars_format::fixed,
                          std::max(0, digits - 1 - exponent));
        std::string fixed(buf, r.ptr);
        if (fixed.find('.') != std::string::npos) {  // trailing zeros of the fraction, then a bare '.'
            while (fixed.back() == '0') fixed.pop_back();
            if (fixed.back() == '.') fixed.pop_back();
        }
        if (fixed.size() <= s.size()) s = fixed;
    }
    if (bare) {
        if (s.rfind("0.", 0) == 0) s.erase(0, 1);
        if (s.rfind("-0.", 0) == 0) s.erase(1, 1);
    }
    return s;
}

// `digits` significant digits of `value`, stepped toward zero when rounding would carry it
// outside what the reader accepts (89.9999999999999999 deg would round to 90).
std::string bounded_number(double value, int digits, bool bare, const std::function<bool(double)>& valid) {
    std::string s = compact_number(value, digits, bare);
    if (!valid || !valid(value)) return s;
    double written = value;
    for (int step = 0; step < 4; ++step) {
        double back = 0.0;
        if (text::parse_double(s, back) == text::NumberStatus::ok && valid(back)) return s;
        if (back == 0.0) break;
        const double unit = std::pow(10.0, std::floor(std::log10(std::fabs(back))) - digits + 1);
        written = back - std::copysign(unit, back);
        s = compact_number(written, digits, bare);
    }
    return s;
}

// A card time hhh:mm:ss.sss with `decimals` decimals of seconds (carried into the minutes and
// hours when they round to 60); hours of at least three digits unless `bare`.
std::string format_time(double clock_s, int decimals, bool bare = false) {
    const double a = std::fabs(clock_s);
    double h = std::floor(a / 3600.0);
    while (h > 0.0 && a - h * 3600.0 < 0.0) h -= 1.0;
    while (a - h * 3600.0 >= 3600.0) h += 1.0;
    double m = std::floor((a - h * 3600.0) / 60.0);
    while (m > 0.0 && a - h * 3600.0 - m * 60.0 < 0.0) m -= 1.0;
    while (a - h * 3600.0 - m * 60.0 >= 60.0) m += 1.0;
    const double s = a - h * 3600.0 - m * 60.0;  // exact
    char buf[64];
    std::snprintf(buf, sizeof buf, "%0*.*f", decimals > 0 ? decimals + 3 : 2, decimals, s);
    std::string seconds = buf;
    if (seconds.rfind("60", 0) == 0) {
        seconds.replace(0, 2, "00");
        m += 1.0;
        if (m >= 60.0) {
            m = 0.0;
            h += 1.0;
        }
    }
    if (seconds.find('.') != std::string::npos) {  // "12.7450" -> "12.745", "05.0" -> "05"
        while (seconds.back() == '0') seconds.pop_back();
        if (seconds.back() == '.') seconds.pop_back();
    }
    std::snprintf(buf, sizeof buf, "%s%0*.0f:%02.0f:", clock_s < 0.0 ? "-" : "", bare ? 1 : 3, h, m);
    return buf + seconds;
}

// The fewest decimals (at most max_time_decimals) with which a time reads back exactly.
int round_trip_decimals(double clock_s) {
    for (int d = 0; d < max_time_decimals; ++d) {
        std::string why;
        const auto back = detail::parse_clock(format_time(clock_s, d), why);
        if (back && back->clock_s == clock_s) return d;
    }
    return max_time_decimals;
}

// One card being written: fixed tokens, and numbers and times that may lose digits to fit.
class CardBuilder {
public:
    explicit CardBuilder(std::string keyword) : keyword_(std::move(keyword)) { add_fixed(keyword_); }

    // A fixed token (a word, a name, an integer), which must be one blank-free token.
    CardBuilder& token(const std::string& text) {
        if (text.empty() || text.find(' ') != std::string::npos ||
            detail::first_bad_byte(text) != std::string::npos) {
            cannot_write(keyword_ + " card: '" + text +
                         "' is not a token of printable characters without blanks");
        }
        add_fixed(text);
        return *this;
    }
    CardBuilder& integer(long n) { return token(std::to_string(n)); }
    // The rest of the card as free text (TITLE, EPHEMERIS).
    CardBuilder& text_rest(const std::string& text) {
        if (detail::first_bad_byte(text) != std::string::npos) {
            cannot_write(keyword_ + " card: the text holds a byte that is not printable ASCII");
        }
        add_fixed(text);
        return *this;
    }
    // Sets the priority of the last field added (see trunnion_priority).
    CardBuilder& priority(int digits) {
        fields_.back().priority = digits;
        return *this;
    }
    // A number; `valid` is what the reader requires of it (nullptr: anything finite).
    CardBuilder& number(double value, const char* what, std::function<bool(double)> valid = nullptr) {
        return converted(value, value, nullptr, what, std::move(valid));
    }
    // A number the reader converts: `value` on the card, read_as(value) = `internal` in the Deck.
    // Its digits are the fewest with which the reader gets `internal` back exactly (31.25 deg,
    // not the 31.250000000000004 that rad -> deg gives).
    CardBuilder& converted(double internal, double value, const std::function<double(double)>& read_as,
                           const char* what, std::function<bool(double)> valid = nullptr) {
        if (!std::isfinite(value)) cannot_write(keyword_ + " card: " + what + " is not finite");
        Field f;
        f.kind = Field::number;
        f.value = value;
        f.precision = 17;
        for (int digits = 1; digits < 17; ++digits) {
            double back = 0.0;
            if (text::parse_double(compact_number(value, digits, false), back) != text::NumberStatus::ok)
                continue;
            if ((read_as ? read_as(back) : back) == internal) {
                f.precision = digits;
                break;
            }
        }
        f.valid = std::move(valid);
        fields_.push_back(std::move(f));
        return *this;
    }
    CardBuilder& time(const CardTime& t, const char* what) {
        if (!std::isfinite(t.clock_s)) cannot_write(keyword_ + " card: the " + what + " is not finite");
        if (std::fabs(t.clock_s) >= detail::max_clock_s) {
            cannot_write(keyword_ + " card: the " + what + " is 1,000,000 hours or more");
        }
        Field f;
        f.kind = Field::time;
        f.value = t.clock_s;
        f.precision = f.exact_precision = round_trip_decimals(t.clock_s);
        f.integer_digits = static_cast<int>(std::to_string(static_cast<long>(std::fabs(t.clock_s))).size());
        f.priority = time_priority;
        fields_.push_back(std::move(f));
        return *this;
    }

    // The card, shortened to fit; `out` gets a comment card first when digits were dropped.
    // First only down to the floors (a time keeps its milliseconds), then, as a last resort
    // for cards of long names, to one digit a number and without leading zeros.
    void write(std::string& out) {
        bool rounded = false;
        for (const bool last_resort : {false, true}) {
            while (true) {
                const std::string card = text(last_resort);
                if (card.size() <= detail::max_card_columns) {
                    if (rounded) out += comment();
                    out += card + '\n';
                    return;
                }
                Field* longest = nullptr;
                for (auto& f : fields_) {
                    if (f.kind != Field::fixed && f.precision > f.min_precision(last_resort) &&
                        (longest == nullptr ||
                         f.significance() - f.priority >= longest->significance() - longest->priority)) {
                        longest = &f;
                    }
                }
                if (longest == nullptr) break;
                --longest->precision;
                longest->reduced = true;
                rounded = true;
            }
        }
        cannot_write("the " + keyword_ + " card does not fit in 80 columns: '" + text(true) + "'");
    }

private:
    struct Field {
        enum Kind { fixed, number, time } kind = fixed;
        std::string text;
        double value = 0.0;
        int precision = 0;        // significant digits of a number, decimals of a time
        int exact_precision = 0;  // ... with which it reads back exactly
        int integer_digits = 0;   // of a time's seconds
        int priority = 0;         // digits this field keeps ahead of the others when a card is shortened
        bool reduced = false;
        std::function<bool(double)> valid;
        [[nodiscard]] int significance() const {
            return kind == time ? integer_digits + precision : precision;
        }
        [[nodiscard]] int min_precision(bool last_resort) const {
            if (kind == time) return last_resort ? 0 : std::min(exact_precision, min_time_decimals);
            return 1;
        }
    };

    void add_fixed(const std::string& text) {
        Field f;
        f.text = text;
        fields_.push_back(std::move(f));
    }

    [[nodiscard]] std::string text(bool bare) const {
        std::string card;
        for (const auto& f : fields_) {
            if (!card.empty()) card += ' ';
            switch (f.kind) {
                case Field::fixed:
                    card += f.text;
                    break;
                case Field::number:
                    card += bounded_number(f.value, f.precision, bare, f.valid);
                    break;
                case Field::time:
                    card += format_time(f.value, f.precision, bare);
                    break;
            }
        }
        return card;
    }

    [[nodiscard]] std::string comment() const {
        int least = 17;
        for (const auto& f : fields_) {
            if (f.reduced) least = std::min(least, f.significance());
        }
        return "* write_deck: next card shortened to 80 columns, " + std::to_string(least) +
               " significant digits or more\n";
    }

    std::string keyword_;
    std::vector<Field> fields_;
};

std::string time_base(TimeBase base) {
    return base == TimeBase::get ? "GET" : "GMT";
}
std::string body_name(astro::Body body) {
    return body == astro::Body::moon ? "MOON" : "EARTH";
}
std::string horizon_flag(geometry::Horizon h) {
    return h == geometry::Horizon::far ? "F" : "N";
}

double to_deg(double rad) {
    return rad * constants::rad_to_deg;
}
double from_deg(double deg) {
    return deg * constants::deg_to_rad;
}

// What the reader accepts of a few converted values (checked on the value read back).
bool trunnion_deg_ok(double deg) {
    return deg >= 0.0 && deg < 90.0 && deg * constants::deg_to_rad < constants::pi / 2.0;
}
bool angle_deg_ok(double deg) {
    return std::fabs(deg) <= 360.0;
}

void write_header(const Deck& deck, std::string& out) {
    if (!deck.title.empty()) CardBuilder("TITLE").text_rest(deck.title).write(out);
    char date[32];
    std::snprintf(date, sizeof date, "%04d-%02d-%02d", deck.date_zero.year, deck.date_zero.month,
                  deck.date_zero.day);
    CardBuilder("DATE").token(date).write(out);
    if (deck.liftoff) CardBuilder("LIFTOFF").time(*deck.liftoff, "liftoff GMT").write(out);
    CardBuilder("TIMES").token(time_base(deck.times)).write(out);
    if (deck.brcs_year) CardBuilder("BRCS").number(*deck.brcs_year, "BRCS year").write(out);
    CardBuilder("ERADIUS").number(deck.earth_radius_unit_km, "earth-radius unit").write(out);
    CardBuilder("UT1UTC")
        .number(deck.dut1_s, "UT1 - UTC", [](double s) { return std::fabs(s) < 1.0; })
        .write(out);
    if (deck.ephemeris_path) CardBuilder("EPHEMERIS").text_rest(*deck.ephemeris_path).write(out);
    if (deck.trajectory_path) CardBuilder("TRAJECTORY").text_rest(*deck.trajectory_path).write(out);
    if (deck.shaft_offset_rad == constants::optics_shaft_offset_note_rad) {
        CardBuilder("OPTICS").token("NOTE").write(out);
    } else if (deck.shaft_offset_rad == constants::optics_shaft_offset_flight_rad) {
        CardBuilder("OPTICS").token("FLIGHT").write(out);
    } else {
        CardBuilder("OPTICS")
            .converted(deck.shaft_offset_rad, to_deg(deck.shaft_offset_rad), from_deg, "shaft-axis offset",
                       [](double d) { return d > 0.0 && d < 90.0; })
            .write(out);
    }
}

void write_vector(const Deck& deck, std::string& out) {
    const VectorCards& v = deck.vector;
    if (v.given) CardBuilder("VECTOR").time(v.epoch, "epoch").token(body_name(v.body)).write(out);
    if (v.state_given) {
        CardBuilder("POSITION")
            .number(v.r_er.x(), "x")
            .number(v.r_er.y(), "y")
            .number(v.r_er.z(), "z")
            .write(out);
        CardBuilder("VELOCITY")
            .number(v.v_er_per_hr.x(), "vx")
            .number(v.v_er_per_hr.y(), "vy")
            .number(v.v_er_per_hr.z(), "vz")
            .write(out);
    }
    if (deck.refsmmat) {
        for (int row = 0; row < 3; ++row) {
            CardBuilder card("REFSMMAT");
            card.integer(row + 1);
            for (int col = 0; col < 3; ++col) card.number((*deck.refsmmat)(row, col), "element");
            card.write(out);
        }
    }
    if (deck.vector_covariance) {
        const Eigen::Matrix<double, 6, 6>& c = *deck.vector_covariance;
        const Eigen::Matrix<double, 6, 6> diagonal = c.diagonal().asDiagonal();
        if (c == diagonal) {  // VECSIGMA: the sigmas
            CardBuilder card("VECSIGMA");
            const bool velocity = c.diagonal().tail<3>().any();
            for (int k = 0; k < (velocity ? 6 : 3); ++k) card.number(std::sqrt(c(k, k)), "sigma");
            card.write(out);
        } else {
            for (int row = 0; row < 6; ++row) {
                CardBuilder card("VECCOV");
                card.integer(row + 1);
                for (int col = 0; col < 6; ++col) card.number(c(row, col), "element");
                card.write(out);
            }
        }
    }
}

void write_star(const StarCard& card, std::string& out) {
    const astro::Star& s = card.star;
    if (s.u_brcs) {
        CardBuilder("STARVEC")
            .token(s.name)
            .number(s.u_brcs->x(), "x")
            .number(s.u_brcs->y(), "y")
            .number(s.u_brcs->z(), "z")
            .write(out);
        return;
    }
    CardBuilder star("STAR");
    star.token(s.name)
        .converted(s.ra_rad, to_deg(s.ra_rad), from_deg, "right ascension",
                   [](double d) { return d >= 0.0 && d < 360.0; })
        .converted(s.dec_rad, to_deg(s.dec_rad), from_deg, "declination",
                   [](double d) { return std::fabs(d) <= 90.0; });
    if (s.pm_ra_rad_per_year != 0.0 || s.pm_dec_rad_per_year != 0.0 || s.parallax_arcsec != 0.0) {
        // As the reader: mu_alpha* = dRA/dt cos(dec) in mas per year on the card.
        const double cos_dec = std::cos(s.dec_rad);
        star.converted(
                s.pm_ra_rad_per_year, s.pm_ra_rad_per_year * cos_dec / mas_to_rad,
                [cos_dec](double a) { return a == 0.0 ? 0.0 : a * mas_to_rad / cos_dec; },
                "proper motion in RA")
            .converted(
                s.pm_dec_rad_per_year, s.pm_dec_rad_per_year / mas_to_rad,
                [](double d) { return d * mas_to_rad; }, "proper motion in Dec")
            .converted(
                s.parallax_arcsec, s.parallax_arcsec * 1e3, [](double p) { return p / 1e3; }, "parallax",
                [](double p) { return p >= 0.0; });
    }
    star.write(out);
}

void write_mark(const Mark& m, std::string& out) {
    if (m.counts) {
        const MarkCounts& c = *m.counts;
        CardBuilder card("MARK");
        card.time(m.time, "time").token(m.star).token(horizon_flag(m.horizon)).integer(c.trunnion);
        card.number(m.weight, "weight K").priority(weight_priority);
        const int given = int{c.shaft.has_value()} + int{c.inner.has_value()} + int{c.middle.has_value()} +
                          int{c.outer.has_value()};
        if (given == 4) {
            card.integer(*c.shaft).integer(*c.inner).integer(*c.middle).integer(*c.outer);
        } else if (given != 0) {
            cannot_write("the MARK card of card " + std::to_string(m.card) +
                         " has some but not all of the shaft and gimbal counts");
        }
        card.write(out);
        return;
    }
    CardBuilder card("OBS");
    card.time(m.time, "time").token(m.star).token(horizon_flag(m.horizon));
    const auto angle = [&](double rad, const char* what, bool (*valid)(double)) {
        card.converted(rad, to_deg(rad), from_deg, what, valid);
    };
    angle(m.trunnion_rad, "trunnion angle", trunnion_deg_ok);
    card.priority(trunnion_priority);
    card.number(m.weight, "weight K").priority(weight_priority);
    if (m.optics) {
        angle(m.optics->shaft_rad, "shaft angle", angle_deg_ok);
        angle(m.optics->gimbals.inner_rad, "inner gimbal angle", angle_deg_ok);
        angle(m.optics->gimbals.middle_rad, "middle gimbal angle", angle_deg_ok);
        angle(m.optics->gimbals.outer_rad, "outer gimbal angle", angle_deg_ok);
    }
    card.write(out);
}

// The cards written so far (a running count of the text's lines).
class LineCount {
public:
    int after(const std::string& out) {
        lines_ += static_cast<int>(std::count(out.begin() + static_cast<long>(counted_), out.end(), '\n'));
        counted_ = out.size();
        return lines_;
    }

private:
    std::size_t counted_ = 0;
    int lines_ = 0;
};

void write_batch(const Batch& b, std::string& out, LineCount& lines, std::vector<int>& mark_cards) {
    CardBuilder("BATCH").token(b.name).write(out);
    CardBuilder("BODY").token(body_name(b.body)).write(out);
    const EllipsoidSpec& e = b.ellipsoid;
    if (e.name == "FISCHER" || e.name == "WGS84") {
        CardBuilder("ELLIPSOID").token(e.name).write(out);
    } else if (e.name == "SPHERE") {
        CardBuilder("ELLIPSOID").token("SPHERE").number(e.a_km, "radius").write(out);
    } else if (!e.name.empty()) {
        CardBuilder("ELLIPSOID").number(e.a_km, "a").number(e.b_km, "b").number(e.c_km, "c").write(out);
    }
    const AprioriCard& a = b.apriori;
    if (a.from_previous) {
        CardBuilder card("APRIORI");
        card.token("PREVIOUS");
        if (a.previous_method != 0) card.integer(a.previous_method);
        card.write(out);
    } else {
        CardBuilder("APRIORI")
            .number(a.h_km, "h0")
            .number(a.bias_mrad, "bT0")
            .number(a.sigma_h_km, "sigma h")
            .number(a.sigma_bias_mrad, "sigma bT")
            .number(a.rho, "rho", [](double r) { return std::fabs(r) < 1.0; })
            .write(out);
    }
    CardBuilder("SIGMA").number(b.trunnion_sigma_mrad, "trunnion sigma SC").write(out);
    CardBuilder("ITERATIONS").integer(b.iterations).write(out);
    CardBuilder("METHOD")
        .token(b.methods == MethodSelection::trunnion        ? "1"
               : b.methods == MethodSelection::line_of_sight ? "2"
                                                             : "BOTH")
        .write(out);
    if (b.max_observations != default_max_observations || b.max_span_hours != default_max_span_hours) {
        CardBuilder("LIMITS").integer(b.max_observations).number(b.max_span_hours, "maximum span").write(out);
    }
    if (b.edit_k) CardBuilder("EDIT").number(*b.edit_k, "editing threshold k").write(out);
    if (!b.solve.is_default()) {
        CardBuilder solve("SOLVE");
        if (b.solve.h) solve.token("H");
        if (b.solve.bias) solve.token("BIAS");
        if (b.solve.vector) solve.token("VECTOR");
        if (b.vector_at) solve.token("AT").time(*b.vector_at, "report epoch");
        solve.write(out);
    }
    if (b.onboard) {
        CardBuilder("ONBOARD")
            .number(b.onboard->h_km, "loaded horizon altitude")
            .converted(
                b.onboard->w_position_km, b.onboard->w_position_km * 1000.0,
                [](double m) { return m / 1000.0; }, "W position sigma")
            .converted(
                b.onboard->w_velocity_km_s, b.onboard->w_velocity_km_s * 1000.0,
                [](double m) { return m / 1000.0; }, "W velocity sigma")
            .write(out);
    }
    for (const auto& m : b.marks) {
        write_mark(m, out);
        mark_cards.push_back(lines.after(out));  // the mark's card is the last one written
    }
}

}  // namespace

WrittenDeck write_deck_cards(const Deck& deck) {
    WrittenDeck written;
    std::string& out = written.text;
    LineCount lines;
    write_header(deck, out);
    write_vector(deck, out);
    for (const auto& s : deck.stars) write_star(s, out);
    for (const auto& b : deck.batches) {
        written.mark_cards.emplace_back();
        write_batch(b, out, lines, written.mark_cards.back());
    }
    out += "END\n";  // closes the deck: a reader tells a whole deck from a truncated one
    return written;
}

std::string write_deck(const Deck& deck) {
    return write_deck_cards(deck).text;
}

}  // namespace starhorizon::deck
