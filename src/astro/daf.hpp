#pragma once
/// @file daf.hpp
/// The DAF/SPK file level, shared by the planetary reader (spk.cpp: SpkFile) and the CSM
/// trajectory reader (spk_trajectory.cpp): the mapped bytes, the file record and its checks (id
/// word, ND/NI, LOCFMT and byte order, FTP string, FREE), the summary list and each segment's data
/// addresses, and the directory of a Chebyshev segment (types 2 and 3). The format is described in
/// include/starhorizon/astro/spk.hpp. Internal to the library.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "starhorizon/astro/spk.hpp"

namespace starhorizon::astro {

enum class ByteOrder { little, big };

// The bytes of a file, mapped read-only; every failure is an Error(io) naming the file.
class SpkBytes {
public:
    explicit SpkBytes(const std::string& path);
    ~SpkBytes();
    SpkBytes(const SpkBytes&) = delete;
    SpkBytes& operator=(const SpkBytes&) = delete;
    SpkBytes(SpkBytes&&) = delete;
    SpkBytes& operator=(SpkBytes&&) = delete;

    [[nodiscard]] std::uintmax_t size_bytes() const { return size_; }
    /// The byte order of the file's numbers (its file record's LOCFMT).
    [[nodiscard]] ByteOrder order() const { return order_; }
    void set_order(ByteOrder order) { order_ = order; }

    /// Bytes [offset, offset + count).
    /// @throws Error(io) when they are not all in the file (the callers check first).
    [[nodiscard]] const unsigned char* at(std::uintmax_t offset, std::uintmax_t count) const;

private:
    std::string path_;
    const unsigned char* data_ = nullptr;
    std::uintmax_t size_ = 0;
    ByteOrder order_ = ByteOrder::little;
};

namespace daf {

inline constexpr std::size_t record_bytes = 1024;
inline constexpr std::size_t word_bytes = 8;
inline constexpr std::size_t words_per_record = record_bytes / word_bytes;  // 128

double load_double(const unsigned char* p, ByteOrder order);
std::int32_t load_int32(const unsigned char* p, ByteOrder order);

/// x with 17 significant digits (a double read back exactly).
std::string number(double x);
/// x with 4 significant digits, for a sentence.
std::string text_number(double x);
/// A time for messages: the UTC date when ERFA can give one, and the TDB seconds.
std::string describe_time(double tdb_s);
/// "Moon [301] relative to Earth [399]".
std::string pair_name(int target_id, int center_id);
/// "SPK file 'PATH': ".
std::string file_prefix(const std::string& path);
/// "SPK file 'PATH': segment 'NAME' (TARGET relative to CENTER): ".
std::string segment_prefix(const std::string& path, const SpkSegmentSummary& s);
/// Whether x is finite, a whole number and in [lo, hi].
bool is_whole_number(double x, double lo, double hi);

/// A DAF/SPK file opened and its header checked: the mapped bytes (in the file's byte order), the
/// file record's fields, and every segment summary (in file order), each segment's data addresses
/// inside the file.
struct SpkIndex {
    std::shared_ptr<SpkBytes> bytes;
    std::string binary_format;  // "LTL-IEEE" or "BIG-IEEE"
    std::string internal_name;
    std::vector<SpkSegmentSummary> summaries;
};

/// Maps the file and checks its file record (id word, ND/NI, LOCFMT, FTP string), FREE against
/// its length, the summary list, and every segment's data addresses against the file.
/// @throws Error(io) when the file cannot be read; Error(bad_input) naming the file for anything
///     wrong (spk.hpp, the file comment).
SpkIndex open_spk(const std::string& path);

/// The directory of a Chebyshev segment, type 2 (position) or 3 (position and velocity): N
/// records of RSIZE words, then INIT, INTLEN, RSIZE, N. A record is MID, RADIUS, then the
/// degree + 1 coefficients of each of `components` series (3 for type 2, 6 for type 3).
struct ChebyshevDirectory {
    double init_s = 0.0;
    double intlen_s = 0.0;
    std::size_t record_size = 0;  // words
    std::size_t record_count = 0;
    int coefficients_per_series = 0;  // degree + 1
};

/// Reads and checks a Chebyshev segment's directory against the segment's length (N RSIZE + 4
/// words, RSIZE = 2 + components (degree + 1)) and the summary's coverage (within INIT ..
/// INIT + N INTLEN). `bad` starts the messages (segment_prefix).
/// @throws Error(bad_input) for an inconsistent directory or coverage.
ChebyshevDirectory read_chebyshev_directory(const SpkSegmentSummary& summary, const SpkBytes& bytes,
                                            int components, const std::string& bad);

/// Checks a Chebyshev record's words (decoded, `directory.record_size` of them) as record i
/// (0-based): MID and RADIUS those the directory implies (record i spans INIT + i INTLEN ..
/// INIT + (i + 1) INTLEN, to rounding), every coefficient finite.
/// @throws Error(bad_input) "BAD record I of N ..." naming what is wrong.
void check_chebyshev_record(const double* words, std::size_t i, const ChebyshevDirectory& directory,
                            const std::string& bad);

}  // namespace daf
}  // namespace starhorizon::astro
