// Navigation from the marks (processing/navigation.hpp): dm/dX0 from the state transition matrix
// against central differences along re-predicted trajectories, for both methods and both horizon
// bodies; the estimate recovering a vector the marks were made from; SOLVE subsets holding the
// others; APRIORI PREVIOUS carrying the vector.
#include <fstream>
#include <iterator>

#include "support.hpp"

#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;
namespace sp = starhorizon::processing;

namespace {

// The full state (h, bT, X0) with the parameters of `solve` solved for: the navigation model's
// held state and an estimate's a priori (no covariance).
sp::State state_of(double h_km, double bias_mrad, const sh::astro::CsmVector& vector,
                   const sh::deck::SolveSet& solve) {
    sp::State s = sp::apriori_state({h_km, bias_mrad, 0.0, 0.0, 0.0}, vector);
    s.solved.fill(false);
    for (const int i : sp::solved_indices(solve)) s.solved[static_cast<std::size_t>(i)] = true;
    return s;
}

struct Batch {
    sh::deck::Deck deck;
    std::vector<sh::processing::MarkGeometry> marks;
    sh::processing::NavigationArc arc;
    sh::astro::CsmVector vector;
};

Batch load(const std::string& name) {
    Batch b;
    b.deck = sh::deck::read_deck_file(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name,
                                      sh::test::bundled_catalog());
    const sh::deck::Batch& batch = b.deck.batches.front();
    const sh::astro::PredictorEnvironment env = sh::processing::deck_environment(b.deck, {});
    b.vector = sh::processing::deck_vector(b.deck);
    b.marks = sh::processing::batch_geometry(
        b.deck, batch, b.vector, env, {},
        sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), b.deck));
    const sh::deck::TimeSpan span = sh::processing::batch_arc_span(batch, b.vector.epoch_tt_s);
    b.arc = {span.first_tt_s, span.last_tt_s, env, {}, nullptr};
    return b;
}

sh::processing::NavigationModel model_of(const Batch& b, sh::estimation::Method method,
                                         const sh::deck::SolveSet& solve, const sh::astro::CsmVector& vector,
                                         double h_km = 24.0, double bias_mrad = 0.0) {
    const sh::deck::Batch& batch = b.deck.batches.front();
    return sh::processing::NavigationModel(sh::processing::batch_reference(batch), batch.body, b.marks,
                                           method, state_of(h_km, bias_mrad, vector, solve), b.arc, true);
}

constexpr sh::deck::SolveSet all{true, true, true};

}  // namespace

// dm_j/dX0 = [dm/dr, dm/dv](t_j) Phi(t_j, t0) against central differences of m along trajectories
// re-predicted from X0 +/- a step (10 m, 1 cm/s): the chain of the geometry partials, the
// aberrations and the variational state transition matrix, mark by mark. Each perturbed
// trajectory is a model of its own holding the perturbed vector (predicted once for all marks).
TEST(Navigation, VectorPartialsAgainstCentralDifferences) {
    for (const char* name : {"apollo8-uncertain-vector.deck", "apollo10-lunar-approach.deck"}) {
        const Batch b = load(name);
        for (const sh::estimation::Method method :
             {sh::estimation::Method::trunnion, sh::estimation::Method::line_of_sight}) {
            if (method == sh::estimation::Method::line_of_sight && !b.deck.refsmmat) continue;
            const sh::processing::NavigationModel model = model_of(b, method, all, b.vector);
            const Eigen::VectorXd x0 = state_of(24.0, 0.0, b.vector, all).solved_values();
            std::vector<Eigen::RowVectorXd> analytic(model.size());
            for (std::size_t j = 0; j < model.size(); ++j) {
                sh::estimation::Evaluation<Eigen::Dynamic> at;
                model.evaluate(x0, j, at);
                analytic[j] = at.partials.segment(2, 6);
            }
            const Eigen::VectorXd horizon = Eigen::Vector2d(24.0, 0.0);
            std::vector<Eigen::Matrix<double, 6, 1>> fd(model.size());
            for (int i = 0; i < 6; ++i) {
                const double step = i < 3 ? 1e-2 : 1e-5;
                double m[2][64] = {};
                for (int k = 0; k < 2; ++k) {
                    sh::astro::CsmVector moved = b.vector;
                    (i < 3 ? moved.brcs.r_km(i) : moved.brcs.v_km_s(i - 3)) += k == 0 ? step : -step;
                    const sh::processing::NavigationModel along(
                        sh::processing::batch_reference(b.deck.batches.front()), b.deck.batches.front().body,
                        b.marks, method, state_of(24.0, 0.0, moved, {true, true, false}), b.arc, false);
                    for (std::size_t j = 0; j < model.size() && j < 64; ++j) {
                        sh::estimation::Evaluation<Eigen::Dynamic> e;
                        along.evaluate(horizon, j, e);
                        m[k][j] = e.computed;
                    }
                }
                for (std::size_t j = 0; j < model.size() && j < 64; ++j)
                    fd[j](i) = (m[0][j] - m[1][j]) / (2.0 * step);
            }
            double worst = 0.0;
            int compared = 0;
            for (std::size_t j = 0; j < model.size() && j < 64; ++j) {
                for (int i = 0; i < 6; ++i) {
                    // Each column against its own size, the position and velocity columns apart.
                    const double scale = analytic[j].segment(i < 3 ? 0 : 3, 3).norm();
                    EXPECT_NEAR(analytic[j](i), fd[j](i), 2e-6 * scale)
                        << name << " method " << static_cast<int>(method) << " mark " << j << " component "
                        << i;
                    worst = std::fmax(worst, std::fabs(analytic[j](i) - fd[j](i)) / scale);
                    ++compared;
                }
            }
            EXPECT_GT(compared, 100);
            RecordProperty(std::string(name) + "_worst", std::to_string(worst));
        }
    }
}

