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
#include "starhorizon/astro/predictor.hpp"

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

/// A file's coverage for messages: "1968-12-21 15:40:20.789 UTC to ... and ... to ...".
std::string describe_coverage(const TrajectoryFile& file);

/// Reads a CCSDS OEM in KVN (CCSDS 502.0-B-3): its segments, metadata and states (oem.cpp).
/// @throws Error(io) when the file cannot be read; Error(bad_input) naming the file and line
///     for anything it does not accept.
std::shared_ptr<const TrajectoryFile> read_oem_file(const std::string& path);

/// Reads a CCSDS OEM in KVN from its text, `source` naming it in messages (what read_oem_file
/// does after reading the file; the fuzz target's entry).
std::shared_ptr<const TrajectoryFile> read_oem(const std::string& text, const std::string& source);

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

/// A trajectory file as the processor reads it: the CSM relative to the file's center over a
/// span, in BRCS at TT instants,
///     r_brcs = brcs_from_gcrs * r_gcrs(tdb(t)),   v_brcs = brcs_from_gcrs * v_gcrs(tdb(t)),
/// with the environment's brcs_from_gcrs and tdb(t) = tdb_from_tt(t) (time.hpp).
class FileTrajectory final : public CsmTrajectory {
public:
    /// @param[in] start_tt_s, end_tt_s  the span it is read over (TT s since J2000.0), which the
    ///     file need not cover whole (a time it does not cover is an error when asked for)
    /// @throws Error(invalid_argument) for a null file or a span that is not finite with start <= end.
    FileTrajectory(std::shared_ptr<const TrajectoryFile> file, double start_tt_s, double end_tt_s,
                   const PredictorEnvironment& env);

    [[nodiscard]] const TrajectoryFile& file() const { return *file_; }
    [[nodiscard]] const std::shared_ptr<const TrajectoryFile>& shared_file() const { return file_; }

    /// @throws Error(invalid_argument) outside the span; Error(bad_input) (the file's) where the
    ///     file does not cover tt_s.
    [[nodiscard]] StateVector central_state_brcs(double tt_s) const override;
    /// A file carries no state transition matrix: @throws Error(invalid_argument).
    [[nodiscard]] Eigen::Matrix<double, 6, 6> state_transition(double tt_s) const override;

private:
    std::shared_ptr<const TrajectoryFile> file_;
};

/// The CSM's state a trajectory file gives at an epoch, as a vector: relative to the file's
/// center, BRCS (r_brcs = brcs_from_gcrs * r_gcrs at TDB(t)).
/// @throws Error(bad_input) (the file's) when the file does not cover epoch_tt_s.
CsmVector file_vector(const TrajectoryFile& file, double epoch_tt_s, const PredictorEnvironment& env);

/// A trajectory file as the reference of a vector solved for at an epoch t0 (docs/model.md §6,
/// "A trajectory from a file"): the file's state there, x_ref = x_file(t0), and the force model's
/// prediction from it with its state transition matrix Phi(t, t0), over a span. The trajectory of
/// a vector x0 at t0 is the file's corrected to first order along the prediction,
///     x(t) = x_file(t) + Phi(t, t0) (x0 - x_ref)
/// (the file itself for x0 = x_ref), and the prediction's distance from the file shows how far
/// the file's dynamics and the force model's differ (drift()).
class FileReference {
public:
    /// @param[in] epoch_tt_s  t0 (TT s since J2000.0), which the file must cover
    /// @param[in] start_tt_s, end_tt_s  the span (widened to hold t0)
    /// @throws Error(bad_input) when the file does not cover t0; as CsmEphemeris.
    FileReference(std::shared_ptr<const TrajectoryFile> file, double epoch_tt_s, double start_tt_s,
                  double end_tt_s, const PredictorEnvironment& env, const PredictorSettings& settings);

    [[nodiscard]] const std::shared_ptr<const TrajectoryFile>& file() const { return file_; }
    /// x_ref: the file's state at t0.
    [[nodiscard]] const CsmVector& vector() const { return prediction_.vector(); }
    /// The force model's prediction from x_ref, with Phi(t, t0).
    [[nodiscard]] const CsmEphemeris& prediction() const { return prediction_; }
    /// The file over the span (FileTrajectory).
    [[nodiscard]] const FileTrajectory& trajectory() const { return file_trajectory_; }

    /// How far the prediction from x_ref is from the file at each of `times_tt_s` (which the file
    /// covers): the largest distance (km) and speed difference (km/s), and when.
    struct Drift {
        double position_km = 0.0, velocity_km_s = 0.0;
        double position_at_tt_s = 0.0;
    };
    [[nodiscard]] Drift drift(const std::vector<double>& times_tt_s) const;

private:
    std::shared_ptr<const TrajectoryFile> file_;
    FileTrajectory file_trajectory_;
    CsmEphemeris prediction_;
};

/// The trajectory of a vector x0 at a file reference's epoch (FileReference):
///     x(t) = x_file(t) + Phi(t, t0) (x0 - x_ref),   Phi(t, t0) the prediction's.
class CorrectedTrajectory final : public CsmTrajectory {
public:
    /// @throws Error(invalid_argument) for a null reference, or a vector of another epoch or body.
    CorrectedTrajectory(std::shared_ptr<const FileReference> reference, const CsmVector& vector);

    [[nodiscard]] StateVector central_state_brcs(double tt_s) const override;
    [[nodiscard]] Eigen::Matrix<double, 6, 6> state_transition(double tt_s) const override;

private:
    std::shared_ptr<const FileReference> reference_;
    Vector6 dx_;  ///< x0 - x_ref (km, km/s)
};

}  // namespace starhorizon::astro
