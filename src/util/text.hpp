#pragma once
// Internal: small text helpers shared by the strict readers (star catalog, deck) and the deck
// writer. Not installed.

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <system_error>

namespace starhorizon::text {

/// `s` without leading and trailing white space.
inline std::string_view trim(std::string_view s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
    return s;
}

/// ASCII lower case.
inline std::string lower(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return out;
}

/// ASCII upper case.
inline std::string upper(std::string_view s) {
    std::string out(s);
    std::transform(out.begin(), out.end(), out.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    return out;
}

/// Whether `s` is non-empty and made only of the decimal digits 0-9.
inline bool all_digits(std::string_view s) {
    return !s.empty() &&
           std::all_of(s.begin(), s.end(), [](unsigned char c) { return c >= '0' && c <= '9'; });
}

/// The outcome of reading a number that must fill its whole field.
enum class NumberStatus {
    ok,
    not_a_number,  ///< empty, stray characters, or not a decimal number at all
    not_finite,    ///< "nan", "inf", "infinity" (which std::from_chars accepts)
    out_of_range,  ///< a decimal number beyond what a double (or long) holds
};

/// Reads a decimal number (plain or exponent form, "-1.5", "2e-3", ".5") that fills all of
/// `field`; one leading '+' is allowed. No white space is skipped.
inline NumberStatus parse_double(std::string_view field, double& value) {
    if (field.size() > 1 && field.front() == '+' && field[1] != '-' && field[1] != '+')
        field.remove_prefix(1);
    double parsed = 0.0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), parsed);
    if (field.empty() || end != field.data() + field.size()) return NumberStatus::not_a_number;
    if (ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
    if (ec != std::errc()) return NumberStatus::not_a_number;
    if (!std::isfinite(parsed)) return NumberStatus::not_finite;
    value = parsed;
    return NumberStatus::ok;
}

/// Reads a decimal integer ("-7200", "+12") that fills all of `field`.
inline NumberStatus parse_long(std::string_view field, long& value) {
    if (field.size() > 1 && field.front() == '+' && field[1] != '-' && field[1] != '+')
        field.remove_prefix(1);
    long parsed = 0;
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), parsed);
    if (field.empty() || end != field.data() + field.size()) return NumberStatus::not_a_number;
    if (ec == std::errc::result_out_of_range) return NumberStatus::out_of_range;
    if (ec != std::errc()) return NumberStatus::not_a_number;
    value = parsed;
    return NumberStatus::ok;
}

/// `value` with `significant_digits` significant digits, as printf's %.*g writes it (trailing
/// zeros dropped; exponent form for very large or small magnitudes).
inline std::string format_significant(double value, int significant_digits) {
    char buf[64];
    const auto result =
        std::to_chars(buf, buf + sizeof buf, value, std::chars_format::general, significant_digits);
    return std::string(buf, result.ptr);
}

/// The fewest significant digits (1-17) with which format_significant(value, digits) reads
/// back as exactly `value`.
inline int round_trip_digits(double value) {
    for (int digits = 1; digits < 17; ++digits) {
        double back = 0.0;
        const std::string s = format_significant(value, digits);
        if (parse_double(s, back) == NumberStatus::ok && back == value) return digits;
    }
    return 17;
}

/// `value` in the shortest form that reads back as exactly `value` (finite values).
inline std::string format_round_trip(double value) {
    return format_significant(value, round_trip_digits(value));
}

}  // namespace starhorizon::text
