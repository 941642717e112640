// The deck reader on good decks: every card, the defaults, times against the time scales by
// hand, machine marks against the CDU formulas, sorting, user stars, WGS84 from GeographicLib.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <GeographicLib/Constants.hpp>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace deck = sh::deck;
namespace astro = sh::astro;
namespace constants = sh::constants;

namespace {

const auto& catalog = sh::test::bundled_catalog;

const std::string decks_dir = STARHORIZON_TEST_DECKS_DIR;

// A deck of the header cards given plus a minimal Earth batch of the marks given.
std::string minimal_deck(const std::string& header_extra = "", const std::string& batch_extra = "",
                         const std::string& marks = "OBS 005:30:00.000 15 N 31.25 1\n") {
    return "DATE 1968-12-21\n"
           "VECTOR 005:00:00.000 EARTH\n"
           "POSITION 4.1083 -3.2071 -1.6512\n"
           "VELOCITY 1.0236 -0.7142 -0.4059\n" +
           header_extra +
           "BATCH TLC1\n"
           "BODY EARTH\n"
           "APRIORI 24.0 0.0 10.0 0.1 0.0\n"
           "SIGMA 0.05\n"
           "ITERATIONS 5\n"
           "METHOD 1\n" +
           batch_extra + marks + "END\n";
}

// `text` with its first `from` replaced by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) throw std::logic_error("'" + from + "' not in the deck");
    return text.replace(at, from.size(), to);
}

deck::Deck read(const std::string& text) {
    return deck::read_deck(text, "test.deck", catalog());
}

constexpr double deg = constants::deg_to_rad;

}  // namespace

