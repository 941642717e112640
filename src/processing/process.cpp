// The processor (process.hpp): every batch of a deck through its problem, the estimates, the
// verdicts and the ONBOARD replay.

#include "starhorizon/processing/process.hpp"

#include <algorithm>
#include <cmath>

#include "starhorizon/constants.hpp"

namespace starhorizon::processing {

namespace {

// The verdict on every solution; the vector's hints when the batch starts from the deck's own
// (not a carried solution, not a trajectory file's).
void judge_solutions(BatchRun& run, const deck::Deck& deck, const deck::Batch& batch,
                     const StartVector& start, bool trajectory_file) {
    QualityContext context;
    context.body = batch.body;
    if (!start.carried) {
        run.input_hints = vector_hints(
            start.vector, deck.vector.state_given && !trajectory_file, deck.vector_covariance,
            deck.vector_covariance_source.empty() ? "the vector covariance" : deck.vector_covariance_source);
    }
    context.input_hints = run.input_hints;
    for (const MarkGeometry& m : run.marks()) {
        context.cards.push_back(m.card);
        context.ranges_km.push_back(m.csm_brcs.r_km.norm());
        context.sfov_deg.push_back(m.sfov_deg);
        context.horizons.push_back(m.horizon);
    }
    for (const Solution& s : run.solutions) run.verdicts.push_back(assess(s, context));
}

}  // namespace

const std::vector<MarkGeometry>& BatchRun::marks() const {
    static const std::vector<MarkGeometry> none;
    return geometry ? *geometry : none;
}

bool BatchRun::ok() const {
    return !error && std::all_of(solutions.begin(), solutions.end(), [](const auto& s) { return s.ok(); });
}

std::optional<std::string> OnboardComparison::suspect() const {
    if (loaded) {
        if (auto why = loaded->suspect()) return "with the loaded altitude, " + *why;
    }
    if (ground) {
        if (auto why = ground->suspect()) return "with the ground's h, " + *why;
    }
    return std::nullopt;
}

bool BatchRun::suspect() const {
    return std::any_of(verdicts.begin(), verdicts.end(), [](const Verdict& v) { return v.suspect; }) ||
           (onboard && onboard->suspect());
}

bool ProcessResult::ok() const {
    return std::all_of(batches.begin(), batches.end(), [](const auto& b) { return b.ok(); });
}

bool ProcessResult::suspect() const {
    return std::any_of(batches.begin(), batches.end(), [](const auto& b) { return b.suspect(); });
}

OnboardComparison onboard_comparison(const deck::Batch& batch, const BatchRun& run,
                                     const astro::CsmVector& start, const astro::PredictorEnvironment& env,
                                     const astro::PredictorSettings& predictor) {
    OnboardComparison c;
    c.card = batch.onboard->card;
    c.start = start;
    for (const Solution& s : run.solutions) {
        if (!s.ok()) continue;
        c.ground_method = static_cast<int>(s.method);
        c.ground_h_km = s.state().h_km();
        c.ground_bias_mrad = s.state().bias_mrad();
        if (s.solves_vector()) c.ground_vector = s.state().vector().brcs;
        break;
    }
    try {
        const deck::TimeSpan span = batch_arc_span(batch, start.epoch_tt_s);
        astro::PredictorSettings settings = predictor;
        settings.state_transition = true;
        const astro::CsmEphemeris reference(start, span.first_tt_s, span.last_tt_s, env, settings);
        std::vector<OnboardMark> marks;
        for (const MarkGeometry& g : run.marks()) {
            OnboardMark m;
            m.card = g.card;
            m.tt_s = g.tt_s;
            m.u_star_brcs = g.u_star_catalog_brcs;
            // VESO: the Sun's velocity relative to the Earth at the mark.
            m.v_sun_wrt_earth_brcs_km_s =
                env.brcs_from_gcrs *
                env.ephemeris->state(astro::SolarBody::sun, astro::SolarBody::earth, g.tt_s).v_km_s;
            m.horizon = g.horizon;
            m.measured_rad = g.input.measured_rad - c.ground_bias_mrad * constants::mrad_to_rad;
            m.weight_k = g.input.weight_k;
            marks.push_back(m);
        }
        OnboardSettings settings_loaded;
        settings_loaded.horizon_altitude_km = batch.onboard->h_km;
        settings_loaded.w_position_km = batch.onboard->w_position_km;
        settings_loaded.w_velocity_km_s = batch.onboard->w_velocity_km_s;
        c.loaded = replay_onboard(reference, batch.body, marks, settings_loaded);
        if (c.ground_method != 0) {
            OnboardSettings settings_ground = settings_loaded;
            settings_ground.horizon_altitude_km = c.ground_h_km;
            c.ground = replay_onboard(reference, batch.body, marks, settings_ground);
        }
    } catch (const Error& e) {
        c.error = e.what();
    }
    return c;
}

BatchRun process_batch(const deck::Deck& deck, std::size_t index, const BatchCarry& previous,
                       const astro::StarCatalog& catalog, const astro::PredictorEnvironment& env,
                       const ProcessOptions& options) {
    const deck::Batch& batch = deck.batches.at(index);
    const astro::PredictorSettings& predictor = options.predictor;
    BatchRun run;
    run.batch_index = index;
    try {
        run.reference = batch_reference(batch);
        const StartVector start = start_vector(deck, batch, previous, env);
        auto geometry = std::make_shared<const BatchGeometry>(
            make_batch_geometry(deck, index, start.vector, catalog, env, predictor));
        run.geometry = geometry->marks;
        run.start_vector = start.vector;
        ProblemOptions problem_options;
        if (options.progress) {
            problem_options.on_iteration = [&options, index, batches = deck.batches.size()](
                                               Method method, const estimation::IterationProgress& it) {
                options.progress({index, batches, method, it});
            };
        }
        const BatchProblem problem(std::move(geometry), previous, problem_options);
        for (const MethodProblem& method : problem.methods()) run.solutions.push_back(method.solve());
        judge_solutions(run, deck, batch, start, env.trajectory != nullptr);
        if (batch.onboard) run.onboard = onboard_comparison(batch, run, start.vector, env, predictor);
        if (env.trajectory && !batch.marks.empty()) {
            // The force model's prediction from the file's state at the epoch of the vector the
            // batch starts from (its own, or the previous batch's solved one), against the file.
            const double epoch_tt_s = start.vector.epoch_tt_s;
            const deck::TimeSpan span = batch_arc_span(batch, epoch_tt_s);
            const astro::FileReference reference(env.trajectory, epoch_tt_s, span.first_tt_s, span.last_tt_s,
                                                 env, predictor);
            std::vector<double> times;
            times.reserve(batch.marks.size());
            for (const deck::Mark& m : batch.marks) times.push_back(m.time.tt_s);
            run.trajectory_drift = reference.drift(times);
        }
    } catch (const Error& e) {
        run.error = e.what();
    }
    return run;
}

ProcessResult process_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                           const ProcessOptions& options) {
    ProcessResult result;
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    result.ephemeris_description = env.ephemeris->describe();
    if (env.trajectory) {
        result.trajectory_description = env.trajectory->description();
        result.trajectory_path = env.trajectory->path();
    }
    const double brcs_year = deck_brcs_year(deck);
    BatchCarry carry;
    for (std::size_t b = 0; b < deck.batches.size(); ++b) {
        BatchRun run = process_batch(deck, b, carry, catalog, env, options);
        run.brcs_year = brcs_year;
        carry = run.ok() ? BatchCarry::of(run.solutions) : BatchCarry{};
        result.batches.push_back(std::move(run));
    }
    return result;
}

}  // namespace starhorizon::processing
