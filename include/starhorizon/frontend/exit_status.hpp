#pragma once
/// @file exit_status.hpp
/// What a command's outcome means to its caller, the same for every front end (the CLI, the
/// Python package's `python -m starhorizon` and its StarhorizonError.exit_status): the exit
/// statuses, and the one line a failure prints (README, "The command line", Exit status).

#include <exception>
#include <string>
#include <string_view>

#include "starhorizon/error.hpp"

namespace starhorizon::processing {
struct ProcessResult;
}  // namespace starhorizon::processing
namespace starhorizon::analysis {
struct PlanResult;
struct MonteCarloResult;
}  // namespace starhorizon::analysis

namespace starhorizon::frontend {

/// The exit statuses of a command.
enum class ExitStatus : int {
    done = 0,        ///< done, every solution passed its quality checks
    usage = 1,       ///< bad command line (an output that is an input or another output, ...)
    bad_input = 2,   ///< bad input (deck, scenario, data files, option values), or an unwritable output
    not_solved = 3,  ///< a batch could not be solved (the report says why)
    internal = 4,    ///< internal error (out of memory included)
    suspect = 5,     ///< solved, but a solution or an ONBOARD replay is suspect (the report says why)
};

/// A command line the command cannot carry out as asked (exit status 1): an option value that
/// is not what the option takes, an output that is an input or another output. An Error whose
/// code is invalid_argument; failure_of() tells it from the others by its type.
class UsageError : public Error {
public:
    explicit UsageError(const std::string& message) : Error(ErrorCode::invalid_argument, message) {}
};

/// An error's exit status: 2 for bad_input and io (the user's input, a file), 4 otherwise.
ExitStatus exit_status_for(ErrorCode code) noexcept;

/// The exit status of a code's name: an ErrorCode's ("bad_input", ...), "usage" (1) or
/// "internal" (4); 4 for a name it does not know.
ExitStatus exit_status_for_code(std::string_view name) noexcept;

/// A processed deck: 3 when a batch was not processed or an estimate not solved
/// (ProcessResult::ok()), else 5 when a solution or an ONBOARD replay is suspect, else 0.
ExitStatus exit_status_for(const processing::ProcessResult& result) noexcept;

/// The states of a deck's marks (`ephem`): 3 when a batch could not be predicted, else 0.
ExitStatus exit_status_for_prediction(const processing::ProcessResult& result) noexcept;

/// A plan: 3 when a batch could not be planned, else 5 when its marks would not determine what
/// a batch solves (PlannedSolution::undetermined), else 0.
ExitStatus exit_status_for(const analysis::PlanResult& plan) noexcept;

/// A Monte Carlo: 3 when a batch and method has fewer than 2 successful runs (no statistics),
/// else 5 when one is not consistent, else 0.
ExitStatus exit_status_for(const analysis::MonteCarloResult& result) noexcept;

/// The line a front end prints on standard error for a result that is not done (3 or 5; "" for
/// the other statuses), without the program's name.
std::string_view verdict_line(ExitStatus status) noexcept;

/// What an exception means to a front end.
struct Failure {
    ExitStatus status = ExitStatus::internal;
    /// The code's name: "usage" (a UsageError), an ErrorCode's name (an Error), "internal"
    /// (any other exception, std::bad_alloc included).
    std::string code;
    /// The line printed on standard error, whole: an Error's message as it is (it names its
    /// source: "x.deck: card 17, ..."); "starhorizon: " before a UsageError's; for any other
    /// exception "starhorizon: internal error: " and its what(), or "starhorizon: out of memory".
    std::string message;
    /// The exception is a std::bad_alloc.
    bool out_of_memory = false;
};

/// The failure an exception is (std::current_exception() in a catch block). Never throws: when
/// even its message cannot be made, a fixed one.
Failure failure_of(const std::exception_ptr& error) noexcept;

}  // namespace starhorizon::frontend
