// One batch problem (batch_problem.hpp): a batch, the batch before it and the settings turned
// into what the estimator needs.

#include "starhorizon/processing/batch_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/constants.hpp"

namespace starhorizon::processing {

namespace {

const std::shared_ptr<const astro::SolarSystemEphemeris>& bundled_ephemeris() {
    static const auto bundled =
        std::make_shared<const astro::SolarSystemEphemeris>(astro::SolarSystemEphemeris::bundled());
    return bundled;
}

Apriori apriori_from_card(const deck::AprioriCard& card) {
    return {card.h_km, card.bias_mrad, card.sigma_h_km, card.sigma_bias_mrad, card.rho};
}

// A batch's a priori (h, bT): its APRIORI card, or for APRIORI PREVIOUS the previous batch's
// final state of the method the card names (its last when it names none), in the card's terms.
Apriori batch_apriori(const deck::Batch& batch, const BatchCarry& previous) {
    if (!batch.apriori.from_previous) return apriori_from_card(batch.apriori);
    if (const State* s = previous.find(batch.apriori.previous_method)) return apriori_of(*s);
    throw Error(
        ErrorCode::bad_input,
        "batch " + batch.name + ": APRIORI PREVIOUS" +
            (batch.apriori.previous_method ? " " + std::to_string(batch.apriori.previous_method) : "") +
            ", but the previous batch has no solution of that method");
}

bool same_vector(const astro::CsmVector& a, const astro::CsmVector& b) {
    return a.epoch_tt_s == b.epoch_tt_s && a.central_body == b.central_body && a.brcs.r_km == b.brcs.r_km &&
           a.brcs.v_km_s == b.brcs.v_km_s;
}

StartVector start_from(const astro::CsmVector& deck_vector, const std::optional<astro::Matrix6>& covariance,
                       const deck::Batch& batch, const BatchCarry& previous) {
    StartVector out{deck_vector, covariance, std::nullopt};
    if (!batch.apriori.from_previous) return out;
    if (const State* s = previous.find(batch.apriori.previous_method); s != nullptr && s->solves_vector()) {
        // The solved vector whole: its epoch too, which with a trajectory file and no VECTOR
        // card is the previous batch's first mark, not this batch's.
        out.vector = s->vector();
        out.covariance = s->vector_covariance();
        out.carried = *s;
    }
    return out;
}

// The a priori over the full state: x0 = (h0, bT0, the start vector); B0 the carried joint
// covariance when the vector comes from an earlier solution, else block-diagonal (the APRIORI
// card's and VECSIGMA/VECCOV's).
// The covariance before any mark goes along: an APRIORI PREVIOUS batch takes the previous
// state's (its (h, bT) block, or whole with the carried vector).
State full_apriori(const Apriori& horizon, const StartVector& start, const deck::Batch& batch,
                   const BatchCarry& previous) {
    State s = apriori_state(horizon, start.vector, start.covariance.value_or(astro::Matrix6::Zero()));
    if (start.carried) {
        s.covariance = start.carried->covariance;
        s.covariance_without_marks = start.carried->covariance_without_marks;
    } else if (batch.apriori.from_previous) {
        if (const State* p = previous.find(batch.apriori.previous_method))
            s.covariance_without_marks.topLeftCorner<2, 2>() =
                p->covariance_without_marks.topLeftCorner<2, 2>();
    }
    const deck::SolveSet& solve = batch.solve;
    s.solved.fill(false);
    for (const int i : solved_indices(solve)) s.solved[static_cast<std::size_t>(i)] = true;
    return s;
}

// The arc of a batch's navigation model from its start vector; with a trajectory file, the file as
// the vector's reference (its Phi predicted once, from the file's state at the vector's epoch).
NavigationArc arc_of(const BatchGeometry& g, const StartVector& start) {
    const deck::TimeSpan span = batch_arc_span(*g.batch, start.vector.epoch_tt_s);
    NavigationArc arc{span.first_tt_s, span.last_tt_s, g.environment, g.predictor, nullptr};
    if (g.environment.trajectory) {
        arc.reference = std::make_shared<const astro::FileReference>(
            g.environment.trajectory, start.vector.epoch_tt_s, span.first_tt_s, span.last_tt_s, g.environment,
            g.predictor);
    }
    return arc;
}

// Each mark's c_j = dm_j/dX0 at the a priori along the start vector (the navigation model's
// partials through the state transition matrix): with P_X, what residual editing judges a residual
// against besides the noise (EditingRule::considered_partials). 0 for a mark the model cannot
// evaluate.
std::vector<Eigen::RowVectorXd> considered_partials(const BatchGeometry& g, const StartVector& start,
                                                    Method method, const geometry::Ellipsoid& reference,
                                                    const State& apriori,
                                                    const geometry::NewtonSettings& newton) {
    const NavigationModel model(reference, g.batch->body, *g.marks, method, apriori,
                                arc_of(g, StartVector{start.vector, std::nullopt, std::nullopt}), true,
                                newton);
    const Eigen::VectorXd x = apriori.solved_values();
    std::vector<Eigen::RowVectorXd> out(g.marks->size(), Eigen::RowVectorXd::Zero(6));
    for (std::size_t j = 0; j < out.size(); ++j) {
        try {
            out[j] = model.dm_dx0(x, j);
        } catch (const Error&) {
            // not evaluated here: the mark is not in the sums either
        }
    }
    return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The deck's settings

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

astro::CsmVector deck_vector(const deck::Deck& deck, const deck::Batch& batch,
                             const astro::PredictorEnvironment& env) {
    if (!env.trajectory) return deck_vector(deck);
    // The file's state at the VECTOR card's epoch, else at the batch's first mark.
    const double epoch_tt_s =
        deck.vector.given || batch.marks.empty() ? deck.vector.epoch.tt_s : batch.marks.front().time.tt_s;
    return astro::file_vector(*env.trajectory, epoch_tt_s, env);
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

std::shared_ptr<const astro::TrajectoryFile> deck_trajectory(const deck::Deck& deck) {
    if (!deck.trajectory_path) return nullptr;
    const std::string card = deck.trajectory_card > 0
                                 ? "card " + std::to_string(deck.trajectory_card) + " (TRAJECTORY)"
                                 : "trajectory";
    std::shared_ptr<const astro::TrajectoryFile> file;
    try {
        file = astro::read_trajectory_file(*deck.trajectory_path);
    } catch (const Error& e) {
        // The file is the deck's input: name its card (a missing or bad file is bad input).
        throw Error(ErrorCode::bad_input, deck.source + ": " + card + ": " + e.what());
    }
    // Every instant the deck reads the file at, covered: nothing is extrapolated.
    const auto covered = [&](double tt_s, const std::string& what) {
        if (astro::covers(*file, astro::tdb_from_tt(tt_s))) return;
        throw Error(ErrorCode::bad_input,
                    deck.source + ": " + what + " at " + astro::format_utc(tt_s) +
                        " is outside the trajectory file '" + file->path() + "' (" +
                        (deck.trajectory_card > 0 ? "TRAJECTORY card " + std::to_string(deck.trajectory_card)
                                                  : "the scenario's trajectory") +
                        "), which covers " + astro::describe_coverage(*file) + ": nothing is extrapolated");
    };
    if (deck.vector.given) {
        const std::string vector_card =
            deck.vector.card > 0 ? "card " + std::to_string(deck.vector.card) + " (VECTOR)" : "the vector";
        if (deck.vector.body != file->center()) {
            throw Error(ErrorCode::bad_input,
                        deck.source + ": " + vector_card + ": the vector's body is the " +
                            astro::to_string(deck.vector.body) + ", but the trajectory file '" +
                            file->path() + "' gives the CSM relative to the " +
                            astro::to_string(file->center()));
        }
        covered(deck.vector.epoch.tt_s, vector_card + ": the epoch");
    }
    for (const deck::Batch& batch : deck.batches) {
        for (const deck::Mark& mark : batch.marks)
            covered(mark.time.tt_s, "card " + std::to_string(mark.card) + ": the mark");
        if (batch.vector_at) {
            covered(batch.vector_at->tt_s,
                    "card " + std::to_string(batch.solve_card) + " (SOLVE): the report epoch after AT");
        }
    }
    return file;
}

astro::PredictorEnvironment deck_environment(const deck::Deck& deck, const ProcessOptions& options) {
    astro::PredictorEnvironment env;
    env.ephemeris = deck_ephemeris(deck, options);
    env.brcs_from_gcrs = astro::brcs_from_gcrs(deck_brcs_year(deck));
    env.dut1_s = deck.dut1_s;
    env.trajectory = deck_trajectory(deck);
    return env;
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

std::vector<int> solved_indices(const deck::SolveSet& solve) {
    std::vector<int> out;
    if (solve.h) out.push_back(index_h);
    if (solve.bias) out.push_back(index_bias);
    if (solve.vector) {
        for (int i = index_vector; i < state_size; ++i) out.push_back(i);
    }
    return out;
}

std::vector<estimation::Parameter> solve_parameters(const deck::SolveSet& solve) {
    std::vector<estimation::Parameter> out;
    for (const int i : solved_indices(solve)) out.push_back(state_parameters()[static_cast<std::size_t>(i)]);
    return out;
}

// ---------------------------------------------------------------------------------------------
// The carry, the start vector and the geometry

BatchCarry BatchCarry::of(const std::vector<Solution>& solutions) {
    BatchCarry carry;
    for (const Solution& s : solutions) {
        if (s.ok()) carry.states.emplace_back(s.method, s.state());
    }
    return carry;
}

const State* BatchCarry::find(int method) const {
    for (auto it = states.rbegin(); it != states.rend(); ++it) {
        if (method == 0 || static_cast<int>(it->first) == method) return &it->second;
    }
    return nullptr;
}

StartVector start_vector(const deck::Deck& deck, const deck::Batch& batch, const BatchCarry& previous,
                         const astro::PredictorEnvironment& env) {
    return start_from(deck_vector(deck, batch, env), deck.vector_covariance, batch, previous);
}

BatchGeometry make_batch_geometry(const deck::Deck& deck, std::size_t index, const astro::CsmVector& vector,
                                  const astro::StarCatalog& catalog, const astro::PredictorEnvironment& env,
                                  const astro::PredictorSettings& predictor) {
    BatchGeometry g;
    g.batch = std::make_shared<const deck::Batch>(deck.batches.at(index));
    g.index = index;
    g.vector = vector;
    g.environment = env;
    g.predictor = predictor;
    g.deck_vector = deck_vector(deck, *g.batch, env);
    g.deck_vector_covariance = deck.vector_covariance;
    g.marks = std::make_shared<const std::vector<MarkGeometry>>(
        batch_geometry(deck, *g.batch, vector, env, predictor, catalog));
    return g;
}

// ---------------------------------------------------------------------------------------------
// The problem

BatchProblem::BatchProblem(std::shared_ptr<const BatchGeometry> geometry, const BatchCarry& previous,
                           const ProblemOptions& options, const std::vector<MarkReading>& readings)
    : geometry_(std::move(geometry)) {
    const BatchGeometry& g = *geometry_;
    const deck::Batch& batch = *g.batch;
    const std::vector<MarkGeometry>& marks = *g.marks;
    if (!readings.empty() && readings.size() != marks.size()) {
        throw Error(ErrorCode::invalid_argument, "a batch problem's readings must be one a mark");
    }
    start_ = start_from(g.deck_vector, g.deck_vector_covariance, batch, previous);
    const Apriori horizon = batch_apriori(batch, previous);
    const bool resighted = !same_vector(start_.vector, g.vector);
    const bool default_solve = batch.solve.is_default();
    const geometry::Ellipsoid reference = options.estimator_reference.value_or(batch_reference(batch));

    // The marks as the (h, bT) model reads them: the readings, and re-sighted from the start
    // vector's trajectory when it is not the geometry's.
    auto inputs = std::make_shared<std::vector<MarkInput>>();
    // ... and as the navigation model reads them: the geometry, with the readings' sextant line
    // aberrated back to the apparent one the sextant sees, unit(U' + V/c).
    std::vector<MarkGeometry> measured;
    if (default_solve) {
        std::unique_ptr<const astro::CsmTrajectory> csm;
        if (resighted) {
            const deck::TimeSpan span = batch_arc_span(batch, start_.vector.epoch_tt_s);
            csm = trajectory_of(start_.vector, span.first_tt_s, span.last_tt_s, g.environment, g.predictor);
        }
        inputs->reserve(marks.size());
        for (std::size_t j = 0; j < marks.size(); ++j) {
            MarkInput in = marks[j].input;
            if (!readings.empty()) {
                in.measured_rad = readings[j].measured_rad;
                if (readings[j].u_landmark) in.u_landmark = readings[j].u_landmark;
            }
            if (csm) in.sighting = sighting_along(marks[j], *csm, batch.body);
            inputs->push_back(std::move(in));
        }
    } else if (!readings.empty()) {
        measured = marks;
        for (std::size_t j = 0; j < measured.size(); ++j) {
            MarkGeometry& m = measured[j];
            m.input.measured_rad = readings[j].measured_rad;
            if (readings[j].u_landmark) {
                m.landmark_los_brcs = (m.body_fixed_from_brcs.transpose() * *readings[j].u_landmark +
                                       m.csm_brcs.v_km_s / constants::speed_of_light_km_s)
                                          .normalized();
            }
        }
    }

    const std::vector<Method> methods = batch_methods(batch);
    const NavigationArc arc = default_solve ? NavigationArc{} : arc_of(g, start_);
    for (std::size_t k = 0; k < methods.size(); ++k) {
        MethodProblem p;
        p.method_ = methods[k];
        p.horizon_apriori_ = horizon;
        p.apriori_ = full_apriori(horizon, start_, batch, previous);
        p.settings_ = estimator_settings(
            batch.iterations, batch.trunnion_sigma_mrad, solved_indices(batch.solve),
            estimation::EditingRule::with(batch.edit_k.has_value(), batch.edit_k.value_or(4.0)));
        p.settings_.evaluate_final_residuals = options.final_residuals;
        // km and km/s: the condition of the information, not of the units.
        p.settings_.scale_normal = !default_solve;
        if (options.on_iteration) {
            p.settings_.on_iteration = [report = options.on_iteration, method = p.method_](
                                           const estimation::IterationProgress& it) { report(method, it); };
        }
        if (start_.covariance && !batch.solve.vector && options.consider_covariance)
            p.considered_ = ConsideredVector{*start_.covariance};
        const bool shared = options.shared && !start_.carried;
        if (start_.covariance && !batch.solve.vector && batch.edit_k) {
            // Editing judges each residual with the considered vector's part of its scatter.
            p.settings_.editing.considered_covariance = *start_.covariance;
            if (shared && k < options.shared->considered_partials.size() &&
                !options.shared->considered_partials[k].empty()) {
                p.settings_.editing.considered_partials = options.shared->considered_partials[k];
            } else {
                p.settings_.editing.considered_partials =
                    considered_partials(g, start_, p.method_, reference, p.apriori_, options.newton);
            }
        }
        if (default_solve) {
            auto estimator = std::make_shared<StarHorizonEstimator>(reference, inputs, p.method_, p.settings_,
                                                                    options.newton);
            if (shared && k < options.shared->prefit.size() && options.shared->prefit[k])
                estimator->share_observations(options.shared->prefit[k]);
            p.fixed_ = std::move(estimator);
            p.geometry_ = geometry_;
            p.vector_ = start_.vector;
            p.reference_ = reference;
            p.newton_ = options.newton;
        } else {
            auto model = std::make_shared<NavigationModel>(
                reference, batch.body, readings.empty() ? marks : measured, p.method_, p.apriori_, arc,
                start_.covariance.has_value(), options.newton);
            model->freeze_partials(options.freeze_partials);
            if (batch.solve.vector && options.vector_at) {
                if (batch.vector_at) {
                    p.report_epoch_.emplace(VectorEpochSource::solve_card, batch.vector_at->tt_s);
                } else if (start_.carried && !batch.marks.empty()) {
                    p.report_epoch_.emplace(VectorEpochSource::last_mark, batch.marks.back().time.tt_s);
                }
            }
            if (shared && k < options.shared->arcs.size() && options.shared->arcs[k])
                model->share_arc(options.shared->arcs[k]);
            p.navigation_ = std::move(model);
        }
        methods_.push_back(std::move(p));
    }
}

std::shared_ptr<const SharedComputations> BatchProblem::share() const {
    auto shared = std::make_shared<SharedComputations>();
    for (const MethodProblem& p : methods_) {
        shared->prefit.emplace_back();
        shared->arcs.emplace_back();
        shared->considered_partials.push_back(p.settings_.editing.considered_partials);
        if (p.fixed_ && p.method_ == Method::trunnion) {
            shared->prefit.back() = std::make_shared<const estimation::ObservationsAtAltitude>(
                p.fixed_->model().observations_at(p.apriori_.h_km()));
        } else if (p.navigation_) {
            shared->arcs.back() = p.navigation_->predicted(astro::stacked(start_.vector.brcs));
        }
    }
    return shared;
}

std::vector<estimation::Parameter> MethodProblem::parameters() const {
    std::vector<estimation::Parameter> out;
    for (const int i : apriori_.solved_indices())
        out.push_back(state_parameters()[static_cast<std::size_t>(i)]);
    return out;
}

Solution MethodProblem::solve() const {
    Solution s =
        fixed_ ? fixed_->run(apriori_) : estimate_navigation(*navigation_, settings_, apriori_, considered_);
    if (fixed_ && considered_ && s.ok() && !s.final_iteration().residuals.empty()) {
        // dm_j/dX0 from the state transition matrix along the start vector's trajectory, at the
        // solution (navigation.hpp: the geometry partials chained with Phi, the aberrations with them).
        const BatchGeometry& g = *geometry_;
        const NavigationModel model(reference_, g.batch->body, *g.marks, method_, s.state(),
                                    arc_of(g, StartVector{vector_, std::nullopt, std::nullopt}), true,
                                    newton_);
        const Eigen::VectorXd x = Eigen::Vector2d(s.state().h_km(), s.state().bias_mrad());
        const std::vector<MarkResidual>& table = s.final_iteration().residuals;
        std::vector<Eigen::RowVectorXd> rows(table.size(), Eigen::RowVectorXd::Zero(6));
        for (std::size_t j = 0; j < table.size(); ++j) {
            if (!table[j].evaluated()) continue;
            try {
                rows[j] = model.dm_dx0(x, j);
            } catch (const Error&) {
                // not evaluated here: no sensitivity for that mark (it is not in the sums either)
            }
        }
        const auto prior = estimation::Prior<2>::from_covariance(
            Eigen::Vector2d(apriori_.h_km(), apriori_.bias_mrad()), apriori_.horizon_covariance());
        s.consider = consider_vector<2>(s, apriori_, prior, rows, considered_->covariance);
    }
    if (navigation_ && report_epoch_ && s.ok() && report_epoch_->second != s.state().epoch_tt_s) {
        try {
            s.vector_at =
                vector_at_epoch(s.state(), navigation_->arc(), report_epoch_->second, report_epoch_->first);
        } catch (const Error& e) {
            throw Error(e.code(), std::string(report_epoch_->first == VectorEpochSource::solve_card
                                                  ? "the SOLVE card's report epoch (VECTOR AT)"
                                                  : "the solved vector at the batch's last mark") +
                                      ": " + e.what());
        }
    }
    // A consider covariance that is not finite is no result.
    if (s.ok() && s.consider &&
        !(s.consider->with_vector.covariance.allFinite() && s.consider->sensitivity.allFinite())) {
        s.failure = "the consider covariance (VECSIGMA/VECCOV through the predictor) is not finite";
        s.failure_kind = estimation::FailureKind::non_finite;
    }
    return s;
}

namespace {

// The normal equations of a model at the a priori x0 (over the solved parameters): P and each
// mark's information w a' P a.
template <int N>
AprioriInformation information_at(const estimation::MeasurementModel<N>& model,
                                  const estimation::Prior<N>& prior,
                                  const estimation::EstimatorSettings& settings, const State& apriori) {
    AprioriInformation out;
    const std::vector<int> idx = apriori.solved_indices();
    const bool h_solved = apriori.solved[index_h];
    const std::vector<estimation::Residual<N>> obs =
        estimation::BayesEstimator<N>(settings).evaluate(model, prior.x0);
    const std::optional<estimation::Matrix<N>> inverse =
        estimation::invert_normal<N>(estimation::normal_equations(obs, prior, prior.x0).normal,
                                     settings.min_reciprocal_condition, nullptr, settings.scale_normal);
    if (inverse) {
        out.planned = iterate_state(apriori, prior.x0, *inverse);
    } else {
        out.failure =
            "the normal matrix is singular: " +
            std::string(idx == std::vector<int>{index_h, index_bias} ? "h and bT are"
                                                                     : "the solved parameters are") +
            " not separable from these sightings; give a priori sigmas";
    }
    for (const estimation::Residual<N>& r : obs) {
        MarkResidual m;
        m.used = r.used;
        m.rejection = r.rejection;
        m.weight = r.weight;
        double information = 0.0;
        if (r.evaluated()) {
            const estimation::Vector<N> a = r.partials.transpose();
            m.dm_dh_mrad_per_km = h_solved ? a(0) : 0.0;
            if (inverse && r.used) information = r.weight * a.dot(*inverse * a);
        }
        out.marks.push_back(std::move(m));
        out.information.push_back(information);
    }
    return out;
}

}  // namespace

AprioriInformation MethodProblem::information_at_apriori() const {
    if (fixed_) {
        const auto prior = estimation::Prior<2>::from_covariance(
            Eigen::Vector2d(apriori_.h_km(), apriori_.bias_mrad()), apriori_.horizon_covariance());
        return information_at<2>(fixed_->model(), prior, settings_, apriori_);
    }
    const auto prior = estimation::Prior<Eigen::Dynamic>::from_covariance(apriori_.solved_values(),
                                                                          apriori_.solved_covariance());
    return information_at<Eigen::Dynamic>(*navigation_, prior, settings_, apriori_);
}

}  // namespace starhorizon::processing
