#pragma once
// Internal: the deck reader's state and its steps (docs/deck-format.md). One pass over the
// cards; the steps live in
//   deck_reader.cpp        lines, keywords and placement; the end of the deck; read_deck
//   deck_header_cards.cpp  the deck cards (before the first BATCH) and the header's TT times
//   deck_batch_cards.cpp   the batch cards and the marks
//   deck_batch_checks.cpp  the end of a batch (missing cards, time order), and the deck's
//                          checks of meaning (deck_checks.hpp, shared with the scenario reader)
//                          with each problem at its card
// Not installed.

#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "deck/card_fields.hpp"
#include "deck/deck_checks.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/values.hpp"

namespace starhorizon::deck::detail {

enum class Section { deck, batch };

/// A deck is at most this many cards and bytes: two batches of LIMITS' million marks fit, and
/// the reader's memory stays bounded whatever a file holds.
inline constexpr std::size_t max_deck_cards = 2500000;
inline constexpr std::size_t max_deck_bytes = 200000000;

/// What the reader keeps about a mark besides the Mark itself.
struct MarkState {
    bool machine = false;           // a MARK card (else OBS)
    bool fields_ok = false;         // 5 or 9 fields
    bool optics_given = false;      // 9 fields
    std::optional<double> clock_s;  // the keyed time, when it could be read
    bool tt_ok = false;             // ... and converted to TT
};

/// What the reader keeps about a batch while it reads it.
struct BatchState {
    std::map<std::string, int> first_card;  // batch keyword -> its first card in the batch
    bool name_ok = false;
    bool body_ok = false;
    bool method_ok = false;
    bool limits_ok = true;
    bool solve_given = false;                   // a SOLVE card read into Batch::solve
    std::optional<std::string> ellipsoid_word;  // FISCHER, WGS84, SPHERE or CUSTOM, when read
    std::vector<MarkState> marks;               // parallel to Batch::marks, in card order
};

/// "12", "12 and 14", "12, 14 and 20".
inline std::string list_cards(const std::vector<int>& cards) {
    std::string out;
    for (std::size_t i = 0; i < cards.size(); ++i) {
        if (i > 0) out += (i + 1 == cards.size()) ? " and " : ", ";
        out += std::to_string(cards[i]);
    }
    return out;
}

class DeckReader;

/// Splits bytes into lines for DeckReader::line, keeping at most a card's columns and one more
/// of each (the reader reports the line's true length).
class LineSplitter {
public:
    explicit LineSplitter(DeckReader& reader) : reader_(reader) {}
    /// The next bytes of the input.
    void bytes(std::string_view chunk);
    /// The end of the input (its last line may lack a line end).
    void end();

private:
    void emit();
    DeckReader& reader_;
    std::string kept_;
    std::size_t length_ = 0;
    std::size_t nul_at_ = std::string::npos;
    char last_ = '\0';
    bool any_ = false;
};

/// Reads one deck: read() splits the text into cards and hands each to its card's step; every
/// problem goes to Problems, which read() throws as one Error at the end.
class DeckReader {
public:
    DeckReader(const std::string& source, const astro::StarCatalog& catalog, const std::string& folder)
        : problems_(source), catalog_(catalog), lookup_(catalog), folder_(folder) {
        deck_.source = source;
    }

    /// Reads a whole deck held in memory.
    Deck read(std::string_view text);

    /// One line of the deck, without its line end: its first bytes (at least a card's
    /// columns and one more, when it has them), its length in bytes, and where in it a NUL byte
    /// is (npos: none).
    void line(std::string_view kept, std::size_t length, std::size_t nul_at);
    /// The input is too large to be a deck: one message, and reading stops.
    void too_large();
    /// Reading has stopped: the input is plainly no deck (later lines are not read).
    [[nodiscard]] bool stopped() const { return stopped_; }
    /// The end of the input: the checks of the deck as a whole; throws the problems, if any.
    Deck finish();

private:
    using Handler = void (DeckReader::*)(const CardFields&, FieldReader&);
    struct CardKind {
        Section section;
        bool repeatable;
        Handler handler;
    };
    static const std::map<std::string, CardKind>& card_kinds();

    void read_line(int number, std::string_view line, std::size_t length);
    void end(const CardFields& card);
    void stop() { stopped_ = true; }
    void dispatch(const CardFields& card);
    bool check_placement(const CardFields& card, const CardKind& kind);

