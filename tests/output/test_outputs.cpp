// The report, JSON and CSV of the bundled deck: a golden report (regenerated only on purpose:
// `make golden`), the JSON keys and types of docs/json-schema.md, the CSV's shape, and the line
// printer's 132 columns and paging; docs/json-schema.md's example is that JSON.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/starhorizon.hpp"

#include "support.hpp"

namespace sh = starhorizon;
using nlohmann::json;

namespace {

struct Processed {
    sh::deck::Deck deck;
    sh::processing::ProcessResult result;
};

const Processed& bundled_deck() {
    static const Processed p = [] {
        const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
        Processed out;
        out.deck = sh::deck::read_deck_file(
            std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck", catalog);
        out.result =
            sh::processing::process_deck(out.deck, sh::deck::catalog_with_user_stars(catalog, out.deck));
        return out;
    }();
    return p;
}

using sh::test::lines_of;

}  // namespace

TEST(Outputs, ReportFitsTheLinePrinter) {
    const std::string report = sh::output::format_report(bundled_deck().deck, bundled_deck().result);
    const auto lines = lines_of(report);
    const std::string heading = "STARHORIZON " + sh::version();
    int pages = 0;
    std::size_t since_heading = 0;
    for (std::size_t i = 0; i < lines.size(); ++i) {
        EXPECT_LE(lines[i].size(), 132U) << "line " << i + 1 << ": " << lines[i];
        if (lines[i].rfind(heading, 0) == 0) {
            ++pages;
            EXPECT_NE(lines[i].find("PAGE"), std::string::npos);
            since_heading = 0;
        } else if (!lines[i].empty()) {
            ++since_heading;
        }
        EXPECT_LT(since_heading, 60U) << "page longer than 60 lines at line " << i + 1;
    }
    EXPECT_GE(pages, 5);
    // Every input card is echoed with its number.
    for (const auto& card : bundled_deck().deck.cards) {
        char label[16];
        std::snprintf(label, sizeof label, "  %4d  ", card.number);
        EXPECT_NE(report.find(label + card.text), std::string::npos) << "card " << card.number;
    }
    for (const char* block :
         {"A PRIORI", "SOLUTION 6", "ITERATION   0", "FINAL RESIDUALS, METHOD 1", "FINAL RESIDUALS, METHOD 2",
          "SFOV (DEG)", "NROT (DEG)", "LEGEND", "CONVERGED"}) {
        EXPECT_NE(report.find(block), std::string::npos) << block;
    }
}

TEST(Outputs, JsonHasTheDocumentedKeys) {
    const json j = json::parse(sh::output::format_json(bundled_deck().deck, bundled_deck().result));
    EXPECT_EQ(j.at("version"), sh::version());
    EXPECT_TRUE(j.at("ok").get<bool>());
    EXPECT_TRUE(j.at("ephemeris").is_string());
    const json& deck = j.at("deck");
    for (const char* key : {"source", "title", "cards", "notes", "date_zero", "times", "liftoff",
                            "earth_radius_km", "ut1_utc_s", "shaft_offset_deg", "vector", "refsmmat"}) {
        EXPECT_TRUE(deck.contains(key)) << "deck." << key;
    }
    EXPECT_EQ(deck.at("cards").size(), bundled_deck().deck.cards.size());
    ASSERT_EQ(j.at("batches").size(), 1U);
    const json& batch = j.at("batches")[0];
    for (const char* key : {"name", "card", "body", "ellipsoid", "brcs_year", "trunnion_sigma_mrad",
                            "iterations_requested", "apriori_from_previous", "error", "marks", "solutions"}) {
        EXPECT_TRUE(batch.contains(key)) << "batch." << key;
    }
    EXPECT_EQ(batch.at("name"), "TLC1");
    EXPECT_EQ(batch.at("body"), "EARTH");
    ASSERT_EQ(batch.at("solutions").size(), 2U);
    const auto solution_keys = {"h_km",       "bias_mrad",       "bias_counts",
                                "sigma_h_km", "sigma_bias_mrad", "sigma_bias_counts",
                                "rho",        "covariance"};
    for (const json& s : batch.at("solutions")) {
        const int method = s.at("method");
        EXPECT_TRUE(method == 1 || method == 2);
        for (const char* key : solution_keys)
            EXPECT_TRUE(s.at("apriori").at(key).is_number() || s.at("apriori").at(key).is_array()) << key;
        EXPECT_EQ(s.at("iterations").size(), 7U);
        for (const json& it : s.at("iterations")) {
            for (const char* key :
                 {"iteration", "h_km", "bias_mrad", "bias_counts", "sigma_h_km", "sigma_bias_mrad", "rho",
                  "mu_mrad", "sigma_mrad", "S", "used", "correction_h_km", "correction_bias_mrad"}) {
                EXPECT_TRUE(it.at(key).is_number()) << "iterations[]." << key;
            }
        }
        EXPECT_TRUE(s.at("converged").is_boolean());
        EXPECT_EQ(s.at("status"), "CONVERGED");
        EXPECT_FALSE(s.at("suspect").get<bool>());
        EXPECT_TRUE(s.at("suspect_reasons").is_array() && s.at("suspect_reasons").empty());
        const json& checks = s.at("checks");
        for (const char* key : {"tested", "S", "dof", "p", "passed"})
            EXPECT_TRUE(checks.at("residual_scale").contains(key)) << key;
        for (const char* key : {"tested", "card", "largest_t", "limit", "passed"}) {
            EXPECT_TRUE(checks.at("leave_one_out").contains(key)) << key;
        }
        for (const char* key : {"h_range_km", "h_passed", "max_abs_bias_mrad", "bias_passed", "max_range_km",
                                "farthest_card", "farthest_km", "range_passed"}) {
            EXPECT_TRUE(checks.at("bounds").contains(key)) << key;
        }
        EXPECT_EQ(checks.at("residual_scale").at("dof"), 30);
        EXPECT_TRUE(s.at("failure").is_null());
        EXPECT_TRUE(s.at("editing").is_null());  // no EDIT card
        ASSERT_EQ(s.at("observations").size(), 30U);
        for (const json& o : s.at("observations")) {
            for (const char* key : {"card",
                                    "time",
                                    "time_utc",
                                    "tt_s",
                                    "star",
                                    "star_name",
                                    "horizon",
                                    "trunnion_deg",
                                    "weight_k",
                                    "prefit_residual_mrad",
                                    "residual_mrad",
                                    "computed_mrad",
                                    "dm_dh_mrad_per_km",
                                    "effective_height_km",
                                    "weight",
                                    "used",
                                    "rejection",
                                    "edit",
                                    "r_horizon_km",
                                    "range_km",
                                    "nrot_flag"}) {
                EXPECT_TRUE(o.contains(key)) << "observations[]." << key;
            }
            EXPECT_TRUE(o.at("horizon") == "N" || o.at("horizon") == "F");
            EXPECT_TRUE(o.at("residual_mrad").is_number());
            if (method == 2) {
                EXPECT_TRUE(o.at("sfov_deg").is_number());
                EXPECT_TRUE(o.at("nrot_deg").is_number());
            }
        }
    }
    // The JSON carries the same numbers as the result.
    const sh::processing::State& final1 = bundled_deck().result.batches[0].solutions[0].state();
    EXPECT_DOUBLE_EQ(batch.at("solutions")[0].at("iterations").back().at("h_km").get<double>(),
                     final1.h_km());
    // 20.861 counts a mrad, as quoted: good to half a unit of its last decimal.
    EXPECT_NEAR(batch.at("solutions")[0].at("iterations").back().at("bias_counts").get<double>(),
                final1.bias_mrad() * 20.861,
                sh::test::tol::half_last_decimal(3) * std::fabs(final1.bias_mrad()));
}

TEST(Outputs, ASuspectSolutionIsNotOk) {
    // The bundled deck with its SC at 0.02 mrad (the marks' noise is 0.05): solved, suspect, and
    // the JSON says so with the report's own sentences.
    sh::deck::Deck deck = bundled_deck().deck;
    deck.batches[0].trunnion_sigma_mrad = 0.02;
    const sh::processing::ProcessResult result = sh::processing::process_deck(
        deck, sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), deck));
    EXPECT_TRUE(result.ok());
    EXPECT_TRUE(result.suspect());
    const json j = json::parse(sh::output::format_json(deck, result));
    EXPECT_FALSE(j.at("ok").get<bool>());
    const std::string report = sh::output::format_report(deck, result);
    for (const json& s : j.at("batches")[0].at("solutions")) {
        EXPECT_TRUE(s.at("suspect").get<bool>());
        EXPECT_EQ(s.at("status"), "SUSPECT");
        EXPECT_FALSE(s.at("checks").at("residual_scale").at("passed").get<bool>());
        ASSERT_FALSE(s.at("suspect_reasons").empty());
        // The report prints each reason (wrapped at 132 columns: compare its first words).
        const std::string reason = s.at("suspect_reasons")[0];
        EXPECT_NE(report.find("SUSPECT: " + reason.substr(0, 60)), std::string::npos) << reason;
    }
    EXPECT_NE(report.find("SUSPECT\n"), std::string::npos);  // the SUMMARY's STATUS
}

