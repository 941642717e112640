// The checks of a deck's meaning, shared by the deck and scenario readers (deck_checks.hpp).
// Every text here names the deck's cards and, where they differ, the scenario's keys, so that
// one text serves both front ends.

#include "deck/deck_checks.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <optional>

#include "deck/card_fields.hpp"
#include "starhorizon/deck/values.hpp"

namespace starhorizon::deck::detail {

namespace {

std::string method_word(MethodSelection m) {
    return m == MethodSelection::trunnion ? "1" : m == MethodSelection::line_of_sight ? "2" : "BOTH";
}

class Checker {
public:
    Checker(const Deck& deck, const DeckFacts& facts, Sites& sites)
        : deck_(deck), facts_(facts), sites_(sites) {}

    void run() {
        check_vector();
        check_time_base();
        for (std::size_t i = 0; i < deck_.batches.size() && i < facts_.batches.size(); ++i) {
            check_ellipsoid(i);
            check_apriori(i);
            check_method(i);
            check_solve(i);
            check_marks(i);
        }
    }

private:
    void report(Item item, std::size_t batch, const std::string& what, std::size_t mark = 0) {
        sites_.report({item, batch, mark}, what);
    }
    [[nodiscard]] std::string label(std::size_t i) const {
        return facts_.batches[i].name_ok ? "batch '" + deck_.batches[i].name + "'" : "the batch";
    }

    // Outside the central body, slower than light (as keyed, in the deck's e.r. unit).
    void check_vector() {
        const VectorCards& v = deck_.vector;
        const double er = deck_.earth_radius_unit_km;
        if (facts_.position_ok) {
            const std::string why = values::csm_position(v.r_er * er, v.body);
            if (!why.empty()) report(Item::position, 0, "the position " + why);
        }
        if (facts_.velocity_ok) {
            const std::string why = values::csm_velocity(v.v_er_per_hr * (er / 3600.0));
            if (!why.empty()) report(Item::velocity, 0, "the velocity " + why);
        }
    }

    void check_time_base() {
        if (facts_.time_base_given && deck_.times == TimeBase::get && !facts_.liftoff_given) {
            report(Item::time_base, 0,
                   "'GET' needs the liftoff GMT (a LIFTOFF card, or a scenario's liftoff): GET counts from "
                   "liftoff");
        }
    }

    void check_ellipsoid(std::size_t i) {
        const Batch& b = deck_.batches[i];
        const BatchFacts& f = facts_.batches[i];
        if (f.body_ok && f.ellipsoid_given && b.body == astro::Body::moon &&
            named_ellipsoid(b.ellipsoid.name)) {
            report(Item::ellipsoid, i,
                   "'" + b.ellipsoid.name +
                       "' is an Earth ellipsoid: a MOON batch needs a sphere or three semi-axes (ELLIPSOID "
                       "SPHERE r_km or a_km b_km c_km, or a scenario's {\"sphere_km\": r} or [a, b, c])");
        }
    }

    // APRIORI PREVIOUS: a previous batch, and one that runs the method named.
    void check_apriori(std::size_t i) {
        const AprioriCard& a = deck_.batches[i].apriori;
        if (!a.from_previous) return;
        if (i == 0) {
            report(Item::apriori, i,
                   "'PREVIOUS' is not possible in the first batch: there is no previous batch");
            return;
        }
        const Batch& previous = deck_.batches[i - 1];
        if (a.previous_method == 0 || !facts_.batches[i - 1].method_ok) return;
        const bool runs_it = a.previous_method == 1 ? previous.methods != MethodSelection::line_of_sight
                                                    : previous.methods != MethodSelection::trunnion;
        if (!runs_it) {
            const std::string previous_label =
                facts_.batches[i - 1].name_ok ? "batch '" + previous.name + "'" : "batch";
            report(Item::previous_method, i,
                   "'" + std::to_string(a.previous_method) + "': the previous " + previous_label +
                       " runs only method " + method_word(previous.methods));
        }
    }

    // Method 2 reads the sextant in the stable-member axes: the REFSMMAT, and each mark's shaft
    // and gimbal angles.
    void check_method(std::size_t i) {
        const Batch& b = deck_.batches[i];
        const BatchFacts& f = facts_.batches[i];
        if (!f.method_ok || b.methods == MethodSelection::trunnion) return;
        if (!facts_.refsmmat_given) {
            report(
                Item::method, i,
                "'" + method_word(b.methods) +
                    "' needs a REFSMMAT (REFSMMAT cards for rows 1, 2 and 3, or a scenario's refsmmat), and "
                    "there is none");
        }
        for (std::size_t k = 0; k < b.marks.size() && k < f.marks.size(); ++k) {
            if (f.marks[k].optics_missing) {
                report(Item::mark, i,
                       label(i) + " runs method 2: the mark needs the shaft and gimbal angles (fields 6-9)",
                       k);
            }
        }
    }

