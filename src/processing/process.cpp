#include "starhorizon/processing/process.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/aberration.hpp"
#include "starhorizon/geometry/optics.hpp"
#include "starhorizon/processing/navigation.hpp"

namespace starhorizon {

namespace {

const std::shared_ptr<const astro::SolarSystemEphemeris>& bundled_ephemeris() {
    static const auto bundled =
        std::make_shared<const astro::SolarSystemEphemeris>(astro::SolarSystemEphemeris::bundled());
    return bundled;
}

// dm_j/dX0 from the state transition matrix (navigation.hpp: the geometry partials chained
// with Phi, the aberrations with them), then the consider covariance of every solution.
// `apriori_cross`: the a priori (h, bT) and the vector from one earlier estimate, their cross
// covariance (estimation::consider_covariance).
void add_consider_covariance(BatchRun& run, const deck::Batch& batch, const astro::CsmVector& vector,
                             const NavigationArc& arc, const Eigen::Matrix<double, 6, 6>& covariance,
                             const std::optional<Eigen::Matrix<double, 2, 6>>& apriori_cross) {
    for (EstimateResult& est : run.solutions) {
        if (!est.ok()) continue;
        const IterationRecord& last = est.final_iteration();
        const NavigationModel model(run.reference, batch.body, run.marks, est.method, deck::SolveSet{},
                                    {last.solution.h_km, last.solution.bias_mrad, vector}, arc, true);
        const Eigen::VectorXd x = Eigen::Vector2d(last.solution.h_km, last.solution.bias_mrad);
        std::vector<Eigen::Matrix<double, 1, 6>> dm_dx0(run.marks.size(),
                                                        Eigen::Matrix<double, 1, 6>::Zero());
        for (std::size_t j = 0; j < run.marks.size(); ++j) {
            if (j >= last.observations.size() || !last.observations[j].evaluated()) continue;
            try {
                dm_dx0[j] = model.dm_dx0(x, j);
            } catch (const Error&) {
                // not evaluated here: no sensitivity for that mark (it is not in the sums either)
            }
        }
        est.consider = consider_covariance(est, dm_dx0, covariance, apriori_cross);
    }
}

// A consider covariance that is not finite is no result; then the verdict on every solution.
void judge_solutions(BatchRun& run, const deck::Batch& batch) {
    QualityContext context;
    context.body = batch.body;
    for (const MarkGeometry& m : run.marks) {
        context.cards.push_back(m.card);
        context.ranges_km.push_back(m.csm_brcs.r_km.norm());
    }
    for (EstimateResult& est : run.solutions) {
        if (est.ok() && est.consider &&
            !(est.consider->with_vector.covariance.allFinite() && est.consider->sensitivity.allFinite())) {
            est.failure = "the consider covariance (VECSIGMA/VECCOV through the predictor) is not finite";
            est.failure_kind = FailureKind::non_finite;
        }
        run.verdicts.push_back(assess(est, context));
    }
}

}  // namespace

Apriori apriori_from_card(const deck::AprioriCard& card) {
    return {card.h_km, card.bias_mrad, card.sigma_h_km, card.sigma_bias_mrad, card.rho};
}

Apriori apriori_from_solution(const Solution& s) {
    return {s.h_km, s.bias_mrad, s.sigma_h_km, s.sigma_bias_mrad, s.rho};
}

std::vector<Method> batch_methods(const deck::Batch& batch) {
    switch (batch.methods) {
        case deck::MethodSelection::trunnion:
            return {Method::trunnion};
        case deck::MethodSelection::line_of_sight:
            return {Method::line_of_sight};
        case deck::MethodSelection::both:
            return {Method::trunnion, Method::line_of_sight};
    }
    return {};
}

Apriori batch_apriori(const deck::Batch& batch, const std::vector<MethodSolution>& previous) {
    if (!batch.apriori.from_previous) return apriori_from_card(batch.apriori);
    for (auto it = previous.rbegin(); it != previous.rend(); ++it) {
        if (batch.apriori.previous_method == 0 ||
            static_cast<int>(it->method) == batch.apriori.previous_method) {
            return apriori_from_solution(it->solution);
        }
    }
    throw Error(
        ErrorCode::bad_input,
        "batch " + batch.name + ": APRIORI PREVIOUS" +
            (batch.apriori.previous_method ? " " + std::to_string(batch.apriori.previous_method) : "") +
            ", but the previous batch has no solution of that method");
}

EstimatorSettings batch_estimator_settings(const deck::Batch& batch, Method method) {
    EstimatorSettings settings;
    settings.method = method;
    settings.iterations = batch.iterations;
    settings.trunnion_sigma_mrad = batch.trunnion_sigma_mrad;
    if (batch.edit_k) {
        settings.editing.enabled = true;
        settings.editing.k = *batch.edit_k;
    }
    return settings;
}

astro::PredictorEnvironment deck_environment(const deck::Deck& deck, const ProcessOptions& options) {
    astro::PredictorEnvironment env;
    env.ephemeris = deck_ephemeris(deck, options);
    env.brcs_from_gcrs = astro::brcs_from_gcrs(deck_brcs_year(deck));
    env.dut1_s = deck.dut1_s;
    return env;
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

double deck_brcs_year(const deck::Deck& deck) {
    if (deck.brcs_year) return *deck.brcs_year;
    double first = std::numeric_limits<double>::infinity();
    for (const auto& batch : deck.batches) {
        const deck::TimeSpan span = deck::batch_span(batch);
        if (!span.empty()) first = std::min(first, span.first_tt_s);
    }
    if (!std::isfinite(first)) first = deck.vector.epoch.tt_s;
    return astro::nearest_besselian_year(first);
}

astro::CsmVector deck_vector(const deck::Deck& deck) {
    astro::CsmVector v;
    v.epoch_tt_s = deck.vector.epoch.tt_s;
    v.central_body = deck.vector.body;
    v.brcs.r_km = deck.vector.r_er * deck.earth_radius_unit_km;
    v.brcs.v_km_s = deck.vector.v_er_per_hr * (deck.earth_radius_unit_km / 3600.0);
    return v;
}

geometry::Ellipsoid batch_reference(const deck::Batch& batch) {
    return {batch.ellipsoid.a_km, batch.ellipsoid.b_km, batch.ellipsoid.c_km};
}

std::shared_ptr<const astro::SolarSystemEphemeris> deck_ephemeris(const deck::Deck& deck,
                                                                  const ProcessOptions& options) {
    if (options.ephemeris) return options.ephemeris;
    if (deck.ephemeris_path) {
        try {
            auto ephemeris = std::make_shared<const astro::SolarSystemEphemeris>(*deck.ephemeris_path);
            // The records the deck will use, checked now: a corrupted one is the card's error.
            const deck::TimeSpan span = deck::deck_span(deck);
            ephemeris->check_records(span.first_tt_s - astro::seconds_per_day,
                                     span.last_tt_s + astro::seconds_per_day);
            return ephemeris;
        } catch (const Error& e) {
            // The file is the deck's input: name its card (a missing or bad file is bad input).
            throw Error(ErrorCode::bad_input, deck.source + ": card " + std::to_string(deck.ephemeris_card) +
                                                  " (EPHEMERIS): " + e.what());
        }
    }
    return bundled_ephemeris();
}

MarkSighting deck_sighting(const deck::Mark& mark, const astro::StarCatalog& catalog) {
    const astro::Star* star = catalog.find(mark.star);
    if (star == nullptr) {
        throw Error(ErrorCode::bad_input,
                    "card " + std::to_string(mark.card) + ": unknown star '" + mark.star + "'");
    }
    MarkSighting s;
    s.card = mark.card;
    s.tt_s = mark.time.tt_s;
    s.star = *star;
    s.horizon = mark.horizon;
    s.trunnion_rad = mark.trunnion_rad;
    s.weight_k = mark.weight;
    if (mark.optics) s.optics = MarkSighting::Optics{mark.optics->shaft_rad, mark.optics->gimbals};
    return s;
}

SextantMount deck_mount(const deck::Deck& deck) {
    return {deck.refsmmat, deck.shaft_offset_rad};
}

MarkGeometry mark_geometry(const deck::Deck& deck, const deck::Batch& batch, const deck::Mark& mark,
                           const astro::CsmEphemeris& csm, const astro::StarCatalog& catalog) {
    return mark_geometry(deck_sighting(mark, catalog), batch.body, deck_mount(deck), csm);
}

MarkGeometry mark_geometry(const MarkSighting& sighting, astro::Body body, const SextantMount& mount,
                           const astro::CsmEphemeris& csm) {
    const astro::PredictorEnvironment& env = csm.environment();
    const Eigen::Matrix3d& brcs_from_gcrs = env.brcs_from_gcrs;
    const double t = sighting.tt_s;
    const astro::Star& star = sighting.star;
    MarkGeometry g;
    g.card = sighting.card;
    g.tt_s = t;
    g.star_code = star.code;
    g.star_name = star.name;
    g.horizon = sighting.horizon;
    g.csm_brcs = csm.state_brcs(body, t);

    // The star at the date for an observer at the CSM (parallax), aberrated by the CSM's velocity
    // relative to the barycentre, Vsp + V (69-FM-326 eq. 19).
    const astro::StateVector body_bary =
        env.ephemeris->state(astro::solar_body(body), astro::SolarBody::solar_system_barycenter, t);
    const Eigen::Vector3d observer_bary_km = body_bary.r_km + brcs_from_gcrs.transpose() * g.csm_brcs.r_km;
    const Eigen::Vector3d um_brcs =
        brcs_from_gcrs * astro::star_direction_gcrs(star, t, observer_bary_km, brcs_from_gcrs);
    g.u_star_catalog_brcs = um_brcs;
    g.v_body_barycentric_brcs_km_s = brcs_from_gcrs * body_bary.v_km_s;
    g.u_star_brcs =
        geometry::apparent_star_direction(um_brcs, g.v_body_barycentric_brcs_km_s, g.csm_brcs.v_km_s);

    const Eigen::Matrix3d theta = csm.body_fixed_from_brcs(body, t);
    g.body_fixed_from_brcs = theta;
    g.input.sighting.r_vehicle_km = theta * g.csm_brcs.r_km;
    g.input.sighting.v_vehicle_km_s = theta * g.csm_brcs.v_km_s;
    g.input.sighting.u_star = theta * g.u_star_brcs;
    g.input.sighting.horizon = sighting.horizon;
    g.input.measured_rad = sighting.trunnion_rad;
    g.input.weight_k = sighting.weight_k;

    // Sextant lines of sight: v_brcs = refsmmat' * nb_from_sm' * v_nb (docs/model.md §5).
    if (sighting.optics && mount.refsmmat) {
        const Eigen::Matrix3d brcs_from_nb =
            mount.refsmmat->transpose() * geometry::nb_from_sm(sighting.optics->gimbals).transpose();
        const double eps = mount.shaft_offset_rad;
        g.star_los_brcs =
            brcs_from_nb * geometry::star_los_nb({sighting.optics->shaft_rad, sighting.trunnion_rad}, eps);
        g.landmark_los_brcs = brcs_from_nb * geometry::landmark_los_nb(eps);
        // The landmark line is an apparent direction (the CSM moves): method 2's plane takes the
        // geometric one, unit(U' - V/c) to first order (a (v/c)^2 ~ 1e-10 rad approximation).
        g.input.u_landmark =
            theta * (*g.landmark_los_brcs - g.csm_brcs.v_km_s / constants::speed_of_light_km_s).normalized();
        // SFOV and NROT, the sextant's diagnostics: they depend on the geometry, not on the state.
        const Eigen::Vector3d un =
            theta * brcs_from_nb * geometry::measurement_plane_normal_nb(sighting.optics->shaft_rad, eps);
        g.sfov_deg = geometry::star_fov_error_rad(g.input.sighting.u_star, un) * constants::rad_to_deg;
        try {
            g.nrot_deg = geometry::normal_rotation_error_rad(g.input.sighting.u_star,
                                                             g.input.sighting.r_vehicle_km, un) *
                         constants::rad_to_deg;
        } catch (const Error&) {
            g.nrot_deg.reset();  // star along the radius: no vertical plane
        }
    }
    return g;
}

std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog) {
    return batch_geometry(deck, batch, deck_vector(deck), env, predictor, catalog);
}

deck::TimeSpan batch_arc_span(const deck::Batch& batch, double epoch_tt_s) {
    deck::TimeSpan span = deck::batch_span(batch);
    if (span.empty()) span.add(epoch_tt_s);
    return span;
}

BatchVector batch_vector(const deck::Deck& deck, const deck::Batch& batch,
                         const std::vector<MethodSolution>& previous) {
    BatchVector out{deck_vector(deck), deck.vector_covariance, false, std::nullopt};
    if (!batch.apriori.from_previous) return out;
    for (auto it = previous.rbegin(); it != previous.rend(); ++it) {
        if (batch.apriori.previous_method == 0 ||
            static_cast<int>(it->method) == batch.apriori.previous_method) {
            if (it->vector) {
                out.vector.brcs = it->vector->solved;
                out.covariance = it->vector->covariance;
                out.joint_covariance = it->vector->joint_covariance;
                out.from_previous = true;
            }
            break;
        }
    }
    return out;
}

std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::CsmVector& vector,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog) {
    const deck::TimeSpan span = batch_arc_span(batch, vector.epoch_tt_s);
    const astro::CsmEphemeris csm(vector, span.first_tt_s, span.last_tt_s, env, predictor);
    std::vector<MarkGeometry> marks;
    marks.reserve(batch.marks.size());
    for (const auto& mark : batch.marks) marks.push_back(mark_geometry(deck, batch, mark, csm, catalog));
    return marks;
}

