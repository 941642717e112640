// The CSM trajectory from an SPK file (trajectory_file.hpp, read_spk_trajectory): segments of
// types 2, 3, 9 and 13 of one target relative to the Earth or the Moon, frame J2000. The file
// level (file record, summaries, byte order) is the planetary reader's (daf.hpp); the segment
// layouts and SPICE's evaluation rules are in spk.hpp's file comment, "CSM trajectories".
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "astro/daf.hpp"
#include "starhorizon/astro/spk.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

using daf::describe_time;
using daf::file_prefix;
using daf::is_whole_number;
using daf::load_double;
using daf::number;
using daf::segment_prefix;
using daf::word_bytes;

constexpr int type_chebyshev_position = 2;
constexpr int type_chebyshev_state = 3;
constexpr int type_lagrange = 9;
constexpr int type_hermite = 13;

constexpr std::size_t state_words = 6;
constexpr std::size_t epoch_directory_step = 100;  // a directory entry every 100th epoch
// SPICE's limits (its writers spkw09 and spkw13 refuse more): type 9 degree 1-27; type 13 window
// 1-14 states (degree 2 window - 1 up to 27).
constexpr int max_lagrange_degree = 27;
constexpr int max_hermite_window = 14;
constexpr std::size_t max_nodes =
    2 * static_cast<std::size_t>(max_hermite_window);  // 28: the most interpolation nodes
static_assert(max_nodes >= max_lagrange_degree + 1, "a type-9 window fits the node arrays");

std::string body_phrase(int center_id) {
    return center_id == naif_id::earth  ? "the Earth"
           : center_id == naif_id::moon ? "the Moon"
                                        : naif_body_name(center_id);
}

// p(x) of the Lagrange polynomial through (x_i, f_i), i < n, by Neville's scheme (SPICE's
// LGRINT): P_j <- ((x - x_(j+m)) P_j + (x_j - x) P_(j+1)) / (x_j - x_(j+m)).
double lagrange(const double* xs, const double* fs, std::size_t stride, std::size_t n, double x) {
    std::array<double, max_nodes> p{};
    for (std::size_t i = 0; i < n; ++i) p[i] = fs[i * stride];
    for (std::size_t m = 1; m < n; ++m) {
        for (std::size_t j = 0; j + m < n; ++j) {
            p[j] = ((x - xs[j + m]) * p[j] + (xs[j] - x) * p[j + 1]) / (xs[j] - xs[j + m]);
        }
    }
    return p[0];
}

// The Hermite polynomial of degree 2n - 1 with values f_i and derivatives d_i at x_i, i < n, and
// its derivative, at x, by Neville's scheme on the doubled nodes z_(2i) = z_(2i+1) = x_i (SPICE's
// HRMINT): on a doubled node P = f + d (x - z), P' = d; elsewhere
// P <- ((x - z_j) P_(j+1) - (x - z_(j+m)) P_j) / (z_(j+m) - z_j) and its derivative.
std::pair<double, double> hermite(const double* xs, const double* fs, const double* ds, std::size_t stride,
                                  std::size_t n, double x) {
    std::array<double, max_nodes> z{}, p{}, d{};
    const std::size_t nodes = 2 * n;
    for (std::size_t i = 0; i < n; ++i) z[2 * i] = z[2 * i + 1] = xs[i];
    // Level 1: the doubled nodes' lines, and between neighbours the chords of the values.
    for (std::size_t j = 0; j + 1 < nodes; ++j) {
        const std::size_t i = j / 2;
        if (j % 2 == 0) {
            p[j] = fs[i * stride] + ds[i * stride] * (x - xs[i]);
            d[j] = ds[i * stride];
        } else {
            const double f0 = fs[i * stride], f1 = fs[(i + 1) * stride];
            const double h = xs[i + 1] - xs[i];
            p[j] = ((x - xs[i]) * f1 - (x - xs[i + 1]) * f0) / h;
            d[j] = (f1 - f0) / h;
        }
    }
    for (std::size_t m = 2; m < nodes; ++m) {
        for (std::size_t j = 0; j + m < nodes; ++j) {
            const double h = z[j + m] - z[j];
            const double a = x - z[j], b = x - z[j + m];
            d[j] = (p[j + 1] + a * d[j + 1] - p[j] - b * d[j]) / h;
            p[j] = (a * p[j + 1] - b * p[j]) / h;
        }
    }
    return {p[0], d[0]};
}

