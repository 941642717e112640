// starhorizon: the command-line front end of the star-horizon observation processor.
// A thin composition: parse the arguments, call the library, write its formatted output.
//
// The rules every front end shares are the library's (starhorizon/frontend/): the exit statuses
// and the line a failure prints, telling a scenario from a deck, the option numbers, and the
// outputs, written whole or not at all and never over an input.

#include <chrono>
#include <cstdint>
#include <ctime>
#include <exception>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/astro/data_check.hpp"
#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/values.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "starhorizon/frontend/inputs.hpp"
#include "starhorizon/frontend/numbers.hpp"
#include "starhorizon/frontend/outputs.hpp"
#include "starhorizon/output/analysis_output.hpp"
#include "starhorizon/output/data_check_output.hpp"
#include "starhorizon/output/ndm_output.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/output/simulation_output.hpp"
#include "starhorizon/output/table_output.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/trajectory.hpp"
#include "starhorizon/starhorizon.hpp"

namespace sh = starhorizon;
namespace fe = starhorizon::frontend;
using fe::ExitStatus;
using fe::Outputs;

namespace {

int status(ExitStatus s) {
    return static_cast<int>(s);
}

// A seed: a whole number from 0 to 2^64 - 1 (no sign, no wrapping, no rounding).
std::uint64_t parse_seed(const std::string& text) {
    return fe::parse_whole_number("--seed", text, 0, fe::max_seed);
}

// A progress line on standard error for work that takes more than two seconds, rewritten at most
// twice a second, and ended when the work is.
class ProgressLine {
public:
    template <typename Text>
    void show(const Text& text) {
        const auto now = std::chrono::steady_clock::now();
        if (now - start_ < std::chrono::seconds(2) || now - last_ < std::chrono::milliseconds(500)) return;
        last_ = now;
        const std::string line = text();
        std::cerr << "\r" << line << std::string(line.size() < width_ ? width_ - line.size() : 0, ' ')
                  << std::flush;
        width_ = line.size();
    }
    ~ProgressLine() {
        if (width_ > 0) std::cerr << "\n";
    }
    ProgressLine() = default;
    ProgressLine(const ProgressLine&) = delete;
    ProgressLine& operator=(const ProgressLine&) = delete;

private:
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now(), last_{};
    std::size_t width_ = 0;
};

// process's progress: the batch, the method, the fit (editing refits) and the iteration.
sh::processing::ProcessOptions process_options(const sh::deck::Deck& deck, ProgressLine& line) {
    sh::processing::ProcessOptions options;
    options.progress = [&deck, &line](const sh::processing::ProcessProgress& p) {
        line.show([&] {
            return "process: batch " + deck.batches[p.batch].name + " (" + std::to_string(p.batch + 1) +
                   " of " + std::to_string(p.batches) + "), method " +
                   std::to_string(static_cast<int>(p.method)) + ", fit " + std::to_string(p.iteration.fit) +
                   ", iteration " + std::to_string(p.iteration.iteration) + " of " +
                   std::to_string(p.iteration.iterations);
        });
    };
    return options;
}

// The CCSDS messages' options (docs/ndm.md): a frame name, checked by CLI11 against these.
std::vector<std::string> ndm_frames() {
    return {"EME2000", "ICRF"};
}

sh::output::NdmSettings ndm_settings(const std::string& frame) {
    sh::output::NdmSettings settings;
    settings.frame = frame == "ICRF" ? sh::output::NdmFrame::icrf : sh::output::NdmFrame::eme2000;
    settings.creation_date = sh::output::ndm_creation_date(std::time(nullptr));
    return settings;
}

// --oem-step: whole seconds, 1 s to a day.
double oem_step_s(const std::string& step) {
    return static_cast<double>(fe::parse_whole_number("--oem-step", step, 1, 86400));
}

struct ProcessArgs {
    std::string deck, report, json, csv, opm, oem;
    std::string opm_frame = "EME2000", opm_covariance = "REF_FRAME", oem_frame = "EME2000", oem_step = "60";
};

// The solutions of the vector that --opm and --oem write: the deck must have one (known before
// it is processed), and standard output takes one OPM only.
std::vector<sh::output::OpmFile> vector_solutions(const sh::deck::Deck& deck, const ProcessArgs& a) {
    const std::vector<sh::output::OpmFile> files = sh::output::opm_files(deck, a.opm.empty() ? "-" : a.opm);
    for (const auto& [option, path] : {std::pair{"--opm", a.opm}, std::pair{"--oem", a.oem}}) {
        if (!path.empty() && files.empty()) {
            throw fe::UsageError(
                std::string(option) + " '" + path +
                "': the deck solves for no CSM vector (no batch has SOLVE ... VECTOR), so there "
                "is no solved vector to write" +
                (std::string(option) == "--oem" ? " (ephem --oem writes the predicted trajectory)" : ""));
        }
    }
    if (a.opm == "-" && files.size() > 1) {
        throw fe::UsageError(
            "--opm -: the deck has " + std::to_string(files.size()) +
            " solutions of the CSM vector and an OPM holds one: give a file name (each solution's "
            "OPM is then FILE with .BATCH.mN before its extension)");
    }
    return files;
}

int run_process(const ProcessArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Deck deck = sh::deck::read_deck_file(a.deck, bundled);
    Outputs outputs;
    fe::add_deck_inputs(outputs, a.deck, deck);
    sh::processing::ProcessResult result;
    outputs.primary("--report", a.report,
                    [&](std::ostream& os) { sh::output::write_report(os, deck, result); });
    outputs.output("--json", a.json, [&](std::ostream& os) { sh::output::write_json(os, deck, result); });
    outputs.output("--csv", a.csv, [&](std::ostream& os) { os << sh::output::format_csv(deck, result); });
    // The CCSDS messages (docs/ndm.md), written only when every solution of the vector solved.
    const bool ndm = !a.opm.empty() || !a.oem.empty();
    const std::vector<sh::output::OpmFile> solutions =
        ndm ? vector_solutions(deck, a) : std::vector<sh::output::OpmFile>{};
    const double step_s = oem_step_s(a.oem_step);
    sh::output::NdmSettings opm_settings = ndm_settings(a.opm_frame);
    opm_settings.covariance =
        a.opm_covariance == "RTN" ? sh::output::CovarianceAxes::rtn : sh::output::CovarianceAxes::ref_frame;
    const sh::output::NdmSettings oem_settings = ndm_settings(a.oem_frame);
    std::vector<sh::output::OpmMessage> opms(a.opm.empty() ? 0 : solutions.size());
    sh::output::OemMessage oem;
    Outputs with_ndm = outputs;
    for (std::size_t k = 0; k < opms.size(); ++k) {
        with_ndm.output("--opm", solutions[k].path,
                        [&opms, k](std::ostream& os) { sh::output::write_opm(os, opms[k]); });
    }
    with_ndm.output("--oem", a.oem, [&](std::ostream& os) { sh::output::write_oem(os, oem); });
    with_ndm.check();
    {
        ProgressLine line;
        result = sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(bundled, deck),
                                              process_options(deck, line));
    }
    const std::string unsolved = sh::output::unsolved_vector(deck, result, solutions);
    if (ndm && unsolved.empty()) {
        if (!a.opm.empty()) opms = sh::output::solution_opms(deck, result, solutions, opm_settings);
        if (!a.oem.empty()) {
            oem = sh::output::trajectory_oem(
                deck, result, sh::processing::solution_trajectories(deck, result, step_s), oem_settings,
                "the trajectory of each solution of the CSM vector over its batch's marks");
        }
    }
    (ndm && unsolved.empty() ? with_ndm : outputs).write_all();
    if (ndm && !unsolved.empty())
        std::cerr << "starhorizon: --opm and --oem not written: " << unsolved << "\n";
    const ExitStatus verdict = fe::exit_status_for(result);
    if (const auto line = fe::verdict_line(verdict); !line.empty())
        std::cerr << "starhorizon: " << line << "\n";
    return status(verdict);
}

