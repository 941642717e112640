#pragma once
/// @file bayes_estimator.hpp
/// The iterative Bayes estimate (Gauss-Newton, weighted least squares with an a priori anchored
/// at x0) of the state of any measurement model (measurement_model.hpp; docs/model.md §6):
///
///     dx_i = (sum_j A_j' w_j A_j + B0^-1)^-1 [ sum_j A_j' w_j dm_j - B0^-1 (x_{i-1} - x0) ]
///     x_i  = x_{i-1} + dx_i,     P_i = (sum_j A_j' w_j A_j + B0^-1)^-1
///
/// with A_j the partials and dm_j = measured - computed of measurement j at x_{i-1}, and
/// w_j = K_j / sigma^2. The estimator owns the normal equations (and exposes them, so that a plan
/// or a consider analysis uses the same), the singularity test, the residual statistics, the
/// residual editing and the covariance; the model only evaluates. The star-horizon processor is
/// one user (processing/estimate.hpp); examples/line_fit.cpp another.
/// @see share/doc/starhorizon/model.md §6

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "starhorizon/error.hpp"
#include "starhorizon/estimation/measurement_model.hpp"

namespace starhorizon::estimation {

/// The a priori: x0 and its covariance B0. A zero variance means no a priori information on
/// that component (its row and column of B0 must then be zero, and B0^-1 has zeros there).
template <int N>
struct Prior {
    Vector<N> x0;
    Matrix<N> covariance;   ///< B0
    Matrix<N> information;  ///< B0^-1 on the components with information, 0 elsewhere

    /// @throws Error(invalid_argument) for a non-finite or asymmetric B0, a negative variance, a
    ///     covariance with a component without information, or a B0 not positive definite on
    ///     the components with information.
    static Prior from_covariance(const Vector<N>& x0, const Matrix<N>& b0) {
        if (!(x0.allFinite() && b0.allFinite())) {
            throw Error(ErrorCode::non_finite_input, "a priori values must be finite");
        }
        const Eigen::Index n = x0.size();
        if (b0.rows() != n || b0.cols() != n || (b0 - b0.transpose()).cwiseAbs().maxCoeff() > 0.0) {
            throw Error(ErrorCode::invalid_argument,
                        "the a priori covariance must be square, of the state's size, and symmetric");
        }
        std::vector<Eigen::Index> known;
        for (Eigen::Index i = 0; i < n; ++i) {
            if (b0(i, i) < 0.0) throw Error(ErrorCode::invalid_argument, "a priori variances must be >= 0");
            if (b0(i, i) > 0.0) {
                known.push_back(i);
            } else {
                for (Eigen::Index k = 0; k < n; ++k) {
                    if (b0(i, k) != 0.0) {
                        throw Error(
                            ErrorCode::invalid_argument,
                            "a priori covariance: a component without information (variance 0) must have no "
                            "covariance with the others");
                    }
                }
            }
        }
        Prior p{x0, b0, Matrix<N>::Zero(n, n)};
        if (static_cast<Eigen::Index>(known.size()) == n) {
            p.information = b0.inverse();
        } else if (!known.empty()) {
            const auto m = static_cast<Eigen::Index>(known.size());
            Eigen::MatrixXd sub(m, m);
            for (Eigen::Index a = 0; a < m; ++a) {
                for (Eigen::Index b = 0; b < m; ++b) sub(a, b) = b0(known[a], known[b]);
            }
            const Eigen::MatrixXd inverse = sub.inverse();
            for (Eigen::Index a = 0; a < m; ++a) {
                for (Eigen::Index b = 0; b < m; ++b) p.information(known[a], known[b]) = inverse(a, b);
            }
        }
        if (!p.information.allFinite()) {
            throw Error(ErrorCode::invalid_argument,
                        "the a priori covariance is singular on the components it informs");
        }
        return p;
    }

