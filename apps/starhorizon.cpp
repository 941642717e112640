// starhorizon: the command-line front end of the star-horizon observation processor.
// A thin composition: parse the arguments, call the library, write its formatted output.
//
// Exit status: 0 done; 1 bad command line; 2 bad input (deck, scenario, data files: every error
// is listed on stderr); 3 a batch could not be solved (the report says why); 4 internal error;
// 5 solved, but a solution is suspect (the report says why).

#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "starhorizon/analysis.hpp"
#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/deck.hpp"
#include "starhorizon/process.hpp"
#include "starhorizon/report.hpp"
#include "starhorizon/simulator.hpp"
#include "starhorizon/starhorizon.hpp"

namespace sh = starhorizon;

namespace {

enum Exit { ok = 0, usage = 1, bad_input = 2, not_solved = 3, internal = 4, suspect = 5 };

void write_output(const std::string& path, const std::string& text) {
    if (path.empty() || path == "-") {
        std::cout << text;
        return;
    }
    std::ofstream out(path, std::ios::binary);
    if (!(out << text)) throw sh::Error(sh::ErrorCode::io, "cannot write '" + path + "'");
}

struct ProcessArgs {
    std::string deck, report, json, csv;
};

int run_process(const ProcessArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Deck deck = sh::deck::read_deck_file(a.deck, bundled);
    const sh::ProcessResult result = sh::process_deck(deck, sh::deck::catalog_with_user_stars(bundled, deck));
    write_output(a.report, sh::report::format_report(deck, result));
    if (!a.json.empty()) write_output(a.json, sh::report::format_json(deck, result));
    if (!a.csv.empty()) write_output(a.csv, sh::report::format_csv(deck, result));
    if (!result.ok()) {
        std::cerr << "starhorizon: a batch could not be solved (see the report)\n";
        return not_solved;
    }
    if (result.suspect()) {
        std::cerr << "starhorizon: solved, but a solution is suspect (see the report's quality checks)\n";
        return suspect;
    }
    return ok;
}

struct EphemArgs {
    std::string deck;
    bool json = false;
};

// The predicted CSM state at every mark, relative to the batch's horizon body, BRCS.
int run_ephem(const EphemArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Deck deck = sh::deck::read_deck_file(a.deck, bundled);
    const sh::ProcessResult result = sh::process_deck(deck, sh::deck::catalog_with_user_stars(bundled, deck));
    nlohmann::json batches = nlohmann::json::array();
    std::ostringstream text;
    text << "CSM EPHEMERIS AT THE MARKS (RELATIVE TO THE HORIZON BODY, BRCS), " << deck.source << "\n";
    for (const sh::BatchRun& run : result.batches) {
        const sh::deck::Batch& batch = deck.batches.at(run.batch_index);
        text << "\nBATCH " << batch.name << "   BODY " << sh::astro::to_string(batch.body) << "   BRCS B" << run.brcs_year
             << "\n";
        nlohmann::json jb{{"name", batch.name}, {"body", sh::astro::to_string(batch.body)}, {"brcs_year", run.brcs_year}};
        if (run.error) {
            text << "  NOT PROCESSED: " << *run.error << "\n";
            jb["error"] = *run.error;
            batches.push_back(jb);
            continue;
        }
        text << "  CARD  TIME                 UTC                               X (KM)           Y (KM)           Z (KM)"
                "       VX (KM/S)      VY (KM/S)      VZ (KM/S)\n";
        nlohmann::json states = nlohmann::json::array();
        for (std::size_t k = 0; k < run.marks.size(); ++k) {
            const sh::MarkGeometry& m = run.marks[k];
            const auto& r = m.csm_brcs.r_km;
            const auto& v = m.csm_brcs.v_km_s;
            char line[256];
            std::snprintf(line, sizeof line, "  %4d  %-19s  %-27s %16.6f %16.6f %16.6f %14.9f %14.9f %14.9f\n", m.card,
                          sh::report::format_card_time(batch.marks[k].time).c_str(), sh::astro::format_utc(m.tt_s).c_str(),
                          r.x(), r.y(), r.z(), v.x(), v.y(), v.z());
            text << line;
            states.push_back({{"card", m.card},
                              {"time", sh::report::format_card_time(batch.marks[k].time)},
                              {"time_utc", sh::astro::format_utc(m.tt_s)},
                              {"tt_s", m.tt_s},
                              {"r_km", {r.x(), r.y(), r.z()}},
                              {"v_km_s", {v.x(), v.y(), v.z()}}});
        }
        jb["states"] = states;
        batches.push_back(jb);
    }
    if (a.json) {
        std::cout << nlohmann::json{{"version", sh::version()}, {"deck", deck.source}, {"batches", batches}}.dump(1) << "\n";
    } else {
        std::cout << text.str();
    }
    return result.ok() ? ok : not_solved;
}

struct StarsArgs {
    std::optional<double> brcs_year;
    std::string date;
    bool json = false;
};

// The catalog's mean places (space motion to the date, barycentric, no aberration) in BRCS.
int run_stars(const StarsArgs& a) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    std::optional<double> date_tt;
    if (!a.date.empty()) {
        int y = 0, m = 0, d = 0;
        char c1 = 0, c2 = 0;
        std::istringstream is(a.date);
        if (!(is >> y >> c1 >> m >> c2 >> d) || c1 != '-' || c2 != '-' || !is.eof()) {
            throw sh::Error(sh::ErrorCode::bad_input, "--date '" + a.date + "' is not YYYY-MM-DD");
        }
        date_tt = sh::astro::tt_from_utc({{y, m, d}, 0.0});
    }
    const double year = a.brcs_year ? *a.brcs_year : date_tt ? sh::astro::nearest_besselian_year(*date_tt) : 1970.0;
    const double tt = date_tt ? *date_tt : sh::astro::tt_from_besselian_epoch(year);
    const Eigen::Matrix3d brcs = sh::astro::brcs_from_gcrs(year);
    nlohmann::json stars = nlohmann::json::array();
    std::ostringstream text;
    text << "APOLLO NAVIGATION STARS: MEAN PLACES AT " << sh::astro::format_utc(tt) << " IN BRCS B" << year << "\n"
         << "CODE  NAME          HIP         X               Y               Z\n";
    for (const sh::astro::Star& s : catalog.stars()) {
        const Eigen::Vector3d u = brcs * sh::astro::star_direction_gcrs(s, tt, Eigen::Vector3d::Zero(), brcs);
        char line[160];
        std::snprintf(line, sizeof line, "%-4s  %-12s %6d  %14.10f  %14.10f  %14.10f\n", s.code.c_str(), s.name.c_str(),
                      s.hip, u.x(), u.y(), u.z());
        text << line;
        stars.push_back({{"code", s.code}, {"name", s.name}, {"hip", s.hip}, {"u_brcs", {u.x(), u.y(), u.z()}}});
    }
    if (a.json) {
        std::cout << nlohmann::json{{"version", sh::version()},
                                    {"brcs_year", year},
                                    {"date_utc", sh::astro::format_utc(tt)},
                                    {"stars", stars}}
                         .dump(1)
                  << "\n";
    } else {
        std::cout << text.str();
    }
    return ok;
}

