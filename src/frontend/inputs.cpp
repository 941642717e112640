#include "starhorizon/frontend/inputs.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/frontend/outputs.hpp"

namespace starhorizon::frontend {

namespace fs = std::filesystem;

namespace {

/// The bundled data's folders that hold what the library reads (data_files.hpp).
constexpr const char* bundled_subfolders[] = {"stars", "ephemeris"};

/// The files of a bundled folder looked at, at most: data/ holds a handful.
constexpr std::size_t max_bundled_files = 1000;

std::string file_name(const std::string& path) {
    const std::size_t slash = path.find_last_of('/');
    return slash == std::string::npos ? path : path.substr(slash + 1);
}

}  // namespace

InputKind input_kind(const std::string& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) throw Error(ErrorCode::io, "cannot read '" + path + "': it is a folder");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "cannot read '" + path + "': " + std::strerror(errno));
    std::vector<char> block(1 << 16);
    std::size_t seen = 0;
    while (seen < max_leading_space_bytes) {
        const std::size_t want = std::min(block.size(), max_leading_space_bytes - seen);
        in.read(block.data(), static_cast<std::streamsize>(want));
        const auto got = static_cast<std::size_t>(in.gcount());
        const auto first = std::find_if(block.begin(), block.begin() + static_cast<std::ptrdiff_t>(got),
                                        [](char c) { return !std::isspace(static_cast<unsigned char>(c)); });
        if (first != block.begin() + static_cast<std::ptrdiff_t>(got)) {
            return *first == '{' ? InputKind::scenario : InputKind::deck;
        }
        seen += got;
        if (got < want) {
            if (in.bad()) throw Error(ErrorCode::io, "error reading '" + path + "': " + std::strerror(errno));
            return InputKind::deck;  // all white space, or empty: the deck reader says so
        }
    }
    throw Error(ErrorCode::bad_input, file_name(path) + ": the first " +
                                          std::to_string(max_leading_space_bytes) +
                                          " bytes are white space: neither a deck nor a scenario");
}

void add_bundled_inputs(Outputs& outputs) {
    for (const std::string& folder : astro::data_folders()) {
        for (const char* sub : bundled_subfolders) {
            std::error_code ec;
            fs::directory_iterator it(fs::path(folder) / sub, ec), end;
            for (std::size_t n = 0; !ec && it != end && n < max_bundled_files; it.increment(ec), ++n) {
                std::error_code type_ec;
                if (it->is_regular_file(type_ec)) outputs.input("the bundled data file", it->path().string());
            }
        }
    }
}

void add_deck_inputs(Outputs& outputs, const std::string& path, const deck::Deck& deck) {
    outputs.input("the deck", path);
    if (deck.ephemeris_path) outputs.input("the deck's EPHEMERIS file", *deck.ephemeris_path);
    if (deck.trajectory_path) outputs.input("the deck's TRAJECTORY file", *deck.trajectory_path);
    add_bundled_inputs(outputs);
}

void add_scenario_inputs(Outputs& outputs, const std::string& path, const deck::Deck& scenario_deck) {
    outputs.input("the scenario", path);
    if (scenario_deck.trajectory_path)
        outputs.input("the scenario's trajectory file", *scenario_deck.trajectory_path);
    add_bundled_inputs(outputs);
}

void add_spk_inputs(Outputs& outputs, const std::string& what, const std::string& path) {
    outputs.input(what, path);
    // Its provenance: beside it, its extension replaced (astro/data_check.hpp, Provenance).
    outputs.input("its provenance file", fs::path(path).replace_extension(".provenance").string());
}

}  // namespace starhorizon::frontend
