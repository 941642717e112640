// The verdict on a solution (quality.hpp): each check against a closed form or a constructed
// failure, and the status the report prints.
#include "starhorizon/processing/quality.hpp"

#include "starhorizon/processing/estimate.hpp"

#include <cmath>

#include "support.hpp"

namespace sh = starhorizon;
namespace g = sh::geometry;
using sh::test::Random;
namespace tol = sh::test::tol;

namespace {

const g::Ellipsoid fischer(6378.166, 6378.166, 6356.784);

// A noisy translunar batch (0.05 mrad of noise).
std::vector<sh::estimation::MarkInput> batch(int marks, std::uint64_t seed) {
    Random rng(seed);
    std::vector<sh::estimation::MarkInput> out;
    while (static_cast<int>(out.size()) < marks) {
        sh::estimation::MarkInput m;
        m.sighting.r_vehicle_km = rng.unit_vector() * rng.uniform(20000.0, 150000.0);
        m.sighting.v_vehicle_km_s = rng.unit_vector() * 2.0;
        m.sighting.u_star = rng.unit_vector();
        m.sighting.horizon = out.size() % 2 == 0 ? g::Horizon::near : g::Horizon::far;
        try {
            const auto truth = g::computed_observation_method1(fischer, 26.0, 0.03e-3, m.sighting);
            if (truth.m_rad > 1.5) continue;
            m.measured_rad = truth.m_rad + 0.05e-3 * rng.normal();
            out.push_back(m);
        } catch (const sh::Error&) {
            // occulted or degenerate draw
        }
    }
    return out;
}

sh::processing::Solution estimate(const std::vector<sh::estimation::MarkInput>& marks, double sc_mrad,
                                  int iterations = 6) {
    const auto s = sh::processing::estimator_settings(iterations, sc_mrad,
                                                      {sh::processing::index_h, sh::processing::index_bias});
    return sh::processing::StarHorizonEstimator(fischer, marks, sh::estimation::Method::trunnion, s)
        .run(sh::processing::Apriori{24.0, 0.0, 10.0, 0.1, 0.0});
}

sh::processing::Solution estimate(double sc_mrad, int marks = 30, int iterations = 6) {
    return estimate(batch(marks, 21), sc_mrad, iterations);
}

sh::processing::QualityContext earth(std::size_t marks, double range_km = 50000.0) {
    sh::processing::QualityContext c;
    c.body = sh::astro::Body::earth;
    for (std::size_t j = 0; j < marks; ++j) {
        c.cards.push_back(static_cast<int>(20 + j));
        c.ranges_km.push_back(range_km);
    }
    return c;
}

// Q(n, x) for whole n: exp(-x) sum_{k < n} x^k / k!, the chi-square tail of 2n degrees of freedom.
double chi_square_tail_even_dof(int dof, double s) {
    const double x = 0.5 * s;
    double term = 1.0, sum = 0.0;
    for (int k = 0; k < dof / 2; ++k) {
        sum += term;
        term *= x / (k + 1);
    }
    return std::exp(-x) * sum;
}

}  // namespace

TEST(Quality, AGoodBatchPassesEveryCheck) {
    const sh::processing::Solution r = estimate(0.05);
    ASSERT_TRUE(r.ok());
    const sh::processing::Verdict v = sh::processing::assess(r, earth(30));
    EXPECT_FALSE(v.suspect);
    EXPECT_TRUE(v.reasons.empty());
    ASSERT_TRUE(v.residual_scale.tested);
    EXPECT_EQ(v.residual_scale.dof, 30);  // 30 marks + 2 a priori sigmas - 2 parameters
    EXPECT_GT(v.residual_scale.p, sh::processing::QualityLimits{}.p_min);
    EXPECT_NEAR(v.residual_scale.p, chi_square_tail_even_dof(30, v.residual_scale.cost), tol::closed_form);
    ASSERT_TRUE(v.leave_one_out.tested);
    EXPECT_TRUE(v.leave_one_out.passed);
    // The Bonferroni limit: 30 marks, two-sided: 30 erfc(z / sqrt 2) = 1e-3.
    EXPECT_REL_NEAR(30.0 * std::erfc(v.leave_one_out.limit / std::sqrt(2.0)),
                    sh::processing::QualityLimits{}.p_min, tol::closed_form);
    EXPECT_TRUE(v.bounds.passed());
    EXPECT_EQ(sh::processing::solution_status(r, v), sh::processing::SolutionStatus::converged);
    EXPECT_STREQ(sh::processing::to_string(sh::processing::solution_status(r, v)), "CONVERGED");
}

