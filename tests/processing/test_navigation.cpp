// Navigation from the marks (processing/navigation.hpp): dm/dX0 from the state transition matrix
// against central differences along re-predicted trajectories, for both methods and both horizon
// bodies; the estimate recovering a vector the marks were made from; SOLVE subsets holding the
// others; APRIORI PREVIOUS carrying the vector.
#include <fstream>
#include <iterator>

#include "support.hpp"

#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;

namespace {

struct Batch {
    sh::deck::Deck deck;
    std::vector<sh::MarkGeometry> marks;
    sh::NavigationArc arc;
    sh::astro::CsmVector vector;
};

Batch load(const std::string& name) {
    Batch b;
    b.deck = sh::deck::read_deck_file(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name,
                                      sh::test::bundled_catalog());
    const sh::deck::Batch& batch = b.deck.batches.front();
    const sh::astro::PredictorEnvironment env = sh::deck_environment(b.deck, {});
    b.vector = sh::deck_vector(b.deck);
    b.marks = sh::batch_geometry(b.deck, batch, env, {},
                                 sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), b.deck));
    const sh::deck::TimeSpan span = sh::batch_arc_span(batch, b.vector.epoch_tt_s);
    b.arc = {span.first_tt_s, span.last_tt_s, env, {}};
    return b;
}

sh::NavigationModel model_of(const Batch& b, sh::Method method, const sh::deck::SolveSet& solve,
                             const sh::astro::CsmVector& vector, double h_km = 24.0, double bias_mrad = 0.0) {
    const sh::deck::Batch& batch = b.deck.batches.front();
    return sh::NavigationModel(sh::batch_reference(batch), batch.body, b.marks, method, solve,
                               {h_km, bias_mrad, vector}, b.arc, true);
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
        for (const sh::Method method : {sh::Method::trunnion, sh::Method::line_of_sight}) {
            if (method == sh::Method::line_of_sight && !b.deck.refsmmat) continue;
            const sh::NavigationModel model = model_of(b, method, all, b.vector);
            const Eigen::VectorXd x0 = model.solved(sh::NavigationState{24.0, 0.0, b.vector});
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
                    const sh::NavigationModel along(sh::batch_reference(b.deck.batches.front()),
                                                    b.deck.batches.front().body, b.marks, method,
                                                    {true, true, false}, {24.0, 0.0, moved}, b.arc, false);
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
        const sh::NavigationModel at_truth = model_of(b, sh::Method::trunnion, all, truth);
        const Eigen::VectorXd x_true = at_truth.solved(sh::NavigationState{26.0, 0.03, truth});
        for (std::size_t j = 0; j < b.marks.size(); ++j) {
            sh::estimation::Evaluation<Eigen::Dynamic> e;
            at_truth.evaluate(x_true, j, e);
            b.marks[j].input.measured_rad = e.computed * sh::constants::mrad_to_rad;
        }
    }
    const sh::NavigationModel model = model_of(b, sh::Method::trunnion, all, b.vector);
    sh::NavigationApriori apriori;
    apriori.horizon = {24.0, 0.0, 0.0, 0.0, 0.0};
    apriori.vector = b.vector;
    apriori.vector_covariance = Eigen::Matrix<double, 6, 6>::Zero();
    sh::EstimatorSettings settings;
    settings.iterations = 8;
    const sh::EstimateResult est = sh::estimate_navigation(model, settings, apriori);
    ASSERT_TRUE(est.ok()) << *est.failure;
    EXPECT_TRUE(est.converged);
    ASSERT_TRUE(est.vector);
    EXPECT_NEAR(est.final_iteration().solution.h_km, 26.0, 1e-6);
    EXPECT_NEAR(est.final_iteration().solution.bias_mrad, 0.03, 1e-8);
    EXPECT_LT((est.vector->solved.r_km - truth.brcs.r_km).norm(), 1e-5);
    EXPECT_LT((est.vector->solved.v_km_s - truth.brcs.v_km_s).norm(), 1e-9);
    EXPECT_LT(*est.final_iteration().statistics.sigma, 1e-9);
    EXPECT_EQ(est.parameters.size(), 8U);
    EXPECT_EQ(est.final_iteration().state_covariance.rows(), 8);
}

