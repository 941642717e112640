#pragma once
/// @file deck.hpp
/// The card-image deck (docs/model.md §7; syntax in docs/deck-format.md): its parsed form as plain
/// structs, the strict reader, and the writer the simulator uses.
///
/// Units in the structs are the library's (km, km/s-derived, rad, TT seconds since J2000.0)
/// except where a name says otherwise (the CSM vector keeps the card's e.r. and e.r./hour, the
/// a priori and sigmas keep km and mrad, as the report prints them).
/// @see share/doc/starhorizon/model.md §7; share/doc/starhorizon/deck-format.md

#include <algorithm>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/geometry/optics.hpp"

namespace starhorizon::deck {

/// The 1970 batch limits (69-FM-326 sec. 4); a LIMITS card changes them.
inline constexpr int default_max_observations = 60;
inline constexpr double default_max_span_hours = 30.0;

/// How the times on VECTOR, OBS and MARK cards are read (TIMES card).
enum class TimeBase { gmt, get };

/// Which estimation methods a batch runs (METHOD card).
enum class MethodSelection { trunnion, line_of_sight, both };

/// One input line, numbered from 1 in file order (comments and blank lines included): the
/// report echoes every card, and every message names a card by this number.
struct Card {
    int number = 0;
    std::string text;
};

/// Something the reader did that the report must say (e.g. sorting marks into time order).
struct Note {
    int card = 0;  ///< the card it concerns (0: the deck as a whole)
    std::string text;
};

/// A time as keyed on a card and the instant it denotes (docs/deck-format.md, "Times").
struct CardTime {
    double clock_s = 0.0;  ///< hhh:mm:ss.sss as seconds (may be < 0 for GET)
    TimeBase base = TimeBase::gmt;
    double tt_s = 0.0;  ///< TT seconds since J2000.0
};

/// The CSM state vector (VECTOR, POSITION, VELOCITY cards), as keyed. With a TRAJECTORY file the
/// file gives the states: VECTOR, when given, names only the epoch of a solved vector, and
/// POSITION and VELOCITY are not keyed.
struct VectorCards {
    int card = 0;  ///< the VECTOR card (0 for a scenario's vector, or none)
    /// An epoch is given (VECTOR card, or a scenario's vector.epoch); false only with TRAJECTORY.
    bool given = true;
    /// The state is given (POSITION and VELOCITY, or a scenario's vector); false with TRAJECTORY.
    bool state_given = true;
    CardTime epoch;
    astro::Body body = astro::Body::earth;
    Eigen::Vector3d r_er = Eigen::Vector3d::Zero();         ///< BRCS, earth radii
    Eigen::Vector3d v_er_per_hr = Eigen::Vector3d::Zero();  ///< BRCS, e.r. per hour
};

/// The horizon body's reference ellipsoid (ELLIPSOID card, or the body's default).
struct EllipsoidSpec {
    std::string name;  ///< "FISCHER", "WGS84", "SPHERE" or "CUSTOM"
    double a_km = 0.0, b_km = 0.0, c_km = 0.0;
};

/// The batch's a priori (APRIORI card).
struct AprioriCard {
    /// APRIORI PREVIOUS: take x0 and B0 from the previous batch's final solution.
    bool from_previous = false;
    /// With from_previous: which of the previous batch's methods (1 or 2); 0 = its last one.
    int previous_method = 0;
    double h_km = 0.0;
    double bias_mrad = 0.0;
    double sigma_h_km = 0.0;       ///< 0 = no a priori information on h
    double sigma_bias_mrad = 0.0;  ///< 0 = no a priori information on bT
    double rho = 0.0;              ///< correlation coefficient, |rho| < 1 (0 when a sigma is 0)
};

/// Raw CDU counts of a machine mark (MARK card), kept so the deck can be written back.
struct MarkCounts {
    long trunnion = 0;                                ///< signed trunnion CDU reading (-7200 = TA 0)
    std::optional<long> shaft, inner, middle, outer;  ///< shaft and gimbal CDU readings
};

/// Shaft and IMU gimbal angles of a mark (rad), needed by method 2 and for SFOV/NROT.
struct OpticsReadout {
    double shaft_rad = 0.0;
    geometry::GimbalAngles gimbals;
};

/// One star-horizon mark (OBS or MARK card).
struct Mark {
    int card = 0;
    CardTime time;
    std::string star;  ///< as keyed: an octal code ("45") or a name
    geometry::Horizon horizon = geometry::Horizon::near;
    double trunnion_rad = 0.0;  ///< measured trunnion angle Tr, [0, pi/2)
    double weight = 1.0;        ///< weight scale factor K >= 0 (0: carried, not used)
    std::optional<OpticsReadout> optics;
    std::optional<MarkCounts> counts;  ///< set for MARK cards (machine marks)
};

/// What a batch solves for (SOLVE card; docs/deck-format.md): any non-empty set of h, bT and the
/// CSM vector at the deck's VECTOR epoch. A parameter not solved for is held at its a priori.
struct SolveSet {
    bool h = true;
    bool bias = true;
    bool vector = false;
    /// Today's estimate, h and bT (no SOLVE card, or SOLVE H BIAS).
    [[nodiscard]] bool is_default() const { return h && bias && !vector; }
    friend bool operator==(const SolveSet& a, const SolveSet& b) {
        return a.h == b.h && a.bias == b.bias && a.vector == b.vector;
    }
};

/// The onboard replay of a batch (ONBOARD card; docs/model.md §10): the flight program's P23
/// incorporation of the marks with a loaded horizon altitude and an initial W matrix.
struct OnboardCard {
    int card = 0;
    double h_km = 0.0;                  ///< the horizon altitude loaded in the CMC (km)
    double w_position_km = 9.152;       ///< initial W matrix: position sigma (the Apollo 11 load)
    double w_velocity_km_s = 9.144e-3;  ///< initial W matrix: velocity sigma (30 ft/s; the Apollo 11 load)
};

/// One batch (BATCH card and the cards after it).
struct Batch {
    int card = 0;  ///< the BATCH card
    std::string name;
    astro::Body body = astro::Body::earth;
    EllipsoidSpec ellipsoid;
    AprioriCard apriori;
    double trunnion_sigma_mrad = 0.0;  ///< SC
    int iterations = 0;
    MethodSelection methods = MethodSelection::trunnion;
    int max_observations = default_max_observations;
    double max_span_hours = default_max_span_hours;
    /// EDIT k: residual editing at k scales (EditingRule); none: no editing (the default).
    std::optional<double> edit_k;
    SolveSet solve;      ///< SOLVE: what the estimate solves for (default h and bT)
    int solve_card = 0;  ///< the SOLVE card (0: none)
    /// SOLVE ... VECTOR AT time: report the solved vector at this epoch too, predicted with its
    /// covariance (none: at the deck's VECTOR epoch only, or for an APRIORI PREVIOUS chain also at
    /// the batch's last mark; docs/deck-format.md).
    std::optional<CardTime> vector_at;
    std::optional<OnboardCard> onboard;  ///< ONBOARD: replay the onboard update after the solutions
    std::vector<Mark> marks;             ///< sorted by time
};

/// A user star (STAR or STARVEC card).
struct StarCard {
    int card = 0;
    astro::Star star;
};

/// A whole deck.
struct Deck {
    std::string source;  ///< file name, for messages and the report
    std::vector<Card> cards;
    std::string title;
    astro::CalendarDate date_zero;    ///< DATE: GMT date of time zero
    std::optional<CardTime> liftoff;  ///< LIFTOFF (GMT from time zero)
    TimeBase times = TimeBase::gmt;   ///< TIMES
    std::optional<double> brcs_year;  ///< BRCS (Besselian year); none: nearest the data
    double earth_radius_unit_km = constants::earth_radius_unit_km;  ///< ERADIUS (km)
    double dut1_s = 0.0;                                            ///< UT1UTC
    std::optional<std::string> ephemeris_path;  ///< EPHEMERIS, resolved against the deck's folder
    int ephemeris_card = 0;                     ///< the EPHEMERIS card (0: none)
    /// TRAJECTORY: the CSM's states come from this file (a CCSDS OEM or an SPK), resolved against
    /// the deck's folder, instead of the predictor's integration of VECTOR.
    std::optional<std::string> trajectory_path;
    int trajectory_card = 0;  ///< the TRAJECTORY card (0: none, or a scenario's trajectory key)
    /// OPTICS (eps, rad); the note's 32 deg 31' 23.15" by default.
    double shaft_offset_rad = constants::optics_shaft_offset_note_rad;
    VectorCards vector;
    std::optional<Eigen::Matrix3d> refsmmat;  ///< v_sm = refsmmat * v_brcs (REFSMMAT rows)
    /// VECSIGMA or VECCOV: covariance of the CSM vector at its epoch, BRCS, position then
    /// velocity (km^2, km^2/s, km^2/s^2), for the consider covariance of h and bT.
    std::optional<Eigen::Matrix<double, 6, 6>> vector_covariance;
    /// Where it came from, for messages: "card 15 (VECSIGMA)", "cards 15-20 (VECCOV)", or a
    /// scenario's "the scenario's vector_sigma" ("" with none).
    std::string vector_covariance_source;
    std::vector<StarCard> stars;
    std::vector<Batch> batches;
    std::vector<Note> notes;
};

/// Reads a deck from text. Strict (docs/deck-format.md): every error of the deck is collected,
/// and if there is any, one Error(bad_input) is thrown whose message has one line per error,
/// each naming the source, the card number, the field and what was wrong, e.g.
///     "flight.deck: card 17, field 4 (trunnion angle): 'x12.5' is not a number"
/// No partial deck is returned.
/// @param[in] text  the deck's bytes
/// @param[in] source  name for messages (the file name)
/// @param[in] catalog  the star catalog OBS/MARK stars are looked up in (with the deck's own
///     STAR/STARVEC stars added)
/// @param[in] folder  folder relative EPHEMERIS paths are resolved against ("" = as given)
Deck read_deck(std::string_view text, const std::string& source, const astro::StarCatalog& catalog,
               const std::string& folder = "");

/// Reads a deck file. @throws Error(io) when it cannot be read; otherwise as read_deck.
Deck read_deck_file(const std::string& path, const astro::StarCatalog& catalog);

/// Writes a deck as card images that read_deck reads back to the same Deck (cards, notes and
/// source aside): used by the simulator. Every number is written with the fewest digits that
/// read back exactly (for converted values, degrees and mas, the digits with which the Deck's
/// value comes back), times from CardTime::clock_s with up to 12 decimals (tt_s is recomputed
/// by the reader).
/// @throws Error(invalid_argument) for what no card can hold: a name with a blank, a non-finite
///     number, a card that cannot fit in 80 columns (docs/deck-format.md, "Writing decks").
/// Notes: a card whose numbers do not fit in 80 columns at full precision (a nine-field OBS card
///     of arbitrary doubles) is shortened, a digit at a time from its longest field, K first and
///     the trunnion angle last, with a comment card before it saying so; such a card keeps its
///     trunnion angle to 1e-8 relative, its time to 1 ms and its shaft and gimbal angles to half
///     a CDU count. Everything else round-trips to 1e-12, most of it exactly.
std::string write_deck(const Deck& deck);

/// A written deck and the card number of each of its marks, [batch][mark] in the Deck's order
/// (the numbers read_deck gives those cards).
struct WrittenDeck {
    std::string text;
    std::vector<std::vector<int>> mark_cards;
};
/// write_deck, with the marks' card numbers.
WrittenDeck write_deck_cards(const Deck& deck);

/// The earliest and latest of a set of instants (TT s since J2000.0): empty until one is added.
struct TimeSpan {
    double first_tt_s = std::numeric_limits<double>::infinity();
    double last_tt_s = -std::numeric_limits<double>::infinity();
    void add(double tt_s) {
        first_tt_s = std::min(first_tt_s, tt_s);
        last_tt_s = std::max(last_tt_s, tt_s);
    }
    [[nodiscard]] bool empty() const { return !(first_tt_s <= last_tt_s); }
};

/// The span of a batch's marks (empty without marks).
TimeSpan batch_span(const Batch& batch);

/// The span of a deck's marks, its VECTOR epoch and its batches' SOLVE ... VECTOR AT epochs:
/// every instant a run of the deck evaluates.
TimeSpan deck_span(const Deck& deck);

/// "hhh:mm:ss.sss" of a clock reading in seconds, to the millisecond (a leading '-' when
/// negative): how the report prints card times.
std::string format_clock(double clock_s);

/// A card time as the report prints it: "GET 003:30:00.000" or "GMT 012:51:00.000".
std::string format_card_time(const CardTime& time);

/// The TT instant (s since J2000.0) of a clock reading on a deck's time base: GMT from DATE, or
/// GET from LIFTOFF (docs/deck-format.md, "Times"). The deck's date (and liftoff, for GET) must
/// be set. @throws Error as astro::tt_from_gmt_clock.
double tt_of_clock(const Deck& deck, double clock_s);

/// The reference ellipsoid an ELLIPSOID card names: "FISCHER" (Fischer 1960) or "WGS84"
/// (GeographicLib's constants); none for another name.
std::optional<EllipsoidSpec> named_ellipsoid(const std::string& name);

/// The ellipsoid of a batch that has no ELLIPSOID card: the Earth's FISCHER, the Moon's
/// SPHERE of constants::moon_radius_km.
EllipsoidSpec default_ellipsoid(astro::Body body);

/// The star catalog a deck's marks are resolved against: `base` plus the deck's STAR/STARVEC
/// stars.
astro::StarCatalog catalog_with_user_stars(const astro::StarCatalog& base, const Deck& deck);

}  // namespace starhorizon::deck
