#pragma once
/// @file chebyshev.hpp
/// Chebyshev series on [-1, 1]: interpolation at the Chebyshev points of the first kind and
/// Clenshaw evaluation. Used to store the predictor's dense output.

#include <array>
#include <cmath>
#include <cstddef>
#include <vector>

#include "starhorizon/constants.hpp"

namespace starhorizon::astro::chebyshev {

/// k-th of n Chebyshev points of the first kind on [-1, 1]: x_k = cos(pi (k + 1/2) / n).
inline double node(std::size_t k, std::size_t n) {
    return std::cos(constants::pi * (static_cast<double>(k) + 0.5) / static_cast<double>(n));
}

/// Coefficients c_0..c_{n-1} of the series sum' c_j T_j(x) (c_0 counted once, not halved)
/// that interpolates values f_k at the n nodes x_k = node(k, n). `f` and `c` are read and
/// written with a stride (so that interleaved components can be fitted in place).
inline void fit(const double* f, std::size_t f_stride, std::size_t n, double* c, std::size_t c_stride) {
    for (std::size_t j = 0; j < n; ++j) {
        double sum = 0.0;
        for (std::size_t k = 0; k < n; ++k) {
            sum += f[k * f_stride] * std::cos(constants::pi * static_cast<double>(j) *
                                              (static_cast<double>(k) + 0.5) / static_cast<double>(n));
        }
        c[j * c_stride] = (j == 0 ? 1.0 : 2.0) * sum / static_cast<double>(n);
    }
}

/// fit() for one n, many times: the n nodes and the n x n cosines computed once (the same
/// doubles fit() computes, summed in the same order, so the coefficients are the same to the bit).
class Interpolator {
public:
    explicit Interpolator(std::size_t n) : n_(n), nodes_(n), cosines_(n * n) {
        for (std::size_t k = 0; k < n; ++k) nodes_[k] = node(k, n);
        for (std::size_t j = 0; j < n; ++j) {
            for (std::size_t k = 0; k < n; ++k) {
                cosines_[j * n + k] = std::cos(constants::pi * static_cast<double>(j) *
                                               (static_cast<double>(k) + 0.5) / static_cast<double>(n));
            }
        }
    }
    [[nodiscard]] std::size_t size() const { return n_; }
    /// node(k, n)
    [[nodiscard]] double node_at(std::size_t k) const { return nodes_[k]; }
    /// fit(f, f_stride, n, c, c_stride)
    void fit(const double* f, std::size_t f_stride, double* c, std::size_t c_stride) const {
        for (std::size_t j = 0; j < n_; ++j) {
            const double* cos_jk = cosines_.data() + j * n_;
            double sum = 0.0;
            for (std::size_t k = 0; k < n_; ++k) sum += f[k * f_stride] * cos_jk[k];
            c[j * c_stride] = (j == 0 ? 1.0 : 2.0) * sum / static_cast<double>(n_);
        }
    }

    /// fit() of `Components` interleaved series at once: f[k * Components + i] is series i's value
    /// at node k, c[j * Components + i] receives its coefficient j. Each coefficient is the same
    /// double as fit(f + i, Components, c + i, Components) gives (the same products summed in the
    /// same order); the series are summed side by side, so that the loop vectorises.
    template <std::size_t Components>
    void fit_interleaved(const double* f, double* c) const {
        for (std::size_t j = 0; j < n_; ++j) {
            const double* cos_jk = cosines_.data() + j * n_;
            std::array<double, Components> sum{};
            for (std::size_t k = 0; k < n_; ++k) {
                const double* f_k = f + k * Components;
                for (std::size_t i = 0; i < Components; ++i) sum[i] += f_k[i] * cos_jk[k];
            }
            const double scale = j == 0 ? 1.0 : 2.0;
            for (std::size_t i = 0; i < Components; ++i) {
                c[j * Components + i] = scale * sum[i] / static_cast<double>(n_);
            }
        }
    }

private:
    std::size_t n_;
    std::vector<double> nodes_;
    std::vector<double> cosines_;  // [j * n + k] = cos(pi j (k + 1/2) / n)
};

/// Clenshaw evaluation of sum_j c_j T_j(x), x in [-1, 1].
inline double value(const double* c, std::size_t c_stride, std::size_t n, double x) {
    double b1 = 0.0, b2 = 0.0;
    for (std::size_t j = n; j-- > 1;) {
        const double b0 = 2.0 * x * b1 - b2 + c[j * c_stride];
        b2 = b1;
        b1 = b0;
    }
    return x * b1 - b2 + c[0];
}

}  // namespace starhorizon::astro::chebyshev