TEST(Quality, ResidualsFarAboveScAreSuspect) {
    // The same marks weighted with SC = 0.02 mrad (the noise is 0.05): S is about 6 times its
    // degrees of freedom.
    const sh::processing::Solution r = estimate(0.02);
    ASSERT_TRUE(r.ok());
    const sh::processing::Verdict v = sh::processing::assess(r, earth(30));
    EXPECT_TRUE(v.suspect);
    EXPECT_FALSE(v.residual_scale.passed);
    EXPECT_LT(v.residual_scale.p, sh::processing::QualityLimits{}.p_min);
    EXPECT_REL_NEAR(v.residual_scale.p, chi_square_tail_even_dof(30, v.residual_scale.cost),
                    tol::closed_form);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_NE(v.reasons[0].find("far above the sextant's sigma SC"), std::string::npos) << v.reasons[0];
    EXPECT_EQ(sh::processing::solution_status(r, v), sh::processing::SolutionStatus::suspect);
}

TEST(Quality, BoundsOfTheSolutionAndTheRange) {
    sh::processing::Solution r = estimate(0.05);
    ASSERT_TRUE(r.ok());
    sh::processing::State& s = r.iterations.back().state;
    s.x(sh::processing::index_h) = 150.0;
    sh::processing::Verdict v = sh::processing::assess(r, earth(30));
    EXPECT_FALSE(v.bounds.h_passed);
    EXPECT_TRUE(v.suspect);
    // The Moon has no atmosphere: 913 km is no lunar horizon, nor is 25 km.
    sh::processing::QualityContext moon = earth(30);
    moon.body = sh::astro::Body::moon;
    s.x(sh::processing::index_h) = 913.0;
    EXPECT_FALSE(sh::processing::assess(r, moon).bounds.h_passed);
    s.x(sh::processing::index_h) = 3.0;
    EXPECT_TRUE(sh::processing::assess(r, moon).bounds.h_passed);
    s.x(sh::processing::index_h) = 25.0;
    s.x(sh::processing::index_bias) = -2.0;
    v = sh::processing::assess(r, earth(30));
    EXPECT_TRUE(v.bounds.h_passed);
    EXPECT_FALSE(v.bounds.bias_passed);
    s.x(sh::processing::index_bias) = 0.03;
    // A POSITION keyed in km is read 6378 times too far.
    sh::processing::QualityContext far = earth(30);
    far.ranges_km[7] = 182311586.0;
    v = sh::processing::assess(r, far);
    EXPECT_FALSE(v.bounds.range_passed);
    EXPECT_EQ(v.bounds.farthest_mark, 7);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_NE(v.reasons.back().find("card 27: the CSM is 182,311,586 km from the Earth"), std::string::npos)
        << v.reasons.back();
}

TEST(Quality, NotConvergedIsSuspectAndAFailureIsNoSolution) {
    const sh::processing::Solution one = estimate(0.05, 30, 1);  // one iteration from 2 km off
    ASSERT_TRUE(one.ok());
    ASSERT_FALSE(one.converged);
    const sh::processing::Verdict v = sh::processing::assess(one, earth(30));
    EXPECT_TRUE(v.suspect);
    EXPECT_NE(v.reasons.front().find("has not converged"), std::string::npos);
    EXPECT_EQ(sh::processing::solution_status(one, v), sh::processing::SolutionStatus::not_converged);

    sh::processing::Solution failed = estimate(0.05);
    failed.failure = "no marks used";
    failed.failure_kind = sh::estimation::FailureKind::no_marks_used;
    const sh::processing::Verdict none = sh::processing::assess(failed, earth(30));
    EXPECT_FALSE(none.suspect);
    EXPECT_EQ(sh::processing::solution_status(failed, none), sh::processing::SolutionStatus::no_marks_used);
    EXPECT_STREQ(sh::processing::to_string(sh::processing::SolutionStatus::no_marks_used), "NO MARKS USED");
}

