#pragma once
/// @file monte_carlo.hpp
/// Beyond the 1970 processor: how good an answer is. N simulated decks of a scenario, each
/// estimated: the errors' mean and scatter against the estimator's own covariance, the NEES with
/// its chi-square bounds, the share of runs inside the sigma ellipses.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/processing/batch_problem.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::analysis {

struct MonteCarloSettings {
    int runs = 1000;
    int threads = 0;         ///< 0: the machine's hardware threads
    std::uint64_t seed = 1;  ///< the same seed gives the same result whatever the thread count
    /// Model-error injection: the estimator uses this reference ellipsoid instead of the batch's
    /// (the truth keeps the batch's), to see an inconsistency detected.
    std::optional<geometry::Ellipsoid> estimator_reference;
    /// Called from the calling thread about twice a second with (runs done, runs in all).
    std::function<void(int, int)> progress;
    /// Called from the calling thread before each of its runs: true stops the runs (each other
    /// thread ends the run it is making), and MonteCarlo::run throws MonteCarloCancelled.
    std::function<bool()> cancelled;
};

/// What MonteCarlo::run throws when MonteCarloSettings::cancelled said to stop.
class MonteCarloCancelled : public Error {
public:
    MonteCarloCancelled() : Error(ErrorCode::invalid_argument, "the Monte Carlo was cancelled") {}
};

/// The statistics of one batch and method over the runs, over its solved parameters (SOLVE
/// card; h and bT by default) in the state's order. Errors are estimate - truth (km, mrad, km/s).
/// NEES = e' P^-1 e with P the estimator's covariance (or the consider covariance when the vector
/// is dispersed and not solved for); its mean over N runs is chi-square(d N)/N, d the parameters'
/// count, when the estimator is consistent.
struct MonteCarloSolution {
    std::string batch;
    processing::Method method = processing::Method::trunnion;
    int runs = 0;
    int failed = 0;  ///< runs whose estimate failed (singular normal matrix), left out
    /// The solved parameters' names ("h", "bias", "x", ... "vz"), their mean errors and the
    /// standard errors of those, the sample covariance of the errors, the mean of the estimator's
    /// covariance, and with a dispersed vector not solved for the consider covariance at the
    /// nominal trajectory.
    std::vector<std::string> parameters;
    Eigen::VectorXd mean_error, standard_error;
    Eigen::MatrixXd sample_covariance, formal_covariance;
    std::optional<Eigen::MatrixXd> consider_covariance;
    double nees_mean = 0.0;
    /// The NEES mean's bounds: chi-square(d N)/N quantiles at test_level / 4 and 1 - test_level / 4.
    double nees_lower = 0.0, nees_upper = 0.0;
    /// The mean errors' joint test: N m' C^-1 m (C the sample covariance), chi-square(d) for an
    /// unbiased estimator, and its p-value.
    double bias_statistic = 0.0, bias_p = 1.0;
    /// The level of the consistency test: a consistent, unbiased estimator fails it in this share
    /// of Monte Carlos (half from the NEES bounds, half from the bias test), the verdict's 1e-3.
    static constexpr double test_level = 1e-3;
    /// Shares of the runs inside the 1-, 2- and 3-sigma ellipsoids of P (NEES <= 1, 4, 9).
    struct EllipseShares {
        double one_sigma = 0.0;
        double two_sigma = 0.0;
        double three_sigma = 0.0;
    };
    EllipseShares inside;  ///< found
    /// The chi-square(d) CDF at k^2 (two parameters: 1 - exp(-k^2/2), 0.393, 0.865, 0.989): what a
    /// consistent estimator gives.
    EllipseShares expected;
    /// Residual editing (a batch with EDIT): the marks edited a run, their mean and largest over
    /// the successful runs, and the runs with an edit. A scenario makes no blunder, so every mark
    /// edited is a good mark (`edited_mean` is also the good marks edited a run).
    bool editing = false;
    double edited_mean = 0.0;
    int edited_max = 0;
    int runs_with_edits = 0;
    /// A batch that solves for the vector: the vector's sample and formal covariance in the
    /// navigation frame (radial, along-track, cross-track at the nominal vector).
    std::optional<processing::RswCovariance> sample_vector_rsw, formal_vector_rsw;
    /// Where a parameter sits in `parameters`, or -1 when it is not solved for.
    [[nodiscard]] int index(const std::string& name) const;
    /// At least 2 runs, the NEES mean inside its bounds, and the mean errors' bias test passed
    /// (bias_p >= test_level / 2).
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

/// One run's estimate of one batch and method (a "slot": the batches in deck order, each
/// batch's methods method 1 first, as MonteCarloResult::solutions): its error (estimate - truth)
/// and the estimator's covariance over the solved parameters, in the state's order
/// (MonteCarloSolution::parameters: km, mrad, km/s). ok false: the estimate failed (a singular
/// normal matrix, a geometry the truth cannot be seen in), and the run is left out of the slot.
struct MonteCarloOutcome {
    bool ok = false;
    Eigen::VectorXd error;
    Eigen::MatrixXd covariance;
    int edited = 0;  ///< the marks residual editing (EDIT) left out of the estimate
};

/// Runs [begin, begin + outcomes.size()) of a Monte Carlo: outcomes[r - begin][slot].
struct MonteCarloChunk {
    int begin = 0;
    int threads = 1;  ///< the threads that ran it
    std::vector<std::vector<MonteCarloOutcome>> outcomes;
};

/// A Monte Carlo in parts: its runs made in chunks, anywhere (other threads, other processes,
/// a cluster's workers: the Python package's Dask client), then folded here in run order. Run r
/// draws from the stream (seed, r) only, so the statistics are the same, bit for bit, whatever
/// the chunks and wherever they ran: monte_carlo() is this with chunks of 4096 runs.
class MonteCarlo {
public:
    /// The set-up: the nominal deck of the scenario, its geometry and trajectories, the square
    /// roots of the dispersions.
    /// @throws Error(bad_input) for a scenario that cannot be simulated; Error(invalid_argument)
    ///     for runs < 2.
    MonteCarlo(const deck::Scenario& scenario, const MonteCarloSettings& settings,
               const astro::StarCatalog& catalog, const processing::ProcessOptions& options = {});
    ~MonteCarlo();
    MonteCarlo(MonteCarlo&&) noexcept;
    MonteCarlo& operator=(MonteCarlo&&) noexcept;
    MonteCarlo(const MonteCarlo&) = delete;
    MonteCarlo& operator=(const MonteCarlo&) = delete;

