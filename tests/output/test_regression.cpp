// The outputs of the bundled inputs, against the files in tests/golden/ written before: every
// bundled deck's report and JSON, a Monte Carlo and the plans, so that a change of structure
// that must leave the results alone is seen to do so. After a deliberate change of the results,
// `make golden` rewrites them (STARHORIZON_UPDATE_GOLDEN=1), and the commit says why.
//
// Reports compare line by line, a number allowed one unit in its last printed digit; JSON
// compares key by key, strings exactly (the version aside) and numbers to 1e-10 relative (of the
// larger of the two and 1): rounding where sums are taken in another order, nothing more.
#include <cstdlib>
#include <fstream>
#include <regex>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/output/analysis_output.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"
#include "support.hpp"

namespace sh = starhorizon;
using nlohmann::json;

namespace {

const std::string source_dir = STARHORIZON_SOURCE_DIR;
const std::vector<std::string> bundled_decks = {
    "apollo8-translunar",       "apollo8-sequential", "apollo10-lunar-approach", "apollo8-machine-marks",
    "apollo8-uncertain-vector", "apollo8-navigation", "apollo8-onboard"};

bool updating() {
    const char* update = std::getenv("STARHORIZON_UPDATE_GOLDEN");
    return update != nullptr && *update == '1';
}

// Compares `text` with tests/golden/NAME, or rewrites it when updating.
void expect_golden(const std::string& name, const std::string& text, bool as_json) {
    const std::string path = source_dir + "/tests/golden/" + name;
    if (updating()) {
        std::ofstream(path, std::ios::binary) << text;
        return;
    }
    std::ifstream in(path, std::ios::binary);
    ASSERT_TRUE(in) << "missing " << path << " (make golden writes it)";
    const std::string golden = sh::test::slurp(path);
    if (as_json) {
        // The SPK file's folder is the machine's: only its name is compared.
        const auto without_folder = [](json j) {
            if (j.contains("ephemeris") && j.at("ephemeris").is_string()) {
                std::string e = j.at("ephemeris");
                const std::size_t slash = e.rfind('/', e.find(' '));
                if (slash != std::string::npos) j["ephemeris"] = e.substr(slash + 1);
            }
            return j;
        };
        std::vector<std::string> differences;
        constexpr double json_numbers = 1e-10;  // relative: sums taken in another order (above)
        sh::test::compare_json(without_folder(json::parse(golden)), without_folder(json::parse(text)), "",
                               json_numbers, differences);
        for (std::size_t i = 0; i < differences.size() && i < 10; ++i)
            ADD_FAILURE() << name << ": " << differences[i];
        EXPECT_TRUE(differences.empty())
            << name << ": " << differences.size() << " differences; if on purpose: make golden";
        return;
    }
    const auto want = sh::test::lines_of(golden), got = sh::test::lines_of(text);
    ASSERT_EQ(got.size(), want.size()) << name << ": the report's length changed; if on purpose: make golden";
    int differences = 0;
    for (std::size_t i = 0; i < want.size() && differences < 10; ++i) {
        if (!sh::test::same_report_line(got[i], want[i])) {
            ++differences;
            ADD_FAILURE() << name << " line " << i + 1 << "\n  golden: " << want[i]
                          << "\n  now:    " << got[i];
        }
    }
    EXPECT_EQ(differences, 0) << name << ": if the change is on purpose: make golden";
}

}  // namespace

TEST(Regression, BundledDecksReportsAndJson) {
    const auto& catalog = sh::test::bundled_catalog();
    for (const std::string& name : bundled_decks) {
        SCOPED_TRACE(name);
        const sh::deck::Deck deck =
            sh::deck::read_deck_file(source_dir + "/data/decks/" + name + ".deck", catalog);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        const std::string report = sh::output::format_report(deck, result);
        expect_golden(name + ".report", report, false);
        expect_golden(name + ".json", sh::output::format_json(deck, result), true);
        // No computed number prints as a negative zero ("-0.000000"); the echoed cards are the
        // deck's own text and are left as they are.
        const std::regex negative_zero(R"((^|[ (])-0(\.0+)?($|[ ,)]))");
        bool in_cards = false;
        for (const std::string& line : sh::test::lines_of(report)) {
            if (line.rfind("INPUT CARDS", 0) == 0) in_cards = true;
            if (line.empty()) in_cards = false;
            if (!in_cards) {
                EXPECT_FALSE(std::regex_search(line, negative_zero)) << name << ": " << line;
            }
        }
    }
}

TEST(Regression, MonteCarloAndPlans) {
    const auto& catalog = sh::test::bundled_catalog();
    const sh::deck::Scenario scenario =
        sh::deck::read_scenario_file(source_dir + "/data/scenarios/apollo8-uncertain-vector.json", catalog);
    sh::analysis::MonteCarloSettings settings;
    settings.runs = 64;
    settings.threads = 2;
    settings.seed = 7;
    expect_golden("montecarlo-apollo8-uncertain-vector.json",
                  sh::output::monte_carlo_json(sh::analysis::monte_carlo(scenario, settings, catalog)), true);
    settings.runs = 6;
    expect_golden(
        "montecarlo-apollo8-navigation.json",
        sh::output::monte_carlo_json(sh::analysis::monte_carlo(
            sh::deck::read_scenario_file(source_dir + "/data/scenarios/apollo8-navigation.json", catalog),
            settings, catalog)),
        true);
    expect_golden(
        "plan-apollo8-navigation.json",
        sh::output::plan_json(sh::analysis::plan_scenario(
            sh::deck::read_scenario_file(source_dir + "/data/scenarios/apollo8-navigation.json", catalog),
            catalog)),
        true);
    expect_golden(
        "plan-apollo8-sequential.json",
        sh::output::plan_json(sh::analysis::plan_scenario(
            sh::deck::read_scenario_file(source_dir + "/data/scenarios/apollo8-sequential.json", catalog),
            catalog)),
        true);
    expect_golden(
        "plan-apollo10-lunar-approach.json",
        sh::output::plan_json(sh::analysis::plan_deck(
            sh::deck::read_deck_file(source_dir + "/data/decks/apollo10-lunar-approach.deck", catalog),
            catalog)),
        true);
}