TEST(DeckReader, ReadsTheExampleDeckCardByCard) {
    const deck::Deck d = deck::read_deck_file(decks_dir + "/good/translunar-earth.deck", catalog());
    EXPECT_EQ(d.source, "translunar-earth.deck");
    EXPECT_EQ(d.cards.size(), 38u);
    EXPECT_EQ(d.cards[2].number, 3);
    EXPECT_EQ(d.cards[2].text, "TITLE APOLLO 8 TLC STAR-HORIZON BATCH 1 (TEST DECK)");
    EXPECT_EQ(d.title, "APOLLO 8 TLC STAR-HORIZON BATCH 1 (TEST DECK)");
    EXPECT_EQ(d.date_zero.year, 1968);
    EXPECT_EQ(d.date_zero.month, 12);
    EXPECT_EQ(d.date_zero.day, 21);
    ASSERT_TRUE(d.liftoff);
    EXPECT_EQ(d.liftoff->clock_s, 12 * 3600.0 + 51 * 60.0);
    EXPECT_EQ(d.times, deck::TimeBase::get);
    ASSERT_TRUE(d.brcs_year);
    EXPECT_EQ(*d.brcs_year, 1969.0);
    EXPECT_EQ(d.earth_radius_unit_km, 6378.166);
    EXPECT_EQ(d.dut1_s, 0.0);
    EXPECT_FALSE(d.ephemeris_path);
    EXPECT_EQ(d.shaft_offset_rad, constants::optics_shaft_offset_note_rad);

    EXPECT_EQ(d.vector.card, 13);
    EXPECT_EQ(d.vector.body, astro::Body::earth);
    EXPECT_EQ(d.vector.epoch.clock_s, 5 * 3600.0);
    EXPECT_EQ(d.vector.epoch.base, deck::TimeBase::get);
    EXPECT_EQ(d.vector.r_er, Eigen::Vector3d(4.1083, -3.2071, -1.6512));
    EXPECT_EQ(d.vector.v_er_per_hr, Eigen::Vector3d(1.0236, -0.7142, -0.4059));
    ASSERT_TRUE(d.refsmmat);
    Eigen::Matrix3d refsmmat;
    refsmmat << 0.6, 0.8, 0.0, -0.8, 0.6, 0.0, 0.0, 0.0, 1.0;
    EXPECT_EQ(*d.refsmmat, refsmmat);

    ASSERT_EQ(d.stars.size(), 1u);
    EXPECT_EQ(d.stars[0].card, 23);
    EXPECT_EQ(d.stars[0].star.name, "TESTSTAR");
    ASSERT_TRUE(d.stars[0].star.u_brcs);
    EXPECT_EQ(*d.stars[0].star.u_brcs, Eigen::Vector3d(0.6, 0.0, 0.8));

    ASSERT_EQ(d.batches.size(), 1u);
    const deck::Batch& b = d.batches[0];
    EXPECT_EQ(b.card, 25);
    EXPECT_EQ(b.name, "TLC1");
    EXPECT_EQ(b.body, astro::Body::earth);
    EXPECT_EQ(b.ellipsoid.name, "FISCHER");
    EXPECT_EQ(b.ellipsoid.a_km, constants::fischer1960_equatorial_km);
    EXPECT_EQ(b.ellipsoid.b_km, constants::fischer1960_equatorial_km);
    EXPECT_EQ(b.ellipsoid.c_km, constants::fischer1960_polar_km);
    EXPECT_FALSE(b.apriori.from_previous);
    EXPECT_EQ(b.apriori.h_km, 24.0);
    EXPECT_EQ(b.apriori.bias_mrad, 0.0);
    EXPECT_EQ(b.apriori.sigma_h_km, 10.0);
    EXPECT_EQ(b.apriori.sigma_bias_mrad, 0.1);
    EXPECT_EQ(b.apriori.rho, 0.0);
    EXPECT_EQ(b.trunnion_sigma_mrad, 0.05);
    EXPECT_EQ(b.iterations, 5);
    EXPECT_EQ(b.methods, deck::MethodSelection::both);
    EXPECT_EQ(b.max_observations, deck::default_max_observations);
    EXPECT_EQ(b.max_span_hours, deck::default_max_span_hours);

    ASSERT_EQ(b.marks.size(), 5u);
    const deck::Mark& m = b.marks[0];
    EXPECT_EQ(m.card, 33);
    EXPECT_EQ(m.time.clock_s, 5.5 * 3600.0);
    EXPECT_EQ(m.star, "15");
    EXPECT_EQ(m.horizon, sh::geometry::Horizon::near);
    EXPECT_EQ(m.trunnion_rad, 31.25 * deg);
    EXPECT_EQ(m.weight, 1.0);
    ASSERT_TRUE(m.optics);
    EXPECT_EQ(m.optics->shaft_rad, 122.5 * deg);
    EXPECT_EQ(m.optics->gimbals.inner_rad, 345.2 * deg);
    EXPECT_EQ(m.optics->gimbals.middle_rad, 12.3 * deg);
    EXPECT_EQ(m.optics->gimbals.outer_rad, 7.8 * deg);
    EXPECT_FALSE(m.counts);
    EXPECT_EQ(b.marks[2].star, "Sirius");
    EXPECT_EQ(b.marks[2].horizon, sh::geometry::Horizon::far);
    EXPECT_TRUE(b.marks[3].counts);
    EXPECT_EQ(b.marks[4].star, "TESTSTAR");
    EXPECT_EQ(b.marks[4].weight, 0.5);
    EXPECT_TRUE(d.notes.empty());
}

