#pragma once
/// @file navigation.hpp
/// Navigation from the marks (docs/model.md §6, "Solving for the vector"): the star-horizon
/// measurement model over any subset of the full state
///
///     p = [h (km), bT (mrad), x, y, z (km), vx, vy, vz (km/s)]
///
/// (SOLVE card; the CSM vector X0 = (r, v) relative to its central body at the deck's VECTOR
/// epoch, BRCS), the parameters not solved for held at their a priori. Each state's trajectory is
/// predicted from its X0 with the variational equations (astro::CsmEphemeris with
/// PredictorSettings::state_transition), and
///
///     dm_j/dX0 = [dm/dr_brcs, dm/dv_brcs](t_j) Phi(t_j, t0)
///     dm/dr_brcs = dm/dRv theta,   dm/dv_brcs = (dm/dV + dm/dU dU/dV + dm/dU' dU'/dV) theta
///
/// with the geometry partials of geometry::GeometryPartials (body-fixed), theta = theta(t_j)
/// BRCS -> body-fixed, and the aberrations U = unit(UM + (Vsp + V)/c), U' = unit(L' - V/c):
///     dU/dV = (I - U U') / (c |UM + (Vsp + V)/c|),   dU'/dV = -(I - U' U'') / (c |L' - V/c|).
/// The star's place at the date (its parallax for the nominal CSM) and theta(t_j) are those of
/// the nominal trajectory: they move by < 1e-13 rad for a kilometre of the vector.
/// @see share/doc/starhorizon/model.md §6, "Solving for the vector"

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/processing/marks.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::processing {

using astro::Matrix6;
using astro::Vector6;

/// The span and the predictor of the trajectories a navigation model predicts.
struct NavigationArc {
    double first_tt_s = 0.0, last_tt_s = 0.0;  ///< the marks' span (the epoch is added)
    astro::PredictorEnvironment environment;
    astro::PredictorSettings predictor;
    /// With a trajectory file: the file as the reference of the solved vector, at the vector's
    /// epoch over the span. Each vector's trajectory is then the file corrected along Phi,
    /// x(t) = x_file(t) + Phi(t, t0) (x0 - x_ref) (astro::CorrectedTrajectory), not predicted.
    std::shared_ptr<const astro::FileReference> reference;
};

/// A trajectory predicted for one vector X0: each mark's CSM state relative to the horizon body
/// (BRCS, km, km/s) and, with the vector's partials, Phi(t_j, t0).
struct PredictedArc {
    Vector6 x0;
    std::vector<astro::StateVector> states;
    std::vector<Matrix6> phi;
};

/// The star-horizon model of a batch's marks over the solved parameters of the full state.
/// It caches the trajectory of the last vector it was asked about (guarded: const calls may come
/// from several threads, though the estimator makes them from one).
class NavigationModel final : public estimation::MeasurementModel<Eigen::Dynamic> {
public:
    /// @param[in] marks  the marks' nominal geometry (marks.hpp): the measurement, K, theta(t),
    ///     the star before aberration and the sextant lines
    /// @param[in] held  the a priori full state: which parameters are solved for (at least one),
    ///     the values of the others, and the vector whose epoch and central body every state keeps
    /// @param[in] vector_partials  predict the state transition matrix (needed when the vector is
    ///     solved for or considered)
    /// @throws Error(invalid_argument) for nothing solved for, or method 2 with a mark without
    ///     its landmark line.
    NavigationModel(const geometry::Ellipsoid& reference, astro::Body body,
                    const std::vector<MarkGeometry>& marks, Method method, const State& held,
                    NavigationArc arc, bool vector_partials, const geometry::NewtonSettings& newton = {});

    [[nodiscard]] std::vector<estimation::Parameter> parameters() const override { return parameters_; }
    [[nodiscard]] std::size_t size() const override { return marks_.size(); }
    [[nodiscard]] double weight_scale(std::size_t j) const override { return marks_[j].weight_k; }
    [[nodiscard]] std::string measurement_name() const override { return "mark"; }
    [[nodiscard]] std::string measurement_unit() const override { return "mrad"; }

    /// computed = m (mrad), residual = Tr - m (mrad), partials = the solved parameters' of
    /// [dm/dh (mrad/km), 1, dm/dX0 (mrad/km, mrad/(km/s))].
    /// @throws Error as the geometry core, the predictor (a vector inside the body), or
    ///     degenerate_geometry when dm/dh = 0.
    void evaluate(const Eigen::VectorXd& x, std::size_t j,
                  estimation::Evaluation<Eigen::Dynamic>& out) const override;

    /// The full state's values at x (solved parameters from x, the others held).
    [[nodiscard]] StateVector state_at(const Eigen::VectorXd& x) const;
    /// Where the solved parameters sit in the full state (0 h, 1 bT, 2-7 the vector).
    [[nodiscard]] const std::vector<int>& indices() const { return indices_; }

    /// Mark j's computed observation at x (with its horizon point; bias in m).
    [[nodiscard]] geometry::ComputedObservation observation(const Eigen::VectorXd& x, std::size_t j) const;
    /// dm_j/dX0 at x (mrad per km and per km/s). @throws Error(invalid_argument) without
    ///     vector_partials; as evaluate.
    [[nodiscard]] Eigen::Matrix<double, 1, 6> dm_dx0(const Eigen::VectorXd& x, std::size_t j) const;
    /// Trajectories predicted so far (a new one for every vector asked about).
    [[nodiscard]] int predictions() const;

    /// The trajectory of a vector (predicted, or the cached one).
    [[nodiscard]] std::shared_ptr<const PredictedArc> predicted(const Vector6& x0) const;
    /// Seeds the cache with a trajectory predicted before (by a model of the same marks, arc and
    /// partials), e.g. the nominal a priori's that every run of a Monte Carlo starts from.
    /// @throws Error(invalid_argument) for an arc of other marks.
    void share_arc(std::shared_ptr<const PredictedArc> arc);
    /// Frozen partials: vectors after the first (or the shared) one are predicted without the
    /// variational equations, and dm/dX0 uses that first trajectory's Phi. The estimate still
    /// re-predicts each iterate (its residuals, and so the solution it converges to, are exact);
    /// its P differs by the change of Phi over the correction, |dX| / r, 1e-5 for a kilometre
    /// at 1e5 km. The Monte Carlo's choice (monte_carlo.hpp); off by default.
    void freeze_partials(bool on) { freeze_ = on; }

    [[nodiscard]] const State& held() const { return held_; }
    [[nodiscard]] const NavigationArc& arc() const { return arc_; }
    [[nodiscard]] bool solves_vector() const { return held_.solves_vector(); }
    [[nodiscard]] Method method() const { return method_; }

private:
    struct Mark {
        double tt_s = 0.0;
        geometry::Horizon horizon = geometry::Horizon::near;
        double measured_rad = 0.0, weight_k = 1.0;
        Eigen::Matrix3d body_fixed_from_brcs = Eigen::Matrix3d::Identity();  ///< theta(t)
        Eigen::Vector3d u_catalog_brcs = Eigen::Vector3d::Zero();
        Eigen::Vector3d v_body_barycentric_brcs_km_s = Eigen::Vector3d::Zero();
        std::optional<Eigen::Vector3d> landmark_los_brcs;  ///< apparent, as the sextant sees it
    };
    using Arc = PredictedArc;
    /// A mark's sighting along an arc, and what chains its geometry partials to dm/dX0.
    struct Sighted {
        geometry::Sighting sighting;
        std::optional<Eigen::Vector3d> u_landmark;  ///< body-fixed, geometric (method 2)
    };

    [[nodiscard]] std::shared_ptr<const Arc> arc_of(const Vector6& x0) const;
    [[nodiscard]] Sighted sighted(const Arc& arc, std::size_t j) const;
    [[nodiscard]] geometry::ComputedObservation observe(const Sighted& s, double h_km,
                                                        double bias_mrad) const;
    [[nodiscard]] Eigen::Matrix<double, 1, 6> chain(const Arc& arc, std::size_t j, const Sighted& s,
                                                    const geometry::ComputedObservation& obs,
                                                    double h_km) const;

    geometry::Ellipsoid reference_;
    astro::Body body_;
    std::vector<Mark> marks_;
    Method method_;
    State held_;
    NavigationArc arc_;
    bool vector_partials_;
    geometry::NewtonSettings newton_;
    std::vector<estimation::Parameter> parameters_;
    std::vector<int> indices_;
    mutable std::mutex mutex_;
    mutable std::shared_ptr<const Arc> last_arc_;
    mutable std::shared_ptr<const Arc> partials_arc_;  ///< with freeze_: the Phi every iterate uses
    mutable int predictions_ = 0;
    bool freeze_ = false;
};

/// The vector considered by an estimate that does not solve for it (docs/model.md §6): its
/// covariance P_X at its epoch, whose partials dm/dX0 the model's state transition matrix gives.
struct ConsideredVector {
    Matrix6 covariance = Matrix6::Zero();  ///< km^2, km^2/s, km^2/s^2
};

/// The estimate of one method over a batch with the navigation model: the generic estimator over
/// a NavigationModel, the result the general Solution; with a considered vector, the consider
/// covariance from dm/dX0 of the model (and the a priori's cross covariance with the vector,
/// when `apriori` carries one from an earlier solution).
/// The normal matrix is scaled to a unit diagonal (EstimatorSettings::scale_normal): the
/// parameters' units (km, km/s) differ by orders of magnitude.
/// @param[in] apriori  x0 and B0 over the full state, and what is solved (the model's held())
/// @throws Error(invalid_argument) for an invalid a priori, or a model whose held values are not
///     the a priori's.
Solution estimate_navigation(const NavigationModel& model, const estimation::EstimatorSettings& settings,
                             const State& apriori, const std::optional<ConsideredVector>& considered);

/// The consider covariance of a solution of (h, bT) (or one of them) for a vector it did not
/// solve for (docs/model.md §6): from its final residuals, the estimate's prior, and dm/dX0
/// (`dm_dx0`, one row a mark, zero for a mark not used). `apriori` is the full a priori (its
/// cross covariance of (h, bT) with the vector enters; zero unless it was carried from one
/// earlier estimate). N: the prior's size (2 for the (h, bT) estimate, Dynamic for the
/// navigation model's).
template <int N>
Consider consider_vector(const Solution& solution, const State& apriori, const estimation::Prior<N>& prior,
                         const std::vector<Eigen::RowVectorXd>& dm_dx0, const Matrix6& vector_covariance);

/// A solved vector at epoch `tt_s` (VectorAtEpoch): predicted from `solved`'s vector along the
/// arc's trajectory (the arc's span must hold tt_s; with a trajectory file, the file corrected
/// along Phi), its covariance Phi P_X Phi'.
/// @throws Error as the predictor (a time outside the ephemeris or the file, a vector inside its
///     body).
VectorAtEpoch vector_at_epoch(const State& solved, const NavigationArc& arc, double tt_s,
                              VectorEpochSource source);

/// The radial, along-track, cross-track axes of a state (rows of the matrix: v_rsw = rsw * v_brcs):
/// R = unit(r), W = unit(r x v), S = W x R.
Eigen::Matrix3d rsw_from_brcs(const astro::StateVector& state);

/// A vector's covariance in the navigation frame (radial, along-track, cross-track at `state`):
/// C_rsw = T C_brcs T', T = diag(rsw, rsw); its sigmas (km, km/s) and correlations.
struct RswCovariance {
    Matrix6 covariance = Matrix6::Zero();  ///< km^2, km^2/s, km^2/s^2
    Eigen::Vector3d sigma_position_km = Eigen::Vector3d::Zero();
    Eigen::Vector3d sigma_velocity_km_s = Eigen::Vector3d::Zero();
    Matrix6 correlation = Matrix6::Zero();  ///< 0 where a sigma is 0
};
RswCovariance rsw_covariance(const astro::StateVector& state, const Matrix6& covariance_brcs);

}  // namespace starhorizon::processing
