// The deck reader's checks at the end of a batch: missing cards and the default ellipsoid,
// method 2's needs and APRIORI PREVIOUS, duplicate times and sorting, the batch limits.

#include <algorithm>
#include <limits>

#include "deck/deck_reader.hpp"

namespace starhorizon::deck::detail {

// ---------------------------------------------------------------------------------------------
// The end of a batch

void DeckReader::finish_batch() {
    Batch& b = deck_.batches.back();
    BatchState& state = batch_states_.back();
    check_batch_cards(b, state);
    check_batch_methods(b, state);
    check_batch_times(b, state);
    check_batch_limits(b, state);
}

void DeckReader::check_batch_cards(Batch& b, const BatchState& state) {
    static const std::pair<const char*, const char*> required[] = {
        {"BODY", "the horizon body (EARTH or MOON) is required"},
        {"APRIORI", "the a priori estimate (or APRIORI PREVIOUS) is required"},
        {"SIGMA", "the trunnion sigma SC (mrad) weights the marks"},
        {"ITERATIONS", "the number of estimator iterations is required"},
        {"METHOD", "the estimation method (1, 2 or BOTH) is required"},
    };
    const std::string label = batch_label(b, state);
    for (const auto& [keyword, why] : required) {
        if (state.first_card.count(keyword) == 0) {
            problems_.card(b.card, "BATCH", label + " has no " + keyword + " card: " + why);
        }
    }
    if (b.marks.empty()) problems_.card(b.card, "BATCH", label + " has no OBS or MARK cards");

    const auto ellipsoid_card = state.first_card.find("ELLIPSOID");
    if (ellipsoid_card == state.first_card.end()) {
        b.ellipsoid = default_ellipsoid(b.body);
    } else if (state.body_ok && b.body == astro::Body::moon && state.ellipsoid_word &&
               named_ellipsoid(*state.ellipsoid_word)) {
        problems_.field(ellipsoid_card->second, 1, "ellipsoid",
                        "'" + field_text(ellipsoid_card->second, 1) +
                            "' is an Earth ellipsoid: a MOON batch needs SPHERE r_km or a_km b_km c_km");
    }
}

void DeckReader::check_batch_methods(const Batch& b, const BatchState& state) {
    const std::string label = batch_label(b, state);
    if (state.method_ok && b.methods != MethodSelection::trunnion) {
        const int method_card = state.first_card.at("METHOD");
        if (refsmmat_cards_.empty()) {
            problems_.field(
                method_card, 1, "method",
                "'" + field_text(method_card, 1) +
                    "' needs the deck's REFSMMAT (REFSMMAT cards for rows 1, 2 and 3), and the deck "
                    "has none");
        }
        for (std::size_t i = 0; i < b.marks.size(); ++i) {
            const MarkState& m = state.marks[i];
            if (m.fields_ok && !m.optics_given) {
                problems_.card(b.marks[i].card, m.machine ? "MARK" : "OBS",
                               label + " runs method 2 (METHOD card " + std::to_string(method_card) +
                                   "): the mark needs the shaft and gimbal angles, fields 6-9");
            }
        }
    }
    const auto apriori_card = state.first_card.find("APRIORI");
    if (b.apriori.from_previous && b.apriori.previous_method != 0 && deck_.batches.size() > 1 &&
        apriori_card != state.first_card.end()) {
        const Batch& previous = deck_.batches[deck_.batches.size() - 2];
        const BatchState& previous_state = batch_states_[batch_states_.size() - 2];
        if (!previous_state.method_ok) return;
        const bool has_it = b.apriori.previous_method == 1
                                ? previous.methods != MethodSelection::line_of_sight
                                : previous.methods != MethodSelection::trunnion;
        if (!has_it) {
            problems_.field(apriori_card->second, 2, "previous method",
                            "'" + field_text(apriori_card->second, 2) + "': the previous " +
                                batch_label(previous, previous_state) + " runs only method " +
                                (previous.methods == MethodSelection::trunnion ? "1" : "2"));
        }
    }
}

void DeckReader::check_batch_times(Batch& b, BatchState& state) {
    const std::string label = batch_label(b, state);
    std::map<double, int> card_at;  // keyed time -> its first mark card
    std::vector<int> out_of_order;
    double latest = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < b.marks.size(); ++i) {
        const auto& clock = state.marks[i].clock_s;
        if (!clock) continue;
        const int card = b.marks[i].card;
        const auto [it, added] = card_at.emplace(*clock, card);
        if (!added) {
            problems_.field(card, 1, "time",
                            "'" + field_text(card, 1) + "' is the time of card " +
                                std::to_string(it->second) + " too: two marks of " + label +
                                " at the same time");
        }
        if (*clock < latest) out_of_order.push_back(card);
        latest = std::max(latest, *clock);
    }
    if (out_of_order.empty()) return;
    std::vector<std::size_t> order(b.marks.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    const auto key = [&](std::size_t i) {
        return state.marks[i].clock_s.value_or(std::numeric_limits<double>::infinity());
    };
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t i, std::size_t j) { return key(i) < key(j); });
    std::vector<Mark> marks;
    std::vector<MarkState> states;
    for (const std::size_t i : order) {
        marks.push_back(std::move(b.marks[i]));
        states.push_back(state.marks[i]);
    }
    b.marks = std::move(marks);
    state.marks = std::move(states);
    deck_.notes.push_back({b.card, label + ": card" + (out_of_order.size() == 1 ? " " : "s ") +
                                       list_cards(out_of_order) +
                                       (out_of_order.size() == 1 ? " was" : " were") +
                                       " out of time order; the marks are sorted by time"});
}

void DeckReader::check_batch_limits(const Batch& b, const BatchState& state) {
    if (!state.limits_ok) return;
    const std::string label = batch_label(b, state);
    const std::string raise = "; a LIMITS card raises it";
    if (b.marks.size() > static_cast<std::size_t>(b.max_observations)) {
        problems_.card(b.card, "BATCH",
                       label + " has " + std::to_string(b.marks.size()) + " marks, more than the limit of " +
                           std::to_string(b.max_observations) + raise);
    }
    // The span in TT when every time was converted (GET and TT count SI seconds; a GMT span
    // may hold a leap second), else as keyed.
    const bool all_tt =
        std::all_of(state.marks.begin(), state.marks.end(), [](const MarkState& m) { return m.tt_ok; });
    std::optional<std::size_t> first, last;
    const auto t = [&](std::size_t i) { return all_tt ? b.marks[i].time.tt_s : *state.marks[i].clock_s; };
    for (std::size_t i = 0; i < b.marks.size(); ++i) {
        if (!state.marks[i].clock_s) continue;
        if (!first || t(i) < t(*first)) first = i;
        if (!last || t(i) >= t(*last)) last = i;
    }
    if (!first) return;
    const double span_h = (t(*last) - t(*first)) / 3600.0;
    if (span_h > b.max_span_hours) {
        problems_.card(b.card, "BATCH",
                       label + " spans " + format_for_message(span_h) + " h (card " +
                           std::to_string(b.marks[*first].card) + " to card " +
                           std::to_string(b.marks[*last].card) + "), more than the limit of " +
                           format_for_message(b.max_span_hours) + " h" + raise);
    }
}

}  // namespace starhorizon::deck::detail
