// The star-horizon estimate of (h, bT) from marks of known geometry (estimate.hpp).

#include "starhorizon/processing/estimate.hpp"

#include <cmath>

#include "starhorizon/constants.hpp"

namespace starhorizon::processing {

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

}  // namespace

Eigen::Matrix2d apriori_covariance(const Apriori& a) {
    validate(a);
    Eigen::Matrix2d b;
    b << a.sigma_h_km * a.sigma_h_km, a.rho * a.sigma_h_km * a.sigma_bias_mrad,
        a.rho * a.sigma_h_km * a.sigma_bias_mrad, a.sigma_bias_mrad * a.sigma_bias_mrad;
    return b;
}

Eigen::Matrix2d apriori_information(const Apriori& a) {
    return estimation::Prior<2>::from_covariance(Eigen::Vector2d(a.h_km, a.bias_mrad), apriori_covariance(a))
        .information;
}

Apriori apriori_of(const State& s) {
    return {s.h_km(), s.bias_mrad(), s.sigma_h_km(), s.sigma_bias_mrad(), s.rho()};
}

State apriori_state(const Apriori& apriori, const astro::CsmVector& vector,
                    const astro::Matrix6& vector_covariance) {
    State s;
    s.x(index_h) = apriori.h_km;
    s.x(index_bias) = apriori.bias_mrad;
    s.x.segment<6>(index_vector) = astro::stacked(vector.brcs);
    s.covariance.topLeftCorner<2, 2>() = apriori_covariance(apriori);
    s.covariance.bottomRightCorner<6, 6>() = vector_covariance;
    s.covariance_without_marks = s.covariance;
    s.solved[index_h] = s.solved[index_bias] = true;
    s.epoch_tt_s = vector.epoch_tt_s;
    s.central_body = vector.central_body;
    return s;
}

estimation::EstimatorSettings estimator_settings(int iterations, double trunnion_sigma_mrad,
                                                 const std::vector<int>& solved,
                                                 const estimation::EditingRule& editing) {
    estimation::EstimatorSettings s;
    s.iterations = iterations;
    s.sigma = trunnion_sigma_mrad;
    for (const int i : solved) s.tolerances.push_back(convergence_tolerance(i));
    s.editing = editing;
    return s;
}

StarHorizonEstimator::StarHorizonEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                                           Method method, const estimation::EstimatorSettings& settings,
                                           const geometry::NewtonSettings& newton)
    : model_(reference, std::move(marks), method, newton), estimator_(settings) {}

StarHorizonEstimator::StarHorizonEstimator(const geometry::Ellipsoid& reference,
                                           std::shared_ptr<const std::vector<MarkInput>> marks, Method method,
                                           const estimation::EstimatorSettings& settings,
                                           const geometry::NewtonSettings& newton)
    : model_(reference, std::move(marks), method, newton), estimator_(settings) {}

std::vector<estimation::Residual<2>> StarHorizonEstimator::evaluate(double h_km, double bias_mrad) const {
    return estimator_.evaluate(model_, Eigen::Vector2d(h_km, bias_mrad));
}

Solution StarHorizonEstimator::run(const State& apriori) const {
    if (apriori.solved_indices() != std::vector<int>{index_h, index_bias}) {
        throw Error(ErrorCode::invalid_argument, "the star-horizon estimator solves for h and bT alone");
    }
    const auto prior = estimation::Prior<2>::from_covariance(
        Eigen::Vector2d(apriori.h_km(), apriori.bias_mrad()), apriori.horizon_covariance());
    estimation::Estimate<2> e = estimator_.run(model_, prior);
    std::vector<double> tolerances = estimator_.settings().tolerances;
    if (tolerances.empty()) tolerances = {convergence_tolerance(index_h), convergence_tolerance(index_bias)};
    // The final residuals' leave-one-out residuals (the verdict's) and horizon points (the
    // report's and the JSON's Rs), before the table is handed over.
    const std::vector<estimation::Residual<2>>& last = e.iterations.back().residuals;
    std::vector<std::optional<double>> leave_one_out;
    std::vector<double> leverages;
    std::vector<Eigen::Vector3d> points;
    if (!last.empty()) {
        leave_one_out = estimation::leave_one_out_residuals(last, prior);
        leverages = estimation::leverages(last, prior);
        points.assign(last.size(), Eigen::Vector3d::Zero());
        const Eigen::Vector2d x = e.iterations.back().x;
        for (std::size_t j = 0; j < last.size(); ++j) {
            if (last[j].evaluated()) points[j] = model_.observation(x, j).r_horizon_km;
        }
    }
    Solution s = named_solution(
        model_.method(), apriori, std::move(e), tolerances,
        [](const Eigen::Vector2d&, std::size_t, const estimation::Residual<2>& r) { return r.partials(0); });
    s.leave_one_out = std::move(leave_one_out);
    s.leverages = std::move(leverages);
    s.horizon_points_km = std::move(points);
    return s;
}

}  // namespace starhorizon::processing
