#pragma once
/// @file horizon.hpp
/// The sighted horizon point: method 1 (trunnion only, damped Newton on the limb conditions) and
/// method 2 (sextant line of sight, closed form), and how each point moves with the horizon
/// altitude h (docs/model.md §5; 69-FM-326 secs. 8.1, 8.2, eqs. 4-16).
///
/// All vectors are in body-fixed axes; positions in km, directions unit.
/// @see share/doc/starhorizon/model.md §5

#include <cmath>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include "starhorizon/error.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"
#include "starhorizon/geometry/validate.hpp"

namespace starhorizon::geometry {

/// Which limb point the crew sighted: the near horizon (the limb point on the star's side,
/// where the star-limb angle is least) or the far horizon (across the disc, where it is greatest).
enum class Horizon { near, far };

/// "N" or "F", as cards and reports write it.
constexpr const char* to_string(Horizon horizon) noexcept {
    return horizon == Horizon::near ? "N" : "F";
}

/// Tolerances and limits of the method-1 Newton iteration.
struct NewtonSettings {
    int max_iterations = 25;
    /// Converged only when the last step is below this fraction of |Rs| ...
    double step_tolerance = 1e-12;
    /// ... and every normalised limb condition (see LimbConditions) is below this.
    double residual_tolerance = 1e-12;
};

/// Outcome of the method-1 iteration. Non-convergence is a result, not an exception: the caller
/// (the estimator, the report) decides what to do with it.
enum class SolveStatus {
    converged,
    iteration_limit,         ///< max_iterations steps taken without meeting both tolerances
    singular_jacobian,       ///< the 3x3 Jacobian of the conditions is numerically singular
    no_descent,              ///< the damped step could not reduce the conditions any further
    wrong_stationary_point,  ///< converged to a limb point that is not the requested extremum
};

constexpr std::string_view to_string(SolveStatus status) noexcept {
    switch (status) {
        case SolveStatus::converged:
            return "converged";
        case SolveStatus::iteration_limit:
            return "iteration limit reached";
        case SolveStatus::singular_jacobian:
            return "singular Jacobian";
        case SolveStatus::no_descent:
            return "damped step found no descent";
        case SolveStatus::wrong_stationary_point:
            return "converged to a limb point that is not the requested near/far extremum";
    }
    return "unknown";
}

/// The three method-1 conditions at a trial point, each normalised to be dimensionless and
/// scale-free (relative), so one tolerance serves every range and body:
///     on_surface = F(Rs) - 1
///     tangent    = (Rs - Rv) . N(Rs) / (|Rs - Rv| |N(Rs)|)         (cosine of LOS to normal)
///     in_plane   = [(Rs - Rv) x U] . N(Rs) / (|Rs - Rv| |N(Rs)|)
struct LimbConditions {
    double on_surface = 0.0;
    double tangent = 0.0;
    double in_plane = 0.0;
    [[nodiscard]] double max_abs() const {
        return std::fmax(std::fabs(on_surface), std::fmax(std::fabs(tangent), std::fabs(in_plane)));
    }
};

/// Result of the method-1 horizon solve.
struct HorizonPoint {
    Eigen::Vector3d r_km = Eigen::Vector3d::Zero();  ///< Rs, body-fixed (km): the last iterate
    int iterations = 0;                              ///< Newton steps taken
    SolveStatus status = SolveStatus::iteration_limit;
    double residual = 0.0;  ///< LimbConditions::max_abs() at r_km
    [[nodiscard]] bool converged() const { return status == SolveStatus::converged; }
};

/// Normalised method-1 conditions at Rs (see LimbConditions).
/// @param[in] body  horizon ellipsoid (already augmented by h)
/// @param[in] r_horizon_km  trial horizon point Rs, body-fixed (km)
/// @param[in] r_vehicle_km  vehicle position Rv, body-fixed (km)
/// @param[in] u_star  apparent star direction U, body-fixed (unit)
inline LimbConditions method1_conditions(const Ellipsoid& body, const Eigen::Vector3d& r_horizon_km,
                                         const Eigen::Vector3d& r_vehicle_km, const Eigen::Vector3d& u_star) {
    const Eigen::Vector3d los = r_horizon_km - r_vehicle_km;
    const Eigen::Vector3d normal = body.N(r_horizon_km);
    const double scale = los.norm() * normal.norm();
    return {body.F(r_horizon_km) - 1.0, los.dot(normal) / scale, los.cross(u_star).dot(normal) / scale};
}

namespace detail {
/// F(x) F(y) - (x' M y)^2, evaluated without cancellation as |x' x y'|^2 with x' = x ./ (a, b, c)
/// (Lagrange's identity in the scaled space): it is small when x and y are nearly parallel, as
/// Rv and the line of sight to a limb seen from far away are.
inline double cross_m(const Ellipsoid& body, const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
    const Eigen::Vector3d& inverse_axes = body.inverse_semi_axes_per_km();
    return x.cwiseProduct(inverse_axes).cross(y.cwiseProduct(inverse_axes)).squaredNorm();
}

/// A vehicle position and a direction in the scaled space p = R ./ (a, b, c), where the ellipsoid
/// is the unit sphere, with the products that the sighting checks and the limb need:
/// F(Rv) = |q|^2, N(Rv).u = q.u', F(u) = |u'|^2 and F(Rv) F(u) - (N(Rv).u)^2 = |q x u'|^2.
struct ScaledSighting {
    Eigen::Vector3d q;         ///< Rv ./ (a, b, c)
    Eigen::Vector3d u_scaled;  ///< u ./ (a, b, c) (1/km)
    double f_v = 0.0, g = 0.0, f_u = 0.0, cross = 0.0;
    ScaledSighting(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km, const Eigen::Vector3d& u)
        : q(r_vehicle_km.cwiseProduct(body.inverse_semi_axes_per_km())),
          u_scaled(u.cwiseProduct(body.inverse_semi_axes_per_km())),
          f_v(q.squaredNorm()),
          g(q.dot(u_scaled)),
          f_u(u_scaled.squaredNorm()),
          cross(q.cross(u_scaled).squaredNorm()) {}
};

/// check_sighting_geometry on its scaled products (see there).
inline void check_scaled_sighting(const ScaledSighting& s, const Eigen::Vector3d& r_vehicle_km,
                                  const Eigen::Vector3d& u, const char* what, bool reject_occultation) {
    if (!(s.f_v > 1.0 + 1e-12)) {
        throw Error(ErrorCode::vehicle_inside_body,
                    "vehicle position " + detail::format_vector(r_vehicle_km) +
                        " km is on or inside the horizon ellipsoid (F(Rv) = " + std::to_string(s.f_v) + ")");
    }
    // F(U)F(Rv) - g^2 >= 0 by Cauchy-Schwarz in the M metric; zero iff U is parallel to Rv.
    if (!(s.cross > 1e-14 * s.f_u * s.f_v)) {
        throw Error(ErrorCode::star_along_radius,
                    std::string(what) + " " + detail::format_vector(u) +
                        " is parallel to the vehicle radius vector: the measurement plane is "
                        "undefined");
    }
    if (reject_occultation && s.g < 0.0 && s.g * s.g >= s.f_u * (s.f_v - 1.0)) {
        throw Error(ErrorCode::star_occulted, std::string(what) + " " + detail::format_vector(u) +
                                                  " passes through the body (occulted)");
    }
}
}  // namespace detail

/// Checks the preconditions shared by both methods and throws a typed Error when one fails:
/// F(Rv) > 1 (vehicle outside the ellipsoid), direction not parallel to Rv, and, when
/// `reject_occultation`, the direction not passing through the body. With g = N(Rv).U the
/// direction is occulted iff g < 0 and g^2 >= F(U) (F(Rv) - 1) (docs/model.md §5).
/// @param[in] body  horizon ellipsoid (augmented by h)
/// @param[in] r_vehicle_km  Rv, body-fixed (km)
/// @param[in] u  unit direction (star, or method 2's landmark line of sight), body-fixed
/// @param[in] what  name of u for messages ("star direction", "landmark line of sight")
inline void check_sighting_geometry(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km,
                                    const Eigen::Vector3d& u, const char* what, bool reject_occultation) {
    detail::check_scaled_sighting(detail::ScaledSighting(body, r_vehicle_km, u), r_vehicle_km, u, what,
                                  reject_occultation);
}

/// The tangent point from Rv in the plane of Rv and u through the body centre (69-FM-326
/// eqs. 7-9; also method 2's closed form, eq. 16):
///     Rs = K1 u + K2 Rv,  K1 = sign sqrt((F(Rv) - 1) / (F(u) F(Rv) - (N(Rv).u)^2)),
///     K2 = (1 - K1 N(Rv).u) / F(Rv)
/// with the denominator of K1 evaluated as detail::cross_m (no cancellation at long range).
/// @param[in] sign  +1 for the tangent point on u's side, -1 for the opposite one
/// Notes: preconditions as check_sighting_geometry (not re-checked here).
inline Eigen::Vector3d tangent_point_in_plane(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km,
                                              const Eigen::Vector3d& u, double sign) {
    const double f_v = body.F(r_vehicle_km);
    const double g = body.bilinear(r_vehicle_km, u);
    const double k1 = sign * std::sqrt((f_v - 1.0) / detail::cross_m(body, r_vehicle_km, u));
    const double k2 = (1.0 - k1 * g) / f_v;
    return k1 * u + k2 * r_vehicle_km;
}

namespace detail {

/// Star-limb angle from Rv to a horizon point, rad (no aberration: the geometric condition).
inline double limb_angle(const Eigen::Vector3d& r_horizon_km, const Eigen::Vector3d& r_vehicle_km,
                         const Eigen::Vector3d& u_star) {
    const Eigen::Vector3d los = r_horizon_km - r_vehicle_km;
    return std::atan2(los.cross(u_star).norm(), los.dot(u_star));
}

/// cos and sin of an angle step, by their series when it is small (|d| < 1e-3 rad: the first
/// omitted terms, d^8/8! and d^9/9!, are below 1e-29, far under a rounding) and by libm otherwise:
/// a Newton step along the limb near its root is tiny, and the series costs a few multiplications.
struct SmallRotation {
    double cos = 1.0, sin = 0.0;
    explicit SmallRotation(double d) {
        if (std::fabs(d) < 1e-3) {
            const double d2 = d * d;
            cos = 1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 * (1.0 / 720.0)));
            sin = d * (1.0 - d2 * (1.0 / 6.0 - d2 * (1.0 / 120.0 - d2 * (1.0 / 5040.0))));
        } else {
            cos = std::cos(d);
            sin = std::sin(d);
        }
    }
};

