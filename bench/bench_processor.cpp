// The processor end to end: a 60-mark deck through parse, predict, 10 iterations of both methods
// and the report. Goal: under 20 ms.  Run: make bench (or build/bin/bench_processor)
#include <fstream>
#include <iterator>
#include <string>

#include <benchmark/benchmark.h>

#include "sixty_marks.hpp"
#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;

namespace {

// The 60-mark batch with 10 iterations of both methods, written as a deck.
std::string sixty_mark_deck(const sh::astro::StarCatalog& catalog) {
    const sh::deck::Scenario s = sh::bench::sixty_mark_scenario(catalog, 10, sh::deck::MethodSelection::both);
    return sh::deck::write_deck(sh::analysis::simulate(s, 1, catalog).deck);
}

void BM_ProcessSixtyMarkDeck(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    const std::string text = sixty_mark_deck(catalog);
    for (auto _ : state) {
        const sh::deck::Deck deck = sh::deck::read_deck(text, "bench.deck", catalog);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        benchmark::DoNotOptimize(sh::output::format_report(deck, result));
        state.counters["marks"] = static_cast<double>(deck.batches.at(0).marks.size());
    }
}
BENCHMARK(BM_ProcessSixtyMarkDeck)->Unit(benchmark::kMillisecond);

// The 60-mark batch with SOLVE H BIAS VECTOR and 5 iterations (each re-predicting the trajectory
// with its state transition matrix), parse to report. Goal: under 50 ms.
void BM_ProcessSixtyMarkNavigationDeck(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    const std::string text = sh::deck::write_deck(
        sh::analysis::simulate(sh::bench::sixty_mark_navigation_scenario(catalog, 5), 1, catalog).deck);
    for (auto _ : state) {
        const sh::deck::Deck deck = sh::deck::read_deck(text, "bench.deck", catalog);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        if (!result.ok()) state.SkipWithError("the navigation deck did not solve");
        benchmark::DoNotOptimize(sh::output::format_report(deck, result));
        state.counters["marks"] = static_cast<double>(deck.batches.at(0).marks.size());
    }
}
BENCHMARK(BM_ProcessSixtyMarkNavigationDeck)->Unit(benchmark::kMillisecond);

// What the Python package's starhorizon.process does in C++ (bench/bench_python.py compares the
// two): the bundled translunar deck read, processed, and formatted as the report and the JSON.
void BM_ProcessTranslunarDeckReportAndJson(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    std::ifstream in(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (text.empty()) state.SkipWithError("cannot read data/decks/apollo8-translunar.deck");
    for (auto _ : state) {
        const sh::deck::Deck deck = sh::deck::read_deck(text, "apollo8-translunar.deck", catalog);
        const sh::processing::ProcessResult result =
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
        benchmark::DoNotOptimize(sh::output::format_report(deck, result));
        benchmark::DoNotOptimize(sh::output::format_json(deck, result));
    }
}
BENCHMARK(BM_ProcessTranslunarDeckReportAndJson)->Unit(benchmark::kMillisecond);

}  // namespace
