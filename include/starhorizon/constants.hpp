#pragma once
/// @file constants.hpp
/// Physical and flight-software constants, each with its unit and source on its line.
/// (WGS84 is taken from GeographicLib::Constants where it is used, not retyped here.)

namespace starhorizon::constants {

inline constexpr double pi = 3.141592653589793238462643383279502884;
inline constexpr double deg_to_rad = pi / 180.0;
inline constexpr double rad_to_deg = 180.0 / pi;
inline constexpr double arcsec_to_rad = pi / 648000.0;
inline constexpr double mas_to_rad = arcsec_to_rad / 1000.0;  ///< milliarcseconds (ERFA's ERFA_DMAS2R)
inline constexpr double mrad_to_rad = 1e-3;  ///< milliradians: the unit of bias, sigmas and residuals

/// Speed of light in vacuum, km/s (exact; SI definition, docs/model.md §3).
inline constexpr double speed_of_light_km_s = 299792.458;

/// The deck's unit of length: 1 earth radius (e.r.), km (69-FM-326 sec. 4; docs/model.md §3). A deck may
/// override it.
inline constexpr double earth_radius_unit_km = 6378.166;

/// Fischer 1960 ellipsoid, the flight software's Earth horizon model, km (docs/model.md §3).
inline constexpr double fischer1960_equatorial_km = 6378.166;
inline constexpr double fischer1960_polar_km = 6356.784;

/// Mean lunar radius used as the Moon's horizon sphere, km (docs/model.md §3).
inline constexpr double moon_radius_km = 1738.09;

/// Offset of the optics shaft axis from +Z_NB toward +X_NB, rad. The note's value,
/// 32 deg 31' 23.15" (69-FM-326 sec. 8.2), is the default.
inline constexpr double optics_shaft_offset_note_rad = (32.0 + 31.0 / 60.0 + 23.15 / 3600.0) * deg_to_rad;
/// The same offset as coded in the flight program (Comanche055), 32.523 deg, rad.
inline constexpr double optics_shaft_offset_flight_rad = 32.523 * deg_to_rad;

/// Trunnion CDU: 2^17 counts a revolution, rad per count (docs/model.md §3; 0.047937 mrad a count).
inline constexpr double trunnion_rad_per_count = 2.0 * pi / 131072.0;
/// Shaft and IMU gimbal CDUs: 2^15 counts a revolution, rad per count (docs/model.md §3).
inline constexpr double shaft_rad_per_count = 2.0 * pi / 32768.0;
inline constexpr double gimbal_rad_per_count = 2.0 * pi / 32768.0;
/// The trunnion CDU reads -7200 counts at TA = 0: its zero is 7200 counts = 19.775 deg (docs/model.md §5).
inline constexpr long trunnion_zero_counts = 7200;

/// The flight program's gimbal-lock alarm threshold on the middle gimbal, rad (60 deg).
inline constexpr double middle_gimbal_alarm_rad = 60.0 * deg_to_rad;

/// The Apollo 11 CMC's P23 measurement variance, VARIANCE = |RCLL|^2 TRUNVAR + VARSUBL3
/// (Comanche055 P20-P25.agc pp. 626, 631): TRUNVAR, the sextant's variance, rad^2 (sigma
/// 0.05 mrad), and VARSUBL3, the floor, m^2 (1 nmi squared, 1852^2).
inline constexpr double cmc_trunnion_variance_rad2 = 2.5e-9;
inline constexpr double cmc_variance_floor_m2 = 3429904.0;

/// Astronomical unit, km (IAU 2012 Resolution B2, exact).
inline constexpr double au_km = 149597870.7;

/// Gravitational parameters GM, km^3/s^2, of the JPL ephemeris the predictor reads with them
/// (DE440: Park et al. 2021, AJ 161:105, header constants GMS, GM of the Earth and the Moon from
/// GMB and EMRAT).
inline constexpr double gm_sun_km3_s2 = 132712440041.279419;
inline constexpr double gm_earth_km3_s2 = 398600.435507;
inline constexpr double gm_moon_km3_s2 = 4902.800118;

/// Earth zonal harmonics (unnormalised J_n = -C_n0) and their reference radius, JGM-3
/// (Tapley et al. 1996, as tabulated in Vallado, Fundamentals of Astrodynamics): J2, J3, J4; km.
inline constexpr double earth_gravity_radius_km = 6378.1363;
inline constexpr double earth_j2 = 1.082626683553151e-3;
inline constexpr double earth_j3 = -2.532656485353e-6;
inline constexpr double earth_j4 = -1.619621591367e-6;

/// Moon J2 and reference radius, GRAIL GL0660B (Konopliv et al. 2013: normalised
/// C20 = -9.0880e-5, J2 = -sqrt(5) C20); km.
inline constexpr double moon_gravity_radius_km = 1738.0;
inline constexpr double moon_j2 = 2.03214e-4;

}  // namespace starhorizon::constants
