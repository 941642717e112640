#include "starhorizon/astro/spk.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>

#include "astro/daf.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

using daf::describe_time;
using daf::file_prefix;
using daf::load_double;
using daf::pair_name;
using daf::segment_prefix;
using daf::text_number;
using daf::word_bytes;

constexpr int spk_type_chebyshev_position = 2;

}  // namespace

std::string naif_body_name(int naif_id) {
    switch (naif_id) {
        case naif_id::solar_system_barycenter:
            return "solar-system barycentre [0]";
        case naif_id::earth_moon_barycenter:
            return "Earth-Moon barycentre [3]";
        case naif_id::sun:
            return "Sun [10]";
        case naif_id::moon:
            return "Moon [301]";
        case naif_id::earth:
            return "Earth [399]";
        default:
            return "NAIF body " + std::to_string(naif_id);
    }
}

// ---------------------------------------------------------------------------------------------
// SpkType2Segment

// One record's words, decoded from the mapped bytes (on the stack for up to 32 coefficients an
// axis, DE440's largest is 14).
class SpkType2Segment::Record {
public:
    // inline_ is written before it is read (as many words as the record holds).
    // NOLINTNEXTLINE(cppcoreguidelines-pro-type-member-init)
    Record(const unsigned char* bytes, std::size_t words, ByteOrder order) {
        if (words > inline_words) heap_.resize(words);
        double* w = heap_.empty() ? inline_ : heap_.data();
        for (std::size_t i = 0; i < words; ++i) w[i] = load_double(bytes + i * word_bytes, order);
        words_ = w;
    }
    Record(const Record&) = delete;
    Record& operator=(const Record&) = delete;
    [[nodiscard]] const double* words() const { return words_; }

private:
    static constexpr std::size_t inline_words = 2 + 3 * 32;
    double inline_[inline_words];
    std::vector<double> heap_;
    const double* words_ = nullptr;
};

SpkType2Segment::SpkType2Segment(SpkSegmentSummary summary, std::shared_ptr<const SpkBytes> bytes,
                                 const std::string& file_path)
    : summary_(std::move(summary)), bytes_(std::move(bytes)), bad_(segment_prefix(file_path, summary_)) {
    const daf::ChebyshevDirectory d = daf::read_chebyshev_directory(summary_, *bytes_, 3, bad_);
    init_s_ = d.init_s;
    intlen_s_ = d.intlen_s;
    inverse_intlen_per_s_ = 1.0 / d.intlen_s;
    record_size_ = d.record_size;
    record_count_ = d.record_count;
    coefficients_per_axis_ = d.coefficients_per_series;
    decoded_ = DecodedRecords(record_count_);
}

SpkType2Segment::Record SpkType2Segment::record(std::size_t i) const {
    const std::uintmax_t first_word =
        static_cast<std::uintmax_t>(summary_.begin_address) - 1 + i * record_size_;
    return Record(bytes_->at(first_word * word_bytes, record_size_ * word_bytes), record_size_,
                  bytes_->order());
}

// A record's position (km) and velocity (km/s) at its start (s = -1) or end (s = +1): there
// T_k(+1) = 1, T_k(-1) = (-1)^k, T'_k(+1) = k^2, T'_k(-1) = (-1)^(k+1) k^2.
StateVector SpkType2Segment::record_end(std::size_t i, bool at_end) const {
    const Record r = record(i);
    const double* words = r.words();
    StateVector out;
    for (int axis = 0; axis < 3; ++axis) {
        const double* c = words + 2 + static_cast<std::ptrdiff_t>(axis) * coefficients_per_axis_;
        double p = 0.0, dp = 0.0;
        for (int k = 0; k < coefficients_per_axis_; ++k) {
            const double sign = at_end || k % 2 == 0 ? 1.0 : -1.0;
            p += sign * c[k];
            dp += (at_end ? 1.0 : -sign) * static_cast<double>(k) * k * c[k];
        }
        out.r_km[axis] = p;
        out.v_km_s[axis] = dp / words[1];
    }
    return out;
}

