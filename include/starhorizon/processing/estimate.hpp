#pragma once
/// @file estimate.hpp
/// The star-horizon estimate of a batch (docs/model.md §6): the generic iterative Bayes estimator
/// (estimation/bayes_estimator.hpp) over the star-horizon model (estimation/star_horizon_model.hpp),
/// and its result in the processor's named terms: x = [h (km), bT (mrad)], the a priori as the
/// APRIORI card gives it (sigmas and a correlation), every iteration's solution with its sigmas
/// and rho, the residual tables, the horizon points of the final table, and the consider
/// covariance of an uncertain CSM vector.
///
/// Units: h km, bT mrad, residuals mrad, dm/dh mrad/km, w 1/mrad^2; S dimensionless.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/estimation/star_horizon_model.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"

namespace starhorizon {

using estimation::EditingRule;
using estimation::EditPass;
using estimation::EditTest;
using estimation::FailureKind;
using estimation::ResidualStatistics;
/// One mark at an iterate: residual (mrad), partials [dm/dh (mrad/km), 1], weight (1/mrad^2).
using ObservationResult = estimation::Residual<2>;

/// A priori estimate and its covariance as the APRIORI card gives them (docs/model.md §6).
struct Apriori {
    double h_km = 0.0;
    double bias_mrad = 0.0;
    double sigma_h_km = 0.0;       ///< 0: no a priori information on h
    double sigma_bias_mrad = 0.0;  ///< 0: no a priori information on bT
    double rho = 0.0;              ///< |rho| < 1; must be 0 when a sigma is 0
};

struct EstimatorSettings {
    Method method = Method::trunnion;
    int iterations = 5;                 ///< estimator iterations, >= 1
    double trunnion_sigma_mrad = 0.05;  ///< SC > 0
    /// "Converged" when the last correction is below both of these.
    double tolerance_h_km = 1e-6;
    double tolerance_bias_mrad = 1e-6;
    /// With the vector solved for (navigation.hpp): 1 mm and 1 um/s.
    double tolerance_position_km = 1e-6;
    double tolerance_velocity_km_s = 1e-9;
    EditingRule editing;
    /// Evaluate the residuals at the last iterate (the final table and its statistics). A Monte
    /// Carlo that needs only x and P turns it off; editing needs it and keeps it on.
    bool evaluate_final_residuals = true;
    geometry::NewtonSettings newton;
};

/// A state and its covariance, with the figures the report prints.
struct Solution {
    double h_km = 0.0;
    double bias_mrad = 0.0;
    /// Covariance of (h, bT): [[km^2, km mrad], [km mrad, mrad^2]]. For the a priori block it is
    /// B0 (zero where a sigma is zero, i.e. no information).
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    double sigma_h_km = 0.0;
    double sigma_bias_mrad = 0.0;
    double rho = 0.0;
};

/// One block of the report: iteration 0 is the a priori (x0, B0, prefit residuals at x0);
/// iteration i >= 1 is x_i, P_i and the residuals at x_i.
struct IterationRecord {
    int iteration = 0;
    Solution solution;
    double correction_h_km = 0.0;  ///< dx_i (0 for iteration 0)
    double correction_bias_mrad = 0.0;
    ResidualStatistics statistics;  ///< mu and sigma in mrad
    /// In mark order: kept for the a priori block and the last iteration only.
    std::vector<ObservationResult> observations;
    /// The solved parameters (EstimateResult::parameters' order and units): their values, the
    /// correction dx_i and the covariance (for the default h, bT the same as `solution`).
    Eigen::VectorXd state;
    Eigen::VectorXd state_correction;
    Eigen::MatrixXd state_covariance;
};

/// With the CSM vector solved for (SOLVE ... VECTOR): the vector at its epoch, relative to its
/// central body, BRCS (km, km/s), before and after, with the covariances (km^2, km^2/s, km^2/s^2).
struct VectorSolution {
    double epoch_tt_s = 0.0;
    astro::Body central_body = astro::Body::earth;
    int offset = 2;  ///< where x sits in the state (the vector's six follow in order)
    astro::StateVector apriori;
    Eigen::Matrix<double, 6, 6> apriori_covariance = Eigen::Matrix<double, 6, 6>::Zero();
    astro::StateVector solved;  ///< at the final iterate
    Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
    /// The final covariance of the full state (h, bT, X0), zero rows and columns where a parameter
    /// is held, symmetric: what APRIORI PREVIOUS carries into the next batch, cross terms and all.
    Eigen::Matrix<double, 8, 8> joint_covariance = Eigen::Matrix<double, 8, 8>::Zero();
};

/// The consider covariance of (h, bT) for an uncertain CSM vector (the estimator itself takes
/// the trajectory as known; docs/model.md §6). With C_j = dm_j/dX0 (X0 the vector at its epoch,
/// BRCS, km and km/s):
///     S = P sum_j A_j' w_j C_j        (2 x 6: the solution's sensitivity to X0)
///     P_consider = P + S P_X S'
struct ConsiderAnalysis {
    Solution noise_only;   ///< P: the sightings' noise only
    Solution with_vector;  ///< P + S P_X S'
    Eigen::Matrix<double, 2, 6> sensitivity =
        Eigen::Matrix<double, 2, 6>::Zero();  ///< S: km/km, km/(km/s); mrad/...
    Eigen::Matrix<double, 6, 6> vector_covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< P_X
};

/// The estimate of one method over one batch.
struct EstimateResult {
    Method method = Method::trunnion;
    /// The solved parameters, in the state's order: h and bT by default (SOLVE card).
    std::vector<estimation::Parameter> parameters;
    Apriori apriori;
    estimation::Prior<2> prior;               ///< x0, B0 and B0^-1 as the estimator took them
    std::vector<IterationRecord> iterations;  ///< [0] a priori, then one a completed iteration
    bool converged = false;                   ///< the last correction was below tolerance
    /// Set when the estimate could not go on (e.g. a singular normal matrix: "h and bT are not
    /// separable from these marks; give a priori sigmas"); the iterations done are kept.
    std::optional<std::string> failure;
    FailureKind failure_kind = FailureKind::none;
    /// Residual editing, when enabled: the passes made; the iterations above are the last pass's.
    std::vector<EditPass> editing;
    /// Rs at the final iterate, a mark (body-fixed, km; zero for a mark not evaluated), when the
    /// final residuals were evaluated.
    std::vector<Eigen::Vector3d> horizon_points_km;
    /// With a CSM vector covariance (VECSIGMA/VECCOV): the consider covariance at the solution.
    std::optional<ConsiderAnalysis> consider;
    /// With the vector solved for: the vector before and after.
    std::optional<VectorSolution> vector;
    /// For a state other than (h, bT): the final iterate's leave-one-out residuals over the
    /// solved parameters (estimation::leave_one_out_residuals), which the verdict reads.
    std::optional<std::vector<std::optional<double>>> leave_one_out;
    /// For a state other than (h, bT): the solved parameters with a priori information.
    std::optional<int> prior_informed;
    /// Whether h (bT) was solved for; a parameter not solved for has zero variance.
    [[nodiscard]] bool solves_h() const { return has_parameter("h"); }
    [[nodiscard]] bool solves_bias() const { return has_parameter("bias"); }
    [[nodiscard]] bool has_parameter(const std::string& name) const {
        for (const auto& p : parameters) {
            if (p.name == name) return true;
        }
        return false;
    }
    [[nodiscard]] const IterationRecord& final_iteration() const { return iterations.back(); }
    [[nodiscard]] bool ok() const { return !failure.has_value(); }
};

/// dm/dh of a mark (mrad/km): its first partial.
inline double dm_dh_mrad_per_km(const ObservationResult& o) {
    return o.partials(0);
}

/// The effective height of a mark at an iterate, H_j = h + dm_j / (dm_j/dh) (docs/model.md §8).
inline double effective_height_km(const IterationRecord& at, const ObservationResult& o) {
    return at.solution.h_km + o.residual / o.partials(0);
}

/// B0 from the a priori sigmas and correlation (km, mrad), and the estimator's a priori.
/// @throws Error(invalid_argument) for an invalid a priori (negative sigma, |rho| >= 1, rho != 0
///     with a zero sigma, non-finite values).
Eigen::Matrix2d apriori_covariance(const Apriori& apriori);
/// B0^-1 with "0 sigma = no information" (zero rows and columns).
Eigen::Matrix2d apriori_information(const Apriori& apriori);
estimation::Prior<2> prior_of(const Apriori& apriori);

/// The named solution of a state and its covariance.
Solution make_solution(double h_km, double bias_mrad, const Eigen::Matrix2d& covariance);

/// The star-horizon estimate of a batch: the star-horizon model of its marks under the generic
/// estimator, the result in named terms.
class StarHorizonEstimator {
public:
    /// @param[in] reference  the horizon body's reference ellipsoid (a0, b0, c0)
    /// @param[in] marks  the batch's marks, body-fixed geometry
    /// @param[in] settings  method, iterations, SC, tolerances, editing
    /// @throws Error(invalid_argument) for SC <= 0, iterations < 1, a negative or non-finite K,
    ///     or method 2 with a mark lacking its landmark line of sight.
    StarHorizonEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                         const EstimatorSettings& settings);

