// Processes a deck of star-horizon sightings with the starhorizon library, in one call, and
// prints each solution's horizon altitude h and trunnion bias bT, their sigmas and its verdict:
// what `starhorizon process DECK --json FILE` puts in batches[].solutions[] (the tests compare
// the two, number for number).
//
// Usage: process_deck [DECK]   (default: the bundled decks/apollo8-translunar.deck)
// Exit status: as `starhorizon process`'s: 0 every solution accepted, 2 a deck that cannot be
// read or breaks a rule, 3 a batch not solved, 5 solved but suspect.
//
// Build: with the project (build/bin/process_deck), or against an installed starhorizon, since
// examples/ is a CMake project of its own too:
//   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/opt/starhorizon
//   cmake --build build-examples && build-examples/process_deck
#include <cstdio>
#include <exception>
#include <string>

#include <starhorizon/starhorizon.hpp>

namespace sh = starhorizon;

int main(int argc, char** argv) try {
    // The bundled decks are installed with the library's data (PREFIX/share/starhorizon/decks).
    const std::string deck = argc > 1 ? argv[1] : sh::astro::data_file("decks/apollo8-translunar.deck");

    // One call reads the deck, processes every batch and formats the report. This program prints
    // its own lines, so it asks for no report (options.json = true would give the JSON text).
    sh::ProcessFileOptions options;
    options.report = false;
    const sh::ProcessedDeck processed = sh::process_file(deck, options);

    // One line a solution, as the report's SUMMARY lists them. A solution to take is CONVERGED
    // (accepted()); SUSPECT and NOT CONVERGED ones are solved but to be rejected as they are,
    // and the reasons say why; NO MARKS USED, TOO FEW MARKS and STOPPED are no solution.
    for (const sh::SolutionSummary& s : processed.solutions()) {
        std::printf("%s method %d: %s h %.17g +- %.17g km, bT %.17g +- %.17g mrad\n", s.batch.c_str(),
                    static_cast<int>(s.method), sh::processing::to_string(s.status), s.h_km, s.sigma_h_km,
                    s.bias_mrad, s.sigma_bias_mrad);
        for (const std::string& reason : s.reasons) std::printf("    %s\n", reason.c_str());
    }
    // A batch that could not be processed at all (a mark outside the ephemeris, ...) has none.
    for (const sh::processing::BatchRun& run : processed.result.batches) {
        if (run.error)
            std::printf("%s: %s\n", processed.deck.batches[run.batch_index].name.c_str(), run.error->c_str());
    }
    return static_cast<int>(processed.status);
} catch (const sh::Error& e) {
    // The message names the file, the card and the field; the code, what kind of failure it is.
    std::fprintf(stderr, "process_deck: %s\n", e.what());
    return static_cast<int>(sh::frontend::exit_status_for(e.code()));
} catch (const std::exception& e) {
    std::fprintf(stderr, "process_deck: internal error: %s\n", e.what());
    return static_cast<int>(sh::frontend::ExitStatus::internal);
}
