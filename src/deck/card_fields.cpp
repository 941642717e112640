#include "deck/card_fields.hpp"

#include <algorithm>
#include <filesystem>
#include <limits>

#include "util/text.hpp"

namespace starhorizon::deck::detail {

namespace {

bool before(int card_a, std::size_t order_a, int card_b, std::size_t order_b) {
    // Deck-level problems (card 0) after every card's.
    const auto key = [](int card) { return card == 0 ? std::numeric_limits<int>::max() : card; };
    return key(card_a) != key(card_b) ? key(card_a) < key(card_b) : order_a < order_b;
}

}  // namespace

void Problems::add(int card, std::string text) {
    problems_.push_back({card, count_++, std::move(text)});
    if (problems_.size() >= 10 * max_listed) trim();
}

void Problems::trim() {
    std::sort(problems_.begin(), problems_.end(),
              [](const Problem& a, const Problem& b) { return before(a.card, a.order, b.card, b.order); });
    if (problems_.size() > max_listed) problems_.resize(max_listed);
}

void Problems::deck(const std::string& what) {
    add(0, source_ + ": " + what);
}

void Problems::card(int card, std::string_view keyword, const std::string& what) {
    add(card, source_ + ": card " + std::to_string(card) + " (" + std::string(keyword) + "): " + what);
}

void Problems::field(int card, int field, std::string_view name, const std::string& what) {
    add(card, source_ + ": card " + std::to_string(card) + ", field " + std::to_string(field) + " (" +
                  std::string(name) + "): " + what);
}

void Problems::line(int card, int column, const std::string& what) {
    add(card, source_ + ": card " + std::to_string(card) +
                  (column > 0 ? ", column " + std::to_string(column) : std::string()) + ": " + what);
}

void Problems::at(int sort_key, std::string_view location, const std::string& what) {
    add(sort_key, source_ + ": " + (location.empty() ? "" : std::string(location) + ": ") + what);
}

std::string Problems::message() const {
    std::vector<Problem> sorted = problems_;
    std::sort(sorted.begin(), sorted.end(),
              [](const Problem& a, const Problem& b) { return before(a.card, a.order, b.card, b.order); });
    std::string out;
    for (std::size_t i = 0; i < sorted.size() && i < max_listed; ++i) {
        if (!out.empty()) out += '\n';
        out += sorted[i].text;
    }
    if (count_ > max_listed) {
        out += "\n" + source_ + ": and " + std::to_string(count_ - max_listed) +
               " more problems (the first " + std::to_string(max_listed) + " are listed)";
    }
    return out;
}

CardFields split_card(int number, std::string_view line) {
    CardFields card;
    card.number = number;
    std::size_t i = 0;
    const auto skip_blanks = [&] {
        while (i < line.size() && line[i] == ' ') ++i;
    };
    const auto token = [&] {
        const std::size_t start = i;
        while (i < line.size() && line[i] != ' ') ++i;
        return line.substr(start, i - start);
    };
    skip_blanks();
    card.keyword = text::upper(token());
    card.rest = text::trim(line.substr(i));
    while (true) {
        skip_blanks();
        if (i >= line.size()) break;
        card.fields.push_back(token());
    }
    return card;
}

std::size_t first_bad_byte(std::string_view line) {
    for (std::size_t i = 0; i < line.size(); ++i) {
        const auto c = static_cast<unsigned char>(line[i]);
        if (c < 0x20 || c >= 0x7f) return i;
    }
    return std::string_view::npos;
}

std::optional<ClockReading> parse_clock(std::string_view text, std::string& why) {
    ClockReading reading;
    std::string_view s = text;
    if (!s.empty() && s.front() == '-') {
        reading.negative = true;
        s.remove_prefix(1);
    }
    const std::size_t c1 = s.find(':');
    const std::size_t c2 = c1 == std::string_view::npos ? c1 : s.find(':', c1 + 1);
    const std::string format = "is not a time hhh:mm:ss.sss (hours, then 2-digit minutes and seconds)";
    if (c2 == std::string_view::npos || s.find(':', c2 + 1) != std::string_view::npos) {
        why = format;
        return std::nullopt;
    }
    const std::string_view hours = s.substr(0, c1);
    const std::string_view minutes = s.substr(c1 + 1, c2 - c1 - 1);
    const std::string_view seconds = s.substr(c2 + 1);
    const std::size_t dot = seconds.find('.');
    const std::string_view whole_seconds = seconds.substr(0, dot);
    const std::string_view fraction =
        dot == std::string_view::npos ? std::string_view() : seconds.substr(dot + 1);
    if (!text::all_digits(hours) || !text::all_digits(minutes) || minutes.size() != 2 ||
        !text::all_digits(whole_seconds) || whole_seconds.size() != 2 ||
        (dot != std::string_view::npos && !text::all_digits(fraction))) {
        why = format;
        return std::nullopt;
    }
    if (hours.size() > max_hour_digits) {
        why = "has more than " + std::to_string(max_hour_digits) + " hour digits";
        return std::nullopt;
    }
    long h = 0, m = 0;
    double sec = 0.0;
    text::parse_long(hours, h);
    text::parse_long(minutes, m);
    text::parse_double(seconds, sec);
    if (m > 59) {
        why = "has minutes '" + std::string(minutes) + "' outside 00-59";
        return std::nullopt;
    }
    if (!(sec < 60.0)) {  // "59.9999999999999999" rounds to 60
        why = "has seconds '" + std::string(seconds) + "' outside [00, 60)";
        return std::nullopt;
    }
    // The hours and minutes part is an exact integer; the one rounding is in adding the seconds,
    // which the writer relies on to write a time that reads back exactly.
    const double clock_s = (static_cast<double>(h) * 3600.0 + static_cast<double>(m) * 60.0) + sec;
    if (clock_s >= max_clock_s) {  // 999999:59:59.99999999 rounds to 1000000 h
        why = "is 1000000 hours or more";
        return std::nullopt;
    }
    reading.clock_s = reading.negative ? -clock_s : clock_s;
    return reading;
}

bool FieldReader::expect_count(std::initializer_list<std::size_t> allowed, std::string_view usage) {
    if (std::find(allowed.begin(), allowed.end(), count()) != allowed.end()) return true;
    std::string expected;
    std::size_t i = 0;
    for (const std::size_t n : allowed) {
        if (i > 0) expected += (i + 1 == allowed.size()) ? " or " : ", ";
        expected += std::to_string(n);
        ++i;
    }
    const std::string got = count() == 0   ? std::string("no fields")
                            : count() == 1 ? std::string("1 field")
                                           : std::to_string(count()) + " fields";
    card_error(got + ", expected " + expected + " (" + std::string(usage) + ")");
    return false;
}

std::optional<double> FieldReader::number(int k, std::string_view name) {
    double value = 0.0;
    switch (text::parse_double(raw(k), value)) {
        case text::NumberStatus::ok:
            return value;
        case text::NumberStatus::not_a_number:
            error(k, name, "is not a number");
            break;
        case text::NumberStatus::not_finite:
            error(k, name, "is not a finite number");
            break;
        case text::NumberStatus::out_of_range:
            error(k, name, "is out of the range of a double");
            break;
    }
    return std::nullopt;
}

std::optional<long> FieldReader::integer(int k, std::string_view name) {
    long value = 0;
    switch (text::parse_long(raw(k), value)) {
        case text::NumberStatus::ok:
            return value;
        case text::NumberStatus::out_of_range:
            error(k, name, "is too large for an integer");
            break;
        case text::NumberStatus::not_a_number:
        case text::NumberStatus::not_finite:
            error(k, name, "is not an integer");
            break;
    }
    return std::nullopt;
}

std::optional<std::string> FieldReader::word(int k, std::string_view name,
                                             std::initializer_list<std::string_view> words) {
    std::string value = text::upper(raw(k));
    std::string list;
    for (const auto w : words) {
        if (value == w) return value;
        list += (list.empty() ? "" : ", ") + std::string(w);
    }
    error(k, name, "is not one of " + list);
    return std::nullopt;
}

std::optional<ClockReading> FieldReader::time(int k, std::string_view name) {
    std::string why;
    auto reading = parse_clock(raw(k), why);
    if (!reading) error(k, name, why);
    return reading;
}

bool FieldReader::require(bool ok, int k, std::string_view name, const std::string& why) {
    if (!ok) error(k, name, why);
    return ok;
}

void FieldReader::error(int k, std::string_view name, const std::string& why) {
    problems_.field(card_.number, k, name, "'" + std::string(raw(k)) + "' " + why);
}

void FieldReader::card_error(const std::string& what) {
    problems_.card(card_.number, card_.keyword, what);
}

std::string format_for_message(double value, int digits) {
    return text::format_significant(value, digits);
}

std::string resolved_path(const std::string& folder, std::string_view path) {
    const std::filesystem::path file{std::string(path)};
    return (folder.empty() || file.is_absolute()) ? file.string()
                                                  : (std::filesystem::path(folder) / file).string();
}

}  // namespace starhorizon::deck::detail
