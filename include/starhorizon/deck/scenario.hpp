#pragma once
/// @file scenario.hpp
/// A scenario (docs/scenario-format.md): sightings that have not been made - a CSM vector, a
/// sighting plan, the true horizon altitude and trunnion bias, the noise, for method 2 a REFSMMAT
/// and an attitude rule, and for a Monte Carlo how each run is dispersed. The simulator
/// (analysis/simulator.hpp) turns one into a deck; this is its strict reader.
/// @see share/doc/starhorizon/scenario-format.md

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"

namespace starhorizon::deck {

/// A scenario is a few kilobytes: one of more than this many bytes is no scenario, and is refused
/// before it is parsed (read_scenario_file reads no more of a file than this and a byte).
inline constexpr std::size_t max_scenario_bytes = 10000000;
/// The deepest arrays and objects of a scenario may nest (a batch's sightings are 5 deep): a
/// deeper one is refused as it is parsed, naming its line and column.
inline constexpr std::size_t max_scenario_nesting = 32;

/// One planned sighting.
struct PlannedSighting {
    double clock_s = 0.0;  ///< on the scenario's time base (GMT from time zero, or GET)
    std::string star;      ///< a code or name; "AUTO": the simulator picks one
    geometry::Horizon horizon = geometry::Horizon::near;
    double weight = 1.0;  ///< K
};

/// One batch of a scenario.
struct ScenarioBatch {
    Batch batch;  ///< name, body, ellipsoid, a priori, SC, iterations, methods, limits (no marks)
    double true_h_km = 0.0;
    double true_bias_mrad = 0.0;
    double noise_mrad = 0.0;          ///< 1-sigma Gaussian noise on each trunnion reading
    bool machine_marks = false;       ///< write MARK cards (raw CDU counts) instead of OBS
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
    bool vector = false;           ///< the CSM vector ~ N(nominal, the deck's vector covariance)
};

/// A whole scenario: the deck-level cards (title, date, liftoff, times, BRCS, vector, REFSMMAT,
/// optics, user stars) and the batches: the deck it describes, but for the marks the simulator
/// makes, and the simulation's own keys.
struct Scenario {
    std::string source;
    Deck deck;                           ///< deck-level fields only; batches are made by the simulator
    std::vector<ScenarioBatch> batches;  ///< each with its Batch (no marks) and planned sightings
    ScenarioDispersions dispersions;     ///< used by monte_carlo only
    /// The true vector's offset from the deck's (km, km/s): the marks are made along vector +
    /// offset (a deck whose SOLVE VECTOR batch has something to correct); none: along the vector.
    std::optional<Eigen::Matrix<double, 6, 1>> true_vector_offset;
};

/// Reads a scenario (JSON, docs/scenario-format.md). Strict, as the deck reader: JSON without a
/// byte-order mark or a key given twice, at most max_scenario_bytes and max_scenario_nesting deep;
/// every value checked with the deck's own checks (deck/values.hpp), and the deck the scenario
/// describes (its marks at the planned sightings) with the deck reader's own checks of meaning,
/// so that a mistake gets the deck's words; every time within the bundled ephemeris. Every
/// problem is collected, and one Error(bad_input) lists them, each naming the scenario and the
/// JSON key path of what is wrong ("apollo8.json: batches[1].apriori.previous: ...").
/// @param[in] json_text  the scenario's bytes
/// @param[in] source  name for messages (the file name)
/// @param[in] catalog  the star catalog sightings' stars are looked up in (with the scenario's own)
/// @param[in] folder  folder a relative "trajectory" path is resolved against ("" = as given)
/// @throws Error(bad_input); Error(io) when the bundled ephemeris cannot be read.
Scenario read_scenario(const std::string& json_text, const std::string& source,
                       const astro::StarCatalog& catalog, const std::string& folder = "");
/// Reads a scenario file (no more of it than max_scenario_bytes and a byte); its name without
/// the folder is the source. @throws Error(io) when it cannot be read; otherwise as read_scenario.
Scenario read_scenario_file(const std::string& path, const astro::StarCatalog& catalog);

}  // namespace starhorizon::deck
