#pragma once
// Internal: a JSON writer that streams, for outputs too large to build as one nlohmann::json
// tree (a 100,000-mark deck's report is 300 MB as a tree, 60 MB as text). It writes what
// nlohmann::json::dump(1) writes, byte for byte, when keys come in sorted order: write_object()
// merges the small values of an object, held as a json object (sorted), with the large ones,
// written by generators, in that order. Not installed.

#include <algorithm>
#include <functional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace starhorizon::detail {

class JsonStream {
public:
    explicit JsonStream(std::ostream& out) : out_(out) {}

    void begin_object() { open('{', true); }
    void end_object() { close('}'); }
    void begin_array() { open('[', false); }
    void end_array() { close(']'); }

    /// The key of the next member of the object being written.
    void key(const std::string& k) {
        element();
        out_ << nlohmann::json(k).dump() << ": ";
        after_key_ = true;
    }

    /// A whole value: a member's after key(), an element of an array, or the document.
    void value(const nlohmann::json& v) {
        element();
        const std::string text = v.dump(1);
        if (stack_.empty()) {
            out_ << text;
            return;
        }
        // dump(1) indents from column 0: shift every line after the first by the depth (a JSON
        // string holds no raw line break, so every '\n' is the layout's).
        const std::string indent(stack_.size(), ' ');
        std::size_t start = 0;
        for (std::size_t nl = text.find('\n'); nl != std::string::npos; nl = text.find('\n', start)) {
            out_.write(text.data() + start, static_cast<std::streamsize>(nl + 1 - start));
            out_ << indent;
            start = nl + 1;
        }
        out_.write(text.data() + start, static_cast<std::streamsize>(text.size() - start));
    }

    using Generator = std::function<void(JsonStream&)>;

    /// A generator of an array: `write(stream, item)` for each of `items`, which must outlive it
    /// (it is called within the write_object() it is given to).
    template <class Items, class Write>
    static Generator array_of(const Items& items, Write write) {
        return [&items, write](JsonStream& s) {
            s.begin_array();
            for (const auto& item : items) write(s, item);
            s.end_array();
        };
    }

    /// An object whose small members are in `small` and whose large ones each generator writes
    /// (a value, or a begin/end pair), all in sorted key order, as nlohmann's objects are.
    void write_object(const nlohmann::json& small,
                      const std::vector<std::pair<std::string, Generator>>& large) {
        std::vector<std::string> keys;
        for (auto it = small.begin(); it != small.end(); ++it) keys.push_back(it.key());
        for (const auto& [k, generator] : large) keys.push_back(k);
        std::sort(keys.begin(), keys.end());
        begin_object();
        for (const std::string& k : keys) {
            key(k);
            const auto generator =
                std::find_if(large.begin(), large.end(), [&](const auto& g) { return g.first == k; });
            if (generator != large.end()) {
                generator->second(*this);
            } else {
                value(small.at(k));
            }
        }
        end_object();
    }

private:
    struct Level {
        bool object = false;
        bool empty = true;
    };

    // Before an element (a key in an object, a value in an array): the comma and the layout.
    void element() {
        if (after_key_) {  // the value of a member: on the key's line
            after_key_ = false;
            return;
        }
        if (stack_.empty()) return;
        Level& level = stack_.back();
        out_ << (level.empty ? "\n" : ",\n") << std::string(stack_.size(), ' ');
        level.empty = false;
    }
    void open(char bracket, bool object) {
        element();
        out_ << bracket;
        stack_.push_back({object, true});
    }
    void close(char bracket) {
        const bool empty = stack_.back().empty;
        stack_.pop_back();
        if (!empty) out_ << '\n' << std::string(stack_.size(), ' ');
        out_ << bracket;
    }

    std::ostream& out_;
    std::vector<Level> stack_;
    bool after_key_ = false;
};

}  // namespace starhorizon::detail
