// Monte Carlo throughput: batch solutions a second on 2 threads for a 60-mark method-1 batch with
// 5 iterations. Goal: 20,000 a second (README, "Benchmarks").
// Run: make bench (or build/bin/bench_analysis)
#include <string>

#include <benchmark/benchmark.h>

#include "sixty_marks.hpp"
#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/output/analysis_output.hpp"

namespace sh = starhorizon;

namespace {

// A Monte Carlo of range(0) runs on range(1) threads, its rate as the counter `rate_name`.
void monte_carlo_rate(benchmark::State& state, const sh::deck::Scenario& s,
                      const sh::astro::StarCatalog& catalog, const char* rate_name) {
    sh::analysis::MonteCarloSettings settings;
    settings.runs = static_cast<int>(state.range(0));
    settings.threads = static_cast<int>(state.range(1));
    for (auto _ : state) {
        benchmark::DoNotOptimize(sh::analysis::monte_carlo(s, settings, catalog));
    }
    state.counters[rate_name] =
        benchmark::Counter(static_cast<double>(settings.runs) * static_cast<double>(state.iterations()),
                           benchmark::Counter::kIsRate);
}

void BM_MonteCarloSolutionsPerSecond(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    sh::deck::Scenario s = sh::bench::sixty_mark_scenario(catalog, 5, sh::deck::MethodSelection::trunnion);
    s.dispersions.truth = sh::deck::ScenarioDispersions::Truth::apriori;
    monte_carlo_rate(state, s, catalog, "solutions_per_second");
}
BENCHMARK(BM_MonteCarloSolutionsPerSecond)
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The Monte Carlo of the 60-mark SOLVE H BIAS VECTOR batch, 5 iterations (each run re-predicts
// every iterate). Goal: 100 runs a second on 2 threads.
void BM_NavigationMonteCarloRunsPerSecond(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    const sh::deck::Scenario s = sh::bench::sixty_mark_navigation_scenario(catalog, 5);
    monte_carlo_rate(state, s, catalog, "runs_per_second");
}
BENCHMARK(BM_NavigationMonteCarloRunsPerSecond)
    ->Args({200, 1})
    ->Args({200, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The bundled navigation scenario's Monte Carlo (data/scenarios/apollo8-navigation.json: two
// translunar SOLVE H BIAS VECTOR batches, the second APRIORI PREVIOUS), as `starhorizon montecarlo`
// runs it. Goal: 150 runs a second on 2 threads.
void BM_NavigationScenarioMonteCarloRunsPerSecond(benchmark::State& state) {
    const sh::astro::StarCatalog catalog = sh::astro::StarCatalog::bundled();
    const sh::deck::Scenario s = sh::deck::read_scenario_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/apollo8-navigation.json", catalog);
    monte_carlo_rate(state, s, catalog, "runs_per_second");
}
BENCHMARK(BM_NavigationScenarioMonteCarloRunsPerSecond)
    ->Args({100, 1})
    ->Args({100, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
