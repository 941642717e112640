#pragma once
/// @file star_catalog.hpp
/// The Apollo navigation-star catalog and user stars (docs/model.md §3, §5, §7): Hipparcos (new reduction)
/// ICRS positions at epoch J2000.0 with proper motion, parallax and radial velocity, brought to
/// a date by ERFA's space-motion routines.
///
/// The bundled file is data/stars/apollo-navigation-stars.tsv (made by
/// tools/make_star_catalog.py; format and provenance in its header and in data/README.md).
/// How a date's direction is formed, and what is left to the rest of the chain, is in
/// docs/conventions.md, "Star catalog".
/// @see share/doc/starhorizon/model.md §3, §5, §7; share/doc/starhorizon/conventions.md "Star catalog"

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace starhorizon::astro {

/// One star. Either catalog astrometry (ICRS, epoch J2000.0 TT) or a fixed BRCS unit vector.
struct Star {
    std::string code;      ///< DSKY octal code "01".."45" as keyed on the DSKY; empty for user stars
    std::string name;      ///< e.g. "Alpheratz"; user stars carry the name the deck gives
    std::string bayer;     ///< Bayer designation, e.g. "alpha And"; empty when none
    int hip = 0;           ///< Hipparcos number, 0 when none
    double ra_rad = 0.0;   ///< right ascension, ICRS, epoch J2000.0 (rad)
    double dec_rad = 0.0;  ///< declination, ICRS, epoch J2000.0 (rad)
    double pm_ra_rad_per_year = 0.0;   ///< dRA/dt (not times cos dec), rad per Julian year
    double pm_dec_rad_per_year = 0.0;  ///< dDec/dt, rad per Julian year
    double parallax_arcsec = 0.0;      ///< annual parallax (arcsec), >= 0
    double rv_km_s = 0.0;              ///< radial velocity (km/s, + receding); 0 when unknown
    /// A user star given directly as a BRCS unit vector: no space motion, no parallax. When set,
    /// the astrometry fields above are not used.
    std::optional<Eigen::Vector3d> u_brcs;
};

/// The catalog: the bundled Apollo stars plus any user stars.
class StarCatalog {
public:
    /// Reads a catalog file (format in data/README.md and the file's header): '#' comment lines
    /// and blank lines, then a column-header line, then one tab-separated row a star:
    /// code, name, bayer, hip, ra_deg, dec_deg, pmra_cosdec_mas_per_yr, pmdec_mas_per_yr,
    /// parallax_mas, rv_km_s. Positions ICRS at J2000.0 (deg), proper motion in RA times
    /// cos(dec) as Hipparcos gives it (converted here to dRA/dt), parallax mas, radial velocity
    /// km/s; '-' (or empty) for code, bayer and hip means none, for rv_km_s unknown (-> 0).
    /// @throws Error(io) when unreadable; Error(bad_input) naming the file, line, field and the
    ///     offending value otherwise (wrong column count, a value that is not a number or not
    ///     finite, RA outside [0, 360) deg, |dec| > 90 deg, negative parallax, a code that is
    ///     not an octal DSKY code 01-45, duplicate code or name).
    static StarCatalog load(const std::string& path);
    /// The bundled 37 Apollo navigation stars (data_file("stars/apollo-navigation-stars.tsv")).
    static StarCatalog bundled();

    [[nodiscard]] const std::vector<Star>& stars() const { return stars_; }

    /// The star with this DSKY octal code ("1", "01", "45") or name (case-insensitive), or
    /// nullptr. A string of decimal digits is a code of one or two octal digits, so "8", "9",
    /// "48" (not octal), "00", "46".."77" (not a catalog star) and "001" find nothing.
    /// Surrounding blanks are ignored.
    [[nodiscard]] const Star* find(const std::string& code_or_name) const;

    /// Adds a user star. Its code, if not empty, is stored in the two-digit form ("7" -> "07");
    /// its RA is reduced to [0, 2 pi); a BRCS vector is stored normalised.
    /// @throws Error(bad_input) for a duplicate code or name, or non-finite or
    ///     out-of-range astrometry (|dec| > 90 deg, negative parallax, zero BRCS vector), an empty
    ///     name or one made only of digits (it would read as a code), or a code that is not an
    ///     octal DSKY code 01-45.
    void add(Star star);

private:
    std::vector<Star> stars_;
};

/// Catalog (mean, unaberrated) direction of a star at a date, ICRS/GCRS axes, unit: space motion
/// from J2000.0 to the date (ERFA eraPmpx, which also applies parallax) as seen by an observer at
/// `observer_barycentric_km` (km, ICRS; the Earth's or the CSM's barycentric position).
/// For a star given as a BRCS vector, returns unit(brcs_from_gcrs' * u_brcs).
/// @param[in] star  a catalog or user star
/// @param[in] tt_s  TT seconds since J2000.0 (used as TDB: the difference is below 2 ms)
/// @param[in] observer_barycentric_km  observer's position relative to the solar-system
///     barycentre (km, ICRS axes); zero gives the barycentric direction (no parallax)
/// @param[in] brcs_from_gcrs  the BRCS of the batch (used only for BRCS-vector stars)
/// @return u_gcrs, the unit direction in ICRS (= GCRS) axes
/// @throws Error(non_finite_input) for a non-finite time or observer position;
///     Error(invalid_argument) for a zero or non-finite BRCS vector.
/// Notes: no aberration and no light deflection: aberration is applied by the geometry core
///     (docs/model.md §5, eq. 19) after rotation into BRCS, v_brcs = brcs_from_gcrs * u_gcrs.
///     Parallax is px |pob| sin(angle), at most 0.38 arcsec (Sirius) at 1 au for the bundled
///     stars. eraPmpx also corrects the time for the light time across the observer's offset.
///     An unknown radial velocity (0) omits perspective acceleration: for the bundled stars
///     at most 3 mas over the 30 years from J2000.0 back to 1970, 30 mas over a century
///     (Sirius), against 10 arcsec of sextant noise.
Eigen::Vector3d star_direction_gcrs(const Star& star, double tt_s,
                                    const Eigen::Vector3d& observer_barycentric_km,
                                    const Eigen::Matrix3d& brcs_from_gcrs);

}  // namespace starhorizon::astro
