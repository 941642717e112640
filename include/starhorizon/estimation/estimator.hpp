#pragma once
/// @file estimator.hpp
/// The iterative Bayes (weighted least squares with a priori) estimate of x = [h, bT] over a
/// batch of marks (docs/model.md §6; 69-FM-326 eq. 1):
///
///     dx_i = (sum_j A_j' w_j A_j + B0^-1)^-1 [ sum_j A_j' w_j dm_j - B0^-1 (x_{i-1} - x0) ]
///     x_i  = x_{i-1} + dx_i,     P_i = (sum_j A_j' w_j A_j + B0^-1)^-1
///
/// with A_j = [dm_j/dh, dm_j/dbT = 1] and dm_j = Tr_j - m_j evaluated at x_{i-1}, w_j = K_j/SC^2.
/// Units: h km, bT mrad, residuals mrad, dm/dh mrad/km, w 1/mrad^2; S dimensionless.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/error.hpp"
#include "starhorizon/geometry/ellipsoid.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/geometry/observation.hpp"

namespace starhorizon {

/// The parameters the estimator solves for, x = [h, bT].
inline constexpr int parameter_count = 2;

/// Estimation method: 1 = trunnion only (the horizon point from the limb conditions), 2 =
/// sextant line of sight (the horizon point in the plane of Rv and the landmark line U').
enum class Method { trunnion = 1, line_of_sight = 2 };

/// One mark as the estimator sees it: body-fixed geometry at its time and the measurement.
struct MarkInput {
    geometry::Sighting sighting;  ///< Rv, V, apparent star U, near/far (body-fixed)
    /// Method 2's landmark line of sight U' (body-fixed, unit); required by method 2.
    std::optional<Eigen::Vector3d> u_landmark;
    /// Measurement-plane normal un = unit(S x L) (body-fixed), for SFOV and NROT.
    std::optional<Eigen::Vector3d> u_plane_normal;
    double measured_rad = 0.0;  ///< Tr, the measured trunnion angle (rad)
    double weight_k = 1.0;      ///< K_j >= 0; K = 0: carried and printed, not used
};

/// A priori estimate and its covariance (69-FM-326 sec. 6).
struct Apriori {
    double h_km = 0.0;
    double bias_mrad = 0.0;
    double sigma_h_km = 0.0;       ///< 0: no a priori information on h
    double sigma_bias_mrad = 0.0;  ///< 0: no a priori information on bT
    double rho = 0.0;              ///< |rho| < 1; must be 0 when a sigma is 0
};

/// Residual editing (off by default: the 1970 processor edits nothing). Each pass estimates with
/// the marks kept, then edits every mark (kept or not) whose K dm at the solution lies more than
/// k scales from the centre: pass 1 with a robust centre and scale (the median and 1.4826 times
/// the median absolute deviation of K dm over the marks used), later passes with docs/model.md §8's mu and
/// sigma of the marks kept. It stops when a pass edits the same marks as the one before, and
/// edits nothing when the scale is under 1 % of SC (residuals far below the sextant's noise).
///
/// A small batch can absorb a blunder: the fit moves h and bT until the blunder's residual is
/// shared among all the marks, and no mark stands out from the others' scatter. So the passes
/// end with leave-one-out passes against the sextant's own sigma: each edits the one mark whose
/// leave-one-out residual (leave_one_out_residuals) exceeds k sigma the most, and estimates
/// again, until none does, fewer than parameter_count + 1 marks would be left, or a tenth of the
/// marks (at least one) has been edited this way.
struct EditingRule {
    bool enabled = false;
    double k = 4.0;       ///< threshold in scales, > 0
    int max_passes = 10;  ///< passes of each kind at most (each a full estimate)
    /// Leave-one-out edits at most: this fraction of the marks used, at least one mark; 0: no
    /// leave-one-out passes.
    double max_leave_one_out_fraction = 0.1;
};

struct EstimatorSettings {
    Method method = Method::trunnion;
    int iterations = 5;                 ///< estimator iterations, >= 1
    double trunnion_sigma_mrad = 0.05;  ///< SC > 0
    /// "Converged" when the last correction is below both of these.
    double tolerance_h_km = 1e-6;
    double tolerance_bias_mrad = 1e-6;
    EditingRule editing;
    /// Evaluate the residuals at the last iterate (the final table and its statistics). A Monte
    /// Carlo that needs only x and P turns it off (one model evaluation in n + 1 saved); editing
    /// needs it and keeps it on.
    bool evaluate_final_residuals = true;
    geometry::NewtonSettings newton;
};

/// A state and its covariance, with the figures the report prints.
struct Solution {
    double h_km = 0.0;
    double bias_mrad = 0.0;
    /// Covariance of (h, bT): [[km^2, km mrad], [km mrad, mrad^2]]. For the a priori block it is
    /// B0 (zero where a sigma is zero, i.e. no information).
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
    double sigma_h_km = 0.0;
    double sigma_bias_mrad = 0.0;
    double rho = 0.0;
};

/// One mark's residual and partials at an iterate.
struct ObservationResult {
    bool used = false;          ///< in the sums: K != 0, the model evaluated, and not edited
    std::string rejection;      ///< why the model could not be evaluated here ("" if it could)
    std::string edit;           ///< why residual editing left the mark out ("" if it did not)
    double computed_mrad = 0.0; ///< m_j
    double residual_mrad = 0.0; ///< dm_j = Tr_j - m_j
    double dm_dh_mrad_per_km = 0.0;
    double effective_height_km = 0.0;  ///< H_j = h + dm_j / (dm_j/dh)
    double weight = 0.0;        ///< W_j = K_j / SC^2 (1/mrad^2); 0 for an edited mark
    Eigen::Vector3d r_horizon_km = Eigen::Vector3d::Zero();  ///< Rs (body-fixed)
    std::optional<double> sfov_deg;  ///< method 2: star field-of-view error
    std::optional<double> nrot_deg;  ///< method 2: normal rotation error
    [[nodiscard]] bool evaluated() const { return rejection.empty(); }
    [[nodiscard]] bool edited() const { return !edit.empty(); }
};

/// Residual statistics of an iterate (docs/model.md §8): with N the marks used,
///     mu = (1/N) sum K dm,  sigma = sqrt((sum (K dm)^2 - N mu^2) / (N - 1)),
///     S = sum w dm^2 + (x - x0)' B0^-1 (x - x0).
struct ResidualStatistics {
    int used = 0;                     ///< N
    std::optional<double> mu_mrad;    ///< none when N = 0
    std::optional<double> sigma_mrad; ///< none when N < 2
    double cost = 0.0;                ///< S (dimensionless)
};

/// One block of the report: iteration 0 is the a priori (x0, B0, prefit residuals at x0);
/// iteration i >= 1 is x_i, P_i and the residuals at x_i.
struct IterationRecord {
    int iteration = 0;
    Solution solution;
    Eigen::Vector2d correction = Eigen::Vector2d::Zero();  ///< dx_i (km, mrad); 0 for iteration 0
    ResidualStatistics statistics;
    /// In mark order: kept for the a priori block (iteration 0) and the last iteration only (the
    /// others are empty: the report prints no other residual table).
    std::vector<ObservationResult> observations;
};

/// The consider covariance of (h, bT) for an uncertain CSM vector (the estimator itself takes
/// the trajectory as known). With C_j = dm_j/dX0 (X0 the vector at its epoch, BRCS, km and
/// km/s), A_j and w_j at the final solution and P = (sum A' w A + B0^-1)^-1:
///     S = P sum_j A_j' w_j C_j        (2 x 6: the solution's sensitivity to X0)
///     P_consider = P + S P_X S'
struct ConsiderAnalysis {
    Solution noise_only;     ///< P: the sightings' noise only
    Solution with_vector;    ///< P + S P_X S'
    Eigen::Matrix<double, 2, 6> sensitivity = Eigen::Matrix<double, 2, 6>::Zero();  ///< S: km/km, km/(km/s); mrad/...
    Eigen::Matrix<double, 6, 6> vector_covariance = Eigen::Matrix<double, 6, 6>::Zero();  ///< P_X
};

/// The consider covariance of an estimate. @param[in] dm_dx0  C_j for every mark (mrad per km
/// and per km/s), in mark order; @param[in] vector_covariance  P_X (km^2, km^2/s, km^2/s^2).
ConsiderAnalysis consider_covariance(const struct EstimateResult& estimate,
                                     const std::vector<Eigen::Matrix<double, 1, 6>>& dm_dx0,
                                     const Eigen::Matrix<double, 6, 6>& vector_covariance);

/// The test a pass of residual editing makes.
enum class EditTest {
    robust,         ///< pass 1: |K dm - median| > k 1.4826 MAD
    mu_sigma,       ///< later passes: |K dm - mu| > k sigma
    leave_one_out,  ///< the last passes: leave-one-out residual > k sigma (SC-based), one mark a pass
};

/// One pass of residual editing.
struct EditPass {
    int pass = 0;             ///< 1, 2, ...
    EditTest test = EditTest::robust;
    bool robust = false;      ///< test == robust (pass 1: median and MAD)
    double centre_mrad = 0.0; ///< of K dm (0 for a leave-one-out pass)
    double scale_mrad = 0.0;  ///< the scale the threshold k multiplies (leave-one-out: the mark's)
    double largest_t = 0.0;   ///< leave-one-out: the largest |t| of the marks used (sigma)
    std::vector<int> edited;  ///< indices (into the marks) edited by this pass
};

/// Why an estimate stopped without a solution.
enum class FailureKind {
    none,
    singular,       ///< the normal matrix is (numerically) singular
    no_marks_used,  ///< no mark is in the sums (all rejected, K = 0 or edited)
    too_few_marks,  ///< fewer marks used than parameters solved for
    non_finite,     ///< a correction, covariance or cost that is not finite
};

/// The estimator's result for one method over one batch.
struct EstimateResult {
    Method method = Method::trunnion;
    Apriori apriori;
    std::vector<IterationRecord> iterations;  ///< [0] a priori, then one a completed iteration
    bool converged = false;                   ///< the last correction was below tolerance
    /// Set when the estimate could not go on (e.g. a singular normal matrix: "h and bT not
    /// separable from these sightings: give a priori sigmas"); the iterations done are kept.
    std::optional<std::string> failure;
    FailureKind failure_kind = FailureKind::none;
    /// Residual editing, when enabled: the passes made; the iterations above are the last
    /// pass's, with the edited marks carried (weight 0, not in N).
    std::vector<EditPass> editing;
    /// With a CSM vector covariance (VECSIGMA/VECCOV): the consider covariance at the solution.
    std::optional<ConsiderAnalysis> consider;
    [[nodiscard]] const IterationRecord& final_iteration() const { return iterations.back(); }
    [[nodiscard]] bool ok() const { return !failure.has_value(); }
};

/// Runs the iterative Bayes estimate over a batch.
class BatchEstimator {
public:
    /// @param[in] reference  the horizon body's reference ellipsoid (a0, b0, c0)
    /// @param[in] marks  the batch's marks, body-fixed geometry
    /// @param[in] settings  method, iterations, SC, tolerances
    /// @throws Error(invalid_argument) for SC <= 0, iterations < 1, a negative or non-finite K,
    ///     or method 2 with a mark lacking its landmark line of sight.
    BatchEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                   const EstimatorSettings& settings);

