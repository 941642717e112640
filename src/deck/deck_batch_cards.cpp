// The deck reader's batch cards (BATCH ... LIMITS, EDIT) and the marks (OBS, MARK).

#include <cmath>

#include "deck/deck_reader.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "util/text.hpp"

namespace starhorizon::deck::detail {

// ---------------------------------------------------------------------------------------------
// Batch cards

void DeckReader::batch(const CardFields& card, FieldReader& f) {
    if (!header_done_) finish_header();
    if (in_batch()) finish_batch();
    deck_.batches.emplace_back();
    batch_states_.emplace_back();
    Batch& b = deck_.batches.back();
    BatchState& state = batch_states_.back();
    b.card = card.number;
    if (!f.expect_count({1}, "BATCH name")) return;
    b.name = std::string(f.raw(1));
    if (!f.check(1, "batch name", values::name(b.name))) return;
    const auto [it, added] = batch_names_.emplace(text::lower(b.name), card.number);
    if (!added) {
        f.error(1, "batch name", "is the name of the batch of card " + std::to_string(it->second) + " too");
        return;
    }
    state.name_ok = true;
}

void DeckReader::body(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "BODY EARTH|MOON")) return;
    if (const auto body = f.word(1, "horizon body", {"EARTH", "MOON"})) {
        deck_.batches.back().body = *body == "MOON" ? astro::Body::moon : astro::Body::earth;
        batch_states_.back().body_ok = true;
    }
}

void DeckReader::ellipsoid(const CardFields&, FieldReader& f) {
    constexpr std::string_view usage = "ELLIPSOID FISCHER | WGS84 | SPHERE r_km | a_km b_km c_km";
    if (f.count() == 0) {
        f.expect_count({1, 2, 3}, usage);
        return;
    }
    EllipsoidSpec& e = deck_.batches.back().ellipsoid;
    BatchState& state = batch_states_.back();
    const std::string word = text::upper(f.raw(1));
    if (const auto named = named_ellipsoid(word)) {
        if (!f.expect_count({1}, usage)) return;
        e = *named;
        state.ellipsoid_word = word;
        return;
    }
    const bool sphere = word == "SPHERE";
    double first_axis = 0.0;
    if (!sphere && text::parse_double(f.raw(1), first_axis) == text::NumberStatus::not_a_number) {
        f.error(1, "ellipsoid", "is not FISCHER, WGS84, SPHERE or a semi-axis a in km");
        return;
    }
    if (!f.expect_count({sphere ? std::size_t{2} : std::size_t{3}}, usage)) return;
    const int first = sphere ? 2 : 1;
    static const char* const names[3] = {"semi-axis a", "semi-axis b", "semi-axis c"};
    double axes[3] = {0.0, 0.0, 0.0};
    bool ok = true;
    const int last = sphere ? 2 : 3;
    for (int k = first; k <= last; ++k) {
        const char* name = sphere ? "radius" : names[k - 1];
        const auto km = f.number(k, name);
        ok = km && f.check(k, name, values::semi_axis_km(*km)) && ok;
        if (km) axes[k - first] = *km;
    }
    if (!ok) return;
    e = sphere ? EllipsoidSpec{"SPHERE", axes[0], axes[0], axes[0]}
               : EllipsoidSpec{"CUSTOM", axes[0], axes[1], axes[2]};
    state.ellipsoid_word = e.name;
}

