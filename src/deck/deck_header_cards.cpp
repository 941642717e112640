// The deck reader's deck cards (TITLE ... STARVEC, before the first BATCH card), and the end of
// the header: the liftoff and vector times to TT, the REFSMMAT and the vector covariance checked
// as a whole (the vector itself is a check of meaning, deck_checks.hpp).

#include <cmath>

#include <Eigen/Eigenvalues>

#include "deck/deck_reader.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon::deck::detail {

// ---------------------------------------------------------------------------------------------
// Deck cards

void DeckReader::title(const CardFields& card, FieldReader&) {
    deck_.title = std::string(card.rest);
}

void DeckReader::date(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "DATE yyyy-mm-dd")) return;
    std::string why;
    const auto date = values::parse_date(f.raw(1), why);
    if (!f.require(date.has_value(), 1, "date of time zero", why)) return;
    deck_.date_zero = *date;
    date_ok_ = true;
}

void DeckReader::liftoff(const CardFields& card, FieldReader& f) {
    liftoff_card_ = card.number;
    if (!f.expect_count({1}, "LIFTOFF hhh:mm:ss.sss, GMT from time zero")) return;
    const auto clock = f.time(1, "liftoff GMT");
    if (!clock) return;
    if (!f.require(!clock->negative, 1, "liftoff GMT",
                   "is negative: the liftoff GMT counts from 0h GMT of the DATE card")) {
        return;
    }
    liftoff_clock_ = clock;
}

void DeckReader::times(const CardFields& card, FieldReader& f) {
    times_card_ = card.number;
    times_ok_ = false;
    if (!f.expect_count({1}, "TIMES GMT|GET")) return;
    const auto base = f.word(1, "time base", {"GMT", "GET"});
    if (!base) return;
    deck_.times = *base == "GET" ? TimeBase::get : TimeBase::gmt;
    times_ok_ = true;
}

void DeckReader::brcs(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "BRCS year")) return;
    const auto year = f.number(1, "BRCS year");
    if (year && f.check(1, "BRCS year", values::brcs_year(*year))) {
        deck_.brcs_year = year;
    }
}

void DeckReader::eradius(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "ERADIUS km")) return;
    const auto km = f.number(1, "earth-radius unit");
    eradius_ok_ = false;
    if (km && f.check(1, "earth-radius unit", values::earth_radius_unit_km(*km))) {
        deck_.earth_radius_unit_km = *km;
        eradius_ok_ = true;
    }
}

void DeckReader::ut1utc(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "UT1UTC seconds")) return;
    const auto s = f.number(1, "UT1 - UTC");
    if (s && f.check(1, "UT1 - UTC", values::ut1_utc_s(*s))) deck_.dut1_s = *s;
}

void DeckReader::ephemeris(const CardFields& card, FieldReader& f) {
    deck_.ephemeris_card = card.number;
    if (card.rest.empty()) {
        f.card_error("no file name (EPHEMERIS path)");
        return;
    }
    deck_.ephemeris_path = resolved_path(folder_, card.rest);
}

void DeckReader::trajectory(const CardFields& card, FieldReader& f) {
    deck_.trajectory_card = card.number;
    if (card.rest.empty()) {
        f.card_error("no file name (TRAJECTORY path, a CCSDS OEM or an SPK)");
        return;
    }
    deck_.trajectory_path = resolved_path(folder_, card.rest);
}

void DeckReader::optics(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "OPTICS NOTE|FLIGHT|degrees")) return;
    const std::string word = text::upper(f.raw(1));
    if (word == "NOTE") {
        deck_.shaft_offset_rad = constants::optics_shaft_offset_note_rad;
        return;
    }
    if (word == "FLIGHT") {
        deck_.shaft_offset_rad = constants::optics_shaft_offset_flight_rad;
        return;
    }
    double deg = 0.0;
    switch (text::parse_double(f.raw(1), deg)) {
        case text::NumberStatus::ok:
            break;
        case text::NumberStatus::not_finite:
            f.error(1, "shaft-axis offset", "is not a finite number");
            return;
        default:
            f.error(1, "shaft-axis offset", "is not NOTE, FLIGHT or an angle in degrees");
            return;
    }
    if (f.check(1, "shaft-axis offset", values::shaft_offset_deg(deg))) {
        deck_.shaft_offset_rad = deg * constants::deg_to_rad;
    }
}