// Consecutive records of a JPL ephemeris join in position and velocity to rounding (DE440: 0.12 mm
// and 2e-14 km/s at worst, tools/make_ephemeris_excerpt.py): a corrupted coefficient c_k moves the
// body by at most |dc_k| anywhere in its record and by exactly |dc_k| at both of its ends, so a
// record that moves a body by more than the tolerance breaks its joins.
bool SpkType2Segment::Gap::too_wide() const {
    return !(km <= spk_join_tolerance_km && km_s <= spk_join_tolerance_km_s);
}

SpkType2Segment::Gap SpkType2Segment::join(std::size_t i) const {
    const StateVector end = record_end(i, true);
    const StateVector start = record_end(i + 1, false);
    return {(end.r_km - start.r_km).norm(), (end.v_km_s - start.v_km_s).norm()};
}

void SpkType2Segment::broken_join(std::size_t i, Gap gap) const {
    // A record with bad words of its own says so first.
    check_words(i);
    check_words(i + 1);
    // Record i + 1 is the corrupted one when its other join breaks too.
    const std::size_t culprit = i + 2 < record_count_ && join(i + 1).too_wide() ? i + 1 : i;
    const double at = init_s_ + static_cast<double>(i + 1) * intlen_s_;
    throw Error(ErrorCode::bad_input,
                bad_ + "record " + std::to_string(culprit + 1) + " of " + std::to_string(record_count_) +
                    " is corrupted: records " + std::to_string(i + 1) + " and " + std::to_string(i + 2) +
                    " do not join at " + describe_time(at) + " (position " + text_number(gap.km * 1e3) +
                    " m, velocity " + text_number(gap.km_s * 1e3) + " m/s apart, more than " +
                    text_number(spk_join_tolerance_km * 1e3) + " m or " +
                    text_number(spk_join_tolerance_km_s * 1e6) +
                    " mm/s: JPL's records join to rounding, well under a millimetre)");
}

// Record i's checks: its words (check_words) and its joins with both neighbours.
// check_words: record i tiles INIT + i INTLEN .. INIT + (i + 1) INTLEN (MID = INIT + (i + 1/2)
// INTLEN, RADIUS = INTLEN / 2), its coefficients are finite, and it joins both neighbours.
void SpkType2Segment::check_record(std::size_t i) const {
    verify_record(i);
    const Record r = record(i);
    // MID and RADIUS, then the coefficients interleaved by degree, x_k y_k z_k: the evaluations
    // read the three axes' k-th coefficients together.
    auto words = std::make_unique<double[]>(record_size_);
    const auto n = static_cast<std::size_t>(coefficients_per_axis_);
    words[0] = r.words()[0];
    words[1] = r.words()[1];
    for (std::size_t axis = 0; axis < 3; ++axis) {
        for (std::size_t k = 0; k < n; ++k) words[2 + 3 * k + axis] = r.words()[2 + axis * n + k];
    }
    (void)decoded_.publish(i, std::move(words));
}

void SpkType2Segment::verify_record(std::size_t i) const {
    check_words(i);
    if (i > 0) {
        const Gap before = join(i - 1);
        if (before.too_wide()) broken_join(i - 1, before);
    }
    if (i + 1 < record_count_) {
        const Gap after = join(i);
        if (after.too_wide()) broken_join(i, after);
    }
}

SpkType2Segment::DecodedRecords::DecodedRecords(std::size_t count)
    : count_(count), slots_(std::make_unique<std::atomic<double*>[]>(count)) {
    for (std::size_t i = 0; i < count_; ++i) slots_[i].store(nullptr, std::memory_order_relaxed);
}

SpkType2Segment::DecodedRecords::~DecodedRecords() {
    if (!slots_) return;  // moved from
    for (std::size_t i = 0; i < count_; ++i) delete[] slots_[i].load(std::memory_order_relaxed);
}

const double* SpkType2Segment::DecodedRecords::publish(std::size_t i, std::unique_ptr<double[]> words) const {
    double* expected = nullptr;
    if (slots_[i].compare_exchange_strong(expected, words.get(), std::memory_order_acq_rel))
        return words.release();
    return expected;  // another thread's, the same words
}

