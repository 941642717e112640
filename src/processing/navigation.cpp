// Navigation from the marks (navigation.hpp): the star-horizon model over the solved parameters
// of (h, bT, X0), the trajectory re-predicted for each vector, dm/dX0 through the state
// transition matrix; and its estimate in the processor's named terms.

#include "starhorizon/processing/navigation.hpp"

#include <cmath>

#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/aberration.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon {

namespace {

const estimation::Parameter& full_parameter(int i) {
    static const estimation::Parameter all[8] = {
        {"h", "h", "km"}, {"bias", "bT", "mrad"}, {"x", "x", "km"},     {"y", "y", "km"},
        {"z", "z", "km"}, {"vx", "vx", "km/s"},   {"vy", "vy", "km/s"}, {"vz", "vz", "km/s"},
    };
    return all[i];
}

std::vector<int> solve_indices(const deck::SolveSet& solve) {
    std::vector<int> out;
    if (solve.h) out.push_back(0);
    if (solve.bias) out.push_back(1);
    if (solve.vector) {
        for (int i = 2; i < 8; ++i) out.push_back(i);
    }
    return out;
}

Vector6 stacked(const astro::StateVector& s) {
    Vector6 x;
    x << s.r_km, s.v_km_s;
    return x;
}

}  // namespace

std::vector<estimation::Parameter> solve_parameters(const deck::SolveSet& solve) {
    std::vector<estimation::Parameter> out;
    for (const int i : solve_indices(solve)) out.push_back(full_parameter(i));
    return out;
}

Eigen::Matrix3d rsw_from_brcs(const astro::StateVector& s) {
    const Eigen::Vector3d r = s.r_km.normalized();
    const Eigen::Vector3d w = s.r_km.cross(s.v_km_s).normalized();
    Eigen::Matrix3d rsw;
    rsw.row(0) = r.transpose();
    rsw.row(1) = w.cross(r).transpose();
    rsw.row(2) = w.transpose();
    return rsw;
}

NavigationModel::NavigationModel(const geometry::Ellipsoid& reference, astro::Body body,
                                 const std::vector<MarkGeometry>& marks, Method method,
                                 const deck::SolveSet& solve, NavigationState held, NavigationArc arc,
                                 bool vector_partials, const geometry::NewtonSettings& newton)
    : reference_(reference),
      body_(body),
      method_(method),
      solve_(solve),
      held_(std::move(held)),
      arc_(std::move(arc)),
      vector_partials_(vector_partials || solve.vector),
      newton_(newton),
      parameters_(solve_parameters(solve)),
      indices_(solve_indices(solve)) {
    if (indices_.empty()) throw Error(ErrorCode::invalid_argument, "the SOLVE set is empty");
    marks_.reserve(marks.size());
    for (const MarkGeometry& g : marks) {
        if (!std::isfinite(g.input.measured_rad)) {
            throw Error(ErrorCode::invalid_argument,
                        "card " + std::to_string(g.card) + ": the measured angle is not finite");
        }
        if (method == Method::line_of_sight && !g.landmark_los_brcs) {
            throw Error(
                ErrorCode::invalid_argument,
                "card " + std::to_string(g.card) + ": method 2 needs the mark's landmark line of sight");
        }
        Mark m;
        m.tt_s = g.tt_s;
        m.horizon = g.horizon;
        m.measured_rad = g.input.measured_rad;
        m.weight_k = g.input.weight_k;
        m.body_fixed_from_brcs = g.body_fixed_from_brcs;
        m.u_catalog_brcs = g.u_star_catalog_brcs;
        m.v_body_barycentric_brcs_km_s = g.v_body_barycentric_brcs_km_s;
        m.landmark_los_brcs = g.landmark_los_brcs;
        marks_.push_back(m);
    }
}