    // SOLVE ... VECTOR: an a priori covariance that informs every component of the vector.
    void check_solve(std::size_t i) {
        const Batch& b = deck_.batches[i];
        if (!facts_.batches[i].solve_given || !b.solve.vector) return;
        if (!deck_.vector_covariance) {
            if (!facts_.vector_covariance_given) {
                report(Item::solve, i,
                       "'VECTOR' needs the vector's a priori covariance (a VECSIGMA or VECCOV card, or a "
                       "scenario's vector_sigma or vector_covariance), and there is none");
            }
            return;
        }
        if (const std::string why = values::solved_vector_covariance(*deck_.vector_covariance);
            !why.empty()) {
            report(Item::solve, i,
                   "'VECTOR' needs a priori information on every component of the vector, but the vector's "
                   "covariance " +
                       why);
        }
    }

    // At least one mark, no two at one time, their number and span within the batch's limits.
    void check_marks(std::size_t i) {
        const Batch& b = deck_.batches[i];
        const BatchFacts& f = facts_.batches[i];
        if (!f.marks_known) return;
        if (b.marks.empty()) {
            report(Item::marks, i, label(i) + " has no marks (OBS or MARK cards, or a scenario's sightings)");
            return;
        }
        const auto clock_ok = [&](std::size_t k) { return k < f.marks.size() && f.marks[k].clock_ok; };
        std::map<double, std::size_t> seen;  // keyed time -> its first mark
        for (std::size_t k = 0; k < b.marks.size(); ++k) {
            if (!clock_ok(k)) continue;
            const double t = b.marks[k].time.clock_s;
            if (!seen.emplace(t, k).second) {
                report(Item::mark_time, i,
                       format_clock(t) + " is also the time of a mark before it: two marks of " + label(i) +
                           " at the same time",
                       k);
            }
        }
        if (!f.limits_ok) return;
        const std::string raise = "; a LIMITS card (a scenario's limits) raises it";
        if (b.marks.size() > static_cast<std::size_t>(b.max_observations)) {
            report(Item::batch, i,
                   label(i) + " has " + std::to_string(b.marks.size()) + " marks, more than the limit of " +
                       std::to_string(b.max_observations) + raise);
        }
        // The span in TT when every time was converted (GET and TT count SI seconds; a GMT span
        // may hold a leap second), else as keyed.
        bool all_tt = true;
        for (std::size_t k = 0; k < b.marks.size(); ++k)
            all_tt = all_tt && k < f.marks.size() && f.marks[k].tt_ok;
        const auto t = [&](std::size_t k) { return all_tt ? b.marks[k].time.tt_s : b.marks[k].time.clock_s; };
        std::optional<std::size_t> first, last;
        for (std::size_t k = 0; k < b.marks.size(); ++k) {
            if (!clock_ok(k)) continue;
            if (!first || t(k) < t(*first)) first = k;
            if (!last || t(k) >= t(*last)) last = k;
        }
        if (!first) return;
        const double span_h = (t(*last) - t(*first)) / 3600.0;
        if (span_h > b.max_span_hours) {
            report(Item::batch, i,
                   label(i) + " spans " + format_for_message(span_h) + " h (" +
                       format_clock(b.marks[*first].time.clock_s) + " to " +
                       format_clock(b.marks[*last].time.clock_s) + "), more than the limit of " +
                       format_for_message(b.max_span_hours) + " h" + raise);
        }
        // SOLVE ... VECTOR AT: the epoch within the batch's span limit of its marks (what bounds
        // the prediction there).
        if (b.vector_at) {
            const double at = all_tt ? b.vector_at->tt_s : b.vector_at->clock_s;
            const double away_h = std::max({0.0, t(*first) - at, at - t(*last)}) / 3600.0;
            if (away_h > b.max_span_hours) {
                report(Item::solve_at, i,
                       format_clock(b.vector_at->clock_s) + " is " + format_for_message(away_h) +
                           " h from the marks of " + label(i) + " (" +
                           format_clock(b.marks[*first].time.clock_s) + " to " +
                           format_clock(b.marks[*last].time.clock_s) + "), more than the limit of " +
                           format_for_message(b.max_span_hours) + " h the batch's span has" + raise);
            }
        }
    }

    const Deck& deck_;
    const DeckFacts& facts_;
    Sites& sites_;
};

}  // namespace

void check_deck(const Deck& deck, const DeckFacts& facts, Sites& sites) {
    Checker(deck, facts, sites).run();
}

}  // namespace starhorizon::deck::detail