/// The limb seen from Rv, as a circle (docs/model.md §5). In the scaled space p = R ./ (a, b, c)
/// the ellipsoid is the unit sphere, and its points where the line of sight from Rv is tangent
/// (F = 1 and (R - Rv).N(R) = 0, i.e. p.q = 1 with q = Rv ./ (a, b, c)) the circle
///     p(theta) = q / |q|^2 + rho (cos theta e1 + sin theta e2),   rho = sqrt(1 - 1/|q|^2),
/// e1 the unit vector toward the in-plane tangent point of eqs. 7-9 (so theta = 0 is that point;
/// `sign` picks the near or the far one) and e2 = unit(q) x e1. Along it the line of sight is
///     L(theta) = Rs - Rv = A + B cos theta + C sin theta,
///     A = -rho^2 Rv,  B = rho (a, b, c) .* e1,  C = rho (a, b, c) .* e2,
/// and the star-limb angle alpha is stationary where
///     G(theta) = (T.U) |L|^2 - (L.U)(L.T) = |L|^3 d(cos alpha)/d theta = 0,   T = dL/dtheta,
/// the third limb condition: the normal in the plane of the line of sight and the star.
/// Preconditions as check_sighting_geometry (not re-checked here).
class LimbCircle {
public:
    /// @param[in] sign  +1: theta = 0 is the tangent point on u's side; -1: the opposite one
    LimbCircle(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km, const Eigen::Vector3d& u,
               double sign)
        : LimbCircle(body, ScaledSighting(body, r_vehicle_km, u), r_vehicle_km, u, sign) {}
    /// The same from the sighting's scaled products, already checked.
    LimbCircle(const Ellipsoid& body, const ScaledSighting& scaled, const Eigen::Vector3d& r_vehicle_km,
               const Eigen::Vector3d& u, double sign)
        : axes_km_(body.semi_axes_km()), u_(u) {
        const double qq = scaled.f_v;
        const double inverse_qq = 1.0 / qq;
        const double rho2 = (qq - 1.0) * inverse_qq;
        // The part of u' normal to q, of length |q x u'| / |q| (Lagrange's identity), so that
        // rho e1 = sign sqrt((|q|^2 - 1) / |q x u'|^2) u'_perp and rho e2 = unit(q) x (rho e1).
        const Eigen::Vector3d u_perp = scaled.u_scaled - (scaled.g * inverse_qq) * scaled.q;
        centre_ = inverse_qq * scaled.q;
        e1_ = (sign * std::sqrt((qq - 1.0) / scaled.cross)) * u_perp;
        e2_ = (1.0 / std::sqrt(qq)) * scaled.q.cross(e1_);
        a_ = -rho2 * r_vehicle_km;
        b_ = axes_km_.cwiseProduct(e1_);
        c_ = axes_km_.cwiseProduct(e2_);
    }

