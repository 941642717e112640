// A deck's CSM states from a trajectory file (TRAJECTORY): the bundled decks processed on an OEM
// of their own predicted trajectory give the same h and bT (and solved vector) as with the
// integrated VECTOR, to the interpolation's error; every instant the deck reads is covered, or
// the card, the file and the time are named.
#include <erfa.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "support.hpp"

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;
namespace sp = starhorizon::processing;
namespace a = starhorizon::astro;

namespace {

std::string read_text(const std::string& path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string deck_path(const std::string& name) {
    return std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name;
}

// A TDB instant as an OEM epoch (ERFA eraD2dtf: the calendar of a scale without leap seconds).
std::string tdb_epoch(double tdb_s) {
    int y = 0, m = 0, d = 0, hmsf[4];
    if (eraD2dtf("TDB", 6, a::j2000_jd, tdb_s / a::seconds_per_day, &y, &m, &d, hmsf) != 0)
        ADD_FAILURE() << "eraD2dtf";
    char out[64];
    std::snprintf(out, sizeof out, "%04d-%02d-%02dT%02d:%02d:%02d.%06d", y, m, d, hmsf[0], hmsf[1], hmsf[2],
                  hmsf[3]);
    return out;
}

// The deck's own predicted trajectory (its VECTOR integrated over every batch) as an OEM: ICRF,
// TDB, Hermite of degree 7, a state every `step_s` from `margin_s` before the first instant the
// deck reads to as far after the last; with `gap`, the middle hour of the first batch left out
// (two segments).
std::string oem_of_deck(const sh::deck::Deck& deck, double step_s = 60.0, double margin_s = 600.0,
                        std::optional<std::pair<double, double>> gap_tt_s = std::nullopt) {
    const a::PredictorEnvironment env = sp::deck_environment(deck, {});
    const sh::deck::TimeSpan span = sh::deck::deck_span(deck);
    const a::CsmEphemeris csm(sp::deck_vector(deck), span.first_tt_s - margin_s - 60.0,
                              span.last_tt_s + margin_s + 60.0, env);
    const Eigen::Matrix3d gcrs_from_brcs = env.brcs_from_gcrs.transpose();
    // TDB grid on whole steps.
    const double first_tdb = std::floor(a::tdb_from_tt(span.first_tt_s - margin_s) / step_s) * step_s;
    const double last_tdb = std::ceil(a::tdb_from_tt(span.last_tt_s + margin_s) / step_s) * step_s;
    std::vector<std::vector<double>> segments(1);
    for (double t = first_tdb; t <= last_tdb; t += step_s) {
        const double tt = a::tt_from_tdb(t);
        if (gap_tt_s && tt > gap_tt_s->first && tt < gap_tt_s->second) {
            if (!segments.back().empty()) segments.emplace_back();
            continue;
        }
        segments.back().push_back(t);
    }
    std::string text =
        "CCSDS_OEM_VERS = 3.0\nCREATION_DATE = 2026-12-23T00:00:00\nORIGINATOR = STARHORIZON TESTS\n";
    for (const std::vector<double>& seg : segments) {
        text += "\nMETA_START\nOBJECT_NAME = CSM\nOBJECT_ID = 1968-118A\nCENTER_NAME = " +
                std::string(deck.vector.body == a::Body::moon ? "MOON" : "EARTH") +
                "\nREF_FRAME = ICRF\nTIME_SYSTEM = TDB\nSTART_TIME = " + tdb_epoch(seg.front()) +
                "\nSTOP_TIME = " + tdb_epoch(seg.back()) +
                "\nINTERPOLATION = HERMITE\nINTERPOLATION_DEGREE = 7\nMETA_STOP\n";
        for (const double t : seg) {
            const a::StateVector s = csm.central_state_brcs(a::tt_from_tdb(t));
            const Eigen::Vector3d r = gcrs_from_brcs * s.r_km, v = gcrs_from_brcs * s.v_km_s;
            char line[256];
            std::snprintf(line, sizeof line, "%s %.9f %.9f %.9f %.12f %.12f %.12f\n", tdb_epoch(t).c_str(),
                          r.x(), r.y(), r.z(), v.x(), v.y(), v.z());
            text += line;
        }
    }
    return text;
}

// The deck with its POSITION and VELOCITY cards replaced by TRAJECTORY `file` (and its VECTOR
// card kept for its epoch, or removed).
std::string deck_on_file(const std::string& deck_text, const std::string& file, bool keep_vector) {
    std::istringstream in(deck_text);
    std::string out, line;
    while (std::getline(in, line)) {
        if (line.rfind("POSITION", 0) == 0 || line.rfind("VELOCITY", 0) == 0) continue;
        if (line.rfind("VECTOR", 0) == 0) {
            out += "TRAJECTORY " + file + "\n";
            if (!keep_vector) continue;
        }
        out += line + "\n";
    }
    return out;
}

struct Processed {
    sh::deck::Deck deck;
    sp::ProcessResult result;
};

Processed process_text(const std::string& text) {
    Processed p;
    p.deck = sh::deck::read_deck(text, "on-file.deck", sh::test::bundled_catalog());
    p.result =
        sp::process_deck(p.deck, sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), p.deck));
    return p;
}

