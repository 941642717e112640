// The deck's checks of meaning run once, for both front ends (src/deck/deck_checks.hpp): for
// every rule, a deck and a scenario that describe the same mistake fail with one problem each,
// at the card and at the key that hold it, and with the same text after that location.
//
// Both inputs are written from one description (Inputs), so that they stay equivalent: a deck's
// cards and the scenario's keys for the same header, batches and marks (a scenario's simulation
// keys, truth and noise, aside). One rule has no scenario side: a method-2 mark without shaft
// and gimbal angles (the simulator makes a scenario's readings), tested in the deck corpus
// (tests/decks/bad/method2_without_gimbals.deck).
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/error.hpp"
#include "support.hpp"

namespace sh = starhorizon;
using nlohmann::json;

namespace {

const auto& catalog = sh::test::bundled_catalog;

struct BatchInput {
    std::string name = "TLC1";
    std::string body = "EARTH";
    std::string ellipsoid;        // "" none, or a named one
    std::optional<int> previous;  // APRIORI PREVIOUS [m] (0: no method named); none: an a priori
    std::string method = "1";
    std::vector<std::string> solve;  // none: no SOLVE card
    std::optional<std::pair<int, double>> limits;
    std::vector<std::string> times = {"005:30:00.000", "005:40:00.000", "005:50:00.000"};
};

struct Inputs {
    bool liftoff = true;
    std::vector<double> r_er = {4.1083, -3.2071, -1.6512};
    std::vector<double> v_er_per_hr = {1.0236, -0.7142, -0.4059};
    bool refsmmat = true;
    std::optional<std::vector<double>> vecsigma;  // km, km/s
    std::vector<BatchInput> batches = {BatchInput{}};
};

// " x y z" (each value of the tests has at most 6 digits: the card reads the JSON's double).
std::string numbers(const std::vector<double>& v) {
    std::ostringstream out;
    for (const double x : v) out << " " << x;
    return out.str();
}

std::string deck_text(const Inputs& in) {
    std::string d = "TITLE RULES\nDATE 1968-12-21\n";
    if (in.liftoff) d += "LIFTOFF 012:51:00.000\n";
    d += "TIMES GET\nVECTOR 005:00:00.000 EARTH\n";
    d += "POSITION" + numbers(in.r_er) + "\nVELOCITY" + numbers(in.v_er_per_hr) + "\n";
    if (in.refsmmat) d += "REFSMMAT 1 0.6 0.8 0.0\nREFSMMAT 2 -0.8 0.6 0.0\nREFSMMAT 3 0.0 0.0 1.0\n";
    if (in.vecsigma) d += "VECSIGMA" + numbers(*in.vecsigma) + "\n";
    for (const BatchInput& b : in.batches) {
        d += "BATCH " + b.name + "\nBODY " + b.body + "\n";
        if (!b.ellipsoid.empty()) d += "ELLIPSOID " + b.ellipsoid + "\n";
        d += !b.previous        ? "APRIORI 24.0 0.0 10.0 0.1 0.0\n"
             : *b.previous == 0 ? "APRIORI PREVIOUS\n"
                                : "APRIORI PREVIOUS " + std::to_string(*b.previous) + "\n";
        d += "SIGMA 0.05\nITERATIONS 5\nMETHOD " + b.method + "\n";
        if (!b.solve.empty()) {
            d += "SOLVE";
            for (const auto& p : b.solve) d += " " + p;
            d += "\n";
        }
        if (b.limits) d += "LIMITS " + std::to_string(b.limits->first) + numbers({b.limits->second}) + "\n";
        const std::string optics = b.method == "1" ? "" : " 122.5 345.2 12.3 7.8";
        for (const auto& t : b.times)
            d.append("OBS ").append(t).append(" 15 N 31.25 1").append(optics).append("\n");
    }
    return d + "END\n";
}

std::string scenario_text(const Inputs& in) {
    json s = {
        {"title", "RULES"},
        {"date", "1968-12-21"},
        {"times", "GET"},
        {"vector",
         {{"time", "005:00:00.000"}, {"body", "EARTH"}, {"r_er", in.r_er}, {"v_er_per_hr", in.v_er_per_hr}}}};
    if (in.liftoff) s["liftoff"] = "012:51:00.000";
    if (in.refsmmat) s["refsmmat"] = {{0.6, 0.8, 0.0}, {-0.8, 0.6, 0.0}, {0.0, 0.0, 1.0}};
    if (in.vecsigma) {
        const auto& v = *in.vecsigma;
        s["vector_sigma"] = {{"position_km", {v[0], v[1], v[2]}}, {"velocity_km_s", {v[3], v[4], v[5]}}};
    }
    s["batches"] = json::array();
    for (const BatchInput& b : in.batches) {
        json j = {{"name", b.name},     {"body", b.body},  {"truth", {{"h_km", 26.0}, {"bias_mrad", 0.0}}},
                  {"sigma_mrad", 0.05}, {"iterations", 5}, {"method", b.method}};
        if (!b.ellipsoid.empty()) j["ellipsoid"] = b.ellipsoid;
        j["apriori"] = !b.previous        ? json{{"h_km", 24.0},
                                          {"bias_mrad", 0.0},
                                          {"sigma_h_km", 10.0},
                                          {"sigma_bias_mrad", 0.1},
                                          {"rho", 0.0}}
                       : *b.previous == 0 ? json("PREVIOUS")
                                          : json{{"previous", *b.previous}};
        if (!b.solve.empty()) j["solve"] = b.solve;
        if (b.limits)
            j["limits"] = {{"max_observations", b.limits->first}, {"max_span_hours", b.limits->second}};
        j["sightings"] = json::array();
        for (const auto& t : b.times)
            j["sightings"].push_back({{"time", t}, {"star", "15"}, {"horizon", "N"}});
        s["batches"].push_back(j);
    }
    return s.dump(1);
}

// The problems of an input, one a line ("" when it reads).
template <typename Read>
std::vector<std::string> problems(Read read) {
    try {
        read();
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        std::vector<std::string> lines;
        std::istringstream in(e.what());
        for (std::string line; std::getline(in, line);) lines.push_back(line);
        return lines;
    }
    return {};
}

std::vector<std::string> deck_problems(const Inputs& in) {
    return problems([&] { (void)sh::deck::read_deck(deck_text(in), "rules.deck", catalog()); });
}
std::vector<std::string> scenario_problems(const Inputs& in) {
    return problems([&] { (void)sh::deck::read_scenario(scenario_text(in), "rules.json", catalog()); });
}

struct Rule {
    const char* name;
    void (*mistake)(Inputs&);
    const char* card;  // a regex of the deck's location
    const char* key;   // the scenario's key path
};

const Rule rules[] = {
    {"the position inside the Earth",
     [](Inputs& in) {
         in.r_er = {0.3, 0.2, 0.1};
     },
     R"(card \d+ \(POSITION\))", "vector"},
    {"the position beyond any trajectory",
     [](Inputs& in) {
         in.r_er = {1e300, 0.0, 0.0};
     },
     R"(card \d+ \(POSITION\))", "vector"},
    {"the velocity faster than light",
     [](Inputs& in) {
         in.v_er_per_hr = {2e5, 0.0, 0.0};
     },
     R"(card \d+ \(VELOCITY\))", "vector"},
    {"GET without a liftoff", [](Inputs& in) { in.liftoff = false; }, R"(card \d+, field 1 \(time base\))",
     "times"},
    {"an Earth ellipsoid in a MOON batch",
     [](Inputs& in) {
         in.batches[0].body = "MOON";
         in.batches[0].ellipsoid = "FISCHER";
     },
     R"(card \d+, field 1 \(ellipsoid\))", "batches[0].ellipsoid"},
    {"APRIORI PREVIOUS in the first batch", [](Inputs& in) { in.batches[0].previous = 0; },
     R"(card \d+, field 1 \(a priori\))", "batches[0].apriori"},
    {"APRIORI PREVIOUS naming a method the previous batch does not run",
     [](Inputs& in) {
         BatchInput second;
         second.name = "TLC2";
         second.previous = 2;
         second.times = {"008:00:00.000", "008:10:00.000"};
         in.batches.push_back(second);
     },
     R"(card \d+, field 2 \(previous method\))", "batches[1].apriori.previous"},
    {"method 2 without a REFSMMAT",
     [](Inputs& in) {
         in.refsmmat = false;
         in.batches[0].method = "2";
     },
     R"(card \d+, field 1 \(method\))", "batches[0].method"},
    {"SOLVE VECTOR without a vector covariance",
     [](Inputs& in) {
         in.batches[0].solve = {"H", "BIAS", "VECTOR"};
     },
     R"(card \d+, field 3 \(solved parameter\))", "batches[0].solve"},
    {"SOLVE VECTOR with a sigma of 0",
     [](Inputs& in) {
         in.vecsigma = std::vector<double>{1.0, 1.0, 1.0, 0.0, 1e-3, 1e-3};
         in.batches[0].solve = {"VECTOR", "H"};
     },
     R"(card \d+, field 1 \(solved parameter\))", "batches[0].solve"},
    {"a batch without marks", [](Inputs& in) { in.batches[0].times.clear(); }, R"(card \d+ \(BATCH\))",
     "batches[0].sightings"},
    {"two marks at one time", [](Inputs& in) { in.batches[0].times[1] = in.batches[0].times[0]; },
     R"(card \d+, field 1 \(time\))", "batches[0].sightings[1].time"},
    {"more marks than the limit",
     [](Inputs& in) {
         in.batches[0].limits = {{2, 30.0}};
     },
     R"(card \d+ \(BATCH\))", "batches[0]"},
    {"a span over the limit",
     [](Inputs& in) {
         in.batches[0].limits = {{60, 1.0}};
         in.batches[0].times.back() = "007:00:00.000";
     },
     R"(card \d+ \(BATCH\))", "batches[0]"},
};

}  // namespace

