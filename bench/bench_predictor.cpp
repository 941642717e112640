// Predictor benchmark: a 30-hour translunar span, ephemeris ready for 60 observations (the
// propagation plus 60 state look-ups relative to the horizon body). Goal: under 5 ms.
// Run: make bench   (or build/bin/bench_predictor)
#include <memory>

#include <benchmark/benchmark.h>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/time.hpp"

namespace a = starhorizon::astro;

namespace {

void BM_Predict30HourTranslunarSpan(benchmark::State& state) {
    a::PredictorEnvironment env;
    env.ephemeris = std::make_shared<const a::SolarSystemEphemeris>(a::SolarSystemEphemeris::bundled());
    env.brcs_from_gcrs = a::brcs_from_gcrs(1969.0);
    a::CsmVector v;
    v.epoch_tt_s = a::tt_from_utc({{1968, 12, 21}, 15 * 3600 + 47 * 60.0});
    v.brcs.r_km = Eigen::Vector3d(6700.0, 0.0, 0.0);
    v.brcs.v_km_s = Eigen::Vector3d(0.0, 10.83 * std::cos(0.5), 10.83 * std::sin(0.5));
    const double span_s = 30 * 3600.0;
    for (auto _ : state) {
        const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + span_s, env);
        for (int k = 0; k < 60; ++k) {
            benchmark::DoNotOptimize(eph.state_brcs(a::Body::earth, v.epoch_tt_s + span_s * k / 59.0));
        }
        state.counters["steps"] = eph.steps();
        state.counters["evaluations"] = static_cast<double>(eph.evaluations());
    }
}
BENCHMARK(BM_Predict30HourTranslunarSpan)->Unit(benchmark::kMillisecond);

}  // namespace
