// One rule for an SPK file's header, whoever reads it: `check-ephemeris` (check_ephemeris) refuses
// every file the processor refuses when a deck's EPHEMERIS card names it, with the same message,
// and the names in a file's header (its internal file name, the segments' names) come out as
// printable text, so that no report or JSON copies raw bytes (a campaign on f23eb49 found 144
// header flips check-ephemeris passed and process refused, and a non-ASCII byte in the internal
// name that made the JSON writer throw).
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "astro/synthetic_spk.hpp"
#include "starhorizon/astro/data_check.hpp"
#include "starhorizon/astro/data_files.hpp"
#include "starhorizon/astro/spk.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/output/data_check_output.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/process.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace fs = std::filesystem;
using sh::test::TempDir;

namespace {

const auto& catalog = sh::test::bundled_catalog;

std::vector<unsigned char> bundled_bytes() {
    std::ifstream in(sh::astro::data_file("ephemeris/de440-1960-2040.bsp"), std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::int32_t int32_at(const std::vector<unsigned char>& b, std::size_t at) {
    std::uint32_t u = 0;
    for (int i = 3; i >= 0; --i) u = (u << 8U) | b.at(at + static_cast<std::size_t>(i));  // little-endian
    return static_cast<std::int32_t>(u);
}

// The byte offsets of the bundled file's header fields (docs in starhorizon/astro/spk.hpp): the
// internal file name, and of segment i's summary its six integers and its name.
constexpr std::size_t internal_name_at = 16;
std::size_t summary_record_at(const std::vector<unsigned char>& b) {
    return (static_cast<std::size_t>(int32_at(b, 76)) - 1) * 1024;  // FWARD
}
std::size_t summary_integers_at(const std::vector<unsigned char>& b, std::size_t segment) {
    return summary_record_at(b) + 24 + segment * 40 + 16;  // NEXT, PREV, NSUM; then 5 words a summary
}
std::size_t segment_name_at(const std::vector<unsigned char>& b, std::size_t segment) {
    return summary_record_at(b) + 1024 + segment * 40;
}

// A deck that processes with the bundled file, in `folder`, its EPHEMERIS card naming `spk` there.
sh::deck::Deck deck_naming(const std::string& spk, const TempDir& folder) {
    std::ifstream in(fs::path(STARHORIZON_SOURCE_DIR) / "tests" / "decks" / "good" / "translunar-earth.deck");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string optics = "OPTICS NOTE\n";
    text.replace(text.find(optics), optics.size(), optics + "EPHEMERIS " + spk + "\n");
    return sh::deck::read_deck(text, "flip.deck", catalog(),
                               fs::path(folder.path(spk)).parent_path().string());
}

// What process says of the deck's file: "" when it opens it.
std::string process_says(const sh::deck::Deck& deck) {
    try {
        (void)sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog(), deck));
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        return e.what();
    }
    return "";
}

// What check-ephemeris says of a file: "" when it passes.
std::string check_says(const std::string& spk) {
    try {
        (void)sh::astro::check_ephemeris(spk);
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        return e.what();
    }
    return "";
}

}  // namespace

TEST(SpkHeader, CheckEphemerisRefusesWhatProcessRefusesInItsWords) {
    const std::vector<unsigned char> bundled = bundled_bytes();
    const TempDir dir;
    const std::string spk = dir.path("flip.bsp");
    const sh::deck::Deck deck = deck_naming("flip.bsp", dir);
    ASSERT_EQ(deck.ephemeris_path, spk);
    const std::string card = "flip.deck: card " + std::to_string(deck.ephemeris_card) + " (EPHEMERIS): ";
    dir.write("flip.bsp", bundled);
    ASSERT_EQ(process_says(deck), "");
    ASSERT_EQ(check_says(spk), "");
    // Each byte of the target, centre and type of each of the four segments, flipped.
    const char* const fields[] = {"target", "centre", "frame", "type"};
    int flips = 0;
    for (std::size_t segment = 0; segment < 4; ++segment) {
        for (const std::size_t field : {0U, 1U, 3U}) {
            for (std::size_t byte = 0; byte < 4; ++byte) {
                SCOPED_TRACE("segment " + std::to_string(segment + 1) + ", " + fields[field] + ", byte " +
                             std::to_string(byte));
                std::vector<unsigned char> flipped = bundled;
                flipped.at(summary_integers_at(bundled, segment) + 4 * field + byte) ^= 0xFFU;
                dir.write("flip.bsp", flipped);
                const std::string processed = process_says(deck);
                const std::string checked = check_says(spk);
                ASSERT_FALSE(checked.empty())
                    << "check-ephemeris passed a file process refuses: " << processed;
                EXPECT_EQ(card + checked, processed);
                ++flips;
            }
        }
    }
    EXPECT_EQ(flips, 48);
}

TEST(SpkHeader, NamesWithBytesThatAreNotPrintableAsciiComeOutAsText) {
    std::vector<unsigned char> bytes = bundled_bytes();
    bytes.at(internal_name_at + 3) = 0xE9;  // "NIO2SPK" -> "NIO\xE9SPK"
    bytes.at(segment_name_at(bytes, 0) + 3) = 0x01;
    bytes.at(segment_name_at(bytes, 1) + 3) = 0xFF;
    const TempDir dir;
    const std::string spk = dir.write("names.bsp", bytes);

    const sh::astro::SpkFile file(spk, {});
    EXPECT_EQ(file.internal_name(), "NIO\\xE9SPK");
    EXPECT_EQ(file.summaries().at(0).name, "DE-\\x01440LE-0440");
    EXPECT_EQ(file.summaries().at(1).name, "DE-\\xFF440LE-0440");

    // check-ephemeris: its report and its JSON (nlohmann's dump refuses invalid UTF-8).
    const sh::astro::EphemerisCheck check = sh::astro::check_ephemeris(spk);
    std::string json;
    ASSERT_NO_THROW(json = sh::output::ephemeris_check_json(check));
    EXPECT_NE(json.find("DE-\\\\xFF440LE-0440"), std::string::npos);
    EXPECT_NE(sh::output::format_ephemeris_check(check).find("'DE-\\x01440LE-0440'"), std::string::npos);

    // process: the report's and the JSON's ephemeris description.
    const sh::deck::Deck deck = deck_naming("names.bsp", dir);
    const sh::processing::ProcessResult result =
        sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog(), deck));
    EXPECT_NE(result.ephemeris_description.find("'NIO\\xE9SPK'"), std::string::npos)
        << result.ephemeris_description;
    std::ostringstream out;
    ASSERT_NO_THROW(sh::output::write_json(out, deck, result));
    for (const char c : out.str())
        ASSERT_LT(static_cast<unsigned char>(c), 0x80U) << "a raw byte in the JSON";
}
