// A deck file processed in one call (starhorizon::process_file): its report and JSON are the
// ones `starhorizon process` writes (the same composition, byte for byte), its solutions the
// JSON's and the committed golden JSON's numbers, its verdicts and exit statuses the CLI's, its
// options honoured, and its failures the Errors the CLI maps to status 2. (The example program
// examples/process_deck.cpp is compared with the CLI itself: tests/examples/.)
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/starhorizon.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace fs = std::filesystem;
using nlohmann::json;
using sh::frontend::ExitStatus;
using sh::processing::SolutionStatus;

namespace {

const fs::path source_dir = STARHORIZON_SOURCE_DIR;
const std::string translunar = (source_dir / "data/decks/apollo8-translunar.deck").string();

// The golden JSON was written by an earlier build: sums taken in another order may move its
// numbers by rounding (tests/output/test_regression.cpp), relative to the larger of the two and 1.
constexpr double golden_numbers = 1e-10;

sh::frontend::ProcessFileOptions with_json() {
    sh::frontend::ProcessFileOptions options;
    options.json = true;
    return options;
}

sh::Error error_thrown(const std::string& path) {
    try {
        (void)sh::process_file(path);
    } catch (const sh::Error& e) {
        return e;
    }
    ADD_FAILURE() << path << ": nothing thrown";
    return sh::Error(sh::ErrorCode::invalid_argument, "");
}

}  // namespace

TEST(ProcessFile, GivesTheReportAndJsonOfTheCli) {
    const sh::ProcessedDeck processed = sh::process_file(translunar, with_json());
    // `starhorizon process`'s composition (apps/starhorizon.cpp).
    const auto bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Deck deck = sh::deck::read_deck_file(translunar, bundled);
    const sh::processing::ProcessResult result =
        sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(bundled, deck));
    EXPECT_EQ(processed.report, sh::output::format_report(deck, result));
    EXPECT_EQ(processed.json, sh::output::format_json(deck, result));
    EXPECT_NE(processed.report.find("SUMMARY OF SOLUTIONS"), std::string::npos);
    EXPECT_EQ(processed.status, ExitStatus::done);
    EXPECT_EQ(processed.deck.title, deck.title);
    ASSERT_EQ(processed.result.batches.size(), 1U);
    EXPECT_EQ(processed.result.ephemeris_description, result.ephemeris_description);
}

TEST(ProcessFile, SolutionsAreTheJsonsAndTheGoldenOnes) {
    const sh::ProcessedDeck processed = sh::process_file(translunar, with_json());
    const std::vector<sh::SolutionSummary> solutions = processed.solutions();
    const json mine = json::parse(processed.json);
    const json golden = json::parse(sh::test::slurp(source_dir / "tests/golden/apollo8-translunar.json"));
    ASSERT_EQ(solutions.size(), 2U);  // TLC1, methods 1 and 2
    for (std::size_t i = 0; i < solutions.size(); ++i) {
        const sh::SolutionSummary& s = solutions[i];
        SCOPED_TRACE("solution " + std::to_string(i));
        EXPECT_EQ(s.batch_index, 0U);
        EXPECT_EQ(s.batch, "TLC1");
        EXPECT_EQ(static_cast<int>(s.method), static_cast<int>(i) + 1);
        EXPECT_EQ(s.status, SolutionStatus::converged);
        EXPECT_TRUE(s.accepted());
        EXPECT_TRUE(s.reasons.empty());
        for (const json* j : {&mine, &golden}) {
            const json& solution = j->at("batches").at(0).at("solutions").at(i);
            EXPECT_EQ(solution.at("status"), "CONVERGED");
            EXPECT_EQ(solution.at("method"), static_cast<int>(s.method));
            const json& last = solution.at("iterations").back();
            const double tolerance = j == &mine ? 0.0 : golden_numbers;
            const auto expect_near = [&](const char* key, double got) {
                const double want = last.at(key).get<double>();
                EXPECT_LE(std::fabs(got - want), tolerance * std::fmax(1.0, std::fabs(want))) << key;
            };
            expect_near("h_km", s.h_km);
            expect_near("sigma_h_km", s.sigma_h_km);
            expect_near("bias_mrad", s.bias_mrad);
            expect_near("sigma_bias_mrad", s.sigma_bias_mrad);
            expect_near("rho", s.rho);
        }
    }
    // The two methods, of the same marks, give the same h to far below its sigma.
    EXPECT_LT(std::fabs(solutions[0].h_km - solutions[1].h_km), 1e-3 * solutions[0].sigma_h_km);
}