NavigationState NavigationModel::state_at(const Eigen::VectorXd& x) const {
    NavigationState s = held_;
    for (std::size_t k = 0; k < indices_.size(); ++k) {
        const int i = indices_[k];
        const double v = x(static_cast<Eigen::Index>(k));
        if (i == 0) {
            s.h_km = v;
        } else if (i == 1) {
            s.bias_mrad = v;
        } else if (i < 5) {
            s.vector.brcs.r_km(i - 2) = v;
        } else {
            s.vector.brcs.v_km_s(i - 5) = v;
        }
    }
    return s;
}

Eigen::VectorXd NavigationModel::solved(const NavigationState& state) const {
    Eigen::Matrix<double, 8, 1> full;
    full << state.h_km, state.bias_mrad, stacked(state.vector.brcs);
    Eigen::VectorXd x(static_cast<Eigen::Index>(indices_.size()));
    for (std::size_t k = 0; k < indices_.size(); ++k) x(static_cast<Eigen::Index>(k)) = full(indices_[k]);
    return x;
}

Eigen::MatrixXd NavigationModel::solved(const Eigen::Matrix<double, 8, 8>& full) const {
    const auto n = static_cast<Eigen::Index>(indices_.size());
    Eigen::MatrixXd out(n, n);
    for (Eigen::Index a = 0; a < n; ++a) {
        for (Eigen::Index b = 0; b < n; ++b) {
            out(a, b) = full(indices_[static_cast<std::size_t>(a)], indices_[static_cast<std::size_t>(b)]);
        }
    }
    return out;
}

int NavigationModel::predictions() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return predictions_;
}

std::shared_ptr<const PredictedArc> NavigationModel::predicted(const Vector6& x0) const {
    return arc_of(x0);
}

void NavigationModel::share_arc(std::shared_ptr<const PredictedArc> arc) {
    if (!arc || arc->states.size() != marks_.size() ||
        (vector_partials_ && arc->phi.size() != marks_.size())) {
        throw Error(ErrorCode::invalid_argument,
                    "a shared trajectory must hold every mark (and Phi with the partials)");
    }
    const std::lock_guard<std::mutex> lock(mutex_);
    if (freeze_) partials_arc_ = arc;
    last_arc_ = std::move(arc);
}

std::shared_ptr<const NavigationModel::Arc> NavigationModel::arc_of(const Vector6& x0) const {
    std::shared_ptr<const Arc> frozen;
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        if (last_arc_ && last_arc_->x0 == x0) return last_arc_;
        if (freeze_) frozen = partials_arc_;
    }
    astro::CsmVector vector = held_.vector;
    vector.brcs.r_km = x0.head<3>();
    vector.brcs.v_km_s = x0.tail<3>();
    astro::PredictorSettings settings = arc_.predictor;
    settings.state_transition = vector_partials_ && !frozen;
    const astro::CsmEphemeris csm(vector, arc_.first_tt_s, arc_.last_tt_s, arc_.environment, settings);
    auto arc = std::make_shared<Arc>();
    arc->x0 = x0;
    arc->states.reserve(marks_.size());
    for (const Mark& m : marks_) {
        arc->states.push_back(csm.state_brcs(body_, m.tt_s));
        if (settings.state_transition) arc->phi.push_back(csm.state_transition(m.tt_s));
    }
    if (frozen) arc->phi = frozen->phi;
    const std::lock_guard<std::mutex> lock(mutex_);
    last_arc_ = arc;
    if (freeze_ && !partials_arc_) partials_arc_ = arc;
    ++predictions_;
    return last_arc_;
}

NavigationModel::Sighted NavigationModel::sighted(const Arc& arc, std::size_t j) const {
    const Mark& m = marks_[j];
    const astro::StateVector& s = arc.states[j];
    const Eigen::Matrix3d& theta = m.body_fixed_from_brcs;
    Sighted out;
    out.sighting.r_vehicle_km = theta * s.r_km;
    out.sighting.v_vehicle_km_s = theta * s.v_km_s;
    out.sighting.u_star =
        theta * geometry::apparent_star_direction(m.u_catalog_brcs, m.v_body_barycentric_brcs_km_s, s.v_km_s);
    out.sighting.horizon = m.horizon;
    if (m.landmark_los_brcs) {
        // As mark_geometry: the geometric landmark line, unit(U' - V/c).
        out.u_landmark =
            theta * (*m.landmark_los_brcs - s.v_km_s / constants::speed_of_light_km_s).normalized();
    }
    return out;
}

