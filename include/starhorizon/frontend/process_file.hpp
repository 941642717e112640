#pragma once
/// @file process_file.hpp
/// A deck file processed in one call, as `starhorizon process` processes it: the deck read
/// (docs/deck-format.md), every batch processed (docs/model.md §2), the report formatted
/// (docs/model.md §8) and, if asked, the JSON (docs/json-schema.md). The entry point of a program
/// that processes decks; starhorizon/starhorizon.hpp includes it, and brings its names into the
/// namespace starhorizon (starhorizon::process_file).
/// @see share/doc/starhorizon/deck-format.md, share/doc/starhorizon/model.md §2, §8,
///     share/doc/starhorizon/json-schema.md

#include <cstddef>
#include <string>
#include <vector>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/quality.hpp"

namespace starhorizon::frontend {

/// What process_file formats, and how it processes.
struct ProcessFileOptions {
    bool report = true;  ///< format the line-printer report (ProcessedDeck::report)
    bool json = false;   ///< format the JSON (ProcessedDeck::json), `starhorizon process --json`'s
    /// The report's and the JSON's layout: lines a page, the NROT flag (deg).
    output::ReportOptions format;
    /// How the deck is processed: `ephemeris`, the solar-system ephemeris (null: the deck's
    /// EPHEMERIS file, else the bundled DE440 excerpt); `predictor`, the predictor's settings;
    /// `progress`, called after each iteration of each estimate.
    processing::ProcessOptions processing;
};

/// One solution of a processed deck and its verdict: a line of the report's SUMMARY. The numbers
/// are the final iterate's (for a solution that stopped, the last iterate it reached).
struct SolutionSummary {
    std::size_t batch_index = 0;  ///< into ProcessedDeck::deck.batches and result.batches
    std::string batch;            ///< the batch's name (its BATCH card)
    estimation::Method method = estimation::Method::trunnion;  ///< 1 trunnion, 2 line of sight
    /// CONVERGED (take it), NOT CONVERGED or SUSPECT (solved, but reject it as it is), NO MARKS
    /// USED, TOO FEW MARKS or STOPPED (no solution); processing::to_string spells it.
    processing::SolutionStatus status = processing::SolutionStatus::stopped;
    double h_km = 0.0;             ///< the horizon altitude h (km)
    double sigma_h_km = 0.0;       ///< its sigma (km)
    double bias_mrad = 0.0;        ///< the trunnion bias bT (mrad)
    double sigma_bias_mrad = 0.0;  ///< its sigma (mrad)
    double rho = 0.0;              ///< the correlation of h and bT
    /// Why it is suspect, a sentence a failed check (the JSON's suspect_reasons); or, for no
    /// solution, why the estimate stopped.
    std::vector<std::string> reasons;
    /// Solved, converged, and every quality check passed.
    [[nodiscard]] bool accepted() const { return status == processing::SolutionStatus::converged; }
};

/// A processed deck file: the deck, everything computed, and its formatted outputs.
struct ProcessedDeck {
    deck::Deck deck;                   ///< the deck as read
    processing::ProcessResult result;  ///< every batch: its solutions, verdicts, ONBOARD replay
    std::string report;                ///< the report, `starhorizon process`'s ("" unless asked)
    std::string json;                  ///< the JSON, `starhorizon process --json`'s ("" unless asked)
    /// The CLI's exit status for it: done (0), not_solved (3: a batch not processed or an
    /// estimate not solved; the report says why), suspect (5: solved, but a solution or an
    /// ONBOARD replay is suspect). verdict_line(status) is the CLI's line for it.
    ExitStatus status = ExitStatus::done;
    /// Every solution, batch by batch, method 1 first: what the report's SUMMARY lists.
    [[nodiscard]] std::vector<SolutionSummary> solutions() const;
};

/// Reads the deck file at `path` (its stars from the bundled catalog and its STAR and STARVEC
/// cards, its relative EPHEMERIS path from the deck's folder), processes every batch, and formats
/// what `options` asks for. A batch that cannot be solved is a result, not an error: its solutions'
/// status and ProcessedDeck::status say so, and the report why.
/// @param[in] path     the deck (docs/deck-format.md)
/// @param[in] options  the outputs to format, the ephemeris, the predictor settings, progress
/// @throws Error(io) when the deck, or the bundled data (data_files.hpp), cannot be read;
///     Error(bad_input) for a deck that breaks a rule (the message names the file, the card and
///     the field) or an EPHEMERIS file that cannot be read or is corrupted. The CLI's status for
///     it is exit_status_for(e.code()), 2, and the line it prints the message.
ProcessedDeck process_file(const std::string& path, const ProcessFileOptions& options = {});

}  // namespace starhorizon::frontend

namespace starhorizon {
using frontend::process_file;
using frontend::ProcessedDeck;
using frontend::ProcessFileOptions;
using frontend::SolutionSummary;
}  // namespace starhorizon
