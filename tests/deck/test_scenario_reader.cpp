// The scenario reader: the corpus of bad scenarios (tests/scenarios/bad/, each beside the exact
// message it must fail with), the bundled scenarios, and the deck reader's parity: a value a deck
// card rejects, the scenario key that sets it rejects too, and the other way round.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/deck/deck.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const auto& catalog = sh::test::bundled_catalog;
const fs::path scenarios_dir = fs::path(STARHORIZON_SOURCE_DIR) / "tests" / "scenarios" / "bad";
const fs::path bundled_dir = fs::path(STARHORIZON_SOURCE_DIR) / "data" / "scenarios";

using sh::test::slurp;
using sh::test::stems;

class BadScenario : public ::testing::TestWithParam<std::string> {};

// Whether a scenario text reads.
bool scenario_reads(const json& scenario) {
    try {
        (void)sh::deck::read_scenario(scenario.dump(), "parity.json", catalog());
        return true;
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
        return false;
    }
}

// Whether a deck text reads.
bool deck_reads(const std::string& text) {
    try {
        (void)sh::deck::read_deck(text, "parity.deck", catalog());
        return true;
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
        return false;
    }
}

// `deck` with its first card starting with `keyword` replaced by `card`.
std::string with_card(const std::string& deck, const std::string& keyword, const std::string& card) {
    std::istringstream in(deck);
    std::string out, line;
    bool done = false;
    while (std::getline(in, line)) {
        if (!done && line.rfind(keyword + " ", 0) == 0) {
            line = card;
            done = true;
        }
        out += line + "\n";
    }
    if (!done) throw std::logic_error("no " + keyword + " card");
    return out;
}

}  // namespace

TEST_P(BadScenario, FailsWithTheExpectedMessage) {
    const fs::path path = scenarios_dir / (GetParam() + ".json");
    std::string expected = slurp(scenarios_dir / (GetParam() + ".expected"));
    if (!expected.empty() && expected.back() == '\n') expected.pop_back();
    try {
        (void)sh::deck::read_scenario_file(path.string(), catalog());
        FAIL() << path.filename() << " was read without an error";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        EXPECT_EQ(std::string(e.what()), expected);
        EXPECT_EQ(std::string(e.what()).find("json.exception"), std::string::npos) << "a raw library message";
    }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadScenario, ::testing::ValuesIn(stems(scenarios_dir, ".json")));

TEST(BadScenarioCorpus, EveryScenarioHasItsMessage) {
    EXPECT_GE(stems(scenarios_dir, ".json").size(), 10U);
    EXPECT_EQ(stems(scenarios_dir, ".json"), stems(scenarios_dir, ".expected"));
}

TEST(ScenarioReader, ReadsTheBundledScenarios) {
    for (const auto& name : stems(bundled_dir, ".json")) {
        EXPECT_NO_THROW(
            (void)sh::deck::read_scenario_file((bundled_dir / (name + ".json")).string(), catalog()))
            << name;
    }
}

TEST(ScenarioReader, AcceptsExactlyWhatTheDeckReaderAccepts) {
    // The bundled translunar scenario and the deck it makes, one value changed in both: a
    // scenario key and its card agree on every value, inside and outside the ranges.
    const json base = json::parse(slurp(bundled_dir / "apollo8-translunar.json"));
    const sh::deck::Scenario scenario = sh::deck::read_scenario(base.dump(), "base.json", catalog());
    const std::string deck = sh::deck::write_deck(sh::analysis::simulate(scenario, 1, catalog()).deck);
    ASSERT_TRUE(deck_reads(deck));
    struct Case {
        std::string key;   // a JSON pointer into the scenario
        std::string card;  // the card's keyword; the card is written from the value
        std::string (*card_for)(const std::string& value);
    };
    const std::vector<Case> cases = {
        {"/batches/0/sigma_mrad", "SIGMA", [](const std::string& v) { return "SIGMA " + v; }},
        {"/batches/0/iterations", "ITERATIONS", [](const std::string& v) { return "ITERATIONS " + v; }},
        {"/batches/0/edit_k", "BATCH", [](const std::string& v) { return "BATCH TLC1\nEDIT " + v; }},
        {"/ut1_utc_s", "UT1UTC", [](const std::string& v) { return "UT1UTC " + v; }},
        {"/optics", "OPTICS", [](const std::string& v) { return "OPTICS " + v; }},
        {"/brcs_year", "BRCS", [](const std::string& v) { return "BRCS " + v; }},
        {"/batches/0/apriori/h_km", "APRIORI",
         [](const std::string& v) { return "APRIORI " + v + " 0 10 0.1 0"; }},
        {"/batches/0/apriori/bias_mrad", "APRIORI",
         [](const std::string& v) { return "APRIORI 24 " + v + " 10 0.1 0"; }},
        {"/batches/0/apriori/sigma_h_km", "APRIORI",
         [](const std::string& v) { return "APRIORI 24 0 " + v + " 0.1 0"; }},
        {"/batches/0/apriori/rho", "APRIORI",
         [](const std::string& v) { return "APRIORI 24 0 10 0.1 " + v; }},
    };
    const std::vector<std::string> numbers = {"-1e300", "-101", "-2",   "-1",    "-0.999", "0",    "1e-300",
                                              "0.0001", "0.05", "0.5",  "0.999", "1",      "2",    "5",
                                              "10",     "10.5", "89.9", "100",   "101",    "1969", "1969.5",
                                              "2100",   "2101", "1000", "1001",  "1e300"};
    int checked = 0, accepted = 0;
    for (const Case& c : cases) {
        for (const std::string& v : numbers) {
            json s = base;
            s[json::json_pointer(c.key)] = std::stod(v);
            const bool scenario_ok = scenario_reads(s);
            accepted += scenario_ok ? 1 : 0;
            std::string text = deck;
            if (c.card == "BATCH") {
                text = with_card(deck, "BATCH", c.card_for(v));
            } else if (deck.find("\n" + c.card + " ") != std::string::npos) {
                text = with_card(deck, c.card, c.card_for(v));
            } else {
                text = with_card(deck, "VECTOR",
                                 c.card_for(v) + "\n" +
                                     deck.substr(deck.find("VECTOR "), deck.find('\n', deck.find("VECTOR ")) -
                                                                           deck.find("VECTOR ")));
            }
            EXPECT_EQ(scenario_ok, deck_reads(text)) << c.key << " = " << v << " (card " << c.card << ")";
            ++checked;
        }
    }
    EXPECT_EQ(checked, static_cast<int>(cases.size() * numbers.size()));
    EXPECT_GT(accepted, 40);  // both outcomes, many times
    EXPECT_LT(accepted, checked - 100);
}

