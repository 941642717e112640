#pragma once
// The CLI's outputs: every file a command writes is written whole or not at all, and never over
// one of its inputs or another of its outputs (README, "The command line").
//
// A command declares its inputs and outputs, computes, then hands each output a writer. Files
// are written to a temporary file in their own folder and renamed into place only when every
// output has been written; standard output is written after the files, and a failure to write
// it is an error like any other. An output is refused (exit status 1, naming both options) when
// it is an input or another output, compared by file identity (device and inode), so a symlink
// or another spelling of the same path is caught too.

#include <functional>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace starhorizon::cli {

/// A command line whose outputs cannot be written as asked (exit status 1).
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class Outputs {
public:
    using Writer = std::function<void(std::ostream&)>;

    /// An input the command reads (a deck, a scenario, an SPK file): no output may be it.
    /// `what` names it in messages ("the deck", "--ephemeris").
    void input(const std::string& what, const std::string& path);

    /// An output: `option` names it ("--json"), `path` is a file, "-" for standard output, or
    /// "" for none. The primary output (the report) goes to standard output when `path` is ""
    /// and no other output is "-".
    void output(const std::string& option, const std::string& path, Writer writer);
    void primary(const std::string& option, const std::string& path, Writer writer);

    /// Refuses outputs that are inputs, other outputs, or a second standard output.
    /// @throws UsageError naming both options.
    void check() const;

    /// Writes every output (files to temporary files, then standard output), then renames the
    /// files into place. On any failure nothing is renamed, the temporary files are removed, and
    /// Error(io) says which output and why (the errno text).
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

}  // namespace starhorizon::cli
