// write_deck: canonical cards that read_deck reads back to the same Deck: the example deck, a
// deck of every card type in both time bases, and fixed-seed random decks of arbitrary doubles.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "deck_compare.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace deck = sh::deck;
namespace astro = sh::astro;
namespace constants = sh::constants;

namespace {

const auto& catalog = sh::test::bundled_catalog;

constexpr double deg = constants::deg_to_rad;

// What survives of arbitrary doubles on cards too long for 80 columns (the writer shortens
// them, docs/deck-format.md): a nine-field OBS card with a 9-character star name and a weight
// of 17 digits keeps its trunnion angle to 1e-8 relative, its time to 1 ms, its shaft and
// gimbal angles to half a CDU count (1e-4 rad) and K to 3 digits; six-field STAR and five-field
// APRIORI cards keep 9 digits (RA to 0.3 mas). Everything else round-trips to 1e-12, most of it
// exactly. (Checked over 400 trials; the test runs 20.)
const sh::test::DeckTolerances arbitrary_doubles = [] {
    sh::test::DeckTolerances t;
    t.rel = sh::test::tol::round_trip;
    t.long_card_rel = 1e-8;
    t.trunnion_rel = 1e-8;
    t.optics_abs_rad = 1e-4;
    t.mark_time_abs_s = 1e-3;
    t.weight_rel = 5e-3;
    return t;
}();

deck::Deck read(const std::string& text) {
    return deck::read_deck(text, "written.deck", catalog());
}

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

void expect_cards_fit(const std::string& text) {
    for (const auto& line : lines_of(text)) EXPECT_LE(line.size(), 80u) << line;
}

// The cards of a deck text, comment cards left out.
std::string without_comments(const std::string& text) {
    std::string out;
    for (const auto& line : lines_of(text)) {
        if (line.rfind('*', 0) != 0) out += line + '\n';
    }
    return out;
}

// Writes, reads back, compares; then checks that the written form is canonical: writing what was
// read gives the same cards (a card the writer had to shorten reads back as values that fit, so
// its comment card goes; a value 1 ulp from every 17-digit decimal reads back as one that is
// not, so the check starts from the deck read back).
void expect_round_trip(const deck::Deck& d, const sh::test::DeckTolerances& tol = {}) {
    const std::string text = deck::write_deck(d);
    expect_cards_fit(text);
    deck::Deck back;
    try {
        back = read(text);
    } catch (const sh::Error& e) {
        FAIL() << "the written deck does not read back:\n" << e.what() << "\n" << text;
    }
    sh::test::expect_equal_decks(d, back, tol);
    // The card numbers the writer gives are the ones the reader finds.
    const deck::WrittenDeck numbered = deck::write_deck_cards(d);
    EXPECT_EQ(numbered.text, text);
    ASSERT_EQ(numbered.mark_cards.size(), back.batches.size());
    for (std::size_t b = 0; b < back.batches.size(); ++b) {
        ASSERT_EQ(numbered.mark_cards[b].size(), back.batches[b].marks.size());
        for (std::size_t k = 0; k < back.batches[b].marks.size(); ++k) {
            EXPECT_EQ(numbered.mark_cards[b][k], back.batches[b].marks[k].card)
                << "batch " << b << " mark " << k;
        }
    }
    const std::string canonical = deck::write_deck(back);
    if (text.find("* write_deck") == std::string::npos) {
        EXPECT_EQ(without_comments(canonical), without_comments(text));
    }
    EXPECT_EQ(deck::write_deck(read(canonical)), canonical);
}

const char* every_card_deck_get =
    "* every card type, GET times\n"
    "TITLE EVERY CARD, GET\n"
    "DATE 1969-07-16\n"
    "LIFTOFF 013:32:00.000\n"
    "TIMES GET\n"
    "BRCS 1970\n"
    "ERADIUS 6378.137\n"
    "UT1UTC -0.25\n"
    "EPHEMERIS ../data/de421 excerpt.bsp\n"
    "OPTICS 32.523097\n"
    "VECTOR -000:30:00.125 EARTH\n"
    "POSITION 4.1083 -3.2071 -1.6512\n"
    "VELOCITY 1.0236 -0.7142 -0.4059\n"
    "REFSMMAT 2 -0.8 0.6 0\n"
    "REFSMMAT 1 0.6 0.8 0\n"
    "REFSMMAT 3 0 0 1\n"
    "VECSIGMA 1.5 2 3 0.001 0.002 0.003\n"
    "STAR Barnard 269.452 4.6933 -798.58 10328.12 548.31\n"
    "STAR Plain 10.5 -20.25\n"
    "STARVEC Probe 0 0.6 0.8\n"
    "BATCH TLC1\n"
    "BODY EARTH\n"
    "ELLIPSOID WGS84\n"
    "APRIORI 24 0.01 10 0.1 -0.3\n"
    "SIGMA 0.05\n"
    "ITERATIONS 5\n"
    "METHOD BOTH\n"
    "LIMITS 61 31.5\n"
    "EDIT 3.5\n"
    "OBS 005:30:00 15 N 31.25 1 122.5 345.2 12.3 7.8\n"
    "MARK 005:40:00.5 Barnard F 18000 0.5 11000 -1200 32767 -32768\n"
    "OBS 005:50:00 probe N 28.125 0 -10 0 360 -360\n"
    "BATCH TLC2\n"
    "BODY EARTH\n"
    "ELLIPSOID 6378 6377 6356\n"
    "APRIORI PREVIOUS 2\n"
    "SIGMA 0.05\n"
    "ITERATIONS 1\n"
    "METHOD 2\n"
    "MARK 010:00:00 1 N -7200 1 0 0 0 0\n"
    "BATCH LUNAR\n"
    "BODY MOON\n"
    "ELLIPSOID SPHERE 1737.4\n"
    "APRIORI PREVIOUS\n"
    "SIGMA 0.05\n"
    "ITERATIONS 3\n"
    "METHOD 1\n"
    "OBS 070:00:00 Plain F 12 1\n"
    "MARK 070:10:00 45 N 25567 1\n"
    "END\n";

}  // namespace

