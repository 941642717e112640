// The generic estimator (estimation/bayes_estimator.hpp) with models that are not star-horizon:
// a straight line and a polynomial of a size chosen at run time, against closed forms of least
// squares; a priori, singular and under-determined cases; residual editing; leave-one-out
// residuals; a measurement the model cannot evaluate.
#include "starhorizon/estimation/bayes_estimator.hpp"

#include <Eigen/QR>

#include "support.hpp"

namespace sh = starhorizon;
namespace est = sh::estimation;
namespace tol = sh::test::tol;

namespace {

// y = a + b t; the point j is unevaluable when `bad` says so.
class Line final : public est::MeasurementModel<2> {
public:
    Line(std::vector<double> t, std::vector<double> y, std::vector<double> k = {})
        : t_(std::move(t)), y_(std::move(y)), k_(std::move(k)) {
        if (k_.empty()) k_.assign(t_.size(), 1.0);
    }
    std::vector<std::size_t> bad;
    [[nodiscard]] std::vector<est::Parameter> parameters() const override {
        return {{"intercept", "a", "m"}, {"slope", "b", "m/s"}};
    }
    [[nodiscard]] std::size_t size() const override { return t_.size(); }
    [[nodiscard]] double weight_scale(std::size_t j) const override { return k_[j]; }
    [[nodiscard]] std::string measurement_name() const override { return "point"; }
    void evaluate(const est::Vector<2>& x, std::size_t j, est::Evaluation<2>& out) const override {
        if (std::find(bad.begin(), bad.end(), j) != bad.end()) {
            throw sh::Error(sh::ErrorCode::degenerate_geometry,
                            "point " + std::to_string(j) + " cannot be evaluated");
        }
        out.computed = x(0) + x(1) * t_[j];
        out.residual = y_[j] - out.computed;
        out.partials << 1.0, t_[j];
    }

private:
    std::vector<double> t_, y_, k_;
};

// y = sum_i c_i t^i, degree chosen at run time (a dynamic-size state).
class Polynomial final : public est::MeasurementModel<Eigen::Dynamic> {
public:
    Polynomial(int degree, std::vector<double> t, std::vector<double> y)
        : degree_(degree), t_(std::move(t)), y_(std::move(y)) {}
    [[nodiscard]] std::vector<est::Parameter> parameters() const override {
        std::vector<est::Parameter> p;
        for (int i = 0; i <= degree_; ++i)
            p.push_back({"c" + std::to_string(i), "c" + std::to_string(i), ""});
        return p;
    }
    [[nodiscard]] std::size_t size() const override { return t_.size(); }
    [[nodiscard]] double weight_scale(std::size_t) const override { return 1.0; }
    void evaluate(const Eigen::VectorXd& x, std::size_t j,
                  est::Evaluation<Eigen::Dynamic>& out) const override {
        out.partials.resize(degree_ + 1);
        double power = 1.0;
        out.computed = 0.0;
        for (int i = 0; i <= degree_; ++i) {
            out.partials(i) = power;
            out.computed += x(i) * power;
            power *= t_[j];
        }
        out.residual = y_[j] - out.computed;
    }

private:
    int degree_;
    std::vector<double> t_, y_;
};

struct Points {
    std::vector<double> t, y;
};

// n points of y = 2 + 0.5 t + noise (sigma 0.03).
Points line_points(int n, std::uint64_t seed) {
    sh::test::Random noise(seed);
    Points p;
    for (int j = 0; j < n; ++j) {
        p.t.push_back(0.5 * j);
        p.y.push_back(2.0 + 0.5 * p.t.back() + 0.03 * noise.normal());
    }
    return p;
}

est::EstimatorSettings settings(double sigma = 0.03, int iterations = 3) {
    est::EstimatorSettings s;
    s.sigma = sigma;
    s.iterations = iterations;
    return s;
}

est::Prior<2> no_prior() {
    return est::Prior<2>::from_covariance(est::Vector<2>::Zero(), est::Matrix<2>::Zero());
}

}  // namespace