void DeckReader::vector(const CardFields& card, FieldReader& f) {
    vector_card_ = card.number;
    deck_.vector.card = card.number;
    if (!f.expect_count({2}, "VECTOR time EARTH|MOON")) return;
    vector_clock_ = f.time(1, "epoch");
    if (const auto body = f.word(2, "central body", {"EARTH", "MOON"})) {
        deck_.vector.body = *body == "MOON" ? astro::Body::moon : astro::Body::earth;
        vector_read_ = true;
    }
}

std::optional<Eigen::Vector3d> DeckReader::vector3(FieldReader& f, int first, const char* const names[3]) {
    Eigen::Vector3d v;
    bool ok = true;
    for (int i = 0; i < 3; ++i) {
        const auto x = f.number(first + i, names[i]);
        ok = ok && x.has_value();
        if (x) v[i] = *x;
    }
    return ok ? std::optional<Eigen::Vector3d>(v) : std::nullopt;
}

void DeckReader::position(const CardFields& card, FieldReader& f) {
    position_card_ = card.number;
    if (!f.expect_count({3}, "POSITION x y z, e.r., BRCS")) return;
    static const char* const names[3] = {"position x", "position y", "position z"};
    if (const auto r = vector3(f, 1, names)) {
        deck_.vector.r_er = *r;
        position_ok_ = true;
    }
}

void DeckReader::velocity(const CardFields& card, FieldReader& f) {
    velocity_card_ = card.number;
    if (!f.expect_count({3}, "VELOCITY vx vy vz, e.r./hour, BRCS")) return;
    static const char* const names[3] = {"velocity x", "velocity y", "velocity z"};
    if (const auto v = vector3(f, 1, names)) {
        deck_.vector.v_er_per_hr = *v;
        velocity_ok_ = true;
    }
}

void DeckReader::refsmmat(const CardFields& card, FieldReader& f) {
    refsmmat_cards_.push_back(card.number);
    refsmmat_bad_ = true;
    if (!f.expect_count({4}, "REFSMMAT row a b c")) return;
    const auto row = f.integer(1, "row");
    if (!row) return;
    if (!f.require(*row >= 1 && *row <= 3, 1, "row", "is not a row number 1, 2 or 3")) return;
    const auto [it, added] = refsmmat_rows_.emplace(*row, RefsmmatRow{card.number, std::nullopt});
    if (!added) {
        f.error(1, "row",
                "is given twice: row " + std::to_string(*row) + " is on card " +
                    std::to_string(it->second.card) + " too");
        return;
    }
    static const char* const names[3] = {"element 1", "element 2", "element 3"};
    it->second.row = vector3(f, 2, names);
    refsmmat_bad_ = !it->second.row.has_value();
}

void DeckReader::vecsigma(const CardFields& card, FieldReader& f) {
    vecsigma_card_ = card.number;
    if (!f.expect_count({3, 6}, "VECSIGMA sx sy sz [svx svy svz] (km, km/s)")) return;
    static const char* const names[6] = {"sigma x", "sigma y", "sigma z", "sigma vx", "sigma vy", "sigma vz"};
    Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
    bool ok = true;
    for (int k = 1; k <= static_cast<int>(f.count()); ++k) {
        const auto s = f.number(k, names[k - 1]);
        if (s && f.check(k, names[k - 1],
                         k <= 3 ? values::position_sigma_km(*s) : values::velocity_sigma_km_s(*s))) {
            cov(k - 1, k - 1) = *s * *s;
        } else {
            ok = false;
        }
    }
    if (ok) {
        deck_.vector_covariance = cov;
        deck_.vector_covariance_source = "card " + std::to_string(card.number) + " (VECSIGMA)";
    }
}

void DeckReader::veccov(const CardFields& card, FieldReader& f) {
    veccov_cards_.push_back(card.number);
    veccov_bad_ = true;
    if (!f.expect_count({7}, "VECCOV row c1 c2 c3 c4 c5 c6 (km^2, km^2/s, km^2/s^2)")) return;
    const auto row = f.integer(1, "row");
    if (!row) return;
    if (!f.require(*row >= 1 && *row <= 6, 1, "row", "is not a row number 1-6")) return;
    const auto [it, added] = veccov_rows_.emplace(*row, CovarianceRow{card.number, std::nullopt});
    if (!added) {
        f.error(1, "row",
                "is given twice: row " + std::to_string(*row) + " is on card " +
                    std::to_string(it->second.card) + " too");
        return;
    }
    static const char* const names[6] = {"element 1", "element 2", "element 3",
                                         "element 4", "element 5", "element 6"};
    Eigen::Matrix<double, 6, 1> values;
    for (int k = 0; k < 6; ++k) {
        const auto v = f.number(k + 2, names[k]);
        if (!v) return;
        values(k) = *v;
    }
    it->second.row = values;
    veccov_bad_ = false;
}