TEST(DeckReader, TakesTheDefaults) {
    const deck::Deck d = read(minimal_deck());
    EXPECT_EQ(d.title, "");
    EXPECT_FALSE(d.liftoff);
    EXPECT_EQ(d.times, deck::TimeBase::gmt);
    EXPECT_FALSE(d.brcs_year);  // nearest the first mark, chosen by the processor
    EXPECT_EQ(d.earth_radius_unit_km, constants::earth_radius_unit_km);
    EXPECT_EQ(d.dut1_s, 0.0);
    EXPECT_FALSE(d.ephemeris_path);
    EXPECT_EQ(d.shaft_offset_rad, constants::optics_shaft_offset_note_rad);
    EXPECT_FALSE(d.refsmmat);
    EXPECT_TRUE(d.stars.empty());
    const deck::Batch& b = d.batches.at(0);
    EXPECT_EQ(b.ellipsoid.name, "FISCHER");
    EXPECT_EQ(b.ellipsoid.c_km, constants::fischer1960_polar_km);
    EXPECT_EQ(b.max_observations, 60);
    EXPECT_EQ(b.max_span_hours, 30.0);
    EXPECT_FALSE(b.marks.at(0).optics);
    EXPECT_FALSE(b.marks.at(0).counts);

    const deck::Deck moon = read(replaced(minimal_deck(), "BODY EARTH", "BODY MOON"));
    EXPECT_EQ(moon.batches.at(0).body, astro::Body::moon);
    EXPECT_EQ(moon.batches.at(0).ellipsoid.name, "SPHERE");
    EXPECT_EQ(moon.batches.at(0).ellipsoid.a_km, constants::moon_radius_km);
    EXPECT_EQ(moon.batches.at(0).ellipsoid.c_km, constants::moon_radius_km);
}

TEST(DeckReader, GmtTimesCountFromZeroHoursOfTheDate) {
    const deck::Deck d = read(minimal_deck("", "", "OBS 029:30:00.250 15 N 31.25 1\n"));
    const astro::CalendarDate zero{1968, 12, 21};
    EXPECT_EQ(d.vector.epoch.tt_s, astro::tt_from_gmt_clock(zero, 5 * 3600.0));
    const deck::Mark& m = d.batches.at(0).marks.at(0);
    EXPECT_EQ(m.time.base, deck::TimeBase::gmt);
    EXPECT_EQ(m.time.clock_s, 29 * 3600.0 + 30 * 60.0 + 0.25);
    // 29 h from time zero is 05:30:00.25 UTC on 1968-12-22.
    EXPECT_EQ(m.time.tt_s, astro::tt_from_utc({{1968, 12, 22}, 5 * 3600.0 + 30 * 60.0 + 0.25}));
}

TEST(DeckReader, GetTimesCountSiSecondsFromLiftoff) {
    const deck::Deck d = read(minimal_deck("LIFTOFF 012:51:00.000\nTIMES get\n", "",
                                           "OBS 003:10:20.500 15 N 31.25 1\nOBS -000:10:00 16 N 30 1\n"));
    const double liftoff_tt = astro::tt_from_gmt_clock({1968, 12, 21}, 12 * 3600.0 + 51 * 60.0);
    ASSERT_TRUE(d.liftoff);
    EXPECT_EQ(d.liftoff->base, deck::TimeBase::gmt);
    EXPECT_EQ(d.liftoff->tt_s, liftoff_tt);
    EXPECT_EQ(d.vector.epoch.tt_s, astro::tt_from_get(liftoff_tt, 5 * 3600.0));
    const auto& marks = d.batches.at(0).marks;
    // Sorted: the mark before liftoff (negative GET) comes first.
    EXPECT_EQ(marks.at(0).time.clock_s, -600.0);
    EXPECT_EQ(marks.at(0).time.tt_s, liftoff_tt - 600.0);
    EXPECT_EQ(marks.at(1).time.base, deck::TimeBase::get);
    EXPECT_EQ(marks.at(1).time.tt_s, astro::tt_from_get(liftoff_tt, 3 * 3600.0 + 10 * 60.0 + 20.5));
}

