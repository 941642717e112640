#pragma once
/// @file inputs.hpp
/// What a front end reads: telling a scenario from a deck (`plan` takes either), and the files a
/// command reads besides the ones it is given, which no output may overwrite.

#include <cstddef>
#include <string>

namespace starhorizon::deck {
struct Deck;
}

namespace starhorizon::frontend {

class Outputs;

/// What a file given to `plan` is.
enum class InputKind {
    deck,      ///< card images (docs/deck-format.md)
    scenario,  ///< JSON (docs/scenario-format.md)
};

/// The white space an input may begin with before its first card or its JSON object: far beyond
/// any deck's blank lines or any scenario's indentation, and little to read.
inline constexpr std::size_t max_leading_space_bytes = 1000000;

/// A scenario when its first byte that is not white space is '{', else a deck (an empty file
/// too: the deck reader says it is empty). Reads no more than max_leading_space_bytes.
/// @throws Error(io) when the file cannot be read; Error(bad_input) when its first
///     max_leading_space_bytes bytes are all white space ("x: the first 1000000 bytes are white
///     space: neither a deck nor a scenario").
InputKind input_kind(const std::string& path);

/// The bundled data every command may read (the star catalog, the SPK excerpt and its
/// provenance: every file of the stars/ and ephemeris/ folders of each folder data_folders()
/// searches, the build's, the installed tree's, the Python package's, STARHORIZON_DATA_DIR's),
/// as inputs.
void add_bundled_inputs(Outputs& outputs);

/// A deck's inputs: its file, the SPK file its EPHEMERIS card names, the trajectory file its
/// TRAJECTORY card names, and the bundled data.
void add_deck_inputs(Outputs& outputs, const std::string& path, const deck::Deck& deck);

/// A scenario's inputs: its file, the trajectory file its "trajectory" names, and the bundled data.
void add_scenario_inputs(Outputs& outputs, const std::string& path, const deck::Deck& scenario_deck);

/// An SPK file and its provenance file (beside it, as astro::provenance_of finds it).
void add_spk_inputs(Outputs& outputs, const std::string& what, const std::string& path);

}  // namespace starhorizon::frontend
