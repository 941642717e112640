#pragma once
/// @file observation.hpp
/// The computed star-horizon observation m = bT + angle(Uc, U), its exact partial dm/dh for
/// both methods, the effective height H_j, and the method-2 diagnostics SFOV and NROT
/// (docs/model.md §5 and §8; 69-FM-326 eqs. 17-22, sec. 10).
///
/// All vectors in body-fixed axes; km, km/s, rad.
/// @see share/doc/starhorizon/model.md §5, §8

#include <cmath>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "starhorizon/error.hpp"
#include "starhorizon/geometry/aberration.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/geometry/validate.hpp"

namespace starhorizon::geometry {

/// One star-horizon mark's geometry at its time, in body-fixed axes.
struct Sighting {
    Eigen::Vector3d r_vehicle_km;    ///< Rv: CSM position relative to the body centre (km)
    Eigen::Vector3d v_vehicle_km_s;  ///< V: CSM inertial velocity relative to the body, rotated
                                     ///< into body-fixed axes (km/s)
    Eigen::Vector3d u_star;          ///< U: apparent star direction (unit), eq. 19
    Horizon horizon = Horizon::near;
};

/// The model of one observation at a state (h, bT).
struct ComputedObservation {
    double m_rad = 0.0;                                        ///< m = bT + angle(Uc, U) (rad)
    double dm_dh_rad_per_km = 0.0;                             ///< exact dm/dh (rad/km); dm/dbT = 1
    Eigen::Vector3d r_horizon_km = Eigen::Vector3d::Zero();    ///< Rs (km)
    Eigen::Vector3d u_apparent_los = Eigen::Vector3d::Zero();  ///< Uc (unit), eq. 17
    int newton_iterations = 0;                                 ///< method 1's Newton steps (0 for method 2)
};

namespace detail {

inline void require_sighting(const Sighting& s) {
    require_finite(s.r_vehicle_km, "vehicle position");
    require_finite(s.v_vehicle_km_s, "vehicle velocity");
    require_finite(s.u_star, "star direction");
}

/// m and dm/dh from a horizon point and its derivative dRs/dh.
///   m' = atan2(|Uc x U|, Uc.U),  Uc = w/|w|,  w = L/|L| + V/c,  L = Rs - Rv
///   dm'/dh = -e' (I - Lh Lh') dRs/dh / (|w| |L|),  e = unit(U - (U.Uc) Uc),  Lh = L/|L|
/// @param[in] u  the sighting's star direction, normalised (unit)
inline ComputedObservation observation_from_point(const Eigen::Vector3d& rs, const Eigen::Vector3d& drs_dh,
                                                  const Sighting& s, const Eigen::Vector3d& u,
                                                  double bias_rad) {
    ComputedObservation obs;
    obs.r_horizon_km = rs;
    const Eigen::Vector3d los = rs - s.r_vehicle_km;
    const double los_norm = los.norm();
    const Eigen::Vector3d los_unit = los / los_norm;
    const Eigen::Vector3d w = los_unit + s.v_vehicle_km_s / constants::speed_of_light_km_s;
    const double w_norm = w.norm();
    obs.u_apparent_los = w / w_norm;
    const Eigen::Vector3d u_perp = u - u.dot(obs.u_apparent_los) * obs.u_apparent_los;
    const double sin_m = u_perp.norm();
    if (!(sin_m > 1e-12)) {
        throw Error(ErrorCode::degenerate_geometry,
                    "star lies on the horizon line of sight (m - bT = 0): dm/dh undefined");
    }
    obs.m_rad = bias_rad + std::atan2(obs.u_apparent_los.cross(u).norm(), u.dot(obs.u_apparent_los));
    const Eigen::Vector3d e = u_perp / sin_m;
    const double e_dot_dl = e.dot(drs_dh) - e.dot(los_unit) * los_unit.dot(drs_dh);
    obs.dm_dh_rad_per_km = -e_dot_dl / (w_norm * los_norm);
    return obs;
}

}  // namespace detail

/// Method 1 (trunnion only): m and dm/dh at state (h, bT).
/// @param[in] reference  reference ellipsoid (a0, b0, c0) of the horizon body
/// @param[in] h_km  horizon altitude h (km)
/// @param[in] bias_rad  trunnion bias bT (rad)
/// @param[in] sighting  the mark's geometry, body-fixed
/// @throws Error: non_finite_input, vehicle_inside_body, star_along_radius, star_occulted,
///     not_converged (the Newton status in the message), degenerate_geometry.
inline ComputedObservation computed_observation_method1(const Ellipsoid& reference, double h_km,
                                                        double bias_rad, const Sighting& sighting,
                                                        const NewtonSettings& settings = {}) {
    detail::require_finite(bias_rad, "trunnion bias");
    detail::require_sighting(sighting);
    const Ellipsoid body = reference.augmented(h_km);
    const HorizonPoint point =
        solve_horizon_method1(body, sighting.r_vehicle_km, sighting.u_star, sighting.horizon, settings);
    if (!point.converged()) {
        throw Error(ErrorCode::not_converged, "method-1 horizon point did not converge after " +
                                                  std::to_string(point.iterations) +
                                                  " steps: " + std::string(to_string(point.status)));
    }
    const Eigen::Vector3d u = sighting.u_star.normalized();
    const Eigen::Vector3d drs_dh = horizon_point_dh_method1(body, point.r_km, sighting.r_vehicle_km, u);
    ComputedObservation obs = detail::observation_from_point(point.r_km, drs_dh, sighting, u, bias_rad);
    obs.newton_iterations = point.iterations;
    return obs;
}

/// Method 2 (sextant line of sight): m and dm/dh at state (h, bT), the horizon point confined to
/// the plane of Rv and the landmark line of sight U'.
/// @param[in] u_landmark  U': the sextant landmark line of sight in body-fixed axes (unit)
/// Other parameters and errors as computed_observation_method1 (but never not_converged).
/// Notes: the star must not be occulted either (the same test as method 1 on U).
inline ComputedObservation computed_observation_method2(const Ellipsoid& reference, double h_km,
                                                        double bias_rad, const Sighting& sighting,
                                                        const Eigen::Vector3d& u_landmark) {
    detail::require_finite(bias_rad, "trunnion bias");
    detail::require_sighting(sighting);
    const Ellipsoid body = reference.augmented(h_km);
    const Eigen::Vector3d u = detail::require_direction(sighting.u_star, "star direction");
    check_sighting_geometry(body, sighting.r_vehicle_km, u, "star direction", true);
    const Eigen::Vector3d u_l = detail::require_direction(u_landmark, "landmark line of sight");
    const Eigen::Vector3d rs = horizon_point_method2(body, sighting.r_vehicle_km, u_l);
    const Eigen::Vector3d drs_dh = horizon_point_dh_method2(body, rs, sighting.r_vehicle_km, u_l);
    return detail::observation_from_point(rs, drs_dh, sighting, u, bias_rad);
}

/// The partials of an observation's m with respect to the sighting's geometry, body-fixed axes
/// (docs/model.md §5): what the navigation model chains with the state transition matrix.
struct GeometryPartials {
    Eigen::RowVector3d dm_dr_vehicle_rad_per_km = Eigen::RowVector3d::Zero();  ///< dm/dRv
    /// dm/dV through the horizon line's aberration, Uc = unit(unit(L) + V/c), only (rad per km/s)
    Eigen::RowVector3d dm_dv_vehicle_rad_per_km_s = Eigen::RowVector3d::Zero();
    /// dm/dU for a unit U moving in its tangent plane (rad per unit), through the angle and, for
    /// method 1, the horizon point
    Eigen::RowVector3d dm_du_star = Eigen::RowVector3d::Zero();
    /// dm/dU' (method 2 only; zero for method 1), U' unit, in its tangent plane
    Eigen::RowVector3d dm_du_landmark = Eigen::RowVector3d::Zero();
};

namespace detail {

/// GeometryPartials from the horizon point Rs of an observation: the implicit function theorem
/// on the conditions G(Rs; Rv, U, U') = 0 (rows surface, tangency, plane; Jacobian as
/// implicit_dr_dh), dRs/dp = -G_Rs^-1 G_p, then
///     dm = -e' (I - Lh Lh') (dRs - dRv) / (|w| |L|) - e' dV / (c |w|) - f' dU,
///     f = unit(Uc - (Uc.U) U)
/// with w, L, Lh, e as observation_from_point. The plane row is method 1's
/// [(Rs - Rv) x U].M Rs (grad_rv = -(U x M Rs), grad_u = M Rs x L) or method 2's
/// (Rv x U').Rs (grad_rv = U' x Rs, grad_u' = Rs x Rv).
inline GeometryPartials geometry_partials(const Ellipsoid& body, const ComputedObservation& obs,
                                          const Sighting& s, const Eigen::Vector3d& u,
                                          const Eigen::Vector3d* u_landmark) {
    const Eigen::Vector3d& rs = obs.r_horizon_km;
    const Eigen::Vector3d& rv = s.r_vehicle_km;
    const Eigen::Vector3d los = rs - rv;
    const double los_norm = los.norm();
    const Eigen::Vector3d lh = los / los_norm;
    const Eigen::Vector3d w = lh + s.v_vehicle_km_s / constants::speed_of_light_km_s;
    const double w_norm = w.norm();
    const Eigen::Vector3d& uc = obs.u_apparent_los;
    const Eigen::Vector3d u_perp = u - u.dot(uc) * uc;
    const double sin_m = u_perp.norm();
    const Eigen::Vector3d e = u_perp / sin_m;
    const Eigen::Vector3d uc_perp = uc - uc.dot(u) * u;
    const Eigen::Vector3d f = uc_perp / uc_perp.norm();

    const Eigen::Vector3d& m = body.m_diagonal();
    const Eigen::Vector3d n = body.N(rs);
    Eigen::Matrix3d jac;
    jac.row(0) = 2.0 * m.cwiseProduct(rs);
    jac.row(1) = m.cwiseProduct(2.0 * rs - rv);
    Eigen::Matrix3d g_rv = Eigen::Matrix3d::Zero(), g_u = Eigen::Matrix3d::Zero();
    g_rv.row(1) = -n.transpose();
    if (u_landmark == nullptr) {
        jac.row(2) = u.cross(n) + m.cwiseProduct(los.cross(u));
        g_rv.row(2) = -u.cross(n).transpose();
        g_u.row(2) = n.cross(los).transpose();
    } else {
        jac.row(2) = rv.cross(*u_landmark);
        g_rv.row(2) = u_landmark->cross(rs).transpose();
        g_u.row(2) = rs.cross(rv).transpose();  // with respect to U'
    }
    const Eigen::Matrix3d inverse = jac.inverse();
    if (!inverse.allFinite()) {
        throw Error(ErrorCode::singular_matrix,
                    "horizon conditions are singular at Rs = " + format_vector(rs) +
                        " km: the geometry partials are undefined");
    }
    // dm per dL: -e' (I - Lh Lh') / (|w| |L|).
    const Eigen::RowVector3d dm_dl = -(e - e.dot(lh) * lh).transpose() / (w_norm * los_norm);
    GeometryPartials p;
    p.dm_dr_vehicle_rad_per_km = dm_dl * (-(inverse * g_rv) - Eigen::Matrix3d::Identity());
    p.dm_dv_vehicle_rad_per_km_s = -e.transpose() / (constants::speed_of_light_km_s * w_norm);
    const Eigen::RowVector3d through_point = dm_dl * (-(inverse * g_u));
    if (u_landmark == nullptr) {
        p.dm_du_star = through_point - f.transpose();
    } else {
        p.dm_du_star = -f.transpose();
        p.dm_du_landmark = through_point;
    }
    return p;
}

}  // namespace detail

/// The geometry partials of a method-1 observation at h (docs/model.md §5).
/// @param[in] obs  computed_observation_method1 of the same reference, h and sighting
inline GeometryPartials geometry_partials_method1(const Ellipsoid& reference, double h_km,
                                                  const Sighting& sighting, const ComputedObservation& obs) {
    return detail::geometry_partials(reference.augmented(h_km), obs, sighting, sighting.u_star.normalized(),
                                     nullptr);
}

/// The geometry partials of a method-2 observation at h, U' the landmark line (unit).
inline GeometryPartials geometry_partials_method2(const Ellipsoid& reference, double h_km,
                                                  const Sighting& sighting, const Eigen::Vector3d& u_landmark,
                                                  const ComputedObservation& obs) {
    const Eigen::Vector3d u_l = u_landmark.normalized();
    return detail::geometry_partials(reference.augmented(h_km), obs, sighting, sighting.u_star.normalized(),
                                     &u_l);
}

/// Effective height of an observation (docs/model.md §8): the altitude that zeroes its residual to first
/// order, H_j = h + dm_j / (dm_j/dh), all at the same iterate.
/// @param[in] h_km  iterate h (km); @param[in] residual_rad  dm_j = Tr_j - m_j (rad)
/// @param[in] dm_dh_rad_per_km  partial at the iterate (rad/km)
inline double effective_height_km(double h_km, double residual_rad, double dm_dh_rad_per_km) {
    if (!(std::fabs(dm_dh_rad_per_km) > 0.0)) {
        throw Error(ErrorCode::degenerate_geometry, "dm/dh = 0: effective height undefined");
    }
    return h_km + residual_rad / dm_dh_rad_per_km;
}

namespace detail {
inline double clamped_asin(double x) {
    return std::asin(std::fmax(-1.0, std::fmin(1.0, x)));
}
}  // namespace detail

/// Star field-of-view error SFOV = asin(U . un) (rad): how far the star lies out of the
/// sextant's measurement plane, > 0 on the +un side (docs/model.md §8).
/// @param[in] u_star  apparent star U (unit); @param[in] u_plane_normal  un = unit(S x L) (unit);
///     both in the same axes (body-fixed).
inline double star_fov_error_rad(const Eigen::Vector3d& u_star, const Eigen::Vector3d& u_plane_normal) {
    return detail::clamped_asin(u_star.normalized().dot(u_plane_normal.normalized()));
}

/// Normal rotation error NROT = asin(un . [U x unit(Rv x U)]) (rad): the right-handed rotation of
/// the measurement plane about the star away from the vertical plane through Rv (docs/model.md §8).
/// @param[in] u_star  U (unit); @param[in] r_vehicle_km  Rv (km);
/// @param[in] u_plane_normal  un (unit); all body-fixed.
/// @throws Error(star_along_radius) when U is parallel to Rv (no vertical plane).
inline double normal_rotation_error_rad(const Eigen::Vector3d& u_star, const Eigen::Vector3d& r_vehicle_km,
                                        const Eigen::Vector3d& u_plane_normal) {
    const Eigen::Vector3d u = u_star.normalized();
    const Eigen::Vector3d vertical_normal = r_vehicle_km.cross(u);
    const double n = vertical_normal.norm();
    if (!(n > 1e-12 * r_vehicle_km.norm())) {
        throw Error(ErrorCode::star_along_radius,
                    "star along the radius vector: the vertical plane (and NROT) is undefined");
    }
    return detail::clamped_asin(u_plane_normal.normalized().dot(u.cross(vertical_normal / n)));
}

}  // namespace starhorizon::geometry