    /// Rs(theta), body-fixed (km), from (cos theta, sin theta); from the scaled circle, which
    /// keeps its rounding that of |Rs|, not of |Rv|.
    [[nodiscard]] Eigen::Vector3d point_km(double cos_t, double sin_t) const {
        return axes_km_.cwiseProduct(centre_ + cos_t * e1_ + sin_t * e2_);
    }

    /// G and its derivative at theta, with the sizes that make them dimensionless.
    struct Stationarity {
        double g_km3 = 0.0;   ///< G (km^3)
        double dg_km3 = 0.0;  ///< dG/dtheta (km^3 per rad)
        double ll_km2 = 0.0;  ///< |L|^2 (km^2)
        double tt_km2 = 0.0;  ///< |T|^2 = |dRs/dtheta|^2 (km^2 per rad^2); G's size is |T| |L|^2
        [[nodiscard]] double scale_km3() const { return std::sqrt(tt_km2) * ll_km2; }
    };
    /// @param[in] with_derivative  false: dg_km3 is left 0 (the line search needs G only)
    [[nodiscard]] Stationarity at(double cos_t, double sin_t, bool with_derivative) const {
        const Eigen::Vector3d l = a_ + cos_t * b_ + sin_t * c_;
        const Eigen::Vector3d t = cos_t * c_ - sin_t * b_;
        const double lu = l.dot(u_), tu = t.dot(u_), ll = l.squaredNorm(), lt = l.dot(t),
                     tt = t.squaredNorm();
        Stationarity out;
        out.g_km3 = tu * ll - lu * lt;
        out.ll_km2 = ll;
        out.tt_km2 = tt;
        if (with_derivative) {
            // T' = d^2 L / d theta^2 = A - L.
            const Eigen::Vector3d t_prime = a_ - l;
            out.dg_km3 = t_prime.dot(u_) * ll + tu * lt - lu * (tt + t_prime.dot(l));
        }
        return out;
    }

private:
    Eigen::Vector3d axes_km_, u_;
    Eigen::Vector3d centre_, e1_, e2_;  // the scaled circle: centre and its two radii rho e1, rho e2
    Eigen::Vector3d a_, b_, c_;         // L(theta) = A + B cos theta + C sin theta (km)
};