TEST(DeckReader, MachineMarksFollowTheCduFormulas) {
    const deck::Deck d = read(minimal_deck(
        "REFSMMAT 1 1 0 0\nREFSMMAT 2 0 1 0\nREFSMMAT 3 0 0 1\n", "",
        "MARK 005:30:00.000 15 N 18000 1 11000 -1200 32767 -32768\nMARK 005:40:00.000 16 F -7200 1\n"));
    const auto& marks = d.batches.at(0).marks;
    const double trunnion_count = 2.0 * constants::pi / 131072.0;
    const double angle_count = 2.0 * constants::pi / 32768.0;
    EXPECT_DOUBLE_EQ(marks[0].trunnion_rad, (18000 + 7200) * trunnion_count);
    ASSERT_TRUE(marks[0].optics);
    EXPECT_DOUBLE_EQ(marks[0].optics->shaft_rad, 11000 * angle_count);
    EXPECT_DOUBLE_EQ(marks[0].optics->gimbals.inner_rad, -1200 * angle_count);
    EXPECT_DOUBLE_EQ(marks[0].optics->gimbals.middle_rad, 32767 * angle_count);
    EXPECT_DOUBLE_EQ(marks[0].optics->gimbals.outer_rad, -32768 * angle_count);
    ASSERT_TRUE(marks[0].counts);
    EXPECT_EQ(marks[0].counts->trunnion, 18000);
    EXPECT_EQ(marks[0].counts->shaft, 11000);
    EXPECT_EQ(marks[0].counts->inner, -1200);
    EXPECT_EQ(marks[0].counts->middle, 32767);
    EXPECT_EQ(marks[0].counts->outer, -32768);
    EXPECT_EQ(marks[1].trunnion_rad, 0.0);  // -7200 counts: TA = 0
    EXPECT_FALSE(marks[1].optics);
    ASSERT_TRUE(marks[1].counts);
    EXPECT_FALSE(marks[1].counts->shaft);
}

TEST(DeckReader, SortsMarksIntoTimeOrderAndSaysSo) {
    const deck::Deck d = read(minimal_deck("", "",
                                           "OBS 005:30:00 15 N 31 1\n"     // card 11
                                           "OBS 005:10:00 16 N 32 1\n"     // card 12, early
                                           "OBS 005:40:00 17 N 33 1\n"     // card 13
                                           "OBS 005:35:00 20 N 34 1\n"));  // card 14, early
    const auto& marks = d.batches.at(0).marks;
    ASSERT_EQ(marks.size(), 4u);
    EXPECT_EQ(marks[0].card, 12);
    EXPECT_EQ(marks[1].card, 11);
    EXPECT_EQ(marks[2].card, 14);
    EXPECT_EQ(marks[3].card, 13);
    ASSERT_EQ(d.notes.size(), 1u);
    EXPECT_EQ(d.notes[0].card, 5);
    EXPECT_EQ(d.notes[0].text,
              "batch 'TLC1': cards 12 and 14 were out of time order; the marks are sorted by time");
}

TEST(DeckReader, FindsUserStarsByName) {
    const deck::Deck d = read(
        minimal_deck("STAR Barnard 269.452 4.6933 -798.58 10328.12 548.31\nSTARVEC Probe 0 0.6 0.8\n", "",
                     "OBS 005:30:00 barnard N 31 1\nOBS 005:40:00 PROBE F 32 1\nOBS 005:50:00 1 N 33 1\n"
                     "OBS 006:00:00 01 N 34 1\nOBS 006:10:00 alpheratz N 35 1\n"));
    ASSERT_EQ(d.stars.size(), 2u);
    const astro::Star& barnard = d.stars[0].star;
    EXPECT_EQ(barnard.name, "Barnard");
    EXPECT_TRUE(barnard.code.empty());
    EXPECT_EQ(barnard.ra_rad, 269.452 * deg);
    EXPECT_EQ(barnard.dec_rad, 4.6933 * deg);
    // The card carries mu_alpha* = dRA/dt cos(dec), as the catalog file: dRA/dt is kept.
    const double mas = constants::arcsec_to_rad / 1e3;
    EXPECT_REL_NEAR(barnard.pm_ra_rad_per_year, -798.58 * mas / std::cos(4.6933 * deg),
                    sh::test::tol::closed_form);
    EXPECT_REL_NEAR(barnard.pm_dec_rad_per_year, 10328.12 * mas, sh::test::tol::closed_form);
    EXPECT_EQ(barnard.parallax_arcsec, 0.54831);
    const astro::StarCatalog with_user = deck::catalog_with_user_stars(catalog(), d);
    EXPECT_EQ(with_user.stars().size(), catalog().stars().size() + 2);
    ASSERT_NE(with_user.find("BARNARD"), nullptr);
    ASSERT_NE(with_user.find("probe"), nullptr);
    ASSERT_TRUE(with_user.find("probe")->u_brcs);
    EXPECT_EQ(catalog().find("Probe"), nullptr);
    const auto& marks = d.batches.at(0).marks;
    EXPECT_EQ(marks[0].star, "barnard");                                      // as keyed
    EXPECT_EQ(with_user.find(marks[2].star), with_user.find(marks[3].star));  // "1" and "01"
    EXPECT_EQ(with_user.find(marks[4].star)->code, "01");
}

