#pragma once
// Internal: the pieces of the deck reader that know nothing about particular cards: splitting a
// line into a keyword and fields, reading one field as a number, an integer, a word or a time,
// and collecting every problem of a deck into one message (docs/deck-format.md, "Errors").
// Not installed.

#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace starhorizon::deck::detail {

/// The most columns a card may have.
inline constexpr std::size_t max_card_columns = 80;

/// The most hour digits a card time may have (999999 h is 114 years), and the limit of a
/// card time, 1000000 h (s), which a time of six hour digits may round up to.
inline constexpr std::size_t max_hour_digits = 6;
inline constexpr double max_clock_s = 1e6 * 3600.0;

/// Every problem found in an input, turned into one message at the end: one line per problem,
/// sorted by card number (deck-level problems last), in the order found within a card; the first
/// max_listed of them, then one line "and N more problems". Both readers collect into one: the
/// deck reader names cards and fields, the scenario reader JSON key paths (at()).
class Problems {
public:
    explicit Problems(std::string source) : source_(std::move(source)) {}

    /// "SOURCE: what" (the deck as a whole).
    void deck(const std::string& what);
    /// "SOURCE: card N (KEYWORD): what" (the whole card).
    void card(int card, std::string_view keyword, const std::string& what);
    /// "SOURCE: card N, field K (name): what".
    void field(int card, int field, std::string_view name, const std::string& what);
    /// "SOURCE: card N: what" or, with a column, "SOURCE: card N, column C: what" (the line
    /// itself, before it is split into fields).
    void line(int card, int column, const std::string& what);
    /// "SOURCE: location: what" ("SOURCE: what" for an empty location): a place that is not a card
    /// (a scenario's JSON key path), listed with the problems of `sort_key` (as a card number: 0
    /// after every other) in the order found.
    void at(int sort_key, std::string_view location, const std::string& what);

    /// The problems a message lists at most.
    static constexpr std::size_t max_listed = 100;

    [[nodiscard]] bool empty() const { return count_ == 0; }
    [[nodiscard]] std::size_t count() const { return count_; }
    /// All problems, one a line, sorted; no trailing newline.
    [[nodiscard]] std::string message() const;

private:
    struct Problem {
        int card = 0;           // 0: the deck as a whole (sorted after every card)
        std::size_t order = 0;  // when it was found
        std::string text;
    };
    void add(int card, std::string text);
    // Keeps the max_listed first problems in message order: memory stays bounded however many
    // problems a deck has (the dropped ones are all after those kept).
    void trim();
    std::string source_;
    std::vector<Problem> problems_;
    std::size_t count_ = 0;
};

/// A card split at blanks: its keyword (upper case), its fields, and the text after the keyword.
struct CardFields {
    int number = 0;
    std::string keyword;
    std::vector<std::string_view> fields;
    std::string_view rest;  ///< everything after the keyword, without surrounding blanks
};

/// Splits a card at blanks. `line` must outlive the result.
CardFields split_card(int number, std::string_view line);

/// The first byte of a line that a card may not hold (TAB, another control byte, DEL or a byte
/// >= 0x80), as its 0-based index, or npos.
std::size_t first_bad_byte(std::string_view line);

/// A card time hhh:mm:ss.sss as keyed.
struct ClockReading {
    double clock_s = 0.0;   ///< hours * 3600 + minutes * 60 + seconds, negative with a '-'
    bool negative = false;  ///< keyed with a leading '-'
};

/// Reads a card time: an optional '-', 1 to 6 hour digits, ':', two minute digits 00-59, ':',
/// two second digits 00-59 with an optional '.' and fraction digits. On failure returns nullopt
/// and sets `why` to what is wrong (to follow the quoted field).
std::optional<ClockReading> parse_clock(std::string_view text, std::string& why);

/// Reads the fields of one card, reporting each bad field to Problems. Field numbers count from
/// 1 after the keyword; every reader returns nullopt when the field is bad (already reported).
class FieldReader {
public:
    FieldReader(const CardFields& card, Problems& problems) : card_(card), problems_(problems) {}

    [[nodiscard]] std::size_t count() const { return card_.fields.size(); }
    [[nodiscard]] std::string_view raw(int k) const {
        return card_.fields.at(static_cast<std::size_t>(k - 1));
    }

    /// Whether the card has one of the field counts `allowed`; if not, reports
    /// "N fields, expected ... (usage)".
    bool expect_count(std::initializer_list<std::size_t> allowed, std::string_view usage);

    /// A finite decimal number filling the field.
    std::optional<double> number(int k, std::string_view name);
    /// A decimal integer filling the field.
    std::optional<long> integer(int k, std::string_view name);
    /// One of `words` (compared case-insensitively), returned in upper case.
    std::optional<std::string> word(int k, std::string_view name,
                                    std::initializer_list<std::string_view> words);
    /// A card time hhh:mm:ss.sss (the sign is checked by the caller, who knows the time base).
    std::optional<ClockReading> time(int k, std::string_view name);

    /// Reports "'raw' why" for field k unless `ok`; returns ok.
    bool require(bool ok, int k, std::string_view name, const std::string& why);
    /// Reports "'raw' why" for field k unless `why` is empty (a deck_values check); returns
    /// whether it is.
    bool check(int k, std::string_view name, const std::string& why) {
        return require(why.empty(), k, name, why);
    }
    /// Reports "'raw' why" for field k.
    void error(int k, std::string_view name, const std::string& why);
    /// Reports "what" for the whole card.
    void card_error(const std::string& what);

private:
    const CardFields& card_;
    Problems& problems_;
};

/// What is wrong with a file that begins with a UTF-8 byte-order mark (bytes EF BB BF), which
/// neither reader takes (a deck is ASCII, a scenario JSON, RFC 8259 §8.1): the same words from both.
inline std::string byte_order_mark_problem() {
    return "the file begins with a UTF-8 byte-order mark (bytes EF BB BF): decks and scenarios are read "
           "without one; save the file without it";
}

/// A number for a message: up to `digits` significant digits, as %g writes it.
std::string format_for_message(double value, int digits = 6);

/// A file a deck or scenario names (EPHEMERIS, TRAJECTORY, "trajectory"): as given when it is
/// absolute or there is no folder, else relative to the deck's or scenario's folder.
std::string resolved_path(const std::string& folder, std::string_view path);

}  // namespace starhorizon::deck::detail
