// Another measurement model under starhorizon's estimator: a straight line y = a + b t fitted to
// noisy points, with an a priori on the slope. The estimator knows nothing of star-horizon
// sightings: the model names its parameters and gives each point's residual and partials, the
// estimator does the rest (normal equations, covariance, statistics, editing). For a linear
// model one iteration reaches the closed-form weighted least-squares solution, which this
// program prints beside it (and returns non-zero when they differ).
//
// Build: with the project (build/bin/line_fit), or against an installed starhorizon:
//   find_package(starhorizon REQUIRED)   target_link_libraries(line_fit PRIVATE starhorizon::starhorizon)
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include <starhorizon/estimation/bayes_estimator.hpp>

namespace est = starhorizon::estimation;

// y = a + b t: two parameters, one measurement a point.
class LineModel final : public est::MeasurementModel<2> {
public:
    LineModel(std::vector<double> t, std::vector<double> y) : t_(std::move(t)), y_(std::move(y)) {}
    [[nodiscard]] std::vector<est::Parameter> parameters() const override {
        return {{"intercept", "a", "m"}, {"slope", "b", "m/s"}};
    }
    [[nodiscard]] std::size_t size() const override { return t_.size(); }
    [[nodiscard]] double weight_scale(std::size_t) const override { return 1.0; }
    [[nodiscard]] std::string measurement_name() const override { return "point"; }
    [[nodiscard]] std::string measurement_unit() const override { return "m"; }
    void evaluate(const est::Vector<2>& x, std::size_t j, est::Evaluation<2>& out) const override {
        out.computed = x(0) + x(1) * t_[j];
        out.residual = y_[j] - out.computed;
        out.partials << 1.0, t_[j];
    }

private:
    std::vector<double> t_, y_;
};

int main() try {
    // Ten points of y = 2 + 0.5 t with a fixed "noise" of a few centimetres.
    const std::vector<double> t = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    const std::vector<double> noise = {0.03, -0.02, 0.01, 0.04, -0.05, 0.02, -0.01, 0.00, 0.03, -0.04};
    std::vector<double> y;
    y.reserve(t.size());
    for (std::size_t j = 0; j < t.size(); ++j) y.push_back(2.0 + 0.5 * t[j] + noise[j]);
    const LineModel model(t, y);

    est::EstimatorSettings settings;
    settings.iterations = 2;
    settings.sigma = 0.03;  // m
    // No a priori on the intercept; the slope 0.45 +- 0.1 m/s.
    est::Matrix<2> b0 = est::Matrix<2>::Zero();
    b0(1, 1) = 0.1 * 0.1;
    const auto prior = est::Prior<2>::from_covariance(est::Vector<2>(0.0, 0.45), b0);
    const est::BayesEstimator<2> estimator(settings);
    const est::Estimate<2> e = estimator.run(model, prior);
    if (!e.ok()) {
        std::printf("no solution: %s\n", e.failure->c_str());
        return 1;
    }
    const est::Iteration<2>& last = e.final_iteration();

    // The closed form: x = (X'WX + B0^-1)^-1 (X'Wy + B0^-1 x0), P = (X'WX + B0^-1)^-1.
    est::Matrix<2> normal = prior.information;
    est::Vector<2> rhs = prior.information * prior.x0;
    for (std::size_t j = 0; j < t.size(); ++j) {
        const est::Vector<2> a(1.0, t[j]);
        normal += a * a.transpose() / (settings.sigma * settings.sigma);
        rhs += a * y[j] / (settings.sigma * settings.sigma);
    }
    const est::Matrix<2> p = normal.inverse();
    const est::Vector<2> x = p * rhs;

    std::printf("estimator:   a = %.9f +- %.9f m, b = %.9f +- %.9f m/s, S = %.4f for %d points, %s\n",
                last.x(0), std::sqrt(last.covariance(0, 0)), last.x(1), std::sqrt(last.covariance(1, 1)),
                last.statistics.cost, last.statistics.used, e.converged ? "converged" : "not converged");
    std::printf("closed form: a = %.9f +- %.9f m, b = %.9f +- %.9f m/s\n", x(0), std::sqrt(p(0, 0)), x(1),
                std::sqrt(p(1, 1)));
    const double difference = (last.x - x).norm() + (last.covariance - p).norm();
    std::printf("difference:  %.3g\n", difference);
    return difference < 1e-12 ? 0 : 1;
} catch (const std::exception& e) {
    std::fprintf(stderr, "line_fit: %s\n", e.what());
    return 2;
}
