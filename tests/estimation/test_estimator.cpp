// The iterative Bayes estimator on synthetic batches whose truth is known: noise-free recovery,
// noisy consistency, a priori handling, correlation of near-only batches, method 1 vs method 2,
// K = 0 marks, rejected marks, and the statistics by hand.
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/navigation.hpp"

#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;
namespace tol = sh::test::tol;

namespace {

const g::Ellipsoid fischer(6378.166, 6378.166, 6356.784);
constexpr double h_true = 26.0;     // km
constexpr double bias_true = 0.03;  // mrad

// Noise-free marks are method 1's m at the truth, so residuals there are rounding, and method 2's
// differ by its Newton solve's (step tolerance 1e-12 of |Rs|, over |L|): a nanoradian holds both.
constexpr double at_truth_mrad = 1e-6;
// From noise-free marks the estimate is the truth once converged (the corrections shrink
// quadratically, NoiseFreeFromAFarAprioriConvergesToTruth): h to the convergence tolerance on h,
// bT to ten picoradians, S to what residuals of 1e-8 mrad make (30 marks at w = 400).
const double at_truth_h_km = sh::processing::convergence_tolerance(sh::processing::index_h);
constexpr double at_truth_bias_mrad = 1e-8;
constexpr double at_truth_cost = 1e-12;
// Two Gauss-Newton steps square the correction twice: "fast" is a shrink by 1e-4 or more.
constexpr double quadratic_shrink = 1e-4;
// The residual sigma of 40 marks estimates the 0.05 mrad noise to its standard error,
// 0.05 / sqrt(2 x 38) = 0.006 mrad: three and a half of them.
constexpr double residual_sigma_mrad = 0.02;
// The normal equations hold at the solution; the last iterate is short of it by less than the
// final correction (under the convergence tolerance): relative to B0^-1 dx.
constexpr double normal_equations_at_convergence = 1e-6;
// Residuals built by hand (+0.1, -0.2, +0.7 mrad) on the model's own m at the truth: exact to the
// rounding of m (1e-13 mrad), with room; S of them, 2 |dm| w times that, to 1e-6.
constexpr double by_hand_mrad = 1e-9;
constexpr double by_hand_cost = 1e-6;
// The model at h = H leaves a residual second order in the step to H: 1e-3 of the first order's.
constexpr double second_order_share = 1e-3;
// The printed residual of a 1 mrad blunder: less what the fit moved toward it (0.04 mrad here)
// and the mark's noise (0.05 mrad): four sigma of that noise.
constexpr double blunder_residual_mrad = 0.2;
// t_j^2 is the drop in S for the model linearised at the solution; the model's curvature over the
// shift when mark j goes is the rest: relative to S, about half of this on these marks.
constexpr double leave_one_out_nonlinearity = 1e-6;

struct Plan {
    int marks = 30;
    double min_range_km = 20000.0, max_range_km = 300000.0;
    bool near_only = false;
    double noise_mrad = 0.0;
    double landmark_error_rad = 0.0;  // out-of-plane pointing error of method 2's U'
    const g::Ellipsoid* body = &fischer;
    double speed_km_s = 2.0;
};

// Marks whose measured angle is the model at the truth plus noise; U' points at the true limb.
std::vector<sh::estimation::MarkInput> synthetic_batch(const Plan& plan, Random& rng) {
    std::vector<sh::estimation::MarkInput> marks;
    Random noise(77);  // the same noise sequence for every batch
    while (static_cast<int>(marks.size()) < plan.marks) {
        sh::estimation::MarkInput m;
        m.sighting.r_vehicle_km = rng.unit_vector() * rng.uniform(plan.min_range_km, plan.max_range_km);
        m.sighting.v_vehicle_km_s = rng.unit_vector() * plan.speed_km_s;
        m.sighting.u_star = rng.unit_vector();
        m.sighting.horizon = plan.near_only || marks.size() % 2 == 0 ? g::Horizon::near : g::Horizon::far;
        try {
            const auto truth =
                g::computed_observation_method1(*plan.body, h_true, bias_true * 1e-3, m.sighting);
            if (truth.m_rad - bias_true * 1e-3 > 1.5) continue;  // beyond the trunnion's 90 deg
            Eigen::Vector3d los = (truth.r_horizon_km - m.sighting.r_vehicle_km).normalized();
            los = (los + plan.landmark_error_rad * los.cross(m.sighting.r_vehicle_km).normalized())
                      .normalized();
            m.u_landmark = los;
            m.measured_rad = truth.m_rad + plan.noise_mrad * 1e-3 * noise.normal();
            marks.push_back(m);
        } catch (const sh::Error&) {
            // occulted or degenerate draw
        }
    }
    return marks;
}

// A batch's settings as the cards give them: the method, iterations, SC and editing.
struct Setup {
    sh::estimation::Method method = sh::estimation::Method::trunnion;
    int iterations = 6;
    double trunnion_sigma_mrad = 0.05;
    sh::estimation::EditingRule editing;
};

Setup settings(sh::estimation::Method method, int iterations = 6) {
    Setup s;
    s.method = method;
    s.iterations = iterations;
    return s;
}

sh::processing::StarHorizonEstimator make(const g::Ellipsoid& reference,
                                          std::vector<sh::processing::MarkInput> marks, const Setup& s) {
    return {
        reference, std::move(marks), s.method,
        sh::processing::estimator_settings(s.iterations, s.trunnion_sigma_mrad,
                                           {sh::processing::index_h, sh::processing::index_bias}, s.editing)};
}

}  // namespace