struct EphemArgs {
    std::string deck, report, json, oem, oem_frame = "EME2000", oem_step = "60";
};

// The predicted CSM state at every mark, relative to the batch's horizon body, BRCS; and the
// predicted trajectory as a CCSDS OEM (written only when every batch was predicted).
int run_ephem(const EphemArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Deck deck = sh::deck::read_deck_file(a.deck, bundled);
    Outputs outputs;
    fe::add_deck_inputs(outputs, a.deck, deck);
    sh::processing::ProcessResult result;
    outputs.primary("--report", a.report,
                    [&](std::ostream& os) { sh::output::write_mark_states(os, deck, result); });
    outputs.output("--json", a.json,
                   [&](std::ostream& os) { sh::output::write_mark_states_json(os, deck, result); });
    const double step_s = oem_step_s(a.oem_step);
    const sh::output::NdmSettings settings = ndm_settings(a.oem_frame);
    sh::output::OemMessage oem;
    Outputs with_oem = outputs;
    with_oem.output("--oem", a.oem, [&](std::ostream& os) { sh::output::write_oem(os, oem); });
    with_oem.check();
    result = sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(bundled, deck));
    const ExitStatus predicted = fe::exit_status_for_prediction(result);
    const bool write_oem = !a.oem.empty() && predicted == ExitStatus::done;
    if (write_oem) {
        oem = sh::output::trajectory_oem(
            deck, result, sh::processing::predicted_trajectories(deck, result, step_s), settings,
            "the predicted trajectory of each batch over its marks, from the vector they were sighted along");
    }
    (write_oem ? with_oem : outputs).write_all();
    if (!a.oem.empty() && !write_oem)
        std::cerr << "starhorizon: --oem not written: a batch was not predicted\n";
    return status(predicted);
}