// sum_k c_k T_k(s) and its derivative in s, by the recurrences of T_k and T'_k.
std::pair<double, double> chebyshev(const double* c, int n, double s) {
    double value = c[0], derivative = 0.0;
    double t_prev = 1.0, t_k = s, dt_prev = 0.0, dt_k = 1.0;
    for (int k = 1; k < n; ++k) {
        if (k > 1) {
            const double t_next = 2.0 * s * t_k - t_prev;
            const double dt_next = 2.0 * t_k + 2.0 * s * dt_k - dt_prev;
            t_prev = t_k, t_k = t_next;
            dt_prev = dt_k, dt_k = dt_next;
        }
        value += c[k] * t_k;
        derivative += c[k] * dt_k;
    }
    return {value, derivative};
}

// One segment of the trajectory, decoded to host order and checked whole as the file is opened.
class Segment {
public:
    Segment(SpkSegmentSummary summary, const SpkBytes& bytes, const std::string& path)
        : summary_(std::move(summary)), bad_(segment_prefix(path, summary_)) {
        switch (summary_.data_type) {
            case type_chebyshev_position:
                read_chebyshev(bytes, 3);
                break;
            case type_chebyshev_state:
                read_chebyshev(bytes, 6);
                break;
            case type_lagrange:
            case type_hermite:
                read_discrete(bytes);
                break;
            default:
                throw Error(ErrorCode::bad_input,
                            bad_ + "SPK data type " + std::to_string(summary_.data_type) +
                                "; a CSM trajectory is read from types 2, 3 (Chebyshev), 9 (Lagrange) and 13 "
                                "(Hermite)");
        }
    }

    [[nodiscard]] const SpkSegmentSummary& summary() const { return summary_; }
    [[nodiscard]] bool covers(double tdb_s) const {
        return tdb_s >= summary_.start_tdb_s && tdb_s <= summary_.end_tdb_s;
    }

    /// "type 13, window 8", "type 9, degree 7", "type 2, degree 12".
    [[nodiscard]] std::string kind() const {
        const int type = summary_.data_type;
        if (type == type_hermite) return "type 13, window " + std::to_string(window_);
        if (type == type_lagrange) return "type 9, degree " + std::to_string(window_ - 1);
        return "type " + std::to_string(type) + ", degree " +
               std::to_string(chebyshev_.coefficients_per_series - 1);
    }

