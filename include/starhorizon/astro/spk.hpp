#pragma once
/// @file spk.hpp
/// A small reader for NAIF DAF/SPK files with type-2 (Chebyshev position) segments: the format
/// of the JPL Development Ephemerides (DE4xx) and of their excerpts. The CSM trajectory reader
/// (read_spk_trajectory, trajectory_file.hpp) shares its file level (src/astro/daf.hpp) and reads
/// types 2, 3, 9 and 13 ("CSM trajectories", below).
///
/// The format, as this reader takes it (NAIF "DAF Required Reading" and "SPK Required Reading"):
///
/// - The file is a sequence of 1024-byte records, numbered from 1. Data are addressed in
///   8-byte double-precision words numbered from 1: word a starts at byte 8 (a - 1).
/// - **Record 1, the file record.** Bytes 0-7 the id word "DAF/SPK " (anything else is
///   rejected: "DAF/PCK", "DAF/CK", the pre-1996 "NAIF/DAF"); 8-11 ND and 12-15 NI, the number of
///   double and integer components of a segment summary, which must be ND = 2, NI = 6 for SPK;
///   16-75 the internal file name; 76-79 FWARD and 80-83 BWARD, the record numbers of the first
///   and last summary records; 84-87 FREE, the first free word; 88-95 LOCFMT, the binary format:
///   "LTL-IEEE" (little-endian IEEE 754, every DE file from NAIF) or "BIG-IEEE" (big-endian).
///   Both are read: every number is decoded with the file's byte order, whatever the host's.
///   Other formats (VAX, or a blank LOCFMT from before 1996) are rejected. Bytes 699-726 hold
///   the FTP validation string "FTPSTR:\r:\n:\r\n:\r\0:\x81:\x10\xCE:ENDFTP"; a file copied in
///   text mode mangles it, and it is checked byte for byte.
/// - Records 2 .. FWARD - 1 are the comment area (not read).
/// - **Summary records** form a doubly linked list from FWARD to BWARD. Each holds three
///   doubles, NEXT (record number of the next summary record, 0 for the last), PREV and NSUM,
///   then NSUM summaries of ND + (NI + 1) / 2 = 5 words each: the start and end of the
///   segment's coverage (TDB seconds since J2000.0) as two doubles, then six 32-bit integers
///   packed in three words: target and center (NAIF ids), frame (1 = J2000, which for the DE
///   files is ICRF), SPK data type, and the first and last word addresses of the segment's data.
///   The record after each summary record holds the summaries' names, 40 characters each.
/// - **Type-2 segment data.** N records of RSIZE words, then a four-word directory: INIT (TDB s
///   since J2000.0 at the start of the first record), INTLEN (s, the span of every record),
///   RSIZE and N. A record is MID and RADIUS (s: it covers MID - RADIUS .. MID + RADIUS), then
///   the degree + 1 Chebyshev coefficients of x, of y and of z (km), RSIZE = 2 + 3 (degree + 1).
///   Position p(t) = sum_k c_k T_k(s), s = (t - MID) / RADIUS in [-1, 1]; velocity (km/s) is
///   the derivative sum_k c_k T'_k(s) divided by RADIUS.
///
/// **CSM trajectories** (read_spk_trajectory, spk_trajectory.cpp): the segments of one target
/// relative to one center, the Earth [399] or the Moon [301], frame J2000 (other centers and
/// frames are refused, naming them), of four types. A CSM file is small: each segment is checked
/// whole and decoded as the file is opened (the file is not kept mapped).
///
/// - **Type 2** as above, and **type 3** (Chebyshev position and velocity) the same with six series
///   a record, x y z then vx vy vz, RSIZE = 2 + 6 (degree + 1): its velocity is its own series, not
///   the derivative. Both: the directory as type 2's, each record's MID and RADIUS those it implies,
///   every coefficient finite. The records' joins are not checked (a CSM fit need not join to a
///   JPL ephemeris's rounding). The record of t is floor((t - INIT) / INTLEN), the last at the end.
/// - **Type 9** (Lagrange, unequal time steps) and **type 13** (Hermite, unequal time steps): N
///   states of six words (x y z, km; vx vy vz, km/s), then their N epochs (TDB s, strictly
///   increasing), then the epoch directory, floor((N - 1) / 100) words repeating epochs 100, 200,
///   ..., then a control word and N: for type 9 the polynomial degree D (1-27, as SPICE's writer
///   spkw09 takes), a window of D + 1 states; for type 13 the window size minus one (a window of
///   W = 1-14 states, degree 2 W - 1, as spkw13 takes). The segment must hold exactly
///   7 N + floor((N - 1) / 100) + 2 words (N is checked against the segment's length before
///   anything is read from it), the window at most N states, the directory equal to the epochs it
///   repeats, the summary's coverage within epochs 1 .. N, and every state finite.
/// - **The window** (SPICE's SPKR09, for types 9 and 13 alike): LOW is the last epoch before t (the
///   first epoch when there is none) and LOW + 1 the next. A window of an even W states has LOW as
///   its (W / 2)-th state; an odd one is centred on the nearer of LOW and LOW + 1 (LOW + 1 when they
///   are as near); a window that would pass an end of the segment is moved inside it. The epochs
///   are searched by bisection, which finds the LOW that SPICE's walk of the directory finds.
/// - **Evaluation**: type 9 interpolates each of the six components by the Lagrange polynomial
///   through the window's values (Neville's scheme, as SPICE's LGRINT: the velocity from the
///   velocities, not differentiated); type 13 each position axis by the Hermite polynomial that
///   matches the window's positions and velocities (as SPICE's HRMINT), the velocity its
///   derivative. Tested against SPICE on files SPICE wrote (tools/make_spk_fixtures.py): 2e-12 km
///   and 3e-14 km/s at worst.
/// - **Segments**: where they overlap, the later in the file wins (SPICE's rule); where they do not
///   meet they leave a gap, and the coverage is their union's spans. A time outside every span is
///   Error(bad_input) naming the file and the time; nothing is extrapolated. A corrupted segment
///   is Error(bad_input) naming the file, the segment and the state, epoch or record.
///
/// Validation is strict and every failure names the file and what is wrong: Error(io) when the
/// file cannot be read, Error(bad_input) for a wrong id word, ND/NI, LOCFMT or FTP string, a
/// truncated file (shorter than FREE - 1 words, or a record or segment past its end), a broken
/// summary list, a requested segment that is missing, is not of type 2, is not in frame J2000,
/// has a directory inconsistent with its length (N RSIZE + 4 words), records that do not tile
/// INIT + i INTLEN, a coefficient that is not finite, or records that do not join: consecutive
/// records of a JPL ephemeris agree in position and velocity at their shared boundary to rounding
/// (DE440: 0.12 mm, 2e-14 km/s), so a record whose position or velocity there is more than
/// spk_join_tolerance_km or spk_join_tolerance_km_s off its neighbour's is corrupted. A changed
/// coefficient moves the body by at most as much inside its record as at its ends, so any
/// corruption of a coefficient that moves a body by more than 0.5 m is caught.
///
/// The file is mapped into memory (POSIX mmap), not read: opening one costs the file record, the
/// summaries and each needed segment's four-word directory, whatever the file's size. A record's
/// own checks (MID and RADIUS, finite coefficients, its joins with both neighbours) run when the
/// record is first used (SpkCheck::on_first_use, the default: an evaluation in a corrupted record
/// throws, the other records serve), or for every record at once (SpkCheck::every_record, what
/// `starhorizon check-ephemeris` does). A record that passes is decoded to host order once and
/// kept (a few hundred bytes a record; a run keeps the few records it uses, a whole-file check
/// keeps none). An SpkFile is immutable once built but for its decoded records (published
/// atomically, once), and may be shared between threads. The file must not be truncated while it is open (the
/// mapping would then fault, as with any mapped file).

