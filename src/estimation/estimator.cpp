#include "starhorizon/estimation/estimator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "starhorizon/constants.hpp"

namespace starhorizon {

namespace {

constexpr double mrad = 1e-3;  // rad per mrad

// A correlated a priori is singular when both sigmas are set and |rho| -> 1; this keeps the
// inverse well defined.
void validate(const Apriori& a) {
    const auto finite = [](double v) { return std::isfinite(v); };
    if (!(finite(a.h_km) && finite(a.bias_mrad) && finite(a.sigma_h_km) && finite(a.sigma_bias_mrad) &&
          finite(a.rho))) {
        throw Error(ErrorCode::non_finite_input, "a priori values must be finite");
    }
    if (a.sigma_h_km < 0.0 || a.sigma_bias_mrad < 0.0) {
        throw Error(ErrorCode::invalid_argument, "a priori sigmas must be >= 0");
    }
    if (!(std::fabs(a.rho) < 1.0)) {
        throw Error(ErrorCode::invalid_argument, "a priori correlation must satisfy |rho| < 1");
    }
    if ((a.sigma_h_km == 0.0 || a.sigma_bias_mrad == 0.0) && a.rho != 0.0) {
        throw Error(ErrorCode::invalid_argument,
                    "a priori correlation must be 0 when a sigma is 0 (no a priori information)");
    }
}

Solution make_solution(double h_km, double bias_mrad, const Eigen::Matrix2d& covariance) {
    Solution s;
    s.h_km = h_km;
    s.bias_mrad = bias_mrad;
    s.covariance = covariance;
    s.sigma_h_km = std::sqrt(std::fmax(covariance(0, 0), 0.0));
    s.sigma_bias_mrad = std::sqrt(std::fmax(covariance(1, 1), 0.0));
    s.rho = s.sigma_h_km > 0.0 && s.sigma_bias_mrad > 0.0
                ? covariance(0, 1) / (s.sigma_h_km * s.sigma_bias_mrad)
                : 0.0;
    return s;
}

ResidualStatistics statistics(const std::vector<ObservationResult>& obs, const std::vector<MarkInput>& marks,
                              const Eigen::Vector2d& x, const Eigen::Vector2d& x0,
                              const Eigen::Matrix2d& information) {
    ResidualStatistics st;
    double sum = 0.0, sum_sq = 0.0;
    for (std::size_t j = 0; j < obs.size(); ++j) {
        if (!obs[j].used) continue;
        const double k_dm = marks[j].weight_k * obs[j].residual_mrad;
        ++st.used;
        sum += k_dm;
        sum_sq += k_dm * k_dm;
        st.cost += obs[j].weight * obs[j].residual_mrad * obs[j].residual_mrad;
    }
    const Eigen::Vector2d dx = x - x0;
    st.cost += dx.dot(information * dx);
    if (st.used > 0) st.mu_mrad = sum / st.used;
    if (st.used > 1) {
        const double n = st.used;
        st.sigma_mrad = std::sqrt(std::fmax(sum_sq - n * *st.mu_mrad * *st.mu_mrad, 0.0) / (n - 1.0));
    }
    return st;
}

}  // namespace

ConsiderAnalysis consider_covariance(const EstimateResult& estimate,
                                     const std::vector<Eigen::Matrix<double, 1, 6>>& dm_dx0,
                                     const Eigen::Matrix<double, 6, 6>& vector_covariance) {
    const IterationRecord& last = estimate.final_iteration();
    if (dm_dx0.size() != last.observations.size()) {
        throw Error(ErrorCode::invalid_argument, "consider covariance: one sensitivity row a mark is needed");
    }
    Eigen::Matrix2d normal = apriori_information(estimate.apriori);
    Eigen::Matrix<double, 2, 6> cross = Eigen::Matrix<double, 2, 6>::Zero();
    for (std::size_t j = 0; j < last.observations.size(); ++j) {
        const ObservationResult& o = last.observations[j];
        if (!o.used) continue;
        const Eigen::Vector2d a(o.dm_dh_mrad_per_km, 1.0);
        normal += o.weight * a * a.transpose();
        cross += o.weight * a * dm_dx0[j];
    }
    ConsiderAnalysis c;
    const Eigen::Matrix2d p = normal.inverse();
    c.sensitivity = p * cross;
    c.vector_covariance = vector_covariance;
    const Solution& s = last.solution;
    c.noise_only = make_solution(s.h_km, s.bias_mrad, p);
    c.with_vector = make_solution(s.h_km, s.bias_mrad,
                                  p + c.sensitivity * vector_covariance * c.sensitivity.transpose());
    return c;
}

Eigen::Matrix2d apriori_covariance(const Apriori& a) {
    validate(a);
    Eigen::Matrix2d b;
    b << a.sigma_h_km * a.sigma_h_km, a.rho * a.sigma_h_km * a.sigma_bias_mrad,
        a.rho * a.sigma_h_km * a.sigma_bias_mrad, a.sigma_bias_mrad * a.sigma_bias_mrad;
    return b;
}

Eigen::Matrix2d apriori_information(const Apriori& a) {
    const Eigen::Matrix2d b = apriori_covariance(a);
    if (a.sigma_h_km > 0.0 && a.sigma_bias_mrad > 0.0) return b.inverse();
    // A zero sigma means no a priori information on that component (rho is then 0).
    Eigen::Matrix2d info = Eigen::Matrix2d::Zero();
    if (a.sigma_h_km > 0.0) info(0, 0) = 1.0 / b(0, 0);
    if (a.sigma_bias_mrad > 0.0) info(1, 1) = 1.0 / b(1, 1);
    return info;
}

BatchEstimator::BatchEstimator(const geometry::Ellipsoid& reference, std::vector<MarkInput> marks,
                               const EstimatorSettings& settings)
    : reference_(reference), marks_(std::move(marks)), settings_(settings) {
    if (!(std::isfinite(settings.trunnion_sigma_mrad) && settings.trunnion_sigma_mrad > 0.0)) {
        throw Error(ErrorCode::invalid_argument, "trunnion sigma SC must be finite and > 0 mrad");
    }
    if (settings.iterations < 1) {
        throw Error(ErrorCode::invalid_argument, "the estimator needs at least one iteration");
    }
    for (std::size_t j = 0; j < marks_.size(); ++j) {
        const MarkInput& m = marks_[j];
        if (!(std::isfinite(m.weight_k) && m.weight_k >= 0.0) || !std::isfinite(m.measured_rad)) {
            throw Error(ErrorCode::invalid_argument, "mark " + std::to_string(j + 1) +
                                                         ": weight K must be finite and >= 0 and the "
                                                         "measured trunnion angle finite");
        }
        if (settings.method == Method::line_of_sight && !m.u_landmark) {
            throw Error(ErrorCode::invalid_argument,
                        "mark " + std::to_string(j + 1) + ": method 2 needs the landmark line of sight");
        }
    }
}

std::vector<ObservationResult> BatchEstimator::evaluate(double h_km, double bias_mrad) const {
    return evaluate(h_km, bias_mrad, {});
}

std::vector<ObservationResult> BatchEstimator::evaluate(double h_km, double bias_mrad,
                                                        const std::vector<std::string>& edits) const {
    std::vector<ObservationResult> out(marks_.size());
    const double sc2 = settings_.trunnion_sigma_mrad * settings_.trunnion_sigma_mrad;
    for (std::size_t j = 0; j < marks_.size(); ++j) {
        const MarkInput& mark = marks_[j];
        ObservationResult& r = out[j];
        r.weight = mark.weight_k / sc2;
        if (mark.u_plane_normal) {
            r.sfov_deg = geometry::star_fov_error_rad(mark.sighting.u_star, *mark.u_plane_normal) *
                         constants::rad_to_deg;
            try {
                r.nrot_deg = geometry::normal_rotation_error_rad(mark.sighting.u_star, mark.sighting.r_vehicle_km,
                                                                 *mark.u_plane_normal) *
                             constants::rad_to_deg;
            } catch (const Error&) {
                r.nrot_deg.reset();  // star along the radius: no vertical plane
            }
        }
        try {
            const geometry::ComputedObservation obs =
                settings_.method == Method::trunnion
                    ? geometry::computed_observation_method1(reference_, h_km, bias_mrad * mrad, mark.sighting,
                                                             settings_.newton)
                    : geometry::computed_observation_method2(reference_, h_km, bias_mrad * mrad, mark.sighting,
                                                             *mark.u_landmark);
            r.computed_mrad = obs.m_rad / mrad;
            r.residual_mrad = (mark.measured_rad - obs.m_rad) / mrad;
            r.dm_dh_mrad_per_km = obs.dm_dh_rad_per_km / mrad;
            r.effective_height_km = geometry::effective_height_km(h_km, r.residual_mrad, r.dm_dh_mrad_per_km);
            r.r_horizon_km = obs.r_horizon_km;
            r.used = mark.weight_k > 0.0;
            if (j < edits.size() && !edits[j].empty()) {
                r.edit = edits[j];
                r.used = false;
                r.weight = 0.0;
            }
        } catch (const Error& e) {
            r.rejection = e.what();
            r.used = false;
        }
    }
    return out;
}

namespace {

double median(std::vector<double> v) {
    const std::size_t n = v.size();
    std::nth_element(v.begin(), v.begin() + static_cast<long>(n / 2), v.end());
    const double upper = v[n / 2];
    if (n % 2 == 1) return upper;
    return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<long>(n / 2)));
}