TEST(Outputs, CsvHasOneRowAnObservationAndMethod) {
    const std::string csv = sh::output::format_csv(bundled_deck().deck, bundled_deck().result);
    const auto lines = lines_of(csv);
    ASSERT_EQ(lines.size(), 1U + 2 * 30);
    EXPECT_EQ(lines[0].rfind("batch,method,card,time", 0), 0U);
    const auto columns = std::count(lines[0].begin(), lines[0].end(), ',');
    for (std::size_t i = 1; i < lines.size(); ++i) {
        EXPECT_EQ(std::count(lines[i].begin(), lines[i].end(), ','), columns) << lines[i];
    }
    EXPECT_EQ(lines[1].rfind("TLC1,1,", 0), 0U);
    EXPECT_EQ(lines[31].rfind("TLC1,2,", 0), 0U);
}

TEST(Outputs, ClockFormatting) {
    EXPECT_EQ(sh::output::format_clock(0.0), "000:00:00.000");
    EXPECT_EQ(sh::output::format_clock(3 * 3600 + 25 * 60 + 7.5), "003:25:07.500");
    EXPECT_EQ(sh::output::format_clock(59.9996), "000:01:00.000");
    EXPECT_EQ(sh::output::format_clock(-90.0), "-000:01:30.000");
    EXPECT_EQ(sh::output::format_clock(123 * 3600.0), "123:00:00.000");
}