const double* SpkType2Segment::decoded_record(std::size_t i) const {
    const double* words = decoded_.get(i);
    if (words != nullptr) return words;
    check_record(i);
    return decoded_.get(i);
}

void SpkType2Segment::check_words(std::size_t i) const {
    daf::ChebyshevDirectory d;
    d.init_s = init_s_;
    d.intlen_s = intlen_s_;
    d.record_size = record_size_;
    d.record_count = record_count_;
    d.coefficients_per_series = coefficients_per_axis_;
    const Record r = record(i);
    daf::check_chebyshev_record(r.words(), i, d, bad_);
}

SpkJoins SpkType2Segment::check_every_record() const {
    SpkJoins joins;
    for (std::size_t i = 0; i < record_count_; ++i) {
        verify_record(i);  // not kept: a whole file's check holds no more than a record
        if (i + 1 < record_count_) {
            const Gap g = join(i);
            joins.largest_km = std::max(joins.largest_km, g.km);
            joins.largest_km_s = std::max(joins.largest_km_s, g.km_s);
        }
    }
    return joins;
}

void SpkType2Segment::check_records(double start_tdb_s, double end_tdb_s) const {
    const double first = std::floor((start_tdb_s - init_s_) / intlen_s_);
    const double last = std::floor((end_tdb_s - init_s_) / intlen_s_);
    const auto count = static_cast<double>(record_count_);
    if (!(first <= last) || last < 0.0 || first >= count) return;  // NaN or no overlap
    const auto begin = static_cast<std::size_t>(std::max(first, 0.0));
    const auto end = static_cast<std::size_t>(std::min(last, count - 1.0));
    for (std::size_t i = begin; i <= end; ++i) {
        if (decoded_.get(i) == nullptr) check_record(i);
    }
}

std::size_t SpkType2Segment::record_index(double tdb_s) const {
    const double k = detail::spk_record_floor(tdb_s - init_s_, intlen_s_, inverse_intlen_per_s_);
    const auto last = static_cast<double>(record_count_ - 1);
    // NaN-safe clamp: a time just past the end (or rounding at it) uses the last record.
    const std::size_t i = !(k > 0.0) ? 0 : (k >= last ? record_count_ - 1 : static_cast<std::size_t>(k));
    return i;
}

SpkSeries SpkType2Segment::series(double tdb_s) const {
    const double* words = decoded_record(record_index(tdb_s));
    return {words + 2, coefficients_per_axis_, (tdb_s - words[0]) / words[1]};
}

Eigen::Vector3d SpkType2Segment::position_km(double tdb_s) const {
    return spk_position(series(tdb_s));
}

namespace {

// Clenshaw's recurrence for the three axes: b_k = c_k + 2 s b_(k+1) - b_(k+2) from k = n - 1 down
// to 1, then the sum c_0 + s b_1 - b_2.
struct Clenshaw {
    const double* c;  // c[3 k + axis]
    double s, two_s;
    double bx1 = 0.0, bx2 = 0.0, by1 = 0.0, by2 = 0.0, bz1 = 0.0, bz2 = 0.0;  // b_(k+1), b_(k+2)
    explicit Clenshaw(const SpkSeries& series) : c(series.coefficients), s(series.s), two_s(2.0 * series.s) {}
    void step(std::ptrdiff_t k) {
        const double* ck = c + 3 * k;
        const double bx = ck[0] + two_s * bx1 - bx2;
        const double by = ck[1] + two_s * by1 - by2;
        const double bz = ck[2] + two_s * bz1 - bz2;
        bx2 = bx1, bx1 = bx;
        by2 = by1, by1 = by;
        bz2 = bz1, bz1 = bz;
    }
    // Two steps, k and k - 1, the pair (b1, b2) trading roles (b_k overwrites b_(k+2)), so that
    // no value is moved: the same operations in the same order as step(k), step(k - 1).
    void two_steps(std::ptrdiff_t k) {
        const double* ck = c + 3 * k;
        bx2 = ck[0] + two_s * bx1 - bx2;  // b_k
        by2 = ck[1] + two_s * by1 - by2;
        bz2 = ck[2] + two_s * bz1 - bz2;
        bx1 = ck[-3] + two_s * bx2 - bx1;  // b_(k-1)
        by1 = ck[-2] + two_s * by2 - by1;
        bz1 = ck[-1] + two_s * bz2 - bz1;
    }
    [[nodiscard]] Eigen::Vector3d sum() const {
        return {c[0] + s * bx1 - bx2, c[1] + s * by1 - by2, c[2] + s * bz1 - bz2};
    }
};

}  // namespace