void DeckReader::apriori(const CardFields&, FieldReader& f) {
    constexpr std::string_view usage =
        "APRIORI h0_km bT0_mrad sigma_h_km sigma_bT_mrad rho | APRIORI PREVIOUS [1|2]";
    AprioriCard& a = deck_.batches.back().apriori;
    if (f.count() > 0 && text::upper(f.raw(1)) == "PREVIOUS") {
        if (!f.expect_count({1, 2}, usage)) return;
        a.from_previous = true;
        if (f.count() == 2) {
            const auto m = f.integer(2, "previous method");
            if (m && f.require(*m == 1 || *m == 2, 2, "previous method", "is not 1 or 2")) {
                a.previous_method = static_cast<int>(*m);
            }
        }
        return;
    }
    if (!f.expect_count({5}, usage)) return;
    const auto h = f.number(1, "a priori h0");
    const auto b = f.number(2, "a priori bias bT0");
    const auto sh = f.number(3, "sigma h");
    const auto sb = f.number(4, "sigma bT");
    const auto rho = f.number(5, "correlation rho");
    const bool h_ok = h && f.check(1, "a priori h0", values::apriori_h_km(*h));
    const bool b_ok = b && f.check(2, "a priori bias bT0", values::apriori_bias_mrad(*b));
    const bool sh_ok = sh && f.check(3, "sigma h", values::sigma_h_km(*sh));
    const bool sb_ok = sb && f.check(4, "sigma bT", values::sigma_bias_mrad(*sb));
    bool rho_ok = rho && f.check(5, "correlation rho", values::rho(*rho));
    if (rho_ok && sh_ok && sb_ok)
        rho_ok = f.check(5, "correlation rho", values::rho_with_sigmas(*rho, *sh, *sb));
    if (!(h_ok && b_ok && sh_ok && sb_ok && rho_ok)) return;
    a.h_km = *h;
    a.bias_mrad = *b;
    a.sigma_h_km = *sh;
    a.sigma_bias_mrad = *sb;
    a.rho = *rho;
}

void DeckReader::sigma(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "SIGMA sc_mrad")) return;
    const auto sc = f.number(1, "trunnion sigma SC");
    if (sc && f.check(1, "trunnion sigma SC", values::sigma_sc_mrad(*sc))) {
        deck_.batches.back().trunnion_sigma_mrad = *sc;
    }
}

void DeckReader::iterations(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "ITERATIONS n")) return;
    const auto n = f.integer(1, "iterations");
    if (n && f.check(1, "iterations", values::iterations(static_cast<double>(*n)))) {
        deck_.batches.back().iterations = static_cast<int>(*n);
    }
}

void DeckReader::method(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "METHOD 1|2|BOTH")) return;
    const auto m = f.word(1, "method", {"1", "2", "BOTH"});
    if (!m) return;
    deck_.batches.back().methods = *m == "1"   ? MethodSelection::trunnion
                                   : *m == "2" ? MethodSelection::line_of_sight
                                               : MethodSelection::both;
    batch_states_.back().method_ok = true;
}

void DeckReader::limits(const CardFields&, FieldReader& f) {
    BatchState& state = batch_states_.back();
    state.limits_ok = false;
    if (!f.expect_count({2}, "LIMITS max_observations max_span_hours")) return;
    const auto n = f.integer(1, "maximum observations");
    const auto hours = f.number(2, "maximum span");
    const bool n_ok =
        n && f.check(1, "maximum observations", values::max_observations(static_cast<double>(*n)));
    const bool h_ok = hours && f.check(2, "maximum span", values::max_span_hours(*hours));
    if (!(n_ok && h_ok)) return;
    deck_.batches.back().max_observations = static_cast<int>(*n);
    deck_.batches.back().max_span_hours = *hours;
    state.limits_ok = true;
}

void DeckReader::edit(const CardFields&, FieldReader& f) {
    if (!f.expect_count({1}, "EDIT k")) return;
    const auto k = f.number(1, "editing threshold k");
    if (k && f.check(1, "editing threshold k", values::edit_k(*k))) {
        deck_.batches.back().edit_k = k;
    }
}