    /// The state at tdb_s (covers(tdb_s)), by SPICE's rule for the type (spk.hpp).
    [[nodiscard]] StateVector state(double tdb_s) const {
        return summary_.data_type == type_lagrange || summary_.data_type == type_hermite
                   ? discrete_state(tdb_s)
                   : chebyshev_state(tdb_s);
    }

private:
    // Types 9 and 13: N states (x y z vx vy vz), N epochs, floor((N - 1) / 100) directory epochs
    // (every 100th epoch), then the degree (type 9) or the window size - 1 (type 13), and N.
    void read_discrete(const SpkBytes& bytes) {
        const auto begin = static_cast<std::uintmax_t>(summary_.begin_address);
        const auto words = static_cast<std::size_t>(summary_.end_address - summary_.begin_address) + 1;
        if (words < 2) {
            throw Error(ErrorCode::bad_input, bad_ + "holds " + std::to_string(words) +
                                                  " word, fewer than its 2 control words (" + control_name() +
                                                  ", N)");
        }
        const unsigned char* data = bytes.at((begin - 1) * word_bytes, words * word_bytes);
        const auto word = [&](std::size_t i) { return load_double(data + i * word_bytes, bytes.order()); };
        const double control = word(words - 2), n = word(words - 1);
        // 7 N + floor((N - 1) / 100) + 2 words: N at most (words - 2) / 7, checked before any use.
        const double most = std::floor(static_cast<double>(words - 2) / 7.0);
        if (!is_whole_number(n, 1, std::max(most, 1.0))) {
            throw Error(ErrorCode::bad_input, bad_ + "state count N = " + number(n) +
                                                  " (the last word): must be a whole number from 1 to " +
                                                  number(std::max(most, 1.0)) + " for a segment of " +
                                                  std::to_string(words) + " words");
        }
        const auto count = static_cast<std::size_t>(n);
        const std::size_t directory = (count - 1) / epoch_directory_step;
        const std::size_t expected = (state_words + 1) * count + directory + 2;
        if (expected != words) {
            throw Error(ErrorCode::bad_input,
                        bad_ + "holds " + std::to_string(words) + " words, but N = " + std::to_string(count) +
                            " states take 7 N + floor((N - 1) / 100) + 2 = " + std::to_string(expected) +
                            " (states, epochs, epoch directory, " + control_name() + " and N)");
        }
        if (summary_.data_type == type_lagrange) {
            if (!is_whole_number(control, 1, max_lagrange_degree)) {
                throw Error(ErrorCode::bad_input, bad_ + "polynomial degree " + number(control) +
                                                      ": a type-9 degree is a whole number from 1 to " +
                                                      std::to_string(max_lagrange_degree));
            }
            window_ = static_cast<int>(control) + 1;
        } else {
            if (!is_whole_number(control, 0, max_hermite_window - 1)) {
                throw Error(ErrorCode::bad_input, bad_ + "window size - 1 = " + number(control) +
                                                      ": a type-13 window holds 1 to " +
                                                      std::to_string(max_hermite_window) +
                                                      " states (degree 2 window - 1, at most 27)");
            }
            window_ = static_cast<int>(control) + 1;
        }
        if (static_cast<std::size_t>(window_) > count) {
            throw Error(ErrorCode::bad_input, bad_ + "interpolation over " + std::to_string(window_) +
                                                  " states (" + kind() + ") but the segment holds " +
                                                  std::to_string(count));
        }

        epochs_.resize(count);
        for (std::size_t i = 0; i < count; ++i) {
            const double t = word(state_words * count + i);
            if (!std::isfinite(t)) {
                throw Error(ErrorCode::bad_input, bad_ + "epoch " + std::to_string(i + 1) + " of " +
                                                      std::to_string(count) + " is not finite (" + number(t) +
                                                      ")");
            }
            if (i > 0 && !(t > epochs_[i - 1])) {
                throw Error(ErrorCode::bad_input,
                            bad_ + "epoch " + std::to_string(i + 1) + " of " + std::to_string(count) + ", " +
                                describe_time(t) + ", is not after epoch " + std::to_string(i) + ", " +
                                describe_time(epochs_[i - 1]) + ": the epochs must increase strictly");
            }
            epochs_[i] = t;
        }
        for (std::size_t k = 1; k <= directory; ++k) {
            const double entry = word((state_words + 1) * count + k - 1);
            const double epoch = epochs_[k * epoch_directory_step - 1];
            if (!(entry == epoch)) {
                throw Error(ErrorCode::bad_input,
                            bad_ + "epoch directory entry " + std::to_string(k) + " of " +
                                std::to_string(directory) + " is " + number(entry) + " s, but epoch " +
                                std::to_string(k * epoch_directory_step) + " is " + number(epoch) + " s");
            }
        }
        if (!(std::isfinite(summary_.start_tdb_s) && std::isfinite(summary_.end_tdb_s) &&
              summary_.start_tdb_s <= summary_.end_tdb_s && summary_.start_tdb_s >= epochs_.front() &&
              summary_.end_tdb_s <= epochs_.back())) {
            throw Error(ErrorCode::bad_input,
                        bad_ + "stated coverage " + describe_time(summary_.start_tdb_s) + " to " +
                            describe_time(summary_.end_tdb_s) + " is not within its states' epochs " +
                            describe_time(epochs_.front()) + " to " + describe_time(epochs_.back()));
        }
        states_.resize(state_words * count);
        for (std::size_t i = 0; i < state_words * count; ++i) {
            const double x = word(i);
            if (!std::isfinite(x)) {
                const std::size_t which = i / state_words;
                throw Error(ErrorCode::bad_input,
                            bad_ + "state " + std::to_string(which + 1) + " of " + std::to_string(count) +
                                " (" + describe_time(epochs_[which]) + "): component " +
                                std::to_string(i % state_words + 1) + " is not finite (" + number(x) + ")");
            }
            states_[i] = x;
        }
    }

