#pragma once
/// @file solution.hpp
/// The general result of a batch's estimate (docs/model.md §6): the full state over named
/// parameters,
///
///     p = [h (km), bT (mrad), x, y, z (km), vx, vy, vz (km/s)]
///
/// (the CSM vector X0 = (r, v) at its epoch, relative to its central body, BRCS), with its
/// covariance, at the a priori and at every iteration; the residual tables; and what the verdict
/// and the report read. Whatever the SOLVE card solves for, a solution has this one shape: h, bT,
/// the vector and their sigmas are read from it by name, and a parameter the estimate held keeps
/// its a priori value and variance, uncorrelated with the others.
///
/// Units: h km, bT mrad, the vector km and km/s, residuals mrad, dm/dh mrad/km, w 1/mrad^2; S
/// dimensionless.
/// @see share/doc/starhorizon/model.md §6

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/estimation/measurement_model.hpp"
#include "starhorizon/estimation/star_horizon_model.hpp"

namespace starhorizon::processing {

using estimation::MarkInput;
using estimation::Method;

/// The full state's size, and where each parameter sits in it.
inline constexpr int state_size = 8;
enum StateIndex : int { index_h = 0, index_bias = 1, index_vector = 2 };
using StateVector = Eigen::Matrix<double, state_size, 1>;
using StateMatrix = Eigen::Matrix<double, state_size, state_size>;

/// The full state's parameters in order: "h", "bias", "x", "y", "z", "vx", "vy", "vz" (names for
/// machines, the JSON's `parameters`), with their symbols and units.
const std::array<estimation::Parameter, state_size>& state_parameters();

/// Where the parameter `name` sits in the full state. @throws Error(invalid_argument) for a name
/// that is none of state_parameters().
int state_index(std::string_view name);

/// The convergence tolerance of a parameter of the full state: 1e-6 km for h, 1e-6 mrad for bT,
/// 1 mm for the position, 1 um/s for the velocity (docs/conventions.md).
double convergence_tolerance(int index);

/// A point of the full state with its covariance: an a priori, an iterate, a solution or a plan.
/// Parameters not solved for are held: their value and variance are the a priori's, uncorrelated
/// with the others (a variance of 0: no information).
struct State {
    StateVector x = StateVector::Zero();
    StateMatrix covariance = StateMatrix::Zero();   ///< symmetric
    std::array<bool, state_size> solved{};          ///< the parameters the estimate solves for
    double epoch_tt_s = 0.0;                        ///< the vector's epoch (TT s since J2000.0)
    astro::Body central_body = astro::Body::earth;  ///< the vector's central body
    /// The covariance before any mark: the cards' a priori (APRIORI, VECSIGMA/VECCOV), carried
    /// unchanged through APRIORI PREVIOUS while `covariance` takes in each batch's marks. What
    /// the marks' share of a parameter's information is measured against (docs/model.md §9).
    StateMatrix covariance_without_marks = StateMatrix::Zero();

    /// A parameter by name (state_parameters()): its value, its sigma (sqrt of its variance, 0
    /// when that is not positive), whether it is solved for.
    [[nodiscard]] double value(std::string_view name) const { return x(state_index(name)); }
    [[nodiscard]] double sigma(std::string_view name) const { return sigma_at(state_index(name)); }
    [[nodiscard]] bool solves(std::string_view name) const {
        return solved[static_cast<std::size_t>(state_index(name))];
    }
    /// The correlation of two parameters (0 when a sigma is 0).
    [[nodiscard]] double correlation(std::string_view a, std::string_view b) const {
        return correlation_at(state_index(a), state_index(b));
    }

    /// The report's names for the horizon's part: h, bT, their sigmas and rho.
    [[nodiscard]] double h_km() const { return x(index_h); }
    [[nodiscard]] double bias_mrad() const { return x(index_bias); }
    [[nodiscard]] double sigma_h_km() const { return sigma_at(index_h); }
    [[nodiscard]] double sigma_bias_mrad() const { return sigma_at(index_bias); }
    [[nodiscard]] double rho() const { return correlation_at(index_h, index_bias); }
    /// The covariance of (h, bT): [[km^2, km mrad], [km mrad, mrad^2]].
    [[nodiscard]] Eigen::Matrix2d horizon_covariance() const { return covariance.topLeftCorner<2, 2>(); }

    /// The CSM vector at its epoch (BRCS, km, km/s) and its covariance (km^2, km^2/s, km^2/s^2).
    [[nodiscard]] astro::CsmVector vector() const;
    [[nodiscard]] astro::Matrix6 vector_covariance() const { return covariance.bottomRightCorner<6, 6>(); }
    [[nodiscard]] bool solves_vector() const { return solved[index_vector]; }