TEST(Estimator, NoiseFreeAtTruthStaysAtTruth) {
    Random rng(1);
    for (const auto method : {sh::estimation::Method::trunnion, sh::estimation::Method::line_of_sight}) {
        const auto est = make(fischer, synthetic_batch({}, rng), settings(method));
        const sh::processing::Solution r = est.run({h_true, bias_true, 10.0, 0.1, 0.0});
        ASSERT_TRUE(r.ok()) << *r.failure;
        for (const auto& o : r.iterations[0].residuals) {
            ASSERT_TRUE(o.used) << o.rejection;
            EXPECT_LT(std::fabs(o.residual), at_truth_mrad);
        }
        EXPECT_NEAR(r.state().h_km(), h_true, at_truth_h_km);
        EXPECT_NEAR(r.state().bias_mrad(), bias_true, at_truth_bias_mrad);
        EXPECT_TRUE(r.converged);
        EXPECT_EQ(r.iterations.size(), 7U);
    }
}

TEST(Estimator, NoiseFreeFromAFarAprioriConvergesToTruth) {
    Random rng(2);
    const auto est = make(fischer, synthetic_batch({}, rng), settings(sh::estimation::Method::trunnion));
    const sh::processing::Solution r =
        est.run({h_true + 8.0, bias_true - 0.2, 0.0, 0.0, 0.0});  // no a priori weight
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r.state().h_km(), h_true, at_truth_h_km);
    EXPECT_NEAR(r.state().bias_mrad(), bias_true, at_truth_bias_mrad);
    EXPECT_LT(r.final_iteration().statistics.cost, at_truth_cost);
    // Quadratic-ish convergence: the corrections shrink fast.
    EXPECT_LT(std::fabs(r.iterations[3].correction(0)),
              quadratic_shrink * std::fabs(r.iterations[1].correction(0)));
}

TEST(Estimator, NoisyEstimatesLieWithinThreeSigmaAndMethodsAgree) {
    Random rng(3);
    Plan plan;
    plan.noise_mrad = 0.05;
    plan.marks = 40;
    for (int trial = 0; trial < 10; ++trial) {
        const auto marks = synthetic_batch(plan, rng);
        const sh::processing::Solution r1 =
            make(fischer, marks, settings(sh::estimation::Method::trunnion)).run({20.0, 0.0, 0.0, 0.0, 0.0});
        const sh::processing::Solution r2 =
            make(fischer, marks, settings(sh::estimation::Method::line_of_sight))
                .run({20.0, 0.0, 0.0, 0.0, 0.0});
        ASSERT_TRUE(r1.ok() && r2.ok());
        const sh::processing::State& s1 = r1.state();
        const sh::processing::State& s2 = r2.state();
        EXPECT_LT(std::fabs(s1.h_km() - h_true), 3 * s1.sigma_h_km()) << trial;
        EXPECT_LT(std::fabs(s1.bias_mrad() - bias_true), 3 * s1.sigma_bias_mrad()) << trial;
        EXPECT_LT(std::fabs(s1.h_km() - s2.h_km()), s1.sigma_h_km()) << trial;
        EXPECT_LT(std::fabs(s1.bias_mrad() - s2.bias_mrad()), s1.sigma_bias_mrad()) << trial;
        // The residual sigma estimates the noise.
        EXPECT_NEAR(*r1.final_iteration().statistics.sigma, plan.noise_mrad, residual_sigma_mrad) << trial;
    }
}

