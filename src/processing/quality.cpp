// The verdict on a solution (quality.hpp; docs/model.md, "Verdicts").

#include "starhorizon/processing/quality.hpp"

#include <cmath>

#include <fmt/format.h>
#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/gamma.hpp>

namespace starhorizon {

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

int solved_count(const EstimateResult& estimate) {
    return estimate.parameters.empty() ? parameter_count : static_cast<int>(estimate.parameters.size());
}

ResidualScaleCheck residual_scale(const EstimateResult& estimate, const QualityLimits& limits) {
    ResidualScaleCheck c;
    const IterationRecord& last = estimate.final_iteration();
    const Apriori& a = estimate.apriori;
    const int prior_components = estimate.prior_informed
                                     ? *estimate.prior_informed
                                     : (a.sigma_h_km > 0.0 ? 1 : 0) + (a.sigma_bias_mrad > 0.0 ? 1 : 0);
    c.cost = last.statistics.cost;
    c.dof = last.statistics.used + prior_components - solved_count(estimate);
    if (c.dof < 1) return c;
    c.tested = true;
    // The upper tail Q(dof/2, S/2) of the chi-square distribution; 0 for an S far in the tail.
    c.p = boost::math::gamma_q(0.5 * c.dof, 0.5 * std::fmax(c.cost, 0.0));
    c.passed = c.p >= limits.p_min;
    return c;
}

LeaveOneOutCheck leave_one_out(const EstimateResult& estimate, const QualityLimits& limits) {
    LeaveOneOutCheck c;
    const std::vector<std::optional<double>> t =
        estimate.leave_one_out
            ? *estimate.leave_one_out
            : estimation::leave_one_out_residuals(estimate.final_iteration().observations, estimate.prior);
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

BoundsCheck bounds(const EstimateResult& estimate, const QualityContext& context,
                   const QualityLimits& limits) {
    BoundsCheck c;
    const Solution& s = estimate.final_iteration().solution;
    const bool moon = context.body == astro::Body::moon;
    c.h_min_km = moon ? limits.moon_h_min_km : limits.earth_h_min_km;
    c.h_max_km = moon ? limits.moon_h_max_km : limits.earth_h_max_km;
    c.h_passed = s.h_km >= c.h_min_km && s.h_km <= c.h_max_km;
    c.max_abs_bias_mrad = limits.max_abs_bias_mrad;
    c.bias_passed = std::fabs(s.bias_mrad) <= c.max_abs_bias_mrad;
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

}  // namespace

Verdict assess(const EstimateResult& estimate, const QualityContext& context, const QualityLimits& limits) {
    Verdict v;
    if (estimate.failure) return v;
    const IterationRecord& last = estimate.final_iteration();
    const Solution& s = last.solution;
    const char* body = context.body == astro::Body::moon ? "Moon" : "Earth";
    if (!estimate.converged && estimate.vector) {
        const auto k = static_cast<Eigen::Index>(estimate.vector->offset);
        v.reasons.push_back(fmt::format(
            "the estimate has not converged: the last correction (dh {:.3g} km, dbT {:.3g} mrad, |dr| {:.3g} "
            "km, "
            "|dv| {:.3g} m/s) is above the tolerance (1e-6 km, 1e-6 mrad, 1 mm, 1 um/s); ask for more "
            "ITERATIONS",
            last.correction_h_km, last.correction_bias_mrad, last.state_correction.segment<3>(k).norm(),
            1000.0 * last.state_correction.segment<3>(k + 3).norm()));
    } else if (!estimate.converged) {
        v.reasons.push_back(
            fmt::format("the estimate has not converged: the last correction (dh {:.3g} km, dbT {:.3g} mrad) "
                        "is above the "
                        "tolerance (1e-6 km, 1e-6 mrad); ask for more ITERATIONS",
                        last.correction_h_km, last.correction_bias_mrad));
    }
    v.residual_scale = residual_scale(estimate, limits);
    if (!v.residual_scale.passed) {
        const ResidualScaleCheck& c = v.residual_scale;
        v.reasons.push_back(
            fmt::format("the residuals are far above the sextant's sigma SC: S = {:.6g} for {} degrees of "
                        "freedom, chi-square "
                        "p = {:.2g} < {:.2g} (the residuals are about {:.3g} times SC / sqrt(K))",
                        c.cost, c.dof, c.p, limits.p_min, std::sqrt(c.cost / c.dof)));
    }
    v.leave_one_out = leave_one_out(estimate, limits);
    if (!v.leave_one_out.passed) {
        const LeaveOneOutCheck& c = v.leave_one_out;
        v.reasons.push_back(
            fmt::format("{} is {:.3g} sigma off the fit of the other marks (leave-one-out), above the limit "
                        "of {:.3g} sigma for "
                        "{} marks: a blunder the fit absorbed? (an EDIT card leaves such marks out)",
                        mark_name(context, c.mark), c.largest_t, c.limit, last.statistics.used));
    }
    v.bounds = bounds(estimate, context, limits);
    if (!v.bounds.h_passed) {
        v.reasons.push_back(
            fmt::format("h = {:.4g} km is outside the {}'s range of sighted horizons, {:g} to {:g} km",
                        s.h_km, body, v.bounds.h_min_km, v.bounds.h_max_km));
    }
    if (!v.bounds.bias_passed) {
        v.reasons.push_back(fmt::format("|bT| = {:.4g} mrad is more than a working sextant's {:g} mrad",
                                        std::fabs(s.bias_mrad), v.bounds.max_abs_bias_mrad));
    }
    if (!v.bounds.range_passed) {
        v.reasons.push_back(mark_name(context, v.bounds.farthest_mark) + ": the CSM is " +
                            grouped(v.bounds.farthest_km) + " km from the " + body +
                            ", outside cislunar space (" + grouped(v.bounds.max_range_km) +
                            " km): are the POSITION and VELOCITY cards in e.r. and e.r./hour?");
    }
    v.suspect = !v.reasons.empty();
    return v;
}

SolutionStatus solution_status(const EstimateResult& estimate, const Verdict& verdict) {
    switch (estimate.failure_kind) {
        case FailureKind::no_marks_used:
            return SolutionStatus::no_marks_used;
        case FailureKind::too_few_marks:
            return SolutionStatus::too_few_marks;
        case FailureKind::singular:
        case FailureKind::non_finite:
            return SolutionStatus::stopped;
        case FailureKind::none:
            break;
    }
    if (estimate.failure) return SolutionStatus::stopped;
    if (!estimate.converged) return SolutionStatus::not_converged;
    return verdict.suspect ? SolutionStatus::suspect : SolutionStatus::converged;
}

const char* to_string(SolutionStatus status) {
    switch (status) {
        case SolutionStatus::converged:
            return "CONVERGED";
        case SolutionStatus::not_converged:
            return "NOT CONVERGED";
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

}  // namespace starhorizon