TEST(ProcessFile, VerdictsTellASolutionToTakeFromOneToReject) {
    // Solved, but a blunder the leave-one-out check finds: SUSPECT, exit status 5.
    const sh::ProcessedDeck blunder =
        sh::process_file((source_dir / "tests/decks/verdict/small-batch-blunder.deck").string());
    EXPECT_EQ(blunder.status, ExitStatus::suspect);
    bool suspect_seen = false;
    for (const sh::SolutionSummary& s : blunder.solutions()) {
        if (s.status != SolutionStatus::suspect) continue;
        suspect_seen = true;
        EXPECT_FALSE(s.accepted());
        ASSERT_FALSE(s.reasons.empty());
        EXPECT_EQ(s.reasons, blunder.result.batches.at(s.batch_index).verdicts.at(0).reasons);
    }
    EXPECT_TRUE(suspect_seen);
    EXPECT_NE(blunder.report.find("SUSPECT"), std::string::npos);

    // No solution at all: NO MARKS USED, the estimate's failure as the reason, exit status 3.
    const sh::ProcessedDeck none =
        sh::process_file((source_dir / "tests/decks/verdict/no-marks-used.deck").string());
    EXPECT_EQ(none.status, ExitStatus::not_solved);
    const std::vector<sh::SolutionSummary> solutions = none.solutions();
    ASSERT_FALSE(solutions.empty());
    EXPECT_EQ(solutions[0].status, SolutionStatus::no_marks_used);
    EXPECT_FALSE(solutions[0].accepted());
    ASSERT_EQ(solutions[0].reasons.size(), 1U);
    EXPECT_EQ(solutions[0].reasons[0], *none.result.batches[0].solutions[0].failure);

    // A batch outside the ephemeris is not processed: no solution, its error, exit status 3.
    const sh::ProcessedDeck outside =
        sh::process_file((source_dir / "tests/decks/cli/outside-ephemeris.deck").string());
    EXPECT_EQ(outside.status, ExitStatus::not_solved);
    EXPECT_TRUE(outside.solutions().empty());
    ASSERT_FALSE(outside.result.batches.empty());
    EXPECT_TRUE(outside.result.batches[0].error.has_value());
}

TEST(ProcessFile, FormatsWhatItIsAskedFor) {
    sh::frontend::ProcessFileOptions options;
    options.report = false;
    const sh::ProcessedDeck bare = sh::process_file(translunar, options);
    EXPECT_TRUE(bare.report.empty());
    EXPECT_TRUE(bare.json.empty());  // no JSON unless asked
    EXPECT_EQ(bare.solutions().size(), 2U);

    const sh::ProcessedDeck standard = sh::process_file(translunar);
    options.report = true;
    options.format.page_lines = 40;
    const sh::ProcessedDeck short_pages = sh::process_file(translunar, options);
    EXPECT_EQ(short_pages.report,
              sh::output::format_report(short_pages.deck, short_pages.result, options.format));
    EXPECT_NE(short_pages.report, standard.report);
}

TEST(ProcessFile, TakesTheEphemerisItIsGiven) {
    // A copy of the bundled SPK file under another name: the result names the one it was given.
    const fs::path folder =
        fs::path(::testing::TempDir()) / ("starhorizon-process-file-" + std::to_string(::getpid()));
    fs::create_directories(folder);
    const fs::path copy = folder / "copy-of-de440.bsp";
    fs::copy_file(sh::astro::data_file("ephemeris/de440-1960-2040.bsp"), copy,
                  fs::copy_options::overwrite_existing);
    sh::frontend::ProcessFileOptions options = with_json();
    options.processing.ephemeris = std::make_shared<const sh::astro::SolarSystemEphemeris>(copy.string());
    const sh::ProcessedDeck given = sh::process_file(translunar, options);
    const sh::ProcessedDeck bundled = sh::process_file(translunar, with_json());
    EXPECT_EQ(given.result.ephemeris_description, options.processing.ephemeris->describe());
    EXPECT_NE(given.result.ephemeris_description.find("copy-of-de440.bsp"), std::string::npos);
    EXPECT_EQ(bundled.result.ephemeris_description.find("copy-of-de440.bsp"), std::string::npos);
    // The same data: the same solutions.
    EXPECT_EQ(given.solutions()[0].h_km, bundled.solutions()[0].h_km);
    fs::remove_all(folder);
}

TEST(ProcessFile, FailuresAreErrorsWithTheCliStatus) {
    const sh::Error missing = error_thrown((source_dir / "tests/decks/no-such.deck").string());
    EXPECT_EQ(missing.code(), sh::ErrorCode::io);
    EXPECT_EQ(sh::frontend::exit_status_for(missing.code()), ExitStatus::bad_input);
    EXPECT_NE(std::string(missing.what()).find("no-such.deck"), std::string::npos);

    // A deck that breaks a rule: the deck reader's messages, as tests/decks/bad/ expects them.
    const sh::Error bad = error_thrown((source_dir / "tests/decks/bad/unknown_star.deck").string());
    EXPECT_EQ(bad.code(), sh::ErrorCode::bad_input);
    EXPECT_EQ(sh::frontend::exit_status_for(bad.code()), ExitStatus::bad_input);
    const std::vector<std::string> expected =
        sh::test::lines_of(sh::test::slurp(source_dir / "tests/decks/bad/unknown_star.expected"));
    ASSERT_FALSE(expected.empty());
    for (const std::string& line : expected)
        EXPECT_NE(std::string(bad.what()).find(line), std::string::npos) << line;
}