TEST(Quality, LeaveOneOutFlagsAnAbsorbedBlunder) {
    // Six marks, one 20 mrad off, no editing: the fit shares the blunder among the six, and the
    // leave-one-out check names the mark.
    auto marks = batch(6, 31);
    const sh::processing::Solution clean = estimate(marks, 0.05, 10);
    ASSERT_TRUE(clean.ok());
    const sh::processing::Verdict good = sh::processing::assess(clean, earth(6));
    EXPECT_FALSE(good.suspect);
    ASSERT_TRUE(good.leave_one_out.tested);
    EXPECT_REL_NEAR(6.0 * std::erfc(good.leave_one_out.limit / std::sqrt(2.0)),
                    sh::processing::QualityLimits{}.p_min, tol::closed_form);
    marks[2].measured_rad += 20e-3;
    const sh::processing::Solution blundered = estimate(marks, 0.05, 10);
    ASSERT_TRUE(blundered.ok());
    const sh::processing::Verdict v = sh::processing::assess(blundered, earth(6));
    EXPECT_TRUE(v.suspect);
    EXPECT_FALSE(v.leave_one_out.passed);
    EXPECT_EQ(v.leave_one_out.mark, 2);
    bool named = false;
    for (const auto& r : v.reasons) named = named || r.find("card 22 is ") == 0;
    EXPECT_TRUE(named);
}

TEST(Quality, ResidualsFarBelowScAreSuspect) {
    // The same marks weighted with SC = 1.04 mrad (the noise is 0.05; SC keyed in CDU counts): S
    // is far below its degrees of freedom, the lower tail P(dof/2, S/2) = 1 - Q under 1e-3.
    const sh::processing::Solution r = estimate(1.04);
    ASSERT_TRUE(r.ok());
    const sh::processing::Verdict v = sh::processing::assess(r, earth(30));
    EXPECT_TRUE(v.suspect);
    EXPECT_FALSE(v.residual_scale.passed);
    EXPECT_FALSE(v.residual_scale.too_large());
    EXPECT_LT(v.residual_scale.p_lower, sh::processing::QualityLimits{}.p_min);
    EXPECT_NEAR(v.residual_scale.p_lower, 1.0 - chi_square_tail_even_dof(30, v.residual_scale.cost),
                tol::closed_form);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_NE(v.reasons[0].find("far below the sextant's sigma SC"), std::string::npos) << v.reasons[0];
    EXPECT_EQ(sh::processing::solution_status(r, v), sh::processing::SolutionStatus::suspect);
}