TEST(BayesEstimator, StraightLineIsOrdinaryLeastSquares) {
    // Without an a priori: the textbook line fit, b = Sxy / Sxx, a = ybar - b tbar, and its
    // covariance sigma^2 [[1/n + tbar^2/Sxx, -tbar/Sxx], [-tbar/Sxx, 1/Sxx]].
    const Points p = line_points(25, 1);
    const Line model(p.t, p.y);
    const est::Estimate<2> e = est::BayesEstimator<2>(settings()).run(model, no_prior());
    ASSERT_TRUE(e.ok()) << *e.failure;
    const double n = 25.0;
    double tbar = 0.0, ybar = 0.0;
    for (int j = 0; j < 25; ++j) tbar += p.t[j] / n, ybar += p.y[j] / n;
    double sxx = 0.0, sxy = 0.0;
    for (int j = 0; j < 25; ++j)
        sxx += (p.t[j] - tbar) * (p.t[j] - tbar), sxy += (p.t[j] - tbar) * (p.y[j] - ybar);
    const double b = sxy / sxx, a = ybar - b * tbar, s2 = 0.03 * 0.03;
    const est::Iteration<2>& last = e.final_iteration();
    EXPECT_NEAR(last.x(0), a, tol::closed_form);
    EXPECT_NEAR(last.x(1), b, tol::closed_form);
    EXPECT_REL_NEAR(last.covariance(0, 0), s2 * (1.0 / n + tbar * tbar / sxx), tol::closed_form);
    EXPECT_REL_NEAR(last.covariance(1, 1), s2 / sxx, tol::closed_form);
    EXPECT_REL_NEAR(last.covariance(0, 1), -s2 * tbar / sxx, tol::closed_form);
    // A linear model: one iteration lands on the solution, the next corrects by rounding only.
    EXPECT_LT(e.iterations[2].correction.norm(), tol::closed_form);
    EXPECT_TRUE(e.converged);
    // S is the sum of squared weighted residuals at the solution.
    double cost = 0.0;
    for (int j = 0; j < 25; ++j) cost += std::pow(p.y[j] - a - b * p.t[j], 2) / s2;
    EXPECT_REL_NEAR(last.statistics.cost, cost, tol::closed_form);
    EXPECT_EQ(last.statistics.used, 25);
}

TEST(BayesEstimator, APrioriIsAnchoredAtX0) {
    // With B0 on both parameters: x = (X'WX + B0^-1)^-1 (X'Wy + B0^-1 x0), whatever x the
    // iterations pass through; the closed form here by a QR factorisation of the stacked system.
    const Points p = line_points(8, 2);
    const Line model(p.t, p.y);
    est::Matrix<2> b0;
    b0 << 0.04, 0.005, 0.005, 0.01;
    const est::Vector<2> x0(1.8, 0.6);
    const auto prior = est::Prior<2>::from_covariance(x0, b0);
    const est::Estimate<2> e = est::BayesEstimator<2>(settings(0.03, 4)).run(model, prior);
    ASSERT_TRUE(e.ok());
    // Stack W^1/2 X over L' (L L' = B0^-1) and solve in the least-squares sense.
    const Eigen::LLT<est::Matrix<2>> root(b0.inverse());
    Eigen::MatrixXd design(10, 2);
    Eigen::VectorXd target(10);
    for (int j = 0; j < 8; ++j) {
        design.row(j) << 1.0 / 0.03, p.t[static_cast<std::size_t>(j)] / 0.03;
        target(j) = p.y[static_cast<std::size_t>(j)] / 0.03;
    }
    const est::Matrix<2> lt = root.matrixU();
    const est::Vector<2> lt_x0 = lt * x0;
    for (int i = 0; i < 2; ++i) {
        design(8 + i, 0) = lt(i, 0);
        design(8 + i, 1) = lt(i, 1);
        target(8 + i) = lt_x0(i);
    }
    const Eigen::VectorXd x = design.colPivHouseholderQr().solve(target);
    EXPECT_NEAR(e.final_iteration().x(0), x(0), tol::closed_form);
    EXPECT_NEAR(e.final_iteration().x(1), x(1), tol::closed_form);
    EXPECT_EQ(prior.informed(), 2);
}

TEST(BayesEstimator, AStateOfAnySize) {
    // A cubic (four parameters, N = Eigen::Dynamic) against the least-squares solution of its
    // Vandermonde system by QR.
    std::vector<double> t, y;
    for (int j = 0; j < 30; ++j) {
        t.push_back(-1.0 + j / 15.0);
        y.push_back(1.0 - 2.0 * t.back() + 0.5 * t.back() * t.back() + 0.25 * std::pow(t.back(), 3) +
                    0.01 * std::sin(7.0 * j));
    }
    const Polynomial model(3, t, y);
    const auto prior =
        est::Prior<Eigen::Dynamic>::from_covariance(Eigen::VectorXd::Zero(4), Eigen::MatrixXd::Zero(4, 4));
    const est::Estimate<Eigen::Dynamic> e =
        est::BayesEstimator<Eigen::Dynamic>(settings(0.01, 2)).run(model, prior);
    ASSERT_TRUE(e.ok()) << *e.failure;
    Eigen::MatrixXd v(30, 4);
    for (int j = 0; j < 30; ++j) {
        for (int i = 0; i < 4; ++i) v(j, i) = std::pow(t[static_cast<std::size_t>(j)], i);
    }
    const Eigen::VectorXd c = v.colPivHouseholderQr().solve(Eigen::Map<const Eigen::VectorXd>(y.data(), 30));
    EXPECT_LE((e.final_iteration().x - c).norm(), tol::closed_form);
    EXPECT_EQ(e.parameters.size(), 4U);
    EXPECT_EQ(e.parameters[3].name, "c3");
}

