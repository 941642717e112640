#pragma once
/// @file data_check.hpp
/// Checks of the data the processor reads (`starhorizon check-ephemeris`): every Chebyshev
/// record of an SPK file, and a bundled file against its provenance (size and SHA-256). The
/// check's report and JSON are output/data_check_output.hpp's.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/spk.hpp"

namespace starhorizon::astro {

/// The SHA-256 of a file's bytes, 64 lower-case hexadecimal digits (GNU Nettle's sha256).
/// @throws Error(io) when the file cannot be read.
std::string sha256_of_file(const std::string& path);

/// What a data file's provenance file (beside it, its extension replaced by ".provenance", as
/// data/ephemeris/de440-1960-2040.provenance) states of it.
struct Provenance {
    std::string path;               ///< the provenance file
    std::uintmax_t size_bytes = 0;  ///< its "Size:" line
    std::string sha256;             ///< its "sha256:" line
};

/// The provenance of a data file, if a provenance file is beside it.
/// @throws Error(bad_input) when the provenance file lacks its Size or sha256 line.
std::optional<Provenance> provenance_of(const std::string& data_path);

/// One segment of a checked SPK file.
struct SegmentCheck {
    astro::SpkSegmentSummary summary;
    int degree = 0;
    std::size_t records = 0;
    double record_span_s = 0.0;
    double largest_join_km = 0.0;  ///< of consecutive records at their shared boundaries
    double largest_join_km_s = 0.0;
};

/// The check of an SPK file: every type-2 segment read with every check of astro::SpkFile (the
/// joins of consecutive records included), and its provenance when it has one.
struct EphemerisCheck {
    std::string path;
    std::uintmax_t size_bytes = 0;
    std::vector<SegmentCheck> segments;
    std::vector<astro::SpkSegmentSummary> unchecked;  ///< segments of another type (not read)
    std::optional<Provenance> provenance;
    std::string sha256;  ///< the file's, when it has a provenance
    [[nodiscard]] bool provenance_matches() const {
        return !provenance || (provenance->size_bytes == size_bytes && provenance->sha256 == sha256);
    }
};

/// Checks an SPK file: first as the processor opens a file an EPHEMERIS card names
/// (astro::SolarSystemEphemeris: the Sun, Earth-Moon barycentre, Earth and Moon segments, type 2,
/// frame J2000), then every record of every type-2 segment. A file the processor refuses throws
/// its Error(bad_input), word for word; a corrupted record throws Error(bad_input) naming the
/// file, the segment and the record (astro::SpkFile); a size or checksum that differs from the
/// provenance's is reported in the result (provenance_matches()).
/// @throws Error(io) when the file cannot be read.
EphemerisCheck check_ephemeris(const std::string& path);

}  // namespace starhorizon::astro