geometry::ComputedObservation NavigationModel::observe(const Sighted& s, double h_km,
                                                       double bias_mrad) const {
    const double bias_rad = bias_mrad * constants::mrad_to_rad;
    return method_ == Method::trunnion
               ? geometry::computed_observation_method1(reference_, h_km, bias_rad, s.sighting, newton_)
               : geometry::computed_observation_method2(reference_, h_km, bias_rad, s.sighting,
                                                        *s.u_landmark);
}

Eigen::Matrix<double, 1, 6> NavigationModel::chain(const Arc& arc, std::size_t j, const Sighted& s,
                                                   const geometry::ComputedObservation& obs,
                                                   double h_km) const {
    const Mark& m = marks_[j];
    const astro::StateVector& state = arc.states[j];
    const geometry::GeometryPartials p =
        method_ == Method::trunnion
            ? geometry::geometry_partials_method1(reference_, h_km, s.sighting, obs)
            : geometry::geometry_partials_method2(reference_, h_km, s.sighting, *s.u_landmark, obs);
    const Eigen::Matrix3d& theta = m.body_fixed_from_brcs;
    const double c = constants::speed_of_light_km_s;
    // U = unit(UM + (Vsp + V)/c): dU/dV = (I - U U') / (c |UM + (Vsp + V)/c|).
    const Eigen::Vector3d star = m.u_catalog_brcs + (m.v_body_barycentric_brcs_km_s + state.v_km_s) / c;
    const Eigen::Vector3d u = star.normalized();
    const Eigen::Matrix3d du_dv = (Eigen::Matrix3d::Identity() - u * u.transpose()) / (c * star.norm());
    // dV_bf = theta dv, dU_bf = theta dU_brcs.
    Eigen::RowVector3d dm_dv = p.dm_dv_vehicle_rad_per_km_s * theta + p.dm_du_star * theta * du_dv;
    if (m.landmark_los_brcs) {
        // U' = unit(L' - V/c): dU'/dV = -(I - U' U'') / (c |L' - V/c|).
        const Eigen::Vector3d line = *m.landmark_los_brcs - state.v_km_s / c;
        const Eigen::Vector3d ul = line.normalized();
        const Eigen::Matrix3d dul_dv =
            -(Eigen::Matrix3d::Identity() - ul * ul.transpose()) / (c * line.norm());
        dm_dv += p.dm_du_landmark * theta * dul_dv;
    }
    Eigen::Matrix<double, 1, 6> dm_dstate;
    dm_dstate << p.dm_dr_vehicle_rad_per_km * theta, dm_dv;
    return dm_dstate * arc.phi[j] / constants::mrad_to_rad;
}

geometry::ComputedObservation NavigationModel::observation(const Eigen::VectorXd& x, std::size_t j) const {
    const NavigationState s = state_at(x);
    const auto arc = arc_of(stacked(s.vector.brcs));
    return observe(sighted(*arc, j), s.h_km, s.bias_mrad);
}

Eigen::Matrix<double, 1, 6> NavigationModel::dm_dx0(const Eigen::VectorXd& x, std::size_t j) const {
    if (!vector_partials_) {
        throw Error(ErrorCode::invalid_argument,
                    "the navigation model was made without the vector's partials");
    }
    const NavigationState s = state_at(x);
    const auto arc = arc_of(stacked(s.vector.brcs));
    const Sighted sighted_j = sighted(*arc, j);
    return chain(*arc, j, sighted_j, observe(sighted_j, s.h_km, s.bias_mrad), s.h_km);
}