// Noise-free marks made along a vector 3 km and 3 m/s from the a priori, at h = 26 km and
// bT = 0.03 mrad: SOLVE H BIAS VECTOR without a priori information (zero variances) recovers all
// eight from the 30 marks alone, and the residuals vanish.
TEST(Navigation, RecoversTheVectorTheMarksWereMadeFrom) {
    Batch b = load("apollo8-uncertain-vector.deck");
    sh::astro::CsmVector truth = b.vector;
    truth.brcs.r_km += Eigen::Vector3d(3.0, -2.0, 1.5);
    truth.brcs.v_km_s += Eigen::Vector3d(-2e-3, 3e-3, 1e-3);
    {
        const sh::processing::NavigationModel at_truth =
            model_of(b, sh::estimation::Method::trunnion, all, truth);
        const Eigen::VectorXd x_true = state_of(26.0, 0.03, truth, all).solved_values();
        for (std::size_t j = 0; j < b.marks.size(); ++j) {
            sh::estimation::Evaluation<Eigen::Dynamic> e;
            at_truth.evaluate(x_true, j, e);
            b.marks[j].input.measured_rad = e.computed * sh::constants::mrad_to_rad;
        }
    }
    const sh::processing::NavigationModel model =
        model_of(b, sh::estimation::Method::trunnion, all, b.vector);
    // No a priori information: zero variances.
    const sp::State apriori = state_of(24.0, 0.0, b.vector, all);
    const sp::Solution est = sp::estimate_navigation(
        model, sp::estimator_settings(8, 0.05, sp::solved_indices(all)), apriori, std::nullopt);
    ASSERT_TRUE(est.ok()) << *est.failure;
    EXPECT_TRUE(est.converged);
    ASSERT_TRUE(est.solves_vector());
    EXPECT_NEAR(est.state().h_km(), 26.0, 1e-6);
    EXPECT_NEAR(est.state().bias_mrad(), 0.03, 1e-8);
    EXPECT_LT((est.state().vector().brcs.r_km - truth.brcs.r_km).norm(), 1e-5);
    EXPECT_LT((est.state().vector().brcs.v_km_s - truth.brcs.v_km_s).norm(), 1e-9);
    EXPECT_LT(*est.final_iteration().statistics.sigma, 1e-9);
    EXPECT_EQ(est.parameters.size(), 8U);
    EXPECT_EQ(est.state().solved_covariance().rows(), 8);
}

