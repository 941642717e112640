#pragma once
/// @file values.hpp
/// What a deck value may be (docs/deck-format.md, "Ranges"): checked alike by the deck reader
/// (cards), the scenario reader (JSON keys) and the CLI (option values), so that every front end
/// accepts exactly the same values. Every check returns "" for a good value, else what is wrong
/// with it, phrased to follow the quoted value: "'0' must be > 0 mrad" is
/// `"'" + raw + "' " + sigma_sc_mrad(0)`.
/// @see share/doc/starhorizon/deck-format.md "Ranges"

#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"

namespace starhorizon::deck::values {

// The physical ranges, each with its reason.
/// A horizon body's semi-axis: from a small moon to well beyond the Sun (km).
inline constexpr double min_semi_axis_km = 1.0, max_semi_axis_km = 1e6;
/// The trunnion sigma SC: 1e-4 mrad (0.02 arcsec) is far below any optics, 10 mrad (34 arcmin)
/// no sextant (mrad).
inline constexpr double min_sigma_sc_mrad = 1e-4, max_sigma_sc_mrad = 10.0;
/// A weight scale factor K (0: carried, not used).
inline constexpr double max_weight_k = 100.0;
/// The a priori: a horizon within 1000 km of the reference surface, a bias within 100 mrad.
inline constexpr double max_apriori_h_km = 1000.0, max_apriori_bias_mrad = 100.0;
/// Star space motion: the largest proper motion, Barnard's star, is 10.4 arcsec/yr; the largest
/// parallax, Proxima Centauri's, 768 mas.
inline constexpr double max_proper_motion_mas_per_yr = 20000.0, max_parallax_mas = 1000.0;
/// The CSM vector's 1-sigma uncertainty (a consider covariance is linear: far beyond these it
/// means nothing).
inline constexpr double max_position_sigma_km = 10000.0, max_velocity_sigma_km_s = 10.0;
/// The CSM's distance from its central body: a billion km is beyond Jupiter's orbit, far beyond
/// any trajectory the processor predicts (a position keyed in km as e.r., 4e7 km, still reads:
/// the verdicts catch it), and keeps the predictor's arithmetic finite (1e308 would not).
inline constexpr double max_csm_distance_km = 1e9;
/// The earth-radius unit of POSITION and VELOCITY (km).
inline constexpr double max_earth_radius_unit_km = 1e5;
/// REFSMMAT: max |R R' - I|; a STARVEC's | |v| - 1 |.
inline constexpr double refsmmat_orthonormality_tolerance = 1e-6;
inline constexpr double starvec_norm_tolerance = 1e-6;
inline constexpr int max_iterations = 100;
inline constexpr long max_limit_observations = 1000000;  // LIMITS: keeps the count an int

// Deck cards.
/// A DATE: "yyyy-mm-dd", a Gregorian calendar date, 1960 or later (UTC begins in 1960). On
/// failure returns nullopt and sets `why` (to follow the quoted text).
std::optional<astro::CalendarDate> parse_date(std::string_view text, std::string& why);
std::string brcs_year(double year);
std::string earth_radius_unit_km(double km);
std::string ut1_utc_s(double s);
std::string shaft_offset_deg(double deg);
std::string right_ascension_deg(double deg);
std::string declination_deg(double deg);
std::string proper_motion_mas_per_yr(double mas);
std::string parallax_mas(double mas);
std::string position_sigma_km(double km);
std::string velocity_sigma_km_s(double km_s);

// Batch cards and marks.
std::string semi_axis_km(double km);
std::string apriori_h_km(double km);
std::string apriori_bias_mrad(double mrad);
std::string sigma_h_km(double km);
std::string sigma_bias_mrad(double mrad);
std::string rho(double rho);
/// rho = 0 when a sigma is 0 (no a priori information on that component).
std::string rho_with_sigmas(double rho, double sigma_h_km, double sigma_bias_mrad);
std::string sigma_sc_mrad(double mrad);
std::string iterations(double n);
std::string edit_k(double k);
std::string onboard_altitude_km(double km);  ///< ONBOARD h: 0-100 km
std::string onboard_w_sigma(double sigma);   ///< an ONBOARD W-matrix sigma (m, m/s): 1e-6 to 1e9
std::string max_observations(double n);
std::string max_span_hours(double hours);
std::string weight_k(double k);
std::string trunnion_deg(double deg);
std::string optics_angle_deg(double deg);

// Whole quantities (said of the card or key as a whole, not of one quoted field).
/// The REFSMMAT: orthonormal within the tolerance, and a rotation.
std::string refsmmat(const Eigen::Matrix3d& m);
/// A 6 x 6 vector covariance: symmetric, positive semi-definite, and its sigmas in range.
std::string vector_covariance(const Eigen::Matrix<double, 6, 6>& m);
/// The vector covariance of a deck that solves for the vector (SOLVE ... VECTOR): also positive
/// definite, every component informed (a sigma of 0, "known", is for the consider covariance).
std::string solved_vector_covariance(const Eigen::Matrix<double, 6, 6>& m);
/// The CSM position at the vector's epoch: outside the central body's reference surface, and
/// within max_csm_distance_km of its centre.
std::string csm_position(const Eigen::Vector3d& r_km, astro::Body central_body);
/// The CSM velocity: below the speed of light.
std::string csm_velocity(const Eigen::Vector3d& v_km_s);
/// A STARVEC: a unit vector.
std::string star_unit_vector(const Eigen::Vector3d& u);
/// A name (a batch's, a user star's): one token of printable ASCII, at most max_name_chars, so
/// that every card that carries it (a nine-field OBS card with a GET of six hour digits) fits in
/// 80 columns.
inline constexpr std::size_t max_name_chars = 16;
std::string name(const std::string& name);
/// A user star's name: a name, not all digits (it would read as a DSKY code), not a catalog
/// star's name.
std::string user_star_name(const std::string& name, const astro::StarCatalog& catalog);
/// A TITLE: printable ASCII that fits on the card (74 characters after "TITLE ").
inline constexpr std::size_t max_title_chars = 74;
std::string title(const std::string& title);

/// The reference ellipsoid of a body when a batch gives none: Earth Fischer 1960, Moon the
/// 1738.09 km sphere.
geometry::Ellipsoid default_reference(astro::Body body);

}  // namespace starhorizon::deck::values