TEST(DeckReader, TakesWgs84FromGeographicLib) {
    const deck::Deck d = read(minimal_deck("", "ELLIPSOID wgs84\n"));
    const deck::EllipsoidSpec& e = d.batches.at(0).ellipsoid;
    const double a_km = GeographicLib::Constants::WGS84_a() / 1000.0;
    const double f = GeographicLib::Constants::WGS84_f();
    EXPECT_EQ(e.name, "WGS84");
    EXPECT_EQ(e.a_km, 6378.137);
    EXPECT_EQ(e.b_km, a_km);
    EXPECT_REL_NEAR(e.c_km, a_km * (1.0 - f), sh::test::tol::closed_form);
    EXPECT_NEAR(e.c_km, 6356.752314245, sh::test::tol::last_decimal(9));
}

TEST(DeckReader, ReadsEveryOtherCardForm) {
    const std::string text =
        "* every card in its other forms\r\n"
        "title   Spaced   title  \r\n"
        "date 1969-07-16\r\n"
        "Liftoff 13:32:00\r\n"
        "BRCS 1970.0\r\n"
        "ERADIUS 6378.137\r\n"
        "UT1UTC -0.25\r\n"
        "EPHEMERIS de421 excerpt.bsp\r\n"
        "OPTICS flight\r\n"
        "VECTOR 100:00:00 moon\r\n"
        "POSITION 1e1 -2.5E-1 +3\r\n"
        "VELOCITY .5 0 -0\r\n"
        "BATCH A\r\n"
        "BODY moon\r\n"
        "ELLIPSOID SPHERE 1737.4\r\n"
        "APRIORI 20 0.01 0 0 0\r\n"
        "SIGMA 0.05\r\n"
        "ITERATIONS 100\r\n"
        "METHOD 1\r\n"
        "LIMITS 61 48.5\r\n"
        "OBS 100:30:00 15 f 31.25 0\r\n"
        "BATCH B\r\n"
        "BODY EARTH\r\n"
        "ELLIPSOID 6378 6377 6356\r\n"
        "APRIORI PREVIOUS 1\r\n"
        "SIGMA 0.05\r\n"
        "ITERATIONS 1\r\n"
        "METHOD 1\r\n"
        "OBS 101:30:00 15 N 31.25 1\r\n"
        "BATCH C\r\n"
        "BODY EARTH\r\n"
        "APRIORI previous\r\n"
        "SIGMA 0.05\r\n"
        "ITERATIONS 1\r\n"
        "METHOD 1\r\n"
        "OBS 102:30:00 15 N 31.25 1\r\n"
        "   * an indented comment\r\n"
        "end\r\n"
        "* comments and blank lines may follow the END card\r\n"
        "\r\n";
    const deck::Deck d = deck::read_deck(text, "forms.deck", catalog(), "/decks/apollo11");
    EXPECT_EQ(d.cards.size(), 40u);
    EXPECT_EQ(d.title, "Spaced   title");
    EXPECT_EQ(d.cards.at(1).text, "title   Spaced   title  ");  // CR stripped
    EXPECT_EQ(d.liftoff->clock_s, 13 * 3600.0 + 32 * 60.0);
    EXPECT_EQ(*d.brcs_year, 1970.0);
    EXPECT_EQ(d.earth_radius_unit_km, 6378.137);
    EXPECT_EQ(d.dut1_s, -0.25);
    EXPECT_EQ(*d.ephemeris_path, "/decks/apollo11/de421 excerpt.bsp");
    EXPECT_EQ(d.shaft_offset_rad, constants::optics_shaft_offset_flight_rad);
    EXPECT_EQ(d.vector.body, astro::Body::moon);
    EXPECT_EQ(d.vector.r_er, Eigen::Vector3d(10.0, -0.25, 3.0));
    EXPECT_EQ(d.vector.v_er_per_hr, Eigen::Vector3d(0.5, 0.0, 0.0));
    ASSERT_EQ(d.batches.size(), 3u);
    EXPECT_EQ(d.batches[0].ellipsoid.name, "SPHERE");
    EXPECT_EQ(d.batches[0].ellipsoid.b_km, 1737.4);
    EXPECT_EQ(d.batches[0].apriori.sigma_h_km, 0.0);
    EXPECT_EQ(d.batches[0].iterations, 100);
    EXPECT_EQ(d.batches[0].max_observations, 61);
    EXPECT_EQ(d.batches[0].max_span_hours, 48.5);
    EXPECT_EQ(d.batches[0].marks[0].horizon, sh::geometry::Horizon::far);
    EXPECT_EQ(d.batches[0].marks[0].weight, 0.0);
    EXPECT_EQ(d.batches[1].ellipsoid.name, "CUSTOM");
    EXPECT_EQ(d.batches[1].ellipsoid.b_km, 6377.0);
    EXPECT_TRUE(d.batches[1].apriori.from_previous);
    EXPECT_EQ(d.batches[1].apriori.previous_method, 1);
    EXPECT_TRUE(d.batches[2].apriori.from_previous);
    EXPECT_EQ(d.batches[2].apriori.previous_method, 0);

    // An absolute path stays as it is; an OPTICS angle in degrees.
    const deck::Deck e = deck::read_deck(minimal_deck("EPHEMERIS /data/de440.bsp\nOPTICS 32.5\n"), "e.deck",
                                         catalog(), "/decks");
    EXPECT_EQ(*e.ephemeris_path, "/data/de440.bsp");
    EXPECT_EQ(e.shaft_offset_rad, 32.5 * deg);
}

