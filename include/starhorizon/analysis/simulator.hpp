#pragma once
/// @file simulator.hpp
/// The sighting simulator: from a scenario (docs/scenario-format.md) - a CSM vector, a sighting
/// plan, the true horizon altitude and trunnion bias, the noise, and for method 2 a REFSMMAT and
/// an attitude rule - it makes the deck the crew's marks would give, and the truth behind it.
///
/// The marks are computed with the processor's own geometry (mark_geometry, the method-1 limb
/// point at the true h): a noise-free deck processed at the truth gives residuals at the 1e-10
/// rad level. For method 2 the CSM attitude puts the sextant's landmark line on the apparent
/// horizon and its star line on the apparent star; the shaft angle (the one free roll about the
/// landmark line) is the scenario's, or else the one that keeps the middle gimbal smallest.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon {

/// One planned sighting.
struct PlannedSighting {
    double clock_s = 0.0;  ///< on the scenario's time base (GMT from time zero, or GET)
    std::string star;      ///< a code or name; "AUTO": the simulator picks one
    geometry::Horizon horizon = geometry::Horizon::near;
    double weight = 1.0;   ///< K
};

/// One batch of a scenario.
struct ScenarioBatch {
    deck::Batch batch;  ///< name, body, ellipsoid, a priori, SC, iterations, methods, limits (no marks)
    double true_h_km = 0.0;
    double true_bias_mrad = 0.0;
    double noise_mrad = 0.0;        ///< 1-sigma Gaussian noise on each trunnion reading
    bool machine_marks = false;     ///< write MARK cards (raw CDU counts) instead of OBS
    std::optional<double> shaft_deg;  ///< method-2 attitude rule: a fixed shaft angle
    double auto_min_trunnion_deg = 15.0, auto_max_trunnion_deg = 75.0;  ///< AUTO star window
    std::vector<PlannedSighting> sightings;
};

/// How a Monte Carlo draws each run's truth and vector (scenario "dispersions").
struct ScenarioDispersions {
    enum class Truth {
        fixed,    ///< every run has the batches' truth (the default)
        apriori,  ///< (h, bT) ~ N(x0, B0) of the first batch's a priori, for every batch of the run
        sigmas,   ///< (h, bT) = each batch's truth + N(0, diag(sigma_h_km^2, sigma_bias_mrad^2))
    };
    Truth truth = Truth::fixed;
    double sigma_h_km = 0.0;       ///< Truth::sigmas: the 1-sigma dispersion of h (km)
    double sigma_bias_mrad = 0.0;  ///< Truth::sigmas: the 1-sigma dispersion of bT (mrad)
    bool vector = false;  ///< the CSM vector ~ N(nominal, the deck's vector covariance)
};

/// A whole scenario: the deck-level cards (title, date, liftoff, times, BRCS, vector, REFSMMAT,
/// optics, user stars) and the batches.
struct Scenario {
    std::string source;
    deck::Deck deck;  ///< deck-level fields only; batches are made by the simulator
    std::vector<ScenarioBatch> batches;
    ScenarioDispersions dispersions;  ///< used by monte_carlo only
};

/// Reads a scenario (JSON, docs/scenario-format.md). Strict, as the deck reader: every value is
/// checked with the deck's own checks (deck_values.hpp), every problem is collected, and one
/// Error(bad_input) lists them, each naming the scenario and the JSON key path of what is wrong.
/// @throws Error(bad_input); Error(io) when the file cannot be read.
Scenario read_scenario(const std::string& json_text, const std::string& source,
                       const astro::StarCatalog& catalog);
Scenario read_scenario_file(const std::string& path, const astro::StarCatalog& catalog);

/// The truth behind one simulated mark.
struct SimulatedMark {
    int card = 0;  ///< the mark's card in the written deck (0 until written)
    double tt_s = 0.0;
    std::string star;
    geometry::Horizon horizon = geometry::Horizon::near;
    double true_trunnion_rad = 0.0;  ///< bT + angle(Uc, U) at the true h, before noise
    double noise_rad = 0.0;
    double recorded_trunnion_rad = 0.0;  ///< what the deck carries (after CDU rounding for MARKs)
    double range_km = 0.0;
};

struct SimulatedBatch {
    std::string name;
    double true_h_km = 0.0, true_bias_mrad = 0.0, noise_mrad = 0.0;
    std::vector<SimulatedMark> marks;
};

struct Simulation {
    deck::Deck deck;
    std::vector<SimulatedBatch> truth;
};

/// Simulates a scenario with a seed (the same seed gives the same deck on every machine).
/// @throws Error(bad_input) for a planned sighting that cannot be made (star occulted, below the
///     horizon, trunnion outside [0, 90) deg, no AUTO star in the window), naming it.
Simulation simulate(const Scenario& scenario, std::uint64_t seed, const astro::StarCatalog& catalog,
                    const ProcessOptions& options = {});

/// The truth as JSON text (docs/scenario-format.md, "Truth file").
std::string truth_json(const Simulation& simulation, std::uint64_t seed);

}  // namespace starhorizon
