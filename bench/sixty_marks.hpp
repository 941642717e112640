#pragma once
// The bundled translunar scenario stretched to a 60-mark batch (the 1970 limit), alternately near
// and far, AUTO stars: the benchmarks' batch.

#include <string>

#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon::bench {

inline deck::Scenario sixty_mark_scenario(const astro::StarCatalog& catalog, int iterations,
                                          deck::MethodSelection methods) {
    deck::Scenario s = deck::read_scenario_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/apollo8-translunar.json", catalog);
    deck::ScenarioBatch& b = s.batches.at(0);
    const double start = b.sightings.front().clock_s;
    b.sightings.clear();
    for (int k = 0; k < 60; ++k) {
        b.sightings.push_back(
            {start + 480.0 * k, "AUTO", k % 2 ? geometry::Horizon::far : geometry::Horizon::near, 1.0});
    }
    b.batch.iterations = iterations;
    b.batch.methods = methods;
    return s;
}

/// The same batch solving for the CSM vector with h and bT (SOLVE H BIAS VECTOR, method 1): the
/// vector's a priori 0.5 km and 0.5 m/s an axis, the marks made along a vector off it by about
/// that much, and (for a Monte Carlo) the vector and the truth dispersed.
inline deck::Scenario sixty_mark_navigation_scenario(const astro::StarCatalog& catalog, int iterations) {
    deck::Scenario s = sixty_mark_scenario(catalog, iterations, deck::MethodSelection::trunnion);
    Eigen::Matrix<double, 6, 1> sigmas;
    sigmas << 0.5, 0.5, 0.5, 5e-4, 5e-4, 5e-4;
    s.deck.vector_covariance = Eigen::Matrix<double, 6, 6>(sigmas.cwiseAbs2().asDiagonal());
    Eigen::Matrix<double, 6, 1> offset;
    offset << 0.4, -0.3, 0.2, -3e-4, 4e-4, 2e-4;
    s.true_vector_offset = offset;
    s.batches.at(0).batch.solve = deck::SolveSet{true, true, true};
    s.dispersions.truth = deck::ScenarioDispersions::Truth::apriori;
    s.dispersions.vector = true;
    return s;
}

}  // namespace starhorizon::bench
