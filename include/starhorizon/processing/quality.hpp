#pragma once
/// @file quality.hpp
/// The verdict on a solution (docs/model.md, "Verdicts"): the checks a careful analyst makes
/// before trusting an estimate, so that the word CONVERGED, `ok: true` and exit status 0 are
/// never given to an answer that fails one of them.
///
/// - **Residual scale**: S, the cost minimised, is chi-square with N + n0 - 2 degrees of freedom
///   when the marks' noise is SC / sqrt(K) (N marks used, n0 a priori components with a sigma,
///   2 parameters). The check fails when P(chi-square > S) < p_min: residuals far above SC.
/// - **Leave-one-out**: every mark used against the fit of the others (leave_one_out_residuals,
///   estimator.hpp). The largest |t_j| of N marks fails above the two-sided Bonferroni limit
///   z(1 - p_min / (2 N)): a blunder the fit absorbed (3.9 sigma for 6 marks, 4.1 for 30).
/// - **Bounds**: h within the body's range of sighted horizons, |bT| within what a working
///   sextant can have, and every mark's CSM range within cislunar space.
/// - **Convergence**: the last correction below the estimator's tolerance.
/// - **Observability**: the marks determine every solved parameter. Each one's share of its
///   information from marks, 1 - P_ii / P0_ii (P0 the covariance without marks, which APRIORI
///   PREVIOUS carries, so the earlier batches' marks count), must be at least 10 %; no two solved
///   parameters may be correlated beyond 0.99; and at least as many marks as parameters must
///   carry weight (leverage w_j A_j P A_j' of 1e-9 or more: a mark of K = 1e-300 is no mark). A
///   solution that fails it is UNDETERMINED: the answer is the a priori, not the marks'.
///
/// A solution that fails a check is *suspect*: it is printed, with the reasons, and the CLI exits
/// with status 5. An estimate that stopped (no marks used, too few marks, a singular normal
/// matrix, a non-finite value) is not a solution at all.
/// @see share/doc/starhorizon/model.md "Verdicts"

#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/processing/solution.hpp"