#include <atomic>
#include <cmath>
#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"

namespace starhorizon::astro {

/// NAIF integer ids of the bodies the library reads.
namespace naif_id {
inline constexpr int solar_system_barycenter = 0;
inline constexpr int earth_moon_barycenter = 3;
inline constexpr int sun = 10;
inline constexpr int moon = 301;
inline constexpr int earth = 399;
}  // namespace naif_id

/// NAIF frame id of J2000 (for the JPL DE files, the ICRF).
inline constexpr int naif_frame_j2000 = 1;

/// How far apart (km, km/s) two consecutive Chebyshev records may be at their shared boundary:
/// far above DE440's rounding (0.12 mm, 2e-14 km/s), far below a metre and a mm/s.
inline constexpr double spk_join_tolerance_km = 5e-4;
inline constexpr double spk_join_tolerance_km_s = 1e-9;

/// "Moon [301]", "Earth-Moon barycentre [3]", ... ("NAIF body 499" for bodies it does not name).
std::string naif_body_name(int naif_id);

/// One segment summary, as the file states it.
struct SpkSegmentSummary {
    /// Segment name from the name record, trailing blanks and NULs removed; a byte that is not
    /// printable ASCII is written \xNN (names go into reports and JSON, which hold text).
    std::string name;
    double start_tdb_s = 0.0;  ///< first instant covered (TDB s since J2000.0)
    double end_tdb_s = 0.0;    ///< last instant covered (TDB s since J2000.0)
    int target_id = 0;         ///< NAIF id of the body whose motion the segment gives
    int center_id = 0;         ///< NAIF id of the body it is relative to
    int frame_id = 0;          ///< NAIF frame id of the axes (1 = J2000)
    int data_type = 0;         ///< SPK data type (2 = Chebyshev position)
    int begin_address = 0;     ///< first word of the segment's data (1-based)
    int end_address = 0;       ///< last word of the segment's data (1-based)
};

/// A target relative to a center, by NAIF ids.
struct SpkBodyPair {
    int target_id = 0;
    int center_id = 0;
};

/// When the records' own checks run (see the file comment).
enum class SpkCheck {
    on_first_use,  ///< each record when it is first evaluated
    every_record,  ///< every record of every needed segment, as the file is opened
};

/// The bytes of an SPK file, mapped read-only (defined in spk.cpp).
class SpkBytes;

/// The largest distance (km) and speed difference (km/s) of consecutive records of a segment at
/// their shared boundaries (0 for a segment of one record).
struct SpkJoins {
    double largest_km = 0.0;
    double largest_km_s = 0.0;
};

namespace detail {
/// floor(x / intlen) (x = t - INIT, s; intlen = INTLEN, s), the record a time falls in, found
/// first by a multiplication with inverse_intlen = 1 / intlen: that quotient is within a few
/// units in the last place of the division's, so their floors can differ only next to a whole
/// number, and there the division decides. The same double as std::floor(x / intlen) always
/// (NaN for NaN), the division spared nearly always (the record's evaluation waits for it).
inline double spk_record_floor(double x, double intlen, double inverse_intlen) {
    const double q = x * inverse_intlen;
    const double k = std::floor(q);
    if (q - k > 1e-6 && q - k < 1.0 - 1e-6) return k;
    return std::floor(x / intlen);
}
}  // namespace detail

/// One record of a type-2 segment ready to be evaluated at one instant: its coefficients, decoded
/// and interleaved by degree (x_k y_k z_k, k = 0 .. count - 1), and the Chebyshev argument s of the
/// instant in the record, (t - MID) / RADIUS. It points into its segment's decoded records.
struct SpkSeries {
    const double* coefficients = nullptr;
    std::ptrdiff_t count = 0;  ///< coefficients an axis (degree + 1)
    double s = 0.0;
};

/// sum_k c_k T_k(s) for each axis (km), by Clenshaw's recurrence.
Eigen::Vector3d spk_position(const SpkSeries& series);

/// spk_position of two series, each the same to the bit as alone, evaluated side by side: the
/// two recurrences interleave (a recurrence is a chain of dependent operations, so one alone
/// leaves the processor waiting).
std::pair<Eigen::Vector3d, Eigen::Vector3d> spk_positions(const SpkSeries& a, const SpkSeries& b);

/// One type-2 segment of a mapped file: N Chebyshev records of equal span.
class SpkType2Segment {
public:
    /// Checks the segment's directory against its length and its summary's coverage.
    /// @param[in] summary  the segment's summary (times TDB s since J2000.0)
    /// @param[in] bytes  the mapped file, which holds words begin_address .. end_address
    /// @param[in] file_path  the file, for messages
    /// @throws Error(bad_input) for an inconsistent directory or coverage.
    SpkType2Segment(SpkSegmentSummary summary, std::shared_ptr<const SpkBytes> bytes,
                    const std::string& file_path);

