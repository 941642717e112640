// The strict deck reader (docs/deck-format.md): every card is checked, every problem of the deck
// is collected, and one Error(bad_input) lists them all.
//
// The reader makes one pass over the cards. Deck cards all come before the first BATCH card, so
// at that card the deck's header is complete: its times can be converted to TT and each mark's
// time converted as it is read. What can only be checked once everything is read (missing
// cards, batch limits, duplicate times) is checked at the end of each batch and of the deck.
// This file: lines, keywords and placement, the end of the deck, and the public functions.

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <GeographicLib/Constants.hpp>

#include "deck/deck_reader.hpp"
#include "starhorizon/error.hpp"
#include "util/text.hpp"

namespace starhorizon::deck {

namespace detail {

const std::map<std::string, DeckReader::CardKind>& DeckReader::card_kinds() {
    static const std::map<std::string, CardKind> kinds = {
        {"TITLE", {Section::deck, false, &DeckReader::title}},
        {"DATE", {Section::deck, false, &DeckReader::date}},
        {"LIFTOFF", {Section::deck, false, &DeckReader::liftoff}},
        {"TIMES", {Section::deck, false, &DeckReader::times}},
        {"BRCS", {Section::deck, false, &DeckReader::brcs}},
        {"ERADIUS", {Section::deck, false, &DeckReader::eradius}},
        {"UT1UTC", {Section::deck, false, &DeckReader::ut1utc}},
        {"EPHEMERIS", {Section::deck, false, &DeckReader::ephemeris}},
        {"TRAJECTORY", {Section::deck, false, &DeckReader::trajectory}},
        {"OPTICS", {Section::deck, false, &DeckReader::optics}},
        {"VECTOR", {Section::deck, false, &DeckReader::vector}},
        {"POSITION", {Section::deck, false, &DeckReader::position}},
        {"VELOCITY", {Section::deck, false, &DeckReader::velocity}},
        {"REFSMMAT", {Section::deck, true, &DeckReader::refsmmat}},
        {"VECSIGMA", {Section::deck, false, &DeckReader::vecsigma}},
        {"VECCOV", {Section::deck, true, &DeckReader::veccov}},
        {"STAR", {Section::deck, true, &DeckReader::star}},
        {"STARVEC", {Section::deck, true, &DeckReader::starvec}},
        {"BATCH", {Section::batch, true, &DeckReader::batch}},
        {"BODY", {Section::batch, false, &DeckReader::body}},
        {"ELLIPSOID", {Section::batch, false, &DeckReader::ellipsoid}},
        {"APRIORI", {Section::batch, false, &DeckReader::apriori}},
        {"SIGMA", {Section::batch, false, &DeckReader::sigma}},
        {"ITERATIONS", {Section::batch, false, &DeckReader::iterations}},
        {"METHOD", {Section::batch, false, &DeckReader::method}},
        {"LIMITS", {Section::batch, false, &DeckReader::limits}},
        {"EDIT", {Section::batch, false, &DeckReader::edit}},
        {"SOLVE", {Section::batch, false, &DeckReader::solve}},
        {"ONBOARD", {Section::batch, false, &DeckReader::onboard}},
        {"OBS", {Section::batch, true, &DeckReader::obs}},
        {"MARK", {Section::batch, true, &DeckReader::machine_mark}},
    };
    return kinds;
}

// ---------------------------------------------------------------------------------------------
// Lines and cards

void LineSplitter::bytes(std::string_view chunk) {
    for (const char c : chunk) {
        if (reader_.stopped()) return;
        if (c == '\n') {
            emit();
            continue;
        }
        if (c == '\0') {  // no text file holds a NUL: hand the line over now, and the reader stops
            nul_at_ = length_;
            emit();
            return;
        }
        if (kept_.size() <= max_card_columns) kept_.push_back(c);
        last_ = c;
        ++length_;
        any_ = true;
    }
}

void LineSplitter::end() {
    if (any_ && !reader_.stopped()) emit();
}

void LineSplitter::emit() {
    // A CR before the LF is the line end of a CR LF file, not part of the card.
    if (length_ > 0 && last_ == '\r') {
        if (kept_.size() == length_) kept_.pop_back();
        --length_;
    }
    reader_.line(kept_, length_, nul_at_);
    kept_.clear();
    length_ = 0;
    nul_at_ = std::string::npos;
    last_ = '\0';
    any_ = false;
}

Deck DeckReader::read(std::string_view text) {
    if (text.size() > max_deck_bytes) {
        too_large();
    } else {
        LineSplitter lines(*this);
        lines.bytes(text);
        lines.end();
    }
    return finish();
}

void DeckReader::too_large() {
    problems_.deck("the deck is larger than " + std::to_string(max_deck_bytes / 1000000) +
                   " MB: no deck is that long (a million marks fill 50 MB); reading stopped");
    stop();
}

Deck DeckReader::finish() {
    if (!stopped_) {
        if (!header_done_) finish_header();
        if (in_batch()) finish_batch();
        finish_deck();
        check_meaning();
    }
    if (!problems_.empty()) throw Error(ErrorCode::bad_input, problems_.message());
    return std::move(deck_);
}

void DeckReader::line(std::string_view kept, std::size_t length, std::size_t nul_at) {
    if (stopped_) return;
    const int number = static_cast<int>(deck_.cards.size()) + 1;
    if (deck_.cards.size() >= max_deck_cards) {
        problems_.deck("the deck has more than " + std::to_string(max_deck_cards) +
                       " cards: no deck is that long; reading stopped");
        stop();
        return;
    }
    deck_.cards.push_back({number, std::string(kept.substr(0, std::min(kept.size(), max_card_columns)))});
    if (nul_at != std::string::npos) {
        // Text never holds a NUL: this is a binary file, and every line of it would be an error.
        problems_.line(number, static_cast<int>(nul_at + 1),
                       "byte 0x00 (NUL): this is not a text file, and a deck is a text file of card images; "
                       "reading stopped");
        stop();
        return;
    }
    read_line(number, kept, length);
}

void DeckReader::read_line(int number, std::string_view line, std::size_t length) {
    if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) {
        problems_.line(number, 1, byte_order_mark_problem() + "; reading stopped");
        stop();
        return;
    }
    const std::string_view trimmed = text::trim(line);
    const bool blank = trimmed.empty();
    const bool comment = !trimmed.empty() && trimmed.front() == '*';
    if (!any_card_ && !comment && !trimmed.empty() && (trimmed.front() == '{' || trimmed.front() == '[')) {
        problems_.deck("this is JSON, not a deck of cards (its first card begins with '" +
                       std::string(1, trimmed.front()) +
                       "'): a scenario is read by 'starhorizon simulate', 'montecarlo' and 'plan'");
        stop();
        return;
    }
    if (!comment && !blank) any_card_ = true;
    const std::size_t bad = detail::first_bad_byte(line);
    const bool too_long = length > detail::max_card_columns;
    if (bad != std::string_view::npos || too_long) {
        if (!comment) {
            // Remember the keyword if it can be made out, so that no "missing card" follows.
            const std::string_view head = line.substr(0, std::min(bad, line.size()));
            const std::string keyword = detail::split_card(number, head).keyword;
            if (card_kinds().count(keyword) > 0 || keyword == "END") keywords_present_.insert(keyword);
        }
        if (bad != std::string_view::npos) {
            const auto byte = static_cast<unsigned char>(line[bad]);
            char hex[8];
            std::snprintf(hex, sizeof hex, "0x%02X", static_cast<unsigned>(byte));
            const std::string name = byte == '\t' ? " (TAB)" : byte == '\r' ? " (CR)" : "";
            problems_.line(number, static_cast<int>(bad + 1),
                           "byte " + std::string(hex) + name +
                               " is not allowed: a card holds printable ASCII characters, its fields "
                               "separated by blanks");
        } else {
            problems_.line(number, 0,
                           std::to_string(length) + " columns, more than the " +
                               std::to_string(detail::max_card_columns) + " a card may have");
        }
        return;
    }
    if (comment || blank) return;
    any_readable_ = true;
    const CardFields card = detail::split_card(number, line);
    if (end_card_ > 0) {
        problems_.card(number, card.keyword,
                       "a card after the END card (card " + std::to_string(end_card_) +
                           "): END closes the deck (only comments and blank lines may follow)");
        return;
    }
    if (card.keyword == "END") {
        end(card);
        return;
    }
    dispatch(card);
}

void DeckReader::end(const CardFields& card) {
    keywords_present_.insert("END");
    end_card_ = card.number;
    if (!card.fields.empty()) {
        problems_.card(card.number, "END",
                       "END takes no fields (" + std::to_string(card.fields.size()) + " given)");
    }
}

void DeckReader::dispatch(const CardFields& card) {
    const auto& kinds = card_kinds();
    const auto it = kinds.find(card.keyword);
    if (it == kinds.end()) {
        problems_.card(card.number, card.keyword, "'" + card.keyword + "' is not a card keyword");
        return;
    }
    keywords_present_.insert(card.keyword);
    if (!check_placement(card, it->second)) return;
    FieldReader f(card, problems_);
    (this->*(it->second.handler))(card, f);
}

bool DeckReader::check_placement(const CardFields& card, const CardKind& kind) {
    if (card.keyword == "BATCH") return true;
    if (kind.section == Section::deck && in_batch()) {
        problems_.card(card.number, card.keyword,
                       "a deck card after the first BATCH card (card " +
                           std::to_string(deck_.batches.front().card) +
                           "): deck cards come before the batches");
        return false;
    }
    if (kind.section == Section::batch && !in_batch()) {
        problems_.card(card.number, card.keyword,
                       "a batch card before the first BATCH card: " + card.keyword + " belongs to a batch");
        return false;
    }
    if (kind.repeatable) return true;
    auto& first = in_batch() ? batch_states_.back().first_card : first_deck_card_;
    const auto [it, added] = first.emplace(card.keyword, card.number);
    if (!added) {
        const std::string where =
            in_batch() ? " in " + batch_label(deck_.batches.back(), batch_states_.back()) : std::string();
        problems_.card(card.number, card.keyword,
                       "a second " + card.keyword + " card" + where + " (the first is card " +
                           std::to_string(it->second) + ")");
        return false;
    }
    return true;
}

// ---------------------------------------------------------------------------------------------
// The end of the deck

void DeckReader::finish_deck() {
    if (!any_card_) {
        problems_.deck("the deck is empty: it has no cards other than comments and blank lines");
        return;
    }
    if (any_readable_) {
        if (!present("DATE"))
            problems_.deck("no DATE card: the GMT date of time zero is needed to read the card times");
        if (!present("VECTOR") && !present("TRAJECTORY")) {
            problems_.deck(
                "no VECTOR card: the CSM state vector (VECTOR, POSITION and VELOCITY cards) is required, "
                "or a TRAJECTORY file that gives the CSM's states");
        }
        if (!present("BATCH")) problems_.deck("no BATCH card: a deck needs at least one batch of marks");
    }
    if (!present("VECTOR")) deck_.vector.given = false;
    if (present("TRAJECTORY")) {
        // The file gives the states: VECTOR names only the epoch of a solved vector.
        deck_.vector.state_given = false;
        for (const auto& [keyword, card] :
             {std::pair{"POSITION", position_card_}, std::pair{"VELOCITY", velocity_card_}}) {
            if (card > 0) {
                problems_.card(
                    card, keyword,
                    std::string("the TRAJECTORY file (card ") + std::to_string(deck_.trajectory_card) +
                        ") gives the CSM's states: with it, VECTOR gives only the epoch of a solved "
                        "vector, and no POSITION or VELOCITY is keyed");
            }
        }
    } else if (vector_card_ > 0) {
        const std::pair<const char*, int> followers[] = {{"POSITION", position_card_},
                                                         {"VELOCITY", velocity_card_}};
        for (const auto& [keyword, card] : followers) {
            const std::string what = std::string(keyword) == "POSITION"
                                         ? "position (x y z, e.r., BRCS)"
                                         : "velocity (vx vy vz, e.r./hour, BRCS)";
            if (!present(keyword)) {
                problems_.card(
                    vector_card_, "VECTOR",
                    std::string("no ") + keyword + " card: the CSM " + what + " must follow the VECTOR card");
            } else if (card > 0 && card < vector_card_) {
                problems_.card(card, keyword,
                               "comes before the VECTOR card (card " + std::to_string(vector_card_) +
                                   "): " + keyword + " must follow it");
            }
        }
    }
    if (any_readable_ && !present("END")) {
        problems_.deck("no END card: the deck may be truncated (every deck ends with an END card)");
    }
}

}  // namespace detail