struct StarsArgs {
    std::optional<std::string> brcs;
    std::string date, report, json;
};

// The catalog's mean places (space motion to the date, barycentric, no aberration) in BRCS.
int run_stars(const StarsArgs& a) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    Outputs outputs;
    fe::add_bundled_inputs(outputs);
    sh::output::MeanPlaces places;
    outputs.primary("--report", a.report,
                    [&](std::ostream& os) { os << sh::output::format_mean_places(places); });
    outputs.output("--json", a.json, [&](std::ostream& os) { os << sh::output::mean_places_json(places); });
    outputs.check();
    // The option values are checked as the DATE and BRCS cards are.
    std::optional<double> date_tt;
    if (!a.date.empty()) {
        std::string why;
        const auto date = sh::deck::values::parse_date(a.date, why);
        if (!date) throw sh::Error(sh::ErrorCode::bad_input, "--date '" + a.date + "' " + why);
        try {
            date_tt = sh::astro::tt_from_utc(sh::astro::UtcTime{*date, 0.0});
        } catch (const sh::Error& e) {
            throw sh::Error(sh::ErrorCode::bad_input,
                            "--date '" + a.date + "' cannot be converted to TT: " + e.what());
        }
    }
    std::optional<double> brcs_year;
    if (a.brcs) {
        brcs_year = fe::parse_real("--brcs", *a.brcs);
        if (const std::string why = sh::deck::values::brcs_year(*brcs_year); !why.empty()) {
            throw sh::Error(sh::ErrorCode::bad_input, "--brcs '" + *a.brcs + "' " + why);
        }
    }
    const double year = brcs_year ? *brcs_year
                        : date_tt ? sh::astro::nearest_besselian_year(*date_tt)
                                  : 1970.0;
    if (const std::string why = sh::deck::values::brcs_year(year); !brcs_year && !why.empty()) {
        throw sh::Error(sh::ErrorCode::bad_input, "--date '" + a.date + "': the BRCS of its Besselian year " +
                                                      std::to_string(static_cast<int>(year)) + " " + why +
                                                      " (as a BRCS card): give --brcs");
    }
    const double tt = date_tt ? *date_tt : sh::astro::tt_from_besselian_epoch(year);
    places = sh::output::mean_places(catalog, year, tt);
    outputs.write_all();
    return status(ExitStatus::done);
}

struct SimulateArgs {
    std::string scenario, deck, truth, seed = "1";
};

