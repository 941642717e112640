#pragma once
/// @file data_files.hpp
/// Where the library finds its bundled data (star catalog, JPL ephemeris excerpt, example decks).

#include <string>
#include <vector>

namespace starhorizon::astro {

/// Full path of a bundled data file `name` (e.g. "stars/apollo-navigation-stars.tsv"), from the
/// first of these folders that holds it:
///   1. $STARHORIZON_DATA_DIR, when it is set;
///   2. share/starhorizon beside the library's own file (PREFIX/lib/libstarhorizon.so ->
///      PREFIX/share/starhorizon), which moves with the installed tree;
///   3. share/starhorizon beside the running executable (PREFIX/bin -> PREFIX/share/starhorizon),
///      for a program that links the library statically.
/// No absolute path is compiled in: a build tree mirrors the install layout (build/lib,
/// build/share/starhorizon -> the source tree's data/), and an installed prefix may be moved.
/// @throws Error(io) when no folder holds it (the message lists those searched).
std::string data_file(const std::string& name);

/// The folders data_file() searches, in order.
std::vector<std::string> data_folders();

}  // namespace starhorizon::astro
