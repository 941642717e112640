// The deck reader's steps at the end of a batch (missing cards, the default ellipsoid, the marks
// sorted into time order), and the deck's checks of meaning (deck_checks.hpp) run on the whole
// deck read, each problem named by its card.

#include <algorithm>
#include <limits>

#include "deck/deck_reader.hpp"
#include "util/text.hpp"

namespace starhorizon::deck::detail {

// ---------------------------------------------------------------------------------------------
// The end of a batch

void DeckReader::finish_batch() {
    Batch& b = deck_.batches.back();
    BatchState& state = batch_states_.back();
    check_batch_cards(b, state);
    sort_batch_marks(b, state);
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
    if (state.first_card.count("ELLIPSOID") == 0) b.ellipsoid = default_ellipsoid(b.body);
}

// Marks out of time order are sorted (stably: cards of one time keep their order), with a note.
void DeckReader::sort_batch_marks(Batch& b, BatchState& state) {
    const std::string label = batch_label(b, state);
    std::vector<int> out_of_order;
    double latest = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < b.marks.size(); ++i) {
        const auto& clock = state.marks[i].clock_s;
        if (!clock) continue;
        if (*clock < latest) out_of_order.push_back(b.marks[i].card);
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

// ---------------------------------------------------------------------------------------------
// The deck's checks of meaning

// Each site of check_deck at its card (and field).
class DeckReader::CardSites : public Sites {
public:
    explicit CardSites(DeckReader& reader) : reader_(reader) {}

    void report(const Site& site, const std::string& what) override {
        Problems& problems = reader_.problems_;
        const Deck& deck = reader_.deck_;
        switch (site.item) {
            case Item::position:
                problems.card(reader_.position_card_, "POSITION", what);
                return;
            case Item::velocity:
                problems.card(reader_.velocity_card_, "VELOCITY", what);
                return;
            case Item::time_base:
                problems.field(reader_.times_card_, 1, "time base", what);
                return;
            default:
                break;
        }
        const Batch& b = deck.batches.at(site.batch);
        const BatchState& state = reader_.batch_states_.at(site.batch);
        const auto card_of = [&](const char* keyword) { return state.first_card.at(keyword); };
        switch (site.item) {
            case Item::batch:
            case Item::marks:
                problems.card(b.card, "BATCH", what);
                return;
            case Item::ellipsoid:
                problems.field(card_of("ELLIPSOID"), 1, "ellipsoid", what);
                return;
            case Item::apriori:
                problems.field(card_of("APRIORI"), 1, "a priori", what);
                return;
            case Item::previous_method:
                problems.field(card_of("APRIORI"), 2, "previous method", what);
                return;
            case Item::method:
                problems.field(card_of("METHOD"), 1, "method", what);
                return;
            case Item::solve:
                problems.field(b.solve_card, vector_field(b.solve_card), "solved parameter", what);
                return;
            case Item::solve_at:
                problems.field(b.solve_card, word_field(b.solve_card, "AT") + 1, "report epoch", what);
                return;
            case Item::mark:
                problems.card(b.marks.at(site.mark).card, state.marks.at(site.mark).machine ? "MARK" : "OBS",
                              what);
                return;
            case Item::mark_time:
                problems.field(b.marks.at(site.mark).card, 1, "time", what);
                return;
            default:
                problems.card(b.card, "BATCH", what);
                return;
        }
    }

private:
    // The field of a SOLVE card that names VECTOR.
    [[nodiscard]] int vector_field(int card) const { return word_field(card, "VECTOR"); }
    // The field of a card that holds `word` (1 when none does).
    [[nodiscard]] int word_field(int card, const char* word) const {
        const CardFields fields =
            split_card(card, reader_.deck_.cards.at(static_cast<std::size_t>(card - 1)).text);
        for (std::size_t k = 0; k < fields.fields.size(); ++k) {
            if (text::upper(fields.fields[k]) == word) return static_cast<int>(k + 1);
        }
        return 1;
    }
    DeckReader& reader_;
};

DeckFacts DeckReader::facts() const {
    DeckFacts f;
    f.position_ok = vector_read_ && eradius_ok_ && position_card_ > 0 && position_ok_;
    f.velocity_ok = eradius_ok_ && velocity_card_ > 0 && velocity_ok_;
    f.time_base_given = times_card_ > 0 && times_ok_;
    f.liftoff_given = present("LIFTOFF");
    f.refsmmat_given = !refsmmat_cards_.empty();
    f.vector_covariance_given = vecsigma_card_ > 0 || !veccov_cards_.empty();
    for (const BatchState& state : batch_states_) {
        BatchFacts& b = f.batches.emplace_back();
        b.name_ok = state.name_ok;
        b.body_ok = state.body_ok;
        b.ellipsoid_given = state.ellipsoid_word.has_value();
        b.method_ok = state.method_ok;
        b.limits_ok = state.limits_ok;
        b.solve_given = state.solve_given;
        for (const MarkState& m : state.marks) {
            b.marks.push_back({m.clock_s.has_value(), m.tt_ok, m.fields_ok && !m.optics_given});
        }
    }
    return f;
}

void DeckReader::check_meaning() {
    CardSites sites(*this);
    check_deck(deck_, facts(), sites);
}

}  // namespace starhorizon::deck::detail
