#pragma once
/// @file outputs.hpp
/// The outputs of a command (the CLI's, `python -m starhorizon report`'s HTML page): every file
/// is written whole or not at all, never over one of the command's inputs or another of its
/// outputs, and one command's outputs are published together (README, "The command line").
///
/// A command declares its inputs and outputs, checks them before it computes anything, then
/// hands each output a writer. Files are written to a temporary file in their own folder
/// (".NAME.XXXXXX") and renamed into place only when every output has been written; standard
/// output is written after the files, and a failure to write it is an error like any other. An
/// output is refused (UsageError, naming both) when it is an input or another output, compared
/// by file identity (device and inode), so a symbolic link, another spelling of the same path or
/// a shell's `>> FILE` on standard output is caught too.
///
/// Notes: the renames run with every destination folder locked (flock, in the order of the
/// folders' device and inode numbers), so two commands that write the same files publish one
/// whole set or the other, never a mix; the termination signals are held back during them. A
/// termination signal (SIGINT, SIGTERM, SIGHUP, SIGPIPE, ...) that arrives while the outputs are
/// written removes the temporary files, then ends the process as the signal would have (where
/// the program left the signal's default action: a Python interpreter keeps its own SIGINT).

#include <functional>
#include <iosfwd>
#include <string>
#include <utility>
#include <vector>

namespace starhorizon::frontend {

class Outputs {
public:
    using Writer = std::function<void(std::ostream&)>;

    /// An input the command reads (a deck, a scenario, an SPK file): no output may be it.
    /// `what` names it in messages ("the deck", "the scenario"); an empty `path` is ignored.
    void input(const std::string& what, const std::string& path);

    /// An output: `option` names it ("--json"), `path` is a file, "-" for standard output, or
    /// "" for none. The primary output (the report) goes to standard output when `path` is ""
    /// and no other output is "-".
    void output(const std::string& option, const std::string& path, Writer writer);
    void primary(const std::string& option, const std::string& path, Writer writer);

    /// Refuses outputs that are inputs, other outputs, or a second standard output.
    /// @throws UsageError naming both.
    void check() const;

    /// Writes every output (files to temporary files, then standard output), then renames the
    /// files into place. On any failure (a writer that throws included) nothing is renamed, the
    /// temporary files are removed, and the exception goes on; a file that cannot be written is
    /// Error(io) saying which output and why (the errno text).
    void write_all();

private:
    struct Output {
        std::string option;
        std::string path;  // "-": standard output
        Writer writer;
        bool primary = false;
    };
    std::vector<std::pair<std::string, std::string>> inputs_;  // what, path
    std::vector<Output> outputs_;
};

/// Removes the temporary files of every write_all() in progress. Async-signal-safe (it only
/// unlinks): for a signal handler or a terminate handler.
void remove_pending_files() noexcept;

/// For a program (the CLI): std::terminate (an exception that escaped a noexcept function, such
/// as a std::bad_alloc thrown while a destructor frees a large tree) removes the pending
/// temporary files, prints the failure as failure_of() words it ("starhorizon: out of memory"),
/// and exits with status 4 instead of aborting.
void install_terminate_handler();

}  // namespace starhorizon::frontend
