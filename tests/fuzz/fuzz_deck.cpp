// libFuzzer target for the deck reader (make fuzz; docs/deck-format.md, "Fuzzing").
//
// read_deck gets arbitrary bytes. A starhorizon::Error is the expected answer to bad input;
// anything else escaping, a crash, a hang or an AddressSanitizer/UndefinedBehaviorSanitizer
// report is a finding. A deck that reads is also written and read back: write_deck must write
// every deck read_deck accepts, the written deck must read, and writing it again must give the
// same cards (the writer's canonical form is a fixed point after one round trip).
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fuzz_deck: %s\n%s\n", what, detail.c_str());
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace deck = starhorizon::deck;
    static const starhorizon::astro::StarCatalog catalog = starhorizon::astro::StarCatalog::bundled();
    const std::string_view text(reinterpret_cast<const char*>(data), size);

    deck::Deck read;
    try {
        read = deck::read_deck(text, "fuzz.deck", catalog);
    } catch (const starhorizon::Error&) {
        return 0;  // bad input, rejected with a message: as it should be
    }

    std::string written, canonical;
    try {
        written = deck::write_deck(read);
    } catch (const starhorizon::Error& e) {
        finding("write_deck refused a deck that read_deck accepted", e.what());
    }
    try {
        canonical = deck::write_deck(deck::read_deck(written, "written.deck", catalog));
    } catch (const starhorizon::Error& e) {
        finding("the written deck does not read back", std::string(e.what()) + "\n" + written);
    }
    try {
        if (deck::write_deck(deck::read_deck(canonical, "canonical.deck", catalog)) != canonical) {
            finding("writing a deck read from written cards changed them", canonical);
        }
    } catch (const starhorizon::Error& e) {
        finding("the canonical deck does not read back", std::string(e.what()) + "\n" + canonical);
    }
    return 0;
}