std::string temp_file(const std::string& name, const std::string& text) {
    const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
    std::ofstream(path) << text;
    return path.string();
}

}  // namespace

// The translunar deck (h and bT, two methods) and the navigation deck (SOLVE H BIAS VECTOR, then
// APRIORI PREVIOUS) on an OEM of their own trajectory: the same h, bT, sigmas and vector as with
// the integrated VECTOR.
// - h and bT alone: the OEM's Hermite interpolation of a translunar coast at 60 s is good to well
//   under a millimetre, and h and bT agree to 1e-6 km and mrad.
// - Solving for the vector: the file's trajectory is corrected along Phi (linear in the
//   correction), where the integrated deck re-predicts each iterate: the solutions differ by the
//   map's second-order term, measured 2.6e-3 km in h (0.5 % of its sigma), 1.5 m and 2.7 mm/s in
//   the vector (its sigmas: 0.1 km, 0.1 m/s), and the force model's prediction from the file's
//   state drifts from the file by 4 cm over 8 hours (the integrations with and without the
//   variational equations take other steps).
TEST(TrajectoryFile, BundledDecksOnTheirOwnOemGiveTheSameSolutions) {
    for (const auto& [name, keep_vector] :
         {std::pair{"apollo8-translunar.deck", false}, std::pair{"apollo8-navigation.deck", true}}) {
        const std::string text = read_text(deck_path(name));
        const Processed integrated = process_text(text);
        const std::string oem = temp_file(std::string(name) + ".oem", oem_of_deck(integrated.deck));
        const Processed on_file = process_text(deck_on_file(text, oem, keep_vector));
        ASSERT_TRUE(on_file.result.trajectory_description.has_value());
        ASSERT_EQ(on_file.result.batches.size(), integrated.result.batches.size());
        for (std::size_t b = 0; b < integrated.result.batches.size(); ++b) {
            const sp::BatchRun& x = integrated.result.batches[b];
            const sp::BatchRun& y = on_file.result.batches[b];
            ASSERT_FALSE(y.error) << *y.error;
            ASSERT_TRUE(y.trajectory_drift.has_value());
            ASSERT_EQ(x.solutions.size(), y.solutions.size());
            for (std::size_t k = 0; k < x.solutions.size(); ++k) {
                const sp::State& sx = x.solutions[k].state();
                const sp::State& sy = y.solutions[k].state();
                const bool vector = sx.solves_vector();
                EXPECT_NEAR(sy.h_km(), sx.h_km(), vector ? 5e-3 : 1e-6) << name << " batch " << b;
                EXPECT_NEAR(sy.bias_mrad(), sx.bias_mrad(), vector ? 1e-5 : 1e-6) << name << " batch " << b;
                EXPECT_NEAR(std::sqrt(sy.covariance(0, 0)), std::sqrt(sx.covariance(0, 0)),
                            vector ? 1e-4 : 1e-6);
                if (vector) {
                    EXPECT_LT((sy.vector().brcs.r_km - sx.vector().brcs.r_km).norm(), 5e-3) << name;
                    EXPECT_LT((sy.vector().brcs.v_km_s - sx.vector().brcs.v_km_s).norm(), 5e-6) << name;
                }
            }
            // The file is the force model's own trajectory: the drift is the integrator's.
            EXPECT_LT(y.trajectory_drift->position_km, 1e-4) << name;
        }
        std::filesystem::remove(oem);
    }
}