void DeckReader::finish_vector_covariance() {
    if (vecsigma_card_ > 0 && !veccov_cards_.empty()) {
        problems_.card(veccov_cards_.front(), "VECCOV",
                       "the vector covariance is given twice: VECSIGMA on card " +
                           std::to_string(vecsigma_card_) + " and VECCOV; give one");
        return;
    }
    if (veccov_cards_.empty()) return;
    for (const auto& [row, r] : veccov_rows_) {
        if (!r.row) return;  // reported
    }
    if (veccov_bad_ || veccov_rows_.size() < 6) {
        if (!veccov_bad_) {
            problems_.card(
                veccov_cards_.front(), "VECCOV",
                "VECCOV has " + std::to_string(veccov_rows_.size()) + " of its 6 rows: give all six");
        }
        return;
    }
    Eigen::Matrix<double, 6, 6> m;
    for (long row = 1; row <= 6; ++row) m.row(row - 1) = veccov_rows_.at(row).row->transpose();
    if (const std::string why = values::vector_covariance(m); !why.empty()) {
        problems_.card(veccov_cards_.back(), "VECCOV",
                       "the covariance of cards " + list_cards(veccov_cards_) + " " + why);
        return;
    }
    deck_.vector_covariance = m;
    deck_.vector_covariance_source = "cards " + list_cards(veccov_cards_) + " (VECCOV)";
}

bool DeckReader::user_star_name(FieldReader& f, const std::string& name, int card) {
    if (!f.check(1, "star name", values::user_star_name(name, catalog_))) return false;
    const auto [it, added] = user_star_cards_.emplace(text::lower(name), card);
    if (!added) {
        f.error(1, "star name", "is the name of the star of card " + std::to_string(it->second) + " too");
        return false;
    }
    return true;
}

void DeckReader::add_user_star(const CardFields& card, astro::Star star) {
    const std::string key = text::lower(star.name);
    try {
        lookup_.add(star);
    } catch (const Error& e) {
        problems_.card(card.number, card.keyword, e.what());
        failed_user_stars_.insert(key);
        return;
    }
    deck_.stars.push_back({card.number, std::move(star)});
}

void DeckReader::star(const CardFields& card, FieldReader& f) {
    if (!f.expect_count({3, 6},
                        "STAR name ra_deg dec_deg [pmra_cosdec_mas_per_yr pmdec_mas_per_yr parallax_mas]")) {
        return;
    }
    astro::Star star;
    star.name = std::string(f.raw(1));
    const std::string key = text::lower(star.name);
    bool ok = user_star_name(f, star.name, card.number);
    const auto ra = f.number(2, "right ascension");
    const auto dec = f.number(3, "declination");
    const bool ra_ok = ra && f.check(2, "right ascension", values::right_ascension_deg(*ra));
    const bool dec_ok = dec && f.check(3, "declination", values::declination_deg(*dec));
    ok = ok && ra_ok && dec_ok;
    double pmra = 0.0, pmdec = 0.0, parallax = 0.0;
    if (f.count() == 6) {
        const auto a = f.number(4, "proper motion in RA");
        const auto d = f.number(5, "proper motion in Dec");
        const auto p = f.number(6, "parallax");
        const bool a_ok = a && f.check(4, "proper motion in RA", values::proper_motion_mas_per_yr(*a)) &&
                          f.require(!(dec_ok && std::fabs(*dec) == 90.0 && *a != 0.0), 4,
                                    "proper motion in RA", "must be 0 at a pole (dRA/dt is undefined there)");
        const bool d_ok = d && f.check(5, "proper motion in Dec", values::proper_motion_mas_per_yr(*d));
        const bool p_ok = p && f.check(6, "parallax", values::parallax_mas(*p));
        ok = ok && a_ok && d_ok && p_ok;
        if (ok) pmra = *a, pmdec = *d, parallax = *p;
    }
    if (!ok) {
        failed_user_stars_.insert(key);
        return;
    }
    // As the catalog file: Hipparcos' mu_alpha* = dRA/dt cos(dec) on the card, ERFA's dRA/dt kept.
    star.ra_rad = *ra * constants::deg_to_rad;
    star.dec_rad = *dec * constants::deg_to_rad;
    star.pm_ra_rad_per_year = pmra == 0.0 ? 0.0 : pmra * constants::mas_to_rad / std::cos(star.dec_rad);
    star.pm_dec_rad_per_year = pmdec * constants::mas_to_rad;
    star.parallax_arcsec = parallax / 1e3;
    add_user_star(card, std::move(star));
}

