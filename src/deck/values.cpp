#include "starhorizon/deck/values.hpp"
#include "starhorizon/deck/deck.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "deck/card_fields.hpp"
#include "starhorizon/constants.hpp"

namespace starhorizon::deck::values {

namespace {

using detail::format_for_message;

std::string number(double v) {
    return format_for_message(v, 15);
}

bool whole(double n) {
    return std::isfinite(n) && n == std::floor(n);
}

bool is_leap_year(int y) {
    return (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
}

int days_in_month(int year, int month) {
    static constexpr int days[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    return month == 2 && is_leap_year(year) ? 29 : days[month - 1];
}

bool digits(std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

std::optional<astro::CalendarDate> parse_date(std::string_view text, std::string& why) {
    const std::string_view s = text;
    if (s.size() != 10 || s[4] != '-' || s[7] != '-' || !digits(s.substr(0, 4)) || !digits(s.substr(5, 2)) ||
        !digits(s.substr(8, 2))) {
        why = "is not a date yyyy-mm-dd";
        return std::nullopt;
    }
    const int year = std::stoi(std::string(s.substr(0, 4)));
    const int month = std::stoi(std::string(s.substr(5, 2)));
    const int day = std::stoi(std::string(s.substr(8, 2)));
    if (month < 1 || month > 12) {
        why = "has a month outside 01-12";
        return std::nullopt;
    }
    if (day < 1 || day > days_in_month(year, month)) {
        why = "is not a calendar date: " + std::string(s.substr(0, 7)) + " has " +
              std::to_string(days_in_month(year, month)) + " days";
        return std::nullopt;
    }
    if (year < 1960) {
        why = "is before 1960, where GMT (UTC) begins";
        return std::nullopt;
    }
    return astro::CalendarDate{year, month, day};
}

std::string brcs_year(double year) {
    return year >= 1900.0 && year <= 2100.0 ? "" : "is outside 1900-2100";
}

std::string earth_radius_unit_km(double km) {
    if (!(km > 0.0)) return "must be > 0 km";
    return km <= max_earth_radius_unit_km ? "" : "is more than " + number(max_earth_radius_unit_km) + " km";
}

std::string ut1_utc_s(double s) {
    return std::fabs(s) < 1.0 ? "" : "is outside (-1, 1) s";
}

std::string shaft_offset_deg(double deg) {
    return deg > 0.0 && deg < 90.0 ? "" : "is outside (0, 90) deg";
}

std::string right_ascension_deg(double deg) {
    return deg >= 0.0 && deg < 360.0 ? "" : "is outside [0, 360) deg";
}

std::string declination_deg(double deg) {
    return std::fabs(deg) <= 90.0 ? "" : "is outside [-90, 90] deg";
}

std::string proper_motion_mas_per_yr(double mas) {
    return std::fabs(mas) <= max_proper_motion_mas_per_yr
               ? ""
               : "is more than " + number(max_proper_motion_mas_per_yr) +
                     " mas/yr in size (Barnard's star, the fastest, moves 10393 mas/yr)";
}

std::string parallax_mas(double mas) {
    if (mas < 0.0) return "is negative";
    return mas <= max_parallax_mas ? ""
                                   : "is more than " + number(max_parallax_mas) +
                                         " mas (Proxima Centauri, the nearest star, has 768 mas)";
}

std::string position_sigma_km(double km) {
    if (!(km >= 0.0)) return "must be >= 0 km";
    return km <= max_position_sigma_km
               ? ""
               : "is more than " + number(max_position_sigma_km) +
                     " km: a consider covariance is linear, and means nothing that far";
}

std::string velocity_sigma_km_s(double km_s) {
    if (!(km_s >= 0.0)) return "must be >= 0 km/s";
    return km_s <= max_velocity_sigma_km_s
               ? ""
               : "is more than " + number(max_velocity_sigma_km_s) +
                     " km/s: a consider covariance is linear, and means nothing that far";
}

std::string semi_axis_km(double km) {
    if (!(km > 0.0)) return "must be > 0 km";
    return km >= min_semi_axis_km && km <= max_semi_axis_km
               ? ""
               : "is outside " + number(min_semi_axis_km) + " to " + number(max_semi_axis_km) +
                     " km, the semi-axes of horizon bodies (is it in metres?)";
}

std::string apriori_h_km(double km) {
    return std::fabs(km) <= max_apriori_h_km ? ""
                                             : "is outside -" + number(max_apriori_h_km) + " to " +
                                                   number(max_apriori_h_km) + " km of the reference surface";
}

std::string apriori_bias_mrad(double mrad) {
    return std::fabs(mrad) <= max_apriori_bias_mrad ? ""
                                                    : "is outside -" + number(max_apriori_bias_mrad) +
                                                          " to " + number(max_apriori_bias_mrad) + " mrad";
}

std::string sigma_h_km(double km) {
    if (km < 0.0) return "is negative: a sigma must be >= 0 (0: no a priori information)";
    return km <= max_apriori_h_km ? "" : "is more than " + number(max_apriori_h_km) + " km";
}

std::string sigma_bias_mrad(double mrad) {
    if (mrad < 0.0) return "is negative: a sigma must be >= 0 (0: no a priori information)";
    return mrad <= max_apriori_bias_mrad ? "" : "is more than " + number(max_apriori_bias_mrad) + " mrad";
}

std::string rho(double rho) {
    return std::fabs(rho) < 1.0 ? "" : "is outside (-1, 1)";
}

std::string rho_with_sigmas(double rho, double sigma_h_km, double sigma_bias_mrad) {
    return (sigma_h_km == 0.0 || sigma_bias_mrad == 0.0) && rho != 0.0
               ? "must be 0 when a sigma is 0 (no a priori information on that component)"
               : "";
}

std::string sigma_sc_mrad(double mrad) {
    if (!(mrad > 0.0)) return "must be > 0 mrad";
    return mrad >= min_sigma_sc_mrad && mrad <= max_sigma_sc_mrad
               ? ""
               : "is outside " + number(min_sigma_sc_mrad) + " to " + number(max_sigma_sc_mrad) +
                     " mrad, the sigmas a sextant reading can have";
}

std::string iterations(double n) {
    if (!whole(n)) return "is not a whole number";
    return n >= 1.0 && n <= max_iterations ? "" : "is outside 1-100";
}

std::string onboard_altitude_km(double km) {
    return km >= 0.0 && km <= 100.0 ? "" : "is outside 0-100 km (the CMC's horizon altitude load)";
}

// The reader keeps W in km and km/s: below 1e-6 the sigma would not be a usable W (and far below,
// m / 1000 would underflow to 0, which no card could then carry).
std::string onboard_w_sigma(double sigma) {
    return sigma >= 1e-6 && sigma <= 1e9 ? "" : "must be from 1e-6 to 1e9";
}

std::string edit_k(double k) {
    return k >= 1.0 && k <= 100.0 ? "" : "is outside 1-100 scales";
}

std::string max_observations(double n) {
    if (!whole(n)) return "is not a whole number";
    if (!(n > 0.0)) return "must be > 0";
    return n <= static_cast<double>(max_limit_observations)
               ? ""
               : "is more than " + std::to_string(max_limit_observations);
}

std::string max_span_hours(double hours) {
    return hours > 0.0 ? "" : "must be > 0 hours";
}

std::string weight_k(double k) {
    if (k < 0.0) return "is negative: K must be >= 0 (0: carried, not used)";
    return k <= max_weight_k
               ? ""
               : "is more than " + number(max_weight_k) +
                     ": K scales the mark's weight 1/SC^2 (1 for a good mark, 0 for one not used)";
}

std::string trunnion_deg(double deg) {
    return deg >= 0.0 && deg < 90.0 && deg * constants::deg_to_rad < constants::pi / 2.0
               ? ""
               : "is outside [0, 90) deg";
}

std::string optics_angle_deg(double deg) {
    return std::fabs(deg) <= 360.0 ? "" : "is outside [-360, 360] deg";
}

std::string refsmmat(const Eigen::Matrix3d& m) {
    const double off = (m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!(off <= refsmmat_orthonormality_tolerance)) {
        return "is not orthonormal: max |R R' - I| is " + format_for_message(off, 3) + ", more than 1e-06";
    }
    if (m.determinant() < 0.0) return "is a reflection (determinant -1), not a rotation";
    return "";
}

std::string vector_covariance(const Eigen::Matrix<double, 6, 6>& m) {
    const double scale = m.cwiseAbs().maxCoeff();
    if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return "is not symmetric";
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(m, Eigen::EigenvaluesOnly);
    if (eigen.eigenvalues().minCoeff() < -1e-12 * scale) {
        return "is not positive semi-definite (eigenvalue " +
               format_for_message(eigen.eigenvalues().minCoeff(), 3) + ")";
    }
    for (int i = 0; i < 6; ++i) {
        const double sigma = std::sqrt(std::fmax(m(i, i), 0.0));
        const std::string why = i < 3 ? position_sigma_km(sigma) : velocity_sigma_km_s(sigma);
        if (!why.empty()) {
            return "has a sigma of " + number(sigma) + (i < 3 ? " km" : " km/s") + " (diagonal element " +
                   std::to_string(i + 1) + "), which " + why;
        }
    }
    return "";
}

std::string solved_vector_covariance(const Eigen::Matrix<double, 6, 6>& m) {
    // Scale-free: the correlation matrix's eigenvalues (km and km/s differ by 1e3).
    for (int i = 0; i < 6; ++i) {
        if (!(m(i, i) > 0.0)) {
            return "has a sigma of 0 (diagonal element " + std::to_string(i + 1) + ")";
        }
    }
    const Eigen::VectorXd d = m.diagonal().cwiseSqrt().cwiseInverse();
    const Eigen::Matrix<double, 6, 6> correlation = d.asDiagonal() * m * d.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(correlation,
                                                                           Eigen::EigenvaluesOnly);
    if (!(eigen.eigenvalues().minCoeff() > 1e-9)) {
        return "is singular (its correlation matrix's least eigenvalue is " +
               format_for_message(std::fmax(eigen.eigenvalues().minCoeff(), 0.0), 3) + ", not above 1e-9)";
    }
    return "";
}

geometry::Ellipsoid default_reference(astro::Body body) {
    const EllipsoidSpec e = default_ellipsoid(body);
    return {e.a_km, e.b_km, e.c_km};
}

std::string csm_position(const Eigen::Vector3d& r_km, astro::Body central_body) {
    // BRCS axes: the equator of the Besselian year, near enough to the body's own for a body of
    // revolution to within its flattening times the precession (far below a km).
    const geometry::Ellipsoid body = default_reference(central_body);
    const bool moon = central_body == astro::Body::moon;
    // Each component first: the norm of 1e308s would overflow.
    if (!(r_km.cwiseAbs().maxCoeff() <= max_csm_distance_km && r_km.norm() <= max_csm_distance_km)) {
        return "puts the CSM " + format_for_message(r_km.stableNorm(), 7) + " km from the centre of the " +
               (moon ? "Moon" : "Earth") + ", more than " + number(max_csm_distance_km) +
               " km (beyond Jupiter's orbit): no trajectory the processor predicts goes that far";
    }
    if (body.F(r_km) > 1.0) return "";
    return "puts the CSM inside the " + std::string(moon ? "Moon" : "Earth") +
           ": |R| = " + format_for_message(r_km.norm(), 7) + " km, inside the " +
           (moon ? "1738.09 km sphere" : "Fischer ellipsoid (6378.166 km, polar 6356.784 km)");
}

std::string csm_velocity(const Eigen::Vector3d& v_km_s) {
    return v_km_s.norm() < constants::speed_of_light_km_s
               ? ""
               : "is faster than light: |V| = " + format_for_message(v_km_s.stableNorm(), 7) +
                     " km/s (c = 299792.458 km/s)";
}

std::string name(const std::string& name) {
    if (name.empty() || name.find(' ') != std::string::npos ||
        detail::first_bad_byte(name) != std::string::npos) {
        return "is not one token of printable ASCII characters";
    }
    return name.size() <= max_name_chars
               ? ""
               : "is longer than " + std::to_string(max_name_chars) +
                     " characters (every card that carries it must fit in 80 columns)";
}

std::string title(const std::string& title) {
    if (detail::first_bad_byte(title) != std::string::npos)
        return "holds a character that is not printable ASCII";
    return title.size() <= max_title_chars ? ""
                                           : "is longer than " + std::to_string(max_title_chars) +
                                                 " characters (the TITLE card has 80 columns)";
}

std::string user_star_name(const std::string& name, const astro::StarCatalog& catalog) {
    if (std::string why = values::name(name); !why.empty()) return why;
    if (digits(name)) return "is all digits: it would read as a DSKY star code";
    if (const astro::Star* s = catalog.find(name)) {
        return "is the name of a catalog star (" + s->name + (s->code.empty() ? "" : ", code " + s->code) +
               ")";
    }
    return "";
}

std::string star_unit_vector(const Eigen::Vector3d& u) {
    return std::fabs(u.norm() - 1.0) <= starvec_norm_tolerance
               ? ""
               : "is not a unit vector: |v| = " + format_for_message(u.norm(), 10) +
                     ", | |v| - 1 | must be <= 1e-06";
}

}  // namespace starhorizon::deck::values

namespace starhorizon::deck {

TimeSpan batch_span(const Batch& batch) {
    TimeSpan span;
    for (const auto& mark : batch.marks) span.add(mark.time.tt_s);
    return span;
}

TimeSpan deck_span(const Deck& deck) {
    TimeSpan span;
    if (deck.vector.given) span.add(deck.vector.epoch.tt_s);
    for (const auto& batch : deck.batches) {
        const TimeSpan b = batch_span(batch);
        if (!b.empty()) span.add(b.first_tt_s), span.add(b.last_tt_s);
        if (batch.vector_at) span.add(batch.vector_at->tt_s);
    }
    return span;
}

std::string format_clock(double clock_s) {
    const bool negative = clock_s < 0.0;
    // Round to the millisecond first so that 59.9996 s prints as the next minute.
    const long long ms = std::llround(std::fabs(clock_s) * 1000.0);
    return fmt::format("{}{:03}:{:02}:{:02}.{:03}", negative ? "-" : "", ms / 3600000, ms / 60000 % 60,
                       ms / 1000 % 60, ms % 1000);
}

std::string format_card_time(const deck::CardTime& time) {
    return std::string(time.base == deck::TimeBase::get ? "GET " : "GMT ") + format_clock(time.clock_s);
}

}  // namespace starhorizon::deck
