#pragma once
/// @file trajectory_file.hpp
/// A CSM trajectory read from a file instead of integrated from a vector (the TRAJECTORY card;
/// docs/model.md §4, "A trajectory from a file"): what the CCSDS OEM reader and the SPK reader
/// give, in one form.
///
/// - Times: TDB seconds since J2000.0 (an SPK's own scale; an OEM's epochs are converted to TDB
///   as it is read, whatever its TIME_SYSTEM).
/// - Axes: GCRS, i.e. ICRF axes at the center (an OEM's ICRF and GCRF; an SPK's J2000, frame 1,
///   which SPICE takes as ICRF; an OEM's EME2000 rotated to them with the IAU 2006 frame bias,
///   r_gcrs = frame_bias' * r_eme2000).
/// - Center: the Earth or the Moon; the states are the CSM's relative to it (km, km/s).
///
/// A file may leave gaps (between OEM segments, between SPK segments): coverage() lists the spans
/// it covers, and a state is given only inside one. Nothing is extrapolated.
/// @see share/doc/starhorizon/model.md §4, "A trajectory from a file"

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/frames.hpp"

namespace starhorizon::astro {

/// One span a trajectory file covers without a gap (TDB s since J2000.0), start <= end.
struct TrajectorySpan {
    double start_tdb_s = 0.0;
    double end_tdb_s = 0.0;
};

/// The CSM states a trajectory file gives (see the file comment). Immutable once read; may be
/// shared between threads.
class TrajectoryFile {
public:
    TrajectoryFile() = default;
    TrajectoryFile(const TrajectoryFile&) = delete;
    TrajectoryFile& operator=(const TrajectoryFile&) = delete;
    TrajectoryFile(TrajectoryFile&&) = delete;
    TrajectoryFile& operator=(TrajectoryFile&&) = delete;
    virtual ~TrajectoryFile() = default;

    /// The file as it was opened, for messages.
    [[nodiscard]] virtual const std::string& path() const = 0;
    /// The body the states are relative to.
    [[nodiscard]] virtual Body center() const = 0;
    /// The spans covered, in time order, disjoint: two spans with a gap between them are two.
    [[nodiscard]] virtual std::vector<TrajectorySpan> coverage() const = 0;
    /// One line for the report: format, frame, time system, interpolation, e.g.
    /// "CCSDS OEM, 2 segments, EME2000, UTC, Lagrange degree 7".
    [[nodiscard]] virtual std::string description() const = 0;
    /// The CSM relative to center(), GCRS axes (km, km/s), at tdb_s.
    /// @throws Error(bad_input) naming the file and the time when no span covers tdb_s.
    [[nodiscard]] virtual StateVector state_gcrs(double tdb_s) const = 0;
};

/// Whether a file's coverage holds tdb_s.
bool covers(const TrajectoryFile& file, double tdb_s);

/// Reads a CCSDS OEM in KVN (CCSDS 502.0-B-3): its segments, metadata and states (oem.cpp).
/// @throws Error(io) when the file cannot be read; Error(bad_input) naming the file and line
///     for anything it does not accept.
std::shared_ptr<const TrajectoryFile> read_oem_file(const std::string& path);

/// Reads the CSM's trajectory from an SPK file: the segments of types 2, 3, 9 and 13 of one
/// target, all relative to one center, the Earth (399) or the Moon (301), in frame J2000
/// (spk_trajectory.cpp).
/// @param[in] target_id  the NAIF id of the CSM; none: the file's only target (an error, naming
///     the targets, when it holds several)
/// @throws Error(io) when the file cannot be read; Error(bad_input) naming the file, segment and
///     record for a file that is not a valid SPK, a corrupted record, a center that is neither
///     Earth nor Moon, or another frame.
std::shared_ptr<const TrajectoryFile> read_spk_trajectory(const std::string& path,
                                                          std::optional<int> target_id = std::nullopt);

/// Reads either, by the file's first bytes ("DAF/SPK" an SPK, "CCSDS_OEM_VERS" an OEM).
/// @throws as the readers, or Error(bad_input) for a file that is neither.
std::shared_ptr<const TrajectoryFile> read_trajectory_file(const std::string& path);

}  // namespace starhorizon::astro
