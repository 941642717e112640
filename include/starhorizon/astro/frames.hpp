#pragma once
/// @file frames.hpp
/// Reference frames (docs/model.md §3): the BRCS of a Besselian year, and theta(t) from BRCS to Earth- and
/// Moon-fixed axes. Rotations are named to_from_from: v_to = to_from_from * v_from.
///
/// GCRS/ICRS axes are those of the JPL ephemeris and the Hipparcos catalog.
/// @see share/doc/starhorizon/model.md §3

#include <utility>

#include <Eigen/Core>

namespace starhorizon::astro {

/// The horizon (or central) body.
enum class Body { earth, moon };

const char* to_string(Body body);

/// BRCS of a Besselian year: the mean equator and equinox of epoch B(year).
///     v_brcs = brcs_from_gcrs(year) * v_gcrs
/// Frame bias and IAU 2006 precession from J2000 to the epoch (ERFA eraPmat06); the epoch's TT
/// from eraEpb2jd.
/// @param[in] besselian_year  e.g. 1970.0
Eigen::Matrix3d brcs_from_gcrs(double besselian_year);

/// EME2000 (the mean equator and dynamical equinox of J2000.0, the frame CCSDS messages, GMAT,
/// Orekit and SPICE's "J2000" name) from GCRS: the IAU 2006 frame bias,
///     v_eme2000 = eme2000_from_gcrs() * v_gcrs
/// (ERFA eraBp06's rb: the Fukushima-Williams bias angles at J2000.0, eraPfw06, through eraFw2m).
/// Notes: a constant rotation of 23 mas (1.1e-7 rad: 45 m at the Moon's distance), the same at
///     every date; ICRF and GCRS share their axes (docs/conventions.md).
Eigen::Matrix3d eme2000_from_gcrs();

/// Earth-fixed axes from GCRS: v_ef = earth_fixed_from_gcrs * v_gcrs, with bias-precession-
/// nutation to the true equator and equinox of date (IAU 2006/2000A, eraPnm06a) then Greenwich
/// apparent sidereal time (eraGst06a's, from that same matrix by eraGst06). Polar motion is
/// neglected (under 0.5 arcsec: it tilts the pole by at most 15 m at the surface).
/// @param[in] tt_s  TT seconds since J2000.0; @param[in] dut1_s  UT1 - UTC (s)
Eigen::Matrix3d earth_fixed_from_gcrs(double tt_s, double dut1_s);

/// The Earth's true pole of date (the celestial intermediate pole) in GCRS, unit: the third row
/// of earth_fixed_from_gcrs(tt_s, dut1_s) for any dut1_s, as the sidereal rotation about the pole
/// leaves that row alone, so eraPnm06a's row to the bit, without the sidereal time. The last 16
/// instants asked for are kept for the process (behind a mutex): the predictions of a navigation
/// solve's iterates, or of a Monte Carlo's runs, take the pole at the same midpoint of their span.
/// @param[in] tt_s  TT seconds since J2000.0
/// @throws Error(non_finite_input) for a non-finite time.
Eigen::Vector3d earth_pole_gcrs(double tt_s);

/// earth_fixed_from_gcrs for the many instants of a run, with the IAU 2000A nutation angles
/// (eraNut06a: dpsi, deps, 1,365 terms, nearly all of the rotation's cost) tabulated every
/// nutation_node_spacing_s on the hour grid of TT and interpolated by the cubic through the four
/// nodes around each instant; precession-bias (eraPfw06), the rotation (eraFw2m) and the sidereal
/// time (eraGst06) are computed exactly at every instant, as eraPnm06a and eraGst06a do.
///
/// Accuracy: the cubic's error is at most (9/16)(h^4/4!) max|d^4 f/dt^4|; the nutation's fourth
/// derivative is dominated by its fortnightly terms (13.66 d, 0.23"; 9.13 d, 0.03") and stays
/// under 1.2e-7 rad/day^4, so with h = 1 h the angles are within 1e-14 rad of eraNut06a's (the
/// test finds 1e-15 over 1960-2040): the rotation is eraPnm06a's and eraGst06a's to rounding.
/// A node depends on its time alone, so the nodes are kept in one table for the whole process,
/// computed when first needed by any EarthOrientation: the predictions of a Monte Carlo, of a
/// navigation solve's iterates or of a deck's batches compute each node once. The table holds
/// 8,192 nodes (341 days; a node replaces the one 8,192 hours from it) and is guarded by a mutex:
/// objects may be shared between threads.
class EarthOrientation {
public:
    static constexpr double nutation_node_spacing_s = 3600.0;

    /// @param[in] dut1_s  UT1 - UTC (s)
    explicit EarthOrientation(double dut1_s);

    /// v_ef = fixed_from_gcrs(tt_s) * v_gcrs (tt_s TT seconds since J2000.0).
    /// @throws Error(non_finite_input) for a non-finite time.
    [[nodiscard]] Eigen::Matrix3d fixed_from_gcrs(double tt_s) const;

    /// The interpolated nutation in longitude and obliquity (rad) at tt_s.
    [[nodiscard]] std::pair<double, double> nutation_rad(double tt_s) const;

private:
    double dut1_s_;
};

/// Lunar orientation angles of the IAU/WGCCRE 2009 model (Archinal et al. 2011, Table 2, with the
/// periodic terms E1-E13): the pole's right ascension alpha0 and declination delta0 in ICRF, and
/// the prime meridian angle W (rad). Time argument TDB (= TT here).
struct LunarOrientation {
    double pole_ra_rad = 0.0;
    double pole_dec_rad = 0.0;
    double prime_meridian_rad = 0.0;
};
LunarOrientation lunar_orientation(double tt_s);

/// Moon-fixed (IAU mean-Earth/polar-axis approximation) axes from GCRS:
///     moon_fixed_from_gcrs = R3(W) R1(90 deg - delta0) R3(90 deg + alpha0)
/// (ERFA-style frame rotations).
Eigen::Matrix3d moon_fixed_from_gcrs(double tt_s);

/// theta(t): BRCS -> body-fixed, v_bf = theta * v_brcs = body_fixed_from_gcrs * brcs_from_gcrs'.
Eigen::Matrix3d body_fixed_from_brcs(Body body, const Eigen::Matrix3d& brcs_from_gcrs_matrix, double tt_s,
                                     double dut1_s);

}  // namespace starhorizon::astro