TEST(BayesEstimator, NoSolutionFromTooFewOrInseparableMeasurements) {
    // One point for two parameters; points all at one t (a and b not separable); the messages
    // name the model's measurements and parameters.
    const Line one({1.0}, {2.5});
    const est::Estimate<2> few = est::BayesEstimator<2>(settings()).run(one, no_prior());
    ASSERT_FALSE(few.ok());
    EXPECT_EQ(few.failure_kind, est::FailureKind::too_few_marks);
    EXPECT_NE(few.failure->find(
                  "only 1 point used (of 1: 0 rejected by the model, 0 with K = 0, 0 edited), fewer than "
                  "the 2 parameters solved for (a, b)"),
              std::string::npos)
        << *few.failure;
    const Line same_t({1.0, 1.0, 1.0}, {2.4, 2.5, 2.6});
    const est::Estimate<2> singular = est::BayesEstimator<2>(settings()).run(same_t, no_prior());
    ASSERT_FALSE(singular.ok());
    EXPECT_EQ(singular.failure_kind, est::FailureKind::singular);
    EXPECT_NE(singular.failure->find("a and b are not separable from these points; give a priori sigmas"),
              std::string::npos)
        << *singular.failure;
    // An a priori on the slope separates them.
    est::Matrix<2> b0 = est::Matrix<2>::Zero();
    b0(1, 1) = 0.01;
    EXPECT_TRUE(est::BayesEstimator<2>(settings())
                    .run(same_t, est::Prior<2>::from_covariance(est::Vector<2>(0, 0.5), b0))
                    .ok());
}

TEST(BayesEstimator, AMeasurementTheModelCannotEvaluateIsLeftOut) {
    const Points p = line_points(12, 3);
    Line model(p.t, p.y);
    model.bad = {4};
    const est::Estimate<2> e = est::BayesEstimator<2>(settings()).run(model, no_prior());
    ASSERT_TRUE(e.ok());
    const auto& r = e.final_iteration().residuals[4];
    EXPECT_FALSE(r.evaluated());
    EXPECT_FALSE(r.used);
    EXPECT_EQ(r.rejection, "point 4 cannot be evaluated");
    EXPECT_EQ(e.final_iteration().statistics.used, 11);
}

TEST(BayesEstimator, EditingTakesOutABlunderAndLeaveOneOutIsTheDropInCost) {
    // A 1 m blunder among 3 cm points is edited, and the solution is the one without it; for a
    // linear model t_j^2 is exactly the drop in S when point j is left out.
    Points p = line_points(20, 4);
    p.y[7] += 1.0;
    auto edit = settings();
    edit.editing.enabled = true;
    const Line model(p.t, p.y);
    const est::Estimate<2> edited = est::BayesEstimator<2>(edit).run(model, no_prior());
    ASSERT_TRUE(edited.ok());
    EXPECT_TRUE(edited.final_iteration().residuals[7].edited());
    Points without = p;
    without.t.erase(without.t.begin() + 7);
    without.y.erase(without.y.begin() + 7);
    const Line clean(without.t, without.y);
    const est::Estimate<2> reference = est::BayesEstimator<2>(settings()).run(clean, no_prior());
    EXPECT_LE((edited.final_iteration().x - reference.final_iteration().x).norm(), tol::closed_form);

    const Points q = line_points(10, 5);
    const est::Estimate<2> full = est::BayesEstimator<2>(settings()).run(Line(q.t, q.y), no_prior());
    const auto t = est::leave_one_out_residuals(full.final_iteration().residuals, full.prior);
    for (std::size_t j = 0; j < 10; ++j) {
        std::vector<double> k(10, 1.0);
        k[j] = 0.0;
        const est::Estimate<2> left = est::BayesEstimator<2>(settings()).run(Line(q.t, q.y, k), no_prior());
        ASSERT_TRUE(t[j]);
        EXPECT_NEAR(*t[j] * *t[j],
                    full.final_iteration().statistics.cost - left.final_iteration().statistics.cost,
                    tol::closed_form * full.final_iteration().statistics.cost)
            << j;
    }
}