struct SimulateArgs {
    std::string scenario, deck, truth;
    std::uint64_t seed = 1;
};

int run_simulate(const SimulateArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    sh::Scenario scenario = sh::read_scenario_file(a.scenario, bundled);
    if (!a.deck.empty() && a.deck != "-") {
        const std::size_t slash = a.deck.find_last_of('/');
        scenario.deck.source = slash == std::string::npos ? a.deck : a.deck.substr(slash + 1);
    }
    sh::Simulation sim = sh::simulate(scenario, a.seed, bundled);
    const std::string text = sh::deck::write_deck(sim.deck);
    // Number the truth's marks by the cards of the deck just written.
    const sh::deck::Deck written = sh::deck::read_deck(text, sim.deck.source, bundled);
    for (std::size_t b = 0; b < sim.truth.size(); ++b) {
        for (std::size_t k = 0; k < sim.truth[b].marks.size(); ++k) {
            sim.truth[b].marks[k].card = written.batches.at(b).marks.at(k).card;
        }
    }
    write_output(a.deck, text);
    std::string truth_path = a.truth;
    if (truth_path.empty() && !a.deck.empty() && a.deck != "-") truth_path = a.deck + ".truth.json";
    if (!truth_path.empty()) write_output(truth_path, sh::truth_json(sim, a.seed));
    return ok;
}

struct MonteCarloArgs {
    std::string scenario, json;
    int runs = 1000;
    int threads = 0;
    std::uint64_t seed = 1;
};

int run_montecarlo(const MonteCarloArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::Scenario scenario = sh::read_scenario_file(a.scenario, bundled);
    sh::MonteCarloSettings settings;
    settings.runs = a.runs;
    settings.threads = a.threads;
    settings.seed = a.seed;
    // A progress line on standard error, only for runs that take more than two seconds.
    bool shown = false;
    const auto start = std::chrono::steady_clock::now();
    settings.progress = [&shown, start](int done, int total) {
        if (std::chrono::steady_clock::now() - start < std::chrono::seconds(2)) return;
        std::cerr << "\rmontecarlo: " << done << "/" << total << " runs" << std::flush;
        shown = true;
    };
    const sh::MonteCarloResult result = sh::monte_carlo(scenario, settings, bundled);
    if (shown) std::cerr << "\n";
    std::cout << sh::format_monte_carlo(result);
    if (!a.json.empty()) write_output(a.json, sh::monte_carlo_json(result));
    return ok;
}

struct PlanArgs {
    std::string input, json;
};

