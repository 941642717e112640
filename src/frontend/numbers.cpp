#include "starhorizon/frontend/numbers.hpp"

#include <charconv>
#include <string>

#include "starhorizon/error.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "util/text.hpp"

namespace starhorizon::frontend {

std::uint64_t parse_whole_number(std::string_view option, std::string_view text, std::uint64_t low,
                                 std::uint64_t high) {
    std::uint64_t value = 0;
    bool ok = text::all_digits(text);
    if (ok) {
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        ok = ec == std::errc() && end == text.data() + text.size() && low <= value && value <= high;
    }
    if (!ok) {
        throw UsageError(std::string(option) + " '" + std::string(text) + "' is not a whole number from " +
                         std::to_string(low) + " to " + std::to_string(high));
    }
    return value;
}

double parse_real(std::string_view option, std::string_view text) {
    double value = 0.0;
    const char* why = nullptr;
    switch (text::parse_double(text, value)) {
        case text::NumberStatus::ok:
            return value;
        case text::NumberStatus::not_a_number:
            why = "is not a number";
            break;
        case text::NumberStatus::not_finite:
            why = "is not a finite number";
            break;
        case text::NumberStatus::out_of_range:
            why = "is out of the range of a double";
            break;
    }
    throw Error(ErrorCode::bad_input, std::string(option) + " '" + std::string(text) + "' " + why);
}

}  // namespace starhorizon::frontend
