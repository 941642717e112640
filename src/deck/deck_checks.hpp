#pragma once
// Internal: the checks of a deck's meaning, run once on a read Deck by both readers (the deck
// reader on its cards, the scenario reader on the deck its JSON describes), so that the same
// mistake gives the same message text whichever front end read it. The list of rules is in
// docs/deck-format.md ("What the reader checks"); tests/deck/test_deck_rules.cpp feeds each to
// both readers.
//
// A reader says which of the deck's values it read without a problem (DeckFacts: a value it has
// already reported is not checked again, so one mistake gives one message) and where each item a
// check names is in its input (Sites: a card and field, or a JSON key path). The text after that
// location is the check's own, the same for both.
// Not installed.

#include <cstddef>
#include <string>
#include <vector>

#include "starhorizon/deck/deck.hpp"

namespace starhorizon::deck::detail {

/// An item of a deck that a check names (in brackets: the deck reader's card and field, the
/// scenario reader's key).
enum class Item {
    position,         ///< the CSM position (POSITION card; vector)
    velocity,         ///< the CSM velocity (VELOCITY card; vector)
    time_base,        ///< TIMES field 1; times
    batch,            ///< a batch as a whole (BATCH card; batches[i])
    marks,            ///< a batch's marks as a whole (BATCH card; batches[i].sightings or .plan)
    ellipsoid,        ///< ELLIPSOID field 1; batches[i].ellipsoid
    apriori,          ///< APRIORI field 1; batches[i].apriori
    previous_method,  ///< APRIORI PREVIOUS field 2; batches[i].apriori.previous
    method,           ///< METHOD field 1; batches[i].method
    solve,            ///< SOLVE, the field naming VECTOR; batches[i].solve
    solve_at,         ///< SOLVE, the time after AT; batches[i].solve
    mark,             ///< one mark (its OBS or MARK card; batches[i].sightings[k])
    mark_time,        ///< a mark's time (field 1; batches[i].sightings[k].time)
};

/// One item: of the deck, of batch `batch`, or of mark `mark` of it (indices as in the Deck).
struct Site {
    Item item = Item::batch;
    std::size_t batch = 0;
    std::size_t mark = 0;
};

/// Where a reader's problems go: it prefixes each with the site's place in its input.
class Sites {
public:
    virtual ~Sites() = default;
    /// Reports `what` (the check's text) at `site`.
    virtual void report(const Site& site, const std::string& what) = 0;

protected:
    Sites() = default;
    Sites(const Sites&) = default;
    Sites& operator=(const Sites&) = default;
};

/// What a reader could read of one mark.
struct MarkFacts {
    bool clock_ok = false;        ///< Mark::time.clock_s holds the keyed time
    bool tt_ok = false;           ///< ... and Mark::time.tt_s its TT instant
    bool optics_missing = false;  ///< a reading without shaft and gimbal angles (a 5-field card)
};

/// What a reader could read of one batch.
struct BatchFacts {
    bool name_ok = false;          ///< Batch::name (else messages say "the batch")
    bool body_ok = false;          ///< Batch::body
    bool ellipsoid_given = false;  ///< an ELLIPSOID card (key) read into Batch::ellipsoid
    bool method_ok = false;        ///< Batch::methods
    bool limits_ok = true;         ///< Batch::max_observations and max_span_hours (defaults: true)
    bool solve_given = false;      ///< a SOLVE card (key) read into Batch::solve
    /// Whether the reader could tell the batch's marks (a scenario's bad plan makes none): when
    /// not, the marks are not checked as a whole (none, too many, their span).
    bool marks_known = true;
    std::vector<MarkFacts> marks;  ///< parallel to Batch::marks
};

/// What a reader could read of a deck.
struct DeckFacts {
    bool position_ok = false;              ///< Deck::vector.r_er, its body and the e.r. unit
    bool velocity_ok = false;              ///< Deck::vector.v_er_per_hr and the e.r. unit
    bool time_base_given = false;          ///< a TIMES card (key) read into Deck::times
    bool liftoff_given = false;            ///< a LIFTOFF card (key), good or not
    bool refsmmat_given = false;           ///< REFSMMAT cards (key), good or not (a bad one is reported)
    bool vector_covariance_given = false;  ///< VECSIGMA/VECCOV cards (keys), good or not
    std::vector<BatchFacts> batches;       ///< parallel to Deck::batches
};

/// Checks the meaning of a read deck (docs/deck-format.md, "What the reader checks": the vector
/// outside its body and slower than light, GET with a liftoff, a Moon batch's ellipsoid, APRIORI
/// PREVIOUS, method 2's REFSMMAT and readings, SOLVE VECTOR's covariance, a batch's marks: at
/// least one, no two at one time, within the batch limits), reporting each problem to `sites`.
void check_deck(const Deck& deck, const DeckFacts& facts, Sites& sites);

}  // namespace starhorizon::deck::detail