// Every instant the deck reads, covered: a mark in a gap between segments, or after the file's
// end, is the deck's error naming the mark's card, the file and the time; the VECTOR body must be
// the file's center; POSITION and VELOCITY are not keyed with TRAJECTORY.
TEST(TrajectoryFile, InstantsOutsideTheFileAreNamed) {
    const std::string text = read_text(deck_path("apollo8-translunar.deck"));
    const Processed integrated = process_text(text);
    const sh::deck::Batch& first = integrated.deck.batches.front();
    const double t3 = first.marks.at(3).time.tt_s;
    const std::string gap =
        temp_file("gap.oem", oem_of_deck(integrated.deck, 60.0, 600.0, std::pair{t3 - 300.0, t3 + 300.0}));
    const std::string gap_deck = deck_on_file(text, gap, false);
    const int card = sh::deck::read_deck(gap_deck, "gap.deck", sh::test::bundled_catalog())
                         .batches.front()
                         .marks.at(3)
                         .card;
    try {
        (void)process_text(gap_deck);
        FAIL() << "no error for a mark in the gap";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        const std::string what = e.what();
        EXPECT_NE(what.find("card " + std::to_string(card) + ": the mark at " + a::format_utc(t3) +
                            " is outside the trajectory file"),
                  std::string::npos)
            << what;
        EXPECT_NE(what.find("nothing is extrapolated"), std::string::npos) << what;
        EXPECT_NE(what.find("gap.oem"), std::string::npos) << what;
        EXPECT_NE(what.find(" and "), std::string::npos) << what;  // two spans
    }
    // A file that ends before the last mark.
    std::string short_text = oem_of_deck(integrated.deck, 60.0, -3600.0 * 2);
    const std::string short_file = temp_file("short.oem", short_text);
    EXPECT_THROW((void)process_text(deck_on_file(text, short_file, false)), sh::Error);
    // POSITION with TRAJECTORY.
    std::string with_position = deck_on_file(text, gap, true);
    const std::size_t vector_line = with_position.find("\n", with_position.find("VECTOR")) + 1;
    with_position.insert(vector_line, "POSITION 1 2 3\n");
    try {
        (void)sh::deck::read_deck(with_position, "p.deck", sh::test::bundled_catalog());
        FAIL() << "no error for POSITION with TRAJECTORY";
    } catch (const sh::Error& e) {
        EXPECT_NE(std::string(e.what()).find("(POSITION): the TRAJECTORY file (card"), std::string::npos)
            << e.what();
    }
    // A VECTOR card of the other body.
    std::string moon = deck_on_file(text, gap, true);
    const std::size_t at = moon.find("EARTH", moon.find("VECTOR"));
    moon.replace(at, 5, "MOON");
    try {
        (void)process_text(moon);
        FAIL() << "no error for a VECTOR body that is not the file's center";
    } catch (const sh::Error& e) {
        EXPECT_NE(std::string(e.what()).find("(VECTOR): the vector's body is the MOON"), std::string::npos)
            << e.what();
    }
    std::filesystem::remove(gap);
    std::filesystem::remove(short_file);
}

