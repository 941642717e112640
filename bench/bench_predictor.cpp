// Predictor benchmark: a 30-hour translunar span, ephemeris ready for 60 observations (the
// propagation plus 60 state look-ups relative to the horizon body). Goal: under 5 ms.
// Run: make bench   (or build/bin/bench_predictor)
#include <memory>

#include <benchmark/benchmark.h>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/time.hpp"

namespace a = starhorizon::astro;

namespace {

void predict(benchmark::State& state, bool state_transition) {
    a::PredictorEnvironment env;
    env.ephemeris = std::make_shared<const a::SolarSystemEphemeris>(a::SolarSystemEphemeris::bundled());
    env.brcs_from_gcrs = a::brcs_from_gcrs(1969.0);
    a::CsmVector v;
    v.epoch_tt_s = a::tt_from_utc({{1968, 12, 21}, 15 * 3600 + 47 * 60.0});
    v.brcs.r_km = Eigen::Vector3d(6700.0, 0.0, 0.0);
    v.brcs.v_km_s = Eigen::Vector3d(0.0, 10.83 * std::cos(0.5), 10.83 * std::sin(0.5));
    const double span_s = 30 * 3600.0;
    a::PredictorSettings settings;
    settings.state_transition = state_transition;
    for (auto _ : state) {
        const a::CsmEphemeris eph(v, v.epoch_tt_s, v.epoch_tt_s + span_s, env, settings);
        for (int k = 0; k < 60; ++k) {
            benchmark::DoNotOptimize(eph.state_brcs(a::Body::earth, v.epoch_tt_s + span_s * k / 59.0));
            if (state_transition)
                benchmark::DoNotOptimize(eph.state_transition(v.epoch_tt_s + span_s * k / 59.0));
        }
        state.counters["steps"] = eph.steps();
        state.counters["evaluations"] = static_cast<double>(eph.evaluations());
    }
}
void BM_Predict30HourTranslunarSpan(benchmark::State& state) {
    predict(state, false);
}
BENCHMARK(BM_Predict30HourTranslunarSpan)->Unit(benchmark::kMillisecond);

// The same with the variational equations (42 components) and 60 look-ups of Phi: what one
// iterate of a SOLVE VECTOR estimate predicts.
void BM_Predict30HourTranslunarSpanWithStateTransition(benchmark::State& state) {
    predict(state, true);
}
BENCHMARK(BM_Predict30HourTranslunarSpanWithStateTransition)->Unit(benchmark::kMillisecond);

}  // namespace
