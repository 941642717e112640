// libFuzzer target for the scenario reader (make fuzz; docs/scenario-format.md).
//
// read_scenario gets arbitrary bytes. A starhorizon::Error of code bad_input is the expected
// answer to bad input; another code, any other exception escaping (a raw nlohmann exception), a
// crash, a hang or an AddressSanitizer/UndefinedBehaviorSanitizer report is a finding. A
// scenario that reads must give a deck that write_deck writes and read_deck reads: its cards,
// and a mark for each planned sighting (a made-up angle: the simulator's geometry is not run).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/error.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& detail) {
    std::fprintf(stderr, "fuzz_scenario: %s\n%s\n", what, detail.c_str());
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const starhorizon::astro::StarCatalog catalog = starhorizon::astro::StarCatalog::bundled();
    const std::string text(reinterpret_cast<const char*>(data), size);
    starhorizon::deck::Scenario scenario;
    try {
        scenario = starhorizon::deck::read_scenario(text, "fuzz.json", catalog);
    } catch (const starhorizon::Error& e) {
        if (e.code() != starhorizon::ErrorCode::bad_input)
            finding("an error that is not bad_input", e.what());
        return 0;
    }
    starhorizon::deck::Deck deck = scenario.deck;
    for (const starhorizon::deck::ScenarioBatch& sb : scenario.batches) {
        starhorizon::deck::Batch batch = sb.batch;
        for (const starhorizon::deck::PlannedSighting& p : sb.sightings) {
            starhorizon::deck::Mark m;
            m.time = {p.clock_s, deck.times, 0.0};
            m.star = p.star == "AUTO" ? "01" : p.star;
            m.horizon = p.horizon;
            m.trunnion_rad = 0.5;
            m.weight = p.weight;
            if (batch.methods != starhorizon::deck::MethodSelection::trunnion) {
                m.optics = starhorizon::deck::OpticsReadout{1.0, {0.1, 0.2, 0.3}};
            }
            batch.marks.push_back(m);
        }
        std::stable_sort(batch.marks.begin(), batch.marks.end(),
                         [](const auto& a, const auto& b) { return a.time.clock_s < b.time.clock_s; });
        deck.batches.push_back(batch);
    }
    std::string cards;
    try {
        cards = starhorizon::deck::write_deck(deck);
    } catch (const starhorizon::Error& e) {
        finding("write_deck refused the deck of a scenario read_scenario accepted", e.what());
    }
    try {
        (void)starhorizon::deck::read_deck(cards, "fuzz.deck", catalog);
    } catch (const starhorizon::Error& e) {
        finding("read_deck refused the deck of a scenario read_scenario accepted",
                std::string(e.what()) + "\n" + cards);
    }
    return 0;
}