/// Whether a stationary point is the requested extremum of the star-limb angle along the limb:
/// the near horizon its minimum (cos alpha a maximum, dG/dtheta < 0), the far one its maximum.
inline bool is_requested_extremum(const LimbCircle::Stationarity& at_root, Horizon horizon) {
    return horizon == Horizon::near ? at_root.dg_km3 < 0.0 : at_root.dg_km3 > 0.0;
}

}  // namespace detail

/// Method 1: the horizon point Rs that satisfies, on the augmented ellipsoid,
///     F(Rs) = 1,  (Rs - Rv).N(Rs) = 0,  [(Rs - Rv) x U].N(Rs) = 0     (69-FM-326 eqs. 4-6).
/// The first two hold by construction on the limb circle (detail::LimbCircle); the third is
/// solved along it for the angle theta by Newton's method with the analytic derivative, from
/// the in-plane tangent point (eqs. 7-9, theta = 0, near or far), each step halved until |G|
/// decreases.
///
/// @param[in] body  horizon ellipsoid (a0 + h, b0 + h, c0 + h)
/// @param[in] r_vehicle_km  Rv, body-fixed (km)
/// @param[in] u_star  apparent star direction U, body-fixed (unit; normalised here)
/// @param[in] horizon  near or far
/// @return the point with its iteration count and status. Converged only when every normalised
///     condition is below settings.residual_tolerance and the last step moved Rs by less than
///     settings.step_tolerance |Rs|, and the point is the requested extremum of the star-limb
///     angle (a strongly triaxial body has up to four stationary points on the limb).
/// @throws Error for non-finite input (non_finite_input), F(Rv) <= 1 (vehicle_inside_body),
///     U parallel to Rv (star_along_radius), an occulted star (star_occulted).
/// Notes: the 1970 test (step below 1e-6 e.r., 6 m) is far too loose for a 1e-9 rad model; on the
///     Fischer ellipsoid this converges in at most 4 steps.
inline HorizonPoint solve_horizon_method1(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km,
                                          const Eigen::Vector3d& u_star_in, Horizon horizon,
                                          const NewtonSettings& settings = {}) {
    detail::require_finite(r_vehicle_km, "vehicle position");
    const Eigen::Vector3d u = detail::require_direction(u_star_in, "star direction");
    const detail::ScaledSighting scaled(body, r_vehicle_km, u);
    detail::check_scaled_sighting(scaled, r_vehicle_km, u, "star direction", true);

    const detail::LimbCircle limb(body, scaled, r_vehicle_km, u, horizon == Horizon::near ? 1.0 : -1.0);
    HorizonPoint result;
    double cos_t = 1.0, sin_t = 0.0;  // theta = 0: the in-plane tangent point
    // Squares throughout: the tests below need no square root.
    const double step_limit_km2 =
        settings.step_tolerance * settings.step_tolerance * limb.point_km(1.0, 0.0).squaredNorm();
    detail::LimbCircle::Stationarity s = limb.at(cos_t, sin_t, true);
    for (result.iterations = 1; result.iterations <= settings.max_iterations; ++result.iterations) {
        // Singular: |dG/dtheta| <= 1e-14 |T| |L|^2.
        if (!(s.dg_km3 * s.dg_km3 > 1e-28 * s.tt_km2 * s.ll_km2 * s.ll_km2)) {
            result.status = SolveStatus::singular_jacobian;
            break;
        }
        const double step = -s.g_km3 / s.dg_km3;
        const double merit = std::fabs(s.g_km3);
        double cos_trial = 0.0, sin_trial = 0.0;
        const auto turn = [&](double dtheta) {
            const detail::SmallRotation r(dtheta);
            cos_trial = cos_t * r.cos - sin_t * r.sin;
            sin_trial = sin_t * r.cos + cos_t * r.sin;
        };
        // A step that moves Rs by less than the tolerance is the last, taken as it is: G there is
        // at rounding level (and so is the difference to the point before).
        if (step * step * s.tt_km2 <= step_limit_km2) {
            turn(step);
            cos_t = cos_trial;
            sin_t = sin_trial;
            result.status = SolveStatus::converged;
            break;
        }
        double t = 1.0;
        turn(step);
        detail::LimbCircle::Stationarity trial = limb.at(cos_trial, sin_trial, true);
        while (!(std::fabs(trial.g_km3) < merit) && t > 1.0 / 1024.0) {
            t *= 0.5;
            turn(t * step);
            trial = limb.at(cos_trial, sin_trial, true);
        }
        if (!(std::fabs(trial.g_km3) < merit)) {
            result.status = SolveStatus::no_descent;
            break;
        }
        cos_t = cos_trial;
        sin_t = sin_trial;
        s = trial;
    }
    if (result.iterations > settings.max_iterations) {
        result.iterations = settings.max_iterations;
        result.status = SolveStatus::iteration_limit;
    }
    result.r_km = limb.point_km(cos_t, sin_t);
    result.residual = method1_conditions(body, result.r_km, r_vehicle_km, u).max_abs();
    if (result.converged() && !(result.residual <= settings.residual_tolerance)) {
        result.status = SolveStatus::no_descent;
    }
    if (result.converged() && !detail::is_requested_extremum(s, horizon)) {
        result.status = SolveStatus::wrong_stationary_point;
    }
    return result;
}

