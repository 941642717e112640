#pragma once
/// @file estimate.hpp
/// The star-horizon estimate of (h, bT) from marks whose geometry is known (docs/model.md §6):
/// the generic iterative Bayes estimator (estimation/bayes_estimator.hpp) over the star-horizon
/// model (estimation/star_horizon_model.hpp), its result the general Solution (solution.hpp).
/// The a priori in the APRIORI card's terms (sigmas and a correlation) and its B0.
///
/// Units: h km, bT mrad, residuals mrad, dm/dh mrad/km, w 1/mrad^2; S dimensionless.
/// @see share/doc/starhorizon/model.md §6

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/error.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/estimation/star_horizon_model.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::processing {

/// A priori estimate and its covariance as the APRIORI card gives them (docs/model.md §6).
struct Apriori {
    double h_km = 0.0;
    double bias_mrad = 0.0;
    double sigma_h_km = 0.0;       ///< 0: no a priori information on h
    double sigma_bias_mrad = 0.0;  ///< 0: no a priori information on bT
    double rho = 0.0;              ///< |rho| < 1; must be 0 when a sigma is 0
};

/// B0 from the a priori sigmas and correlation (km, mrad).
/// @throws Error(invalid_argument) for an invalid a priori (negative sigma, |rho| >= 1, rho != 0
///     with a zero sigma, non-finite values).
Eigen::Matrix2d apriori_covariance(const Apriori& apriori);

/// B0^-1 with "0 sigma = no information" (zero rows and columns). @throws as apriori_covariance.
Eigen::Matrix2d apriori_information(const Apriori& apriori);

/// The a priori of a state's (h, bT), in the card's terms (its sigmas and rho).
Apriori apriori_of(const State& state);

/// The full state of an a priori (h, bT) and a vector at its epoch: h and bT solved for, B0 in
/// the (h, bT) block, the vector held (with `vector_covariance`, or none).
State apriori_state(const Apriori& apriori, const astro::CsmVector& vector = {},
                    const astro::Matrix6& vector_covariance = astro::Matrix6::Zero());

/// The estimator settings of a batch of marks: iterations, SC (the sigma of a mark of K = 1, mrad),
/// residual editing; each solved parameter's convergence tolerance is convergence_tolerance().
/// @param[in] solved  the solved parameters' full-state indices
estimation::EstimatorSettings estimator_settings(int iterations, double trunnion_sigma_mrad,
                                                 const std::vector<int>& solved,
                                                 const estimation::EditingRule& editing = {});

/// The star-horizon estimate of (h, bT) from a set of marks with known body-fixed geometry: for
/// programs that bring their own sightings, and the processor's estimate of a batch that solves
/// for h and bT alone. It owns its model; copies are independent.
class StarHorizonEstimator {
public:
    /// @param[in] reference  the horizon body's reference ellipsoid (a0, b0, c0)
    /// @param[in] marks  the marks, body-fixed geometry
    /// @param[in] settings  iterations, SC (its sigma), tolerances (h, bT), editing
    /// @throws Error(invalid_argument) for SC <= 0, iterations < 1, a negative or non-finite K,
    ///     or method 2 with a mark lacking its landmark line of sight.
    StarHorizonEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks, Method method,
                         const estimation::EstimatorSettings& settings,
                         const geometry::NewtonSettings& newton = {});
    /// The same over marks shared with other estimators (the methods of one batch).
    StarHorizonEstimator(const geometry::Ellipsoid& reference,
                         std::shared_ptr<const std::vector<MarkInput>> marks, Method method,
                         const estimation::EstimatorSettings& settings,
                         const geometry::NewtonSettings& newton = {});

    /// The estimate from an a priori; the final table's horizon points and leave-one-out
    /// residuals with it. `apriori` gives x0 and B0 in its (h, bT) block (apriori_state); its
    /// vector is carried along, held.
    [[nodiscard]] Solution run(const State& apriori) const;
    [[nodiscard]] Solution run(const Apriori& apriori) const { return run(apriori_state(apriori)); }

    /// The residuals and partials at a state (h, bT) without estimating (e.g. for plans).
    [[nodiscard]] std::vector<estimation::Residual<2>> evaluate(double h_km, double bias_mrad) const;

    /// Method 1's observations at one h computed once for many estimates over the same sightings
    /// (estimation::StarHorizonModel::share_observations).
    void share_observations(std::shared_ptr<const estimation::ObservationsAtAltitude> shared) {
        model_.share_observations(std::move(shared));
    }

    [[nodiscard]] const estimation::StarHorizonModel& model() const { return model_; }
    [[nodiscard]] const estimation::EstimatorSettings& settings() const { return estimator_.settings(); }

private:
    estimation::StarHorizonModel model_;
    estimation::BayesEstimator<2> estimator_;
};

}  // namespace starhorizon::processing
