// Ephemeris benchmarks on the bundled DE440 excerpt: the predictor's hot path position(moon,
// earth, t) (position-only Clenshaw, two segments), the Sun from the Earth (three segments), and
// state() with velocities.
// Run: make bench   (or build/bin/bench_ephemeris)
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "starhorizon/astro/ephemeris.hpp"

namespace astro = starhorizon::astro;
using astro::SolarBody;

namespace {

// 4096 fixed-seed times over a translunar week of December 1968 (TT s since J2000.0), so that
// successive calls hit different records, as an integrator's stages and steps do.
struct Fixture {
    astro::SolarSystemEphemeris ephemeris = astro::SolarSystemEphemeris::bundled();
    std::vector<double> tt_s;
    Fixture() {
        std::mt19937_64 rng(1968);
        const double dec21_1968_tt_s = -979214400.0;  // 1968-12-21 0h TT (Apollo 8 launch day)
        std::uniform_real_distribution<double> week(dec21_1968_tt_s, dec21_1968_tt_s + 7 * 86400.0);
        for (int i = 0; i < 4096; ++i) tt_s.push_back(week(rng));
    }
};

const Fixture& fixture() {
    static const Fixture f;
    return f;
}

void BM_PositionMoonFromEarth(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            f.ephemeris.position(SolarBody::moon, SolarBody::earth, f.tt_s[i++ % f.tt_s.size()]));
    }
}
BENCHMARK(BM_PositionMoonFromEarth);

void BM_PositionSunFromEarth(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            f.ephemeris.position(SolarBody::sun, SolarBody::earth, f.tt_s[i++ % f.tt_s.size()]));
    }
}
BENCHMARK(BM_PositionSunFromEarth);

void BM_StateMoonFromEarth(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            f.ephemeris.state(SolarBody::moon, SolarBody::earth, f.tt_s[i++ % f.tt_s.size()]));
    }
}
BENCHMARK(BM_StateMoonFromEarth);

void BM_StateEarthFromSsb(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(f.ephemeris.state(SolarBody::earth, SolarBody::solar_system_barycenter,
                                                   f.tt_s[i++ % f.tt_s.size()]));
    }
}
BENCHMARK(BM_StateEarthFromSsb);

}  // namespace