/// Method 2: the horizon point in the plane of Rv and the sextant's landmark line of sight U'
/// (69-FM-326 eqs. 12a-c, 16): Rs = K1 U' + K2 Rv with K1 > 0 for near and far alike (U' points
/// at the sighted limb).
/// @param[in] body  horizon ellipsoid (a0 + h, b0 + h, c0 + h)
/// @param[in] r_vehicle_km  Rv, body-fixed (km)
/// @param[in] u_landmark  landmark line of sight U', body-fixed (unit; normalised here)
/// @throws Error for non-finite input, F(Rv) <= 1, U' parallel to Rv.
inline Eigen::Vector3d horizon_point_method2(const Ellipsoid& body, const Eigen::Vector3d& r_vehicle_km,
                                             const Eigen::Vector3d& u_landmark_in) {
    detail::require_finite(r_vehicle_km, "vehicle position");
    const Eigen::Vector3d u = detail::require_direction(u_landmark_in, "landmark line of sight");
    check_sighting_geometry(body, r_vehicle_km, u, "landmark line of sight", false);
    return tangent_point_in_plane(body, r_vehicle_km, u, 1.0);
}

namespace detail {

/// dRs/dh from the implicit function theorem on conditions G(Rs, h) = 0 whose first two rows are
/// the surface and tangency conditions and whose third row has gradient `grad3` and
/// h-derivative `dg3_dh`. Throws singular_matrix when the Jacobian is singular.
inline Eigen::Vector3d implicit_dr_dh(const Ellipsoid& body, const Eigen::Vector3d& rs,
                                      const Eigen::Vector3d& rv, const Eigen::Vector3d& grad3,
                                      double dg3_dh) {
    const Eigen::Vector3d& m = body.m_diagonal();
    const Eigen::Vector3d dm = body.dm_dh_diagonal();
    const Eigen::Vector3d dm_rs = dm.cwiseProduct(rs);
    Eigen::Matrix3d jac;
    jac.row(0) = 2.0 * m.cwiseProduct(rs);
    jac.row(1) = m.cwiseProduct(2.0 * rs - rv);
    jac.row(2) = grad3;
    const Eigen::Vector3d dg_dh(rs.dot(dm_rs), (rs - rv).dot(dm_rs), dg3_dh);
    const double det = jac.determinant();
    // Singular: |det| <= 1e-14 times the product of the row lengths (compared squared).
    if (!(det * det >
          1e-28 * jac.row(0).squaredNorm() * jac.row(1).squaredNorm() * jac.row(2).squaredNorm())) {
        throw Error(ErrorCode::singular_matrix,
                    "horizon conditions are singular at Rs = " + format_vector(rs) + " km: dRs/dh undefined");
    }
    return -(jac.inverse() * dg_dh);
}

}  // namespace detail