    [[nodiscard]] const SpkSegmentSummary& summary() const { return summary_; }
    [[nodiscard]] int degree() const { return coefficients_per_axis_ - 1; }
    [[nodiscard]] double record_span_s() const { return intlen_s_; }
    [[nodiscard]] std::size_t record_count() const { return record_count_; }

    /// Checks every record (MID and RADIUS, finite coefficients, joins) and gives the largest
    /// joins. @throws Error(bad_input) naming the first bad record.
    [[nodiscard]] SpkJoins check_every_record() const;
    /// Checks the records that cover any of [start_tdb_s, end_tdb_s] (none when it misses the
    /// records' span). @throws Error(bad_input) naming the first bad record.
    void check_records(double start_tdb_s, double end_tdb_s) const;

    /// Whether the summary's coverage [start_tdb_s, end_tdb_s] holds tdb_s.
    [[nodiscard]] bool covers(double tdb_s) const {
        return tdb_s >= summary_.start_tdb_s && tdb_s <= summary_.end_tdb_s;
    }

    /// Position (km, the segment's frame) at tdb_s (TDB s since J2000.0), by Clenshaw's
    /// recurrence; no velocity work, no allocation for records of up to 32 coefficients an axis.
    /// Notes: precondition covers(tdb_s) (SpkTrajectory checks it); outside, the first or last
    ///     record is extrapolated.
    /// @throws Error(bad_input) when the record fails its checks (on its first use).
    [[nodiscard]] Eigen::Vector3d position_km(double tdb_s) const;

