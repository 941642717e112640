#pragma once
/// @file plan.hpp
/// Beyond the 1970 processor: which marks to take. The covariance a planned set of marks would
/// give before any is made, and each mark's share of the information.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/processing/batch_problem.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::analysis {

/// One planned mark's contribution.
struct PlannedMark {
    int card = 0;
    double tt_s = 0.0;
    std::string star;       ///< DSKY code, or the user star's name
    std::string star_name;  ///< the star's name
    geometry::Horizon horizon = geometry::Horizon::near;
    double range_km = 0.0;
    double dm_dh_mrad_per_km = 0.0;  ///< 0 when h is not solved for
    double weight = 0.0;             ///< K / SC^2
    /// The drop in det P when the mark is added last, as a fraction of det P without it:
    /// 1 - det P / det P_(-j) = w_j a_j' P a_j (the mark's leverage).
    double information_fraction = 0.0;
    std::string rejection;  ///< why the geometry cannot use the mark ("" if it can)
};

struct PlannedSolution {
    std::string batch;
    processing::Method method = processing::Method::trunnion;
    /// The a priori (h, bT) in the card's terms; none when the batch could not be processed.
    std::optional<processing::Apriori> apriori;
    /// x0 and B0 over the full state (held parameters included), and what is solved.
    std::optional<processing::State> apriori_state;
    /// x0 with the a posteriori covariance P; none with a failure.
    std::optional<processing::State> planned;
    std::optional<std::string> failure;  ///< e.g. a singular normal matrix
    /// Whether the planned marks would determine what is solved (processing::observability, on
    /// the planned covariance and the marks' information); none with a failure.
    std::optional<processing::ObservabilityCheck> observability;
    /// When they would not: which parameter and how to proceed (the verdict's words).
    std::vector<std::string> undetermined;
    std::vector<PlannedMark> marks;
};

struct PlanResult {
    std::string source;
    std::vector<PlannedSolution> solutions;
};

/// The a posteriori covariance a deck's marks would give, with no measurement: partials at the a
/// priori x0, P = (sum A' w A + B0^-1)^-1, and each mark's information. The measured angles are
/// not read. APRIORI PREVIOUS batches take the previous batch's planned P. A batch with a SOLVE
/// card plans its solved parameters (the navigation model's partials, dm/dX0 through Phi).
PlanResult plan_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                     const processing::ProcessOptions& options = {});

/// The plan of a scenario: its noise-free deck, planned.
PlanResult plan_scenario(const deck::Scenario& scenario, const astro::StarCatalog& catalog,
                         const processing::ProcessOptions& options = {});

}  // namespace starhorizon::analysis