void DeckReader::starvec(const CardFields& card, FieldReader& f) {
    if (!f.expect_count({4}, "STARVEC name x y z, BRCS unit vector")) return;
    astro::Star star;
    star.name = std::string(f.raw(1));
    const std::string key = text::lower(star.name);
    bool ok = user_star_name(f, star.name, card.number);
    static const char* const names[3] = {"x", "y", "z"};
    const auto u = vector3(f, 2, names);
    if (u) {
        if (const std::string why = values::star_unit_vector(*u); !why.empty()) {
            f.card_error("the vector " + why);
            ok = false;
        }
    }
    if (!ok || !u) {
        failed_user_stars_.insert(key);
        return;
    }
    star.u_brcs = *u;
    add_user_star(card, std::move(star));
}

// ---------------------------------------------------------------------------------------------
// The end of the header: times to TT, the REFSMMAT

std::optional<CardTime> DeckReader::card_time(FieldReader& f, int k, std::string_view name,
                                              const ClockReading& clock) {
    if (!times_ok_) return std::nullopt;
    CardTime t;
    t.clock_s = clock.clock_s;
    t.base = deck_.times;
    if (deck_.times == TimeBase::gmt) {
        if (!f.require(!clock.negative, k, name, "is negative: only GET times (TIMES GET) may be")) {
            return std::nullopt;
        }
        if (!date_ok_) return std::nullopt;
        try {
            t.tt_s = astro::tt_from_gmt_clock(deck_.date_zero, clock.clock_s);
        } catch (const Error& e) {
            f.error(k, name, std::string("cannot be converted to TT: ") + e.what());
            return std::nullopt;
        }
        return t;
    }
    if (!liftoff_tt_s_) return std::nullopt;
    t.tt_s = astro::tt_from_get(*liftoff_tt_s_, clock.clock_s);
    return t;
}

void DeckReader::finish_header() {
    header_done_ = true;
    if (liftoff_clock_ && date_ok_) {
        try {
            const double tt = astro::tt_from_gmt_clock(deck_.date_zero, liftoff_clock_->clock_s);
            deck_.liftoff = CardTime{liftoff_clock_->clock_s, TimeBase::gmt, tt};
            liftoff_tt_s_ = tt;
        } catch (const Error& e) {
            problems_.field(liftoff_card_, 1, "liftoff GMT",
                            std::string("cannot be converted to TT: ") + e.what());
        }
    }
    if (vector_clock_ && vector_card_ > 0) {
        // The VECTOR card's own fields again, for the time's messages.
        const CardFields card = detail::split_card(vector_card_, deck_.cards.at(vector_card_ - 1).text);
        FieldReader f(card, problems_);
        if (const auto t = card_time(f, 1, "epoch", *vector_clock_)) deck_.vector.epoch = *t;
    }
    finish_refsmmat();
    finish_vector_covariance();
}

void DeckReader::finish_refsmmat() {
    if (refsmmat_cards_.empty() || refsmmat_bad_) return;
    if (refsmmat_rows_.size() < 3) {
        std::vector<std::string> missing;
        for (long row = 1; row <= 3; ++row) {
            if (refsmmat_rows_.count(row) == 0) missing.push_back(std::to_string(row));
        }
        const std::string rows = missing.size() == 1 ? "row " + missing[0] + " is"
                                                     : "rows " + missing[0] + " and " + missing[1] + " are";
        problems_.card(refsmmat_cards_.front(), "REFSMMAT",
                       "REFSMMAT " + rows + " missing: give all three rows or none");
        return;
    }
    for (const auto& [row, r] : refsmmat_rows_) {
        if (!r.row) return;  // reported
    }
    Eigen::Matrix3d m;
    for (long row = 1; row <= 3; ++row) m.row(row - 1) = refsmmat_rows_.at(row).row->transpose();
    if (const std::string why = values::refsmmat(m); !why.empty()) {
        problems_.card(refsmmat_cards_.back(), "REFSMMAT",
                       "the matrix of cards " + list_cards(refsmmat_cards_) + " " + why);
        return;
    }
    deck_.refsmmat = m;
}

}  // namespace starhorizon::deck::detail
