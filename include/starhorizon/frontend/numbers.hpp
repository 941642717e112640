#pragma once
/// @file numbers.hpp
/// The one number rule of the front ends' option values (`--runs`, `--seed`, `--brcs`, ...): the
/// strict one. A whole number is decimal digits and nothing else (no sign, no space, no "0x", no
/// exponent); a real number is the deck's number grammar (a DATE card's year and a BRCS card's
/// field read the same way): a decimal number in plain or exponent form with an optional sign,
/// nothing before or after it, finite.

#include <cstdint>
#include <limits>
#include <string_view>

namespace starhorizon::frontend {

/// The bounds of the Monte Carlo's counts, for every front end.
/// --runs: at least two runs (a sample covariance needs them), at most 100,000,000 (the
/// statistics are accumulated run by run, so memory does not grow with them).
inline constexpr std::uint64_t min_runs = 2, max_runs = 100000000;
/// --threads: far beyond the machines it runs on, and within what a process may start; 0 takes
/// the machine's hardware threads.
inline constexpr std::uint64_t max_threads = 64;
/// The runs a chunk holds (Python's chunk_runs): the outcomes of one chunk are kept until it is
/// folded (about 0.6 MB a 4096-run chunk of an 8-parameter batch).
inline constexpr std::uint64_t max_chunk_runs = 4096;
/// A seed: any 64-bit unsigned integer.
inline constexpr std::uint64_t max_seed = std::numeric_limits<std::uint64_t>::max();

/// `text` as a whole number from `low` to `high`: decimal digits only.
/// @throws UsageError "OPTION 'TEXT' is not a whole number from LOW to HIGH".
std::uint64_t parse_whole_number(std::string_view option, std::string_view text, std::uint64_t low,
                                 std::uint64_t high);

/// `text` as a real number, the deck's number grammar.
/// @throws Error(bad_input) "OPTION 'TEXT' is not a number" (or "is not a finite number", "is out
///     of the range of a double"): an option that stands for a deck value (`--brcs`) is bad input
///     as its card would be.
double parse_real(std::string_view option, std::string_view text);

}  // namespace starhorizon::frontend