    [[nodiscard]] std::string control_name() const {
        return summary_.data_type == type_lagrange ? "degree" : "window size - 1";
    }

    // Types 2 and 3: N records of MID, RADIUS and Chebyshev coefficients, then INIT, INTLEN,
    // RSIZE, N (daf::read_chebyshev_directory).
    void read_chebyshev(const SpkBytes& bytes, int components) {
        chebyshev_ = daf::read_chebyshev_directory(summary_, bytes, components, bad_);
        const std::size_t words = chebyshev_.record_size * chebyshev_.record_count;  // checked: the segment's
        const unsigned char* data = bytes.at(
            (static_cast<std::uintmax_t>(summary_.begin_address) - 1) * word_bytes, words * word_bytes);
        coefficients_.resize(words);
        for (std::size_t i = 0; i < words; ++i)
            coefficients_[i] = load_double(data + i * word_bytes, bytes.order());
        for (std::size_t r = 0; r < chebyshev_.record_count; ++r) {
            daf::check_chebyshev_record(coefficients_.data() + r * chebyshev_.record_size, r, chebyshev_,
                                        bad_);
        }
    }

    // SPICE's window (SPKR09, for types 9 and 13 alike): of the w states, w = window_, the request
    // time's bracketing epochs are LOW, the last epoch before it (the first when there is none),
    // and LOW + 1. An even window has LOW as its (w / 2)-th state; an odd one is centred on the
    // nearer of the two (LOW only when strictly nearer). A window that would pass an end of the
    // segment is moved inside it.
    [[nodiscard]] std::size_t window_start(double tdb_s) const {
        const std::size_t count = epochs_.size();
        const auto w = static_cast<std::size_t>(window_);
        const auto before = static_cast<std::size_t>(std::lower_bound(epochs_.begin(), epochs_.end(), tdb_s) -
                                                     epochs_.begin());  // epochs < tdb_s
        const std::size_t low = before == 0 ? 0 : before - 1;
        std::size_t centre = low;
        if (w % 2 == 1 && before > 0 && low + 1 < count &&
            !(std::fabs(tdb_s - epochs_[low]) < std::fabs(tdb_s - epochs_[low + 1]))) {
            centre = low + 1;
        }
        const std::size_t back = (w - 1) / 2;
        return std::min(centre > back ? centre - back : 0, count - w);
    }

    [[nodiscard]] StateVector discrete_state(double tdb_s) const {
        const std::size_t first = window_start(tdb_s);
        const auto w = static_cast<std::size_t>(window_);
        const double* xs = epochs_.data() + first;
        const double* s = states_.data() + state_words * first;
        StateVector out;
        for (int axis = 0; axis < 3; ++axis) {
            if (summary_.data_type == type_hermite) {
                const auto [p, v] = hermite(xs, s + axis, s + 3 + axis, state_words, w, tdb_s);
                out.r_km[axis] = p;
                out.v_km_s[axis] = v;
            } else {
                out.r_km[axis] = lagrange(xs, s + axis, state_words, w, tdb_s);
                out.v_km_s[axis] = lagrange(xs, s + 3 + axis, state_words, w, tdb_s);
            }
        }
        return out;
    }