    // Deck cards.
    void title(const CardFields& card, FieldReader& f);
    void date(const CardFields& card, FieldReader& f);
    void liftoff(const CardFields& card, FieldReader& f);
    void times(const CardFields& card, FieldReader& f);
    void brcs(const CardFields& card, FieldReader& f);
    void eradius(const CardFields& card, FieldReader& f);
    void ut1utc(const CardFields& card, FieldReader& f);
    void ephemeris(const CardFields& card, FieldReader& f);
    void trajectory(const CardFields& card, FieldReader& f);
    void optics(const CardFields& card, FieldReader& f);
    void vector(const CardFields& card, FieldReader& f);
    void position(const CardFields& card, FieldReader& f);
    void velocity(const CardFields& card, FieldReader& f);
    void refsmmat(const CardFields& card, FieldReader& f);
    void vecsigma(const CardFields& card, FieldReader& f);
    void veccov(const CardFields& card, FieldReader& f);
    void star(const CardFields& card, FieldReader& f);
    void starvec(const CardFields& card, FieldReader& f);
    // Batch cards.
    void batch(const CardFields& card, FieldReader& f);
    void body(const CardFields& card, FieldReader& f);
    void ellipsoid(const CardFields& card, FieldReader& f);
    void apriori(const CardFields& card, FieldReader& f);
    void sigma(const CardFields& card, FieldReader& f);
    void iterations(const CardFields& card, FieldReader& f);
    void method(const CardFields& card, FieldReader& f);
    void limits(const CardFields& card, FieldReader& f);
    void edit(const CardFields& card, FieldReader& f);
    void solve(const CardFields& card, FieldReader& f);
    void onboard(const CardFields& card, FieldReader& f);
    void obs(const CardFields& card, FieldReader& f) { mark(card, f, false); }
    void machine_mark(const CardFields& card, FieldReader& f) { mark(card, f, true); }
    void mark(const CardFields& card, FieldReader& f, bool machine);
    static void read_angles(Mark& m, FieldReader& f, bool optics_given);
    static void read_counts(Mark& m, FieldReader& f, bool optics_given);

    std::optional<Eigen::Vector3d> vector3(FieldReader& f, int first, const char* const names[3]);
    bool user_star_name(FieldReader& f, const std::string& name, int card);
    void add_user_star(const CardFields& card, astro::Star star);
    std::optional<CardTime> card_time(FieldReader& f, int k, std::string_view name,
                                      const ClockReading& clock);

    void finish_header();
    void finish_refsmmat();
    void finish_vector_covariance();
    void finish_batch();
    void check_batch_cards(Batch& batch, const BatchState& state);
    void sort_batch_marks(Batch& batch, BatchState& state);
    void finish_deck();
    /// The deck's checks of meaning (check_deck), each problem at its card.
    void check_meaning();
    [[nodiscard]] DeckFacts facts() const;
    class CardSites;

    [[nodiscard]] bool in_batch() const { return !deck_.batches.empty(); }
    [[nodiscard]] static std::string batch_label(const Batch& batch, const BatchState& state) {
        return state.name_ok ? "batch '" + batch.name + "'"
                             : "the batch of card " + std::to_string(batch.card);
    }
    [[nodiscard]] bool present(const std::string& keyword) const {
        return keywords_present_.count(keyword) > 0;
    }

    Deck deck_;
    Problems problems_;
    const astro::StarCatalog& catalog_;
    astro::StarCatalog lookup_;  // the catalog and the deck's valid user stars
    std::string folder_;

    bool stopped_ = false;                    // the input is plainly no deck: lines are not read
    int end_card_ = 0;                        // the END card, once read
    bool any_card_ = false;                   // a line other than a comment or a blank line
    bool any_readable_ = false;               // ... that could be split into fields
    std::set<std::string> keywords_present_;  // every known keyword on any line
    std::map<std::string, int> first_deck_card_;
    bool header_done_ = false;

    // The header's pieces, as read (converted at the first BATCH card).
    bool date_ok_ = false;
    bool times_ok_ = true;  // no TIMES card: GMT
    int times_card_ = 0;
    std::optional<ClockReading> liftoff_clock_;
    int liftoff_card_ = 0;
    std::optional<double> liftoff_tt_s_;
    int vector_card_ = 0, position_card_ = 0, velocity_card_ = 0;
    bool vector_read_ = false, position_ok_ = false, velocity_ok_ = false;  // read without a problem
    bool eradius_ok_ = true;                                                // no ERADIUS card: the default
    std::optional<ClockReading> vector_clock_;
    struct RefsmmatRow {
        int card = 0;
        std::optional<Eigen::Vector3d> row;
    };
    std::map<long, RefsmmatRow> refsmmat_rows_;
    std::vector<int> refsmmat_cards_;
    bool refsmmat_bad_ = false;
    int vecsigma_card_ = 0;
    struct CovarianceRow {
        int card = 0;
        std::optional<Eigen::Matrix<double, 6, 1>> row;
    };
    std::map<long, CovarianceRow> veccov_rows_;
    std::vector<int> veccov_cards_;
    bool veccov_bad_ = false;
    std::map<std::string, int> user_star_cards_;  // lower-case name -> card
    std::set<std::string> failed_user_stars_;     // lower-case names of stars whose card is bad
    std::map<std::string, int> batch_names_;      // lower-case name -> BATCH card

    std::vector<BatchState> batch_states_;
};

}  // namespace starhorizon::deck::detail