    /// The number of components with a priori information.
    [[nodiscard]] int informed() const {
        int k = 0;
        for (Eigen::Index i = 0; i < covariance.rows(); ++i) k += covariance(i, i) > 0.0 ? 1 : 0;
        return k;
    }
};

/// Residual editing (off by default: the 1970 processor edits nothing). Each pass estimates with
/// the measurements kept, then edits every measurement (kept or not) whose K dm at the solution
/// lies more than k scales from the centre: pass 1 with a robust centre and scale (the median and
/// 1.4826 times the median absolute deviation of K dm over the measurements used), later passes
/// with mu and sigma of those kept. It stops when a pass edits the same measurements as the one
/// before, and edits nothing when the scale is under 1 % of sigma (residuals far below the noise).
///
/// A small batch can absorb a blunder: the fit moves until the blunder's residual is shared
/// among all the measurements, and none stands out from the others' scatter. So the passes end
/// with leave-one-out passes against the measurements' own sigma: each edits the one measurement
/// whose leave-one-out residual (leave_one_out_residuals) exceeds k sigma the most, and
/// estimates again, until none does, fewer than the parameters + 1 would be left, or a tenth of
/// the measurements (at least one) has been edited this way.
///
/// With considered parameters c (an uncertain CSM vector not solved for), a residual's predicted
/// scatter is more than the noise. The residual of measurement j at the fit moves with c as
/// G_j = C_j - A_j S (C_j = dm_j/dc, S = P sum A' w C the solution's sensitivity), so its
/// considered variance is V_j = G_j P_c G_j'. Each test then judges K dm_j against
/// sqrt(scale^2 + K_j^2 V_j), and the leave-one-out residual dm_j / (1 - g_j) against
/// sqrt(sigma^2 / (K_j (1 - g_j)) + V_j / (1 - g_j)^2) (docs/model.md §9): a dispersed vector
/// does not edit good marks.
struct EditingRule {
    bool enabled = false;
    double k = 4.0;       ///< threshold in scales, > 0
    int max_passes = 10;  ///< passes of each kind at most (each a full estimate)
    /// Leave-one-out edits at most: this fraction of the measurements used, at least one; 0: no
    /// leave-one-out passes.
    double max_leave_one_out_fraction = 0.1;
    /// C_j = dm_j/dc, one row a measurement (empty: nothing considered), and P_c.
    std::vector<Eigen::RowVectorXd> considered_partials;
    Eigen::MatrixXd considered_covariance;
    /// On or off, at k scales; the rest as the defaults above.
    static EditingRule with(bool enabled, double k) {
        EditingRule rule;
        rule.enabled = enabled;
        rule.k = k;
        return rule;
    }
};

/// The test a pass of residual editing makes.
enum class EditTest {
    robust,         ///< pass 1: |K dm - median| > k 1.4826 MAD
    mu_sigma,       ///< later passes: |K dm - mu| > k sigma
    leave_one_out,  ///< the last passes: leave-one-out residual > k sigma, one measurement a pass
};

/// One pass of residual editing.
struct EditPass {
    int pass = 0;  ///< 1, 2, ...
    EditTest test = EditTest::robust;
    bool robust = false;      ///< test == robust (pass 1: median and MAD)
    double centre = 0.0;      ///< of K dm (0 for a leave-one-out pass), the measurements' unit
    double scale = 0.0;       ///< the scale the threshold k multiplies (leave-one-out: the measurement's)
    double largest_t = 0.0;   ///< leave-one-out: the edited measurement's |t| (sigma)
    std::vector<int> edited;  ///< indices of the measurements edited by this pass
};

/// Why an estimate stopped without a solution.
enum class FailureKind {
    none,
    singular,       ///< the normal matrix is (numerically) singular
    no_marks_used,  ///< no measurement is in the sums (all rejected, K = 0 or edited)
    too_few_marks,  ///< fewer measurements used than parameters solved for
    non_finite,     ///< a correction, covariance or cost that is not finite
};

/// Where a running estimate is, for a progress line (EstimatorSettings::on_iteration).
struct IterationProgress {
    int fit = 1;         ///< the fit of the marks: 1, then one more each editing pass refits
    int iteration = 1;   ///< the iteration of this fit just done, 1..iterations
    int iterations = 1;  ///< the iterations of a fit (EstimatorSettings::iterations)
};

struct EstimatorSettings {
    int iterations = 5;  ///< >= 1
    /// sigma: the measurements' noise at K = 1 (the measurements' unit; the star-horizon SC), > 0.
    double sigma = 0.05;
    /// Converged when every component of the last correction is below its tolerance (one a
    /// parameter; empty: 1e-6 each).
    std::vector<double> tolerances;
    EditingRule editing;
    /// Evaluate the residuals at the last iterate (the final table and its statistics). A Monte
    /// Carlo that needs only x and P turns it off; editing needs it and keeps it on.
    bool evaluate_final_residuals = true;
    /// The smallest reciprocal condition number (smallest over largest eigenvalue) of the normal
    /// matrix that is not singular.
    double min_reciprocal_condition = 1e-12;
    /// Test the condition of, and invert, the normal matrix scaled to a unit diagonal,
    /// D N D with D = diag(N)^-1/2: for a state whose parameters' units differ by orders of
    /// magnitude (km and km/s), where the unscaled condition number measures the units.
    bool scale_normal = false;
    /// Called after each iteration, on the thread that runs the estimate (none: not called).
    std::function<void(const IterationProgress&)> on_iteration;
};

/// One measurement at an iterate.
template <int N>
struct Residual {
    bool used = false;      ///< in the sums: K != 0, the model evaluated, and not edited
    std::string rejection;  ///< why the model could not be evaluated here ("" if it could)
    std::string edit;       ///< why residual editing left the measurement out ("" if it did not)
    double computed = 0.0;  ///< the model's value
    double residual = 0.0;  ///< dm = measured - computed
    double weight = 0.0;    ///< w = K / sigma^2 (0 for an edited measurement)
    Row<N> partials;        ///< A: d computed / d x
    [[nodiscard]] bool evaluated() const { return rejection.empty(); }
    [[nodiscard]] bool edited() const { return !edit.empty(); }
};

/// Residual statistics of an iterate (docs/model.md §8): with N the measurements used,
///     mu = (1/N) sum K dm,  sigma = sqrt((sum (K dm)^2 - N mu^2) / (N - 1)),
///     S = sum w dm^2 + (x - x0)' B0^-1 (x - x0).
struct ResidualStatistics {
    int used = 0;                 ///< N
    std::optional<double> mu;     ///< none when N = 0 (measurement unit)
    std::optional<double> sigma;  ///< none when N < 2
    double cost = 0.0;            ///< S (dimensionless)
};

/// One iteration: iteration 0 is the a priori (x0, B0, the prefit residuals at x0); iteration
/// i >= 1 is x_i, P_i and the residuals at x_i.
template <int N>
struct Iteration {
    int iteration = 0;
    Vector<N> x;
    Matrix<N> covariance;  ///< P_i (B0 for iteration 0)
    Vector<N> correction;  ///< dx_i (0 for iteration 0)
    ResidualStatistics statistics;
    /// In measurement order: kept for iteration 0 and the last iteration only (the others are
    /// emptied: no report prints them).
    std::vector<Residual<N>> residuals;
};

/// The estimate.
template <int N>
struct Estimate {
    std::vector<Parameter> parameters;
    Prior<N> prior;
    std::vector<Iteration<N>> iterations;  ///< [0] the a priori, then one a completed iteration
    bool converged = false;                ///< the last correction was below tolerance
    /// Set when the estimate could not go on (the iterations done are kept).
    std::optional<std::string> failure;
    FailureKind failure_kind = FailureKind::none;
    /// Residual editing, when enabled: the passes made; the iterations above are the last pass's.
    std::vector<EditPass> editing;
    [[nodiscard]] const Iteration<N>& final_iteration() const { return iterations.back(); }
    [[nodiscard]] bool ok() const { return !failure.has_value(); }
};

/// The normal equations of an iterate: normal = B0^-1 + sum_j A_j' w_j A_j and
/// rhs = sum_j A_j' w_j dm_j - B0^-1 (x - x0), over the measurements used.
template <int N>
struct NormalEquations {
    Matrix<N> normal;
    Vector<N> rhs;
    int used = 0;
};

template <int N>
NormalEquations<N> normal_equations(const std::vector<Residual<N>>& residuals, const Prior<N>& prior,
                                    const Vector<N>& x) {
    NormalEquations<N> ne{prior.information, -prior.information * (x - prior.x0), 0};
    for (const Residual<N>& r : residuals) {
        if (!r.used) continue;
        const Vector<N> a = r.partials.transpose();
        ne.normal += r.weight * a * a.transpose();
        ne.rhs += r.weight * r.residual * a;
        ++ne.used;
    }
    return ne;
}

/// The inverse of a normal matrix, or none when it is singular: its reciprocal condition number
/// (smallest over largest eigenvalue) below `min_reciprocal_condition`, or not finite.
template <int N>
std::optional<Matrix<N>> invert_normal(const Matrix<N>& normal, double min_reciprocal_condition,
                                       double* reciprocal_condition = nullptr, bool scaled = false) {
    if (scaled) {
        // N^-1 = D (D N D)^-1 D, D = diag(N)^-1/2.
        const Vector<N> diagonal = normal.diagonal();
        if (!(diagonal.array() > 0.0).all()) {
            if (reciprocal_condition != nullptr) *reciprocal_condition = 0.0;
            return std::nullopt;
        }
        const Vector<N> d = diagonal.cwiseSqrt().cwiseInverse();
        const Matrix<N> unit = d.asDiagonal() * normal * d.asDiagonal();
        const std::optional<Matrix<N>> inverse =
            invert_normal<N>(unit, min_reciprocal_condition, reciprocal_condition);
        if (!inverse) return std::nullopt;
        return Matrix<N>(d.asDiagonal() * *inverse * d.asDiagonal());
    }
    const Eigen::SelfAdjointEigenSolver<Matrix<N>> eigen(normal, Eigen::EigenvaluesOnly);
    const double lo = eigen.eigenvalues().minCoeff(), hi = eigen.eigenvalues().maxCoeff();
    if (reciprocal_condition != nullptr) *reciprocal_condition = hi > 0.0 ? lo / hi : 0.0;
    if (!(std::isfinite(hi) && hi > 0.0 && lo / hi > min_reciprocal_condition)) return std::nullopt;
    return Matrix<N>(normal.inverse());
}

/// The information matrix of an iterate's residuals, B0^-1 + sum_j A_j' w_j A_j over the
/// measurements used, with the partials at that iterate.
template <int N>
Matrix<N> information_at(const std::vector<Residual<N>>& residuals, const Prior<N>& prior) {
    return normal_equations(residuals, prior, prior.x0).normal;
}

/// The leverage of every measurement of an iterate, g_j = w_j A_j P A_j' with
/// P = information_at(residuals)^-1: the share of the solution's information that measurement j
/// brings (the g_j sum to the information the measurements give, at most the parameters' count).
/// 0 for a measurement not used; empty when P is not finite.
template <int N>
std::vector<double> leverages(const std::vector<Residual<N>>& residuals, const Prior<N>& prior) {
    const Matrix<N> p = information_at(residuals, prior).inverse();
    if (!p.allFinite()) return {};
    std::vector<double> g(residuals.size(), 0.0);
    for (std::size_t j = 0; j < g.size(); ++j) {
        const Residual<N>& r = residuals[j];
        if (!r.used || !(r.weight > 0.0)) continue;
        const Vector<N> a = r.partials.transpose();
        g[j] = r.weight * a.dot(p * a);
    }
    return g;
}

/// Leave-one-out residuals of an iterate's residuals in units of their own sigma, for every measurement it
/// used (none for the others, and for a measurement of leverage 1, which no other checks):
///     t_j = dm_j sqrt(w_j) / sqrt(1 - g_j),   g_j = w_j A_j P A_j' (its leverage),
/// P = information_at(residuals)^-1. For a linear model t_j is the residual of measurement j against
/// the fit of the others, divided by that residual's sigma: N(0, 1) when the noise is
/// sigma / sqrt(K), whatever the batch size, and t_j^2 is the drop in S when j is left out
/// (docs/model.md §9).
template <int N>
std::vector<std::optional<double>> leave_one_out_residuals(const std::vector<Residual<N>>& residuals,
                                                           const Prior<N>& prior) {
    std::vector<std::optional<double>> t(residuals.size());
    const std::vector<double> g = leverages(residuals, prior);
    if (g.empty()) return t;
    for (std::size_t j = 0; j < t.size(); ++j) {
        const Residual<N>& r = residuals[j];
        if (!r.used || !(r.weight > 0.0)) continue;
        if (!(g[j] < 1.0 - 1e-9)) continue;
        t[j] = r.residual * std::sqrt(r.weight) / std::sqrt(1.0 - g[j]);
    }
    return t;
}

template <int N>
struct Consider;
template <int N>
Consider<N> consider_covariance(const std::vector<Residual<N>>& residuals, const Prior<N>& prior,
                                const std::vector<Eigen::RowVectorXd>& considered_partials,
                                const Eigen::MatrixXd& considered_covariance,
                                const Eigen::MatrixXd& prior_cross = Eigen::MatrixXd());

/// The considered parameters' part of each residual's variance at an iterate,
/// V_j = G_j P_c G_j' with G_j = C_j - A_j S (EditingRule; 0 for a measurement not evaluated).
/// Empty when nothing is considered, or the information is not invertible.
template <int N>
std::vector<double> considered_residual_variances(const std::vector<Residual<N>>& residuals,
                                                  const Prior<N>& prior,
                                                  const std::vector<Eigen::RowVectorXd>& considered_partials,
                                                  const Eigen::MatrixXd& considered_covariance) {
    if (considered_partials.size() != residuals.size() || considered_covariance.size() == 0) return {};
    const Consider<N> c =
        consider_covariance<N>(residuals, prior, considered_partials, considered_covariance);
    if (!c.sensitivity.allFinite()) return {};
    std::vector<double> v(residuals.size(), 0.0);
    for (std::size_t j = 0; j < v.size(); ++j) {
        if (!residuals[j].evaluated()) continue;
        const Eigen::RowVectorXd g = considered_partials[j] - residuals[j].partials * c.sensitivity;
        v[j] = g.dot(considered_covariance * g.transpose());
    }
    return v;
}

/// The consider covariance of an estimate (docs/model.md §6): with C_j = dm_j/dc, the partials
/// of each measurement with respect to the considered parameters c (not estimated) of
/// covariance P_c, and A_j, w_j at the final iterate, P = (sum A' w A + B0^-1)^-1:
///     S = P sum_j A_j' w_j C_j     (the solution's sensitivity to c)
///     P_consider = P + S P_c S'
/// When the a priori's error d0 = x0 - x and the considered values' error dc = c_used - c are
/// correlated, X = E[d0 dc'] (`prior_cross`, N x c; empty: uncorrelated), the error
/// x^ - x = P (sum A' w v + B0^-1 d0) - S dc gives
///     P_consider = P + S P_c S' - P B0^-1 X S' - S X' B0^-1 P.
template <int N>
struct Consider {
    Matrix<N> noise_only;         ///< P
    Eigen::MatrixXd sensitivity;  ///< S (N x the considered parameters)
    Matrix<N> with_considered;    ///< P + S P_c S'
};

template <int N>
Consider<N> consider_covariance(const std::vector<Residual<N>>& residuals, const Prior<N>& prior,
                                const std::vector<Eigen::RowVectorXd>& considered_partials,
                                const Eigen::MatrixXd& considered_covariance,
                                const Eigen::MatrixXd& prior_cross) {
    if (considered_partials.size() != residuals.size()) {
        throw Error(ErrorCode::invalid_argument,
                    "consider covariance: one row of partials a measurement is needed");
    }
    const Eigen::Index n = prior.x0.size(), c = considered_covariance.rows();
    Eigen::MatrixXd cross = Eigen::MatrixXd::Zero(n, c);
    for (std::size_t j = 0; j < residuals.size(); ++j) {
        const Residual<N>& r = residuals[j];
        if (!r.used) continue;
        cross += r.weight * r.partials.transpose() * considered_partials[j];
    }
    Consider<N> out;
    out.noise_only = information_at(residuals, prior).inverse();
    out.sensitivity = out.noise_only * cross;
    out.with_considered =
        out.noise_only + out.sensitivity * considered_covariance * out.sensitivity.transpose();
    if (prior_cross.size() > 0) {
        if (prior_cross.rows() != n || prior_cross.cols() != c) {
            throw Error(ErrorCode::invalid_argument,
                        "consider covariance: the a priori's cross covariance is not state x considered");
        }
        const Eigen::MatrixXd t =
            out.noise_only * prior.information * prior_cross * out.sensitivity.transpose();
        out.with_considered -= t + t.transpose();
    }
    return out;
}

/// The iterative Bayes estimator: its settings, applied to a measurement model at each run. It
/// keeps no reference to a model (the model is passed to run() and evaluate()), so an estimator
/// may be copied, moved and shared freely, and outlive any model it was used with.
template <int N>
class BayesEstimator {
public:
    /// @throws Error(invalid_argument) for sigma <= 0, iterations < 1, or bad editing settings.
    explicit BayesEstimator(EstimatorSettings settings) : settings_(std::move(settings)) {
        if (!(std::isfinite(settings_.sigma) && settings_.sigma > 0.0)) {
            throw Error(ErrorCode::invalid_argument, "the measurements' sigma must be finite and > 0");
        }
        if (settings_.iterations < 1)
            throw Error(ErrorCode::invalid_argument, "the estimator needs at least one iteration");
        const EditingRule& rule = settings_.editing;
        if (rule.enabled &&
            (!(std::isfinite(rule.k) && rule.k > 0.0) || rule.max_passes < 1 ||
             !(rule.max_leave_one_out_fraction >= 0.0 && rule.max_leave_one_out_fraction <= 1.0))) {
            throw Error(
                ErrorCode::invalid_argument,
                "residual editing needs k > 0, at least one pass and a leave-one-out fraction in [0, 1]");
        }
    }