Eigen::Vector3d spk_position(const SpkSeries& series) {
    Clenshaw r(series);
    std::ptrdiff_t k = series.count - 1;
    for (; k >= 2; k -= 2) r.two_steps(k);
    if (k == 1) r.step(1);
    return r.sum();
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> spk_positions(const SpkSeries& a, const SpkSeries& b) {
    Clenshaw ra(a), rb(b);
    // The longer series' first steps alone, then both side by side, k for k, down to b_1.
    std::ptrdiff_t k = std::max(a.count, b.count) - 1;
    for (; k >= a.count; --k) rb.step(k);
    for (; k >= b.count; --k) ra.step(k);
    for (; k >= 2; k -= 2) {
        ra.two_steps(k);
        rb.two_steps(k);
    }
    if (k == 1) {
        ra.step(1);
        rb.step(1);
    }
    return {ra.sum(), rb.sum()};
}

StateVector SpkType2Segment::state(double tdb_s) const {
    const double* words = decoded_record(record_index(tdb_s));
    const double radius_s = words[1];
    const double s = (tdb_s - words[0]) / radius_s;
    const std::ptrdiff_t n = coefficients_per_axis_;
    const double* c = words + 2;  // c[3 k + axis]
    // T_0 = 1, T_1 = s, T_(k+1) = 2 s T_k - T_(k-1); T'_(k+1) = 2 T_k + 2 s T'_k - T'_(k-1).
    double t_prev = 1.0, t_k = s, dt_prev = 0.0, dt_k = 1.0;
    Eigen::Vector3d p(c[0], c[1], c[2]);
    Eigen::Vector3d dp_ds = Eigen::Vector3d::Zero();
    for (std::ptrdiff_t k = 1; k < n; ++k) {
        if (k > 1) {
            const double t_next = 2.0 * s * t_k - t_prev;
            const double dt_next = 2.0 * t_k + 2.0 * s * dt_k - dt_prev;
            t_prev = t_k, t_k = t_next;
            dt_prev = dt_k, dt_k = dt_next;
        }
        for (int axis = 0; axis < 3; ++axis) {
            p[axis] += c[3 * k + axis] * t_k;
            dp_ds[axis] += c[3 * k + axis] * dt_k;
        }
    }
    StateVector out;
    out.r_km = p;
    out.v_km_s = dp_ds / radius_s;
    return out;
}

// ---------------------------------------------------------------------------------------------
// SpkTrajectory

SpkTrajectory::SpkTrajectory(std::vector<SpkType2Segment> segments, const std::string& file_path)
    : segments_(std::move(segments)), file_path_(file_path) {
    if (segments_.empty()) {
        throw Error(ErrorCode::invalid_argument, file_prefix(file_path) + "a trajectory needs a segment");
    }
    std::vector<std::pair<double, double>> spans;
    spans.reserve(segments_.size());
    for (const auto& s : segments_) spans.emplace_back(s.summary().start_tdb_s, s.summary().end_tdb_s);
    std::sort(spans.begin(), spans.end());
    start_tdb_s_ = spans.front().first;
    end_tdb_s_ = spans.front().second;
    for (const auto& [start, end] : spans) {
        if (start > end_tdb_s_) {
            throw Error(ErrorCode::bad_input, file_prefix(file_path) + "the segments for " +
                                                  pair_name(target_id(), center_id()) + " leave a gap from " +
                                                  describe_time(end_tdb_s_) + " to " + describe_time(start));
        }
        end_tdb_s_ = std::max(end_tdb_s_, end);
    }
}

void SpkTrajectory::not_covered(double tdb_s) const {
    throw Error(ErrorCode::bad_input, file_prefix(file_path_) + pair_name(target_id(), center_id()) +
                                          ": time " + describe_time(tdb_s) + " is outside the coverage " +
                                          describe_time(start_tdb_s_) + " to " + describe_time(end_tdb_s_));
}

const SpkType2Segment& SpkTrajectory::segment_at(double tdb_s) const {
    if (!(tdb_s >= start_tdb_s_ && tdb_s <= end_tdb_s_)) not_covered(tdb_s);
    // The last segment in the file that covers the time wins; the union has no gaps, so one does.
    for (auto it = segments_.rbegin(); it != segments_.rend(); ++it) {
        if (it->covers(tdb_s)) return *it;
    }
    return segments_.back();  // unreachable
}

void SpkTrajectory::check_records(double start_tdb_s, double end_tdb_s) const {
    for (const auto& s : segments_) {
        if (s.summary().end_tdb_s >= start_tdb_s && s.summary().start_tdb_s <= end_tdb_s) {
            s.check_records(std::max(start_tdb_s, s.summary().start_tdb_s),
                            std::min(end_tdb_s, s.summary().end_tdb_s));
        }
    }
}

Eigen::Vector3d SpkTrajectory::position_km(double tdb_s) const {
    return segment_at(tdb_s).position_km(tdb_s);
}

SpkSeries SpkTrajectory::series(double tdb_s) const {
    return segment_at(tdb_s).series(tdb_s);
}

StateVector SpkTrajectory::state(double tdb_s) const {
    return segment_at(tdb_s).state(tdb_s);
}

// ---------------------------------------------------------------------------------------------
// SpkFile

SpkFile::SpkFile(const std::string& path, const std::vector<SpkBodyPair>& needed, SpkCheck check)
    : path_(path) {
    daf::SpkIndex index = daf::open_spk(path);
    bytes_ = std::move(index.bytes);
    binary_format_ = std::move(index.binary_format);
    internal_name_ = std::move(index.internal_name);
    summaries_ = std::move(index.summaries);
    const std::string bad = file_prefix(path);

    for (const SpkBodyPair& pair : needed) {
        std::vector<SpkType2Segment> segments;
        for (const auto& s : summaries_) {
            if (s.target_id != pair.target_id || s.center_id != pair.center_id) continue;
            if (s.data_type != spk_type_chebyshev_position) {
                throw Error(ErrorCode::bad_input, segment_prefix(path, s) + "SPK data type " +
                                                      std::to_string(s.data_type) +
                                                      "; only type 2 (Chebyshev position) is read");
            }
            if (s.frame_id != naif_frame_j2000) {
                throw Error(ErrorCode::bad_input,
                            segment_prefix(path, s) + "frame " + std::to_string(s.frame_id) +
                                "; only J2000 (frame 1, ICRF for the DE files) is read");
            }
            segments.emplace_back(s, bytes_, path);
            if (check == SpkCheck::every_record) (void)segments.back().check_every_record();
        }
        if (segments.empty()) {
            std::string present;
            for (const auto& s : summaries_) {
                present += (present.empty() ? "" : ", ") + std::to_string(s.target_id) + "/" +
                           std::to_string(s.center_id);
            }
            throw Error(ErrorCode::bad_input,
                        bad + "no segment for " + pair_name(pair.target_id, pair.center_id) +
                            " (segments target/center: " + (present.empty() ? "none" : present) + ")");
        }
        trajectories_.emplace_back(std::move(segments), path);
    }
}

const SpkTrajectory& SpkFile::trajectory(int target_id, int center_id) const {
    for (const auto& t : trajectories_) {
        if (t.target_id() == target_id && t.center_id() == center_id) return t;
    }
    throw Error(ErrorCode::invalid_argument,
                file_prefix(path_) + pair_name(target_id, center_id) + " was not loaded");
}

}  // namespace starhorizon::astro
