#pragma once
/// @file binomial_table.hpp
/// The binomial coefficients of Boost.Odeint's Bulirsch-Stoer dense output, from a table.
///
/// bulirsch_stoer_dense_out::prepare_dense_output calls boost::math::binomial_coefficient<double>(n, k)
/// a few hundred times an accepted step (its finite differences of the midpoint derivatives),
/// and Boost computes each from three long-double factorials: a sixth of the 6-component
/// prediction's instructions. This header gives that function template an explicit
/// specialization for double that reads Pascal's triangle, built at compile time in exact
/// integers, for n < binomial_table_rows (the stepper asks for n <= 2 k_max + 1 = 17), and asks
/// Boost's own computation (the same policy) for anything else.
///
/// Notes: every coefficient of the table is an integer below 2^53, so a double holds it exactly;
///     Boost rounds its quotient of factorials to the nearest integer (ceil(x - 0.5)), and for
///     n < 41 that quotient is within 1e-4 of the integer, so the two give the same double (the
///     predictor's tests compare them for every n and k of the table). Include this header before
///     <boost/numeric/odeint.hpp>, and only in the translation unit that instantiates the stepper
///     (predictor.cpp): an explicit specialization must precede every use of the template.

#include <array>
#include <cstddef>

#include <boost/math/special_functions/binomial.hpp>

namespace starhorizon::astro::detail {

inline constexpr unsigned binomial_table_rows = 41;

/// C(n, k) for n < binomial_table_rows, k <= n (0 beyond): row n of Pascal's triangle.
struct BinomialTable {
    std::array<std::array<double, binomial_table_rows>, binomial_table_rows> c{};
};

constexpr BinomialTable make_binomial_table() {
    BinomialTable t;
    for (std::size_t n = 0; n < binomial_table_rows; ++n) {
        t.c[n][0] = 1.0;
        for (std::size_t k = 1; k <= n; ++k) t.c[n][k] = t.c[n - 1][k - 1] + t.c[n - 1][k];
    }
    return t;
}

inline constexpr BinomialTable binomial_table = make_binomial_table();

}  // namespace starhorizon::astro::detail

namespace boost::math {

/// boost::math::binomial_coefficient<double>(n, k) with the default policy, from the table where
/// it has the row (see the file comment); Boost's computation otherwise (k > n included: its
/// domain error).
template <>
inline double binomial_coefficient<double>(unsigned n, unsigned k) {
    if (n < starhorizon::astro::detail::binomial_table_rows && k <= n) {
        return starhorizon::astro::detail::binomial_table.c[n][k];
    }
    return binomial_coefficient<double>(n, k, policies::policy<>());
}

}  // namespace boost::math