TEST(DeckWriter, RoundTripsTheExampleDeck) {
    const deck::Deck d = deck::read_deck_file(
        std::string(STARHORIZON_TEST_DECKS_DIR) + "/good/translunar-earth.deck", catalog());
    expect_round_trip(d);
}

TEST(DeckWriter, RoundTripsEveryCardTypeInBothTimeBases) {
    const deck::Deck get = read(every_card_deck_get);
    expect_round_trip(get);

    // The same deck with GMT times (no negative time there).
    std::string gmt_text = every_card_deck_get;
    gmt_text.replace(gmt_text.find("TIMES GET"), 9, "TIMES GMT");
    gmt_text.replace(gmt_text.find("-000:30:00.125"), 14, "000:30:00.125");
    const deck::Deck gmt = read(gmt_text);
    EXPECT_EQ(gmt.times, deck::TimeBase::gmt);
    EXPECT_EQ(gmt.vector.epoch.tt_s, astro::tt_from_gmt_clock({1969, 7, 16}, 1800.125));
    expect_round_trip(gmt);
}

TEST(DeckWriter, WritesCanonicalCards) {
    const std::string text = deck::write_deck(read(every_card_deck_get));
    const auto lines = lines_of(text);
    const auto has = [&](const std::string& card) {
        return std::find(lines.begin(), lines.end(), card) != lines.end();
    };
    EXPECT_TRUE(has("TITLE EVERY CARD, GET"));
    EXPECT_EQ(lines.back(), "END");  // the deck ends with its END card
    EXPECT_TRUE(has("LIFTOFF 013:32:00"));
    EXPECT_TRUE(has("OPTICS 32.523097"));
    EXPECT_TRUE(has("EPHEMERIS ../data/de421 excerpt.bsp"));
    EXPECT_TRUE(has("VECTOR -000:30:00.125 EARTH"));
    EXPECT_TRUE(has("REFSMMAT 1 0.6 0.8 0"));
    EXPECT_TRUE(has("STAR Barnard 269.452 4.6933 -798.58 10328.12 548.31"));
    EXPECT_TRUE(has("STAR Plain 10.5 -20.25"));
    EXPECT_TRUE(has("STARVEC Probe 0 0.6 0.8"));
    EXPECT_TRUE(has("VECSIGMA 1.5 2 3 0.001 0.002 0.003"));
    EXPECT_TRUE(has("ELLIPSOID WGS84"));
    EXPECT_TRUE(has("APRIORI 24 0.01 10 0.1 -0.3"));
    EXPECT_TRUE(has("LIMITS 61 31.5"));
    EXPECT_TRUE(has("EDIT 3.5"));
    EXPECT_TRUE(has("OBS 005:30:00 15 N 31.25 1 122.5 345.2 12.3 7.8"));
    EXPECT_TRUE(has("MARK 005:40:00.5 Barnard F 18000 0.5 11000 -1200 32767 -32768"));
    EXPECT_TRUE(has("APRIORI PREVIOUS 2"));
    EXPECT_TRUE(has("ELLIPSOID 6378 6377 6356"));
    EXPECT_TRUE(has("ELLIPSOID SPHERE 1737.4"));
    EXPECT_TRUE(has("APRIORI PREVIOUS"));
    EXPECT_TRUE(has("MARK 070:10:00 45 N 25567 1"));
    EXPECT_FALSE(has("LIMITS 60 30"));  // the defaults are not written
}