    [[nodiscard]] const EstimatorSettings& settings() const { return settings_; }

    /// The estimate of `model`'s state from an a priori. Measurements the model cannot evaluate
    /// at an iterate are reported in that iterate's residuals and left out of its sums; a
    /// singular normal matrix, fewer measurements used than parameters, or a value that is not
    /// finite ends the estimate with `failure` set.
    /// @throws Error(invalid_argument) for an a priori or tolerances not of the model's state
    ///     size, or a negative or non-finite K.
    [[nodiscard]] Estimate<N> run(const MeasurementModel<N>& model, const Prior<N>& prior) const {
        const Pass pass(model, settings_);
        if (prior.x0.size() != static_cast<Eigen::Index>(pass.parameters_.size())) {
            throw Error(ErrorCode::invalid_argument, "the a priori is not the state's size");
        }
        if (!settings_.editing.enabled) return pass.run_once(prior, {});
        return pass.run_editing(prior);
    }

    /// The residuals and partials of `model` at a state, without estimating (e.g. for plans),
    /// every measurement with K > 0 used.
    [[nodiscard]] std::vector<Residual<N>> evaluate(const MeasurementModel<N>& model,
                                                    const Vector<N>& x) const {
        return Pass(model, settings_).evaluate(x, {});
    }

private:
    // One use of the estimator on one model: lives for the call only.
    class Pass {
    public:
        Pass(const MeasurementModel<N>& model, const EstimatorSettings& settings)
            : model_(model), settings_(settings), parameters_(model.parameters()) {
            if (N != Eigen::Dynamic && static_cast<int>(parameters_.size()) != N) {
                throw Error(ErrorCode::invalid_argument, "the model's parameters are not the state's size");
            }
            if (settings_.tolerances.empty()) {
                settings_.tolerances.assign(parameters_.size(), 1e-6);
            } else if (settings_.tolerances.size() != parameters_.size()) {
                throw Error(ErrorCode::invalid_argument, "one tolerance a parameter is needed");
            }
            for (std::size_t j = 0; j < model_.size(); ++j) {
                const double k = model_.weight_scale(j);
                if (!(std::isfinite(k) && k >= 0.0)) {
                    throw Error(ErrorCode::invalid_argument, model_.measurement_name() + " " +
                                                                 std::to_string(j + 1) +
                                                                 ": weight K must be finite and >= 0");
                }
            }
        }