void NavigationModel::evaluate(const Eigen::VectorXd& x, std::size_t j,
                               estimation::Evaluation<Eigen::Dynamic>& out) const {
    const NavigationState s = state_at(x);
    const auto arc = arc_of(stacked(s.vector.brcs));
    const Sighted sighted_j = sighted(*arc, j);
    const geometry::ComputedObservation obs = observe(sighted_j, s.h_km, s.bias_mrad);
    if (!(std::fabs(obs.dm_dh_rad_per_km) > 0.0)) {
        throw Error(ErrorCode::degenerate_geometry, "dm/dh = 0: effective height undefined");
    }
    out.computed = obs.m_rad / constants::mrad_to_rad;
    out.residual = (marks_[j].measured_rad - obs.m_rad) / constants::mrad_to_rad;
    out.partials.resize(1, static_cast<Eigen::Index>(indices_.size()));
    Eigen::Matrix<double, 1, 6> vector_row = Eigen::Matrix<double, 1, 6>::Zero();
    if (solve_.vector) vector_row = chain(*arc, j, sighted_j, obs, s.h_km);
    for (std::size_t k = 0; k < indices_.size(); ++k) {
        const int i = indices_[k];
        out.partials(static_cast<Eigen::Index>(k)) = i == 0   ? obs.dm_dh_rad_per_km / constants::mrad_to_rad
                                                     : i == 1 ? 1.0
                                                              : vector_row(i - 2);
    }
}

namespace {

template <typename Matrix>
void hold_variance(Matrix& covariance, const deck::SolveSet& solve, const Eigen::Matrix<double, 8, 8>& b0) {
    if (!solve.h && !solve.bias) {
        covariance.row(0).setZero(), covariance.row(1).setZero();
        covariance.col(0).setZero(), covariance.col(1).setZero();
        covariance.template topLeftCorner<2, 2>() = b0.topLeftCorner<2, 2>();
        return;
    }
    for (const int i : {0, 1}) {
        if (i == 0 ? solve.h : solve.bias) continue;
        covariance.row(i).setZero();
        covariance.col(i).setZero();
        covariance(i, i) = b0(i, i);
    }
}

}  // namespace

void hold_apriori_variance(Eigen::Matrix<double, 8, 8>& joint_covariance, const deck::SolveSet& solve,
                           const Eigen::Matrix<double, 8, 8>& b0) {
    hold_variance(joint_covariance, solve, b0);
}

void hold_apriori_variance(Solution& solution, const deck::SolveSet& solve,
                           const Eigen::Matrix<double, 8, 8>& b0) {
    Eigen::Matrix2d c = solution.covariance;
    hold_variance(c, solve, b0);
    solution = make_solution(solution.h_km, solution.bias_mrad, c);
}

Eigen::Matrix<double, 8, 8> full_apriori_covariance(const NavigationApriori& apriori) {
    if (apriori.joint_covariance) {
        apriori_covariance(apriori.horizon);  // validates the horizon's part
        return *apriori.joint_covariance;
    }
    Eigen::Matrix<double, 8, 8> b = Eigen::Matrix<double, 8, 8>::Zero();
    b.topLeftCorner<2, 2>() = apriori_covariance(apriori.horizon);
    if (apriori.vector_covariance) b.bottomRightCorner<6, 6>() = *apriori.vector_covariance;
    return b;
}

