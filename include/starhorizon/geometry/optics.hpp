#pragma once
/// @file optics.hpp
/// The command-module sextant and IMU chain (docs/model.md §5; Apollo CM conventions of the Comanche055
/// flight program): sextant lines of sight in navigation-base (NB) axes from the shaft (SA) and
/// trunnion (TA) angles, NB <- SM from the gimbal angles, and the inverses the flight program
/// computes (CALCGA: gimbal angles; CALCSXA: sextant angles).
///
/// Frames: SM = IMU stable member, defined by REFSMMAT (v_sm = refsmmat * v_brcs: rows of
/// REFSMMAT are the SM axes in BRCS); NB = navigation base (CM body axes);
/// SXT = the sextant's shaft frame, whose z axis is the shaft axis: v_nb = nb_from_sxt * v_sxt.
/// @see share/doc/starhorizon/model.md §5

#include <cmath>
#include <sstream>

#include <Eigen/Core>

#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/validate.hpp"

namespace starhorizon::geometry {

/// IMU gimbal angles (rad): inner about Y, middle about Z, outer about X (docs/model.md §5). Any real
/// value is accepted (a CDU shows [0, 2 pi)).
struct GimbalAngles {
    double inner_rad = 0.0;
    double middle_rad = 0.0;
    double outer_rad = 0.0;
};

/// Sextant angles (rad): shaft SA (any real), trunnion TA in [0, pi/2). TA is the full angle
/// between the star line of sight and the landmark (fixed) line of sight.
struct SextantAngles {
    double shaft_rad = 0.0;
    double trunnion_rad = 0.0;
};

/// Rotation SXT -> NB: the shaft axis tilted by eps from +Z_NB toward +X_NB,
///     v_nb = nb_from_sxt * v_sxt,  nb_from_sxt = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
/// @param[in] shaft_offset_rad  eps (rad); constants::optics_shaft_offset_note_rad by default
inline Eigen::Matrix3d nb_from_sxt(double shaft_offset_rad = constants::optics_shaft_offset_note_rad) {
    detail::require_finite(shaft_offset_rad, "optics shaft-axis offset");
    const double s = std::sin(shaft_offset_rad);
    const double c = std::cos(shaft_offset_rad);
    Eigen::Matrix3d a;
    a << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
    return a;
}

/// Throws trunnion_out_of_range unless 0 <= TA < pi/2.
inline void require_trunnion_in_range(double trunnion_rad) {
    detail::require_finite(trunnion_rad, "trunnion angle");
    if (!(trunnion_rad >= 0.0 && trunnion_rad < constants::pi / 2.0)) {
        std::ostringstream os;
        os.precision(10);
        os << "trunnion angle " << trunnion_rad * constants::rad_to_deg << " deg is outside [0, 90) deg";
        throw Error(ErrorCode::trunnion_out_of_range, os.str());
    }
}

/// Sextant star line of sight in NB (unit):
///     u_nb = nb_from_sxt * (sin TA cos SA, sin TA sin SA, cos TA)'
/// @throws Error(trunnion_out_of_range) unless 0 <= TA < 90 deg; non_finite_input.
inline Eigen::Vector3d star_los_nb(const SextantAngles& angles,
                                   double shaft_offset_rad = constants::optics_shaft_offset_note_rad) {
    detail::require_finite(angles.shaft_rad, "shaft angle");
    require_trunnion_in_range(angles.trunnion_rad);
    const double st = std::sin(angles.trunnion_rad);
    const Eigen::Vector3d v_sxt(st * std::cos(angles.shaft_rad), st * std::sin(angles.shaft_rad),
                                std::cos(angles.trunnion_rad));
    return nb_from_sxt(shaft_offset_rad) * v_sxt;
}

/// Sextant landmark (fixed) line of sight in NB: the shaft axis, (sin eps, 0, cos eps)'.
inline Eigen::Vector3d landmark_los_nb(double shaft_offset_rad = constants::optics_shaft_offset_note_rad) {
    return nb_from_sxt(shaft_offset_rad).col(2);
}

/// Unit normal of the measurement plane, un = unit(S x L) with S the star and L the landmark
/// line of sight; in NB: un = nb_from_sxt * (sin SA, -cos SA, 0)' (docs/model.md §8).
inline Eigen::Vector3d measurement_plane_normal_nb(
    double shaft_rad, double shaft_offset_rad = constants::optics_shaft_offset_note_rad) {
    detail::require_finite(shaft_rad, "shaft angle");
    return nb_from_sxt(shaft_offset_rad) * Eigen::Vector3d(std::sin(shaft_rad), -std::cos(shaft_rad), 0.0);
}

/// Rotation SM -> NB from the gimbal angles:
///     v_nb = nb_from_sm * v_sm,  nb_from_sm = Q3(OG) Q2(MG) Q1(IG)
///     Q1 = [[cI,0,-sI],[0,1,0],[sI,0,cI]]  Q2 = [[cM,sM,0],[-sM,cM,0],[0,0,1]]
///     Q3 = [[1,0,0],[0,cO,sO],[0,-sO,cO]]
inline Eigen::Matrix3d nb_from_sm(const GimbalAngles& gimbals) {
    detail::require_finite(gimbals.inner_rad, "inner gimbal angle");
    detail::require_finite(gimbals.middle_rad, "middle gimbal angle");
    detail::require_finite(gimbals.outer_rad, "outer gimbal angle");
    const double ci = std::cos(gimbals.inner_rad), si = std::sin(gimbals.inner_rad);
    const double cm = std::cos(gimbals.middle_rad), sm = std::sin(gimbals.middle_rad);
    const double co = std::cos(gimbals.outer_rad), so = std::sin(gimbals.outer_rad);
    Eigen::Matrix3d q1, q2, q3;
    q1 << ci, 0.0, -si, 0.0, 1.0, 0.0, si, 0.0, ci;
    q2 << cm, sm, 0.0, -sm, cm, 0.0, 0.0, 0.0, 1.0;
    q3 << 1.0, 0.0, 0.0, 0.0, co, so, 0.0, -so, co;
    return q3 * q2 * q1;
}

namespace detail {
/// angle mapped into [0, 2 pi)
inline double wrap_two_pi(double angle_rad) {
    double a = std::fmod(angle_rad, 2.0 * constants::pi);
    if (a < 0.0) a += 2.0 * constants::pi;
    return a >= 2.0 * constants::pi ? 0.0 : a;
}
}  // namespace detail

/// Gimbal angles of an SM -> NB orientation, as the flight program's CALCGA computes them.
/// With n = nb_from_sm (= Q3 Q2 Q1): sin MG = n(0,1), IG = atan2(-n(0,2), n(0,0)),
/// OG = atan2(-n(2,1), n(1,1)).
/// @param[in] nb_from_sm_matrix  orthonormal rotation SM -> NB
/// @return IG and OG in [0, 2 pi), MG in [-pi/2, pi/2]
/// @throws Error(gimbal_lock) when |cos MG| < 1e-9 (inner and outer angles undefined).
/// Notes: accuracy degrades as MG approaches 90 deg; the flight program alarms above
///     constants::middle_gimbal_alarm_rad (60 deg), see near_gimbal_lock().
inline GimbalAngles gimbal_angles(const Eigen::Matrix3d& nb_from_sm_matrix) {
    if (!nb_from_sm_matrix.allFinite()) {
        throw Error(ErrorCode::non_finite_input, "SM-to-NB orientation must be finite");
    }
    const Eigen::Matrix3d& n = nb_from_sm_matrix;
    const double cos_mg = std::hypot(n(0, 0), n(0, 2));
    if (!(cos_mg > 1e-9)) {
        throw Error(ErrorCode::gimbal_lock,
                    "middle gimbal at +/-90 deg (gimbal lock): inner and outer angles undefined");
    }
    GimbalAngles g;
    g.middle_rad = std::atan2(n(0, 1), cos_mg);
    g.inner_rad = detail::wrap_two_pi(std::atan2(-n(0, 2), n(0, 0)));
    g.outer_rad = detail::wrap_two_pi(std::atan2(-n(2, 1), n(1, 1)));
    return g;
}

/// Whether the middle gimbal is beyond the flight program's 60 deg alarm.
inline bool near_gimbal_lock(const GimbalAngles& gimbals) {
    return std::fabs(std::sin(gimbals.middle_rad)) > std::sin(constants::middle_gimbal_alarm_rad);
}

/// Sextant angles that put the star line of sight on a given NB direction, as CALCSXA does:
/// with v = nb_from_sxt' u_nb = (sin TA cos SA, sin TA sin SA, cos TA)',
/// TA = atan2(|v_xy|, v_z), SA = atan2(v_y, v_x) in [0, 2 pi); SA = 270 deg when TA = 0
/// (undefined there, taken below 1e-12 rad; the flight program's choice).
/// @param[in] u_nb  desired star line of sight in NB (unit; normalised here)
/// @throws Error(trunnion_out_of_range) when the direction needs TA >= 90 deg.
inline SextantAngles sextant_angles(const Eigen::Vector3d& u_nb,
                                    double shaft_offset_rad = constants::optics_shaft_offset_note_rad) {
    const Eigen::Vector3d v =
        nb_from_sxt(shaft_offset_rad).transpose() * detail::require_direction(u_nb, "star line of sight");
    SextantAngles a;
    const double sin_ta = std::hypot(v.x(), v.y());
    a.trunnion_rad = std::atan2(sin_ta, v.z());
    require_trunnion_in_range(a.trunnion_rad);
    // Below 1e-12 rad of trunnion the shaft angle is rounding noise: take the flight choice.
    a.shaft_rad =
        sin_ta > 1e-12 ? detail::wrap_two_pi(std::atan2(v.y(), v.x())) : 270.0 * constants::deg_to_rad;
    return a;
}

}  // namespace starhorizon::geometry