// "no marks used (24 of 24 rejected by the geometry, ...): there is no solution".
std::string too_few_marks(const std::vector<ObservationResult>& obs, int used) {
    int rejected = 0, edited = 0, zero_k = 0;
    for (const ObservationResult& o : obs) {
        if (!o.evaluated()) {
            ++rejected;
        } else if (o.edited()) {
            ++edited;
        } else if (!o.used) {
            ++zero_k;
        }
    }
    std::ostringstream os;
    os << (used == 0 ? std::string("no marks used") : "only " + std::to_string(used) + " mark used") << " (of "
       << obs.size() << ": " << rejected << " rejected by the geometry, " << zero_k << " with K = 0, " << edited
       << " edited), fewer than the " << parameter_count << " parameters solved for (h, bT): there is no solution";
    return os.str();
}

}  // namespace

Eigen::Matrix2d information_at(const IterationRecord& record, const Apriori& apriori) {
    Eigen::Matrix2d normal = apriori_information(apriori);
    for (const ObservationResult& o : record.observations) {
        if (!o.used) continue;
        const Eigen::Vector2d a(o.dm_dh_mrad_per_km, 1.0);
        normal += o.weight * a * a.transpose();
    }
    return normal;
}

std::vector<std::optional<double>> leave_one_out_residuals(const IterationRecord& record, const Apriori& apriori) {
    std::vector<std::optional<double>> t(record.observations.size());
    const Eigen::Matrix2d p = information_at(record, apriori).inverse();
    if (!p.allFinite()) return t;
    for (std::size_t j = 0; j < t.size(); ++j) {
        const ObservationResult& o = record.observations[j];
        if (!o.used || !(o.weight > 0.0)) continue;
        const Eigen::Vector2d a(o.dm_dh_mrad_per_km, 1.0);
        const double leverage = o.weight * a.dot(p * a);
        if (!(leverage < 1.0 - 1e-9)) continue;  // no other mark checks this one
        t[j] = o.residual_mrad * std::sqrt(o.weight) / std::sqrt(1.0 - leverage);
    }
    return t;
}

