#pragma once
/// @file trajectory.hpp
/// The CSM trajectory of a processed deck's batches sampled on a regular grid of time, for the
/// ephemeris outputs (the CCSDS OEM of `ephem --oem` and `process --oem`, output/ndm_output.hpp):
/// each batch's predicted trajectory from the vector its marks were sighted along, or the
/// trajectory of each solution that solved for the vector. The states are the predictor's
/// (astro::CsmEphemeris, docs/conventions.md "The predictor"), or with a TRAJECTORY file the
/// file's, corrected along Phi for a solved vector (trajectory_of, marks.hpp), relative to the
/// vector's central body, BRCS.

#include <cstddef>
#include <optional>
#include <vector>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/batch_problem.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon::processing {

/// The most samples a sampled trajectory holds (at 60 s, 1.9 years; at 1 s, 11.6 days).
inline constexpr std::size_t max_trajectory_samples = 1000000;

/// One batch's trajectory on a grid of time.
struct SampledTrajectory {
    std::size_t batch_index = 0;  ///< into Deck::batches
    /// The solution whose vector it was predicted from; none: the vector the batch started from
    /// (the deck's VECTOR, or the previous batch's solved one for APRIORI PREVIOUS).
    std::optional<Method> method;
    astro::CsmVector vector;                 ///< the vector predicted (its epoch, central body, BRCS)
    std::vector<double> tt_s;                ///< the sample times (TT s since J2000.0), increasing
    std::vector<astro::StateVector> states;  ///< relative to vector.central_body, BRCS (km, km/s)
};

/// The grid of a span: start, start + step, start + 2 step, ... while before end (by more than a
/// microsecond), then end itself
/// (so the span's ends are both samples; a span of one instant is one sample).
/// @param[in] step_s  the step (s), > 0
/// @throws Error(invalid_argument) for a step that is not positive and finite, a span that is not
///     finite or ends before it starts, or more than max_trajectory_samples samples.
std::vector<double> sample_times(double start_tt_s, double end_tt_s, double step_s);

/// The CSM trajectory of `vector` sampled at `times` (trajectory_of over their span and the
/// vector's epoch).
/// @throws Error as trajectory_of (a span outside the solar-system ephemeris or the trajectory
///     file, ...).
std::vector<astro::StateVector> sampled_states(const astro::CsmVector& vector,
                                               const std::vector<double>& times,
                                               const astro::PredictorEnvironment& env,
                                               const astro::PredictorSettings& settings);

/// Each batch of a processed deck that has its marks' geometry: the trajectory of the vector
/// its marks were sighted along (what `ephem` prints at the marks), sampled every step_s over
/// the batch's marks (first to last mark). Batches without geometry (not processed) are left
/// out. `options`: the ephemeris and predictor process_deck was given.
/// @throws Error as sample_times and sampled_states.
std::vector<SampledTrajectory> predicted_trajectories(const deck::Deck& deck, const ProcessResult& result,
                                                      double step_s, const ProcessOptions& options = {});

/// Each solution of a processed deck that solved for the vector, in batch then method order:
/// the trajectory of its final vector sampled every step_s over its batch's marks. Solutions that
/// did not solve are left out.
/// @throws Error as sample_times and sampled_states.
std::vector<SampledTrajectory> solution_trajectories(const deck::Deck& deck, const ProcessResult& result,
                                                     double step_s, const ProcessOptions& options = {});

}  // namespace starhorizon::processing
