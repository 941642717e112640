#pragma once
/// @file starhorizon.hpp
/// The compiled starhorizon library (target starhorizon::starhorizon): everything a program needs
/// to process a deck. starhorizon::process_file reads a deck file, processes it and formats its
/// report (and its JSON); the result holds the deck's solutions with their verdicts, and its
/// failures throw starhorizon::Error, whose code says what the command line's exit status would
/// be (frontend::exit_status_for). examples/process_deck.cpp shows it at work.
/// @see share/doc/starhorizon/model.md, share/doc/starhorizon/deck-format.md,
///     share/doc/starhorizon/json-schema.md (installed with the library; docs/ in its sources)

#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "starhorizon/frontend/process_file.hpp"
#include "starhorizon/geometry.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/processing/solution.hpp"
#include "starhorizon/version.hpp"