EstimateResult BatchEstimator::run(const Apriori& apriori) const {
    const EditingRule& rule = settings_.editing;
    if (!rule.enabled) return run_once(apriori, {});
    if (!(std::isfinite(rule.k) && rule.k > 0.0) || rule.max_passes < 1 ||
        !(rule.max_leave_one_out_fraction >= 0.0 && rule.max_leave_one_out_fraction <= 1.0)) {
        throw Error(ErrorCode::invalid_argument,
                    "residual editing needs k > 0, at least one pass and a leave-one-out fraction in [0, 1]");
    }
    std::vector<std::string> edits(marks_.size());
    std::vector<EditPass> passes;
    EstimateResult result;
    for (int pass = 1; pass <= rule.max_passes; ++pass) {
        result = run_once(apriori, edits);
        if (result.failure) break;
        const IterationRecord& last = result.final_iteration();
        EditPass p;
        p.pass = pass;
        p.robust = pass == 1;
        p.test = p.robust ? EditTest::robust : EditTest::mu_sigma;
        if (p.robust) {
            std::vector<double> k_dm;
            for (std::size_t j = 0; j < marks_.size(); ++j) {
                if (last.observations[j].used) k_dm.push_back(marks_[j].weight_k * last.observations[j].residual_mrad);
            }
            if (k_dm.size() < 3) break;
            p.centre_mrad = median(k_dm);
            for (double& v : k_dm) v = std::fabs(v - p.centre_mrad);
            p.scale_mrad = 1.4826 * median(k_dm);  // MAD, scaled to a Gaussian's sigma
        } else {
            if (!last.statistics.sigma_mrad) break;
            p.centre_mrad = *last.statistics.mu_mrad;
            p.scale_mrad = *last.statistics.sigma_mrad;
        }
        // A scatter under 1 % of SC is no noise to edit against (e.g. a noise-free deck).
        if (!(p.scale_mrad > 0.01 * settings_.trunnion_sigma_mrad)) break;
        std::vector<std::string> next(marks_.size());
        for (std::size_t j = 0; j < marks_.size(); ++j) {
            const ObservationResult& o = last.observations[j];
            if (!o.evaluated() || !(marks_[j].weight_k > 0.0)) continue;
            const double deviation = std::fabs(marks_[j].weight_k * o.residual_mrad - p.centre_mrad);
            if (deviation > rule.k * p.scale_mrad) {
                std::ostringstream os;
                os.precision(4);
                os << "edited in pass " << pass << ": |K dm - " << (p.robust ? "median" : "mu") << "| = " << deviation
                   << " mrad > " << rule.k << " x " << (p.robust ? "1.4826 MAD" : "sigma") << " = "
                   << rule.k * p.scale_mrad << " mrad";
                next[j] = os.str();
                p.edited.push_back(static_cast<int>(j));
            }
        }
        passes.push_back(p);
        const auto same_marks = [&] {
            for (std::size_t j = 0; j < edits.size(); ++j) {
                if (edits[j].empty() != next[j].empty()) return false;
            }
            return true;
        };
        if (same_marks()) break;
        edits = std::move(next);
        if (pass == rule.max_passes) result = run_once(apriori, edits);  // the last edits' estimate
    }
    if (!result.failure) result = edit_left_out_blunders(apriori, std::move(result), edits, passes);
    result.editing = std::move(passes);
    return result;
}

