#pragma once
// Gaussian deviates that are the same on every platform: std::normal_distribution's algorithm is
// left to the library (libstdc++ and libc++ differ), so simulated decks and Monte Carlo runs
// would not be reproducible across them. Marsaglia's polar method on 53-bit uniforms from
// std::mt19937_64 (whose output the standard fixes).

#include <cmath>
#include <cstdint>
#include <random>

namespace starhorizon::detail {

class StandardNormal {
public:
    explicit StandardNormal(std::uint64_t seed) : engine_(seed) {}
    /// Seeded from several words (a run number and a seed), through std::seed_seq (standard).
    StandardNormal(std::uint64_t seed, std::uint64_t stream) {
        std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                          static_cast<std::uint32_t>(stream), static_cast<std::uint32_t>(stream >> 32)};
        engine_.seed(seq);
    }
    double operator()() {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        double u = 0.0, v = 0.0, s = 0.0;
        do {
            u = 2.0 * uniform() - 1.0;
            v = 2.0 * uniform() - 1.0;
            s = u * u + v * v;
        } while (s >= 1.0 || s == 0.0);
        const double f = std::sqrt(-2.0 * std::log(s) / s);
        spare_ = v * f;
        has_spare_ = true;
        return u * f;
    }

private:
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    std::mt19937_64 engine_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

}  // namespace starhorizon::detail