    /// The record that holds tdb_s, ready to evaluate there: position_km(t) is
    /// spk_position(series(t)). Same precondition and errors as position_km.
    [[nodiscard]] SpkSeries series(double tdb_s) const;

    /// Position (km) and velocity (km/s) at tdb_s; velocity from the derivative of the
    /// Chebyshev series divided by RADIUS. Same precondition and errors as position_km.
    [[nodiscard]] StateVector state(double tdb_s) const;

private:
    class Record;                                  // one record's words, decoded
    std::size_t record_index(double tdb_s) const;  // clamped to the records
    Record record(std::size_t i) const;
    void check_record(std::size_t i) const;   // verify_record, then decodes and keeps it
    void verify_record(std::size_t i) const;  // its words and its joins
    void check_words(std::size_t i) const;    // MID, RADIUS and finite coefficients
    StateVector record_end(std::size_t i, bool at_end) const;
    struct Gap {  // two records' position (km) and velocity (km/s) apart at their boundary
        double km = 0.0;
        double km_s = 0.0;
        [[nodiscard]] bool too_wide() const;
    };
    Gap join(std::size_t i) const;  // records i and i + 1
    [[noreturn]] void broken_join(std::size_t i, Gap gap) const;

    SpkSegmentSummary summary_;
    std::shared_ptr<const SpkBytes> bytes_;
    std::string bad_;        // "SPK file '...': segment '...' (...): ", for messages
    double init_s_ = 0.0;    // TDB s since J2000.0 at the start of record 0
    double intlen_s_ = 0.0;  // span of a record (s)
    double inverse_intlen_per_s_ = 0.0;
    std::size_t record_size_ = 0;  // words
    std::size_t record_count_ = 0;
    int coefficients_per_axis_ = 0;
    // decoded_[i]: record i's words in host order once it has passed its checks, MID, RADIUS and
    // then the coefficients interleaved by degree, x_k y_k z_k (null before;
    // published once, by whichever thread decodes it first; freed with the segment).
    class DecodedRecords {
    public:
        explicit DecodedRecords(std::size_t count = 0);
        DecodedRecords(DecodedRecords&&) noexcept = default;
        DecodedRecords& operator=(DecodedRecords&&) noexcept = default;
        ~DecodedRecords();
        [[nodiscard]] const double* get(std::size_t i) const {
            return slots_[i].load(std::memory_order_acquire);
        }
        /// Publishes `words` as record i's (or keeps the one another thread published first).
        const double* publish(std::size_t i, std::unique_ptr<double[]> words) const;