TEST(Estimator, NearOnlyMarksCorrelateHAndBias) {
    // Near-horizon marks see h and bT almost alike (dm/dh = -1/|L|, dm/dbT = 1): on a sphere, at
    // one range, without aberration and a priori, the normal matrix is singular; with a priori
    // sigmas the solution is strongly correlated. Mixing near and far separates them.
    Random rng(4);
    const g::Ellipsoid moon = g::Ellipsoid::sphere(1738.09);
    Plan one_range;
    one_range.near_only = true;
    one_range.min_range_km = one_range.max_range_km = 20000.0;
    one_range.body = &moon;
    one_range.speed_km_s = 0.0;
    const auto marks = synthetic_batch(one_range, rng);
    const sh::processing::Solution none =
        make(moon, marks, settings(sh::estimation::Method::trunnion)).run({20.0, 0.0, 0.0, 0.0, 0.0});
    ASSERT_FALSE(none.ok());
    EXPECT_NE(none.failure->find("h and bT are not separable from these marks; give a priori sigmas"),
              std::string::npos)
        << *none.failure;
    // Near marks: dm/dh < 0, so a larger h and a larger bT explain them alike (rho > 0).
    Plan near_only;
    near_only.near_only = true;
    near_only.noise_mrad = 0.05;
    near_only.min_range_km = 50000.0;
    near_only.max_range_km = 80000.0;
    const auto near_marks = synthetic_batch(near_only, rng);
    const sh::processing::Solution with_apriori =
        make(fischer, near_marks, settings(sh::estimation::Method::trunnion))
            .run({20.0, 0.0, 10.0, 0.1, 0.0});
    ASSERT_TRUE(with_apriori.ok());
    EXPECT_GT(with_apriori.state().rho(), 0.9);
    Plan mixed = near_only;
    mixed.near_only = false;
    const sh::processing::Solution both =
        make(fischer, synthetic_batch(mixed, rng), settings(sh::estimation::Method::trunnion))
            .run({20.0, 0.0, 10.0, 0.1, 0.0});
    EXPECT_LT(std::fabs(both.state().rho()), std::fabs(with_apriori.state().rho()));
}

TEST(Estimator, AprioriIsAnchoredAtX0) {
    // At the converged state the normal equations hold with the a priori anchored at x0:
    // sum A' w dm(x) = B0^-1 (x - x0). Anchoring at x_{i-1} instead would lose the a priori.
    Random rng(5);
    Plan plan;
    plan.noise_mrad = 0.05;
    plan.marks = 12;
    const auto est = make(fischer, synthetic_batch(plan, rng), settings(sh::estimation::Method::trunnion, 8));
    const sh::processing::Apriori apriori{20.0, 0.0, 2.0, 0.02, 0.3};
    const sh::processing::Solution r = est.run(apriori);
    const sh::processing::Iteration& last = r.final_iteration();
    Eigen::Vector2d lhs = Eigen::Vector2d::Zero();
    for (const auto& o : last.residuals)
        lhs += o.weight * o.residual * Eigen::Vector2d(o.dm_dh_mrad_per_km, 1.0);
    const Eigen::Vector2d dx(last.state.h_km() - apriori.h_km, last.state.bias_mrad() - apriori.bias_mrad);
    const Eigen::Vector2d rhs = sh::processing::apriori_information(apriori) * dx;
    EXPECT_LT((lhs - rhs).norm(), normal_equations_at_convergence * rhs.norm());
    EXPECT_GT(dx.norm(), 0.1);  // the data pulled the solution away from x0 ...
    // ... and the a priori pulled it away from the data-only solution.
    const sh::processing::Solution free = est.run({20.0, 0.0, 0.0, 0.0, 0.0});
    EXPECT_GT(std::fabs(free.state().h_km() - last.state.h_km()), 0.05);
}

