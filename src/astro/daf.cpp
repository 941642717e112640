// The DAF/SPK file level shared by the planetary and the trajectory readers (daf.hpp).
#include "astro/daf.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <limits>
#include <utility>

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/error.hpp"

namespace starhorizon::astro {

namespace {

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
constexpr ByteOrder host_order = ByteOrder::big;
#else
constexpr ByteOrder host_order = ByteOrder::little;
#endif

static_assert(std::numeric_limits<double>::is_iec559, "SPK files hold IEEE 754 doubles");

using daf::words_per_record;
constexpr int spk_nd = 2;                                         // doubles in a summary
constexpr int spk_ni = 6;                                         // integers in a summary
constexpr std::size_t summary_words = spk_nd + (spk_ni + 1) / 2;  // 5
constexpr std::size_t summary_name_chars = 8 * summary_words;     // 40
constexpr std::size_t max_summaries_per_record = (words_per_record - 3) / summary_words;  // 25

// File-record layout (byte offsets).
constexpr std::size_t id_word_at = 0, nd_at = 8, ni_at = 12, ifname_at = 16, ifname_chars = 60;
constexpr std::size_t fward_at = 76, bward_at = 80, free_at = 84, locfmt_at = 88, ftp_at = 699;
// The FTP validation string: bytes that a text-mode transfer would alter.
constexpr char ftp_string[] = "FTPSTR:\r:\n:\r\n:\r\0:\x81:\x10\xCE:ENDFTP";
constexpr std::size_t ftp_chars = sizeof ftp_string - 1;  // 28

// Bytes as text: printable ASCII as it is, every other byte (a control, DEL, >= 0x80) as \xNN.
std::string escaped(const unsigned char* p, std::size_t n) {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) {
        if (p[i] >= 0x20 && p[i] < 0x7f) {
            s += static_cast<char>(p[i]);
        } else {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\x%02X", p[i]);
            s += buf;
        }
    }
    return s;
}

// A name field of the file (the internal file name, a segment's name) as text, trailing blanks
// and NULs removed: the names go into reports, messages and JSON, which hold text, so a byte that
// is not printable ASCII is kept as \xNN (a raw one would make invalid UTF-8 of the JSON).
std::string name_field(const unsigned char* p, std::size_t n) {
    while (n > 0 && (p[n - 1] == ' ' || p[n - 1] == '\0')) --n;
    return escaped(p, n);
}

// Printable form of an id word or LOCFMT for messages ('DAF/SPK ' -> "DAF/SPK", bytes as \xNN).
std::string printable(const unsigned char* p, std::size_t n) {
    return "'" + escaped(p, n) + "'";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// SpkBytes

SpkBytes::SpkBytes(const std::string& path) : path_(path) {
    const std::string prefix = daf::file_prefix(path);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        throw Error(ErrorCode::io,
                    prefix + (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file"));
    }
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        throw Error(ErrorCode::io, prefix + "cannot be opened for reading: " + std::strerror(errno));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
        const int e = errno;
        ::close(fd);
        throw Error(ErrorCode::io, prefix + "cannot get its size: " + std::strerror(e));
    }
    size_ = static_cast<std::uintmax_t>(st.st_size);
    if (size_ > 0) {  // an empty file maps nothing (and is rejected as truncated)
        void* p = ::mmap(nullptr, static_cast<std::size_t>(size_), PROT_READ, MAP_PRIVATE, fd, 0);
        if (p == MAP_FAILED) {
            const int e = errno;
            ::close(fd);
            throw Error(ErrorCode::io, prefix + "cannot be mapped into memory: " + std::strerror(e));
        }
        data_ = static_cast<const unsigned char*>(p);
    }
    ::close(fd);  // the mapping stays valid without the descriptor
}

SpkBytes::~SpkBytes() {
    if (data_ != nullptr) ::munmap(const_cast<unsigned char*>(data_), static_cast<std::size_t>(size_));
}

const unsigned char* SpkBytes::at(std::uintmax_t offset, std::uintmax_t count) const {
    if (offset > size_ || count > size_ - offset) {
        throw Error(ErrorCode::io, daf::file_prefix(path_) + "bytes " + std::to_string(offset) + " .. " +
                                       std::to_string(offset + count) + " are past its end (" +
                                       std::to_string(size_) + " bytes)");
    }
    return data_ + offset;
}

// ---------------------------------------------------------------------------------------------
// daf

namespace daf {

std::int32_t load_int32(const unsigned char* p, ByteOrder order) {
    std::uint32_t u = 0;
    std::memcpy(&u, p, sizeof u);
    if (order != host_order) u = __builtin_bswap32(u);
    std::int32_t i = 0;
    std::memcpy(&i, &u, sizeof i);
    return i;
}

double load_double(const unsigned char* p, ByteOrder order) {
    std::uint64_t u = 0;
    std::memcpy(&u, p, sizeof u);
    if (order != host_order) u = __builtin_bswap64(u);
    double d = 0.0;
    std::memcpy(&d, &u, sizeof d);
    return d;
}

std::string number(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

std::string text_number(double x) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.4g", x);
    return buf;
}

std::string describe_time(double tdb_s) {
    std::string s = "TDB " + number(tdb_s) + " s";
    if (std::isfinite(tdb_s)) {
        try {
            s = format_utc(tdb_s) + " (" + s + ")";
        } catch (const Error&) {
            // outside ERFA's calendar: the seconds alone
        }
    }
    return s;
}

std::string pair_name(int target_id, int center_id) {
    return naif_body_name(target_id) + " relative to " + naif_body_name(center_id);
}

std::string file_prefix(const std::string& path) {
    return "SPK file '" + path + "': ";
}

std::string segment_prefix(const std::string& path, const SpkSegmentSummary& s) {
    return file_prefix(path) + "segment '" + s.name + "' (" + pair_name(s.target_id, s.center_id) + "): ";
}

bool is_whole_number(double x, double lo, double hi) {
    return std::isfinite(x) && x >= lo && x <= hi && x == std::floor(x);
}

namespace {

// What record 1 says.
struct FileRecord {
    ByteOrder order = ByteOrder::little;
    std::string binary_format;
    std::string internal_name;
    std::int32_t fward = 0;
    std::int32_t bward = 0;
    std::int32_t free_address = 0;
};

FileRecord parse_file_record(const unsigned char* r, const std::string& path) {
    const std::string bad = file_prefix(path);
    const unsigned char* id = r + id_word_at;
    if (std::memcmp(id, "DAF/SPK ", 8) != 0) {
        const bool other_daf = std::memcmp(id, "DAF/", 4) == 0 || std::memcmp(id, "NAIF/DAF", 8) == 0;
        throw Error(ErrorCode::bad_input,
                    bad + "id word is " + printable(id, 8) + ", expected 'DAF/SPK '" +
                        (other_daf ? " (a DAF file, but not a current SPK file)" : " (not a DAF/SPK file)"));
    }
    FileRecord f;
    f.binary_format = std::string(reinterpret_cast<const char*>(r + locfmt_at), 8);
    if (f.binary_format == "LTL-IEEE") {
        f.order = ByteOrder::little;
    } else if (f.binary_format == "BIG-IEEE") {
        f.order = ByteOrder::big;
    } else {
        throw Error(ErrorCode::bad_input, bad + "binary format (LOCFMT) is " + printable(r + locfmt_at, 8) +
                                              "; only 'LTL-IEEE' and 'BIG-IEEE' are read");
    }
    const std::int32_t nd = load_int32(r + nd_at, f.order);
    const std::int32_t ni = load_int32(r + ni_at, f.order);
    if (nd != spk_nd || ni != spk_ni) {
        throw Error(ErrorCode::bad_input, bad + "summary format ND = " + std::to_string(nd) + ", NI = " +
                                              std::to_string(ni) + "; an SPK file has ND = 2, NI = 6");
    }
    if (std::memcmp(r + ftp_at, ftp_string, ftp_chars) != 0) {
        throw Error(ErrorCode::bad_input,
                    bad +
                        "the FTP validation string (bytes 699-726) is damaged: the file was probably "
                        "copied in text mode");
    }
    f.internal_name = name_field(r + ifname_at, ifname_chars);
    f.fward = load_int32(r + fward_at, f.order);
    f.bward = load_int32(r + bward_at, f.order);
    f.free_address = load_int32(r + free_at, f.order);
    return f;
}

// Walks the summary records FWARD -> ... -> BWARD and decodes every summary.
std::vector<SpkSegmentSummary> read_summaries(const SpkBytes& file, const FileRecord& f,
                                              const std::string& path) {
    const std::string bad = file_prefix(path);
    const std::uintmax_t records_in_file = file.size_bytes() / record_bytes;  // whole records
    std::vector<SpkSegmentSummary> summaries;
    std::int32_t record = f.fward, previous = 0;
    std::uintmax_t visited = 0;
    while (record != 0) {
        // A summary record and the name record after it must both be whole in the file.
        if (record < 2 || static_cast<std::uintmax_t>(record) + 1 > records_in_file) {
            throw Error(ErrorCode::bad_input,
                        bad + "summary record " + std::to_string(record) + " (with its name record) is " +
                            (record < 2 ? "not a valid record number" : "past the end of the file") +
                            ": the file has " + std::to_string(records_in_file) +
                            " whole records (truncated?)");
        }
        if (++visited > records_in_file) {
            throw Error(ErrorCode::bad_input, bad + "the summary records form a loop");
        }
        const unsigned char* bytes =
            file.at((static_cast<std::uintmax_t>(record) - 1) * record_bytes, 2 * record_bytes);
        const auto word = [&](std::size_t i) { return load_double(bytes + i * word_bytes, f.order); };
        const double next = word(0), prev = word(1), count = word(2);
        if (!is_whole_number(next, 0, static_cast<double>(records_in_file)) || prev != previous ||
            !is_whole_number(count, 0, max_summaries_per_record)) {
            throw Error(ErrorCode::bad_input, bad + "summary record " + std::to_string(record) +
                                                  " is damaged: NEXT = " + number(next) + ", PREV = " +
                                                  number(prev) + " (expected " + std::to_string(previous) +
                                                  "), NSUM = " + number(count) + " (0-25)");
        }
        for (std::size_t i = 0; i < static_cast<std::size_t>(count); ++i) {
            const unsigned char* s = bytes + (3 + i * summary_words) * word_bytes;
            SpkSegmentSummary summary;
            summary.start_tdb_s = load_double(s, f.order);
            summary.end_tdb_s = load_double(s + word_bytes, f.order);
            const unsigned char* ints = s + spk_nd * word_bytes;
            summary.target_id = load_int32(ints, f.order);
            summary.center_id = load_int32(ints + 4, f.order);
            summary.frame_id = load_int32(ints + 8, f.order);
            summary.data_type = load_int32(ints + 12, f.order);
            summary.begin_address = load_int32(ints + 16, f.order);
            summary.end_address = load_int32(ints + 20, f.order);
            summary.name = name_field(bytes + record_bytes + i * summary_name_chars, summary_name_chars);
            summaries.push_back(std::move(summary));
        }
        previous = record;
        record = static_cast<std::int32_t>(next);
    }
    if (previous != f.bward) {
        throw Error(ErrorCode::bad_input, bad + "the last summary record is " + std::to_string(previous) +
                                              " but BWARD says " + std::to_string(f.bward));
    }
    return summaries;
}

// Every segment's data must lie in the file, after the file record.
void check_addresses(const SpkSegmentSummary& s, std::uintmax_t file_bytes, const std::string& path) {
    const std::uintmax_t words_in_file = file_bytes / word_bytes;
    if (!(s.begin_address > static_cast<std::int32_t>(words_per_record) && s.begin_address <= s.end_address &&
          static_cast<std::uintmax_t>(s.end_address) <= words_in_file)) {
        throw Error(
            ErrorCode::bad_input,
            segment_prefix(path, s) + "data addresses " + std::to_string(s.begin_address) + " .. " +
                std::to_string(s.end_address) + " are outside the file's words " +
                std::to_string(words_per_record + 1) + " .. " + std::to_string(words_in_file) +
                (static_cast<std::uintmax_t>(s.end_address) > words_in_file ? " (truncated file?)" : ""));
    }
}

}  // namespace

SpkIndex open_spk(const std::string& path) {
    auto mapped = std::make_shared<SpkBytes>(path);
    const SpkBytes& file = *mapped;
    const std::string bad = file_prefix(path);
    if (file.size_bytes() < record_bytes) {
        throw Error(ErrorCode::bad_input, bad + "truncated: " + std::to_string(file.size_bytes()) +
                                              " bytes, shorter than the 1024-byte file record");
    }
    const FileRecord f = parse_file_record(file.at(0, record_bytes), path);
    mapped->set_order(f.order);
    const std::uintmax_t words_in_file = file.size_bytes() / word_bytes;
    if (f.free_address < 1 || static_cast<std::uintmax_t>(f.free_address) - 1 > words_in_file) {
        throw Error(
            ErrorCode::bad_input,
            bad + "truncated: " + std::to_string(file.size_bytes()) +
                " bytes, but the file record's FREE = " + std::to_string(f.free_address) +
                " says the data run to byte " +
                std::to_string((static_cast<std::uintmax_t>(std::max(f.free_address, 1)) - 1) * word_bytes));
    }
    SpkIndex index;
    index.summaries = read_summaries(file, f, path);
    for (const auto& s : index.summaries) check_addresses(s, file.size_bytes(), path);
    index.bytes = std::move(mapped);
    index.binary_format = f.binary_format;
    index.internal_name = f.internal_name;
    return index;
}

ChebyshevDirectory read_chebyshev_directory(const SpkSegmentSummary& summary, const SpkBytes& bytes,
                                            int components, const std::string& bad) {
    const std::size_t words = static_cast<std::size_t>(summary.end_address - summary.begin_address) + 1;
    if (words < 4) {
        throw Error(ErrorCode::bad_input,
                    bad + "holds " + std::to_string(words) + " words, fewer than its 4-word directory");
    }
    const unsigned char* directory =
        bytes.at((static_cast<std::uintmax_t>(summary.end_address) - 4) * word_bytes, 4 * word_bytes);
    const auto word = [&](std::size_t i) { return load_double(directory + i * word_bytes, bytes.order()); };
    const double init = word(0), intlen = word(1), rsize = word(2), n = word(3);
    const double available = static_cast<double>(words - 4);
    if (!(std::isfinite(init) && std::isfinite(intlen) && intlen > 0.0)) {
        throw Error(ErrorCode::bad_input, bad + "directory INIT = " + number(init) + " s, INTLEN = " +
                                              number(intlen) + " s: both must be finite, INTLEN > 0");
    }
    const double series = components;
    if (!(is_whole_number(rsize, 2 + series, available) && std::fmod(rsize - 2.0, series) == 0.0)) {
        throw Error(ErrorCode::bad_input, bad + "record size RSIZE = " + number(rsize) +
                                              " words: must be 2 + " + std::to_string(components) +
                                              " (degree + 1), at most the " + number(available) +
                                              " words of records");
    }
    if (!(is_whole_number(n, 1, available) && n * rsize == available)) {
        throw Error(ErrorCode::bad_input, bad + "record count N = " + number(n) +
                                              " is inconsistent with the segment length: N x RSIZE + 4 = " +
                                              number(n * rsize + 4.0) + " words, but the segment holds " +
                                              std::to_string(words) + " words");
    }
    ChebyshevDirectory d;
    d.init_s = init;
    d.intlen_s = intlen;
    d.record_size = static_cast<std::size_t>(rsize);
    d.record_count = static_cast<std::size_t>(n);
    d.coefficients_per_series = static_cast<int>((d.record_size - 2) / static_cast<std::size_t>(components));

    // The records must cover the stated coverage (each record's tiling is checked on its use).
    const double slack_s = 1e-6 * intlen;  // rounding only
    const double records_end = init + n * intlen;
    if (!(std::isfinite(summary.start_tdb_s) && std::isfinite(summary.end_tdb_s) &&
          summary.start_tdb_s <= summary.end_tdb_s && summary.start_tdb_s >= init - slack_s &&
          summary.end_tdb_s <= records_end + slack_s)) {
        throw Error(ErrorCode::bad_input, bad + "stated coverage " + describe_time(summary.start_tdb_s) +
                                              " to " + describe_time(summary.end_tdb_s) +
                                              " is not within its records' span " + describe_time(init) +
                                              " to " + describe_time(records_end));
    }
    return d;
}

void check_chebyshev_record(const double* words, std::size_t i, const ChebyshevDirectory& directory,
                            const std::string& bad) {
    const std::string which =
        "record " + std::to_string(i + 1) + " of " + std::to_string(directory.record_count);
    const double slack_s = 1e-6 * directory.intlen_s;  // rounding only
    const double mid = directory.init_s + (static_cast<double>(i) + 0.5) * directory.intlen_s;
    const double radius = 0.5 * directory.intlen_s;
    if (!(std::fabs(words[0] - mid) <= slack_s && std::fabs(words[1] - radius) <= slack_s)) {
        throw Error(ErrorCode::bad_input, bad + which + " has MID = " + number(words[0]) +
                                              " s, RADIUS = " + number(words[1]) +
                                              " s; the directory implies MID = " + number(mid) +
                                              " s, RADIUS = " + number(radius) + " s");
    }
    for (std::size_t k = 2; k < directory.record_size; ++k) {
        if (!std::isfinite(words[k])) {
            throw Error(ErrorCode::bad_input, bad + which + ": coefficient " + std::to_string(k - 1) +
                                                  " is not finite (" + number(words[k]) + ")");
        }
    }
}

}  // namespace daf
}  // namespace starhorizon::astro
