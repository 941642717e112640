#pragma once
/// @file table_output.hpp
/// The tables of the `ephem` and `stars` commands, as text and as JSON (docs/json-schema.md):
/// the predicted CSM state at every mark of a processed deck, and the catalog's mean places.
/// @see share/doc/starhorizon/json-schema.md

#include <iosfwd>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/process.hpp"

namespace starhorizon::output {

/// Every mark's predicted CSM state relative to its batch's horizon body, BRCS (km, km/s):
/// card, card time, UTC, position and velocity; a batch that could not be processed says why.
/// Written to a stream as it is made (a million marks are not held as text).
void write_mark_states(std::ostream& out, const deck::Deck& deck, const processing::ProcessResult& result);
std::string format_mark_states(const deck::Deck& deck, const processing::ProcessResult& result);
/// The same as JSON, streamed: {"version", "deck", "batches": [{"name", "body", "brcs_year",
/// "states": [{"card", "time", "time_utc", "tt_s", "r_km", "v_km_s"}] or "error"}]}.
void write_mark_states_json(std::ostream& out, const deck::Deck& deck,
                            const processing::ProcessResult& result);
std::string mark_states_json(const deck::Deck& deck, const processing::ProcessResult& result);

/// The catalog's mean places at an instant in the BRCS of a Besselian year.
struct MeanPlaces {
    double brcs_year = 1970.0;
    double tt_s = 0.0;                    ///< the instant (TT s since J2000.0)
    std::vector<astro::Star> stars;       ///< in catalog order
    std::vector<Eigen::Vector3d> u_brcs;  ///< each star's mean place, BRCS (unit)
};

/// Every star of `catalog` at tt_s (space motion to the date, barycentric, no aberration),
/// rotated into the BRCS of brcs_year: u_brcs = brcs_from_gcrs(brcs_year) * u_gcrs.
MeanPlaces mean_places(const astro::StarCatalog& catalog, double brcs_year, double tt_s);

/// The mean places as the `stars` command prints them, and as JSON text: {"version",
/// "brcs_year", "date_utc", "stars": [{"code", "name", "hip", "u_brcs"}]}.
std::string format_mean_places(const MeanPlaces& places);
std::string mean_places_json(const MeanPlaces& places);

}  // namespace starhorizon::output