    private:
        std::size_t count_ = 0;
        std::unique_ptr<std::atomic<double*>[]> slots_;
    };
    DecodedRecords decoded_;
    const double* decoded_record(std::size_t i) const;  // checks and decodes on first use
};

/// The motion of one target relative to one center: the file's type-2 segments for that pair.
/// Where segments overlap, the one later in the file wins (SPICE's rule); together they must
/// cover one interval without gaps.
class SpkTrajectory {
public:
    /// @param[in] segments  in file order, all for one target and center, at least one
    /// @throws Error(bad_input) when the segments leave a gap in the coverage.
    SpkTrajectory(std::vector<SpkType2Segment> segments, const std::string& file_path);

    [[nodiscard]] int target_id() const { return segments_.front().summary().target_id; }
    [[nodiscard]] int center_id() const { return segments_.front().summary().center_id; }
    /// Coverage, TDB s since J2000.0.
    [[nodiscard]] double start_tdb_s() const { return start_tdb_s_; }
    [[nodiscard]] double end_tdb_s() const { return end_tdb_s_; }
    [[nodiscard]] const std::vector<SpkType2Segment>& segments() const { return segments_; }
    /// Checks every record of every segment that covers any of [start_tdb_s, end_tdb_s].
    void check_records(double start_tdb_s, double end_tdb_s) const;

    /// Position (km, J2000/ICRF axes) of the target relative to the center at tdb_s.
    /// @throws Error(bad_input) when tdb_s is outside the coverage (the message gives both).
    [[nodiscard]] Eigen::Vector3d position_km(double tdb_s) const;

    /// The record of the segment that holds tdb_s, ready to evaluate (SpkType2Segment::series):
    /// position_km(t) is spk_position(series(t)). @throws as position_km.
    [[nodiscard]] SpkSeries series(double tdb_s) const;

    /// Position (km) and velocity (km/s), J2000/ICRF axes. @throws as position_km.
    [[nodiscard]] StateVector state(double tdb_s) const;

private:
    const SpkType2Segment& segment_at(double tdb_s) const;
    [[noreturn]] void not_covered(double tdb_s) const;

    std::vector<SpkType2Segment> segments_;
    std::string file_path_;
    double start_tdb_s_ = 0.0;
    double end_tdb_s_ = 0.0;
};

/// A DAF/SPK file: its file record, every segment summary, and the trajectories asked for.
class SpkFile {
public:
    /// Maps the file, checks the file record and the summary list, then takes the type-2
    /// segments of each pair in `needed` (their records checked as `check` says).
    /// @param[in] path  the SPK file
    /// @param[in] needed  the (target, center) pairs to load
    /// @throws Error(io) when the file cannot be opened or read; Error(bad_input) when it is not
    ///     a valid DAF/SPK file, is truncated, or a needed pair has no usable segment (see the
    ///     file comment).
    SpkFile(const std::string& path, const std::vector<SpkBodyPair>& needed,
            SpkCheck check = SpkCheck::on_first_use);

    [[nodiscard]] const std::string& path() const { return path_; }
    /// "LTL-IEEE" or "BIG-IEEE".
    [[nodiscard]] const std::string& binary_format() const { return binary_format_; }
    /// The internal file name of the file record ("NIO2SPK" for DE440), trailing blanks and NULs
    /// removed, a byte that is not printable ASCII written \xNN (as SpkSegmentSummary::name).
    [[nodiscard]] const std::string& internal_name() const { return internal_name_; }
    /// Every segment summary, in file order (loaded or not).
    [[nodiscard]] const std::vector<SpkSegmentSummary>& summaries() const { return summaries_; }

    /// The loaded trajectory of target relative to center.
    /// @throws Error(invalid_argument) when that pair was not in `needed`.
    [[nodiscard]] const SpkTrajectory& trajectory(int target_id, int center_id) const;

private:
    std::string path_;
    std::shared_ptr<const SpkBytes> bytes_;
    std::string binary_format_;
    std::string internal_name_;
    std::vector<SpkSegmentSummary> summaries_;
    std::vector<SpkTrajectory> trajectories_;
};

}  // namespace starhorizon::astro