TEST(DeckRules, TheBaseDeckAndScenarioRead) {
    const Inputs base;
    EXPECT_EQ(deck_problems(base), std::vector<std::string>{});
    EXPECT_EQ(scenario_problems(base), std::vector<std::string>{});
    Inputs two = base;
    BatchInput second;
    second.name = "TLC2";
    second.previous = 1;
    second.method = "BOTH";
    second.solve = {"H", "BIAS", "VECTOR"};
    second.times = {"008:00:00.000"};
    two.batches.push_back(second);
    two.vecsigma = std::vector<double>{1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3};
    EXPECT_EQ(deck_problems(two), std::vector<std::string>{}) << deck_text(two);
    EXPECT_EQ(scenario_problems(two), std::vector<std::string>{}) << scenario_text(two);
}

TEST(DeckRules, EveryRuleSaysTheSameInADeckAndInAScenario) {
    for (const Rule& rule : rules) {
        SCOPED_TRACE(rule.name);
        Inputs in;
        rule.mistake(in);
        const std::vector<std::string> deck = deck_problems(in);
        const std::vector<std::string> scenario = scenario_problems(in);
        ASSERT_EQ(deck.size(), 1U) << deck_text(in) << ::testing::PrintToString(deck);
        ASSERT_EQ(scenario.size(), 1U) << scenario_text(in) << ::testing::PrintToString(scenario);
        std::smatch m;
        ASSERT_TRUE(
            std::regex_search(deck[0], m, std::regex(std::string("^rules\\.deck: ") + rule.card + ": ")))
            << deck[0];
        const std::string deck_said = m.suffix();
        const std::string key_prefix = std::string("rules.json: ") + rule.key + ": ";
        ASSERT_EQ(scenario[0].rfind(key_prefix, 0), 0U) << scenario[0];
        const std::string scenario_said = scenario[0].substr(key_prefix.size());
        EXPECT_EQ(deck_said, scenario_said);
        EXPECT_FALSE(deck_said.empty());
    }
}
