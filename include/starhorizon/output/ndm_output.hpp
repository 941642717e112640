#pragma once
/// @file ndm_output.hpp
/// CCSDS Navigation Data Messages (CCSDS 502.0-B-3, Orbit Data Messages), in KVN (keyword = value
/// notation), for the tools navigation analysts already have (GMAT, Orekit, SPICE's converters):
/// the Orbit Parameter Message (OPM: one state and its covariance) of a solution that solved for
/// the CSM vector, and the Orbit Ephemeris Message (OEM: segments of sampled states) of the
/// predicted trajectories. docs/ndm.md says what is written and why.
///
/// The messages are plain structs, written by write_opm and write_oem, so that any source of
/// states (a trajectory file, a simulation) can be written the same way; opm_of_solution,
/// solution_opms and trajectory_oem build them from a processed deck.
///
/// Units: km, km/s; covariances km^2, km^2/s, km^2/s^2. Times: TT seconds since J2000.0 inside,
/// written as UTC calendar instants "YYYY-MM-DDThh:mm:ss.ffffff" (TIME_SYSTEM = UTC).
/// Frames: the library's BRCS rotated to EME2000 or ICRF axes (ndm_frame_from_brcs), at the
/// vector's central body.

#include <cstddef>
#include <ctime>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/process.hpp"
#include "starhorizon/processing/trajectory.hpp"