TEST(BayesEstimator, PriorChecksItsCovariance) {
    est::Matrix<2> asymmetric;
    asymmetric << 1.0, 0.1, 0.2, 1.0;
    EXPECT_THROW((void)est::Prior<2>::from_covariance(est::Vector<2>::Zero(), asymmetric), sh::Error);
    est::Matrix<2> negative = est::Matrix<2>::Zero();
    negative(0, 0) = -1.0;
    EXPECT_THROW((void)est::Prior<2>::from_covariance(est::Vector<2>::Zero(), negative), sh::Error);
    est::Matrix<2> half;  // a covariance with a component that has no information
    half << 1.0, 0.1, 0.1, 0.0;
    EXPECT_THROW((void)est::Prior<2>::from_covariance(est::Vector<2>::Zero(), half), sh::Error);
    est::Matrix<2> one = est::Matrix<2>::Zero();
    one(0, 0) = 4.0;
    const auto p = est::Prior<2>::from_covariance(est::Vector<2>::Zero(), one);
    EXPECT_DOUBLE_EQ(p.information(0, 0), 0.25);
    EXPECT_DOUBLE_EQ(p.information(1, 1), 0.0);
    EXPECT_EQ(p.informed(), 1);
}

TEST(BayesEstimator, EditingJudgesResidualsWithTheConsideredScatter) {
    // Points of y = 2 + 0.5 t + c t^2 + noise, fitted with a line: c (sigma 0.002, drawn at 2
    // sigma) is considered, not estimated. Its curvature leaves residuals far beyond the 3 cm of
    // noise, which editing against the noise alone takes for blunders; against the residuals'
    // predicted scatter, G_j P_c G_j' + sigma^2 / K with G = C - A S, it edits none.
    Points p = line_points(30, 8);
    const double c_true = 0.004;
    std::vector<Eigen::RowVectorXd> c_partials;
    for (std::size_t j = 0; j < p.t.size(); ++j) {
        p.y[j] += c_true * p.t[j] * p.t[j];
        c_partials.push_back(Eigen::RowVectorXd::Constant(1, p.t[j] * p.t[j]));
    }
    const Eigen::MatrixXd c_covariance = Eigen::MatrixXd::Constant(1, 1, 0.002 * 0.002);
    const Line model(p.t, p.y);
    auto edit = settings();
    edit.editing.enabled = true;
    const est::Estimate<2> noise_only = est::BayesEstimator<2>(edit).run(model, no_prior());
    ASSERT_TRUE(noise_only.ok());
    int edited = 0;
    for (const auto& r : noise_only.final_iteration().residuals) edited += r.edited() ? 1 : 0;
    EXPECT_GT(edited, 0);  // the test can fail: without the considered part, good points go

    edit.editing.considered_partials = c_partials;
    edit.editing.considered_covariance = c_covariance;
    const est::Estimate<2> considered = est::BayesEstimator<2>(edit).run(model, no_prior());
    ASSERT_TRUE(considered.ok());
    for (const auto& r : considered.final_iteration().residuals) EXPECT_FALSE(r.edited()) << r.edit;

    // V_j against the closed form of a linear fit: residuals r = (I - H) (C dc + v) with the hat
    // matrix H = A (A' W A)^-1 A' W, so V = diag((I - H) C P_c C' (I - H)').
    const auto& residuals = considered.final_iteration().residuals;
    const std::vector<double> v =
        est::considered_residual_variances(residuals, considered.prior, c_partials, c_covariance);
    const auto n = static_cast<Eigen::Index>(p.t.size());
    Eigen::MatrixXd a(n, 2), c(n, 1);
    for (Eigen::Index j = 0; j < n; ++j) {
        a.row(j) << 1.0, p.t[static_cast<std::size_t>(j)];
        c(j, 0) = c_partials[static_cast<std::size_t>(j)](0);
    }
    const Eigen::MatrixXd hat = a * (a.transpose() * a).inverse() * a.transpose();  // W = I / sigma^2 cancels
    const Eigen::MatrixXd g = (Eigen::MatrixXd::Identity(n, n) - hat) * c;
    const Eigen::MatrixXd expected = g * c_covariance * g.transpose();
    ASSERT_EQ(v.size(), p.t.size());
    for (Eigen::Index j = 0; j < n; ++j)
        EXPECT_NEAR(v[static_cast<std::size_t>(j)], expected(j, j), tol::closed_form * expected.maxCoeff())
            << j;

    // A 1 m blunder among them is still edited.
    Points q = p;
    q.y[11] += 1.0;
    const est::Estimate<2> blunder = est::BayesEstimator<2>(edit).run(Line(q.t, q.y), no_prior());
    ASSERT_TRUE(blunder.ok());
    for (std::size_t j = 0; j < q.t.size(); ++j)
        EXPECT_EQ(blunder.final_iteration().residuals[j].edited(), j == 11) << j;
}
