// The verdict on a solution (quality.hpp; docs/model.md, "Verdicts").

#include "starhorizon/processing/quality.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/gamma.hpp>

#include "starhorizon/constants.hpp"

namespace starhorizon::processing {

namespace {

std::string mark_name(const QualityContext& context, int mark) {
    const auto j = static_cast<std::size_t>(mark);
    return j < context.cards.size() && context.cards[j] > 0 ? "card " + std::to_string(context.cards[j])
                                                            : "mark " + std::to_string(mark + 1);
}

// Thousands separators for a range in km: "182,311,586".
std::string grouped(double km) {
    std::string digits = fmt::format("{:.0f}", km);
    for (int i = static_cast<int>(digits.size()) - 3; i > (digits[0] == '-' ? 1 : 0); i -= 3) {
        digits.insert(static_cast<std::size_t>(i), ",");
    }
    return digits;
}

int solved_count(const Solution& s) {
    return static_cast<int>(s.parameters.size());
}

// N counts the marks that carry weight (ObservabilityCheck::marks_with_weight): a mark of
// K = 1e-300 adds no term to S.
ResidualScaleCheck residual_scale(const Solution& s, int marks, const QualityLimits& limits) {
    ResidualScaleCheck c;
    const Iteration& last = s.final_iteration();
    c.cost = last.statistics.cost;
    c.dof = marks + s.prior_informed - solved_count(s);
    if (c.dof < 1) return c;
    c.tested = true;
    // The tails Q(dof/2, S/2) and P(dof/2, S/2) of the chi-square distribution.
    const double half_cost = 0.5 * std::fmax(c.cost, 0.0);
    c.p = boost::math::gamma_q(0.5 * c.dof, half_cost);
    c.p_lower = boost::math::gamma_p(0.5 * c.dof, half_cost);
    c.passed = c.p >= limits.p_min && c.p_lower >= limits.p_min;
    return c;
}

FieldOfViewCheck field_of_view(const Solution& s, const QualityContext& context,
                               const QualityLimits& limits) {
    FieldOfViewCheck c;
    c.max_abs_sfov_deg = limits.max_abs_sfov_deg;
    if (s.method != Method::line_of_sight) return c;
    const std::vector<MarkResidual>& table = s.final_iteration().residuals;
    for (std::size_t j = 0; j < context.sfov_deg.size(); ++j) {
        if (!context.sfov_deg[j] || (j < table.size() && !table[j].used)) continue;
        c.tested = true;
        const double off = std::fabs(*context.sfov_deg[j]);
        if (!(off <= c.max_abs_sfov_deg)) ++c.outside;
        if (c.worst_mark < 0 || !(off <= c.worst_deg)) {
            c.worst_mark = static_cast<int>(j);
            c.worst_deg = off;
        }
    }
    c.passed = c.outside == 0;
    return c;
}

const char* symbol_of(int index) {
    return state_parameters()[static_cast<std::size_t>(index)].symbol.c_str();
}

bool is_vector(int index) {
    return index >= index_vector;
}

LeaveOneOutCheck leave_one_out(const Solution& estimate, const QualityLimits& limits) {
    LeaveOneOutCheck c;
    const std::vector<std::optional<double>>& t = estimate.leave_one_out;
    int tested = 0;
    for (std::size_t j = 0; j < t.size(); ++j) {
        if (!t[j]) continue;
        ++tested;
        if (c.mark < 0 || std::fabs(*t[j]) > c.largest_t) {
            c.mark = static_cast<int>(j);
            c.largest_t = std::fabs(*t[j]);
        }
    }
    // With one mark there is no other to check it against.
    if (tested < solved_count(estimate) + 1) return LeaveOneOutCheck{};
    c.tested = true;
    // Two-sided, Bonferroni over the marks tested: P(max |t| > z) <= p_min.
    c.limit = std::sqrt(2.0) * boost::math::erfc_inv(limits.p_min / tested);
    c.passed = c.largest_t <= c.limit;
    return c;
}

BoundsCheck bounds(const Solution& estimate, const QualityContext& context, const QualityLimits& limits) {
    BoundsCheck c;
    const State& s = estimate.state();
    const bool moon = context.body == astro::Body::moon;
    c.h_min_km = moon ? limits.moon_h_min_km : limits.earth_h_min_km;
    c.h_max_km = moon ? limits.moon_h_max_km : limits.earth_h_max_km;
    c.h_passed = s.h_km() >= c.h_min_km && s.h_km() <= c.h_max_km;
    c.max_abs_bias_mrad = limits.max_abs_bias_mrad;
    c.bias_passed = std::fabs(s.bias_mrad()) <= c.max_abs_bias_mrad;
    c.max_range_km = limits.max_range_km;
    for (std::size_t j = 0; j < context.ranges_km.size(); ++j) {
        if (c.farthest_mark < 0 || !(context.ranges_km[j] <= c.farthest_km)) {
            c.farthest_mark = static_cast<int>(j);
            c.farthest_km = context.ranges_km[j];
        }
    }
    c.range_passed = c.farthest_mark < 0 || c.farthest_km <= c.max_range_km;
    return c;
}

// The convergence tolerances of the solved parameters as the messages say them: "1e-6 km,
// 1e-6 mrad, 1 mm, 1 um/s", and the last correction of each: "dh 0.0012 km, ...".
std::string tolerance_text(const Solution& s) {
    std::string text;
    bool vector = false;
    for (std::size_t a = 0; a < s.parameters.size(); ++a) {
        const int i = state_index(s.parameters[a].name);
        const double tol = a < s.tolerances.size() ? s.tolerances[a] : convergence_tolerance(i);
        std::string item;
        if (i == index_h || i == index_bias) {
            item = short_number(tol) + (i == index_h ? " km" : " mrad");
        } else if (i < index_vector + 3) {
            if (vector) continue;
            vector = true;
            item = short_number(1e6 * tol) + " mm, " +
                   short_number(1e9 * (a + 3 < s.tolerances.size() ? s.tolerances[a + 3] : 1e-9)) + " um/s";
        } else {
            continue;
        }
        text += (text.empty() ? "" : ", ") + item;
    }
    return text;
}

std::string correction_text(const Solution& s) {
    const Iteration& last = s.final_iteration();
    std::string text;
    if (s.solves("h")) text += fmt::format("dh {:.3g} km", last.correction(index_h));
    if (s.solves("bias"))
        text += fmt::format("{}dbT {:.3g} mrad", text.empty() ? "" : ", ", last.correction(index_bias));
    if (s.solves_vector()) {
        text += fmt::format("{}|dr| {:.3g} km, |dv| {:.3g} m/s", text.empty() ? "" : ", ",
                            last.correction.segment<3>(index_vector).norm(),
                            1000.0 * last.correction.segment<3>(index_vector + 3).norm());
    }
    return text;
}

}  // namespace

ObservabilityCheck observability(const State& state, const std::vector<double>& leverages,
                                 const QualityLimits& limits) {
    ObservabilityCheck c;
    c.min_share = limits.min_mark_share;
    c.max_correlation = limits.max_correlation;
    c.min_leverage = limits.min_mark_leverage;
    const std::vector<int> idx = state.solved_indices();
    if (idx.empty() || !state.covariance.allFinite()) return c;
    c.tested = true;
    double weakest = 0.0;
    for (const int i : idx) {
        const double p0 = state.covariance_without_marks(i, i);
        // No a priori information: all the information there is comes from the marks.
        const double share = p0 > 0.0 ? 1.0 - state.covariance(i, i) / p0 : 1.0;
        c.shares.push_back({i, share});
        if (c.weakest < 0 || share < weakest) {
            c.weakest = i;
            weakest = share;
        }
    }
    for (std::size_t a = 0; a < idx.size(); ++a) {
        for (std::size_t b = a + 1; b < idx.size(); ++b) {
            const double rho = state.correlation_at(idx[a], idx[b]);
            if (c.correlated_a < 0 || std::fabs(rho) > std::fabs(c.correlation)) {
                c.correlated_a = idx[a];
                c.correlated_b = idx[b];
                c.correlation = rho;
            }
        }
    }
    for (const double g : leverages) {
        if (g > 0.0) ++c.marks_used;
        if (g >= limits.min_mark_leverage) ++c.marks_with_weight;
        c.marks_information += g;
    }
    for (const ObservabilityCheck::Share& share : c.shares)
        c.share_passed = c.share_passed && share.share >= c.min_share;
    c.correlation_passed = !(std::fabs(c.correlation) > c.max_correlation);
    c.marks_passed = leverages.empty() || c.marks_with_weight >= static_cast<int>(idx.size());
    return c;
}

std::vector<std::string> observability_reasons(const ObservabilityCheck& c, const State& state,
                                               const std::vector<geometry::Horizon>& horizons) {
    std::vector<std::string> out;
    if (!c.tested || c.passed()) return out;
    if (!c.marks_passed) {
        out.push_back(fmt::format(
            "only {} of the {} marks used carry weight (a leverage w A P A' of {} or more; together they "
            "give {:.3g} of the information of one parameter): a mark of K near 0 is no mark, so the marks "
            "do not determine the {} parameters solved for; give the marks their K (1 for a standard mark)",
            c.marks_with_weight, c.marks_used, short_number(c.min_leverage), c.marks_information,
            c.shares.size()));
    }
    bool near = false, far = false;
    for (const geometry::Horizon h : horizons) (h == geometry::Horizon::near ? near : far) = true;
    const std::string other_horizon = near && !far   ? "far-horizon marks (every mark here is near-horizon)"
                                      : far && !near ? "near-horizon marks (every mark here is far-horizon)"
                                                     : "marks at other ranges or on the other horizon";
    for (const ObservabilityCheck::Share& share : c.shares) {
        if (share.share >= c.min_share) continue;
        const int i = share.index;
        const double sigma = state.sigma_at(i);
        const double sigma0 = std::sqrt(std::fmax(state.covariance_without_marks(i, i), 0.0));
        const std::string unit = state_parameters()[static_cast<std::size_t>(i)].unit;
        std::string how;
        if (is_vector(i)) {
            how =
                "solve without the vector (SOLVE H BIAS, the vector considered), add marks that see it, or "
                "give VECSIGMA/VECCOV the sigmas the vector really has";
        } else {
            how = fmt::format(
                "solve without {} (a SOLVE card without {}, holding it at its a priori), add {}, "
                "or tighten its a priori",
                symbol_of(i), i == index_h ? "H" : "BIAS", other_horizon);
        }
        out.push_back(fmt::format(
            "the marks do not determine {}: they give {:.2g} % of its information, under the {:g} % bar (its "
            "sigma {:.6g} {} against {:.6g} {} before the marks), so {} is the a priori's, not the marks'; "
            "{}",
            symbol_of(i), 100.0 * std::fmax(share.share, 0.0), 100.0 * c.min_share, sigma, unit, sigma0, unit,
            symbol_of(i), how));
    }
    if (!c.correlation_passed) {
        const int a = c.correlated_a, b = c.correlated_b;
        const bool horizon_pair = !is_vector(a) && !is_vector(b);
        out.push_back(fmt::format(
            "the marks do not separate {} from {}: they are correlated at {:+.5f}, beyond {:g}, so the marks "
            "determine only a combination of the two; {}",
            symbol_of(a), symbol_of(b), c.correlation, c.max_correlation,
            horizon_pair
                ? "add " + other_horizon + ", solve without one of them, or give it an a priori sigma"
                : std::string("add marks of other stars and ranges, or give the vector VECSIGMA/VECCOV "
                              "sigmas")));
    }
    return out;
}

// The largest hyperbolic excess speed of a CSM: leaving the Earth (translunar injection leaves
// an Apollo CSM bound, or under 1 km/s of excess for a fast transfer) and reaching the Moon (an
// approach from the Earth at about 1 km/s).
constexpr double max_excess_earth_km_s = 4.0, max_excess_moon_km_s = 1.8;

std::vector<std::string> vector_hints(const astro::CsmVector& vector, bool velocity_keyed,
                                      const std::optional<astro::Matrix6>& covariance,
                                      const std::string& covariance_source) {
    std::vector<std::string> out;
    if (covariance) {
        const Eigen::Matrix<double, 6, 1> sigma = covariance->diagonal().cwiseMax(0.0).cwiseSqrt();
        const double position = sigma.head<3>().maxCoeff(), velocity = sigma.tail<3>().maxCoeff();
        if (position > 1000.0) {
            out.push_back(
                fmt::format("{} gives the CSM vector a position sigma of {:g} km: its positions are in km "
                            "(0.5 = 500 m), and "
                            "no CSM vector is known that poorly; was it keyed in metres?",
                            covariance_source, position));
        }
        if (velocity > 1.0) {
            out.push_back(fmt::format(
                "{} gives the CSM vector a velocity sigma of {:g} km/s = {:g} m/s: its velocities are in "
                "km/s "
                "(0.0005 km/s = 0.5 m/s), and no CSM vector is known that poorly; was it keyed in m/s?",
                covariance_source, velocity, 1000.0 * velocity));
        }
    }
    if (velocity_keyed) {
        const double gm =
            vector.central_body == astro::Body::moon ? constants::gm_moon_km3_s2 : constants::gm_earth_km3_s2;
        const double r = vector.brcs.r_km.norm(), v = vector.brcs.v_km_s.norm();
        const double escape = std::sqrt(2.0 * gm / r), circular = std::sqrt(gm / r);
        const bool moon = vector.central_body == astro::Body::moon;
        const char* body = moon ? "Moon" : "Earth";
        // The hyperbolic excess speed: what the CSM would keep far from the body.
        const double excess = std::sqrt(std::fmax(v * v - escape * escape, 0.0));
        const double max_excess = moon ? max_excess_moon_km_s : max_excess_earth_km_s;
        if (r > 0.0 && excess > max_excess) {
            out.push_back(fmt::format(
                "the VECTOR's velocity, {:.4g} km/s at {:.0f} km from the {}, would leave the {} at {:.3g} "
                "km/s "
                "(its hyperbolic excess speed; an Apollo CSM's is under {:g} km/s): is VELOCITY in e.r./hour "
                "(keyed in km/s it is 1.77 times too fast)?",
                v, r, body, body, excess, max_excess));
        } else if (r > 0.0 && v < 0.05 * circular) {
            out.push_back(fmt::format(
                "the VECTOR's velocity, {:.4g} km/s at {:.0f} km from the {}, is {:.2g} of the circular "
                "speed "
                "there ({:.4g} km/s): a CSM nearly at rest; is VELOCITY in e.r./hour (keyed in e.r./s it is "
                "3600 times too slow)?",
                v, r, body, v / circular, circular));
        }
    }
    return out;
}

std::string short_number(double v) {
    std::string text = fmt::format("{:g}", v);
    // 1e-06 -> 1e-6
    const std::size_t e = text.find('e');
    if (e != std::string::npos) {
        std::size_t digits = e + 1;
        if (digits < text.size() && (text[digits] == '-' || text[digits] == '+')) {
            if (text[digits] == '+')
                text.erase(digits, 1);
            else
                ++digits;
        }
        while (digits + 1 < text.size() && text[digits] == '0') text.erase(digits, 1);
    }
    return text;
}

std::string convergence_tolerances(const Solution& solution) {
    return tolerance_text(solution);
}

Verdict assess(const Solution& solution, const QualityContext& context, const QualityLimits& limits) {
    Verdict v;
    if (solution.failure) return v;
    const State& s = solution.state();
    const char* body = context.body == astro::Body::moon ? "Moon" : "Earth";
    if (!solution.converged) {
        v.reasons.push_back(fmt::format(
            "the estimate has not converged: the last correction ({}) is above the tolerance ({}); ask for "
            "more ITERATIONS",
            correction_text(solution), tolerance_text(solution)));
    }
    v.observability = observability(solution.state(), solution.leverages, limits);
    const int marks_with_weight = solution.leverages.empty() ? solution.final_iteration().statistics.used
                                                             : v.observability.marks_with_weight;
    v.residual_scale = residual_scale(solution, marks_with_weight, limits);
    if (!v.residual_scale.passed) {
        const ResidualScaleCheck& c = v.residual_scale;
        if (c.too_large()) {
            v.reasons.push_back(fmt::format(
                "the residuals are far above the sextant's sigma SC: S = {:.6g} for {} degrees of "
                "freedom, chi-square "
                "p = {:.2g} < {:.2g} (the residuals are about {:.3g} times SC / sqrt(K))",
                c.cost, c.dof, c.p, limits.p_min, std::sqrt(c.cost / c.dof)));
        } else {
            v.reasons.push_back(fmt::format(
                "the residuals are far below the sextant's sigma SC: S = {:.6g} for {} degrees of freedom, "
                "chi-square P(S or less) = {:.2g} < {:.2g} (the residuals are about {:.3g} times SC / "
                "sqrt(K)): "
                "SC or the a priori sigmas are overstated (SC in CDU counts, not mrad?), and the a priori "
                "then "
                "outweighs the marks",
                c.cost, c.dof, c.p_lower, limits.p_min, std::sqrt(std::fmax(c.cost, 0.0) / c.dof)));
        }
    }
    v.leave_one_out = leave_one_out(solution, limits);
    if (!v.leave_one_out.passed) {
        const LeaveOneOutCheck& c = v.leave_one_out;
        v.reasons.push_back(fmt::format(
            "{} is {:.3g} sigma off the fit of the other marks (leave-one-out), above the limit "
            "of {:.3g} sigma for "
            "{} marks: a blunder the fit absorbed? (an EDIT card leaves such marks out)",
            mark_name(context, c.mark), c.largest_t, c.limit, solution.final_iteration().statistics.used));
    }
    v.bounds = bounds(solution, context, limits);
    if (!v.bounds.h_passed) {
        v.reasons.push_back(
            fmt::format("h = {:.4g} km is outside the {}'s range of sighted horizons, {:g} to {:g} km",
                        s.h_km(), body, v.bounds.h_min_km, v.bounds.h_max_km));
    }
    if (!v.bounds.bias_passed) {
        v.reasons.push_back(fmt::format("|bT| = {:.4g} mrad is more than a working sextant's {:g} mrad",
                                        std::fabs(s.bias_mrad()), v.bounds.max_abs_bias_mrad));
    }
    if (!v.bounds.range_passed) {
        v.reasons.push_back(mark_name(context, v.bounds.farthest_mark) + ": the CSM is " +
                            grouped(v.bounds.farthest_km) + " km from the " + body +
                            ", outside cislunar space (" + grouped(v.bounds.max_range_km) +
                            " km): are the POSITION and VELOCITY cards in e.r. and e.r./hour?");
    }
    v.field_of_view = field_of_view(solution, context, limits);
    if (!v.field_of_view.passed) {
        const FieldOfViewCheck& c = v.field_of_view;
        v.reasons.push_back(fmt::format(
            "{} mark{} of method 2 {} the star outside the sextant's field: {} is {:.3g} deg out of the "
            "measurement plane (SFOV), more than the {:g} deg half of the 1.8 deg field, so the star marked "
            "was not that one: are the shaft angle and the IMU gimbal angles that mark's?",
            c.outside, c.outside == 1 ? "" : "s", c.outside == 1 ? "has" : "have",
            mark_name(context, c.worst_mark), c.worst_deg, c.max_abs_sfov_deg));
    }
    v.other_failure = !v.reasons.empty();
    // A hint on the input makes the solution suspect, but is no failed check of the answer: an
    // answer the marks do not determine stays UNDETERMINED.
    for (const std::string& hint : context.input_hints) v.reasons.push_back(hint);
    for (std::string& reason : observability_reasons(v.observability, solution.state(), context.horizons))
        v.reasons.push_back(std::move(reason));
    v.undetermined = v.observability.tested && !v.observability.passed();
    v.suspect = !v.reasons.empty();
    return v;
}

SolutionStatus solution_status(const Solution& solution, const Verdict& verdict) {
    switch (solution.failure_kind) {
        case estimation::FailureKind::no_marks_used:
            return SolutionStatus::no_marks_used;
        case estimation::FailureKind::too_few_marks:
            return SolutionStatus::too_few_marks;
        case estimation::FailureKind::singular:
        case estimation::FailureKind::non_finite:
            return SolutionStatus::stopped;
        case estimation::FailureKind::none:
            break;
    }
    if (solution.failure) return SolutionStatus::stopped;
    if (!solution.converged) return SolutionStatus::not_converged;
    // A wrong input (residuals far off, h out of bounds) first: it also spoils the information.
    if (verdict.undetermined && !verdict.other_failure) return SolutionStatus::undetermined;
    return verdict.suspect ? SolutionStatus::suspect : SolutionStatus::converged;
}

const char* to_string(SolutionStatus status) {
    switch (status) {
        case SolutionStatus::converged:
            return "CONVERGED";
        case SolutionStatus::not_converged:
            return "NOT CONVERGED";
        case SolutionStatus::undetermined:
            return "UNDETERMINED";
        case SolutionStatus::suspect:
            return "SUSPECT";
        case SolutionStatus::no_marks_used:
            return "NO MARKS USED";
        case SolutionStatus::too_few_marks:
            return "TOO FEW MARKS";
        case SolutionStatus::stopped:
            return "STOPPED";
    }
    return "STOPPED";
}

}  // namespace starhorizon::processing