namespace {

// One iteration in named terms: h and bT (held or solved; their covariance zero where held), the
// solved state, and the residual table with [dm/dh, 1] as the report's partials.
IterationRecord named(const NavigationModel& model, estimation::Iteration<Eigen::Dynamic>&& it) {
    IterationRecord rec;
    rec.iteration = it.iteration;
    const NavigationState s = model.state_at(it.x);
    const std::vector<int>& idx = model.indices();
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    Eigen::Vector2d correction = Eigen::Vector2d::Zero();
    for (std::size_t a = 0; a < idx.size(); ++a) {
        if (idx[a] > 1) continue;
        correction(idx[a]) = it.correction(static_cast<Eigen::Index>(a));
        for (std::size_t b = 0; b < idx.size(); ++b) {
            if (idx[b] <= 1) {
                covariance(idx[a], idx[b]) =
                    it.covariance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
            }
        }
    }
    rec.solution = make_solution(s.h_km, s.bias_mrad, covariance);
    rec.correction_h_km = correction(0);
    rec.correction_bias_mrad = correction(1);
    rec.statistics = it.statistics;
    rec.observations.reserve(it.residuals.size());
    for (std::size_t j = 0; j < it.residuals.size(); ++j) {
        const estimation::Residual<Eigen::Dynamic>& r = it.residuals[j];
        ObservationResult o;
        o.used = r.used;
        o.rejection = r.rejection;
        o.edit = r.edit;
        o.computed = r.computed;
        o.residual = r.residual;
        o.weight = r.weight;
        o.partials = estimation::Row<2>(0.0, 1.0);
        if (r.evaluated()) {
            o.partials(0) = model.solve().h
                                ? r.partials(0)
                                : model.observation(it.x, j).dm_dh_rad_per_km / constants::mrad_to_rad;
        }
        rec.observations.push_back(std::move(o));
    }
    rec.state = std::move(it.x);
    rec.state_correction = std::move(it.correction);
    rec.state_covariance = std::move(it.covariance);
    return rec;
}

}  // namespace

