// The verdict on a solution (quality.hpp; docs/model.md, "Verdicts").

#include "starhorizon/processing/quality.hpp"

#include <cmath>

#include <fmt/format.h>
#include <boost/math/special_functions/erf.hpp>
#include <boost/math/special_functions/gamma.hpp>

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

ResidualScaleCheck residual_scale(const Solution& s, const QualityLimits& limits) {
    ResidualScaleCheck c;
    const Iteration& last = s.final_iteration();
    c.cost = last.statistics.cost;
    c.dof = last.statistics.used + s.prior_informed - solved_count(s);
    if (c.dof < 1) return c;
    c.tested = true;
    // The upper tail Q(dof/2, S/2) of the chi-square distribution; 0 for an S far in the tail.
    c.p = boost::math::gamma_q(0.5 * c.dof, 0.5 * std::fmax(c.cost, 0.0));
    c.passed = c.p >= limits.p_min;
    return c;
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
    v.residual_scale = residual_scale(solution, limits);
    if (!v.residual_scale.passed) {
        const ResidualScaleCheck& c = v.residual_scale;
        v.reasons.push_back(
            fmt::format("the residuals are far above the sextant's sigma SC: S = {:.6g} for {} degrees of "
                        "freedom, chi-square "
                        "p = {:.2g} < {:.2g} (the residuals are about {:.3g} times SC / sqrt(K))",
                        c.cost, c.dof, c.p, limits.p_min, std::sqrt(c.cost / c.dof)));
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

}  // namespace starhorizon::processing