        [[nodiscard]] std::string plural() const { return model_.measurement_name() + "s"; }

        [[nodiscard]] std::vector<Residual<N>> evaluate(const Vector<N>& x,
                                                        const std::vector<std::string>& edits) const {
            std::vector<Residual<N>> out(model_.size());
            const double sigma2 = settings_.sigma * settings_.sigma;
            Evaluation<N> e;
            for (std::size_t j = 0; j < out.size(); ++j) {
                Residual<N>& r = out[j];
                const double k = model_.weight_scale(j);
                r.weight = k / sigma2;
                r.partials = Row<N>::Zero(1, x.size());
                try {
                    model_.evaluate(x, j, e);
                    r.computed = e.computed;
                    r.residual = e.residual;
                    r.partials = e.partials;
                    r.used = k > 0.0;
                    if (j < edits.size() && !edits[j].empty()) {
                        r.edit = edits[j];
                        r.used = false;
                        r.weight = 0.0;
                    }
                } catch (const Error& err) {
                    r.rejection = err.what();
                    r.used = false;
                }
            }
            return out;
        }

        [[nodiscard]] ResidualStatistics statistics(const std::vector<Residual<N>>& residuals,
                                                    const Vector<N>& x, const Prior<N>& prior) const {
            ResidualStatistics st;
            double sum = 0.0, sum_sq = 0.0;
            for (std::size_t j = 0; j < residuals.size(); ++j) {
                const Residual<N>& r = residuals[j];
                if (!r.used) continue;
                const double k_dm = model_.weight_scale(j) * r.residual;
                ++st.used;
                sum += k_dm;
                sum_sq += k_dm * k_dm;
                st.cost += r.weight * r.residual * r.residual;
            }
            const Vector<N> dx = x - prior.x0;
            st.cost += dx.dot(prior.information * dx);
            if (st.used > 0) st.mu = sum / st.used;
            if (st.used > 1) {
                const double n = st.used;
                st.sigma = std::sqrt(std::fmax(sum_sq - n * *st.mu * *st.mu, 0.0) / (n - 1.0));
            }
            return st;
        }