EstimateResult BatchEstimator::edit_left_out_blunders(const Apriori& apriori, EstimateResult result,
                                                      std::vector<std::string>& edits,
                                                      std::vector<EditPass>& passes) const {
    const EditingRule& rule = settings_.editing;
    const int used_at_start = result.final_iteration().statistics.used;
    const int budget = rule.max_leave_one_out_fraction > 0.0
                           ? std::max(1, static_cast<int>(std::floor(rule.max_leave_one_out_fraction * used_at_start)))
                           : 0;
    for (int edited = 0; edited < budget && edited < rule.max_passes; ++edited) {
        const IterationRecord& last = result.final_iteration();
        if (last.statistics.used - 1 < parameter_count + 1) break;  // too few left to check each other
        const std::vector<std::optional<double>> t = leave_one_out_residuals(last, apriori);
        int worst = -1;
        for (std::size_t j = 0; j < t.size(); ++j) {
            if (t[j] && (worst < 0 || std::fabs(*t[j]) > std::fabs(*t[static_cast<std::size_t>(worst)]))) {
                worst = static_cast<int>(j);
            }
        }
        if (worst < 0 || !(std::fabs(*t[static_cast<std::size_t>(worst)]) > rule.k)) break;
        const auto j = static_cast<std::size_t>(worst);
        EditPass p;
        p.pass = passes.empty() ? 1 : passes.back().pass + 1;
        p.test = EditTest::leave_one_out;
        p.largest_t = std::fabs(*t[j]);
        p.scale_mrad = std::fabs(last.observations[j].residual_mrad) / p.largest_t;
        p.edited.push_back(worst);
        std::ostringstream os;
        os.precision(4);
        os << "edited in pass " << p.pass << " (leave-one-out): the mark is " << p.largest_t
           << " sigma off the fit of the other marks, more than k = " << rule.k
           << " (its sigma " << p.scale_mrad << " mrad from SC, K and its leverage): a blunder the fit had absorbed";
        edits[j] = os.str();
        passes.push_back(p);
        EstimateResult next = run_once(apriori, edits);
        if (next.failure) break;  // keep the last estimate that solved (cannot happen with >= 3 marks left)
        result = std::move(next);
    }
    return result;
}