TEST(Estimator, AprioriCovarianceAndInformation) {
    const sh::processing::Apriori a{24.0, 0.01, 3.0, 0.05, -0.4};
    const Eigen::Matrix2d b = sh::processing::apriori_covariance(a);
    EXPECT_DOUBLE_EQ(b(0, 0), 9.0);
    EXPECT_DOUBLE_EQ(b(1, 1), 0.0025);
    EXPECT_DOUBLE_EQ(b(0, 1), -0.4 * 3.0 * 0.05);
    EXPECT_LE((sh::processing::apriori_information(a) * b - Eigen::Matrix2d::Identity()).norm(),
              tol::closed_form);
    // A zero sigma carries no information.
    const Eigen::Matrix2d half = sh::processing::apriori_information({24.0, 0.0, 3.0, 0.0, 0.0});
    EXPECT_DOUBLE_EQ(half(0, 0), 1.0 / 9.0);
    EXPECT_DOUBLE_EQ(half(1, 1), 0.0);
    EXPECT_TRUE(sh::processing::apriori_information({24.0, 0.0, 0.0, 0.0, 0.0}).isZero());
    EXPECT_THROW((void)sh::processing::apriori_information({24.0, 0.0, 3.0, 0.0, 0.5}),
                 sh::Error);  // rho with a zero sigma
    EXPECT_THROW((void)sh::processing::apriori_information({24.0, 0.0, 3.0, 0.1, 1.0}), sh::Error);
    EXPECT_THROW((void)sh::processing::apriori_information({24.0, 0.0, -3.0, 0.1, 0.0}), sh::Error);
    EXPECT_THROW((void)sh::processing::apriori_information({std::nan(""), 0.0, 3.0, 0.1, 0.0}), sh::Error);
}

TEST(Estimator, StatisticsByHand) {
    // Three marks with K = 1, 2, 0: mu = (1/N) sum K dm, sigma = sqrt((sum (K dm)^2 - N mu^2)/(N-1)),
    // N = 2 (K = 0 carried, not used), S = sum w dm^2 (no a priori).
    Random rng(6);
    Plan plan;
    plan.marks = 3;
    auto marks = synthetic_batch(plan, rng);
    marks[0].measured_rad += 0.1e-3;  // residuals +0.1, -0.2, +0.7 mrad at the truth
    marks[1].measured_rad -= 0.2e-3;
    marks[2].measured_rad += 0.7e-3;
    marks[0].weight_k = 1.0;
    marks[1].weight_k = 2.0;
    marks[2].weight_k = 0.0;
    const auto est = make(fischer, marks, settings(sh::estimation::Method::trunnion, 1));
    const sh::processing::Solution r = est.run({h_true, bias_true, 1.0, 0.01, 0.0});
    const sh::estimation::ResidualStatistics& st = r.iterations[0].statistics;
    EXPECT_EQ(st.used, 2);
    const double kdm1 = 0.1, kdm2 = 2 * -0.2;
    EXPECT_NEAR(*st.mu, (kdm1 + kdm2) / 2, by_hand_mrad);
    const double mu = (kdm1 + kdm2) / 2;
    EXPECT_NEAR(*st.sigma, std::sqrt((kdm1 * kdm1 + kdm2 * kdm2 - 2 * mu * mu) / 1.0), by_hand_mrad);
    EXPECT_NEAR(st.cost, (1 * 0.01 + 2 * 0.04) / 0.0025, by_hand_cost);
    EXPECT_FALSE(r.iterations[0].residuals[2].used);
    EXPECT_NEAR(r.iterations[0].residuals[2].residual, 0.7, by_hand_mrad);  // carried and printed
    EXPECT_DOUBLE_EQ(r.iterations[0].residuals[1].weight, 2.0 / 0.0025);
    // The effective height H = h + dm / (dm/dh) zeroes the mark's residual, to first order: the
    // model evaluated at h = H leaves a residual of the second order only.
    const auto& o = r.iterations[0].residuals[0];
    const double h_effective = sh::processing::effective_height_km(r.iterations[0], o);
    EXPECT_GT(std::fabs(h_effective - h_true), 1.0);
    EXPECT_LT(std::fabs(est.evaluate(h_effective, bias_true)[0].residual),
              second_order_share * std::fabs(o.residual));
}