        // "no marks used (of 24: 24 rejected by the model, ...): there is no solution".
        [[nodiscard]] std::string too_few(const std::vector<Residual<N>>& residuals, int used) const {
            int rejected = 0, edited = 0, zero_k = 0;
            for (const Residual<N>& r : residuals) {
                if (!r.evaluated()) {
                    ++rejected;
                } else if (r.edited()) {
                    ++edited;
                } else if (!r.used) {
                    ++zero_k;
                }
            }
            std::ostringstream os;
            os << (used == 0 ? "no " + plural() + " used"
                             : "only " + std::to_string(used) + " " + model_.measurement_name() + " used")
               << " (of " << residuals.size() << ": " << rejected << " rejected by the model, " << zero_k
               << " with K = 0, " << edited << " edited), fewer than the " << parameters_.size()
               << " parameters solved for (" << symbols(", ") << "): there is no solution";
            return os.str();
        }

        // "h, bT" or "h and bT".
        [[nodiscard]] std::string symbols(const char* separator, const char* last = nullptr) const {
            std::string s;
            for (std::size_t i = 0; i < parameters_.size(); ++i) {
                if (i > 0) s += (last != nullptr && i + 1 == parameters_.size()) ? last : separator;
                s += parameters_[i].symbol;
            }
            return s;
        }