namespace starhorizon::processing {

/// The limits of the checks, with their reasons (docs/model.md, "Verdicts").
struct QualityLimits {
    /// Level of the residual-scale and leave-one-out tests: a check fails when its p-value is
    /// below this (1 in 1000 good batches is flagged).
    double p_min = 1e-3;
    /// Earth: the sighted horizon is the top of the visible atmosphere, 18-40 km in Apollo
    /// practice; below the ellipsoid or above the Karman line (100 km) is no horizon.
    double earth_h_min_km = 0.0, earth_h_max_km = 100.0;
    /// Moon: no atmosphere, the limb is the terrain, within about 11 km of the 1738.09 km sphere.
    double moon_h_min_km = -20.0, moon_h_max_km = 20.0;
    /// The trunnion bias of a working sextant is of order 0.01-0.1 mrad; 1 mrad (21 CDU counts,
    /// 3.4 arcmin) would be a broken instrument or a wrong model.
    double max_abs_bias_mrad = 1.0;
    /// Cislunar space: the Earth's Hill sphere, 1.5 million km; a CSM farther from the horizon
    /// body is a keying error (a POSITION in km read as e.r. is 6378 times too far).
    double max_range_km = 1.5e6;
    /// Observability: the least share of a solved parameter's information the marks must give
    /// (under it the answer is the a priori's: 10 % leaves a sigma within 5 % of the a priori's).
    double min_mark_share = 0.1;
    /// Observability: two solved parameters correlated beyond this are not separated by the marks
    /// (rho 0.99 leaves a combination of the two with a sigma 7 times smaller than either's).
    double max_correlation = 0.99;
    /// Observability: a mark carries weight when its leverage w A P A' is at least this (a mark
    /// that brings a billionth of the information is no mark; a batch of a million marks still
    /// brings 2e-6 a mark).
    double min_mark_leverage = 1e-9;
    /// Method 2: the sextant's star line sees 1.8 deg across (the Apollo SXT's field of view, 28
    /// power); a star more than half of it out of the measurement plane (|SFOV| > 0.9 deg) was
    /// not in the field, so not the star marked.
    double max_abs_sfov_deg = 0.9;
};

/// The residual-scale (chi-square) check, both tails: an S far above its degrees of freedom is
/// residuals far above SC / sqrt(K); far below, sigmas overstated (SC keyed in CDU counts).
struct ResidualScaleCheck {
    bool tested = false;   ///< false with no degrees of freedom
    double cost = 0.0;     ///< S at the solution
    int dof = 0;           ///< N + n0 - n (N the marks that carry weight, n the parameters solved)
    double p = 1.0;        ///< P(chi-square_dof > S), the upper tail
    double p_lower = 1.0;  ///< P(chi-square_dof < S), the lower tail
    bool passed = true;
    [[nodiscard]] bool too_large() const { return tested && p < p_lower; }
};

/// The observability check: the marks determine what is solved (docs/model.md §9).
struct ObservabilityCheck {
    /// A solved parameter's share of its information from marks, 1 - P_ii / P0_ii (1 when the a
    /// priori gives it none).
    struct Share {
        int index = 0;  ///< in the full state (solution.hpp)
        double share = 0.0;
    };
    bool tested = false;        ///< false for no solution, or no covariance before marks
    std::vector<Share> shares;  ///< one a solved parameter, state order
    double min_share = 0.0;     ///< the limit
    int weakest = -1;           ///< the solved parameter (state index) with the smallest share
    /// The pair of solved parameters with the largest |correlation| (state indices), and it.
    int correlated_a = -1, correlated_b = -1;
    double correlation = 0.0;
    double max_correlation = 0.0;  ///< the limit
    double min_leverage = 0.0;     ///< the limit of a mark that carries weight
    int marks_with_weight = 0;     ///< marks used whose leverage is at least the limit
    int marks_used = 0;
    double marks_information = 0.0;  ///< the sum of the marks' leverages
    bool share_passed = true, correlation_passed = true, marks_passed = true;
    [[nodiscard]] bool passed() const { return share_passed && correlation_passed && marks_passed; }
};

/// Method 2's field-of-view check: every mark's star within the sextant's field.
struct FieldOfViewCheck {
    bool tested = false;     ///< method 2 with SFOV known for a mark
    int worst_mark = -1;     ///< the mark (index) with the largest |SFOV|
    double worst_deg = 0.0;  ///< its |SFOV|
    int outside = 0;         ///< marks used with |SFOV| above the limit
    double max_abs_sfov_deg = 0.0;
    bool passed = true;
};

/// The leave-one-out check.
struct LeaveOneOutCheck {
    bool tested = false;     ///< false when no mark could be checked against the others
    int mark = -1;           ///< the mark (index) with the largest |t|
    double largest_t = 0.0;  ///< |t| of that mark (sigma)
    double limit = 0.0;      ///< z(1 - p_min / (2 N)) (sigma)
    bool passed = true;
};

/// The bounds check.
struct BoundsCheck {
    double h_min_km = 0.0, h_max_km = 0.0;
    bool h_passed = true;
    double max_abs_bias_mrad = 0.0;
    bool bias_passed = true;
    double max_range_km = 0.0;  ///< the limit
    int farthest_mark = -1;     ///< the mark (index) whose CSM is farthest from the body
    double farthest_km = 0.0;
    bool range_passed = true;
    [[nodiscard]] bool passed() const { return h_passed && bias_passed && range_passed; }
};

/// The verdict on one solution.
struct Verdict {
    bool suspect = false;
    /// One sentence a failed check (also the JSON's suspect_reasons).
    std::vector<std::string> reasons;
    /// The observability check failed: the marks do not determine a solved parameter (suspect
    /// too; the status UNDETERMINED when no other check failed).
    bool undetermined = false;
    /// A check other than observability failed (the status SUSPECT; an input hint alone is no
    /// failed check, so it leaves an UNDETERMINED solution UNDETERMINED).
    bool other_failure = false;
    ResidualScaleCheck residual_scale;
    LeaveOneOutCheck leave_one_out;
    BoundsCheck bounds;
    ObservabilityCheck observability;
    FieldOfViewCheck field_of_view;
};

/// What the checks need to know about the batch besides the estimate.
struct QualityContext {
    astro::Body body = astro::Body::earth;  ///< the horizon body
    std::vector<int> cards;                 ///< each mark's card, for the reasons (0: "mark j")
    std::vector<double> ranges_km;          ///< each mark's CSM distance from the body's centre
    /// Each mark's SFOV (deg; none where the mark has no sextant lines of sight): method 2's
    /// field-of-view check.
    std::vector<std::optional<double>> sfov_deg;
    /// Each mark's horizon, for the words of an observability failure (empty: unknown).
    std::vector<geometry::Horizon> horizons;
    /// Inputs that look mistaken (input_hints): each is a reason of every solution, a failed
    /// check of the input (a VECSIGMA velocity of 3 km/s meant as m/s).
    std::vector<std::string> input_hints;
};

/// The hints a deck's vector gives when its numbers look keyed in the wrong unit: a position
/// sigma above 1,000 km or a velocity sigma above 1 km/s (VECSIGMA/VECCOV are km and km/s; no
/// CSM vector is that uncertain), and the deck's own VELOCITY with a hyperbolic excess speed
/// above 4 km/s from the Earth or 1.8 km/s from the Moon, or under 5 % of the circular speed
/// where it is (e.r./hour keyed as km/s is 1.77 times too fast, as e.r./s 3600 times too slow).
/// `covariance_source` names the card.
std::vector<std::string> vector_hints(const astro::CsmVector& vector, bool velocity_keyed,
                                      const std::optional<astro::Matrix6>& covariance,
                                      const std::string& covariance_source);

/// The observability of a state over its solved parameters (ObservabilityCheck): P its
/// covariance, P0 its covariance without marks, and the marks' leverages (empty: not counted).
ObservabilityCheck observability(const State& state, const std::vector<double>& leverages,
                                 const QualityLimits& limits = {});

/// The words of a failed observability check: which parameter the marks do not determine, and how
/// to proceed (solve without it, add far or near marks, tighten its a priori). Empty when it passed.
std::vector<std::string> observability_reasons(const ObservabilityCheck& check, const State& state,
                                               const std::vector<geometry::Horizon>& horizons = {});

/// The verdict on an estimate. An estimate that failed (Solution::failure) gets an empty
/// verdict: it is no solution, and its status says why.
Verdict assess(const Solution& solution, const QualityContext& context, const QualityLimits& limits = {});

/// The convergence tolerances of a solution's solved parameters, as its messages say them
/// ("1e-6 km, 1e-6 mrad, 1 mm, 1 um/s"), and a number as they write it (1e-06 as "1e-6").
std::string convergence_tolerances(const Solution& solution);
std::string short_number(double v);

/// The status of a solution, as the report's SUMMARY prints it.
enum class SolutionStatus {
    converged,      ///< solved, converged, every check passed
    not_converged,  ///< solved, but the last correction is above tolerance (suspect)
    undetermined,   ///< solved and converged, but the marks do not determine a parameter (suspect)
    suspect,        ///< solved and converged, but a check failed
    no_marks_used,  ///< no solution: no mark in the sums
    too_few_marks,  ///< no solution: fewer marks than parameters
    stopped,        ///< no solution: a singular normal matrix or a non-finite value
};

SolutionStatus solution_status(const Solution& solution, const Verdict& verdict);

/// "CONVERGED", "NOT CONVERGED", "UNDETERMINED", "SUSPECT", "NO MARKS USED", "TOO FEW MARKS", "STOPPED".
const char* to_string(SolutionStatus status);

}  // namespace starhorizon::processing