    /// The estimate from an a priori (estimation::BayesEstimator::run); the final table's
    /// horizon points with it.
    [[nodiscard]] EstimateResult run(const Apriori& apriori) const;

    /// The residuals and partials at a state (h, bT) without estimating (e.g. for plans).
    [[nodiscard]] std::vector<ObservationResult> evaluate(double h_km, double bias_mrad) const;

    /// Method 1's observations at one h computed once for many estimates over the same sightings
    /// (estimation::StarHorizonModel::share_observations).
    void share_observations(std::shared_ptr<const estimation::ObservationsAtAltitude> shared) {
        model_.share_observations(std::move(shared));
    }

    [[nodiscard]] const estimation::StarHorizonModel& model() const { return model_; }
    [[nodiscard]] const std::vector<MarkInput>& marks() const { return model_.marks(); }
    [[nodiscard]] const EstimatorSettings& settings() const { return settings_; }

private:
    estimation::StarHorizonModel model_;
    EstimatorSettings settings_;
    estimation::BayesEstimator<2> estimator_;
};

/// The consider covariance of an estimate. @param[in] dm_dx0  C_j for every mark (mrad per km
/// and per km/s), in mark order; @param[in] vector_covariance  P_X (km^2, km^2/s, km^2/s^2);
/// @param[in] apriori_cross  E[(x0 - x)(X0_used - X0)'] when the a priori (h, bT) and the vector
/// are one earlier estimate (APRIORI PREVIOUS after SOLVE ... VECTOR: its joint covariance's
/// block), else none (estimation::consider_covariance).
ConsiderAnalysis consider_covariance(
    const EstimateResult& estimate, const std::vector<Eigen::Matrix<double, 1, 6>>& dm_dx0,
    const Eigen::Matrix<double, 6, 6>& vector_covariance,
    const std::optional<Eigen::Matrix<double, 2, 6>>& apriori_cross = std::nullopt);

}  // namespace starhorizon