TEST(DeckReader, LimitsCardRaisesTheBatchLimits) {
    std::string marks;
    for (int i = 0; i < 61; ++i)
        marks += "OBS 005:" + std::to_string(10 + i / 60) + ":" + (i % 60 < 10 ? "0" : "") +
                 std::to_string(i % 60) + " 15 N 31 1\n";
    marks += "OBS 040:00:00 15 N 31 1\n";
    EXPECT_THROW(read(minimal_deck("", "", marks)), sh::Error);
    const deck::Deck d = read(minimal_deck("", "LIMITS 62 36\n", marks));
    EXPECT_EQ(d.batches.at(0).marks.size(), 62u);
}

TEST(DeckReader, RejectsTheWholeDeckWithBadInput) {
    sh::test::expect_error([] { read(minimal_deck("", "", "OBS 005:30:00 15 N x12.5 1\n")); },
                           sh::ErrorCode::bad_input,
                           "test.deck: card 11, field 4 (trunnion angle): 'x12.5' is not a number");
}

TEST(DeckReader, ReadsFilesWithTheirNameAsSource) {
    sh::test::expect_error([] { deck::read_deck_file(decks_dir + "/no-such.deck", catalog()); },
                           sh::ErrorCode::io, "no-such.deck");
    sh::test::expect_error([] { deck::read_deck_file(decks_dir, catalog()); }, sh::ErrorCode::io, "folder");
    // A relative EPHEMERIS path is resolved against the deck file's folder.
    const auto folder = std::filesystem::temp_directory_path() / "starhorizon_deck_reader_test";
    std::filesystem::create_directories(folder);
    const auto path = folder / "relative.deck";
    std::ofstream(path) << minimal_deck("EPHEMERIS ephem/de421.bsp\n");
    const deck::Deck d = deck::read_deck_file(path.string(), catalog());
    EXPECT_EQ(d.source, "relative.deck");
    EXPECT_EQ(*d.ephemeris_path, (folder / "ephem/de421.bsp").string());
    std::filesystem::remove_all(folder);
}

