// The replay of the CMC's P23 incorporation (processing/onboard.hpp): 60 Earth-horizon marks over
// 8 h of a translunar coast, the reference ephemeris (with its state transition matrix) built
// once outside the loop. Goal: under 1 ms.  Run: make bench (or build/bin/bench_onboard)
#include <cmath>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/processing/onboard.hpp"

namespace sh = starhorizon;
namespace a = starhorizon::astro;

namespace {

void BM_ReplaySixtyOnboardMarks(benchmark::State& state) {
    a::PredictorEnvironment env;
    env.ephemeris = std::make_shared<const a::SolarSystemEphemeris>(a::SolarSystemEphemeris::bundled());
    env.brcs_from_gcrs = a::brcs_from_gcrs(1969.0);
    a::CsmVector perigee;
    perigee.epoch_tt_s = a::tt_from_utc({{1968, 12, 21}, 15 * 3600 + 47 * 60.0});
    perigee.brcs.r_km = Eigen::Vector3d(6700.0, 0.0, 0.0);
    perigee.brcs.v_km_s = Eigen::Vector3d(0.0, 10.83 * std::cos(0.5), 10.83 * std::sin(0.5));
    const double epoch = perigee.epoch_tt_s + 2 * 3600.0;
    const a::CsmEphemeris from_perigee(perigee, perigee.epoch_tt_s, epoch, env);
    a::CsmVector onboard;
    onboard.epoch_tt_s = epoch;
    onboard.brcs = from_perigee.central_state_brcs(epoch);
    a::PredictorSettings stm;
    stm.state_transition = true;
    const a::CsmEphemeris reference(onboard, epoch, epoch + 9 * 3600.0, env, stm);

    // Stars 0.3 rad above the limb in planes turned 67 deg a mark; angles 0.1 mrad off the model.
    const Eigen::Vector3d pole = a::body_pole_brcs(a::Body::earth, env.brcs_from_gcrs, epoch);
    const sh::processing::OnboardSettings settings;
    std::vector<sh::processing::OnboardMark> marks;
    for (int k = 0; k < 60; ++k) {
        sh::processing::OnboardMark m;
        m.card = k + 1;
        m.tt_s = epoch + 0.5 * 3600.0 + k * 480.0;
        const a::StateVector x = reference.central_state_brcs(m.tt_s);
        const Eigen::Vector3d axis =
            Eigen::AngleAxisd(67.0 * sh::constants::deg_to_rad * k, x.r_km.normalized()) *
            x.r_km.cross(pole).normalized();
        const double angular_radius = std::asin(settings.earth_a_km / x.r_km.norm());
        m.u_star_brcs = Eigen::AngleAxisd(angular_radius + 0.3, axis) * (-x.r_km.normalized());
        m.horizon = k % 2 ? sh::geometry::Horizon::far : sh::geometry::Horizon::near;
        m.measured_rad =
            sh::processing::onboard_observation(a::Body::earth, x.r_km, x.v_km_s, m.u_star_brcs,
                                                m.v_sun_wrt_earth_brcs_km_s, pole, m.horizon, settings)
                .q_rad +
            1e-4;
        marks.push_back(m);
    }
    for (auto _ : state) {
        benchmark::DoNotOptimize(sh::processing::replay_onboard(reference, a::Body::earth, marks, settings));
    }
    state.counters["marks"] = static_cast<double>(marks.size());
}
BENCHMARK(BM_ReplaySixtyOnboardMarks)->Unit(benchmark::kMicrosecond);

}  // namespace