        [[nodiscard]] Estimate<N> run_once(const Prior<N>& prior,
                                           const std::vector<std::string>& edits) const {
            ++fits_;
            Estimate<N> result;
            result.parameters = parameters_;
            result.prior = prior;
            const Eigen::Index n = prior.x0.size();
            Vector<N> x = prior.x0;
            Iteration<N> prefit;
            prefit.iteration = 0;
            prefit.x = x;
            prefit.covariance = prior.covariance;
            prefit.correction = Vector<N>::Zero(n);
            prefit.residuals = evaluate(x, edits);
            prefit.statistics = statistics(prefit.residuals, x, prior);
            result.iterations.push_back(std::move(prefit));

            for (int i = 1; i <= settings_.iterations; ++i) {
                const std::vector<Residual<N>>& residuals = result.iterations.back().residuals;
                if (const int used = result.iterations.back().statistics.used;
                    used < static_cast<int>(parameters_.size())) {
                    result.failure = "iteration " + std::to_string(i) + ": " + too_few(residuals, used);
                    result.failure_kind = used == 0 ? FailureKind::no_marks_used : FailureKind::too_few_marks;
                    return result;
                }
                const NormalEquations<N> ne = normal_equations(residuals, prior, x);
                double rcond = 0.0;
                const std::optional<Matrix<N>> covariance = invert_normal(
                    ne.normal, settings_.min_reciprocal_condition, &rcond, settings_.scale_normal);
                if (!covariance) {
                    std::ostringstream os;
                    os.precision(3);
                    os << "iteration " << i << ": the normal matrix is singular (reciprocal condition number "
                       << rcond << ", " << result.iterations.back().statistics.used << " " << plural()
                       << " used): " << symbols(", ", " and ") << " are not separable from these " << plural()
                       << "; give a priori sigmas";
                    result.failure = os.str();
                    result.failure_kind = FailureKind::singular;
                    return result;
                }
                const Vector<N> dx = *covariance * ne.rhs;
                if (!(dx.allFinite() && covariance->allFinite())) {
                    result.failure =
                        "iteration " + std::to_string(i) + ": the correction or its covariance is not finite";
                    result.failure_kind = FailureKind::non_finite;
                    return result;
                }
                x += dx;
                Iteration<N> rec;
                rec.iteration = i;
                rec.x = x;
                rec.covariance = *covariance;
                rec.correction = dx;
                if (i < settings_.iterations || settings_.evaluate_final_residuals ||
                    settings_.editing.enabled) {
                    rec.residuals = evaluate(x, edits);
                    rec.statistics = statistics(rec.residuals, x, prior);
                }
                const bool finite_cost = std::isfinite(rec.statistics.cost);
                result.iterations.push_back(std::move(rec));
                if (settings_.on_iteration) settings_.on_iteration({fits_, i, settings_.iterations});
                // Only iteration 0's and the last iteration's residuals are kept: memory is two tables
                // of the batch, whatever the iteration count.
                if (i >= 2)
                    std::vector<Residual<N>>().swap(
                        result.iterations[static_cast<std::size_t>(i) - 1].residuals);
                if (!finite_cost) {
                    result.failure =
                        "iteration " + std::to_string(i) + ": the cost S of the residuals is not finite";
                    result.failure_kind = FailureKind::non_finite;
                    return result;
                }
                result.converged = true;
                for (Eigen::Index k = 0; k < n; ++k) {
                    result.converged = result.converged &&
                                       std::fabs(dx(k)) < settings_.tolerances[static_cast<std::size_t>(k)];
                }
            }
            return result;
        }