TEST(Estimator, RejectedMarksAreReportedNotFatal) {
    Random rng(7);
    auto marks = synthetic_batch({}, rng);
    marks[3].sighting.u_star = -marks[3].sighting.r_vehicle_km.normalized();  // star along the radius
    marks[5].sighting.r_vehicle_km =
        marks[5].sighting.r_vehicle_km.normalized() * 6000.0;  // inside the Earth
    const sh::processing::Solution r = make(fischer, marks, settings(sh::estimation::Method::trunnion))
                                           .run({h_true, bias_true, 0.0, 0.0, 0.0});
    ASSERT_TRUE(r.ok());
    const auto& obs = r.final_iteration().residuals;
    EXPECT_FALSE(obs[3].used);
    EXPECT_NE(obs[3].rejection.find("parallel to the vehicle radius vector"), std::string::npos)
        << obs[3].rejection;
    EXPECT_FALSE(obs[5].used);
    EXPECT_NE(obs[5].rejection.find("inside the horizon ellipsoid"), std::string::npos) << obs[5].rejection;
    EXPECT_EQ(r.final_iteration().statistics.used, static_cast<int>(marks.size()) - 2);
    EXPECT_NEAR(r.state().h_km(), h_true, at_truth_h_km);
}

TEST(Estimator, BadSettings) {
    Random rng(8);
    const auto marks = synthetic_batch({}, rng);
    auto s = settings(sh::estimation::Method::trunnion);
    s.trunnion_sigma_mrad = 0.0;
    EXPECT_THROW(make(fischer, marks, s), sh::Error);
    s = settings(sh::estimation::Method::trunnion);
    s.iterations = 0;
    EXPECT_THROW(make(fischer, marks, s), sh::Error);
    auto no_landmark = marks;
    no_landmark[0].u_landmark.reset();
    EXPECT_THROW(make(fischer, no_landmark, settings(sh::estimation::Method::line_of_sight)), sh::Error);
    auto negative = marks;
    negative[1].weight_k = -1.0;
    EXPECT_THROW(make(fischer, negative, settings(sh::estimation::Method::trunnion)), sh::Error);
}

TEST(Estimator, EditingRemovesAnInjectedBlunder) {
    // A 1 mrad blunder among 0.05 mrad marks is edited (weight 0, not in N, with its reason) and
    // the solution is the one without it; with editing off (the default) nothing is edited.
    Random rng(9);
    Plan plan;
    plan.noise_mrad = 0.05;
    plan.marks = 30;
    auto marks = synthetic_batch(plan, rng);
    auto blundered = marks;
    blundered[11].measured_rad += 1e-3;
    auto without = marks;
    without.erase(without.begin() + 11);
    const sh::processing::Apriori apriori{24.0, 0.0, 10.0, 0.1, 0.0};
    auto edit = settings(sh::estimation::Method::trunnion);
    edit.editing.enabled = true;
    edit.editing.k = 4.0;
    const sh::processing::Solution edited = make(fischer, blundered, edit).run(apriori);
    const sh::processing::Solution clean =
        make(fischer, without, settings(sh::estimation::Method::trunnion)).run(apriori);
    const sh::processing::Solution off =
        make(fischer, blundered, settings(sh::estimation::Method::trunnion)).run(apriori);
    ASSERT_TRUE(edited.ok());
    ASSERT_GE(edited.editing.size(), 2U);
    EXPECT_TRUE(edited.editing[0].robust);
    EXPECT_EQ(edited.editing[0].edited, std::vector<int>{11});
    const auto& o = edited.final_iteration().residuals[11];
    EXPECT_TRUE(o.edited());
    EXPECT_FALSE(o.used);
    EXPECT_DOUBLE_EQ(o.weight, 0.0);
    EXPECT_NEAR(o.residual, 1.0, blunder_residual_mrad);  // still printed
    EXPECT_NE(o.edit.find("edited in pass 1"), std::string::npos) << o.edit;
    EXPECT_EQ(edited.final_iteration().statistics.used, 29);
    const int edited_count = static_cast<int>(std::count_if(edited.final_iteration().residuals.begin(),
                                                            edited.final_iteration().residuals.end(),
                                                            [](const auto& r) { return r.edited(); }));
    EXPECT_EQ(edited_count, 1);
    // The same sums, the edited mark at weight 0: the same solution to rounding.
    EXPECT_REL_NEAR(edited.state().h_km(), clean.state().h_km(), tol::closed_form);
    EXPECT_REL_NEAR(edited.state().bias_mrad(), clean.state().bias_mrad(), tol::closed_form);
    EXPECT_REL_NEAR(edited.state().sigma_h_km(), clean.state().sigma_h_km(), tol::closed_form);
    // The blunder pulls the unedited solution off.
    EXPECT_GT(std::fabs(off.state().bias_mrad() - clean.state().bias_mrad()), 0.01);
    EXPECT_TRUE(off.editing.empty());
    for (const auto& r : off.final_iteration().residuals) EXPECT_FALSE(r.edited());
}