int run_simulate(const SimulateArgs& a) {
    const std::uint64_t seed = parse_seed(a.seed);
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    sh::deck::Scenario scenario = sh::deck::read_scenario_file(a.scenario, bundled);
    if (!a.deck.empty() && a.deck != "-") {
        const std::size_t slash = a.deck.find_last_of('/');
        scenario.deck.source = slash == std::string::npos ? a.deck : a.deck.substr(slash + 1);
    }
    Outputs outputs;
    fe::add_scenario_inputs(outputs, a.scenario, scenario.deck);
    std::string text;
    sh::analysis::Simulation sim;
    std::string truth_path = a.truth;
    if (truth_path.empty() && !a.deck.empty() && a.deck != "-") truth_path = a.deck + ".truth.json";
    outputs.primary("--deck", a.deck, [&](std::ostream& os) { os << text; });
    outputs.output("--truth", truth_path, [&](std::ostream& os) { os << sh::output::truth_json(sim, seed); });
    outputs.check();
    sim = sh::analysis::simulate(scenario, seed, bundled);
    text = sh::analysis::write_simulated_deck(sim);  // the truth's marks carry the deck's cards
    outputs.write_all();
    return status(ExitStatus::done);
}

struct MonteCarloArgs {
    std::string scenario, report, json, seed = "1", runs = "1000", threads = "0";
};

int run_montecarlo(const MonteCarloArgs& a) {
    const auto runs = static_cast<int>(fe::parse_whole_number("--runs", a.runs, fe::min_runs, fe::max_runs));
    const auto threads = static_cast<int>(fe::parse_whole_number("--threads", a.threads, 0, fe::max_threads));
    const std::uint64_t seed = parse_seed(a.seed);
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const sh::deck::Scenario scenario = sh::deck::read_scenario_file(a.scenario, bundled);
    Outputs outputs;
    fe::add_scenario_inputs(outputs, a.scenario, scenario.deck);
    sh::analysis::MonteCarloResult result;
    outputs.primary("--report", a.report,
                    [&](std::ostream& os) { os << sh::output::format_monte_carlo(result); });
    outputs.output("--json", a.json, [&](std::ostream& os) { os << sh::output::monte_carlo_json(result); });
    outputs.check();
    sh::analysis::MonteCarloSettings settings;
    settings.runs = runs;
    settings.threads = threads;
    settings.seed = seed;
    {
        ProgressLine line;
        settings.progress = [&line](int done, int total) {
            line.show([&] {
                return "montecarlo: " + std::to_string(done) + "/" + std::to_string(total) + " runs";
            });
        };
        result = sh::analysis::monte_carlo(scenario, settings, bundled);
    }
    outputs.write_all();
    const ExitStatus verdict = fe::exit_status_for(result);
    if (verdict == ExitStatus::not_solved) {
        std::cerr
            << "starhorizon: a batch and method has fewer than 2 successful runs: no statistics (see the "
               "report's FAILED runs)\n";
    } else if (verdict == ExitStatus::suspect) {
        std::cerr << "starhorizon: the estimates are NOT CONSISTENT with their covariance (see the report)\n";
    }
    return status(verdict);
}

struct PlanArgs {
    std::string input, report, json;
};

// A plan of a scenario (JSON) or of a deck (card images, whose measured angles are not used).
int run_plan(const PlanArgs& a) {
    const sh::astro::StarCatalog bundled = sh::astro::StarCatalog::bundled();
    const bool scenario = fe::input_kind(a.input) == fe::InputKind::scenario;
    Outputs outputs;
    sh::analysis::PlanResult plan;
    std::optional<sh::deck::Deck> deck;
    std::optional<sh::deck::Scenario> planned;
    if (!scenario) {
        deck = sh::deck::read_deck_file(a.input, bundled);
        fe::add_deck_inputs(outputs, a.input, *deck);
    } else {
        planned = sh::deck::read_scenario_file(a.input, bundled);
        fe::add_scenario_inputs(outputs, a.input, planned->deck);
    }
    outputs.primary("--report", a.report, [&](std::ostream& os) { sh::output::write_plan(os, plan); });
    outputs.output("--json", a.json, [&](std::ostream& os) { sh::output::write_plan_json(os, plan); });
    outputs.check();
    plan =
        scenario ? sh::analysis::plan_scenario(*planned, bundled) : sh::analysis::plan_deck(*deck, bundled);
    outputs.write_all();
    const ExitStatus verdict = fe::exit_status_for(plan);
    if (verdict == ExitStatus::suspect) {
        std::cerr
            << "starhorizon: planned, but the marks would leave a solved parameter undetermined (suspect: "
               "see the plan's UNDETERMINED lines)\n";
    }
    return status(verdict);
}