namespace starhorizon::output {

/// The inertial axes of a message (REF_FRAME): EME2000 (the mean equator and equinox of J2000.0)
/// or ICRF (the GCRS axes at the central body).
enum class NdmFrame { eme2000, icrf };
/// "EME2000", "ICRF".
const char* to_string(NdmFrame frame);

/// The axes of an OPM's covariance (COV_REF_FRAME): the state's REF_FRAME, or the state's RTN.
enum class CovarianceAxes { ref_frame, rtn };

/// v_frame = ndm_frame_from_brcs(frame, year) * v_brcs: the BRCS of a Besselian year to EME2000,
///     v_eme2000 = eme2000_from_gcrs * brcs_from_gcrs(year)' * v_brcs,
/// or to ICRF, v_icrf = brcs_from_gcrs(year)' * v_brcs (astro/frames.hpp). A constant rotation:
/// velocities rotate as positions.
Eigen::Matrix3d ndm_frame_from_brcs(NdmFrame frame, double brcs_year);

/// A state covariance in other axes fixed to the first: C_to = R6 C_from R6', R6 = diag(R, R),
/// R = to_from_from (km^2, km^2/s, km^2/s^2, position then velocity).
astro::Matrix6 rotated_covariance(const Eigen::Matrix3d& to_from_from, const astro::Matrix6& covariance);

/// A state covariance in the state's RTN axes (CCSDS's radial, transverse, normal): rows
/// R = unit(r), N = unit(r x v), T = N x R (processing::rsw_from_brcs, in any inertial axes),
/// C_rtn = R6 C R6'. Notes: the inertial velocity's covariance on those axes at the epoch (the
/// convention of CCSDS conjunction messages), not the covariance of the velocity relative to the
/// rotating RTN frame. @param[in] state  in the axes of `covariance` (km, km/s)
astro::Matrix6 rtn_covariance(const astro::StateVector& state, const astro::Matrix6& covariance);

/// How an epoch is rounded to the microsecond.
enum class EpochRounding { nearest, down, up };

/// "YYYY-MM-DDThh:mm:ss.ffffff" (UTC, to the microsecond; a leap second is second 60) of a TT
/// instant: a message's EPOCH. An OEM segment's first epoch is rounded down and its last up (to
/// a whole microsecond at least half a microsecond away), so that the segment read back covers
/// the instants it was sampled over (the marks at its ends).
std::string ndm_epoch(double tt_s, EpochRounding rounding = EpochRounding::nearest);

/// "YYYY-MM-DDThh:mm:ss" (UTC) of a system clock time: a message's CREATION_DATE.
std::string ndm_creation_date(std::time_t when);

/// What a message says about the object and its frame (the OPM's metadata, an OEM segment's).
struct NdmObject {
    std::string object_name = "CSM";
    std::string object_id = "UNKNOWN";  ///< no international designator: a deck does not name one
    std::string center_name = "EARTH";  ///< EARTH or MOON: the vector's central body
    std::string ref_frame = "EME2000";
};

/// An Orbit Parameter Message: one state with (optionally) its covariance.
struct OpmMessage {
    std::string creation_date;  ///< CREATION_DATE (ndm_creation_date)
    std::string originator = "STARHORIZON";
    std::vector<std::string> comments;  ///< the header's COMMENT lines
    NdmObject object;
    double epoch_tt_s = 0.0;                         ///< TT seconds since J2000.0
    Eigen::Vector3d r_km = Eigen::Vector3d::Zero();  ///< relative to CENTER_NAME, REF_FRAME axes
    Eigen::Vector3d v_km_s = Eigen::Vector3d::Zero();
    std::optional<astro::Matrix6> covariance;  ///< symmetric; km^2, km^2/s, km^2/s^2
    std::string covariance_frame;              ///< COV_REF_FRAME: REF_FRAME's name or "RTN"
};

/// One sample of an OEM segment.
struct OemSample {
    double tt_s = 0.0;
    Eigen::Vector3d r_km = Eigen::Vector3d::Zero();    ///< relative to CENTER_NAME, REF_FRAME axes
    Eigen::Vector3d v_km_s = Eigen::Vector3d::Zero();  ///< km/s
};

/// One segment of an OEM: metadata, then states at increasing times.
struct OemSegment {
    NdmObject object;
    std::vector<std::string> comments;  ///< COMMENT lines at the start of the segment's data
    std::vector<OemSample> samples;     ///< strictly increasing times, at least one
    /// INTERPOLATION = HERMITE with this INTERPOLATION_DEGREE (the writer lowers it to the samples
    /// less one, and leaves interpolation out for a single sample).
    int interpolation_degree = 7;
};

/// An Orbit Ephemeris Message: one or more segments.
struct OemMessage {
    std::string creation_date;
    std::string originator = "STARHORIZON";
    std::vector<std::string> comments;
    std::vector<OemSegment> segments;  ///< at least one
};

/// The OPM as KVN text (CCSDS_OPM_VERS = 3.0, TIME_SYSTEM = UTC): header, metadata, state vector
/// and covariance (the lower triangle, CX_X to CZ_DOT_Z_DOT), units in brackets.
/// @throws Error(invalid_argument) for a value that is not finite, a name that is empty or holds
///     a character KVN cannot carry, or a comment with a line break.
void write_opm(std::ostream& out, const OpmMessage& message);
std::string format_opm(const OpmMessage& message);

/// The OEM as KVN text (CCSDS_OEM_VERS = 3.0): each segment's META_START ... META_STOP block
/// (START_TIME = USEABLE_START_TIME = its first sample, STOP_TIME = USEABLE_STOP_TIME = its last),
/// then one line a sample: epoch, X, Y, Z (km), X_DOT, Y_DOT, Z_DOT (km/s).
/// @throws Error(invalid_argument) as write_opm, and for no segment, a segment without samples or
///     with times that do not increase.
void write_oem(std::ostream& out, const OemMessage& message);
std::string format_oem(const OemMessage& message);

/// How the messages of a processed deck are made.
struct NdmSettings {
    NdmFrame frame = NdmFrame::eme2000;
    CovarianceAxes covariance = CovarianceAxes::ref_frame;  ///< the OPM's
    std::string creation_date;                              ///< CREATION_DATE of every message
    int interpolation_degree = 7;                           ///< the OEM's
};

/// A solution that solved for the vector: where it is, and its OPM file.
struct OpmFile {
    std::size_t batch_index = 0;
    processing::Method method = processing::Method::trunnion;
    std::string path;
};

/// The OPM files of a deck's solutions of the vector (each batch whose SOLVE names VECTOR, each of
/// its methods), known before it is processed: `path` itself for one, and for several `path`
/// with ".BATCH.mN" put before its extension (nav.opm: nav.TLCNAV1.m1.opm, nav.TLCNAV2.m1.opm;
/// characters of a batch name other than letters, digits, '-', '_' and '+' become '_'). Empty
/// when the deck solves for no vector.
std::vector<OpmFile> opm_files(const deck::Deck& deck, const std::string& path);

/// Why a file's solution (opm_files) did not solve ("batch TLCNAV2, method 1 did not solve for
/// the vector": its batch not processed, or its estimate stopped), or "" when every one solved.
std::string unsolved_vector(const deck::Deck& deck, const processing::ProcessResult& result,
                            const std::vector<OpmFile>& files);

/// The OPM of each file's solution (opm_of_solution), in the files' order.
/// @throws Error(invalid_argument) when one did not solve (unsolved_vector).
std::vector<OpmMessage> solution_opms(const deck::Deck& deck, const processing::ProcessResult& result,
                                      const std::vector<OpmFile>& files, const NdmSettings& settings);

/// The OPM of one solution that solved for the vector: its final vector at the VECTOR epoch,
/// relative to its central body, in settings.frame, and its 6 x 6 covariance (the vector's block
/// of the solution's covariance: h and bT marginalised out) in settings.frame or RTN; COMMENT
/// lines name the deck, the batch, the method and the solution's h, bT and status.
/// @throws Error(invalid_argument) for a solution that did not solve, or does not solve the vector.
OpmMessage opm_of_solution(const deck::Deck& deck, const processing::BatchRun& run,
                           const processing::Solution& solution, const NdmSettings& settings);

/// The OEM of sampled trajectories, a segment each, in settings.frame; each segment's COMMENT
/// lines name the deck, the batch and what was predicted (`what`: the header's comment).
/// @throws Error(invalid_argument) for no trajectory.
OemMessage trajectory_oem(const deck::Deck& deck, const processing::ProcessResult& result,
                          const std::vector<processing::SampledTrajectory>& trajectories,
                          const NdmSettings& settings, const std::string& what);

}  // namespace starhorizon::output