TEST(Estimator, EditingLeavesCleanAndNoiseFreeBatchesAlone) {
    Random rng(10);
    Plan plan;
    plan.noise_mrad = 0.05;
    auto edit = settings(sh::estimation::Method::trunnion);
    edit.editing.enabled = true;
    edit.editing.k = 4.0;
    const sh::processing::Solution noisy =
        make(fischer, synthetic_batch(plan, rng), edit).run({24, 0, 10, 0.1, 0});
    for (const auto& r : noisy.final_iteration().residuals) EXPECT_FALSE(r.edited());
    const sh::processing::Solution exact =
        make(fischer, synthetic_batch({}, rng), edit).run({24, 0, 10, 0.1, 0});
    for (const auto& r : exact.final_iteration().residuals) EXPECT_FALSE(r.edited());
}

TEST(Estimator, ConsiderCovarianceByHand) {
    // P_c = P + S P_X S', S = P sum A' w C: zero P_X gives P back; one sensitive direction adds
    // exactly its mapped variance.
    Random rng(11);
    Plan plan;
    plan.noise_mrad = 0.05;
    const auto marks = synthetic_batch(plan, rng);
    const sh::processing::Solution r =
        make(fischer, marks, settings(sh::estimation::Method::trunnion)).run({24, 0, 10, 0.1, 0});
    std::vector<Eigen::RowVectorXd> c(marks.size(), Eigen::RowVectorXd::Zero(6));
    for (std::size_t j = 0; j < c.size(); ++j) c[j](0) = r.final_iteration().residuals[j].dm_dh_mrad_per_km;
    const sh::processing::State apriori = sh::processing::apriori_state({24, 0, 10, 0.1, 0});
    const auto prior =
        sh::estimation::Prior<2>::from_covariance(Eigen::Vector2d(24, 0), apriori.horizon_covariance());
    // C = dm/dh in component 0: a vector error there acts like an h error, so S(0, 0) = 1.
    const sh::processing::Consider zero =
        sh::processing::consider_vector<2>(r, apriori, prior, c, Eigen::Matrix<double, 6, 6>::Zero());
    EXPECT_LE((zero.with_vector.horizon_covariance() - zero.noise_only.horizon_covariance()).norm(),
              tol::few_roundings);
    EXPECT_REL_NEAR(zero.noise_only.sigma_h_km(), r.state().sigma_h_km(), tol::closed_form);
    Eigen::Matrix<double, 6, 6> px = Eigen::Matrix<double, 6, 6>::Zero();
    px(0, 0) = 4.0;  // km^2
    const sh::processing::Consider one = sh::processing::consider_vector<2>(r, apriori, prior, c, px);
    // S(:, 0) = P sum A' w A e0 = P (P^-1 - B0^-1) e0 = e0 - P B0^-1 e0.
    const Eigen::Matrix2d p_binv =
        one.noise_only.horizon_covariance() * sh::processing::apriori_information({24, 0, 10, 0.1, 0});
    EXPECT_NEAR(one.sensitivity(0, 0), 1.0 - p_binv(0, 0), tol::normal_matrix_inverse);
    EXPECT_NEAR(one.sensitivity(1, 0), -p_binv(1, 0), tol::normal_matrix_inverse);
    EXPECT_NEAR(one.with_vector.covariance(0, 0),
                one.noise_only.covariance(0, 0) + 4.0 * one.sensitivity(0, 0) * one.sensitivity(0, 0),
                tol::closed_form);
}

