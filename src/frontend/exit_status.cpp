#include "starhorizon/frontend/exit_status.hpp"

#include <algorithm>
#include <new>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon::frontend {

namespace {

constexpr ErrorCode all_codes[] = {
    ErrorCode::invalid_argument,      ErrorCode::non_finite_input, ErrorCode::vehicle_inside_body,
    ErrorCode::star_along_radius,     ErrorCode::star_occulted,    ErrorCode::degenerate_geometry,
    ErrorCode::trunnion_out_of_range, ErrorCode::gimbal_lock,      ErrorCode::not_converged,
    ErrorCode::singular_matrix,       ErrorCode::bad_input,        ErrorCode::io,
};

}  // namespace

ExitStatus exit_status_for(ErrorCode code) noexcept {
    return code == ErrorCode::bad_input || code == ErrorCode::io ? ExitStatus::bad_input
                                                                 : ExitStatus::internal;
}

ExitStatus exit_status_for_code(std::string_view name) noexcept {
    if (name == "usage") return ExitStatus::usage;
    for (const ErrorCode code : all_codes) {
        if (to_string(code) == name) return exit_status_for(code);
    }
    return ExitStatus::internal;
}

ExitStatus exit_status_for(const processing::ProcessResult& result) noexcept {
    if (!result.ok()) return ExitStatus::not_solved;
    if (result.suspect()) return ExitStatus::suspect;
    return ExitStatus::done;
}

ExitStatus exit_status_for_prediction(const processing::ProcessResult& result) noexcept {
    const bool predicted =
        std::none_of(result.batches.begin(), result.batches.end(),
                     [](const processing::BatchRun& run) { return run.error.has_value(); });
    return predicted ? ExitStatus::done : ExitStatus::not_solved;
}

ExitStatus exit_status_for(const analysis::PlanResult& plan) noexcept {
    const bool planned =
        std::none_of(plan.solutions.begin(), plan.solutions.end(),
                     [](const analysis::PlannedSolution& s) { return s.failure.has_value(); });
    if (!planned) return ExitStatus::not_solved;
    // Marks that would not determine what is solved: the plan says so, as the verdict would.
    const bool determined =
        std::all_of(plan.solutions.begin(), plan.solutions.end(),
                    [](const analysis::PlannedSolution& s) { return s.undetermined.empty(); });
    return determined ? ExitStatus::done : ExitStatus::suspect;
}

ExitStatus exit_status_for(const analysis::MonteCarloResult& result) noexcept {
    const auto& s = result.solutions;
    if (s.empty() || std::any_of(s.begin(), s.end(), [](const auto& x) { return x.runs < 2; }))
        return ExitStatus::not_solved;
    return std::all_of(s.begin(), s.end(), [](const auto& x) { return x.consistent(); })
               ? ExitStatus::done
               : ExitStatus::suspect;
}

std::string_view verdict_line(ExitStatus status) noexcept {
    switch (status) {
        case ExitStatus::not_solved:
            return "a batch could not be solved (see the report)";
        case ExitStatus::suspect:
            return "solved, but a solution or an ONBOARD replay is suspect (see the report's quality checks)";
        default:
            return "";
    }
}

Failure failure_of(const std::exception_ptr& error) noexcept {
    Failure f;
    try {
        try {
            std::rethrow_exception(error);
        } catch (const UsageError& e) {
            f.status = ExitStatus::usage;
            f.code = "usage";
            f.message = std::string("starhorizon: ") + e.what();
        } catch (const Error& e) {
            f.status = exit_status_for(e.code());
            f.code = std::string(to_string(e.code()));
            f.message = e.what();
        } catch (const std::bad_alloc&) {
            f.out_of_memory = true;
            f.code = "internal";
            f.message = "starhorizon: out of memory";
        } catch (const std::exception& e) {
            f.code = "internal";
            f.message = std::string("starhorizon: internal error: ") + e.what();
        } catch (...) {
            f.code = "internal";
            f.message = "starhorizon: internal error: an exception of unknown type";
        }
    } catch (...) {
        // Making the message failed too (out of memory): the fixed one, if even that can be made.
        f.status = ExitStatus::internal;
        f.out_of_memory = true;
        try {
            f.code = "internal";
            f.message = "starhorizon: out of memory";
        } catch (...) {
            // no memory for even these strings: the flag alone
        }
    }
    return f;
}

}  // namespace starhorizon::frontend