// SOLVE H alone holds bT at its a priori (zero variance) and gives the same h as the default
// estimate with bT's a priori sigma tending to zero; SOLVE BIAS VECTOR holds h.
TEST(Navigation, SubsetsHoldTheOthersAtTheirApriori) {
    const Batch b = load("apollo8-translunar.deck");
    const sh::deck::Batch& batch = b.deck.batches.front();
    sh::EstimatorSettings settings;
    settings.iterations = 6;
    sh::NavigationApriori apriori;
    apriori.horizon = {24.0, 0.01, 10.0, 0.1, 0.0};
    apriori.vector = b.vector;
    const sh::NavigationModel h_only =
        model_of(b, sh::Method::trunnion, {true, false, false}, b.vector, 24.0, 0.01);
    const sh::EstimateResult est = sh::estimate_navigation(h_only, settings, apriori);
    ASSERT_TRUE(est.ok());
    EXPECT_EQ(est.final_iteration().solution.bias_mrad, 0.01);
    EXPECT_EQ(est.final_iteration().solution.sigma_bias_mrad, 0.1);  // held: the a priori's sigma
    EXPECT_EQ(est.final_iteration().solution.rho, 0.0);
    // The same with the default estimator: bT's a priori sigma 1e-9 mrad holds it to rounding.
    std::vector<sh::MarkInput> inputs;
    for (const auto& m : b.marks) inputs.push_back(m.input);
    const sh::StarHorizonEstimator two(sh::batch_reference(batch), inputs, {});
    sh::EstimatorSettings s2;
    s2.iterations = 6;
    const sh::StarHorizonEstimator two6(sh::batch_reference(batch), inputs, s2);
    const sh::EstimateResult held = two6.run({24.0, 0.01, 10.0, 1e-5, 0.0});
    ASSERT_TRUE(held.ok());
    EXPECT_NEAR(est.final_iteration().solution.h_km, held.final_iteration().solution.h_km, 1e-5);
    EXPECT_NEAR(est.final_iteration().solution.sigma_h_km, held.final_iteration().solution.sigma_h_km,
                1e-5 * held.final_iteration().solution.sigma_h_km);

    Eigen::Matrix<double, 6, 1> sigmas;
    sigmas << 0.5, 0.5, 0.5, 5e-4, 5e-4, 5e-4;
    apriori.vector_covariance = Eigen::Matrix<double, 6, 6>(sigmas.cwiseAbs2().asDiagonal());
    const sh::NavigationModel no_h =
        model_of(b, sh::Method::trunnion, {false, true, true}, b.vector, 24.0, 0.01);
    const sh::EstimateResult est2 = sh::estimate_navigation(no_h, settings, apriori);
    ASSERT_TRUE(est2.ok());
    EXPECT_EQ(est2.final_iteration().solution.h_km, 24.0);
    EXPECT_EQ(est2.parameters.front().name, "bias");
    ASSERT_TRUE(est2.vector);
    EXPECT_EQ(est2.vector->offset, 1);
}