TEST(Estimator, NoMarksOrTooFewMarksIsNoSolution) {
    // A batch none of whose marks is in the sums has no solution, a priori or not (the a priori
    // alone would "converge" at x0); one mark is fewer than the two parameters.
    Random rng(12);
    Plan plan;
    plan.marks = 6;
    auto marks = synthetic_batch(plan, rng);
    for (auto& m : marks) m.weight_k = 0.0;
    const sh::processing::Apriori apriori{24.0, 0.0, 10.0, 0.1, 0.0};
    const sh::processing::Solution none =
        make(fischer, marks, settings(sh::estimation::Method::trunnion)).run(apriori);
    ASSERT_FALSE(none.ok());
    EXPECT_EQ(none.failure_kind, sh::estimation::FailureKind::no_marks_used);
    EXPECT_NE(none.failure->find("no marks used (of 6: 0 rejected by the model, 6 with K = 0, 0 edited)"),
              std::string::npos)
        << *none.failure;
    marks[2].weight_k = 1.0;
    const sh::processing::Solution one =
        make(fischer, marks, settings(sh::estimation::Method::trunnion)).run(apriori);
    ASSERT_FALSE(one.ok());
    EXPECT_EQ(one.failure_kind, sh::estimation::FailureKind::too_few_marks);
    EXPECT_NE(one.failure->find("only 1 mark used"), std::string::npos) << *one.failure;
    marks[4].weight_k = 1.0;
    EXPECT_TRUE(make(fischer, marks, settings(sh::estimation::Method::trunnion)).run(apriori).ok());
}

TEST(Estimator, LeaveOneOutResidualIsTheDropInCostWithoutTheMark) {
    // For least squares with known weights, t_j^2 = S - S_(j): the cost falls by t_j^2 when mark
    // j is left out and the batch re-estimated. The reference is the re-estimate itself (mark j
    // at K = 0), which owes nothing to the leverage formula; the model's nonlinearity over the
    // shift of the solution is the rest (leave_one_out_nonlinearity).
    Random rng(13);
    Plan plan;
    plan.noise_mrad = 0.05;
    plan.marks = 12;
    const auto marks = synthetic_batch(plan, rng);
    const sh::processing::Apriori apriori{24.0, 0.0, 10.0, 0.1, 0.0};
    const auto est = settings(sh::estimation::Method::trunnion, 8);
    const sh::processing::Solution full = make(fischer, marks, est).run(apriori);
    ASSERT_TRUE(full.ok());
    const std::vector<std::optional<double>>& t = full.leave_one_out;
    ASSERT_EQ(t.size(), marks.size());
    for (std::size_t j = 0; j < marks.size(); ++j) {
        ASSERT_TRUE(t[j].has_value()) << j;
        auto without = marks;
        without[j].weight_k = 0.0;
        const sh::processing::Solution r = make(fischer, without, est).run(apriori);
        const double drop = full.final_iteration().statistics.cost - r.final_iteration().statistics.cost;
        EXPECT_NEAR(*t[j] * *t[j], drop, leave_one_out_nonlinearity * full.final_iteration().statistics.cost)
            << "mark " << j;
    }
}

