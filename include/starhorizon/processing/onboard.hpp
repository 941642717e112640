#pragma once
/// @file onboard.hpp
/// The replay of the Apollo 11 CMC's P23 (cislunar midcourse navigation) measurement
/// incorporation: what the onboard computer did with a batch of star-horizon marks, for the
/// ground's comparison of its own solution with the onboard vector. Flight program Comanche055
/// (Colossus 2A), virtualagc/virtualagc, folder Comanche055/; pages are the listing's "Page NNN".
///
/// Per mark, as P23 computes it (P20-P25.agc pp. 623-626):
///  1. the CSM relative to the sighted body, RZC (RECT.1, p. 630; with ZMEASURE the Moon's
///     position applied, p. 624), and its velocity VZC relative to the central body (not
///     corrected when the sighted body is the other one: p. 630 RECT.5, p. 624);
///  2. the horizon point (HORIZ, pp. 627-630): the tangent point from RZC to the body's section
///     by the plane of the star and RZC (an ellipse for the Earth, the Moon's circle);
///  3. the aberrated lines of sight, the computed angle Q, the b-vector, DELTAQ and the variance
///     (R23.55-R23.51, pp. 625-626);
///  4. the square-root (Potter) incorporation INCORP1/INCORP2 (MEASUREMENT_INCORPORATION.agc
///     pp. 1252-1260), when the crew answered V06N49 with PROCEED (P20-P25.agc p. 626, R23.6).
///
/// Units: km, km/s, rad, TT seconds since J2000 (the library's), except the fields named _m and
/// _m2, which are the CMC's metres. Vectors in BRCS.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/estimation/square_root_update.hpp"
#include "starhorizon/geometry/horizon.hpp"