        static double median(std::vector<double> v) {
            const std::size_t n = v.size();
            std::nth_element(v.begin(), v.begin() + static_cast<long>(n / 2), v.end());
            const double upper = v[n / 2];
            if (n % 2 == 1) return upper;
            return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<long>(n / 2)));
        }

        [[nodiscard]] Estimate<N> run_editing(const Prior<N>& prior) const {
            const EditingRule& rule = settings_.editing;
            const std::string unit = model_.measurement_unit().empty() ? "" : " " + model_.measurement_unit();
            std::vector<std::string> edits(model_.size());
            std::vector<EditPass> passes;
            Estimate<N> result;
            for (int pass = 1; pass <= rule.max_passes; ++pass) {
                result = run_once(prior, edits);
                if (result.failure) break;
                const Iteration<N>& last = result.final_iteration();
                EditPass p;
                p.pass = pass;
                p.robust = pass == 1;
                p.test = p.robust ? EditTest::robust : EditTest::mu_sigma;
                if (p.robust) {
                    std::vector<double> k_dm;
                    for (std::size_t j = 0; j < model_.size(); ++j) {
                        if (last.residuals[j].used)
                            k_dm.push_back(model_.weight_scale(j) * last.residuals[j].residual);
                    }
                    if (k_dm.size() < 3) break;
                    p.centre = median(k_dm);
                    for (double& v : k_dm) v = std::fabs(v - p.centre);
                    p.scale = 1.4826 * median(k_dm);  // MAD, scaled to a Gaussian's sigma
                } else {
                    if (!last.statistics.sigma) break;
                    p.centre = *last.statistics.mu;
                    p.scale = *last.statistics.sigma;
                }
                // A scatter under 1 % of sigma is no noise to edit against (e.g. a noise-free batch).
                if (!(p.scale > 0.01 * settings_.sigma)) break;
                const std::vector<double> considered_v = considered_residual_variances(
                    last.residuals, prior, rule.considered_partials, rule.considered_covariance);
                std::vector<std::string> next(model_.size());
                for (std::size_t j = 0; j < model_.size(); ++j) {
                    const Residual<N>& r = last.residuals[j];
                    const double k = model_.weight_scale(j);
                    if (!r.evaluated() || !(k > 0.0)) continue;
                    const double deviation = std::fabs(k * r.residual - p.centre);
                    // K dm's scatter: the noise's, and the considered parameters' part of it.
                    const double considered = j < considered_v.size() ? k * k * considered_v[j] : 0.0;
                    const double scale = std::sqrt(p.scale * p.scale + considered);
                    if (deviation > rule.k * scale) {
                        std::ostringstream os;
                        os.precision(4);
                        os << "edited in pass " << pass << ": |K dm - " << (p.robust ? "median" : "mu")
                           << "| = " << deviation << unit << " > " << rule.k << " x "
                           << (p.robust ? "1.4826 MAD" : "sigma")
                           << (considered > 0.0 ? " with the considered vector's scatter" : "") << " = "
                           << rule.k * scale << unit;
                        next[j] = os.str();
                        p.edited.push_back(static_cast<int>(j));
                    }
                }
                passes.push_back(p);
                const auto same = [&] {
                    for (std::size_t j = 0; j < edits.size(); ++j) {
                        if (edits[j].empty() != next[j].empty()) return false;
                    }
                    return true;
                };
                if (same()) break;
                edits = std::move(next);
                if (pass == rule.max_passes) result = run_once(prior, edits);  // the last edits' estimate
            }
            if (!result.failure) result = edit_left_out_blunders(prior, std::move(result), edits, passes);
            result.editing = std::move(passes);
            return result;
        }