    /// The solved parameters (state order): their indices, values and covariance.
    [[nodiscard]] std::vector<int> solved_indices() const;
    [[nodiscard]] Eigen::VectorXd solved_values() const;
    [[nodiscard]] Eigen::MatrixXd solved_covariance() const;

    [[nodiscard]] double sigma_at(int i) const { return std::sqrt(std::fmax(covariance(i, i), 0.0)); }
    [[nodiscard]] double correlation_at(int a, int b) const {
        const double sa = sigma_at(a), sb = sigma_at(b);
        return sa > 0.0 && sb > 0.0 ? covariance(a, b) / (sa * sb) : 0.0;
    }
};

/// One mark at an iterate: what the report's tables print.
struct MarkResidual {
    bool used = false;               ///< in the sums: K != 0, the model evaluated, and not edited
    std::string rejection;           ///< why the model could not be evaluated here ("" if it could)
    std::string edit;                ///< why residual editing left the mark out ("" if it did not)
    double computed = 0.0;           ///< m = bT + angle(Uc, U) (mrad)
    double residual = 0.0;           ///< dm = Tr - m (mrad)
    double weight = 0.0;             ///< w = K / SC^2 (1/mrad^2; 0 for an edited mark)
    double dm_dh_mrad_per_km = 0.0;  ///< dm/dh at the iterate, solved for or not
    [[nodiscard]] bool evaluated() const { return rejection.empty(); }
    [[nodiscard]] bool edited() const { return !edit.empty(); }
};

/// One block of the report: iteration 0 is the a priori (x0, B0, the prefit residuals at x0);
/// iteration i >= 1 is x_i, P_i and the residuals at x_i.
struct Iteration {
    int iteration = 0;
    State state;                                   ///< x_i and P_i (iteration 0: x0 and B0)
    StateVector correction = StateVector::Zero();  ///< dx_i (0 where held, and for iteration 0)
    estimation::ResidualStatistics statistics;     ///< mu and sigma in mrad
    /// In mark order: kept for the a priori block and the last iteration only.
    std::vector<MarkResidual> residuals;
};

/// The effective height of a mark at an iterate, H_j = h + dm_j / (dm_j/dh) (docs/model.md §8).
inline double effective_height_km(const Iteration& at, const MarkResidual& r) {
    return at.state.h_km() + r.residual / r.dm_dh_mrad_per_km;
}

/// The consider covariance of the solved (h, bT) for an uncertain CSM vector that is not solved
/// for (docs/model.md §6). With C_j = dm_j/dX0 and P the noise-only covariance,
///     S = P sum_j A_j' w_j C_j,   P_consider = P + S P_X S' (- the a priori's cross terms).
/// Both states are the solution's, their (h, bT) block replaced (zero where held).
struct Consider {
    State noise_only;   ///< P: the sightings' noise only
    State with_vector;  ///< P_consider
    /// S: d(h, bT)/dX0 (km/km, km/(km/s); mrad/km, mrad/(km/s)), zero rows where held.
    Eigen::Matrix<double, 2, 6> sensitivity = Eigen::Matrix<double, 2, 6>::Zero();
    astro::Matrix6 vector_covariance = astro::Matrix6::Zero();  ///< P_X
};

/// Why a solved vector is also given at an epoch other than its own.
enum class VectorEpochSource {
    solve_card,  ///< SOLVE ... VECTOR AT time
    last_mark,   ///< the batch's last mark, for a batch that carries a solved vector (APRIORI PREVIOUS)
};

/// A solved vector at another epoch t than its own t0 (docs/model.md §6, "The vector at another
/// epoch"): the state predicted from the solution's vector along its own trajectory, and its
/// covariance carried along the state transition matrix,
///     X(t) = X(t; X0),   P_X(t) = Phi(t, t0) P_X0 Phi(t, t0)'.
/// The central body and frame are the vector's (BRCS).
struct VectorAtEpoch {
    VectorEpochSource source = VectorEpochSource::solve_card;
    double tt_s = 0.0;                                   ///< t (TT s since J2000.0)
    astro::StateVector brcs;                             ///< X(t): km, km/s, relative to the central body
    astro::Matrix6 covariance = astro::Matrix6::Zero();  ///< P_X(t): km^2, km^2/s, km^2/s^2
    astro::Matrix6 phi = astro::Matrix6::Identity();     ///< Phi(t, t0)
};

/// One method's estimate of a batch.
struct Solution {
    Method method = Method::trunnion;
    /// The solved parameters, in the state's order (SOLVE card; h and bT by default), with their
    /// convergence tolerances.
    std::vector<estimation::Parameter> parameters;
    std::vector<double> tolerances;
    std::vector<Iteration> iterations;  ///< [0] the a priori, then one a completed iteration
    bool converged = false;             ///< the last correction was below tolerance
    /// Set when the estimate could not go on (e.g. a singular normal matrix: "h and bT are not
    /// separable from these marks; give a priori sigmas"); the iterations done are kept.
    std::optional<std::string> failure;
    estimation::FailureKind failure_kind = estimation::FailureKind::none;
    /// Residual editing, when enabled: the passes made; the iterations above are the last pass's.
    std::vector<estimation::EditPass> editing;
    /// The solved parameters with a priori information (the residual-scale check's n0).
    int prior_informed = 0;
    /// The final iterate's leave-one-out residuals (estimation::leave_one_out_residuals), when the
    /// final residuals were evaluated.
    std::vector<std::optional<double>> leave_one_out;
    /// The final iterate's leverages w_j A_j P A_j' (estimation::leverages; 0 for a mark not
    /// used), when the final residuals were evaluated: each mark's share of the information.
    std::vector<double> leverages;
    /// Rs at the final iterate, a mark (body-fixed, km; zero for a mark not evaluated), when the
    /// final residuals were evaluated.
    std::vector<Eigen::Vector3d> horizon_points_km;
    /// With a CSM vector covariance and the vector not solved for: the consider covariance.
    std::optional<Consider> consider;
    /// A solved vector at another epoch (SOLVE ... VECTOR AT, or the last mark of a batch that
    /// carries a solved vector); none for a failed estimate.
    std::optional<VectorAtEpoch> vector_at;

