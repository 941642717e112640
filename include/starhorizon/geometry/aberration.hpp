#pragma once
/// @file aberration.hpp
/// Classical first-order stellar aberration of the star and of the horizon line of sight
/// (docs/model.md §5; 69-FM-326 eqs. 17 and 19).
/// @see share/doc/starhorizon/model.md §5

#include <Eigen/Core>

#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/validate.hpp"

namespace starhorizon::geometry {

/// Apparent direction of a source seen by an observer moving with velocity v:
///     u_apparent = unit( u + v / c )
/// Both vectors in the same inertial axes (any: BRCS for the star, body-fixed-oriented axes for
/// the horizon line of sight).
/// @param[in] u  geometric (unaberrated) direction to the source (unit; normalised here)
/// @param[in] v_observer_km_s  observer velocity in the frame where u is geometric (km/s)
/// @return apparent direction (unit)
/// Notes: first order in v/c, as the note and the flight program. Against the relativistic
///     formula (ERFA eraAb) the difference is of order (v/c)^2: about 5e-9 rad at 30 km/s.
inline Eigen::Vector3d apparent_direction(const Eigen::Vector3d& u, const Eigen::Vector3d& v_observer_km_s) {
    detail::require_finite(v_observer_km_s, "observer velocity");
    const Eigen::Vector3d u_unit = detail::require_direction(u, "source direction");
    return (u_unit + v_observer_km_s / constants::speed_of_light_km_s).normalized();
}

/// Apparent star direction (69-FM-326 eq. 19, before the rotation theta(t) into body axes):
///     U_brcs = unit( UM + (Vsp + V) / c )
/// @param[in] u_catalog_brcs  catalog star direction at the date, BRCS (unit)
/// @param[in] v_body_barycentric_km_s  Vsp: horizon body's velocity relative to the solar-system
///     barycentre, BRCS (km/s)
/// @param[in] v_vehicle_km_s  V: CSM inertial velocity relative to the horizon body, BRCS (km/s)
/// @return apparent star direction, BRCS (unit)
inline Eigen::Vector3d apparent_star_direction(const Eigen::Vector3d& u_catalog_brcs,
                                               const Eigen::Vector3d& v_body_barycentric_km_s,
                                               const Eigen::Vector3d& v_vehicle_km_s) {
    return apparent_direction(u_catalog_brcs, v_body_barycentric_km_s + v_vehicle_km_s);
}

/// Apparent line of sight from the vehicle to the horizon point (69-FM-326 eq. 17):
///     Uc = unit( unit(Rs - Rv) + V / c )
/// @param[in] los_km  Rs - Rv, body-fixed (km)
/// @param[in] v_vehicle_km_s  V: CSM inertial velocity relative to the body, rotated into
///     body-fixed axes (km/s) (not the velocity in the rotating frame; docs/model.md §5)
inline Eigen::Vector3d apparent_horizon_los(const Eigen::Vector3d& los_km,
                                            const Eigen::Vector3d& v_vehicle_km_s) {
    return apparent_direction(los_km, v_vehicle_km_s);
}

}  // namespace starhorizon::geometry
