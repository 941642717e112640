#pragma once
/// @file data_check_output.hpp
/// The check of an SPK file (astro/data_check.hpp, `starhorizon check-ephemeris`) as the CLI
/// prints it, and as JSON (docs/json-schema.md).
/// @see share/doc/starhorizon/json-schema.md

#include <string>

#include "starhorizon/astro/data_check.hpp"

namespace starhorizon::output {

/// The check as a report: the file, each segment with its records and largest joins, the
/// segments not read, and the provenance's size and SHA-256 against the file's.
std::string format_ephemeris_check(const astro::EphemerisCheck& check);

/// The check as JSON text (docs/json-schema.md, `check-ephemeris`).
std::string ephemeris_check_json(const astro::EphemerisCheck& check);

}  // namespace starhorizon::output