    /// The estimate from an a priori. Observations the geometry rejects at an iterate (e.g. a
    /// star occulted, a vehicle below the horizon, a non-converging horizon point) are reported
    /// in that iterate's ObservationResult and left out of its sums; a singular normal matrix
    /// ends the estimate with `failure` set.
    /// @throws Error(invalid_argument) for an invalid a priori (negative sigma, |rho| >= 1,
    ///     rho != 0 with a zero sigma, non-finite values).
    [[nodiscard]] EstimateResult run(const Apriori& apriori) const;

    /// The residuals and partials at a state (h, bT) without estimating (e.g. for plans).
    [[nodiscard]] std::vector<ObservationResult> evaluate(double h_km, double bias_mrad) const;

    [[nodiscard]] const std::vector<MarkInput>& marks() const { return marks_; }
    [[nodiscard]] const EstimatorSettings& settings() const { return settings_; }

private:
    // One estimate with the marks whose edit reason is non-empty left out (weight 0).
    [[nodiscard]] EstimateResult run_once(const Apriori& apriori, const std::vector<std::string>& edits) const;
    [[nodiscard]] std::vector<ObservationResult> evaluate(double h_km, double bias_mrad,
                                                          const std::vector<std::string>& edits) const;
    // The leave-one-out passes of residual editing (EditingRule), after the scatter passes.
    [[nodiscard]] EstimateResult edit_left_out_blunders(const Apriori& apriori, EstimateResult result,
                                                        std::vector<std::string>& edits,
                                                        std::vector<EditPass>& passes) const;
    geometry::Ellipsoid reference_;
    std::vector<MarkInput> marks_;
    EstimatorSettings settings_;
};

