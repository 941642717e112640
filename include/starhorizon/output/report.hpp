#pragma once
/// @file report.hpp
/// The processor's outputs (docs/model.md §8): the 132-column line-printer report an analyst reads, the
/// machine-readable JSON copy of everything in it (docs/json-schema.md), and a CSV of the final
/// residual table.
/// @see share/doc/starhorizon/model.md §8; share/doc/starhorizon/json-schema.md

#include <iosfwd>
#include <string>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon::output {

struct ReportOptions {
    int page_lines = 60;         ///< lines a page, header line included
    double nrot_flag_deg = 0.3;  ///< marks with |NROT| above this are flagged (docs/model.md §8)
};

/// The line-printer report: every input card echoed and numbered, the deck summary, and for each
/// batch and method the a priori block with the prefit statistics, every iteration's solution
/// and statistics, and the final per-observation table; a legend of the symbols at the end.
/// At most 132 columns; pages of `page_lines` lines, each starting with a header line.
std::string format_report(const deck::Deck& deck, const processing::ProcessResult& result,
                          const ReportOptions& options = {});
/// The same, written to a stream as it is made.
void write_report(std::ostream& out, const deck::Deck& deck, const processing::ProcessResult& result,
                  const ReportOptions& options = {});

/// Everything in the report as JSON (docs/json-schema.md), streamed: memory stays one mark's row
/// whatever the batch size. format_json returns the same text.
void write_json(std::ostream& os, const deck::Deck& deck, const processing::ProcessResult& result,
                const ReportOptions& options = {});
std::string format_json(const deck::Deck& deck, const processing::ProcessResult& result,
                        const ReportOptions& options = {});

/// The final residual table of every batch and method, one row an observation, with a header row.
std::string format_csv(const deck::Deck& deck, const processing::ProcessResult& result);

using deck::format_card_time;
using deck::format_clock;

}  // namespace starhorizon::output