// SOLVE H alone holds bT at its a priori (zero variance) and gives the same h as the default
// estimate with bT's a priori sigma tending to zero; SOLVE BIAS VECTOR holds h.
TEST(Navigation, SubsetsHoldTheOthersAtTheirApriori) {
    const Batch b = load("apollo8-translunar.deck");
    const sh::deck::Batch& batch = b.deck.batches.front();
    const sh::processing::NavigationModel h_only =
        model_of(b, sh::estimation::Method::trunnion, {true, false, false}, b.vector, 24.0, 0.01);
    sp::State apriori = sp::apriori_state({24.0, 0.01, 10.0, 0.1, 0.0}, b.vector);
    apriori.solved.fill(false);
    apriori.solved[sp::index_h] = true;
    const sp::Solution est = sp::estimate_navigation(h_only, sp::estimator_settings(6, 0.05, {sp::index_h}),
                                                     apriori, std::nullopt);
    ASSERT_TRUE(est.ok());
    EXPECT_EQ(est.state().bias_mrad(), 0.01);
    EXPECT_EQ(est.state().sigma_bias_mrad(), 0.1);  // held: the a priori's sigma
    EXPECT_EQ(est.state().rho(), 0.0);
    // The same with the default estimator: bT's a priori sigma 1e-9 mrad holds it to rounding.
    std::vector<sh::estimation::MarkInput> inputs;
    for (const auto& m : b.marks) inputs.push_back(m.input);
    const sp::StarHorizonEstimator two6(sp::batch_reference(batch), inputs, sh::estimation::Method::trunnion,
                                        sp::estimator_settings(6, 0.05, {sp::index_h, sp::index_bias}));
    const sp::Solution held = two6.run(sp::Apriori{24.0, 0.01, 10.0, 1e-5, 0.0});
    ASSERT_TRUE(held.ok());
    EXPECT_NEAR(est.state().h_km(), held.state().h_km(), 1e-5);
    EXPECT_NEAR(est.state().sigma_h_km(), held.state().sigma_h_km(), 1e-5 * held.state().sigma_h_km());

    Eigen::Matrix<double, 6, 1> sigmas;
    sigmas << 0.5, 0.5, 0.5, 5e-4, 5e-4, 5e-4;
    sp::State no_h_apriori = sp::apriori_state({24.0, 0.01, 10.0, 0.1, 0.0}, b.vector,
                                               Eigen::Matrix<double, 6, 6>(sigmas.cwiseAbs2().asDiagonal()));
    no_h_apriori.solved.fill(false);
    for (const int i : sp::solved_indices({false, true, true}))
        no_h_apriori.solved[static_cast<std::size_t>(i)] = true;
    const sh::processing::NavigationModel no_h(sp::batch_reference(batch), batch.body, b.marks,
                                               sh::estimation::Method::trunnion, no_h_apriori, b.arc, true);
    const sp::Solution est2 = sp::estimate_navigation(
        no_h, sp::estimator_settings(6, 0.05, sp::solved_indices({false, true, true})), no_h_apriori,
        std::nullopt);
    ASSERT_TRUE(est2.ok());
    EXPECT_EQ(est2.state().h_km(), 24.0);
    EXPECT_EQ(est2.parameters.front().name, "bias");
    ASSERT_TRUE(est2.solves_vector());
    EXPECT_FALSE(est2.solves("h"));
}

