#include "starhorizon/frontend/process_file.hpp"

#include "starhorizon/astro/star_catalog.hpp"

namespace starhorizon::frontend {

std::vector<SolutionSummary> ProcessedDeck::solutions() const {
    std::vector<SolutionSummary> out;
    for (const processing::BatchRun& run : result.batches) {
        for (std::size_t i = 0; i < run.solutions.size(); ++i) {
            const processing::Solution& s = run.solutions[i];
            const processing::Verdict& verdict = run.verdicts.at(i);
            const processing::State& state = s.state();
            SolutionSummary summary;
            summary.batch_index = run.batch_index;
            summary.batch = deck.batches.at(run.batch_index).name;
            summary.method = s.method;
            summary.status = processing::solution_status(s, verdict);
            summary.h_km = state.h_km();
            summary.sigma_h_km = state.sigma_h_km();
            summary.bias_mrad = state.bias_mrad();
            summary.sigma_bias_mrad = state.sigma_bias_mrad();
            summary.rho = state.rho();
            summary.reasons = s.failure ? std::vector<std::string>{*s.failure} : verdict.reasons;
            out.push_back(std::move(summary));
        }
    }
    return out;
}

ProcessedDeck process_file(const std::string& path, const ProcessFileOptions& options) {
    // The CLI's `process`, composed the same way (apps/starhorizon.cpp): the deck names its stars
    // from the bundled catalog, and is processed with that catalog and its own STARVEC stars.
    const astro::StarCatalog bundled = astro::StarCatalog::bundled();
    ProcessedDeck processed;
    processed.deck = deck::read_deck_file(path, bundled);
    processed.result = processing::process_deck(
        processed.deck, deck::catalog_with_user_stars(bundled, processed.deck), options.processing);
    if (options.report)
        processed.report = output::format_report(processed.deck, processed.result, options.format);
    if (options.json) processed.json = output::format_json(processed.deck, processed.result, options.format);
    processed.status = exit_status_for(processed.result);
    return processed;
}

}  // namespace starhorizon::frontend
