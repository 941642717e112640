#pragma once
/// @file batch_problem.hpp
/// One batch problem (docs/model.md §2, §6): what turns a batch of a deck, the previous batch's
/// result and the settings into what the estimator needs, for every front end alike (`process`,
/// `plan` and the Monte Carlo): the marks' geometry along the vector the batch starts from, and
/// for each method the measurement model, the a priori over the full state (h, bT, X0), what is
/// solved, held and considered, and how the result seeds the next batch (BatchCarry).
///
/// The rules, in one place:
/// - The a priori (h, bT): the APRIORI card's, or for APRIORI PREVIOUS the previous batch's final
///   state of the method the card names (its last when it names none), in the card's terms.
/// - The vector a batch starts from: the deck's VECTOR with VECSIGMA/VECCOV, or for APRIORI
///   PREVIOUS after a solution of the vector that solution (its covariance, and its joint
///   covariance with h and bT, which then replaces the block-diagonal B0).
/// - SOLVE H BIAS (the default) estimates (h, bT) on the fixed geometry (StarHorizonEstimator);
///   any other SOLVE set estimates over the navigation model, which re-predicts the trajectory
///   for each vector (NavigationModel). A vector covariance and the vector not solved for: the
///   vector is considered (consider covariance).
/// - A solved vector is also given at the SOLVE card's AT epoch, else, for a batch that carries a
///   solved vector, at its last mark (Solution::vector_at).
/// - Marks seen from a vector other than the geometry's (a Monte Carlo run that carries a solved
///   vector) are re-sighted along its trajectory (sighting_along); the processor makes the
///   geometry along the start vector itself.
/// @see share/doc/starhorizon/model.md §2, §6

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/marks.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::processing {

/// Where process_deck is, for a progress line (ProcessOptions::progress).
struct ProcessProgress {
    std::size_t batch = 0;    ///< the batch's index in the deck
    std::size_t batches = 0;  ///< the deck's batches
    Method method = Method::trunnion;
    estimation::IterationProgress iteration;  ///< the iteration of that method's estimate just done
};

/// What the processor reads besides the deck.
struct ProcessOptions {
    /// The solar-system ephemeris; null: the deck's EPHEMERIS file, else the bundled excerpt.
    std::shared_ptr<const astro::SolarSystemEphemeris> ephemeris;
    astro::PredictorSettings predictor;
    /// Called after each iteration of each estimate, on the calling thread (none: not called).
    std::function<void(const ProcessProgress&)> progress;
};

/// The BRCS year of a deck: its BRCS card, else the Besselian year nearest its first mark.
double deck_brcs_year(const deck::Deck& deck);

/// The CSM vector of a deck in library units (km, km/s; e.r. and e.r./hour converted with the
/// deck's ERADIUS).
astro::CsmVector deck_vector(const deck::Deck& deck);

/// The vector a batch of a deck starts from: deck_vector; or with a trajectory file in `env`
/// (TRAJECTORY), the file's state at the VECTOR card's epoch, else at the batch's first mark
/// (relative to the file's center, BRCS).
/// @throws Error(bad_input) (the file's) when the file does not cover that epoch.
astro::CsmVector deck_vector(const deck::Deck& deck, const deck::Batch& batch,
                             const astro::PredictorEnvironment& env);

/// The reference ellipsoid of a batch.
geometry::Ellipsoid batch_reference(const deck::Batch& batch);

/// The solar-system ephemeris for a deck: options.ephemeris, else its EPHEMERIS file, else the
/// bundled excerpt. @throws Error(bad_input) naming the EPHEMERIS card for a file that cannot be
/// read or whose records the deck uses are corrupted.
std::shared_ptr<const astro::SolarSystemEphemeris> deck_ephemeris(const deck::Deck& deck,
                                                                  const ProcessOptions& options);

/// The trajectory file of a deck (TRAJECTORY; null: none), read, with every instant the deck
/// reads it at checked: the VECTOR epoch and every mark inside its coverage, the VECTOR body its
/// center. @throws Error(bad_input) naming the card, the file and the time.
std::shared_ptr<const astro::TrajectoryFile> deck_trajectory(const deck::Deck& deck);

/// What the predictor reads for a deck: its ephemeris, its BRCS (deck_brcs_year), UT1 - UTC, and
/// its trajectory file (deck_trajectory).
astro::PredictorEnvironment deck_environment(const deck::Deck& deck, const ProcessOptions& options);

/// The methods a batch runs, method 1 first.
std::vector<Method> batch_methods(const deck::Batch& batch);

/// The full-state indices a SOLVE set solves for (state order), and their parameters.
std::vector<int> solved_indices(const deck::SolveSet& solve);
std::vector<estimation::Parameter> solve_parameters(const deck::SolveSet& solve);

/// What a batch leaves for the next one (APRIORI PREVIOUS): each method's final state, in the
/// order its methods ran (a state with its vector solved carries the vector too).
struct BatchCarry {
    std::vector<std::pair<Method, State>> states;
    /// The solutions' final states, those that solved (a failed estimate carries nothing).
    static BatchCarry of(const std::vector<Solution>& solutions);
    /// The state APRIORI PREVIOUS `method` takes: that method's, or the last one's for 0; null
    /// when there is none.
    [[nodiscard]] const State* find(int method) const;
};

/// The vector a batch starts from, and its covariance (none: not known; VECSIGMA/VECCOV gives
/// it): the deck's, or the previous batch's solved vector for APRIORI PREVIOUS.
struct StartVector {
    astro::CsmVector vector;
    std::optional<astro::Matrix6> covariance;
    /// From the previous batch's solution: its full state, whose joint covariance of (h, bT, X0)
    /// the a priori takes.
    std::optional<State> carried;
};
StartVector start_vector(const deck::Deck& deck, const deck::Batch& batch, const BatchCarry& previous,
                         const astro::PredictorEnvironment& env);

/// A batch's marks along the trajectory of one vector: the geometry a batch problem is built on.
struct BatchGeometry {
    std::shared_ptr<const deck::Batch> batch;
    std::size_t index = 0;                                   ///< into Deck::batches
    astro::CsmVector vector;                                 ///< the trajectory's vector
    std::shared_ptr<const std::vector<MarkGeometry>> marks;  ///< in the batch's order
    astro::PredictorEnvironment environment;                 ///< for the trajectories the models re-predict
    astro::PredictorSettings predictor;
    /// The deck's own vector and VECSIGMA/VECCOV (what a batch without a carried vector starts
    /// from).
    astro::CsmVector deck_vector;
    std::optional<astro::Matrix6> deck_vector_covariance;
};

/// The geometry of batch `index` of a deck along `vector` (start_vector's, for the processor).
/// @param[in] catalog  the catalog with the deck's user stars (deck::catalog_with_user_stars)
/// @throws Error as mark_geometry and the predictor (a time outside the ephemeris, ...).
BatchGeometry make_batch_geometry(const deck::Deck& deck, std::size_t index, const astro::CsmVector& vector,
                                  const astro::StarCatalog& catalog, const astro::PredictorEnvironment& env,
                                  const astro::PredictorSettings& predictor);

/// What the problems of many runs on one geometry, from one a priori, compute alike, computed once
/// (BatchProblem::share): method 1's observations at the a priori h, and the navigation model's a
/// priori trajectory with its state transition matrix; one entry a method, null where none.
struct SharedComputations {
    std::vector<std::shared_ptr<const estimation::ObservationsAtAltitude>> prefit;
    std::vector<std::shared_ptr<const PredictedArc>> arcs;
    /// With residual editing and a considered vector: each mark's dm/dX0 at the a priori
    /// (EditingRule::considered_partials, mrad/km, mrad/(km/s)); empty where none.
    std::vector<std::vector<Eigen::RowVectorXd>> considered_partials;
};

/// How the estimates of a problem run, beyond the batch's cards.
struct ProblemOptions {
    /// Evaluate the residuals at the last iterate (the final table, its statistics, the verdict's
    /// leave-one-out). A Monte Carlo that needs only x and P turns it off.
    bool final_residuals = true;
    /// The navigation model's frozen partials (NavigationModel::freeze_partials): a Monte Carlo's.
    bool freeze_partials = false;
    /// The consider covariance of a considered vector (a Monte Carlo takes the nominal one).
    bool consider_covariance = true;
    /// Model-error injection: the models use this reference ellipsoid instead of the batch's.
    std::optional<geometry::Ellipsoid> estimator_reference;
    geometry::NewtonSettings newton;
    /// Another problem's shared computations (BatchProblem::share), taken by a problem that
    /// starts from the same vector (not a carried one).
    std::shared_ptr<const SharedComputations> shared;
    /// Called after each iteration of a method's estimate (EstimatorSettings::on_iteration).
    std::function<void(Method, const estimation::IterationProgress&)> on_iteration;
    /// A solved vector also at its report epoch (Solution::vector_at; a Monte Carlo turns it off).
    bool vector_at = true;
};

/// A mark's reading in a run of a Monte Carlo: the measured trunnion angle, and for method 2 the
/// sextant's landmark line as the model takes it (body-fixed, geometric; none: the geometry's).
struct MarkReading {
    double measured_rad = 0.0;
    std::optional<Eigen::Vector3d> u_landmark;
};

/// The normal equations of a method's problem at its a priori, with no measurement (a plan).
struct AprioriInformation {
    /// Each mark at x0: K, dm/dh (0 when h is not solved for), used, the model's rejection.
    std::vector<MarkResidual> marks;
    /// Each mark's share of the information, w a' P a (its leverage: the fraction of det P it
    /// removes when added last); 0 for a mark not used, and without a planned covariance.
    std::vector<double> information;
    /// x0 with the a posteriori covariance P = (sum A' w A + B0^-1)^-1 (held parameters: B0).
    std::optional<State> planned;
    std::optional<std::string> failure;  ///< e.g. a singular normal matrix
};

/// One method's estimation problem of a batch.
class MethodProblem {
public:
    [[nodiscard]] Method method() const { return method_; }
    /// x0 and B0 over the full state, and what is solved.
    [[nodiscard]] const State& apriori() const { return apriori_; }
    /// The a priori (h, bT) in the card's terms (the APRIORI card, or the previous solution's).
    [[nodiscard]] const Apriori& horizon_apriori() const { return horizon_apriori_; }
    /// The solved parameters, in the state's order.
    [[nodiscard]] std::vector<estimation::Parameter> parameters() const;
    /// The vector considered (its covariance known and not solved for).
    [[nodiscard]] bool considers_vector() const { return considered_.has_value(); }
    [[nodiscard]] const estimation::EstimatorSettings& settings() const { return settings_; }

    /// The estimate (with the consider covariance when the vector is considered).
    [[nodiscard]] Solution solve() const;
    /// The normal equations at x0 (no measurement is read).
    [[nodiscard]] AprioriInformation information_at_apriori() const;

private:
    friend class BatchProblem;
    MethodProblem() = default;
    Method method_ = Method::trunnion;
    Apriori horizon_apriori_;
    State apriori_;
    estimation::EstimatorSettings settings_;
    std::optional<ConsideredVector> considered_;
    // One of the two models: (h, bT) on the fixed geometry, or the navigation model.
    std::shared_ptr<const StarHorizonEstimator> fixed_;
    std::shared_ptr<const NavigationModel> navigation_;
    // A solved vector's report epoch besides its own (SOLVE ... VECTOR AT, or the last mark of a
    // batch that carries a solved vector), TT s.
    std::optional<std::pair<VectorEpochSource, double>> report_epoch_;
    // With the fixed model and a considered vector: the model dm/dX0 is taken from.
    std::shared_ptr<const BatchGeometry> geometry_;
    astro::CsmVector vector_;
    geometry::Ellipsoid reference_{1.0, 1.0, 1.0};
    geometry::NewtonSettings newton_;
};

/// A batch's estimation problem: its geometry, the vector it starts from, and one problem a
/// method it runs (method 1 first).
class BatchProblem {
public:
    /// The problem of a batch on its geometry, after the batch before it.
    /// @param[in] readings  the marks' readings when they are not the deck's (a Monte Carlo run;
    ///     one a mark), or empty
    /// @throws Error(bad_input) for APRIORI PREVIOUS without that method's solution before it;
    ///     Error(invalid_argument) for an invalid a priori or readings not one a mark.
    BatchProblem(std::shared_ptr<const BatchGeometry> geometry, const BatchCarry& previous,
                 const ProblemOptions& options = {}, const std::vector<MarkReading>& readings = {});

    [[nodiscard]] const deck::Batch& batch() const { return *geometry_->batch; }
    [[nodiscard]] const BatchGeometry& geometry() const { return *geometry_; }
    [[nodiscard]] const std::vector<MarkGeometry>& marks() const { return *geometry_->marks; }
    /// The vector the batch starts from (the a priori's).
    [[nodiscard]] const StartVector& start() const { return start_; }
    [[nodiscard]] const std::vector<MethodProblem>& methods() const { return methods_; }

    /// What every problem on this geometry from this a priori repeats, computed once (a Monte
    /// Carlo's nominal problem shares it with its runs through ProblemOptions::shared).
    [[nodiscard]] std::shared_ptr<const SharedComputations> share() const;

private:
    std::shared_ptr<const BatchGeometry> geometry_;
    StartVector start_;
    std::vector<MethodProblem> methods_;
};

}  // namespace starhorizon::processing