TEST(Outputs, StreamedJsonIsWhatOneTreeWouldDump) {
    // The JSON is streamed (json_stream.hpp) but must be nlohmann's own dump(1) of the same
    // document: parsing it and dumping it again gives the same bytes, sorted keys included.
    for (const char* name : {"apollo8-translunar", "apollo8-uncertain-vector", "apollo8-sequential"}) {
        const sh::astro::StarCatalog& catalog = sh::test::bundled_catalog();
        const sh::deck::Deck deck = sh::deck::read_deck_file(
            std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name + ".deck", catalog);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        const std::string text = sh::output::format_json(deck, result);
        EXPECT_EQ(json::parse(text).dump(1) + "\n", text) << name;
    }
}

namespace {

// Every key, string and number of `shown` (a document's abridged example) in `actual` at the same
// place: objects by key, arrays by position; a number to the precision it is shown with (its
// shortest form's decimals), an integer exactly.
void expect_shown_in(const json& shown, const json& actual, const std::string& path) {
    if (shown.is_object()) {
        ASSERT_TRUE(actual.is_object()) << path;
        for (const auto& [key, value] : shown.items()) {
            ASSERT_TRUE(actual.contains(key)) << path << "." << key;
            expect_shown_in(value, actual.at(key), path + "." + key);
        }
    } else if (shown.is_array()) {
        ASSERT_TRUE(actual.is_array()) << path;
        ASSERT_LE(shown.size(), actual.size()) << path;
        for (std::size_t i = 0; i < shown.size(); ++i)
            expect_shown_in(shown[i], actual[i], path + "[" + std::to_string(i) + "]");
    } else if (shown.is_number_float()) {
        ASSERT_TRUE(actual.is_number()) << path;
        const std::string text = shown.dump();
        const std::size_t point = text.find('.');
        const int decimals = point == std::string::npos ? 0 : static_cast<int>(text.size() - point - 1);
        EXPECT_NEAR(actual.get<double>(), shown.get<double>(), 0.5 * std::pow(10.0, -decimals) + 1e-12)
            << path << " is shown as " << text;
    } else {
        EXPECT_EQ(actual, shown) << path;
    }
}

}  // namespace

// docs/json-schema.md's example is the start of the bundled deck's JSON (process --json), as
// shown: its "..." elisions removed, it parses, and each value it shows is the output's.
TEST(Outputs, TheSchemasExampleIsTheBundledDecksJson) {
    std::ifstream in(std::string(STARHORIZON_SOURCE_DIR) + "/docs/json-schema.md");
    const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t heading = doc.find("## Example (abridged)");
    ASSERT_NE(heading, std::string::npos);
    const std::size_t open = doc.find("```json\n", heading);
    ASSERT_NE(open, std::string::npos);
    const std::size_t close = doc.find("```", open + 8);
    std::string example = doc.substr(open + 8, close - open - 8);
    example = std::regex_replace(example, std::regex(R"(,\s*\.\.\.)"), "");
    const json shown = json::parse(example);
    ASSERT_GE(shown.at("batches")[0].at("solutions")[0].at("observations")[0].size(), 11U);
    const json actual = json::parse(sh::output::format_json(bundled_deck().deck, bundled_deck().result));
    expect_shown_in(shown, actual, "");
}