        [[nodiscard]] Estimate<N> edit_left_out_blunders(const Prior<N>& prior, Estimate<N> result,
                                                         std::vector<std::string>& edits,
                                                         std::vector<EditPass>& passes) const {
            const EditingRule& rule = settings_.editing;
            const std::string unit = model_.measurement_unit().empty() ? "" : " " + model_.measurement_unit();
            const int used_at_start = result.final_iteration().statistics.used;
            const int budget =
                rule.max_leave_one_out_fraction > 0.0
                    ? std::max(1,
                               static_cast<int>(std::floor(rule.max_leave_one_out_fraction * used_at_start)))
                    : 0;
            for (int edited = 0; edited < budget && edited < rule.max_passes; ++edited) {
                const Iteration<N>& last = result.final_iteration();
                if (last.statistics.used - 1 < static_cast<int>(parameters_.size()) + 1)
                    break;  // too few left
                std::vector<std::optional<double>> t = leave_one_out_residuals(last.residuals, prior);
                const std::vector<double> v = considered_residual_variances(
                    last.residuals, prior, rule.considered_partials, rule.considered_covariance);
                if (!v.empty()) {
                    // Against the leave-one-out residual's scatter with the considered part:
                    // t' = t / sqrt(1 + V_j w_j / (1 - g_j)).
                    const std::vector<double> g = leverages(last.residuals, prior);
                    for (std::size_t j = 0; j < t.size() && j < g.size(); ++j) {
                        if (t[j]) *t[j] /= std::sqrt(1.0 + v[j] * last.residuals[j].weight / (1.0 - g[j]));
                    }
                }
                int worst = -1;
                for (std::size_t j = 0; j < t.size(); ++j) {
                    if (t[j] &&
                        (worst < 0 || std::fabs(*t[j]) > std::fabs(*t[static_cast<std::size_t>(worst)]))) {
                        worst = static_cast<int>(j);
                    }
                }
                if (worst < 0 || !(std::fabs(*t[static_cast<std::size_t>(worst)]) > rule.k)) break;
                const auto j = static_cast<std::size_t>(worst);
                EditPass p;
                p.pass = passes.empty() ? 1 : passes.back().pass + 1;
                p.test = EditTest::leave_one_out;
                p.largest_t = std::fabs(*t[j]);
                p.scale = std::fabs(last.residuals[j].residual) / p.largest_t;
                p.edited.push_back(worst);
                std::ostringstream os;
                os.precision(4);
                os << "edited in pass " << p.pass << " (leave-one-out): the " << model_.measurement_name()
                   << " is " << p.largest_t << " sigma off the fit of the other " << plural()
                   << ", more than k = " << rule.k << " (its sigma " << p.scale << unit
                   << " from the sigma, K and its leverage): a blunder the fit had absorbed";
                edits[j] = os.str();
                passes.push_back(p);
                Estimate<N> next = run_once(prior, edits);
                if (next.failure) break;
                result = std::move(next);
            }
            return result;
        }

        const MeasurementModel<N>& model_;
        mutable int fits_ = 0;  // run_once's calls (IterationProgress::fit)
        EstimatorSettings settings_;
        std::vector<Parameter> parameters_;
    };

    EstimatorSettings settings_;
};

extern template class BayesEstimator<2>;
extern template class BayesEstimator<Eigen::Dynamic>;

}  // namespace starhorizon::estimation
