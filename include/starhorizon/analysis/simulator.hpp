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
/// @see share/doc/starhorizon/scenario-format.md

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/processing/batch_problem.hpp"

namespace starhorizon::analysis {

/// What the sextant reads of a mark whose truth is (h, bT), the CSM where `truth` has it:
/// the true angle (method 1's horizon point on the true horizon), the reading (the true angle
/// plus the noise, or for machine marks the trunnion CDU's count of it), and the sextant's
/// landmark line on the true horizon (body-fixed, geometric: unit(Rs - Rv)).
struct SimulatedReading {
    geometry::ComputedObservation truth;  ///< at (h, bT) (m_rad includes bT)
    double trunnion_rad = 0.0;            ///< the reading (rad)
    long trunnion_counts = 0;             ///< its trunnion CDU count (machine marks)
    Eigen::Vector3d u_landmark = Eigen::Vector3d::Zero();
};

/// A mark's reading: `noise_rad()` is called once, after the truth is computed (so that a mark
/// the truth cannot see draws no noise).
/// @throws Error as geometry::computed_observation_method1 (a star occulted, ...).
template <typename Noise>
SimulatedReading simulated_reading(const geometry::Ellipsoid& reference, double h_km, double bias_mrad,
                                   const geometry::Sighting& truth, Noise&& noise_rad, bool machine_marks) {
    SimulatedReading r;
    r.truth = geometry::computed_observation_method1(reference, h_km, bias_mrad * 1e-3, truth);
    r.trunnion_rad = r.truth.m_rad + noise_rad();
    if (machine_marks) {
        r.trunnion_counts = geometry::cdu::trunnion_counts(r.trunnion_rad);
        r.trunnion_rad = geometry::cdu::trunnion_rad(r.trunnion_counts);
    }
    r.u_landmark = (r.truth.r_horizon_km - truth.r_vehicle_km).normalized();
    return r;
}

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
    /// With the scenario's true_vector_offset: the vector the marks were made along (the deck
    /// carries the scenario's).
    std::optional<astro::CsmVector> true_vector;
};

/// Simulates a scenario with a seed (the same seed gives the same deck on every machine).
/// @throws Error(bad_input) for a planned sighting that cannot be made (star occulted, below the
///     horizon, trunnion outside [0, 90) deg, no AUTO star in the window), naming it.
Simulation simulate(const deck::Scenario& scenario, std::uint64_t seed, const astro::StarCatalog& catalog,
                    const processing::ProcessOptions& options = {});

/// The simulated deck's card images (deck::write_deck), each truth mark stamped with the card it
/// is written on (SimulatedMark::card), as `starhorizon simulate` writes the deck and its truth.
std::string write_simulated_deck(Simulation& sim);

}  // namespace starhorizon::analysis