// The consider covariance of a SOLVE H BIAS estimate (the generic estimator over the navigation
// model) equals the default estimate's (BayesEstimator<2>), both with dm/dX0 from the state
// transition matrix; and the old central differences along trajectories perturbed by 10 m and
// 1 cm/s, which hold the star's aberration at the nominal velocity, agree with it to the size of
// what they leave out, (v/c) against the angle: 1e-3 relative.
TEST(Navigation, ConsiderFromTheStateTransitionMatrix) {
    const Batch b = load("apollo8-uncertain-vector.deck");
    const sh::ProcessResult processed =
        sh::process_deck(b.deck, sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), b.deck));
    const sh::EstimateResult& want = processed.batches.front().solutions.front();
    ASSERT_TRUE(want.consider);
    const sh::deck::Batch& batch = b.deck.batches.front();
    const sh::NavigationModel model = model_of(b, sh::Method::trunnion, {true, true, false}, b.vector);
    const sh::NavigationApriori apriori{sh::apriori_from_card(batch.apriori), b.vector,
                                        b.deck.vector_covariance, std::nullopt};
    const sh::EstimateResult est =
        sh::estimate_navigation(model, sh::batch_estimator_settings(batch, sh::Method::trunnion), apriori);
    ASSERT_TRUE(est.ok());
    ASSERT_TRUE(est.consider);
    const auto& c = want.consider->with_vector;
    EXPECT_NEAR(est.consider->with_vector.sigma_h_km, c.sigma_h_km, 1e-9 * c.sigma_h_km);
    EXPECT_NEAR(est.consider->with_vector.sigma_bias_mrad, c.sigma_bias_mrad, 1e-9 * c.sigma_bias_mrad);
    EXPECT_LT((est.consider->sensitivity - want.consider->sensitivity).norm(),
              1e-9 * want.consider->sensitivity.norm());

    // Central differences of m along the perturbed trajectories, the star as nominal.
    const sh::astro::PerturbedEphemerides perturbed(b.vector, b.arc.first_tt_s, b.arc.last_tt_s,
                                                    b.arc.environment);
    const auto& last = want.final_iteration();
    const Eigen::VectorXd x = Eigen::Vector2d(last.solution.h_km, last.solution.bias_mrad);
    double worst = 0.0;
    for (std::size_t j = 0; j < b.marks.size(); ++j) {
        const Eigen::Matrix<double, 1, 6> analytic = model.dm_dx0(x, j);
        for (int i = 0; i < 6; ++i) {
            double m[2];
            for (int k = 0; k < 2; ++k) {
                sh::MarkInput in = b.marks[j].input;
                in.sighting =
                    sh::sighting_along(b.marks[j], perturbed.perturbed(i, k == 0 ? 1 : -1), batch.body);
                m[k] = sh::geometry::computed_observation_method1(sh::batch_reference(batch), x(0), 0.0,
                                                                  in.sighting)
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
    const sh::ProcessResult result = sh::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
    ASSERT_TRUE(result.batches.at(0).ok() && result.batches.at(1).ok());
    const sh::EstimateResult& held = result.batches[0].solutions.front();
    EXPECT_EQ(held.final_iteration().solution.h_km, 24.0);
    EXPECT_EQ(held.final_iteration().solution.sigma_h_km, 10.0);
    ASSERT_TRUE(held.vector);
    EXPECT_EQ(held.vector->joint_covariance(0, 0), 100.0);
    EXPECT_EQ(held.vector->joint_covariance.row(0).tail<7>().norm(), 0.0);
    const sh::EstimateResult& second = result.batches[1].solutions.front();
    EXPECT_EQ(second.apriori.sigma_h_km, 10.0);
    EXPECT_EQ(second.iterations.front().solution.sigma_h_km, 10.0);
    // The plan carries it alike.
    const sh::PlanResult plan = sh::plan_deck(deck, catalog);
    ASSERT_EQ(plan.solutions.size(), 2U);
    EXPECT_EQ(plan.solutions[1].apriori_sigmas(0), 10.0);
}

// A plan of a SOLVE batch is the estimate's first covariance: the normal equations at the a
// priori, P_1 = (sum A' w A + B0^-1)^-1 (the plan reads no measurement, the estimate's first
// iteration's partials are at x0); APRIORI PREVIOUS carries the planned vector covariance.
TEST(Navigation, PlanIsTheFirstIterationsCovariance) {
    const auto& catalog = sh::test::bundled_catalog();
    const sh::deck::Deck deck = sh::deck::read_deck_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-navigation.deck", catalog);
    const sh::PlanResult plan = sh::plan_deck(deck, catalog);
    const sh::ProcessResult result = sh::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck));
    ASSERT_EQ(plan.solutions.size(), 2U);
    const sh::PlannedSolution& planned = plan.solutions.front();
    ASSERT_FALSE(planned.failure) << *planned.failure;
    ASSERT_EQ(planned.parameters.size(), 8U);
    const Eigen::MatrixXd& p1 = result.batches.front().solutions.front().iterations.at(1).state_covariance;
    EXPECT_LT((planned.planned_covariance - p1).cwiseAbs().maxCoeff() / p1.cwiseAbs().maxCoeff(), 1e-12);
    // The second batch starts from the first's planned vector covariance: smaller than VECSIGMA.
    const sh::PlannedSolution& second = plan.solutions.back();
    ASSERT_FALSE(second.failure);
    for (int i = 2; i < 8; ++i) EXPECT_LT(second.apriori_sigmas(i), planned.apriori_sigmas(i));
}