    [[nodiscard]] int runs() const;
    [[nodiscard]] std::size_t slots() const;
    /// The solved parameters of a slot, in the state's order ("h", "bias", "x", ... "vz").
    [[nodiscard]] std::vector<std::string> parameters(std::size_t slot) const;
    /// Runs [begin, end), on settings.threads threads, settings.progress called from this thread.
    /// @throws Error(invalid_argument) for a range outside [0, runs); Error(bad_input) when a run
    ///     fails for another reason than its estimate.
    [[nodiscard]] MonteCarloChunk run(int begin, int end) const;
    /// Folds a chunk into the statistics.
    /// @throws Error(invalid_argument) unless the chunk starts where the last one ended (the first
    ///     at 0) and its rows have one outcome a slot, of the slot's size.
    void add(const MonteCarloChunk& chunk);
    /// The statistics, once every run has been added (MonteCarloResult::threads: the most threads
    /// a chunk ran on).
    /// @throws Error(invalid_argument) before that.
    [[nodiscard]] MonteCarloResult result() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/// N simulated decks of a scenario, each estimated. Every run draws fresh noise and, as the
/// scenario's "dispersions" say, a fresh truth (h, bT) and CSM vector; the estimator always
/// assumes the nominal vector. Runs are independent streams (seed, run number), so the result is
/// the same whatever the thread count.
/// @throws Error(bad_input) for a scenario that cannot be simulated; Error(invalid_argument) for
///     runs < 2.
MonteCarloResult monte_carlo(const deck::Scenario& scenario, const MonteCarloSettings& settings,
                             const astro::StarCatalog& catalog,
                             const processing::ProcessOptions& options = {});

}  // namespace starhorizon::analysis