namespace starhorizon::processing {

/// The CMC's pad loads and fixed constants the replay uses.
struct OnboardSettings {
    /// HORIZALT, the horizon altitude (km): "I(2)PL HORIZON ALTITUDE M B-29" (ERASABLE_ASSIGNMENTS
    /// p. 83); 28 km in the Apollo 11 load as the NASSP reconstruction has it (Comanche055/"Apollo 11
    /// Launch.core" in the Virtual AGC repository; not a flight document). Added to both semi-axes of the
    /// Earth's section; not used for the Moon (HORIZ.6, p. 629).
    double horizon_altitude_km = 28.0;
    /// WMIDPOS, WMIDVEL: the initial W = diag(WMIDPOS I3, WMIDVEL I3) (INITIALW, P20-P25.agc
    /// pp. 588-589), km and km/s: 9,152 m (286 LSBs of 32 m, 30,000 ft) and 9.143 m/s (about
    /// 30 ft/s), the Apollo 11 launch load of the NASSP reconstruction. Both > 0.
    double w_position_km = 9.152;
    double w_velocity_km_s = 9.144e-3;
    /// AEARTH, the Earth's equatorial radius (P20-P25.agc p. 630), and GETERAD's polar radius B
    /// (LATITUDE_LONGITUDE_SUBROUTINES.agc p. 1239: "COMPUTED WITH A=6378166, B=6356784"), km:
    /// the Fischer ellipsoid. 0 < b <= a.
    double earth_a_km = constants::fischer1960_equatorial_km;
    double earth_b_km = constants::fischer1960_polar_km;
    /// RADMOON (P20-P25.agc p. 630), km.
    double moon_radius_km = constants::moon_radius_km;
};

/// One mark as the CMC saw it.
struct OnboardMark {
    int card = 0;       ///< for the report only
    double tt_s = 0.0;  ///< MARKTIME, TT s since J2000.0
    /// US: the star's catalog direction before aberration, BRCS (unit; normalised here). P23's
    /// STARSAV2 (p. 621), the onboard star table's vector.
    Eigen::Vector3d u_star_brcs = Eigen::Vector3d::UnitX();
    /// VESO: the Sun's velocity relative to the Earth, BRCS (km/s). The CMC's is a pad load at
    /// TIMEMO, not propagated to the mark (LUNAR_AND_SOLAR_EPHEMERIDES_SUBROUTINES.agc p. 785;
    /// ERASABLE p. 89); give that, or the Sun's velocity at the mark. The star is aberrated with
    /// VZC - VESO, the CSM's velocity relative to the Sun when the Earth is the central body.
    Eigen::Vector3d v_sun_wrt_earth_brcs_km_s = Eigen::Vector3d::Zero();
    geometry::Horizon horizon = geometry::Horizon::near;  ///< NORFHOR (N70's B digit, p. 621)
    /// theta: the measured trunnion angle, the sextant's star-horizon angle, bias removed as the
    /// CMC did with TRUNBIAS from R57 (pp. 571, 625-626), rad.
    double measured_rad = 0.0;
    /// > 0: incorporated (the crew's PROCEED; the CMC had no weights, so the value does not scale
    /// the variance); 0: computed and reported but not incorporated (the crew's V32/V34).
    double weight_k = 1.0;
};

/// One mark's incorporation.
struct OnboardUpdate {
    int card = 0;
    double tt_s = 0.0;
    bool incorporated = false;
    /// Why not incorporated: "K = 0", or the geometry's failure (vehicle inside the horizon
    /// section, star along the radius, sighting plane normal to the pole, ...). Empty when
    /// incorporated.
    std::string skipped;
    double computed_rad = 0.0;  ///< Q, at the onboard state before this mark (rad)
    double measured_rad = 0.0;  ///< theta (rad)
    double range_m = 0.0;       ///< |RCLL|, CSM to the computed horizon point (m)
    /// DELTAQ = |RCLL| (theta - Q) (m), the residual the b-vector carries (R23.51, p. 626).
    double delta_q_m = 0.0;
    /// VARIANCE = |RCLL|^2 TRUNVAR + VARSUBL3 = |RCLL|^2 2.5e-9 + 1852^2 (m^2) (p. 626, p. 631).
    double variance_m2 = 0.0;
    /// The scatter the update expects of DELTAQ, sqrt(TRIPA) = sqrt(|W' b|^2 + VARIANCE) (m), with W
    /// before this mark (INCORP1, p. 1252): |DELTAQ| far above it is a mark the state and its W do
    /// not explain (OnboardReplay::suspect).
    double predicted_sigma_m = 0.0;
    /// The b-vector (dimensionless): [unit(USSTAR - cos Q UCLSTAR); 0; 0; 0] (p. 625), at the mark
    /// time in BRCS. b = |RCLL| dQ/dr_CSM (see OnboardObservation::b): moving the CSM along +b
    /// increases Q, so DELTAQ > 0 (measured above computed) moves the state along +b.
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    /// delta x = omega DELTAQ / a applied at the mark time, relative to the central body, BRCS
    /// (km, km/s); zero when not incorporated.
    Eigen::Matrix<double, 6, 1> correction = Eigen::Matrix<double, 6, 1>::Zero();
    /// sqrt(diag(W W')) after this mark, at its time (km, km/s).
    Eigen::Matrix<double, 6, 1> sigmas_after = Eigen::Matrix<double, 6, 1>::Zero();
};

/// The replay of a batch.
struct OnboardReplay {
    OnboardSettings settings;
    std::vector<OnboardUpdate> updates;  ///< one a mark, in mark order
    /// The onboard vector after the last mark, relative to the central body, BRCS (km, km/s), at
    /// final_tt_s, the last mark's time.
    astro::StateVector final_at_last_mark;
    double final_tt_s = 0.0;
    /// The same vector mapped back to the reference vector's epoch: x_ref(t0) + dx0.
    astro::StateVector final_at_epoch;
    /// W W' at the epoch after the last mark (km^2, km^2/s, km^2/s^2): W0 W0'.
    Eigen::Matrix<double, 6, 6> covariance_at_epoch = Eigen::Matrix<double, 6, 6>::Zero();

