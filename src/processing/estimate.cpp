// The star-horizon estimate of a batch (estimate.hpp): the generic estimator over the
// star-horizon model, its result in named terms.

#include "starhorizon/processing/estimate.hpp"

#include <cmath>

namespace starhorizon {

namespace {

// A correlated a priori is singular when both sigmas are set and |rho| -> 1; this keeps the
// inverse well defined.
void validate(const Apriori& a) {
    const auto finite = [](double v) { return std::isfinite(v); };
    if (!(finite(a.h_km) && finite(a.bias_mrad) && finite(a.sigma_h_km) && finite(a.sigma_bias_mrad) &&
          finite(a.rho))) {
        throw Error(ErrorCode::non_finite_input, "a priori values must be finite");
    }
    if (a.sigma_h_km < 0.0 || a.sigma_bias_mrad < 0.0) {
        throw Error(ErrorCode::invalid_argument, "a priori sigmas must be >= 0");
    }
    if (!(std::fabs(a.rho) < 1.0))
        throw Error(ErrorCode::invalid_argument, "a priori correlation must satisfy |rho| < 1");
    if ((a.sigma_h_km == 0.0 || a.sigma_bias_mrad == 0.0) && a.rho != 0.0) {
        throw Error(ErrorCode::invalid_argument,
                    "a priori correlation must be 0 when a sigma is 0 (no a priori information)");
    }
}

estimation::EstimatorSettings generic_settings(const EstimatorSettings& s) {
    estimation::EstimatorSettings g;
    g.iterations = s.iterations;
    g.sigma = s.trunnion_sigma_mrad;
    g.tolerances = {s.tolerance_h_km, s.tolerance_bias_mrad};
    g.editing = s.editing;
    g.evaluate_final_residuals = s.evaluate_final_residuals;
    return g;
}

IterationRecord named(estimation::Iteration<2>&& it) {
    IterationRecord rec;
    rec.iteration = it.iteration;
    rec.solution = make_solution(it.x(0), it.x(1), it.covariance);
    rec.correction_h_km = it.correction(0);
    rec.correction_bias_mrad = it.correction(1);
    rec.statistics = it.statistics;
    rec.observations = std::move(it.residuals);
    rec.state = it.x;
    rec.state_correction = it.correction;
    rec.state_covariance = it.covariance;
    return rec;
}

}  // namespace

Solution make_solution(double h_km, double bias_mrad, const Eigen::Matrix2d& covariance) {
    Solution s;
    s.h_km = h_km;
    s.bias_mrad = bias_mrad;
    s.covariance = covariance;
    s.sigma_h_km = std::sqrt(std::fmax(covariance(0, 0), 0.0));
    s.sigma_bias_mrad = std::sqrt(std::fmax(covariance(1, 1), 0.0));
    s.rho = s.sigma_h_km > 0.0 && s.sigma_bias_mrad > 0.0
                ? covariance(0, 1) / (s.sigma_h_km * s.sigma_bias_mrad)
                : 0.0;
    return s;
}

Eigen::Matrix2d apriori_covariance(const Apriori& a) {
    validate(a);
    Eigen::Matrix2d b;
    b << a.sigma_h_km * a.sigma_h_km, a.rho * a.sigma_h_km * a.sigma_bias_mrad,
        a.rho * a.sigma_h_km * a.sigma_bias_mrad, a.sigma_bias_mrad * a.sigma_bias_mrad;
    return b;
}

estimation::Prior<2> prior_of(const Apriori& a) {
    return estimation::Prior<2>::from_covariance(Eigen::Vector2d(a.h_km, a.bias_mrad), apriori_covariance(a));
}

Eigen::Matrix2d apriori_information(const Apriori& a) {
    return prior_of(a).information;
}

StarHorizonEstimator::StarHorizonEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                                           const EstimatorSettings& settings)
    : model_(reference, std::move(marks), settings.method, settings.newton),
      settings_(settings),
      estimator_(model_, generic_settings(settings)) {}

std::vector<ObservationResult> StarHorizonEstimator::evaluate(double h_km, double bias_mrad) const {
    return estimator_.evaluate(Eigen::Vector2d(h_km, bias_mrad));
}

EstimateResult StarHorizonEstimator::run(const Apriori& apriori) const {
    EstimateResult result;
    result.method = settings_.method;
    result.apriori = apriori;
    result.prior = prior_of(apriori);  // validates
    result.parameters = model_.parameters();
    estimation::Estimate<2> e = estimator_.run(result.prior);
    result.converged = e.converged;
    result.failure = std::move(e.failure);
    result.failure_kind = e.failure_kind;
    result.editing = std::move(e.editing);
    for (estimation::Iteration<2>& it : e.iterations) result.iterations.push_back(named(std::move(it)));
    // The horizon points of the final table (the report's and the JSON's Rs).
    const IterationRecord& last = result.final_iteration();
    if (!last.observations.empty()) {
        result.horizon_points_km.assign(last.observations.size(), Eigen::Vector3d::Zero());
        const Eigen::Vector2d x(last.solution.h_km, last.solution.bias_mrad);
        for (std::size_t j = 0; j < last.observations.size(); ++j) {
            if (last.observations[j].evaluated())
                result.horizon_points_km[j] = model_.observation(x, j).r_horizon_km;
        }
    }
    return result;
}

ConsiderAnalysis consider_covariance(const EstimateResult& estimate,
                                     const std::vector<Eigen::Matrix<double, 1, 6>>& dm_dx0,
                                     const Eigen::Matrix<double, 6, 6>& vector_covariance,
                                     const std::optional<Eigen::Matrix<double, 2, 6>>& apriori_cross) {
    const IterationRecord& last = estimate.final_iteration();
    // The estimator's own normal equations at the final iterate (estimation::consider_covariance).
    const std::vector<Eigen::RowVectorXd> rows(dm_dx0.begin(), dm_dx0.end());
    const estimation::Consider<2> c =
        estimation::consider_covariance(last.observations, estimate.prior, rows, vector_covariance,
                                        apriori_cross ? Eigen::MatrixXd(*apriori_cross) : Eigen::MatrixXd());
    ConsiderAnalysis out;
    out.sensitivity = c.sensitivity;
    out.vector_covariance = vector_covariance;
    const Solution& s = last.solution;
    out.noise_only = make_solution(s.h_km, s.bias_mrad, c.noise_only);
    out.with_vector = make_solution(s.h_km, s.bias_mrad, c.with_considered);
    return out;
}

}  // namespace starhorizon
