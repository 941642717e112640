// A processed deck's CSM trajectories on a grid of time (trajectory.hpp).

#include "starhorizon/processing/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "starhorizon/error.hpp"

namespace starhorizon::processing {

namespace {

constexpr double same_instant_s = 1e-6;

// The span of a batch's marks (TT s), from their geometry.
deck::TimeSpan marks_span(const BatchRun& run) {
    deck::TimeSpan span;
    for (const MarkGeometry& m : run.marks()) span.add(m.tt_s);
    return span;
}

SampledTrajectory sampled(std::size_t batch, std::optional<Method> method, const astro::CsmVector& vector,
                          const deck::TimeSpan& span, double step_s, const astro::PredictorEnvironment& env,
                          const astro::PredictorSettings& settings) {
    SampledTrajectory t;
    t.batch_index = batch;
    t.method = method;
    t.vector = vector;
    t.tt_s = sample_times(span.first_tt_s, span.last_tt_s, step_s);
    t.states = sampled_states(vector, t.tt_s, env, settings);
    return t;
}

}  // namespace

std::vector<double> sample_times(double start_tt_s, double end_tt_s, double step_s) {
    if (!(std::isfinite(step_s) && step_s > 0.0)) {
        throw Error(ErrorCode::invalid_argument,
                    "the sampling step must be a positive number of seconds, got " + std::to_string(step_s));
    }
    if (!(std::isfinite(start_tt_s) && std::isfinite(end_tt_s) && end_tt_s >= start_tt_s)) {
        throw Error(ErrorCode::invalid_argument, "a sampled span must be finite and end after it starts");
    }
    // Samples k step for k = 0, 1, ... before the end, then the end; a grid time within a
    // microsecond of the end (the ends' TT differ from a whole number of steps by rounding) is
    // the end: two samples are never closer than the epochs' printed resolution.
    const double steps = std::ceil((end_tt_s - start_tt_s) / step_s);
    if (!(steps + 1.0 <= static_cast<double>(max_trajectory_samples))) {
        throw Error(ErrorCode::invalid_argument,
                    "a span of " + std::to_string((end_tt_s - start_tt_s) / 3600.0) + " h every " +
                        std::to_string(step_s) + " s would take more than " +
                        std::to_string(max_trajectory_samples) + " samples: give a larger step");
    }
    std::vector<double> times;
    times.reserve(static_cast<std::size_t>(steps) + 1);
    for (std::size_t k = 0;; ++k) {
        const double t = start_tt_s + static_cast<double>(k) * step_s;
        if (!(t < end_tt_s - same_instant_s)) break;
        times.push_back(t);
    }
    times.push_back(end_tt_s);
    return times;
}

std::vector<astro::StateVector> sampled_states(const astro::CsmVector& vector,
                                               const std::vector<double>& times,
                                               const astro::PredictorEnvironment& env,
                                               const astro::PredictorSettings& settings) {
    if (times.empty()) return {};
    const auto [first, last] = std::minmax_element(times.begin(), times.end());
    // The predictor's, or with a trajectory file the file's (corrected for a solved vector).
    const auto trajectory = trajectory_of(vector, *first, *last, env, settings);
    std::vector<astro::StateVector> states;
    states.reserve(times.size());
    for (const double t : times) states.push_back(trajectory->central_state_brcs(t));
    return states;
}

std::vector<SampledTrajectory> predicted_trajectories(const deck::Deck& deck, const ProcessResult& result,
                                                      double step_s, const ProcessOptions& options) {
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    std::vector<SampledTrajectory> trajectories;
    for (const BatchRun& run : result.batches) {
        if (!run.geometry || !run.start_vector || run.marks().empty()) continue;
        trajectories.push_back(sampled(run.batch_index, std::nullopt, *run.start_vector, marks_span(run),
                                       step_s, env, options.predictor));
    }
    return trajectories;
}

std::vector<SampledTrajectory> solution_trajectories(const deck::Deck& deck, const ProcessResult& result,
                                                     double step_s, const ProcessOptions& options) {
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    std::vector<SampledTrajectory> trajectories;
    for (const BatchRun& run : result.batches) {
        if (!run.geometry || run.marks().empty()) continue;
        for (const Solution& s : run.solutions) {
            if (!s.ok() || !s.solves_vector()) continue;
            trajectories.push_back(sampled(run.batch_index, s.method, s.state().vector(), marks_span(run),
                                           step_s, env, options.predictor));
        }
    }
    return trajectories;
}

}  // namespace starhorizon::processing