EstimateResult estimate_navigation(const NavigationModel& model, const EstimatorSettings& settings,
                                   const NavigationApriori& apriori) {
    if (model.solve().vector && !apriori.vector_covariance) {
        throw Error(ErrorCode::invalid_argument, "solving for the vector needs its a priori covariance");
    }
    const NavigationState& held = model.held();
    if ((!model.solve().h && held.h_km != apriori.horizon.h_km) ||
        (!model.solve().bias && held.bias_mrad != apriori.horizon.bias_mrad) ||
        held.vector.epoch_tt_s != apriori.vector.epoch_tt_s ||
        (!model.solve().vector && (held.vector.brcs.r_km != apriori.vector.brcs.r_km ||
                                   held.vector.brcs.v_km_s != apriori.vector.brcs.v_km_s))) {
        throw Error(
            ErrorCode::invalid_argument,
            "the navigation model holds values other than the a priori's for the parameters not solved for");
    }
    EstimateResult result;
    result.method = settings.method;
    result.apriori = apriori.horizon;
    result.prior = prior_of(apriori.horizon);  // validates
    result.parameters = model.parameters();
    const NavigationState start{apriori.horizon.h_km, apriori.horizon.bias_mrad, apriori.vector};
    const Eigen::Matrix<double, 8, 8> b0 = full_apriori_covariance(apriori);
    const auto prior =
        estimation::Prior<Eigen::Dynamic>::from_covariance(model.solved(start), model.solved(b0));
    result.prior_informed = prior.informed();

    estimation::EstimatorSettings g;
    g.iterations = settings.iterations;
    g.sigma = settings.trunnion_sigma_mrad;
    for (const int i : model.indices()) {
        g.tolerances.push_back(i == 0   ? settings.tolerance_h_km
                               : i == 1 ? settings.tolerance_bias_mrad
                               : i < 5  ? settings.tolerance_position_km
                                        : settings.tolerance_velocity_km_s);
    }
    g.editing = settings.editing;
    g.evaluate_final_residuals = settings.evaluate_final_residuals;
    g.scale_normal = true;  // km and km/s: the condition of the information, not of the units
    const estimation::BayesEstimator<Eigen::Dynamic> estimator(model, g);
    estimation::Estimate<Eigen::Dynamic> e = estimator.run(prior);
    result.converged = e.converged;
    result.failure = std::move(e.failure);
    result.failure_kind = e.failure_kind;
    result.editing = std::move(e.editing);

    const estimation::Iteration<Eigen::Dynamic>& last = e.iterations.back();
    const Eigen::VectorXd x = last.x;
    const std::vector<estimation::Residual<Eigen::Dynamic>> residuals = last.residuals;
    if (!residuals.empty()) {
        result.leave_one_out = estimation::leave_one_out_residuals(residuals, prior);
        result.horizon_points_km.assign(residuals.size(), Eigen::Vector3d::Zero());
        for (std::size_t j = 0; j < residuals.size(); ++j) {
            if (residuals[j].evaluated()) result.horizon_points_km[j] = model.observation(x, j).r_horizon_km;
        }
    }
    if (model.solve().vector) {
        VectorSolution v;
        v.epoch_tt_s = apriori.vector.epoch_tt_s;
        v.central_body = apriori.vector.central_body;
        v.offset = (model.solve().h ? 1 : 0) + (model.solve().bias ? 1 : 0);
        v.apriori = apriori.vector.brcs;
        v.apriori_covariance = *apriori.vector_covariance;
        v.solved = model.state_at(x).vector.brcs;
        const Eigen::MatrixXd p = 0.5 * (last.covariance + last.covariance.transpose());
        v.covariance = p.block<6, 6>(v.offset, v.offset);
        const std::vector<int>& idx = model.indices();
        for (std::size_t a = 0; a < idx.size(); ++a) {
            for (std::size_t b = 0; b < idx.size(); ++b) {
                v.joint_covariance(idx[a], idx[b]) =
                    p(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
            }
        }
        hold_apriori_variance(v.joint_covariance, model.solve(), b0);
        result.vector = v;
    } else if (apriori.vector_covariance && result.ok() && !residuals.empty()) {
        // The vector considered: dm/dX0 through the state transition matrix.
        std::vector<Eigen::RowVectorXd> rows(residuals.size(), Eigen::RowVectorXd::Zero(6));
        for (std::size_t j = 0; j < residuals.size(); ++j) {
            if (residuals[j].evaluated()) rows[j] = model.dm_dx0(x, j);
        }
        // From one earlier estimate (APRIORI PREVIOUS after SOLVE ... VECTOR), the a priori and
        // the vector are correlated: their cross covariance enters the consider covariance.
        Eigen::MatrixXd cross;
        if (apriori.joint_covariance) {
            cross.resize(static_cast<Eigen::Index>(model.indices().size()), 6);
            for (std::size_t a = 0; a < model.indices().size(); ++a)
                cross.row(static_cast<Eigen::Index>(a)) =
                    apriori.joint_covariance->block<1, 6>(model.indices()[a], 2);
        }
        const estimation::Consider<Eigen::Dynamic> c =
            estimation::consider_covariance(residuals, prior, rows, *apriori.vector_covariance, cross);
        ConsiderAnalysis out;
        out.vector_covariance = *apriori.vector_covariance;
        Eigen::Matrix2d noise = Eigen::Matrix2d::Zero(), with = Eigen::Matrix2d::Zero();
        const std::vector<int>& idx = model.indices();
        for (std::size_t a = 0; a < idx.size(); ++a) {
            out.sensitivity.row(idx[a]) = c.sensitivity.row(static_cast<Eigen::Index>(a));
            for (std::size_t b = 0; b < idx.size(); ++b) {
                noise(idx[a], idx[b]) =
                    c.noise_only(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
                with(idx[a], idx[b]) =
                    c.with_considered(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b));
            }
        }
        const NavigationState s = model.state_at(x);
        out.noise_only = make_solution(s.h_km, s.bias_mrad, noise);
        out.with_vector = make_solution(s.h_km, s.bias_mrad, with);
        result.consider = out;
    }
    for (estimation::Iteration<Eigen::Dynamic>& it : e.iterations) {
        result.iterations.push_back(named(model, std::move(it)));
        hold_apriori_variance(result.iterations.back().solution, model.solve(), b0);
    }
    return result;
}

}  // namespace starhorizon