namespace {

// The message of a scenario text that must fail.
std::string failure(const std::string& text) {
    try {
        (void)sh::deck::read_scenario(text, "x.json", catalog());
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "read without an error";
    return "";
}

}  // namespace

TEST(ScenarioReader, RefusesNestingBeyondTheLimitWhereItStarts) {
    // 60,000 deep once overflowed the stack (exit 139) and printed the value in the message.
    const std::size_t deep = 60000;
    const std::string arrays = std::string(deep, '[') + std::string(deep, ']');
    const std::string message = failure(arrays);
    EXPECT_EQ(message, "x.json: line 1, column " + std::to_string(sh::deck::max_scenario_nesting + 1) +
                           ": arrays and objects nested more than 32 deep: no scenario nests that deep (a "
                           "batch's sightings are 5 deep)");
    std::string objects;
    for (std::size_t i = 0; i < deep; ++i) objects += "{\"comment\":\n";
    objects += "0" + std::string(deep, '}');
    EXPECT_NE(failure(objects).find("x.json: line 33, column 1: arrays and objects nested"),
              std::string::npos);
    // Just within the limit reads as far as its keys (the nesting is in an ignored comment).
    json base = json::parse(slurp(bundled_dir / "apollo8-translunar.json"));
    json comment = 0;
    for (std::size_t i = 0; i + 1 < sh::deck::max_scenario_nesting; ++i) comment = json::array({comment});
    base["comment"] = comment;
    EXPECT_NO_THROW((void)sh::deck::read_scenario(base.dump(), "x.json", catalog()));
}

TEST(ScenarioReader, StopsAtTheSizeLimit) {
    EXPECT_EQ(failure(std::string(sh::deck::max_scenario_bytes + 1, ' ')),
              "x.json: more than 10 MB: no scenario is that large");
    // A file is read no further than the limit and a byte: /dev/zero ends.
    try {
        (void)sh::deck::read_scenario_file("/dev/zero", catalog());
        ADD_FAILURE() << "/dev/zero read";
    } catch (const sh::Error& e) {
        EXPECT_EQ(std::string(e.what()), "zero: more than 10 MB: no scenario is that large");
    }
}

TEST(ScenarioReader, CutsLongValuesAndEscapesControlsInMessages) {
    json s = json::parse(slurp(bundled_dir / "apollo8-translunar.json"));
    s["title"] = std::string(1000000, 'T');
    s["batches"][0]["iterations"] = json::array();
    for (int i = 0; i < 100000; ++i) s["batches"][0]["iterations"].push_back(i);
    s["batches"][0]["name"] = "A\nB";
    s["batches"][0][std::string(500, 'k') + "\x01"] = 1;
    const std::string message = failure(s.dump());
    std::istringstream lines(message);
    int count = 0;
    for (std::string line; std::getline(lines, line); ++count)
        EXPECT_LT(line.size(), 300U) << line.substr(0, 300);
    EXPECT_EQ(count, 4) << message;
    EXPECT_NE(message.find("batches[0].name: 'A\\x0AB' is not one token"), std::string::npos) << message;
    EXPECT_NE(message.find("kkk...: unknown key"), std::string::npos) << message;
}

TEST(ScenarioReader, KeepsTheScenarioShapeTheSimulatorReads) {
    // The deck is the header alone; each batch its Batch, without marks, and its planned sightings.
    const sh::deck::Scenario s =
        sh::deck::read_scenario_file((bundled_dir / "apollo8-navigation.json").string(), catalog());
    EXPECT_TRUE(s.deck.batches.empty());
    ASSERT_EQ(s.batches.size(), 2U);
    for (const auto& b : s.batches) {
        EXPECT_TRUE(b.batch.marks.empty());
        EXPECT_FALSE(b.sightings.empty());
    }
}