/// dRs/dh for method 1 (km/km): differentiates the three method-1 conditions implicitly, the
/// ellipsoid growing as (a0 + h, b0 + h, c0 + h).
/// @param[in] body  horizon ellipsoid at h; @param[in] r_horizon_km  converged Rs (km)
/// @param[in] r_vehicle_km  Rv (km); @param[in] u_star  apparent star U (unit); body-fixed axes
inline Eigen::Vector3d horizon_point_dh_method1(const Ellipsoid& body, const Eigen::Vector3d& r_horizon_km,
                                                const Eigen::Vector3d& r_vehicle_km,
                                                const Eigen::Vector3d& u_star) {
    const Eigen::Vector3d los = r_horizon_km - r_vehicle_km;
    const Eigen::Vector3d los_x_u = los.cross(u_star);
    const Eigen::Vector3d grad3 =
        u_star.cross(body.N(r_horizon_km)) + body.m_diagonal().cwiseProduct(los_x_u);
    const double dg3_dh = los_x_u.dot(body.dm_dh_diagonal().cwiseProduct(r_horizon_km));
    return detail::implicit_dr_dh(body, r_horizon_km, r_vehicle_km, grad3, dg3_dh);
}

/// dRs/dh for method 2 (km/km): the point stays in the plane (Rv x U').Rs = 0.
/// @param[in] u_landmark  landmark line of sight U' (unit), body-fixed; others as method 1
inline Eigen::Vector3d horizon_point_dh_method2(const Ellipsoid& body, const Eigen::Vector3d& r_horizon_km,
                                                const Eigen::Vector3d& r_vehicle_km,
                                                const Eigen::Vector3d& u_landmark) {
    return detail::implicit_dr_dh(body, r_horizon_km, r_vehicle_km, r_vehicle_km.cross(u_landmark), 0.0);
}

}  // namespace starhorizon::geometry