TEST(DeckReader, ACutDeckIsCaughtAnywhereInItsLastCards) {
    // Cut a bundled deck anywhere from the start of its last mark to the end: without its END
    // card the deck is rejected ("may be truncated"), however much of the mark survives (a cut
    // inside a number leaves a valid number). Only the END card's own line end may go.
    for (const char* name : {"apollo8-translunar", "apollo8-sequential", "apollo10-lunar-approach",
                             "apollo8-machine-marks", "apollo8-uncertain-vector"}) {
        std::ifstream in(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name + ".deck",
                         std::ios::binary);
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        ASSERT_EQ(text.substr(text.size() - 4), "END\n") << name;
        const std::size_t last_mark = text.rfind('\n', text.size() - 6) + 1;
        for (std::size_t cut = last_mark; cut < text.size() - 1; ++cut) {
            try {
                (void)deck::read_deck(text.substr(0, cut), name, catalog());
                ADD_FAILURE() << name << " cut at byte " << cut << " was read";
            } catch (const sh::Error& e) {
                EXPECT_NE(std::string(e.what()).find("no END card: the deck may be truncated"),
                          std::string::npos)
                    << name << " cut at " << cut << ": " << e.what();
            }
        }
        EXPECT_NO_THROW((void)deck::read_deck(text.substr(0, text.size() - 1), name, catalog()));
    }
}

TEST(DeckReader, StopsAtTheFirstSignThatTheInputIsNoDeck) {
    // A NUL byte (a binary file), a JSON scenario, an endless line: one message each.
    sh::test::expect_error([] { read(std::string("DATE 1968-12-21\n") + std::string(4096, '\0')); },
                           sh::ErrorCode::bad_input,
                           "test.deck: card 2, column 1: byte 0x00 (NUL): this is not a text file");
    try {
        read(std::string("DATE 1968-12-21\nTITLE x\0y\n", 26) + "BODY\tEARTH\n");
    } catch (const sh::Error& e) {
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one message: " << e.what();
    }
    sh::test::expect_error([] { read("  {\n \"title\": \"a scenario\"\n}\n"); }, sh::ErrorCode::bad_input,
                           "test.deck: this is JSON, not a deck of cards");
    sh::test::expect_error([] { read(std::string(10000000, 'A')); }, sh::ErrorCode::bad_input,
                           "test.deck: card 1: 10000000 columns, more than the 80 a card may have");
}

TEST(DeckReader, ListsTheFirstHundredProblemsThenHowManyMore) {
    std::string text = replaced(minimal_deck(), "END\n", "");
    for (int i = 0; i < 5000; ++i) text += "FROB " + std::to_string(i) + "\n";
    text += "END\n";
    try {
        read(text);
        FAIL() << "read";
    } catch (const sh::Error& e) {
        const std::string message = e.what();
        EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 100);  // 100 problems and one more line
        EXPECT_EQ(message.rfind("test.deck: card 12 (FROB): 'FROB' is not a card keyword", 0), 0U)
            << message.substr(0, 200);
        EXPECT_NE(message.find("test.deck: card 111 (FROB)"), std::string::npos);
        EXPECT_EQ(message.find("card 112 (FROB)"), std::string::npos);
        EXPECT_NE(message.find("test.deck: and 4900 more problems (the first 100 are listed)"),
                  std::string::npos)
            << message.substr(message.rfind('\n'));
    }
}

TEST(DeckReader, EndClosesTheDeck) {
    sh::test::expect_error(
        [] { read(minimal_deck() + "OBS 005:40:00.000 15 N 31.25 1\n"); }, sh::ErrorCode::bad_input,
        "test.deck: card 13 (OBS): a card after the END card (card 12): END closes the deck");
    sh::test::expect_error([] { read(replaced(minimal_deck(), "END\n", "END NOW\n")); },
                           sh::ErrorCode::bad_input,
                           "test.deck: card 12 (END): END takes no fields (1 given)");
    sh::test::expect_error([] { read(replaced(minimal_deck(), "END\n", "")); }, sh::ErrorCode::bad_input,
                           "test.deck: no END card: the deck may be truncated");
}
