#pragma once
/// @file cdu.hpp
/// Raw coupling-data-unit (CDU) counts of the optics and the IMU, the telemetered "machine
/// marks" (docs/model.md §3, §5): trunnion 2 pi / 2^17 rad a count with its zero at 7200 counts
/// (19.775 deg), shaft and gimbals 2 pi / 2^15 rad a count.
/// @see share/doc/starhorizon/model.md §3, §5

#include <cmath>
#include <string>

#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/optics.hpp"

namespace starhorizon::geometry::cdu {

/// Signed counts accepted for the 15-bit shaft and gimbal CDUs: one turn either way,
/// [-2^15, 2^15), so both the signed and the [0, 360 deg) readings are taken.
inline constexpr long angle_counts_min = -32768;
inline constexpr long angle_counts_max = 32767;

/// Trunnion counts per milliradian (about 20.861), for biases reported in counts.
inline constexpr double trunnion_counts_per_mrad = 1e-3 / constants::trunnion_rad_per_count;

/// A bias (or its sigma) in trunnion counts (not rounded). @param[in] mrad  milliradians
constexpr double trunnion_counts_from_mrad(double mrad) {
    return mrad * trunnion_counts_per_mrad;
}

namespace detail {
inline void require_counts(long counts, long lo, long hi, const char* what) {
    if (counts < lo || counts > hi) {
        throw Error(ErrorCode::invalid_argument,
                    std::string(what) + " CDU reading " + std::to_string(counts) + " is outside [" +
                        std::to_string(lo) + ", " + std::to_string(hi) + "] counts");
    }
}
}  // namespace detail

/// Trunnion angle from a signed trunnion CDU reading: TA = (n + 7200) 2 pi / 2^17 (rad).
/// @throws Error(trunnion_out_of_range) unless the angle is in [0, 90) deg.
inline double trunnion_rad(long counts) {
    const double ta =
        static_cast<double>(counts + constants::trunnion_zero_counts) * constants::trunnion_rad_per_count;
    require_trunnion_in_range(ta);
    return ta;
}

/// Shaft angle from a shaft CDU reading: SA = n 2 pi / 2^15 (rad), n in [-2^15, 2^15).
inline double shaft_rad(long counts) {
    detail::require_counts(counts, angle_counts_min, angle_counts_max, "shaft");
    return static_cast<double>(counts) * constants::shaft_rad_per_count;
}

/// Gimbal angle from an IMU gimbal CDU reading: n 2 pi / 2^15 (rad), n in [-2^15, 2^15).
inline double gimbal_rad(long counts) {
    detail::require_counts(counts, angle_counts_min, angle_counts_max, "gimbal");
    return static_cast<double>(counts) * constants::gimbal_rad_per_count;
}

/// Nearest signed trunnion CDU reading for a trunnion angle in [0, 90) deg (rad).
inline long trunnion_counts(double ta_rad) {
    require_trunnion_in_range(ta_rad);
    return std::lround(ta_rad / constants::trunnion_rad_per_count) - constants::trunnion_zero_counts;
}

/// Nearest shaft or gimbal CDU reading in [0, 2^15) for an angle (rad, any real).
inline long angle_counts(double angle_rad) {
    starhorizon::geometry::detail::require_finite(angle_rad, "CDU angle");
    const long n =
        std::lround(starhorizon::geometry::detail::wrap_two_pi(angle_rad) / constants::shaft_rad_per_count);
    return n % 32768;
}

}  // namespace starhorizon::geometry::cdu
