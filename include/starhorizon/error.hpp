#pragma once
/// @file error.hpp
/// The one exception type of the starhorizon library.

#include <stdexcept>
#include <string>
#include <string_view>

namespace starhorizon {

/// What kind of failure an Error reports, so that callers can react to a kind without parsing
/// the message (e.g. the estimator rejects one observation whose star is occulted and goes on).
enum class ErrorCode {
    invalid_argument,       ///< a value outside its documented domain (non-positive axis, ...)
    non_finite_input,       ///< NaN or infinity where a finite number is required
    vehicle_inside_body,    ///< F(Rv) <= 1: the vehicle is on or inside the horizon ellipsoid
    star_along_radius,      ///< the star direction is parallel to the vehicle radius vector
    star_occulted,          ///< the line of sight to the star passes through the body
    degenerate_geometry,    ///< another singular configuration (named in the message)
    trunnion_out_of_range,  ///< a trunnion angle outside [0, 90) deg
    gimbal_lock,            ///< middle gimbal at +/-90 deg: inner and outer angles undefined
    not_converged,          ///< an iteration did not converge (the message says why)
    singular_matrix,        ///< a matrix that must be inverted is (numerically) singular
    bad_input,              ///< malformed user input (deck cards, data files)
    io,                     ///< a file could not be read or written
};

/// Short, stable name of an error code ("star_occulted", ...), for reports and JSON.
constexpr std::string_view to_string(ErrorCode code) noexcept {
    switch (code) {
        case ErrorCode::invalid_argument:
            return "invalid_argument";
        case ErrorCode::non_finite_input:
            return "non_finite_input";
        case ErrorCode::vehicle_inside_body:
            return "vehicle_inside_body";
        case ErrorCode::star_along_radius:
            return "star_along_radius";
        case ErrorCode::star_occulted:
            return "star_occulted";
        case ErrorCode::degenerate_geometry:
            return "degenerate_geometry";
        case ErrorCode::trunnion_out_of_range:
            return "trunnion_out_of_range";
        case ErrorCode::gimbal_lock:
            return "gimbal_lock";
        case ErrorCode::not_converged:
            return "not_converged";
        case ErrorCode::singular_matrix:
            return "singular_matrix";
        case ErrorCode::bad_input:
            return "bad_input";
        case ErrorCode::io:
            return "io";
    }
    return "unknown";
}

/// The exception thrown by every part of starhorizon. The message names the quantity and the
/// offending value; code() says what kind of failure it is.
class Error : public std::runtime_error {
public:
    Error(ErrorCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
    [[nodiscard]] ErrorCode code() const noexcept { return code_; }

private:
    ErrorCode code_;
};

}  // namespace starhorizon
