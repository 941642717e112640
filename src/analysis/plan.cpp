// The sighting-plan covariance (plan.hpp): each batch's problem (processing/batch_problem.hpp)
// at its a priori.

#include "starhorizon/analysis/plan.hpp"

#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon::analysis {

namespace {

using processing::BatchCarry;
using processing::BatchGeometry;
using processing::BatchProblem;
using processing::MarkGeometry;

// Each mark's row of a plan: its geometry, dm/dh and its information.
std::vector<PlannedMark> planned_marks(const std::vector<MarkGeometry>& marks,
                                       const processing::AprioriInformation& info) {
    std::vector<PlannedMark> out;
    for (std::size_t j = 0; j < info.marks.size(); ++j) {
        PlannedMark m;
        m.card = marks[j].card;
        m.tt_s = marks[j].tt_s;
        m.star = marks[j].star_code.empty() ? marks[j].star_name : marks[j].star_code;
        m.star_name = marks[j].star_name;
        m.horizon = marks[j].horizon;
        m.range_km = marks[j].csm_brcs.r_km.norm();
        m.rejection = info.marks[j].rejection;
        m.weight = info.marks[j].weight;
        m.dm_dh_mrad_per_km = info.marks[j].dm_dh_mrad_per_km;
        m.information_fraction = info.information[j];
        out.push_back(m);
    }
    return out;
}

}  // namespace

PlanResult plan_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                     const processing::ProcessOptions& options) {
    PlanResult plan;
    plan.source = deck.source;
    const astro::StarCatalog all_stars = deck::catalog_with_user_stars(catalog, deck);
    const astro::PredictorEnvironment env = processing::deck_environment(deck, options);
    BatchCarry previous;  // the previous batch's planned states
    for (std::size_t b = 0; b < deck.batches.size(); ++b) {
        const deck::Batch& batch = deck.batches[b];
        std::vector<PlannedSolution> current;
        try {
            const processing::StartVector start = processing::start_vector(deck, batch, previous, env);
            const BatchProblem problem(std::make_shared<const BatchGeometry>(processing::make_batch_geometry(
                                           deck, b, start.vector, all_stars, env, options.predictor)),
                                       previous);
            for (const processing::MethodProblem& method : problem.methods()) {
                PlannedSolution ps;
                ps.batch = batch.name;
                ps.method = method.method();
                ps.apriori = method.horizon_apriori();
                ps.apriori_state = method.apriori();
                const processing::AprioriInformation info = method.information_at_apriori();
                ps.planned = info.planned;
                ps.failure = info.failure;
                ps.marks = planned_marks(problem.marks(), info);
                if (info.planned) {
                    ps.observability = processing::observability(*info.planned, info.information);
                    std::vector<geometry::Horizon> horizons;
                    for (const processing::MarkGeometry& m : problem.marks()) horizons.push_back(m.horizon);
                    ps.undetermined =
                        processing::observability_reasons(*ps.observability, *info.planned, horizons);
                }
                current.push_back(std::move(ps));
            }
        } catch (const Error& e) {
            // As the processor: a batch that cannot be made is not planned, and says why.
            current.clear();
            for (const processing::Method method : processing::batch_methods(batch)) {
                PlannedSolution ps;
                ps.batch = batch.name;
                ps.method = method;
                ps.failure = std::string("the batch could not be processed: ") + e.what();
                current.push_back(ps);
            }
        }
        previous = {};
        for (const PlannedSolution& p : current) {
            if (p.planned) previous.states.emplace_back(p.method, *p.planned);
        }
        plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
    }
    return plan;
}

PlanResult plan_scenario(const deck::Scenario& scenario, const astro::StarCatalog& catalog,
                         const processing::ProcessOptions& options) {
    deck::Scenario quiet = scenario;
    for (auto& b : quiet.batches) b.noise_mrad = 0.0;
    // Each planned mark with the card it has in the deck simulate writes.
    Simulation simulated = simulate(quiet, 1, catalog, options);
    (void)write_simulated_deck(simulated);
    for (std::size_t b = 0; b < simulated.deck.batches.size(); ++b) {
        for (std::size_t k = 0; k < simulated.deck.batches[b].marks.size(); ++k)
            simulated.deck.batches[b].marks[k].card = simulated.truth[b].marks[k].card;
    }
    PlanResult plan = plan_deck(simulated.deck, catalog, options);
    plan.source = scenario.source;
    return plan;
}

}  // namespace starhorizon::analysis