// The consider covariance of a SOLVE H BIAS estimate (the generic estimator over the navigation
// model) equals the default estimate's (BayesEstimator<2>), both with dm/dX0 from the state
// transition matrix; and the old central differences along trajectories perturbed by 10 m and
// 1 cm/s, which hold the star's aberration at the nominal velocity, agree with it to the size of
// what they leave out, (v/c) against the angle: 1e-3 relative.
TEST(Navigation, ConsiderFromTheStateTransitionMatrix) {
    const Batch b = load("apollo8-uncertain-vector.deck");
    const sh::processing::ProcessResult processed = sh::processing::process_deck(
        b.deck, sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), b.deck));
    const sp::Solution& want = processed.batches.front().solutions.front();
    ASSERT_TRUE(want.consider);
    const sh::deck::Batch& batch = b.deck.batches.front();
    const sh::processing::NavigationModel model =
        model_of(b, sh::estimation::Method::trunnion, {true, true, false}, b.vector);
    const sp::State apriori =
        sp::apriori_state({batch.apriori.h_km, batch.apriori.bias_mrad, batch.apriori.sigma_h_km,
                           batch.apriori.sigma_bias_mrad, batch.apriori.rho},
                          b.vector, *b.deck.vector_covariance);
    sh::estimation::EstimatorSettings settings = sp::estimator_settings(
        batch.iterations, batch.trunnion_sigma_mrad, {sp::index_h, sp::index_bias},
        sh::estimation::EditingRule::with(batch.edit_k.has_value(), batch.edit_k.value_or(4.0)));
    settings.scale_normal = true;
    const sp::Solution est =
        sp::estimate_navigation(model, settings, apriori, sp::ConsideredVector{*b.deck.vector_covariance});
    ASSERT_TRUE(est.ok());
    ASSERT_TRUE(est.consider);
    const auto& c = want.consider->with_vector;
    EXPECT_NEAR(est.consider->with_vector.sigma_h_km(), c.sigma_h_km(), 1e-9 * c.sigma_h_km());
    EXPECT_NEAR(est.consider->with_vector.sigma_bias_mrad(), c.sigma_bias_mrad(), 1e-9 * c.sigma_bias_mrad());
    EXPECT_LT((est.consider->sensitivity - want.consider->sensitivity).norm(),
              1e-9 * want.consider->sensitivity.norm());

    // Central differences of m along the perturbed trajectories, the star as nominal.
    const sh::astro::PerturbedEphemerides perturbed(b.vector, b.arc.first_tt_s, b.arc.last_tt_s,
                                                    b.arc.environment);
    const Eigen::VectorXd x = Eigen::Vector2d(want.state().h_km(), want.state().bias_mrad());
    double worst = 0.0;
    for (std::size_t j = 0; j < b.marks.size(); ++j) {
        const Eigen::Matrix<double, 1, 6> analytic = model.dm_dx0(x, j);
        for (int i = 0; i < 6; ++i) {
            double m[2];
            for (int k = 0; k < 2; ++k) {
                sh::estimation::MarkInput in = b.marks[j].input;
                in.sighting = sh::processing::sighting_along(
                    b.marks[j], perturbed.perturbed(i, k == 0 ? 1 : -1), batch.body);
                m[k] = sh::geometry::computed_observation_method1(sh::processing::batch_reference(batch),
                                                                  x(0), 0.0, in.sighting)
                           .m_rad;
            }
            const double fd = (m[0] - m[1]) / (2.0 * perturbed.step(i)) / sh::constants::mrad_to_rad;
            const double scale = analytic.segment(i < 3 ? 0 : 3, 3).norm();
            worst = std::fmax(worst, std::fabs(fd - analytic(i)) / scale);
        }
    }
    EXPECT_LT(worst, 1e-3);
    EXPECT_GT(worst, 1e-9);  // the aberration's share is there
    RecordProperty("worst_relative", std::to_string(worst));
}