    [[nodiscard]] const Iteration& final_iteration() const { return iterations.back(); }
    [[nodiscard]] const State& apriori() const { return iterations.front().state; }
    [[nodiscard]] const State& state() const { return iterations.back().state; }
    [[nodiscard]] bool solves(std::string_view name) const { return apriori().solves(name); }
    [[nodiscard]] bool solves_vector() const { return apriori().solves_vector(); }
    [[nodiscard]] bool ok() const { return !failure.has_value(); }
};

/// The named form of an estimate over the solved parameters (`apriori.solved`, in state order):
/// each iteration's state is the a priori's x0 with the solved values put in, and a covariance
/// with the iterate's P (symmetrised) among the solved parameters, the a priori's B0 among the
/// held ones, and no correlation between the two; its residuals are the estimator's, with dm/dh
/// from `dm_dh(x, j, residual)` (x the iterate's solved values; mrad/km).
template <int N, typename DmDh>
Solution named_solution(Method method, const State& apriori, estimation::Estimate<N>&& e,
                        const std::vector<double>& tolerances, DmDh&& dm_dh);

/// The state of an iterate over the solved parameters of `apriori` (x, P in state order), the
/// held ones keeping the a priori's value and variance (named_solution's rule).
State iterate_state(const State& apriori, const Eigen::Ref<const Eigen::VectorXd>& x,
                    const Eigen::Ref<const Eigen::MatrixXd>& covariance);

// ---------------------------------------------------------------------------------------------

template <int N, typename DmDh>
Solution named_solution(Method method, const State& apriori, estimation::Estimate<N>&& e,
                        const std::vector<double>& tolerances, DmDh&& dm_dh) {
    Solution s;
    s.method = method;
    s.parameters = std::move(e.parameters);
    s.tolerances = tolerances;
    s.converged = e.converged;
    s.failure = std::move(e.failure);
    s.failure_kind = e.failure_kind;
    s.editing = std::move(e.editing);
    s.prior_informed = e.prior.informed();
    const std::vector<int> indices = apriori.solved_indices();
    s.iterations.reserve(e.iterations.size());
    for (estimation::Iteration<N>& it : e.iterations) {
        Iteration rec;
        rec.iteration = it.iteration;
        rec.state = iterate_state(apriori, it.x, it.covariance);
        for (std::size_t a = 0; a < indices.size(); ++a)
            rec.correction(indices[a]) = it.correction(static_cast<Eigen::Index>(a));
        rec.statistics = it.statistics;
        rec.residuals.reserve(it.residuals.size());
        for (std::size_t j = 0; j < it.residuals.size(); ++j) {
            estimation::Residual<N>& r = it.residuals[j];
            MarkResidual m;
            m.used = r.used;
            m.rejection = std::move(r.rejection);
            m.edit = std::move(r.edit);
            m.computed = r.computed;
            m.residual = r.residual;
            m.weight = r.weight;
            if (m.evaluated()) m.dm_dh_mrad_per_km = dm_dh(it.x, j, r);
            rec.residuals.push_back(std::move(m));
        }
        s.iterations.push_back(std::move(rec));
    }
    return s;
}

}  // namespace starhorizon::processing