geometry::Sighting sighting_along(const MarkGeometry& mark, const astro::CsmEphemeris& csm,
                                  astro::Body body) {
    geometry::Sighting sighting = mark.input.sighting;
    const astro::StateVector s = csm.state_brcs(body, mark.tt_s);
    sighting.r_vehicle_km = mark.body_fixed_from_brcs * s.r_km;
    sighting.v_vehicle_km_s = mark.body_fixed_from_brcs * s.v_km_s;
    return sighting;
}

OnboardComparison onboard_comparison(const deck::Batch& batch, const BatchRun& run,
                                     const astro::CsmVector& start, const astro::PredictorEnvironment& env,
                                     const astro::PredictorSettings& predictor) {
    OnboardComparison c;
    c.card = batch.onboard->card;
    c.start = start;
    for (const EstimateResult& est : run.solutions) {
        if (!est.ok()) continue;
        c.ground_method = static_cast<int>(est.method);
        c.ground_h_km = est.final_iteration().solution.h_km;
        c.ground_bias_mrad = est.final_iteration().solution.bias_mrad;
        c.ground_vector = est.vector;
        break;
    }
    try {
        const deck::TimeSpan span = batch_arc_span(batch, start.epoch_tt_s);
        astro::PredictorSettings settings = predictor;
        settings.state_transition = true;
        const astro::CsmEphemeris reference(start, span.first_tt_s, span.last_tt_s, env, settings);
        std::vector<OnboardMark> marks;
        for (const MarkGeometry& g : run.marks) {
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

ProcessResult process_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                           const ProcessOptions& options) {
    ProcessResult result;
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    result.ephemeris_description = env.ephemeris->describe();
    const double brcs_year = deck_brcs_year(deck);

    for (std::size_t b = 0; b < deck.batches.size(); ++b) {
        const deck::Batch& batch = deck.batches[b];
        BatchRun run;
        run.batch_index = b;
        run.brcs_year = brcs_year;
        try {
            run.reference = batch_reference(batch);
            std::vector<MethodSolution> previous;
            if (b > 0 && result.batches[b - 1].ok()) {
                for (const auto& est : result.batches[b - 1].solutions) {
                    previous.push_back({est.method, est.final_iteration().solution, est.vector});
                }
            }
            const BatchVector start = batch_vector(deck, batch, previous);
            run.marks = batch_geometry(deck, batch, start.vector, env, options.predictor, catalog);
            const Apriori apriori = batch_apriori(batch, previous);
            if (batch.solve.is_default()) {
                std::vector<MarkInput> inputs;
                for (const MarkGeometry& m : run.marks) inputs.push_back(m.input);
                for (const Method method : batch_methods(batch)) {
                    const StarHorizonEstimator estimator(run.reference, inputs,
                                                         batch_estimator_settings(batch, method));
                    run.solutions.push_back(estimator.run(apriori));
                }
                if (start.covariance) {
                    const deck::TimeSpan span = batch_arc_span(batch, start.vector.epoch_tt_s);
                    std::optional<Eigen::Matrix<double, 2, 6>> cross;
                    if (start.joint_covariance) cross = start.joint_covariance->block<2, 6>(0, 2);
                    add_consider_covariance(run, batch, start.vector,
                                            {span.first_tt_s, span.last_tt_s, env, options.predictor},
                                            *start.covariance, cross);
                }
            } else {
                const deck::TimeSpan span = batch_arc_span(batch, start.vector.epoch_tt_s);
                const NavigationArc arc{span.first_tt_s, span.last_tt_s, env, options.predictor};
                const NavigationApriori nav_apriori = navigation_apriori(apriori, start);
                for (const Method method : batch_methods(batch)) {
                    const NavigationModel model(run.reference, batch.body, run.marks, method, batch.solve,
                                                {apriori.h_km, apriori.bias_mrad, start.vector}, arc,
                                                start.covariance.has_value());
                    run.solutions.push_back(
                        estimate_navigation(model, batch_estimator_settings(batch, method), nav_apriori));
                }
            }
            judge_solutions(run, batch);
            if (batch.onboard)
                run.onboard = onboard_comparison(batch, run, start.vector, env, options.predictor);
        } catch (const Error& e) {
            run.error = e.what();
        }
        result.batches.push_back(std::move(run));
    }
    return result;
}

}  // namespace starhorizon