    // The record holding tdb_s, floor((t - INIT) / INTLEN) within 0 .. N - 1 (SPICE's SPKR02: a
    // time on a boundary is the later record's, the segment's end the last record's).
    [[nodiscard]] StateVector chebyshev_state(double tdb_s) const {
        const double k = std::floor((tdb_s - chebyshev_.init_s) / chebyshev_.intlen_s);
        const auto last = static_cast<double>(chebyshev_.record_count - 1);
        const std::size_t r =
            !(k > 0.0) ? 0 : (k >= last ? chebyshev_.record_count - 1 : static_cast<std::size_t>(k));
        const double* words = coefficients_.data() + r * chebyshev_.record_size;
        const double radius = words[1];
        const double s = (tdb_s - words[0]) / radius;
        const int n = chebyshev_.coefficients_per_series;
        const double* c = words + 2;
        StateVector out;
        for (int axis = 0; axis < 3; ++axis) {
            const auto [p, dp_ds] = chebyshev(c + static_cast<std::ptrdiff_t>(axis) * n, n, s);
            out.r_km[axis] = p;
            if (summary_.data_type == type_chebyshev_state) {
                out.v_km_s[axis] = chebyshev(c + static_cast<std::ptrdiff_t>(3 + axis) * n, n, s).first;
            } else {
                out.v_km_s[axis] = dp_ds / radius;
            }
        }
        return out;
    }

    SpkSegmentSummary summary_;
    std::string bad_;
    // Types 9 and 13.
    int window_ = 0;              // states an evaluation uses: degree + 1 (type 9), the window (13)
    std::vector<double> epochs_;  // TDB s since J2000.0, increasing
    std::vector<double> states_;  // 6 a state, km and km/s
    // Types 2 and 3.
    daf::ChebyshevDirectory chebyshev_;
    std::vector<double> coefficients_;  // the records' words as in the file, host order
};

class SpkTrajectoryFile final : public TrajectoryFile {
public:
    SpkTrajectoryFile(std::string path, int target_id, int center_id, std::vector<Segment> segments)
        : path_(std::move(path)),
          target_id_(target_id),
          center_id_(center_id),
          segments_(std::move(segments)) {
        std::vector<TrajectorySpan> spans;
        spans.reserve(segments_.size());
        for (const Segment& s : segments_) spans.push_back({s.summary().start_tdb_s, s.summary().end_tdb_s});
        std::sort(spans.begin(), spans.end(), [](const TrajectorySpan& a, const TrajectorySpan& b) {
            return a.start_tdb_s < b.start_tdb_s;
        });
        for (const TrajectorySpan& span : spans) {
            if (!spans_.empty() && span.start_tdb_s <= spans_.back().end_tdb_s) {
                spans_.back().end_tdb_s = std::max(spans_.back().end_tdb_s, span.end_tdb_s);
            } else {
                spans_.push_back(span);
            }
        }
    }

    [[nodiscard]] const std::string& path() const override { return path_; }
    [[nodiscard]] Body center() const override {
        return center_id_ == naif_id::earth ? Body::earth : Body::moon;
    }
    [[nodiscard]] std::vector<TrajectorySpan> coverage() const override { return spans_; }

    [[nodiscard]] std::string description() const override {
        // The segments' kinds, each once, in file order.
        std::vector<std::string> kinds;
        for (const Segment& s : segments_) {
            std::string k = s.kind();
            if (std::find(kinds.begin(), kinds.end(), k) == kinds.end()) kinds.push_back(std::move(k));
        }
        std::string joined;
        for (const std::string& k : kinds) joined += (joined.empty() ? "" : "; ") + k;
        const std::size_t n = segments_.size();
        return "SPK, target " + std::to_string(target_id_) + " relative to " + body_phrase(center_id_) +
               ", " + std::to_string(n) + (n == 1 ? " segment (" : " segments (") + joined + "), J2000, TDB";
    }

