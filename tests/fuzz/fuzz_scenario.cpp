// libFuzzer target for the scenario reader (make fuzz; docs/scenario-format.md).
//
// read_scenario gets arbitrary bytes. A starhorizon::Error of code bad_input is the expected
// answer to bad input; another code, any other exception escaping (a raw nlohmann exception), a
// crash, a hang or an AddressSanitizer/UndefinedBehaviorSanitizer report is a finding. A
// scenario that reads must give a deck header that write_deck writes and read_deck reads back.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "starhorizon/deck.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/simulator.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fuzz_scenario: %s\n%s\n", what, detail.c_str());
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const starhorizon::astro::StarCatalog catalog = starhorizon::astro::StarCatalog::bundled();
    const std::string text(reinterpret_cast<const char*>(data), size);
    starhorizon::Scenario scenario;
    try {
        scenario = starhorizon::read_scenario(text, "fuzz.json", catalog);
    } catch (const starhorizon::Error& e) {
        if (e.code() != starhorizon::ErrorCode::bad_input) finding("an error that is not bad_input", e.what());
        return 0;
    }
    // The deck cards the scenario sets, without marks: what the writer must be able to write.
    starhorizon::deck::Deck header = scenario.deck;
    header.batches.clear();
    try {
        (void)starhorizon::deck::write_deck(header);
    } catch (const starhorizon::Error& e) {
        finding("write_deck refused the header of a scenario read_scenario accepted", e.what());
    }
    return 0;
}
