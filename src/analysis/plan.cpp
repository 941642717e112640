// The sighting-plan covariance (plan.hpp).

#include "starhorizon/analysis/plan.hpp"

#include <cmath>

#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon {

PlanResult plan_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                     const ProcessOptions& options) {
    PlanResult plan;
    plan.source = deck.source;
    const astro::StarCatalog all_stars = deck::catalog_with_user_stars(catalog, deck);
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    std::vector<MethodSolution> previous;  // the previous batch's planned solutions
    for (const deck::Batch& batch : deck.batches) {
        std::vector<MarkGeometry> marks;
        std::vector<MarkInput> inputs;
        std::vector<PlannedSolution> current;
        try {
            marks = batch_geometry(deck, batch, env, options.predictor, all_stars);
            for (const MarkGeometry& m : marks) inputs.push_back(m.input);
        } catch (const Error& e) {
            // As the processor: a batch that cannot be predicted is not planned, and says why.
            for (const Method method : batch_methods(batch)) {
                PlannedSolution ps;
                ps.batch = batch.name;
                ps.method = method;
                ps.failure = std::string("the batch could not be processed: ") + e.what();
                current.push_back(ps);
            }
            plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
            previous.clear();
            continue;
        }
        for (const Method method : batch_methods(batch)) {
            PlannedSolution ps;
            ps.batch = batch.name;
            ps.method = method;
            Apriori apriori;
            try {
                apriori = batch_apriori(batch, previous);
            } catch (const Error& e) {
                ps.failure = e.what();
                current.push_back(ps);
                continue;
            }
            ps.apriori = Solution{apriori.h_km,       apriori.bias_mrad,       apriori_covariance(apriori),
                                  apriori.sigma_h_km, apriori.sigma_bias_mrad, apriori.rho};
            // The estimator's normal equations at x0, and its singularity test.
            const StarHorizonEstimator estimator(batch_reference(batch), inputs,
                                                 batch_estimator_settings(batch, method));
            const std::vector<ObservationResult> obs = estimator.evaluate(apriori.h_km, apriori.bias_mrad);
            const estimation::Prior<2> prior = prior_of(apriori);
            const std::optional<Eigen::Matrix2d> inverse =
                estimation::invert_normal(estimation::normal_equations(obs, prior, prior.x0).normal,
                                          estimation::EstimatorSettings{}.min_reciprocal_condition);
            const Eigen::Matrix2d p = inverse ? *inverse : Eigen::Matrix2d::Zero();
            if (!inverse) {
                ps.failure =
                    "the normal matrix is singular: h and bT are not separable from these sightings; give a "
                    "priori sigmas";
            } else {
                ps.planned = make_solution(apriori.h_km, apriori.bias_mrad, p);
            }
            for (std::size_t j = 0; j < obs.size(); ++j) {
                PlannedMark m;
                m.card = marks[j].card;
                m.tt_s = marks[j].tt_s;
                m.star = marks[j].star_code.empty() ? marks[j].star_name : marks[j].star_code;
                m.star_name = marks[j].star_name;
                m.horizon = marks[j].horizon;
                m.range_km = marks[j].csm_brcs.r_km.norm();
                m.rejection = obs[j].rejection;
                m.weight = obs[j].weight;
                if (obs[j].evaluated()) {
                    m.dm_dh_mrad_per_km = dm_dh_mrad_per_km(obs[j]);
                    const Eigen::Vector2d a = obs[j].partials.transpose();
                    // det(N - w a a') = det N (1 - w a' P a): the fraction of det P the mark removes.
                    if (ps.planned && obs[j].used) m.information_fraction = obs[j].weight * a.dot(p * a);
                }
                ps.marks.push_back(m);
            }
            current.push_back(ps);
        }
        plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
        previous.clear();
        for (const auto& p : current) {
            if (p.planned) previous.push_back({p.method, *p.planned});
        }
    }
    return plan;
}

PlanResult plan_scenario(const Scenario& scenario, const astro::StarCatalog& catalog,
                         const ProcessOptions& options) {
    Scenario quiet = scenario;
    for (auto& b : quiet.batches) b.noise_mrad = 0.0;
    // Each planned mark with the card it has in the deck simulate writes.
    deck::Deck simulated = simulate(quiet, 1, catalog, options).deck;
    const deck::WrittenDeck written = deck::write_deck_cards(simulated);
    for (std::size_t b = 0; b < simulated.batches.size(); ++b) {
        for (std::size_t k = 0; k < simulated.batches[b].marks.size(); ++k) {
            simulated.batches[b].marks[k].card = written.mark_cards.at(b).at(k);
        }
    }
    PlanResult plan = plan_deck(simulated, catalog, options);
    plan.source = scenario.source;
    return plan;
}

}  // namespace starhorizon