/// The information matrix of an iterate, B0^-1 + sum_j A_j' w_j A_j over the marks it used, with
/// the partials at that iterate (1/km^2, 1/(km mrad), 1/mrad^2).
Eigen::Matrix2d information_at(const IterationRecord& record, const Apriori& apriori);

/// Leave-one-out residuals of an iterate in units of their own sigma, for every mark it used
/// (none for the others, and for a mark of leverage 1, which no other mark checks):
///     t_j = dm_j sqrt(w_j) / sqrt(1 - g_j),   g_j = w_j A_j P A_j' (the mark's leverage),
/// P = information_at(record)^-1. For a linear model t_j is the residual of mark j against the
/// fit of the other marks, divided by that residual's sigma (the mark's SC / sqrt(K) and the
/// other marks' covariance): N(0, 1) when the marks' noise is SC / sqrt(K), whatever the batch
/// size, and t_j^2 is the drop in S when mark j is left out (docs/model.md, "Verdicts").
std::vector<std::optional<double>> leave_one_out_residuals(const IterationRecord& record, const Apriori& apriori);

/// B0 from the a priori sigmas and correlation, and its inverse with "0 sigma = no information"
/// (zero rows and columns), as the estimator uses it (km, mrad).
Eigen::Matrix2d apriori_covariance(const Apriori& apriori);
Eigen::Matrix2d apriori_information(const Apriori& apriori);

}  // namespace starhorizon