TEST(Estimator, EditingCatchesABlunderASmallBatchAbsorbs) {
    // Six marks, one 20 mrad off (a mark keyed with the wrong star): the fit moves h and bT to
    // share the blunder among all six, so the scatter passes see no outlier; the leave-one-out
    // pass edits it, and the solution is the one without it.
    Random rng(14);
    Plan plan;
    plan.noise_mrad = 0.05;
    plan.marks = 6;
    plan.min_range_km = 20000.0;
    plan.max_range_km = 60000.0;
    const auto marks = synthetic_batch(plan, rng);
    auto blundered = marks;
    blundered[3].measured_rad += 20e-3;
    auto without = marks;
    without.erase(without.begin() + 3);
    const sh::processing::Apriori apriori{24.0, 0.0, 10.0, 0.1, 0.0};
    auto edit = settings(sh::estimation::Method::trunnion, 10);
    edit.editing.enabled = true;
    const sh::processing::Solution edited = make(fischer, blundered, edit).run(apriori);
    ASSERT_TRUE(edited.ok()) << *edited.failure;
    ASSERT_FALSE(edited.editing.empty());
    EXPECT_EQ(edited.editing.back().test, sh::estimation::EditTest::leave_one_out);
    EXPECT_EQ(edited.editing.back().edited, std::vector<int>{3});
    const auto& o = edited.final_iteration().residuals[3];
    EXPECT_TRUE(o.edited());
    EXPECT_NE(o.edit.find("(leave-one-out)"), std::string::npos) << o.edit;
    for (std::size_t j = 0; j < blundered.size(); ++j) {
        if (j != 3) {
            EXPECT_FALSE(edited.final_iteration().residuals[j].edited()) << j;
        }
    }
    const sh::processing::Solution clean =
        make(fischer, without, settings(sh::estimation::Method::trunnion, 10)).run(apriori);
    EXPECT_REL_NEAR(edited.state().h_km(), clean.state().h_km(), tol::closed_form);
    EXPECT_REL_NEAR(edited.state().bias_mrad(), clean.state().bias_mrad(), tol::closed_form);
    // Without the leave-one-out pass, the robust pass alone leaves it in.
    auto scatter_only = edit;
    scatter_only.editing.max_leave_one_out_fraction = 0.0;
    const sh::processing::Solution missed = make(fischer, blundered, scatter_only).run(apriori);
    ASSERT_TRUE(missed.ok());
    EXPECT_FALSE(missed.final_iteration().residuals[3].edited());
    EXPECT_GT(std::fabs(missed.state().h_km() - clean.state().h_km()), 10.0);
}

TEST(Estimator, SharedObservationsAtTheAprioriAreTheSameToTheBit) {
    // A Monte Carlo computes method 1's observations at the a priori h once for all runs: an
    // estimate that takes them from the table equals one that solves them, to the bit, rejected
    // marks (with their messages) included; method 2 refuses the table.
    Random rng(11);
    auto marks = synthetic_batch({}, rng);
    marks[4].sighting.r_vehicle_km = marks[4].sighting.r_vehicle_km.normalized() * 6000.0;  // inside
    const sh::processing::Apriori apriori{h_true + 3.0, bias_true + 0.1, 10.0, 0.1, 0.0};
    const auto plain = make(fischer, marks, settings(sh::estimation::Method::trunnion));
    auto shared = make(fischer, marks, settings(sh::estimation::Method::trunnion));
    auto table = std::make_shared<const sh::estimation::ObservationsAtAltitude>(
        plain.model().observations_at(apriori.h_km));
    ASSERT_TRUE(table->errors[4].has_value());
    shared.share_observations(table);
    const sh::processing::Solution a = plain.run(apriori), b = shared.run(apriori);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a.iterations.size(), b.iterations.size());
    for (std::size_t i = 0; i < a.iterations.size(); ++i) {
        EXPECT_EQ(a.iterations[i].state.h_km(), b.iterations[i].state.h_km()) << "iteration " << i;
        EXPECT_EQ(a.iterations[i].state.bias_mrad(), b.iterations[i].state.bias_mrad());
        EXPECT_EQ(a.iterations[i].state.covariance, b.iterations[i].state.covariance);
    }
    const auto& prefit_a = a.iterations[0].residuals;
    const auto& prefit_b = b.iterations[0].residuals;
    for (std::size_t j = 0; j < prefit_a.size(); ++j) {
        EXPECT_EQ(prefit_a[j].residual, prefit_b[j].residual) << "mark " << j;
        EXPECT_EQ(prefit_a[j].rejection, prefit_b[j].rejection) << "mark " << j;
    }
    EXPECT_FALSE(prefit_b[4].rejection.empty());
    auto method2 = make(fischer, marks, settings(sh::estimation::Method::line_of_sight));
    EXPECT_THROW(method2.share_observations(table), sh::Error);
}
