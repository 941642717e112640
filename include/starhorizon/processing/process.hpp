#pragma once
/// @file process.hpp
/// The processor (docs/model.md §2): deck -> batches -> for each, its problem (batch_problem.hpp:
/// the marks' geometry along the predicted CSM ephemeris, the a priori, the models) -> the
/// estimate of each requested method -> the verdicts -> results the report and JSON writers read.
/// @see share/doc/starhorizon/model.md §2

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/batch_problem.hpp"
#include "starhorizon/processing/marks.hpp"
#include "starhorizon/processing/onboard.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::processing {

/// A batch's ONBOARD card done (docs/model.md §10): the CMC's P23 incorporation replayed over
/// the batch's marks from the batch's a priori vector, once with the altitude the CMC had loaded
/// and once with the ground solution's h; both take the ground's bT as the CMC's TRUNBIAS (its
/// R57 calibration), theta = Tr - bT, so they differ in the horizon altitude only.
struct OnboardComparison {
    int card = 0;                         ///< the ONBOARD card
    astro::CsmVector start;               ///< the onboard vector before the marks (the batch's a priori)
    std::optional<OnboardReplay> loaded;  ///< with the loaded altitude
    std::optional<OnboardReplay> ground;  ///< with the ground solution's h (none without one)
    double ground_h_km = 0.0, ground_bias_mrad = 0.0;
    int ground_method = 0;                            ///< the solution whose h and bT were taken (0: none)
    std::optional<astro::StateVector> ground_vector;  ///< that solution's vector, when it solved for one
    std::optional<std::string> error;                 ///< the replay could not be made
    /// Why a replay is not to be trusted (OnboardReplay::suspect, the loaded one's first), or
    /// nothing: it makes the batch SUSPECT (exit status 5).
    [[nodiscard]] std::optional<std::string> suspect() const;
};

/// Everything computed for one batch.
struct BatchRun {
    std::size_t batch_index = 0;                   ///< into Deck::batches
    double brcs_year = 0.0;                        ///< the Besselian year of the BRCS used
    geometry::Ellipsoid reference{1.0, 1.0, 1.0};  ///< a0, b0, c0 of the horizon body
    /// Each mark's geometry, in the batch's order (none when the batch failed before it was made).
    std::shared_ptr<const std::vector<MarkGeometry>> geometry;
    /// The vector the marks' geometry was predicted along (StartVector::vector), with the geometry.
    std::optional<astro::CsmVector> start_vector;
    std::vector<Solution> solutions;           ///< one a requested method, method 1 first
    std::vector<Verdict> verdicts;             ///< the verdict on each solution, same order
    std::optional<OnboardComparison> onboard;  ///< with an ONBOARD card
    /// With a trajectory file (TRAJECTORY): how far the force model's prediction from the file's
    /// state at the epoch of the vector the batch starts from (its own, or for APRIORI PREVIOUS
    /// the previous batch's solved one) drifts from the file over the batch's marks (the file's
    /// dynamics against ours, across the span the state transition matrix maps; docs/model.md §6).
    std::optional<astro::FileReference::Drift> trajectory_drift;
    /// Inputs of the batch that look keyed in the wrong unit (vector_hints, quality.hpp): the
    /// report prints them with the batch, and each is a reason of every solution's verdict.
    std::vector<std::string> input_hints;
    std::optional<std::string> error;  ///< the batch could not be processed
    [[nodiscard]] const std::vector<MarkGeometry>& marks() const;
    /// Processed, and every estimate solved (suspect or not).
    [[nodiscard]] bool ok() const;
    /// Some solution is suspect (quality.hpp), or the ONBOARD replay is (OnboardComparison).
    [[nodiscard]] bool suspect() const;
};

struct ProcessResult {
    std::string ephemeris_description;  ///< the SPK file used, for the report
    /// The trajectory file the CSM's states came from (TRAJECTORY), its description
    /// (TrajectoryFile::description) and path; none: the predictor's.
    std::optional<std::string> trajectory_description, trajectory_path;
    std::vector<BatchRun> batches;
    /// Every batch processed and every estimate solved.
    [[nodiscard]] bool ok() const;
    /// Some solution is suspect: solved, but a careful analyst would not take it as it is.
    [[nodiscard]] bool suspect() const;
};

/// The ONBOARD replays of a solved batch (OnboardComparison), from the vector it started from.
OnboardComparison onboard_comparison(const deck::Batch& batch, const BatchRun& run,
                                     const astro::CsmVector& start, const astro::PredictorEnvironment& env,
                                     const astro::PredictorSettings& predictor);

/// One batch processed after the one before it (`previous`, whose carry it takes): its problem,
/// the estimate of each method, the verdicts and the ONBOARD replay; a batch that cannot be
/// processed (a time outside the ephemeris, APRIORI PREVIOUS without that solution) says why in
/// `error`. `options`: its predictor settings and progress (its ephemeris is `env`'s).
BatchRun process_batch(const deck::Deck& deck, std::size_t index, const BatchCarry& previous,
                       const astro::StarCatalog& catalog, const astro::PredictorEnvironment& env,
                       const ProcessOptions& options);

/// Processes every batch of a deck. A batch that cannot be processed (e.g. a singular normal
/// matrix, a time outside the ephemeris) is reported in its BatchRun and the others go on; a
/// batch after one that was not solved has no carry.
/// @param[in] catalog  the catalog with the deck's user stars (deck::catalog_with_user_stars)
ProcessResult process_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                           const ProcessOptions& options = {});

}  // namespace starhorizon::processing