// A parameter held in one batch keeps its a priori sigma into the next (APRIORI PREVIOUS): h held
// at 24 +- 10 km while the first batch solves for bT and the vector, then solved in the second
// from that a priori (it was carried as 0, "no information", and the 10 km were lost).
TEST(Navigation, HeldParameterCarriesItsAprioriSigma) {
    const auto& catalog = sh::test::bundled_catalog();
    std::ifstream in(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-navigation.deck");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t first = text.find("SOLVE H BIAS VECTOR");
    ASSERT_NE(first, std::string::npos);
    text.replace(first, 19, "SOLVE BIAS VECTOR");
    const sh::deck::Deck deck = sh::deck::read_deck(text, "held.deck", catalog);
    ASSERT_EQ(deck.batches.at(0).apriori.sigma_h_km, 10.0);
    const sh::processing::ProcessResult result =
        sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
    ASSERT_TRUE(result.batches.at(0).ok() && result.batches.at(1).ok());
    const sp::Solution& held = result.batches[0].solutions.front();
    EXPECT_EQ(held.state().h_km(), 24.0);
    EXPECT_EQ(held.state().sigma_h_km(), 10.0);
    ASSERT_TRUE(held.solves_vector());
    EXPECT_EQ(held.state().covariance(0, 0), 100.0);
    EXPECT_EQ(held.state().covariance.row(0).tail<7>().norm(), 0.0);
    const sp::Solution& second = result.batches[1].solutions.front();
    EXPECT_EQ(second.apriori().sigma_h_km(), 10.0);
    // The plan carries it alike.
    const sh::analysis::PlanResult plan = sh::analysis::plan_deck(deck, catalog);
    ASSERT_EQ(plan.solutions.size(), 2U);
    ASSERT_TRUE(plan.solutions[1].apriori_state);
    EXPECT_EQ(plan.solutions[1].apriori_state->sigma_h_km(), 10.0);
}

// A plan of a SOLVE batch is the estimate's first covariance: the normal equations at the a
// priori, P_1 = (sum A' w A + B0^-1)^-1 (the plan reads no measurement, the estimate's first
// iteration's partials are at x0); APRIORI PREVIOUS carries the planned vector covariance.
TEST(Navigation, PlanIsTheFirstIterationsCovariance) {
    const auto& catalog = sh::test::bundled_catalog();
    const sh::deck::Deck deck = sh::deck::read_deck_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-navigation.deck", catalog);
    const sh::analysis::PlanResult plan = sh::analysis::plan_deck(deck, catalog);
    const sh::processing::ProcessResult result =
        sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
    ASSERT_EQ(plan.solutions.size(), 2U);
    const sh::analysis::PlannedSolution& planned = plan.solutions.front();
    ASSERT_FALSE(planned.failure) << *planned.failure;
    ASSERT_TRUE(planned.planned);
    const Eigen::MatrixXd planned_covariance = planned.planned->solved_covariance();
    ASSERT_EQ(planned_covariance.rows(), 8);
    const Eigen::MatrixXd p1 =
        result.batches.front().solutions.front().iterations.at(1).state.solved_covariance();
    EXPECT_LT((planned_covariance - p1).cwiseAbs().maxCoeff() / p1.cwiseAbs().maxCoeff(), 1e-12);
    // The second batch starts from the first's planned vector covariance: smaller than VECSIGMA.
    const sh::analysis::PlannedSolution& second = plan.solutions.back();
    ASSERT_FALSE(second.failure);
    for (int i = 2; i < 8; ++i)
        EXPECT_LT(second.apriori_state->sigma_at(i), planned.apriori_state->sigma_at(i));
}

TEST(Navigation, TheNavigationFrameIsARotationOfTheCovariance) {
    // A CSM on the +y axis moving along -x: R = y, W = unit(r x v) = z, S = W x R = -x, so
    // C_rsw = T C T' with T's rows (0 1 0), (-1 0 0), (0 0 1) for position and velocity alike.
    sh::astro::StateVector at;
    at.r_km = Eigen::Vector3d(0.0, 7000.0, 0.0);
    at.v_km_s = Eigen::Vector3d(-7.5, 0.0, 0.0);
    sh::test::Random rng(3);
    Eigen::Matrix<double, 6, 6> a;
    for (int i = 0; i < 6; ++i) {
        for (int k = 0; k < 6; ++k) a(i, k) = rng.normal();
    }
    const sp::Matrix6 c = a * a.transpose();
    const sp::RswCovariance rsw = sp::rsw_covariance(at, c);
    for (const int o : {0, 3}) {
        EXPECT_NEAR(rsw.covariance(o + 0, o + 0), c(o + 1, o + 1), 1e-12);  // radial: y
        EXPECT_NEAR(rsw.covariance(o + 1, o + 1), c(o + 0, o + 0), 1e-12);  // along-track: -x
        EXPECT_NEAR(rsw.covariance(o + 2, o + 2), c(o + 2, o + 2), 1e-12);  // cross-track: z
        EXPECT_NEAR(rsw.covariance(o + 0, o + 1), -c(o + 1, o + 0), 1e-12);
    }
    const double trace_rsw = rsw.covariance.block(0, 0, 3, 3).trace();
    const double trace_brcs = c.block(0, 0, 3, 3).trace();
    EXPECT_NEAR(trace_rsw, trace_brcs, 1e-12);
    EXPECT_NEAR(rsw.sigma_position_km(0), std::sqrt(c(1, 1)), 1e-12);
    EXPECT_NEAR(rsw.sigma_velocity_km_s(1), std::sqrt(c(3, 3)), 1e-12);
    EXPECT_NEAR(rsw.correlation(0, 1), -c(1, 0) / std::sqrt(c(0, 0) * c(1, 1)), 1e-12);
    EXPECT_DOUBLE_EQ(rsw.correlation(4, 4), 1.0);
}

// A solved vector at another epoch (vector_at_epoch, SOLVE ... VECTOR AT): 6 h after the batch's
// last mark, its state is that of a trajectory predicted without the variational equations, its
// Phi(t, t0) agrees with central differences of re-predicted trajectories (10 m, 1 cm/s), and the
// round trip holds: predicting the state at t back to t0 gives X0 again, and Phi(t0, t) carries
// P_X(t) back to P_X0.
TEST(Navigation, TheVectorAtAnotherEpochCarriesItsCovarianceAlongPhi) {
    const Batch b = load("apollo8-uncertain-vector.deck");
    const sh::astro::PredictorEnvironment& env = b.arc.environment;
    sp::Matrix6 p0 = sp::Matrix6::Zero();
    p0.diagonal() << 4.0, 4.0, 4.0, 4e-6, 4e-6, 4e-6;  // 2 km, 2 m/s
    p0(0, 3) = p0(3, 0) = 0.5 * 2.0 * 2e-3;            // rho 0.5 between x and vx
    sp::State solved = sp::apriori_state({24.0, 0.0, 10.0, 0.1, 0.0}, b.vector, p0);
    const double t0 = b.vector.epoch_tt_s, t = b.arc.last_tt_s + 6.0 * 3600.0;
    const sp::VectorAtEpoch at = sp::vector_at_epoch(solved, b.arc, t, sp::VectorEpochSource::solve_card);
    EXPECT_EQ(at.tt_s, t);

    const sh::astro::CsmEphemeris plain(b.vector, t0, t, env);
    const sh::astro::StateVector x = plain.central_state_brcs(t);
    EXPECT_LT((at.brcs.r_km - x.r_km).norm(), 1e-4);
    EXPECT_LT((at.brcs.v_km_s - x.v_km_s).norm(), 1e-9);

    for (int i = 0; i < 6; ++i) {
        const double step = i < 3 ? 1e-2 : 1e-5;
        sh::astro::StateVector moved[2];
        for (int k = 0; k < 2; ++k) {
            sh::astro::CsmVector v = b.vector;
            (i < 3 ? v.brcs.r_km(i) : v.brcs.v_km_s(i - 3)) += k == 0 ? step : -step;
            moved[k] = sh::astro::CsmEphemeris(v, t0, t, env).central_state_brcs(t);
        }
        Eigen::Matrix<double, 6, 1> column;
        column << (moved[0].r_km - moved[1].r_km) / (2.0 * step),
            (moved[0].v_km_s - moved[1].v_km_s) / (2.0 * step);
        const Eigen::Matrix<double, 6, 1> phi = at.phi.col(i);
        EXPECT_LT((phi.head<3>() - column.head<3>()).norm(), 1e-5 * column.head<3>().norm()) << i;
        EXPECT_LT((phi.tail<3>() - column.tail<3>()).norm(), 1e-5 * column.tail<3>().norm()) << i;
    }

    sh::astro::CsmVector there = b.vector;
    there.epoch_tt_s = t;
    there.brcs = at.brcs;
    sh::astro::PredictorSettings settings;
    settings.state_transition = true;
    const sh::astro::CsmEphemeris back(there, t0, t, env, settings);
    const sh::astro::StateVector x0 = back.central_state_brcs(t0);
    EXPECT_LT((x0.r_km - b.vector.brcs.r_km).norm(), 1e-4);
    EXPECT_LT((x0.v_km_s - b.vector.brcs.v_km_s).norm(), 1e-9);
    const sp::Matrix6 phi_back = back.state_transition(t0);
    const sp::Matrix6 p_back = phi_back * at.covariance * phi_back.transpose();
    for (int i = 0; i < 6; ++i) {
        for (int k = 0; k < 6; ++k)
            EXPECT_NEAR(p_back(i, k), p0(i, k), 1e-5 * std::sqrt(p0(i, i) * p0(k, k))) << i << "," << k;
    }
    // The position's uncertainty grows along the arc (a free-flight prediction).
    EXPECT_GT(at.covariance.block(0, 0, 3, 3).trace(), p0.block(0, 0, 3, 3).trace());
}