EstimateResult BatchEstimator::run_once(const Apriori& apriori, const std::vector<std::string>& edits) const {
    const Eigen::Matrix2d information = apriori_information(apriori);  // validates
    EstimateResult result;
    result.method = settings_.method;
    result.apriori = apriori;

    const Eigen::Vector2d x0(apriori.h_km, apriori.bias_mrad);
    Eigen::Vector2d x = x0;
    IterationRecord prefit;
    prefit.iteration = 0;
    prefit.solution = make_solution(x0.x(), x0.y(), apriori_covariance(apriori));
    prefit.observations = evaluate(x.x(), x.y(), edits);
    prefit.statistics = statistics(prefit.observations, marks_, x, x0, information);
    result.iterations.push_back(std::move(prefit));

    for (int i = 1; i <= settings_.iterations; ++i) {
        const std::vector<ObservationResult>& obs = result.iterations.back().observations;
        if (const int used = result.iterations.back().statistics.used; used < parameter_count) {
            result.failure = "iteration " + std::to_string(i) + ": " + too_few_marks(obs, used);
            result.failure_kind = used == 0 ? FailureKind::no_marks_used : FailureKind::too_few_marks;
            return result;
        }
        Eigen::Matrix2d normal = information;
        Eigen::Vector2d rhs = -information * (x - x0);
        for (const ObservationResult& o : obs) {
            if (!o.used) continue;
            const Eigen::Vector2d a(o.dm_dh_mrad_per_km, 1.0);
            normal += o.weight * a * a.transpose();
            rhs += o.weight * o.residual_mrad * a;
        }
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(normal, Eigen::EigenvaluesOnly);
        const double lo = eigen.eigenvalues().minCoeff(), hi = eigen.eigenvalues().maxCoeff();
        if (!(std::isfinite(hi) && hi > 0.0 && lo / hi > 1e-12)) {
            std::ostringstream os;
            os.precision(3);
            os << "iteration " << i << ": the normal matrix is singular (reciprocal condition number "
               << (hi > 0.0 ? lo / hi : 0.0) << ", " << result.iterations.back().statistics.used
               << " marks used): h and bT are not separable from these sightings; give a priori sigmas";
            result.failure = os.str();
            result.failure_kind = FailureKind::singular;
            return result;
        }
        const Eigen::Matrix2d covariance = normal.inverse();
        const Eigen::Vector2d dx = covariance * rhs;
        if (!(dx.allFinite() && covariance.allFinite())) {
            result.failure = "iteration " + std::to_string(i) + ": the correction or its covariance is not finite";
            result.failure_kind = FailureKind::non_finite;
            return result;
        }
        x += dx;
        IterationRecord rec;
        rec.iteration = i;
        rec.solution = make_solution(x.x(), x.y(), covariance);
        rec.correction = dx;
        if (i < settings_.iterations || settings_.evaluate_final_residuals || settings_.editing.enabled) {
            rec.observations = evaluate(x.x(), x.y(), edits);
            rec.statistics = statistics(rec.observations, marks_, x, x0, information);
        }
        const bool finite_cost = std::isfinite(rec.statistics.cost);
        result.iterations.push_back(std::move(rec));
        // Only the a priori block's and the last iteration's residuals are kept (the report prints
        // no others): memory is two tables of the batch, whatever the iteration count.
        if (i >= 2) std::vector<ObservationResult>().swap(result.iterations[static_cast<std::size_t>(i) - 1].observations);
        if (!finite_cost) {
            result.failure = "iteration " + std::to_string(i) + ": the cost S of the residuals is not finite";
            result.failure_kind = FailureKind::non_finite;
            return result;
        }
        result.converged = std::fabs(dx.x()) < settings_.tolerance_h_km &&
                           std::fabs(dx.y()) < settings_.tolerance_bias_mrad;
    }
    return result;
}

}  // namespace starhorizon