// A scenario's "trajectory" (the bundled OEM of its own predicted trajectory, no vector): the
// sightings are made along the file, so the simulated marks are those of the scenario with its
// vector, with the same noise for the same seed, to the file's error: its epochs are written to
// the microsecond, 2 mm along a 4 km/s track, 1e-10 rad seen from 20,000 km (the OBS cards keep
// 1e-9 deg, 1.7e-11 rad).
TEST(TrajectoryFile, ScenarioSightingsAreMadeAlongTheFile) {
    const std::string source =
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/apollo8-translunar.json";
    nlohmann::json j = nlohmann::json::parse(read_text(source));
    const sh::deck::Scenario with_vector =
        sh::deck::read_scenario(j.dump(), "vector.json", sh::test::bundled_catalog());
    j.erase("vector");
    j["trajectory"] = std::string(STARHORIZON_SOURCE_DIR) + "/data/trajectories/apollo8-translunar.oem";
    const sh::deck::Scenario on_file =
        sh::deck::read_scenario(j.dump(), "file.json", sh::test::bundled_catalog());
    EXPECT_FALSE(on_file.deck.vector.given);
    const auto a_sim = sh::analysis::simulate(with_vector, 1, sh::test::bundled_catalog());
    const auto b_sim = sh::analysis::simulate(on_file, 1, sh::test::bundled_catalog());
    ASSERT_EQ(a_sim.deck.batches.size(), b_sim.deck.batches.size());
    for (std::size_t b = 0; b < a_sim.deck.batches.size(); ++b) {
        const auto& x = a_sim.deck.batches[b].marks;
        const auto& y = b_sim.deck.batches[b].marks;
        ASSERT_EQ(x.size(), y.size());
        for (std::size_t k = 0; k < x.size(); ++k) {
            EXPECT_EQ(x[k].star, y[k].star);
            EXPECT_NEAR(y[k].trunnion_rad, x[k].trunnion_rad, 2e-10) << b << " " << k;
        }
    }
    // The deck it writes reads back with its TRAJECTORY card.
    const std::string written = sh::deck::write_deck(b_sim.deck);
    EXPECT_NE(written.find("TRAJECTORY "), std::string::npos);
    EXPECT_EQ(written.find("POSITION"), std::string::npos);
    EXPECT_NO_THROW((void)sh::deck::read_deck(written, "written.deck", sh::test::bundled_catalog()));
}

// The bundled decks on files (data/trajectories/: an OEM written by `ephem --oem`, an SPK type 13
// written by SPICE from the same states, tools/make_trajectory_examples.py): the h and bT of the
// translunar deck with its integrated VECTOR, to the interpolation's error (measured 1.4e-7 km
// and 5e-10 mrad: Hermite of degree 7 on states 60 s apart).
TEST(TrajectoryFile, BundledOemAndSpkDecksGiveTheIntegratedSolutions) {
    const auto process_file = [](const std::string& name) {
        Processed p;
        p.deck = sh::deck::read_deck_file(deck_path(name), sh::test::bundled_catalog());
        p.result =
            sp::process_deck(p.deck, sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), p.deck));
        return p;
    };
    const Processed integrated = process_file("apollo8-translunar.deck");
    for (const char* name : {"apollo8-translunar-oem.deck", "apollo8-translunar-spk.deck"}) {
        const Processed on_file = process_file(name);
        ASSERT_TRUE(on_file.result.ok()) << name;
        EXPECT_NE(
            on_file.result.trajectory_description->find(std::string(name).find("oem") != std::string::npos
                                                            ? "CCSDS OEM 3.0"
                                                            : "SPK, target -908 relative to the Earth"),
            std::string::npos)
            << *on_file.result.trajectory_description;
        for (std::size_t b = 0; b < integrated.result.batches.size(); ++b) {
            for (std::size_t k = 0; k < integrated.result.batches[b].solutions.size(); ++k) {
                const sp::State& x = integrated.result.batches[b].solutions[k].state();
                const sp::State& y = on_file.result.batches[b].solutions[k].state();
                EXPECT_NEAR(y.h_km(), x.h_km(), 1e-6) << name;
                EXPECT_NEAR(y.bias_mrad(), x.bias_mrad(), 1e-6) << name;
            }
        }
    }
}
