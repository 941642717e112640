#pragma once
// The bundled translunar scenario stretched to a 60-mark batch (the 1970 limit), alternately near
// and far, AUTO stars: the benchmarks' batch.

#include <string>

#include "starhorizon/analysis/simulator.hpp"

namespace starhorizon::bench {

inline Scenario sixty_mark_scenario(const astro::StarCatalog& catalog, int iterations,
                                    deck::MethodSelection methods) {
    Scenario s = read_scenario_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/apollo8-translunar.json", catalog);
    ScenarioBatch& b = s.batches.at(0);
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

}  // namespace starhorizon::bench