// A plan of a scenario (JSON) or of a deck (card images, whose measured angles are not used).
int run_plan(const PlanArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    std::ifstream in(a.input, std::ios::binary);
    if (!in) throw sh::Error(sh::ErrorCode::io, "cannot read '" + a.input + "'");
    char first = ' ';
    while (in.get(first) && std::isspace(static_cast<unsigned char>(first))) {
    }
    const sh::PlanResult plan = first == '{' ? sh::plan_scenario(sh::read_scenario_file(a.input, bundled), bundled)
                                             : sh::plan_deck(sh::deck::read_deck_file(a.input, bundled), bundled);
    std::cout << sh::format_plan(plan);
    if (!a.json.empty()) write_output(a.json, sh::plan_json(plan));
    for (const auto& s : plan.solutions) {
        if (s.failure) return not_solved;
    }
    return ok;
}

}  // namespace

int main(int argc, char** argv) try {
    CLI::App app{"starhorizon " + sh::version() +
                 ": estimates the sighted horizon altitude and the sextant trunnion bias from spacecraft\n"
                 "star-horizon sightings (the Apollo RTCC H-2 star-horizon observation processor, rebuilt).\n"
                 "Exit status: 0 done, 1 bad command line, 2 bad input, 3 a batch not solved, 4 internal error,\n"
                 "5 solved but suspect."};
    app.set_version_flag("--version", "starhorizon " + sh::version());
    app.require_subcommand(1);

    ProcessArgs process;
    CLI::App* p = app.add_subcommand("process", "process a deck of card images and print the report");
    p->add_option("deck", process.deck, "the deck (docs/deck-format.md)")->required();
    p->add_option("--report", process.report, "write the report to FILE instead of standard output");
    p->add_option("--json", process.json, "also write everything in the report as JSON (docs/json-schema.md)");
    p->add_option("--csv", process.csv, "also write the final residual tables as CSV");

    EphemArgs ephem;
    CLI::App* e = app.add_subcommand("ephem", "print the predicted CSM state at every mark of a deck");
    e->add_option("deck", ephem.deck, "the deck")->required();
    e->add_flag("--json", ephem.json, "JSON instead of a table");

    StarsArgs stars;
    CLI::App* s = app.add_subcommand("stars", "list the star catalog with each star's BRCS unit vector");
    s->add_option("--brcs", stars.brcs_year, "Besselian year of the BRCS (default: nearest --date, else 1970)");
    s->add_option("--date", stars.date, "UTC date YYYY-MM-DD of the mean places (default: the BRCS epoch)");
    s->add_flag("--json", stars.json, "JSON instead of a table");

    SimulateArgs simulate;
    CLI::App* m = app.add_subcommand("simulate", "write the deck a scenario's sightings would give (docs/scenario-format.md)");
    m->add_option("scenario", simulate.scenario, "the scenario (JSON)")->required();
    m->add_option("--seed", simulate.seed, "noise seed (default 1)");
    m->add_option("--deck", simulate.deck, "write the deck to FILE (default: standard output)");
    m->add_option("--truth", simulate.truth, "write the truth JSON to FILE (default: DECK.truth.json with --deck)");

    MonteCarloArgs mc;
    CLI::App* c = app.add_subcommand("montecarlo", "estimate many simulated decks of a scenario: consistency statistics");
    c->add_option("scenario", mc.scenario, "the scenario (JSON; docs/scenario-format.md, \"dispersions\")")->required();
    c->add_option("--runs", mc.runs, "number of runs (default 1000)")->check(CLI::Range(2, 100000000));
    c->add_option("--threads", mc.threads, "threads (default: all the machine's)")->check(CLI::Range(0, 1024));
    c->add_option("--seed", mc.seed, "seed (default 1); the result does not depend on --threads");
    c->add_option("--json", mc.json, "also write the statistics as JSON");

    PlanArgs plan;
    CLI::App* n = app.add_subcommand("plan", "the covariance a set of planned marks would give, and each mark's share");
    n->add_option("input", plan.input, "a scenario (JSON) or a deck (its measured angles are not used)")->required();
    n->add_option("--json", plan.json, "also write the plan as JSON");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& err) {
        const int code = app.exit(err);
        return code == 0 ? ok : usage;
    }
    if (p->parsed()) return run_process(process);
    if (e->parsed()) return run_ephem(ephem);
    if (s->parsed()) return run_stars(stars);
    if (m->parsed()) return run_simulate(simulate);
    if (c->parsed()) return run_montecarlo(mc);
    if (n->parsed()) return run_plan(plan);
    return usage;
} catch (const sh::Error& e) {
    std::cerr << e.what() << "\n";
    return e.code() == sh::ErrorCode::bad_input || e.code() == sh::ErrorCode::io ? bad_input : internal;
} catch (const std::exception& e) {
    std::cerr << "starhorizon: internal error: " << e.what() << "\n";
    return internal;
}