TEST(Quality, ObservabilityIsTheMarksShareOfTheInformation) {
    // A state whose covariance before the marks is diag(100 km^2, 0.01 mrad^2): the marks' share
    // of each parameter's information is 1 - P_ii / P0_ii, exactly.
    sh::processing::State s;
    s.solved[sh::processing::index_h] = s.solved[sh::processing::index_bias] = true;
    s.covariance_without_marks(0, 0) = 100.0;
    s.covariance_without_marks(1, 1) = 0.01;
    s.covariance(0, 0) = 25.0;
    s.covariance(1, 1) = 0.0099;
    s.covariance(0, 1) = s.covariance(1, 0) = 0.5 * std::sqrt(25.0 * 0.0099);
    const std::vector<double> leverages{0.6, 0.7, 0.0};
    const sh::processing::ObservabilityCheck c = sh::processing::observability(s, leverages);
    ASSERT_TRUE(c.tested);
    ASSERT_EQ(c.shares.size(), 2U);
    EXPECT_NEAR(c.shares[0].share, 0.75, tol::closed_form);
    EXPECT_NEAR(c.shares[1].share, 0.01, tol::closed_form);
    EXPECT_EQ(c.weakest, sh::processing::index_bias);
    EXPECT_FALSE(c.share_passed);  // 1 % < 10 %
    EXPECT_NEAR(c.correlation, 0.5, tol::closed_form);
    EXPECT_TRUE(c.correlation_passed);
    EXPECT_EQ(c.marks_used, 2);
    EXPECT_EQ(c.marks_with_weight, 2);
    EXPECT_NEAR(c.marks_information, 1.3, tol::closed_form);
    const std::vector<std::string> why = sh::processing::observability_reasons(c, s, {g::Horizon::near});
    ASSERT_EQ(why.size(), 1U);
    EXPECT_NE(why[0].find("the marks do not determine bT: they give 1 % of its information"),
              std::string::npos)
        << why[0];
    EXPECT_NE(why[0].find("add far-horizon marks"), std::string::npos) << why[0];

    // No a priori on h: all of its information is the marks'; bT's share 60 %; but rho 0.995.
    s.covariance_without_marks(0, 0) = 0.0;
    s.covariance(1, 1) = 0.004;
    s.covariance(0, 1) = s.covariance(1, 0) = 0.995 * std::sqrt(25.0 * 0.004);
    const sh::processing::ObservabilityCheck d = sh::processing::observability(s, {1e-300, 0.9});
    EXPECT_NEAR(d.shares[0].share, 1.0, 0.0);
    EXPECT_NEAR(d.shares[1].share, 0.6, tol::closed_form);
    EXPECT_TRUE(d.share_passed);
    EXPECT_FALSE(d.correlation_passed);
    // One mark of the two carries weight (a leverage of 1e-300 is no mark): fewer than 2 parameters.
    EXPECT_EQ(d.marks_with_weight, 1);
    EXPECT_FALSE(d.marks_passed);
    EXPECT_EQ(sh::processing::observability_reasons(d, s).size(), 2U);
}

TEST(Quality, MarksOfNoWeightLeaveTheAnswerUndetermined) {
    // Every mark with K = 1e-300: the answer is the a priori's. UNDETERMINED, not CONVERGED; and
    // with no mark of weight there are no degrees of freedom for the residual scale.
    std::vector<sh::estimation::MarkInput> marks = batch(30, 21);
    for (auto& m : marks) m.weight_k = 1e-300;
    const sh::processing::Solution r = estimate(marks, 0.05);
    ASSERT_TRUE(r.ok());
    const sh::processing::Verdict v = sh::processing::assess(r, earth(30));
    EXPECT_TRUE(v.undetermined);
    EXPECT_FALSE(v.other_failure);
    EXPECT_EQ(v.observability.marks_with_weight, 0);
    EXPECT_EQ(v.observability.marks_used, 30);
    EXPECT_FALSE(v.residual_scale.tested);
    EXPECT_EQ(sh::processing::solution_status(r, v), sh::processing::SolutionStatus::undetermined);
    EXPECT_STREQ(sh::processing::to_string(sh::processing::solution_status(r, v)), "UNDETERMINED");
}

TEST(Quality, AStarOutsideTheSextantFieldIsSuspect) {
    // Method 2 with one mark's star 1.2 deg out of the measurement plane (half the 1.8 deg field
    // is 0.9): suspect, naming its card; method 1 does not test it.
    sh::processing::Solution r = estimate(0.05);
    ASSERT_TRUE(r.ok());
    sh::processing::QualityContext c = earth(30);
    c.sfov_deg.assign(30, 0.01);
    c.sfov_deg[4] = -1.2;
    EXPECT_FALSE(sh::processing::assess(r, c).field_of_view.tested);
    r.method = sh::estimation::Method::line_of_sight;
    const sh::processing::Verdict v = sh::processing::assess(r, c);
    ASSERT_TRUE(v.field_of_view.tested);
    EXPECT_FALSE(v.field_of_view.passed);
    EXPECT_EQ(v.field_of_view.worst_mark, 4);
    EXPECT_EQ(v.field_of_view.outside, 1);
    EXPECT_EQ(sh::processing::solution_status(r, v), sh::processing::SolutionStatus::suspect);
    ASSERT_FALSE(v.reasons.empty());
    EXPECT_NE(v.reasons.back().find("card 24 is 1.2 deg out of the measurement plane"), std::string::npos)
        << v.reasons.back();
}
