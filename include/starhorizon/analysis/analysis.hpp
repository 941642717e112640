#pragma once
/// @file analysis.hpp
/// Beyond the 1970 processor: how good an answer is (Monte Carlo consistency), which marks to
/// take (sighting-plan covariance), and what an uncertain CSM vector does (consider covariance,
/// see estimator.hpp; dispersed vectors here).

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon {

// ---------------------------------------------------------------------------------------------
// Monte Carlo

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
    Eigen::Vector2d mean_error = Eigen::Vector2d::Zero();
    Eigen::Vector2d standard_error = Eigen::Vector2d::Zero();  ///< of the mean error
    Eigen::Matrix2d sample_covariance = Eigen::Matrix2d::Zero();
    Eigen::Matrix2d formal_covariance = Eigen::Matrix2d::Zero();  ///< mean of the estimator's P
    /// With a dispersed vector: the consider covariance at the nominal trajectory.
    std::optional<Eigen::Matrix2d> consider_covariance;
    double nees_mean = 0.0;
    double nees_lower = 0.0, nees_upper = 0.0;  ///< 95 % bounds of the NEES mean
    std::array<double, 3> inside{};             ///< fraction with NEES <= 1, 4, 9
    std::array<double, 3> expected{};           ///< 1 - exp(-k^2/2): 0.393, 0.865, 0.989
    /// NEES mean inside its bounds and both mean errors under 3 standard errors.
    [[nodiscard]] bool consistent() const;
};

struct MonteCarloResult {
    std::string scenario;
    int runs = 0;
    int threads = 0;
    std::uint64_t seed = 0;
    bool vector_dispersed = false;
    std::string truth_dispersion;  ///< how the truth was drawn, for the report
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

std::string format_monte_carlo(const MonteCarloResult& result);
std::string monte_carlo_json(const MonteCarloResult& result);

// ---------------------------------------------------------------------------------------------
// Sighting-plan covariance

/// One planned mark's contribution.
struct PlannedMark {
    int card = 0;
    double tt_s = 0.0;
    std::string star;       ///< DSKY code, or the user star's name
    std::string star_name;  ///< the star's name
    geometry::Horizon horizon = geometry::Horizon::near;
    double range_km = 0.0;
    double dm_dh_mrad_per_km = 0.0;
    double weight = 0.0;  ///< K / SC^2
    /// The drop in det P when the mark is added last, as a fraction of det P without it:
    /// 1 - det P / det P_(-j) = w_j a_j' P a_j (the mark's leverage).
    double information_fraction = 0.0;
    std::string rejection;  ///< why the geometry cannot use the mark ("" if it can)
};

struct PlannedSolution {
    std::string batch;
    Method method = Method::trunnion;
    std::optional<Solution> apriori;     ///< none when the batch could not be processed
    std::optional<Solution> planned;     ///< x0 with the a posteriori covariance P
    std::optional<std::string> failure;  ///< e.g. a singular normal matrix
    std::vector<PlannedMark> marks;
};

struct PlanResult {
    std::string source;
    std::vector<PlannedSolution> solutions;
};

/// The a posteriori covariance a deck's marks would give, with no measurement: partials at the a
/// priori x0, P = (sum A' w A + B0^-1)^-1, and each mark's information. The measured angles are
/// not read. APRIORI PREVIOUS batches take the previous batch's planned P.
PlanResult plan_deck(const deck::Deck& deck, const astro::StarCatalog& catalog, const ProcessOptions& options = {});

/// The plan of a scenario: its noise-free deck, planned.
PlanResult plan_scenario(const Scenario& scenario, const astro::StarCatalog& catalog,
                         const ProcessOptions& options = {});

std::string format_plan(const PlanResult& plan);
std::string plan_json(const PlanResult& plan);

}  // namespace starhorizon