void DeckReader::solve(const CardFields& card, FieldReader& f) {
    static constexpr std::string_view usage = "SOLVE p [p [p]] [AT time], p one of H, BIAS, VECTOR";
    // The parameters, then optionally AT and a time.
    std::size_t named = f.count();
    for (std::size_t k = 0; k < f.count(); ++k) {
        if (text::upper(f.raw(static_cast<int>(k + 1))) == "AT") named = k;
    }
    const bool at = named < f.count();
    if (!at && !f.expect_count({1, 2, 3}, usage)) return;
    if (at && !f.require(
                  named >= 1 && named <= 3 && f.count() == named + 2, static_cast<int>(named) + 1, "AT",
                  "must follow 1 to 3 parameters and be followed by one time (" + std::string(usage) + ")")) {
        return;
    }
    Batch& b = deck_.batches.back();
    SolveSet set{false, false, false};
    bool ok = true;
    for (int k = 1; k <= static_cast<int>(named); ++k) {
        const auto p = f.word(k, "solved parameter", {"H", "BIAS", "VECTOR"});
        if (!p) {
            ok = false;
            continue;
        }
        bool& flag = *p == "H" ? set.h : *p == "BIAS" ? set.bias : set.vector;
        if (flag) {
            f.error(k, "solved parameter", "is named twice");
            ok = false;
        }
        flag = true;
    }
    std::optional<CardTime> report_epoch;
    if (at) {
        const int k = static_cast<int>(named) + 2;
        ok = f.require(set.vector, k - 1, "AT",
                       "reports a solved vector at another epoch, but the card does not solve for VECTOR") &&
             ok;
        if (const auto clock = f.time(k, "report epoch"))
            report_epoch = card_time(f, k, "report epoch", *clock);
        ok = ok && report_epoch.has_value();
    }
    // A card with an error sets nothing (its checks of meaning would name a card not read).
    if (!ok) return;
    // Whether the vector's covariance allows SOLVE ... VECTOR is a check of meaning (deck_checks).
    b.vector_at = report_epoch;
    b.solve = set;
    b.solve_card = card.number;
    batch_states_.back().solve_given = true;
}

void DeckReader::onboard(const CardFields& card, FieldReader& f) {
    if (!f.expect_count({1, 3}, "ONBOARD h_km [w_position_m w_velocity_m_s]")) return;
    OnboardCard o;
    o.card = card.number;
    bool ok = true;
    if (const auto h = f.number(1, "loaded horizon altitude");
        h && f.check(1, "loaded horizon altitude", values::onboard_altitude_km(*h))) {
        o.h_km = *h;
    } else {
        ok = false;
    }
    if (f.count() == 3) {
        const auto wr = f.number(2, "W position sigma");
        const auto wv = f.number(3, "W velocity sigma");
        if (wr && f.check(2, "W position sigma", values::onboard_w_sigma(*wr))) {
            o.w_position_km = *wr / 1000.0;
        } else {
            ok = false;
        }
        if (wv && f.check(3, "W velocity sigma", values::onboard_w_sigma(*wv))) {
            o.w_velocity_km_s = *wv / 1000.0;
        } else {
            ok = false;
        }
    }
    if (ok) deck_.batches.back().onboard = o;
}

void DeckReader::mark(const CardFields& card, FieldReader& f, bool machine) {
    Batch& b = deck_.batches.back();
    Mark m;
    m.card = card.number;
    MarkState state;
    state.machine = machine;
    const std::string_view usage =
        machine
            ? "MARK time star N|F trunnion_counts K [shaft_counts inner_counts middle_counts outer_counts]"
            : "OBS time star N|F trunnion_deg K [shaft_deg inner_deg middle_deg outer_deg]";
    state.fields_ok = f.expect_count({5, 9}, usage);
    if (state.fields_ok) {
        state.optics_given = f.count() == 9;
        if (const auto clock = f.time(1, "time")) {
            state.clock_s = clock->clock_s;
            m.time.clock_s = clock->clock_s;
            m.time.base = deck_.times;
            if (const auto t = card_time(f, 1, "time", *clock)) {
                m.time = *t;
                state.tt_ok = true;
            }
        }
        m.star = std::string(f.raw(2));
        if (lookup_.find(m.star) == nullptr && failed_user_stars_.count(text::lower(m.star)) == 0) {
            f.error(2, "star",
                    "is not a star of the catalog or of the deck (a DSKY star code 01-45, which is octal: no "
                    "digit 8 or 9; a catalog name; or the name of a STAR or STARVEC card)");
        }
        if (const auto h = f.word(3, "horizon", {"N", "F"})) {
            m.horizon = *h == "N" ? geometry::Horizon::near : geometry::Horizon::far;
        }
        if (const auto k = f.number(5, "weight K")) {
            if (f.check(5, "weight K", values::weight_k(*k))) {
                m.weight = *k;
            }
        }
        if (machine) {
            read_counts(m, f, state.optics_given);
        } else {
            read_angles(m, f, state.optics_given);
        }
    }
    b.marks.push_back(std::move(m));
    batch_states_.back().marks.push_back(state);
}

