// Navigation from the marks (navigation.hpp): the star-horizon model over the solved parameters
// of (h, bT, X0), the trajectory re-predicted for each vector, dm/dX0 through the state
// transition matrix; and its estimate in the processor's named terms.

#include "starhorizon/processing/navigation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/aberration.hpp"

namespace starhorizon::processing {

Eigen::Matrix3d rsw_from_brcs(const astro::StateVector& s) {
    const Eigen::Vector3d r = s.r_km.normalized();
    const Eigen::Vector3d w = s.r_km.cross(s.v_km_s).normalized();
    Eigen::Matrix3d rsw;
    rsw.row(0) = r.transpose();
    rsw.row(1) = w.cross(r).transpose();
    rsw.row(2) = w.transpose();
    return rsw;
}

RswCovariance rsw_covariance(const astro::StateVector& state, const Matrix6& covariance_brcs) {
    Matrix6 t = Matrix6::Zero();
    t.topLeftCorner<3, 3>() = t.bottomRightCorner<3, 3>() = rsw_from_brcs(state);
    RswCovariance out;
    out.covariance = t * covariance_brcs * t.transpose();
    out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
    const Eigen::Matrix<double, 6, 1> sigma = out.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    out.sigma_position_km = sigma.head<3>();
    out.sigma_velocity_km_s = sigma.tail<3>();
    for (int i = 0; i < 6; ++i) {
        for (int k = 0; k < 6; ++k)
            out.correlation(i, k) =
                sigma(i) > 0.0 && sigma(k) > 0.0 ? out.covariance(i, k) / (sigma(i) * sigma(k)) : 0.0;
    }
    return out;
}

VectorAtEpoch vector_at_epoch(const State& solved, const NavigationArc& arc, double tt_s,
                              VectorEpochSource source) {
    const astro::CsmVector vector = solved.vector();
    astro::PredictorSettings settings = arc.predictor;
    settings.state_transition = true;
    std::unique_ptr<const astro::CsmTrajectory> csm;
    if (arc.reference) {
        csm = std::make_unique<const astro::CorrectedTrajectory>(arc.reference, vector);
    } else {
        csm = std::make_unique<const astro::CsmEphemeris>(
            vector, std::min(arc.first_tt_s, tt_s), std::max(arc.last_tt_s, tt_s), arc.environment, settings);
    }
    VectorAtEpoch out;
    out.source = source;
    out.tt_s = tt_s;
    out.brcs = csm->central_state_brcs(tt_s);
    out.phi = csm->state_transition(tt_s);
    out.covariance = out.phi * solved.vector_covariance() * out.phi.transpose();
    out.covariance = 0.5 * (out.covariance + out.covariance.transpose()).eval();
    return out;
}

NavigationModel::NavigationModel(const geometry::Ellipsoid& reference, astro::Body body,
                                 const std::vector<MarkGeometry>& marks, Method method, const State& held,
                                 NavigationArc arc, bool vector_partials,
                                 const geometry::NewtonSettings& newton)
    : reference_(reference),
      body_(body),
      method_(method),
      held_(held),
      arc_(std::move(arc)),
      vector_partials_(vector_partials || held.solves_vector()),
      newton_(newton),
      indices_(held.solved_indices()) {
    if (indices_.empty()) throw Error(ErrorCode::invalid_argument, "the model solves for nothing");
    for (const int i : indices_) parameters_.push_back(state_parameters()[static_cast<std::size_t>(i)]);
    marks_.reserve(marks.size());
    for (const MarkGeometry& g : marks) {
        if (!std::isfinite(g.input.measured_rad)) {
            throw Error(ErrorCode::invalid_argument,
                        "card " + std::to_string(g.card) + ": the measured angle is not finite");
        }
        if (!(std::isfinite(g.input.weight_k) && g.input.weight_k >= 0.0)) {
            throw Error(ErrorCode::invalid_argument,
                        "card " + std::to_string(g.card) + ": weight K must be finite and >= 0");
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

StateVector NavigationModel::state_at(const Eigen::VectorXd& x) const {
    StateVector full = held_.x;
    for (std::size_t k = 0; k < indices_.size(); ++k) full(indices_[k]) = x(static_cast<Eigen::Index>(k));
    return full;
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
    astro::CsmVector vector = held_.vector();
    vector.brcs.r_km = x0.head<3>();
    vector.brcs.v_km_s = x0.tail<3>();
    astro::PredictorSettings settings = arc_.predictor;
    settings.state_transition = vector_partials_ && !frozen;
    // A trajectory file's reference: the file corrected along its Phi (no prediction a vector).
    std::optional<astro::CsmEphemeris> predicted;
    std::optional<astro::CorrectedTrajectory> corrected;
    if (arc_.reference) {
        corrected.emplace(arc_.reference, vector);
    } else {
        predicted.emplace(vector, arc_.first_tt_s, arc_.last_tt_s, arc_.environment, settings);
    }
    const astro::CsmTrajectory& csm = arc_.reference ? static_cast<const astro::CsmTrajectory&>(*corrected)
                                                     : static_cast<const astro::CsmTrajectory&>(*predicted);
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
    const StateVector s = state_at(x);
    const auto arc = arc_of(s.segment<6>(index_vector));
    return observe(sighted(*arc, j), s(index_h), s(index_bias));
}

Eigen::Matrix<double, 1, 6> NavigationModel::dm_dx0(const Eigen::VectorXd& x, std::size_t j) const {
    if (!vector_partials_) {
        throw Error(ErrorCode::invalid_argument,
                    "the navigation model was made without the vector's partials");
    }
    const StateVector s = state_at(x);
    const auto arc = arc_of(s.segment<6>(index_vector));
    const Sighted sighted_j = sighted(*arc, j);
    return chain(*arc, j, sighted_j, observe(sighted_j, s(index_h), s(index_bias)), s(index_h));
}

void NavigationModel::evaluate(const Eigen::VectorXd& x, std::size_t j,
                               estimation::Evaluation<Eigen::Dynamic>& out) const {
    const StateVector s = state_at(x);
    const auto arc = arc_of(s.segment<6>(index_vector));
    const Sighted sighted_j = sighted(*arc, j);
    const geometry::ComputedObservation obs = observe(sighted_j, s(index_h), s(index_bias));
    if (!(std::fabs(obs.dm_dh_rad_per_km) > 0.0)) {
        throw Error(ErrorCode::degenerate_geometry, "dm/dh = 0: effective height undefined");
    }
    out.computed = obs.m_rad / constants::mrad_to_rad;
    out.residual = (marks_[j].measured_rad - obs.m_rad) / constants::mrad_to_rad;
    out.partials.resize(1, static_cast<Eigen::Index>(indices_.size()));
    Eigen::Matrix<double, 1, 6> vector_row = Eigen::Matrix<double, 1, 6>::Zero();
    if (held_.solves_vector()) vector_row = chain(*arc, j, sighted_j, obs, s(index_h));
    for (std::size_t k = 0; k < indices_.size(); ++k) {
        const int i = indices_[k];
        out.partials(static_cast<Eigen::Index>(k)) = i == 0   ? obs.dm_dh_rad_per_km / constants::mrad_to_rad
                                                     : i == 1 ? 1.0
                                                              : vector_row(i - 2);
    }
}

namespace {

// The final residuals' rows over the solved (h, bT) of a solution (dm/dh and 1: the partials the
// estimate had), for the consider covariance.
template <int N>
std::vector<estimation::Residual<N>> horizon_rows(const Solution& s) {
    const std::vector<int> idx = s.apriori().solved_indices();
    const auto n = static_cast<Eigen::Index>(idx.size());
    std::vector<estimation::Residual<N>> rows(s.final_iteration().residuals.size());
    for (std::size_t j = 0; j < rows.size(); ++j) {
        const MarkResidual& r = s.final_iteration().residuals[j];
        rows[j].used = r.used;
        rows[j].weight = r.weight;
        rows[j].residual = r.residual;
        rows[j].partials = estimation::Row<N>::Zero(1, n);
        for (Eigen::Index a = 0; a < n; ++a)
            rows[j].partials(a) = idx[static_cast<std::size_t>(a)] == index_h ? r.dm_dh_mrad_per_km : 1.0;
    }
    return rows;
}

}  // namespace

template <int N>
Consider consider_vector(const Solution& solution, const State& apriori, const estimation::Prior<N>& prior,
                         const std::vector<Eigen::RowVectorXd>& dm_dx0, const Matrix6& vector_covariance) {
    const std::vector<int> idx = apriori.solved_indices();
    const auto n = static_cast<Eigen::Index>(idx.size());
    if (apriori.solves_vector() || idx.empty() || idx.back() > index_bias) {
        throw Error(ErrorCode::invalid_argument, "the consider covariance is of (h, bT) alone");
    }
    // The a priori (h, bT) and the vector from one earlier estimate (APRIORI PREVIOUS after
    // SOLVE ... VECTOR) are correlated: their cross covariance enters (zero otherwise).
    Eigen::MatrixXd cross(n, 6);
    for (Eigen::Index a = 0; a < n; ++a)
        cross.row(a) = apriori.covariance.block<1, 6>(idx[static_cast<std::size_t>(a)], index_vector);
    const estimation::Consider<N> c = estimation::consider_covariance<N>(horizon_rows<N>(solution), prior,
                                                                         dm_dx0, vector_covariance, cross);
    Consider out;
    out.vector_covariance = vector_covariance;
    out.noise_only = out.with_vector = solution.state();
    out.noise_only.covariance.topLeftCorner<2, 2>().setZero();
    out.with_vector.covariance.topLeftCorner<2, 2>().setZero();
    for (Eigen::Index a = 0; a < n; ++a) {
        const int i = idx[static_cast<std::size_t>(a)];
        out.sensitivity.row(i) = c.sensitivity.row(a);
        for (Eigen::Index b = 0; b < n; ++b) {
            const int k = idx[static_cast<std::size_t>(b)];
            out.noise_only.covariance(i, k) = c.noise_only(a, b);
            out.with_vector.covariance(i, k) = c.with_considered(a, b);
        }
    }
    return out;
}

template Consider consider_vector<2>(const Solution&, const State&, const estimation::Prior<2>&,
                                     const std::vector<Eigen::RowVectorXd>&, const Matrix6&);
template Consider consider_vector<Eigen::Dynamic>(const Solution&, const State&,
                                                  const estimation::Prior<Eigen::Dynamic>&,
                                                  const std::vector<Eigen::RowVectorXd>&, const Matrix6&);

Solution estimate_navigation(const NavigationModel& model, const estimation::EstimatorSettings& settings,
                             const State& apriori, const std::optional<ConsideredVector>& considered) {
    const State& held = model.held();
    bool same = held.solved == apriori.solved && held.epoch_tt_s == apriori.epoch_tt_s;
    for (int i = 0; i < state_size; ++i)
        same = same && (apriori.solved[static_cast<std::size_t>(i)] || held.x(i) == apriori.x(i));
    if (!same) {
        throw Error(
            ErrorCode::invalid_argument,
            "the navigation model holds values other than the a priori's for the parameters not solved for");
    }
    const auto prior = estimation::Prior<Eigen::Dynamic>::from_covariance(apriori.solved_values(),
                                                                          apriori.solved_covariance());
    estimation::EstimatorSettings scaled = settings;
    scaled.scale_normal = true;  // km and km/s: the condition of the information, not of the units
    const estimation::BayesEstimator<Eigen::Dynamic> estimator(scaled);
    estimation::Estimate<Eigen::Dynamic> e = estimator.run(model, prior);

    const std::vector<estimation::Residual<Eigen::Dynamic>>& last = e.iterations.back().residuals;
    const Eigen::VectorXd x = e.iterations.back().x;
    std::vector<std::optional<double>> leave_one_out;
    std::vector<double> leverages;
    std::vector<Eigen::Vector3d> points;
    if (!last.empty()) {
        leave_one_out = estimation::leave_one_out_residuals(last, prior);
        leverages = estimation::leverages(last, prior);
        points.assign(last.size(), Eigen::Vector3d::Zero());
        for (std::size_t j = 0; j < last.size(); ++j) {
            if (last[j].evaluated()) points[j] = model.observation(x, j).r_horizon_km;
        }
    }
    const bool h_solved = apriori.solved[index_h];
    Solution s = named_solution(
        model.method(), apriori, std::move(e), settings.tolerances,
        [&](const Eigen::VectorXd& at, std::size_t j, const estimation::Residual<Eigen::Dynamic>& r) {
            return h_solved ? r.partials(0)
                            : model.observation(at, j).dm_dh_rad_per_km / constants::mrad_to_rad;
        });
    s.leave_one_out = std::move(leave_one_out);
    s.leverages = std::move(leverages);
    s.horizon_points_km = std::move(points);
    if (considered && !apriori.solves_vector() && s.ok() && !s.final_iteration().residuals.empty()) {
        // The vector considered: dm/dX0 through the state transition matrix.
        const std::vector<MarkResidual>& table = s.final_iteration().residuals;
        std::vector<Eigen::RowVectorXd> rows(table.size(), Eigen::RowVectorXd::Zero(6));
        for (std::size_t j = 0; j < table.size(); ++j) {
            if (table[j].evaluated()) rows[j] = model.dm_dx0(x, j);
        }
        s.consider = consider_vector<Eigen::Dynamic>(s, apriori, prior, rows, considered->covariance);
    }
    return s;
}

}  // namespace starhorizon::processing
