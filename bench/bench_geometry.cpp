// Geometry-core benchmarks: method-1 horizon solve, method-2 solve, and the full computed
// observation with its exact partial. Goal: < 2 microseconds a method-1 observation.
// Run: make bench   (or build/bin/bench_geometry)
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "starhorizon/geometry.hpp"

namespace g = starhorizon::geometry;

namespace {

// 256 translunar-like Earth sightings on the Fischer ellipsoid, 20,000-300,000 km, fixed seed.
struct Fixture {
    g::Ellipsoid reference{6378.166, 6378.166, 6356.784};
    double h_km = 24.0;
    std::vector<g::Sighting> sightings;
    std::vector<Eigen::Vector3d> landmarks;
    Fixture() {
        std::mt19937_64 rng(1969);
        std::normal_distribution<double> n;
        std::uniform_real_distribution<double> range(20000.0, 300000.0);
        const auto unit = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized(); };
        const g::Ellipsoid body = reference.augmented(h_km);
        while (sightings.size() < 256) {
            g::Sighting s;
            s.r_vehicle_km = unit() * range(rng);
            s.v_vehicle_km_s = unit() * 3.0;
            s.u_star = unit();
            s.horizon = sightings.size() % 2 ? g::Horizon::near : g::Horizon::far;
            try {
                const auto obs = g::computed_observation_method1(reference, h_km, 0.0, s);
                landmarks.push_back((obs.r_horizon_km - s.r_vehicle_km).normalized());
                sightings.push_back(s);
            } catch (const starhorizon::Error&) {
                // occulted or degenerate: draw again
            }
        }
        (void)body;
    }
};

const Fixture& fixture() {
    static const Fixture f;
    return f;
}

void BM_Method1HorizonSolve(benchmark::State& state) {
    const Fixture& f = fixture();
    const g::Ellipsoid body = f.reference.augmented(f.h_km);
    std::size_t i = 0;
    for (auto _ : state) {
        const g::Sighting& s = f.sightings[i++ % f.sightings.size()];
        benchmark::DoNotOptimize(g::solve_horizon_method1(body, s.r_vehicle_km, s.u_star, s.horizon));
    }
}
BENCHMARK(BM_Method1HorizonSolve);

void BM_Method2HorizonSolve(benchmark::State& state) {
    const Fixture& f = fixture();
    const g::Ellipsoid body = f.reference.augmented(f.h_km);
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.sightings.size();
        benchmark::DoNotOptimize(g::horizon_point_method2(body, f.sightings[k].r_vehicle_km, f.landmarks[k]));
    }
}
BENCHMARK(BM_Method2HorizonSolve);

void BM_Method1ObservationWithPartial(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        const g::Sighting& s = f.sightings[i++ % f.sightings.size()];
        benchmark::DoNotOptimize(g::computed_observation_method1(f.reference, f.h_km, 1e-5, s));
    }
}
BENCHMARK(BM_Method1ObservationWithPartial);

void BM_Method2ObservationWithPartial(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        const std::size_t k = i++ % f.sightings.size();
        benchmark::DoNotOptimize(
            g::computed_observation_method2(f.reference, f.h_km, 1e-5, f.sightings[k], f.landmarks[k]));
    }
}
BENCHMARK(BM_Method2ObservationWithPartial);

// What the Python package's vectorised geometry.residuals does a sighting (bench/bench_python.py
// compares the two): the computed observation, dm/dh and the geometry partials dm/dRv, dm/dV, dm/dU.
void BM_Method1ObservationWithGeometryPartials(benchmark::State& state) {
    const Fixture& f = fixture();
    std::size_t i = 0;
    for (auto _ : state) {
        const g::Sighting& s = f.sightings[i++ % f.sightings.size()];
        const g::ComputedObservation obs = g::computed_observation_method1(f.reference, f.h_km, 1e-5, s);
        benchmark::DoNotOptimize(g::geometry_partials_method1(f.reference, f.h_km, s, obs));
    }
}
BENCHMARK(BM_Method1ObservationWithGeometryPartials);

}  // namespace