    [[nodiscard]] StateVector state_gcrs(double tdb_s) const override {
        // The last segment in the file that covers the time wins (SPICE's rule).
        for (auto it = segments_.rbegin(); it != segments_.rend(); ++it) {
            if (!it->covers(tdb_s)) continue;
            StateVector s = it->state(tdb_s);
            if (!(s.r_km.allFinite() && s.v_km_s.allFinite())) {
                throw Error(ErrorCode::bad_input, segment_prefix(path_, it->summary()) + "the state at " +
                                                      describe_time(tdb_s) + " is not finite");
            }
            return s;
        }
        not_covered(tdb_s);
    }

private:
    [[noreturn]] void not_covered(double tdb_s) const {
        std::string spans;
        for (std::size_t i = 0; i < spans_.size(); ++i) {
            spans += (i == 0                   ? ""
                      : i + 1 == spans_.size() ? " and "
                                               : ", ") +
                     describe_time(spans_[i].start_tdb_s) + " to " + describe_time(spans_[i].end_tdb_s);
        }
        std::string where;
        for (std::size_t i = 0; i + 1 < spans_.size(); ++i) {
            if (tdb_s > spans_[i].end_tdb_s && tdb_s < spans_[i + 1].start_tdb_s) {
                where = " (it falls in the gap between segments from " + describe_time(spans_[i].end_tdb_s) +
                        " to " + describe_time(spans_[i + 1].start_tdb_s) + ")";
            }
        }
        throw Error(ErrorCode::bad_input, file_prefix(path_) + "time " + describe_time(tdb_s) +
                                              " is not covered by the trajectory of target " +
                                              std::to_string(target_id_) + " relative to " +
                                              body_phrase(center_id_) + where + "; the file covers " + spans);
    }

    std::string path_;
    int target_id_ = 0;
    int center_id_ = 0;
    std::vector<Segment> segments_;      // file order
    std::vector<TrajectorySpan> spans_;  // the segments' union, in time order
};

std::string id_list(const std::set<int>& ids) {
    std::string s;
    for (const int id : ids) s += (s.empty() ? "" : ", ") + std::to_string(id);
    return s;
}

}  // namespace

std::shared_ptr<const TrajectoryFile> read_spk_trajectory(const std::string& path,
                                                          std::optional<int> target_id) {
    const daf::SpkIndex index = daf::open_spk(path);
    const std::string bad = file_prefix(path);
    std::set<int> targets;
    for (const SpkSegmentSummary& s : index.summaries) targets.insert(s.target_id);
    if (targets.empty()) throw Error(ErrorCode::bad_input, bad + "holds no segment");
    int target = 0;
    if (target_id) {
        target = *target_id;
        if (targets.count(target) == 0) {
            throw Error(ErrorCode::bad_input, bad + "no segment for target " + std::to_string(target) +
                                                  " (the file's targets: " + id_list(targets) + ")");
        }
    } else if (targets.size() > 1) {
        throw Error(ErrorCode::bad_input, bad + "holds several targets (" + id_list(targets) +
                                              "): name the CSM's NAIF id as the target");
    } else {
        target = *targets.begin();
    }

    std::vector<Segment> segments;
    int center = 0;
    for (const SpkSegmentSummary& s : index.summaries) {
        if (s.target_id != target) continue;
        const std::string where = segment_prefix(path, s);
        if (s.center_id != naif_id::earth && s.center_id != naif_id::moon) {
            throw Error(ErrorCode::bad_input, where + "center " + naif_body_name(s.center_id) +
                                                  "; a CSM trajectory is relative to the Earth [399] or the "
                                                  "Moon [301]");
        }
        if (center != 0 && s.center_id != center) {
            throw Error(ErrorCode::bad_input, where + "center " + naif_body_name(s.center_id) +
                                                  ", but an earlier segment of target " +
                                                  std::to_string(target) + " is relative to " +
                                                  naif_body_name(center) +
                                                  ": all must be relative to one center");
        }
        center = s.center_id;
        if (s.frame_id != naif_frame_j2000) {
            throw Error(ErrorCode::bad_input, where + "frame " + std::to_string(s.frame_id) +
                                                  "; only J2000 (frame 1, the ICRF) is read");
        }
        segments.emplace_back(s, *index.bytes, path);
    }
    return std::make_shared<const SpkTrajectoryFile>(path, target, center, std::move(segments));
}

}  // namespace starhorizon::astro