Deck read_deck(std::string_view text, const std::string& source, const astro::StarCatalog& catalog,
               const std::string& folder) {
    return detail::DeckReader(source, catalog, folder).read(text);
}

Deck read_deck_file(const std::string& path, const astro::StarCatalog& catalog) {
    const std::filesystem::path file(path);
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec)) {
        throw Error(ErrorCode::io, "cannot read deck '" + path + "': it is a folder");
    }
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(ErrorCode::io, "cannot open deck '" + path + "': " + std::strerror(errno));
    // The file name alone names the source, so that messages are the same on every machine.
    detail::DeckReader reader(file.filename().string(), catalog, file.parent_path().string());
    // Read a block at a time and keep no more of a line than a card can hold: memory stays
    // bounded whatever the file holds (/dev/zero, a multi-gigabyte log), and reading stops at
    // the first sign that it is no deck.
    detail::LineSplitter lines(reader);
    std::vector<char> block(1 << 16);
    std::size_t total = 0;
    while (!reader.stopped() && in) {
        in.read(block.data(), static_cast<std::streamsize>(block.size()));
        const auto got = static_cast<std::size_t>(in.gcount());
        total += got;
        if (total > detail::max_deck_bytes) {
            reader.too_large();
            break;
        }
        lines.bytes(std::string_view(block.data(), got));
    }
    if (in.bad()) throw Error(ErrorCode::io, "error reading deck '" + path + "': " + std::strerror(errno));
    lines.end();
    return reader.finish();
}

