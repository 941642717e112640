// The sighting-plan covariance (plan.hpp).

#include "starhorizon/analysis/plan.hpp"

#include <cmath>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/processing/navigation.hpp"

namespace starhorizon {

namespace {

// Each mark's row of a plan: its geometry, dm/dh (the first partial when h is solved for, else 0)
// and its information, w a' P a: det(N - w a a') = det N (1 - w a' P a), the fraction of det P
// the mark removes.
template <int N>
std::vector<PlannedMark> planned_marks(const std::vector<MarkGeometry>& marks,
                                       const std::vector<estimation::Residual<N>>& obs,
                                       const estimation::Matrix<N>& p, bool planned, bool h_solved) {
    std::vector<PlannedMark> out;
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
            const estimation::Vector<N> a = obs[j].partials.transpose();
            m.dm_dh_mrad_per_km = h_solved ? a(0) : 0.0;
            if (planned && obs[j].used) m.information_fraction = obs[j].weight * a.dot(p * a);
        }
        out.push_back(m);
    }
    return out;
}

// A batch with a SOLVE card: the normal equations of the navigation model at the a priori.
// Returns the residuals (for the marks' rows) and fills ps; `p` the planned covariance.
std::vector<estimation::Residual<Eigen::Dynamic>> plan_navigation(
    const deck::Batch& batch, Method method, const Apriori& apriori, const BatchVector& start,
    const std::vector<MarkGeometry>& marks, const astro::PredictorEnvironment& env,
    const ProcessOptions& options, PlannedSolution& ps, Eigen::MatrixXd& p) {
    const deck::TimeSpan span = batch_arc_span(batch, start.vector.epoch_tt_s);
    const NavigationModel model(batch_reference(batch), batch.body, marks, method, batch.solve,
                                {apriori.h_km, apriori.bias_mrad, start.vector},
                                {span.first_tt_s, span.last_tt_s, env, options.predictor},
                                start.covariance.has_value());
    const NavigationApriori nav = navigation_apriori(apriori, start);
    const Eigen::Matrix<double, 8, 8> b0 = full_apriori_covariance(nav);
    const auto prior = estimation::Prior<Eigen::Dynamic>::from_covariance(
        model.solved(NavigationState{apriori.h_km, apriori.bias_mrad, start.vector}), model.solved(b0));
    estimation::EstimatorSettings settings;
    settings.sigma = batch.trunnion_sigma_mrad;
    settings.scale_normal = true;
    const estimation::BayesEstimator<Eigen::Dynamic> estimator(model, settings);
    std::vector<estimation::Residual<Eigen::Dynamic>> obs = estimator.evaluate(prior.x0);
    const auto inverse =
        estimation::invert_normal<Eigen::Dynamic>(estimation::normal_equations(obs, prior, prior.x0).normal,
                                                  settings.min_reciprocal_condition, nullptr, true);
    for (const auto& parameter : model.parameters()) ps.parameters.push_back(parameter.name);
    ps.apriori_sigmas = prior.covariance.diagonal().cwiseSqrt();
    const std::vector<int>& idx = model.indices();
    if (!inverse) {
        ps.failure =
            "the normal matrix is singular: the solved parameters are not separable from these sightings; "
            "give a priori sigmas";
        p = Eigen::MatrixXd::Zero(prior.x0.size(), prior.x0.size());
        return obs;
    }
    p = *inverse;
    ps.planned_covariance = p;
    ps.planned_sigmas = p.diagonal().cwiseSqrt();
    Eigen::Matrix2d two = Eigen::Matrix2d::Zero();
    for (std::size_t a = 0; a < idx.size(); ++a) {
        for (std::size_t b = 0; b < idx.size(); ++b) {
            if (idx[a] < 2 && idx[b] < 2)
                two(idx[a], idx[b]) = p(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
        }
    }
    ps.planned = make_solution(apriori.h_km, apriori.bias_mrad, two);
    hold_apriori_variance(*ps.planned, batch.solve, b0);
    if (batch.solve.vector) {
        VectorSolution v;
        v.offset = (batch.solve.h ? 1 : 0) + (batch.solve.bias ? 1 : 0);
        v.epoch_tt_s = start.vector.epoch_tt_s;
        v.central_body = start.vector.central_body;
        v.apriori = v.solved = start.vector.brcs;
        v.apriori_covariance = *start.covariance;
        const Eigen::MatrixXd symmetric = 0.5 * (p + p.transpose());
        v.covariance = symmetric.block<6, 6>(v.offset, v.offset);
        for (std::size_t a = 0; a < idx.size(); ++a) {
            for (std::size_t b = 0; b < idx.size(); ++b) {
                v.joint_covariance(idx[a], idx[b]) =
                    symmetric(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
            }
        }
        hold_apriori_variance(v.joint_covariance, batch.solve, b0);
        ps.vector = v;
    }
    return obs;
}

}  // namespace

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
        const BatchVector start = batch_vector(deck, batch, previous);
        try {
            marks = batch_geometry(deck, batch, start.vector, env, options.predictor, all_stars);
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
            if (!batch.solve.is_default()) {
                Eigen::MatrixXd p;
                const auto obs = plan_navigation(batch, method, apriori, start, marks, env, options, ps, p);
                ps.marks = planned_marks(marks, obs, p, ps.planned.has_value(), batch.solve.h);
                current.push_back(ps);
                continue;
            }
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
            ps.parameters = {"h", "bias"};
            ps.apriori_sigmas = Eigen::Vector2d(apriori.sigma_h_km, apriori.sigma_bias_mrad);
            ps.planned_covariance = p;
            ps.planned_sigmas = p.diagonal().cwiseMax(0.0).cwiseSqrt();
            ps.marks = planned_marks(marks, obs, p, ps.planned.has_value(), true);
            current.push_back(ps);
        }
        plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
        previous.clear();
        for (const auto& p : current) {
            if (p.planned) previous.push_back({p.method, *p.planned, p.vector});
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