TEST(DeckWriter, WritesTimesThatReadBackExactly) {
    deck::Deck d = read(every_card_deck_get);
    // Times that round up to a whole minute or hour at few decimals, and one of many digits,
    // exactly; times that need more than 12 decimals to the 12th, 1e-12 s.
    const double exact[] = {59.99999, 12345.678901234567, 86399.5, 3599.0 + 0.999999, -0.5};
    const double to_picoseconds[] = {3599.9999999999995, 7.25e-7, 1.0 / 3.0};
    for (const double clock : exact) {
        d.vector.epoch.clock_s = clock;
        d.vector.epoch.tt_s = astro::tt_from_get(d.liftoff->tt_s, clock);
        EXPECT_EQ(read(deck::write_deck(d)).vector.epoch.clock_s, clock) << clock;
    }
    for (const double clock : to_picoseconds) {
        d.vector.epoch.clock_s = clock;
        d.vector.epoch.tt_s = astro::tt_from_get(d.liftoff->tt_s, clock);
        EXPECT_NEAR(read(deck::write_deck(d)).vector.epoch.clock_s, clock, sh::test::tol::last_decimal(12))
            << clock;
    }
}

namespace {

deck::CardTime card_time(const deck::Deck& d, double clock_s) {
    deck::CardTime t;
    t.clock_s = clock_s;
    t.base = d.times;
    t.tt_s = d.times == deck::TimeBase::gmt ? astro::tt_from_gmt_clock(d.date_zero, clock_s)
                                            : astro::tt_from_get(d.liftoff->tt_s, clock_s);
    return t;
}

// A deck of arbitrary doubles everywhere a card takes a number.
deck::Deck random_deck(sh::test::Random& rng, deck::TimeBase base) {
    deck::Deck d;
    d.title = "RANDOM";
    d.date_zero = {1969, 7, 16};
    d.times = base;
    if (base == deck::TimeBase::get) {
        const double clock = 13 * 3600.0 + rng.uniform(0.0, 3600.0);
        d.liftoff = deck::CardTime{clock, deck::TimeBase::gmt, astro::tt_from_gmt_clock(d.date_zero, clock)};
    }
    d.brcs_year = rng.uniform(1969.0, 1971.0);
    d.earth_radius_unit_km = rng.uniform(6378.0, 6379.0);
    d.dut1_s = rng.uniform(-0.9, 0.9);
    d.shaft_offset_rad = rng.uniform(30.0, 35.0) * deg;
    d.vector.body = astro::Body::earth;
    d.vector.epoch = card_time(d, rng.uniform(0.0, 1e5));
    d.vector.r_er = rng.unit_vector() * rng.uniform(3.0, 60.0);
    d.vector.v_er_per_hr = rng.unit_vector() * rng.uniform(0.1, 2.0);
    d.refsmmat = Eigen::Quaterniond(Eigen::Vector4d(rng.unit_vector().x(), rng.unit_vector().y(),
                                                    rng.unit_vector().z(), rng.uniform(-1.0, 1.0))
                                        .normalized())
                     .toRotationMatrix();
    astro::Star star;
    star.name = "RANDOMSTAR";
    star.ra_rad = rng.uniform(0.0, 360.0) * deg;
    star.dec_rad = rng.uniform(-89.0, 89.0) * deg;
    star.pm_ra_rad_per_year = rng.uniform(-1e-8, 1e-8);
    star.pm_dec_rad_per_year = rng.uniform(-1e-8, 1e-8);
    star.parallax_arcsec = rng.uniform(0.0, 0.5);
    d.stars.push_back({0, star});
    astro::Star vec;
    vec.name = "RANDOMVEC";
    vec.u_brcs = rng.unit_vector();
    d.stars.push_back({0, vec});

    deck::Batch b;
    b.name = "RANDOM1";
    b.body = astro::Body::earth;
    b.ellipsoid = {"CUSTOM", rng.uniform(6370.0, 6380.0), rng.uniform(6370.0, 6380.0),
                   rng.uniform(6350.0, 6360.0)};
    b.apriori = {false,
                 0,
                 rng.uniform(10.0, 40.0),
                 rng.uniform(-0.1, 0.1),
                 rng.uniform(1.0, 10.0),
                 rng.uniform(0.01, 0.2),
                 rng.uniform(-0.9, 0.9)};
    b.trunnion_sigma_mrad = rng.uniform(0.01, 0.1);
    b.iterations = 5;
    b.methods = deck::MethodSelection::trunnion;  // some marks have no shaft and gimbal angles
    b.max_observations = 60;
    b.max_span_hours = rng.uniform(30.0, 40.0);
    double clock = d.vector.epoch.clock_s + (base == deck::TimeBase::get ? -5000.0 : 100.0);
    const char* stars[] = {"15", "1", "Sirius", "RANDOMSTAR", "randomvec", "45"};
    for (int i = 0; i < 24; ++i) {
        clock += rng.uniform(1.0, 3000.0);
        deck::Mark m;
        m.time = card_time(d, clock);
        m.star = stars[i % 6];
        m.horizon = rng.coin() ? sh::geometry::Horizon::near : sh::geometry::Horizon::far;
        m.weight = i % 5 == 0 ? 1.0 : rng.uniform(0.0, 2.0);
        if (i % 3 == 0) {  // a machine mark
            deck::MarkCounts c;
            c.trunnion = static_cast<long>(rng.uniform(-7200.0, 25567.0));
            m.trunnion_rad = sh::geometry::cdu::trunnion_rad(c.trunnion);
            if (i % 2 == 0) {
                c.shaft = static_cast<long>(rng.uniform(-32768.0, 32767.0));
                c.inner = static_cast<long>(rng.uniform(-32768.0, 32767.0));
                c.middle = static_cast<long>(rng.uniform(-32768.0, 32767.0));
                c.outer = static_cast<long>(rng.uniform(-32768.0, 32767.0));
                m.optics = deck::OpticsReadout{
                    sh::geometry::cdu::shaft_rad(*c.shaft),
                    {sh::geometry::cdu::gimbal_rad(*c.inner), sh::geometry::cdu::gimbal_rad(*c.middle),
                     sh::geometry::cdu::gimbal_rad(*c.outer)}};
            }
            m.counts = c;
        } else {
            m.trunnion_rad = rng.uniform(0.0, 89.9) * deg;
            if (i % 2 == 0) {
                m.optics = deck::OpticsReadout{
                    rng.uniform(-2.0, 2.0) * constants::pi,
                    {rng.uniform(0.0, 2.0) * constants::pi, rng.uniform(-0.4, 0.4) * constants::pi,
                     rng.uniform(0.0, 2.0) * constants::pi}};
            }
        }
        b.marks.push_back(m);
    }
    d.batches.push_back(b);
    return d;
}

}  // namespace