void DeckReader::read_angles(Mark& m, FieldReader& f, bool optics_given) {
    if (const auto deg = f.number(4, "trunnion angle")) {
        const double rad = *deg * constants::deg_to_rad;
        if (f.check(4, "trunnion angle", values::trunnion_deg(*deg))) {
            m.trunnion_rad = rad;
        }
    }
    if (!optics_given) return;
    static const char* const names[4] = {"shaft angle", "inner gimbal angle", "middle gimbal angle",
                                         "outer gimbal angle"};
    double rad[4] = {0.0, 0.0, 0.0, 0.0};
    bool ok = true;
    for (int i = 0; i < 4; ++i) {
        const auto deg = f.number(6 + i, names[i]);
        ok = deg && f.check(6 + i, names[i], values::optics_angle_deg(*deg)) && ok;
        if (deg) rad[i] = *deg * constants::deg_to_rad;
    }
    if (ok) m.optics = OpticsReadout{rad[0], {rad[1], rad[2], rad[3]}};
}

void DeckReader::read_counts(Mark& m, FieldReader& f, bool optics_given) {
    namespace cdu = geometry::cdu;
    MarkCounts counts;
    // The trunnion readings that give TA in [0, 90) deg: n + 7200 in [0, 2^15).
    constexpr long trunnion_lo = -constants::trunnion_zero_counts;
    constexpr long trunnion_hi = 32767 - constants::trunnion_zero_counts;
    if (const auto n = f.integer(4, "trunnion CDU")) {
        if (f.require(*n >= trunnion_lo && *n <= trunnion_hi, 4, "trunnion CDU",
                      "is outside [" + std::to_string(trunnion_lo) + ", " + std::to_string(trunnion_hi) +
                          "] counts (trunnion angle [0, 90) deg)")) {
            try {
                m.trunnion_rad = cdu::trunnion_rad(*n);
                counts.trunnion = *n;
            } catch (const Error& e) {
                f.error(4, "trunnion CDU", std::string("is out of range: ") + e.what());
            }
        }
    }
    if (optics_given) {
        static const char* const names[4] = {"shaft CDU", "inner gimbal CDU", "middle gimbal CDU",
                                             "outer gimbal CDU"};
        std::optional<long> n[4];
        double rad[4] = {0.0, 0.0, 0.0, 0.0};
        bool ok = true;
        for (int i = 0; i < 4; ++i) {
            n[i] = f.integer(6 + i, names[i]);
            ok = n[i] &&
                 f.require(*n[i] >= cdu::angle_counts_min && *n[i] <= cdu::angle_counts_max, 6 + i, names[i],
                           "is outside [" + std::to_string(cdu::angle_counts_min) + ", " +
                               std::to_string(cdu::angle_counts_max) + "] counts") &&
                 ok;
            if (ok) rad[i] = i == 0 ? cdu::shaft_rad(*n[i]) : cdu::gimbal_rad(*n[i]);
        }
        if (ok) {
            counts.shaft = n[0];
            counts.inner = n[1];
            counts.middle = n[2];
            counts.outer = n[3];
            m.optics = OpticsReadout{rad[0], {rad[1], rad[2], rad[3]}};
        }
    }
    m.counts = counts;
}

}  // namespace starhorizon::deck::detail