    /// Why the replay's vector is not to be trusted, or nothing: an incorporated mark whose
    /// |DELTAQ| exceeds onboard_suspect_sigmas of its predicted_sigma_m (the state and W the
    /// update started from do not explain it; a consistent filter's innovation passes 5 sigma
    /// once in 1.7 million marks), or a final vector that is not finite.
    [[nodiscard]] std::optional<std::string> suspect() const;
    /// The largest |DELTAQ| / predicted_sigma_m of the incorporated marks (0 without one).
    [[nodiscard]] double largest_normalized_residual() const;
};

/// OnboardReplay::suspect's bound on an incorporated mark's |DELTAQ| / predicted_sigma_m.
inline constexpr double onboard_suspect_sigmas = 5.0;

/// P23's measurement geometry at one mark.
struct OnboardObservation {
    double ah_km = 0.0, bh_km = 0.0;         ///< AH, BH: the section's semi-axes along UBAR0, UBAR1 (km)
    Eigen::Vector3d u_bar0, u_bar1, u_bar2;  ///< the HORIZ frame (unit)
    Eigen::Vector3d r_horizon_km;            ///< the horizon point, relative to the body centre (km)
    Eigen::Vector3d rcll_km;                 ///< RCLL = horizon point - RZC (km)
    double range_km = 0.0;                   ///< |RCLL| (km)
    Eigen::Vector3d u_los_apparent;          ///< UCLSTAR = unit(unit(RCLL) + VZC/c)
    Eigen::Vector3d u_star_apparent;         ///< USSTAR = unit(US + (VZC - VESO)/c)
    double q_rad = 0.0;                      ///< Q = arccos(USSTAR . UCLSTAR) (rad)
    /// b_r = unit(USSTAR - cos Q UCLSTAR), the position part of the b-vector (dimensionless).
    /// Without aberration it is exactly |RCLL| dQ/dr_CSM in the sighting plane (the tangent point
    /// slides along the section, along the line of sight, which leaves the direction unchanged);
    /// normal to the plane it is 0, where the true dQ/dr is 0 for the Moon and, for the Earth,
    /// the turn of the section's BH with the plane (tested). With aberration, O(|V|/c) apart.
    Eigen::Vector3d b;
};

/// P23's computation at one mark (HORIZ and R23.55, P20-P25.agc pp. 625-630):
///     UBAR2 = unit(US x RZC), UBAR0 = unit(UZ x UBAR2), UBAR1 = unit(UBAR2 x UBAR0)
///     Earth: AH = AEARTH + h, BH = GETERAD(sin L) + h, sin L = UBAR1 . UZ,
///            GETERAD = b / sqrt(1 - e^2 cos^2 L), e^2 = 1 - b^2/a^2 (LATITUDE_LONGITUDE p. 1239)
///     Moon:  AH = BH = RADMOON
///     (XH, YH) = (UBAR0 . RZC, UBAR1 . RZC), A = (XH/AH)^2 + (YH/BH)^2,
///     ALPHA = (AH/BH) sqrt(A-1)/A YH, BETA = (BH/AH) sqrt(A-1)/A XH,
///     T0 = (XH/A + ALPHA, YH/A - BETA), T1 = (XH/A - ALPHA, YH/A + BETA): the tangent points;
///     A0, A1 = unit(T - RH) . USH: near takes the one of larger cosine with the star (T0 when
///     equal), far the other (p. 629);
///     RCLL = T_x UBAR0 + T_y UBAR1 - RZC, UCLSTAR = unit(unit(RCLL) + VZC/c),
///     USSTAR = unit(US + (VZC - VESO)/c), Q = arccos(USSTAR . UCLSTAR),
///     b = unit(USSTAR - cos Q UCLSTAR).
/// @param[in] body  the sighted body (LUNAFLAG)
/// @param[in] r_csm_km  RZC: the CSM relative to the sighted body, BRCS (km)
/// @param[in] v_csm_km_s  VZC: the CSM's velocity relative to the central body, BRCS (km/s)
/// @param[in] u_star  US: the star before aberration, BRCS (unit; normalised here)
/// @param[in] v_sun_wrt_earth_km_s  VESO, BRCS (km/s)
/// @param[in] pole  UZ: the Earth's pole in BRCS (unit; normalised here). The CMC builds it from
///     the pad-loaded AXO, AYO as (-AYO, AXO, 1) (p. 627; ERASABLE p. 86); used for the frame with
///     the Moon too (where any frame in the plane gives the same point).
/// @param[in] horizon  near or far (NORFHOR)
/// @throws Error: non_finite_input; vehicle_inside_body (A <= 1: RZC on or inside the section);
///     star_along_radius (US parallel to RZC); degenerate_geometry (the sighting plane normal to
///     the pole, where UBAR0 is undefined, or Q = 0).
/// Notes: Q by atan2(|USSTAR x UCLSTAR|, USSTAR . UCLSTAR), the same angle as the CMC's ACOS,
///     better conditioned. c is the library's 299,792.458 km/s; the CMC's ONE/C (p. 630),
///     3.33564049e-7 cs/m, is 1.4e-7 relative off 1/c, under 2e-11 rad of aberration. The CMC
///     neither tests for an occulted star nor for a star behind the limb; neither does this.
OnboardObservation onboard_observation(astro::Body body, const Eigen::Vector3d& r_csm_km,
                                       const Eigen::Vector3d& v_csm_km_s, const Eigen::Vector3d& u_star,
                                       const Eigen::Vector3d& v_sun_wrt_earth_km_s,
                                       const Eigen::Vector3d& pole, geometry::Horizon horizon,
                                       const OnboardSettings& settings);

/// P23's variance of DELTAQ, m^2: |RCLL|^2 TRUNVAR + VARSUBL3 (P20-P25.agc pp. 626, 631).
/// @param[in] range_m  |RCLL| (m)
double onboard_variance_m2(double range_m);

/// Replays P23's incorporation of `marks` on the onboard vector whose trajectory is `reference`.
///
/// The linearized replay: the accumulated correction is carried as a deviation dx0 at the
/// reference vector's epoch t0, so the onboard state at mark k is
///     x_k = x_ref(t_k) + Phi(t_k, t0) dx0,
/// and W as W0 at the epoch, W(t_k) = Phi(t_k, t0) W0. The Potter update is made in epoch
/// coordinates with b0 = Phi(t_k, t0)' b: z = W(t_k)' b = W0' b0, omega(t_k) = Phi omega0, so
///     dx0 += omega0 DELTAQ / a,   W0 <- W0 - gamma omega0 z'
/// is the CMC's update at t_k mapped to t0 exactly. W is created at the first mark's time, as
/// P23 creates it at the first mark's POINTAXS (ORBWFLAG clear, p. 623: W is not integrated on
/// that pass): W0 = Phi(t_1, t0)^-1 diag(WMIDPOS I3, WMIDVEL I3).
///
/// @param[in] reference  the onboard vector's trajectory, predicted with
///     PredictorSettings::state_transition; it must span every mark
/// @param[in] horizon_body  the sighted body (the Earth or the Moon, either central or not)
/// @param[in] marks  in time order (non-decreasing tt_s); at least one
/// @param[in] settings  the CMC's loads
/// @throws Error(invalid_argument) for no marks, marks out of time order or outside the
///     reference's span, a negative K, a reference without its state transition matrix, bad
///     settings; Error(non_finite_input) for non-finite input. A mark whose geometry fails is not
///     an error: it is skipped, and its update says why.
/// Notes:
///  - Exact to first order in the correction. The CMC instead rectified the permanent state and
///    re-integrated the corrected vector (FAZC/FAZAB, MEASUREMENT_INCORPORATION p. 1259), and
///    carried W along that corrected trajectory; the replay's state and Phi are the reference
///    trajectory's, so the two differ at second order in the correction (tested: the corrected
///    vector re-predicted agrees with the replay's to 0.1 m after a correction of some km and
///    tenths of m/s over 8 h). Each mark's geometry, Q and b are evaluated at the corrected state.
///  - The CMC propagated W's columns with the point-mass gravity gradient of the primary (and a
///    secondary body within MIDFLAG), no oblateness (ORBITAL_INTEGRATION.agc pp. 1348-1352);
///    the replay uses the full force model's Phi. No process noise: the CMC had none.
///  - The Earth's pole (UZ) is taken once, at the first mark, with astro::body_pole_brcs (the
///    CMC's AXO, AYO are one pad load): over 30 h it moves by < 0.1".
///  - VZC, the CSM's velocity relative to the central body, aberrates both lines of sight even
///    when the sighted body is the other one, as the CMC (RECT.5, p. 630).
OnboardReplay replay_onboard(const astro::CsmEphemeris& reference, astro::Body horizon_body,
                             const std::vector<OnboardMark>& marks, const OnboardSettings& settings);

}  // namespace starhorizon::processing
