#pragma once
/// @file monte_carlo.hpp
/// Beyond the 1970 processor: how good an answer is. N simulated decks of a scenario, each
/// estimated: the errors' mean and scatter against the estimator's own covariance, the NEES with
/// its chi-square bounds, the share of runs inside the sigma ellipses.

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon {

struct MonteCarloSettings {
    int runs = 1000;
    int threads = 0;         ///< 0: the machine's hardware threads
    std::uint64_t seed = 1;  ///< the same seed gives the same result whatever the thread count
    /// Model-error injection: the estimator uses this reference ellipsoid instead of the batch's
    /// (the truth keeps the batch's), to see an inconsistency detected.
    std::optional<geometry::Ellipsoid> estimator_reference;
    /// Called from the calling thread about twice a second with (runs done, runs in all).
    std::function<void(int, int)> progress;
};

/// The statistics of one batch and method over the runs. Errors are estimate - truth, (h km,
/// bT mrad). NEES = e' P^-1 e with P the estimator's covariance (or the consider covariance when
/// the vector is dispersed); its mean over N runs is chi-square(2N)/N when the estimator is
/// consistent.
struct MonteCarloSolution {
    std::string batch;
    Method method = Method::trunnion;
    int runs = 0;
    int failed = 0;  ///< runs whose estimate failed (singular normal matrix), left out
    double mean_error_h_km = 0.0;
    double mean_error_bias_mrad = 0.0;
    double standard_error_h_km = 0.0;       ///< of the mean error of h
    double standard_error_bias_mrad = 0.0;  ///< of the mean error of bT
    Eigen::Matrix2d sample_covariance = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d formal_covariance = Eigen::Matrix2d::Zero();  ///< mean of the estimator's P
    /// With a dispersed vector: the consider covariance at the nominal trajectory.
    std::optional<Eigen::Matrix2d> consider_covariance;
    double nees_mean = 0.0;
    double nees_lower = 0.0, nees_upper = 0.0;  ///< 95 % bounds of the NEES mean
    /// Shares of the runs inside the 1-, 2- and 3-sigma ellipses of P (NEES <= 1, 4, 9).
    struct EllipseShares {
        double one_sigma = 0.0;
        double two_sigma = 0.0;
        double three_sigma = 0.0;
    };
    EllipseShares inside;    ///< found
    EllipseShares expected;  ///< 1 - exp(-k^2/2): 0.393, 0.865, 0.989 (a consistent estimator)
    /// NEES mean inside its bounds and both mean errors under 3 standard errors.
    [[nodiscard]] bool consistent() const;
};

struct MonteCarloResult {
    std::string scenario;
    int runs = 0;
    int threads = 0;
    std::uint64_t seed = 0;
    bool vector_dispersed = false;
    std::string truth_dispersion;               ///< how the truth was drawn, for the report
    std::vector<MonteCarloSolution> solutions;  ///< batch order, method 1 first
};

/// N simulated decks of a scenario, each estimated. Every run draws fresh noise and, as the
/// scenario's "dispersions" say, a fresh truth (h, bT) and CSM vector; the estimator always
/// assumes the nominal vector. Runs are independent streams (seed, run number), so the result is
/// the same whatever the thread count.
/// @throws Error(bad_input) for a scenario that cannot be simulated; Error(invalid_argument) for
///     runs < 2.
MonteCarloResult monte_carlo(const Scenario& scenario, const MonteCarloSettings& settings,
                             const astro::StarCatalog& catalog, const ProcessOptions& options = {});

}  // namespace starhorizon