TEST(DeckWriter, RoundTripsRandomDecksOfArbitraryDoubles) {
    sh::test::Random rng(20240611);
    for (int trial = 0; trial < 20; ++trial) {
        SCOPED_TRACE("trial " + std::to_string(trial));
        for (const auto base : {deck::TimeBase::gmt, deck::TimeBase::get}) {
            expect_round_trip(random_deck(rng, base), arbitrary_doubles);
        }
    }
}

TEST(DeckWriter, SaysWhenItShortensACard) {
    sh::test::Random rng(7);
    const std::string text = deck::write_deck(random_deck(rng, deck::TimeBase::gmt));
    const auto lines = lines_of(text);
    int shortened = 0;
    for (std::size_t i = 0; i + 1 < lines.size(); ++i) {
        if (lines[i].rfind("* write_deck: next card shortened to 80 columns, ", 0) == 0) ++shortened;
    }
    EXPECT_GT(shortened, 0);
    // A card of short numbers is never shortened.
    const std::string example = deck::write_deck(read(every_card_deck_get));
    EXPECT_EQ(example.find("* write_deck"), std::string::npos);
}

TEST(DeckWriter, RefusesWhatNoCardCanHold) {
    deck::Deck d = read(every_card_deck_get);
    d.stars[1].star.name = "TWO WORDS";
    sh::test::expect_error([&] { deck::write_deck(d); }, sh::ErrorCode::invalid_argument, "without blanks");
    d = read(every_card_deck_get);
    d.title = std::string(80, 'T');
    sh::test::expect_error([&] { deck::write_deck(d); }, sh::ErrorCode::invalid_argument,
                           "does not fit in 80 columns");
    d = read(every_card_deck_get);
    d.batches[0].apriori.h_km = std::nan("");
    sh::test::expect_error([&] { deck::write_deck(d); }, sh::ErrorCode::invalid_argument, "h0 is not finite");
}

TEST(DeckWriter, FullVectorCovarianceRoundTrips) {
    // A correlated covariance is written as six VECCOV rows and read back to 1e-12.
    deck::Deck d = read(every_card_deck_get);
    Eigen::Matrix<double, 6, 6> c = Eigen::Matrix<double, 6, 6>::Identity();
    c(0, 1) = c(1, 0) = 0.3;
    c(2, 5) = c(5, 2) = -0.5e-3;  // correlation -0.5 once the velocity block is scaled
    c.bottomRightCorner<3, 3>() *= 1e-6;
    d.vector_covariance = c;
    const std::string text = deck::write_deck(d);
    EXPECT_NE(text.find("VECCOV 6 "), std::string::npos);
    const deck::Deck back = read(text);
    ASSERT_TRUE(back.vector_covariance);
    EXPECT_LE((*back.vector_covariance - c).cwiseAbs().maxCoeff(), sh::test::tol::round_trip);
}