struct CheckEphemerisArgs {
    std::string file, report, json;
};

// Every record of an SPK file (default: the bundled excerpt), and its provenance when it has one.
int run_check_ephemeris(const CheckEphemerisArgs& a) {
    const std::string path = a.file.empty() ? sh::astro::data_file("ephemeris/de440-1960-2040.bsp") : a.file;
    Outputs outputs;
    fe::add_spk_inputs(outputs, "the SPK file", path);
    fe::add_bundled_inputs(outputs);
    sh::astro::EphemerisCheck check;
    outputs.primary("--report", a.report,
                    [&](std::ostream& os) { os << sh::output::format_ephemeris_check(check); });
    outputs.output("--json", a.json,
                   [&](std::ostream& os) { os << sh::output::ephemeris_check_json(check); });
    outputs.check();
    check = sh::astro::check_ephemeris(path);
    outputs.write_all();
    if (!check.provenance_matches()) {
        std::cerr << "starhorizon: '" << path << "' is not the file its provenance ("
                  << check.provenance->path << ") describes: size or SHA-256 differs\n";
        return status(ExitStatus::bad_input);
    }
    return status(ExitStatus::done);
}

// Help and version text go to standard output too: a failed write is an error there as well.
int flushed(ExitStatus done) {
    std::cout.flush();
    if (!std::cout) {
        std::cerr << "starhorizon: cannot write standard output\n";
        return status(ExitStatus::bad_input);
    }
    return status(done);
}

}  // namespace

