// The deck corpus: every deck in tests/decks/bad/ must fail with exactly the message of its
// NAME.expected file (all lines), and every deck in tests/decks/good/ must read and round-trip.
// Each deck is its own ctest case.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "deck_compare.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/error.hpp"
#include "support.hpp"

namespace sh = starhorizon;
namespace fs = std::filesystem;

namespace {

const fs::path decks_dir = STARHORIZON_TEST_DECKS_DIR;

const auto& catalog = sh::test::bundled_catalog;

using sh::test::slurp;
using sh::test::stems;

// A gtest name from a file stem ('-' is not allowed there).
std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
    std::string name = info.param;
    std::replace(name.begin(), name.end(), '-', '_');
    return name;
}

class BadDeck : public ::testing::TestWithParam<std::string> {};
class GoodDeck : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(BadDeck, FailsWithTheExpectedMessage) {
    const fs::path deck = decks_dir / "bad" / (GetParam() + ".deck");
    const fs::path expected_file = decks_dir / "bad" / (GetParam() + ".expected");
    ASSERT_TRUE(fs::exists(expected_file))
        << "no " << expected_file.filename() << " beside " << deck.filename()
        << ": every bad deck needs the exact message it must fail with";
    std::string expected = slurp(expected_file);
    if (!expected.empty() && expected.back() == '\n') expected.pop_back();
    try {
        sh::deck::read_deck_file(deck.string(), catalog());
        FAIL() << deck.filename() << " was read without an error";
    } catch (const sh::Error& e) {
        EXPECT_EQ(e.code(), sh::ErrorCode::bad_input);
        EXPECT_EQ(std::string(e.what()), expected);
    }
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadDeck, ::testing::ValuesIn(stems(decks_dir / "bad", ".deck")), test_name);

TEST(BadDeckCorpus, HasAtLeastThirtyDecksAndNoOrphanMessages) {
    const auto decks = stems(decks_dir / "bad", ".deck");
    EXPECT_GE(decks.size(), 30u);
    for (const auto& name : stems(decks_dir / "bad", ".expected")) {
        EXPECT_TRUE(std::binary_search(decks.begin(), decks.end(), name)) << name << ".expected has no deck";
    }
}

TEST_P(GoodDeck, ReadsAndRoundTrips) {
    const fs::path path = decks_dir / "good" / (GetParam() + ".deck");
    sh::deck::Deck deck;
    try {
        deck = sh::deck::read_deck_file(path.string(), catalog());
    } catch (const sh::Error& e) {
        FAIL() << e.what();
    }
    EXPECT_FALSE(deck.batches.empty());
    const sh::deck::Deck back = sh::deck::read_deck(sh::deck::write_deck(deck), "written.deck", catalog());
    sh::test::expect_equal_decks(deck, back);
}

INSTANTIATE_TEST_SUITE_P(Corpus, GoodDeck, ::testing::ValuesIn(stems(decks_dir / "good", ".deck")),
                         test_name);

// The example deck of docs/deck-format.md is the tested deck, word for word.
TEST(DeckFormatDoc, ExampleIsATestedDeck) {
    const std::string doc = slurp(fs::path(STARHORIZON_DOCS_DIR) / "deck-format.md");
    const std::string marker = "<!-- example-deck -->\n```text\n";
    const std::size_t start = doc.find(marker);
    ASSERT_NE(start, std::string::npos) << "no example deck in docs/deck-format.md";
    const std::size_t end = doc.find("```", start + marker.size());
    ASSERT_NE(end, std::string::npos);
    EXPECT_EQ(doc.substr(start + marker.size(), end - start - marker.size()),
              slurp(decks_dir / "good" / "two-batches-both-methods.deck"));
}

namespace {

// A message line without its source and location ("SOURCE: card N, field K (name): " and the
// other forms of docs/deck-format.md, "Errors").
std::string text_after_location(const std::string& line) {
    static const std::regex location(
        R"(^[^ :]+: (card \d+(, field \d+ \([^()]*\)| \([A-Z0-9]+\)|, column \d+)?: )?)");
    return std::regex_replace(line, location, "", std::regex_constants::format_first_only);
}

}  // namespace

// The messages docs/deck-format.md lists are the corpus's, after their location.
TEST(DeckFormatDoc, ExampleMessagesAreCorpusMessages) {
    std::set<std::string> corpus;
    for (const auto& name : stems(decks_dir / "bad", ".expected")) {
        std::istringstream lines(slurp(decks_dir / "bad" / (name + ".expected")));
        for (std::string line; std::getline(lines, line);) corpus.insert(text_after_location(line));
    }
    const std::string doc = slurp(fs::path(STARHORIZON_DOCS_DIR) / "deck-format.md");
    std::istringstream lines(doc);
    int examples = 0;
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("    flight.deck: ", 0) != 0) continue;
        ++examples;
        EXPECT_EQ(corpus.count(text_after_location(line.substr(4))), 1U) << line;
    }
    EXPECT_GE(examples, 15);
}