double tt_of_clock(const Deck& deck, double clock_s) {
    return deck.times == TimeBase::get ? astro::tt_from_get(deck.liftoff.value().tt_s, clock_s)
                                       : astro::tt_from_gmt_clock(deck.date_zero, clock_s);
}

std::optional<EllipsoidSpec> named_ellipsoid(const std::string& name) {
    if (name == "FISCHER") {
        return EllipsoidSpec{"FISCHER", constants::fischer1960_equatorial_km,
                             constants::fischer1960_equatorial_km, constants::fischer1960_polar_km};
    }
    if (name == "WGS84") {
        const double a_km = GeographicLib::Constants::WGS84_a() / 1e3;
        return EllipsoidSpec{"WGS84", a_km, a_km, a_km * (1.0 - GeographicLib::Constants::WGS84_f())};
    }
    return std::nullopt;
}

EllipsoidSpec default_ellipsoid(astro::Body body) {
    if (body == astro::Body::moon) {
        return EllipsoidSpec{"SPHERE", constants::moon_radius_km, constants::moon_radius_km,
                             constants::moon_radius_km};
    }
    return *named_ellipsoid("FISCHER");
}

astro::StarCatalog catalog_with_user_stars(const astro::StarCatalog& base, const Deck& deck) {
    astro::StarCatalog catalog = base;
    for (const auto& s : deck.stars) catalog.add(s.star);
    return catalog;
}

}  // namespace starhorizon::deck