int main(int argc, char** argv) try {
    // An exception that escapes a noexcept function (out of memory while a destructor frees a
    // large tree) still leaves no temporary file, and exits 4 with a message.
    fe::install_terminate_handler();
    CLI::App app{
        "starhorizon " + sh::version() +
        ": estimates the sighted horizon altitude and the sextant trunnion bias from spacecraft\n"
        "star-horizon sightings (the Apollo RTCC H-2 star-horizon observation processor, rebuilt).\n"
        "Every output option takes a FILE, or - for standard output; the report goes to standard output\n"
        "unless --report names a file or another output is -. Outputs are written whole or not at all,\n"
        "and never over an input or another output.\n"
        "Exit status: 0 done, 1 bad command line, 2 bad input or an unwritable output, 3 a batch not\n"
        "solved, 4 internal error, 5 solved but suspect."};
    app.set_version_flag("--version", "starhorizon " + sh::version());
    app.require_subcommand(1);
    const char* report_help = "write the report to FILE (default: standard output)";

    ProcessArgs process;
    CLI::App* p = app.add_subcommand("process", "process a deck of card images and print the report");
    p->add_option("deck", process.deck, "the deck (docs/deck-format.md)")->required();
    p->add_option("--report", process.report, report_help);
    p->add_option("--json", process.json,
                  "also write everything in the report as JSON (docs/json-schema.md)");
    p->add_option("--csv", process.csv, "also write the final residual tables as CSV");
    p->add_option(
        "--opm", process.opm,
        "also write each solution of the CSM vector as a CCSDS OPM (docs/ndm.md; several: FILE with "
        ".BATCH.mN before its extension)");
    p->add_option("--opm-frame", process.opm_frame, "the OPM's REF_FRAME: EME2000 (default) or ICRF")
        ->check(CLI::IsMember(ndm_frames()))
        ->type_name("FRAME");
    p->add_option("--opm-covariance", process.opm_covariance,
                  "the OPM covariance's COV_REF_FRAME: REF_FRAME (default, the state's) or RTN")
        ->check(CLI::IsMember({"REF_FRAME", "RTN"}))
        ->type_name("AXES");
    p->add_option(
        "--oem", process.oem,
        "also write the trajectory of each solution of the CSM vector as a CCSDS OEM (docs/ndm.md)");
    p->add_option("--oem-frame", process.oem_frame, "the OEM's REF_FRAME: EME2000 (default) or ICRF")
        ->check(CLI::IsMember(ndm_frames()))
        ->type_name("FRAME");
    p->add_option("--oem-step", process.oem_step, "the OEM's step, 1 to 86400 s (default 60)")
        ->type_name("SECONDS");

    EphemArgs ephem;
    CLI::App* e = app.add_subcommand("ephem", "print the predicted CSM state at every mark of a deck");
    e->add_option("deck", ephem.deck, "the deck")->required();
    e->add_option("--report", ephem.report, report_help);
    e->add_option("--json", ephem.json, "also write the states as JSON (docs/json-schema.md)");
    e->add_option("--oem", ephem.oem, "also write the predicted trajectory as a CCSDS OEM (docs/ndm.md)");
    e->add_option("--oem-frame", ephem.oem_frame, "the OEM's REF_FRAME: EME2000 (default) or ICRF")
        ->check(CLI::IsMember(ndm_frames()))
        ->type_name("FRAME");
    e->add_option("--oem-step", ephem.oem_step, "the OEM's step, 1 to 86400 s (default 60)")
        ->type_name("SECONDS");

    StarsArgs stars;
    CLI::App* s = app.add_subcommand("stars", "list the star catalog with each star's BRCS unit vector");
    s->add_option("--brcs", stars.brcs, "Besselian year of the BRCS (default: nearest --date, else 1970)")
        ->type_name("YEAR");
    s->add_option("--date", stars.date, "UTC date YYYY-MM-DD of the mean places (default: the BRCS epoch)");
    s->add_option("--report", stars.report, report_help);
    s->add_option("--json", stars.json, "also write the list as JSON (docs/json-schema.md)");

    SimulateArgs simulate;
    CLI::App* m = app.add_subcommand(
        "simulate", "write the deck a scenario's sightings would give (docs/scenario-format.md)");
    m->add_option("scenario", simulate.scenario, "the scenario (JSON)")->required();
    m->add_option("--seed", simulate.seed, "noise seed, 0 to 2^64 - 1 (default 1)")->type_name("N");
    m->add_option("--deck", simulate.deck, "write the deck to FILE (default: standard output)");
    m->add_option("--truth", simulate.truth,
                  "write the truth JSON to FILE (default: DECK.truth.json with --deck FILE)");

    MonteCarloArgs mc;
    CLI::App* c = app.add_subcommand("montecarlo",
                                     "estimate many simulated decks of a scenario: consistency statistics");
    c->add_option("scenario", mc.scenario, "the scenario (JSON; docs/scenario-format.md, \"dispersions\")")
        ->required();
    c->add_option("--runs", mc.runs, "number of runs, 2 to 100000000 (default 1000)")->type_name("N");
    c->add_option("--threads", mc.threads, "threads, at most 64 (default 0: all the machine's)")
        ->type_name("T");
    c->add_option("--seed", mc.seed,
                  "seed, 0 to 2^64 - 1 (default 1); the result does not depend on --threads")
        ->type_name("S");
    c->add_option("--report", mc.report, report_help);
    c->add_option("--json", mc.json, "also write the statistics as JSON");

    PlanArgs plan;
    CLI::App* n =
        app.add_subcommand("plan", "the covariance a set of planned marks would give, and each mark's share");
    n->add_option("input", plan.input, "a scenario (JSON) or a deck (its measured angles are not used)")
        ->required();
    n->add_option("--report", plan.report, report_help);
    n->add_option("--json", plan.json, "also write the plan as JSON");

    CheckEphemerisArgs check;
    CLI::App* k = app.add_subcommand(
        "check-ephemeris", "check every record of an SPK file, and the bundled one against its provenance");
    k->add_option("file", check.file, "the SPK file (default: the bundled DE440 excerpt)");
    k->add_option("--report", check.report, report_help);
    k->add_option("--json", check.json, "also write the check as JSON (docs/json-schema.md)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& err) {
        const int code = app.exit(err);
        return flushed(code == 0 ? ExitStatus::done : ExitStatus::usage);
    }
    if (p->parsed()) return run_process(process);
    if (e->parsed()) return run_ephem(ephem);
    if (s->parsed()) return run_stars(stars);
    if (m->parsed()) return run_simulate(simulate);
    if (c->parsed()) return run_montecarlo(mc);
    if (n->parsed()) return run_plan(plan);
    if (k->parsed()) return run_check_ephemeris(check);
    return status(ExitStatus::usage);
} catch (...) {
    const fe::Failure failure = fe::failure_of(std::current_exception());
    std::cerr << failure.message << "\n";
    return status(failure.status);
}
