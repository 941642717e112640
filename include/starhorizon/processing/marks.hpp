#pragma once
/// @file marks.hpp
/// Each mark's geometry at its time (docs/model.md §5): the CSM relative to the horizon body from
/// the predicted ephemeris, the star's apparent direction, the sextant's lines of sight, and all
/// of it in body-fixed axes, as the measurement models read it.
/// @see share/doc/starhorizon/model.md §5

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/estimation/star_horizon_model.hpp"
#include "starhorizon/geometry/horizon.hpp"
#include "starhorizon/geometry/optics.hpp"

namespace starhorizon::processing {

using estimation::MarkInput;

/// One mark's geometry, assembled from the deck, the catalog and the ephemerides.
struct MarkGeometry {
    int card = 0;           ///< the OBS/MARK card
    double tt_s = 0.0;      ///< TT seconds since J2000.0
    std::string star_code;  ///< DSKY octal code ("45"), "" for a user star
    std::string star_name;
    geometry::Horizon horizon = geometry::Horizon::near;
    astro::StateVector csm_brcs;  ///< CSM relative to the horizon body, BRCS (km, km/s)
    Eigen::Vector3d u_star_brcs = Eigen::Vector3d::Zero();  ///< apparent star, BRCS (unit)
    /// The star at the date seen from the CSM (parallax) before aberration, BRCS (unit), and the
    /// body's barycentric velocity Vsp (BRCS, km/s): what the aberration of another trajectory's
    /// velocity needs (u_star_brcs = unit(u_catalog + (Vsp + V) / c)).
    Eigen::Vector3d u_star_catalog_brcs = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_body_barycentric_brcs_km_s = Eigen::Vector3d::Zero();
    /// Sextant lines of sight in BRCS (unit), when the mark has shaft and gimbal angles and the
    /// deck a REFSMMAT: v_brcs = refsmmat' * nb_from_sm' * v_nb.
    std::optional<Eigen::Vector3d> star_los_brcs, landmark_los_brcs;
    /// With them, the sextant's diagnostics (docs/model.md §8): SFOV, the star's distance from the
    /// measurement plane, and NROT, the plane's rotation about the star from the vertical (NROT
    /// none when the star is along the radius).
    std::optional<double> sfov_deg, nrot_deg;
    MarkInput input;  ///< body-fixed, what the estimator reads
    Eigen::Matrix3d body_fixed_from_brcs = Eigen::Matrix3d::Identity();  ///< theta(t) of the mark
};

/// One sighting in plain terms, as the geometry needs it (no deck): for programs that bring
/// their own sightings, and what the deck's marks become.
struct MarkSighting {
    int card = 0;       ///< the card it came from, for the report (0: none)
    double tt_s = 0.0;  ///< TT seconds since J2000.0
    astro::Star star;   ///< the sighted star (catalog place and space motion)
    geometry::Horizon horizon = geometry::Horizon::near;
    double trunnion_rad = 0.0;  ///< measured trunnion angle
    double weight_k = 1.0;      ///< weight scale factor K (0: carried, not used)
    /// The shaft and the IMU gimbal angles at the mark, when read.
    struct Optics {
        double shaft_rad = 0.0;
        geometry::GimbalAngles gimbals;
    };
    std::optional<Optics> optics;
};

/// How the sextant sits: the IMU's REFSMMAT (v_sm = refsmmat * v_brcs), when known, and the
/// shaft axis's offset in the navigation base (docs/model.md §5).
struct SextantMount {
    std::optional<Eigen::Matrix3d> refsmmat;
    double shaft_offset_rad = constants::optics_shaft_offset_note_rad;
};

/// A sighting's geometry at its time: the CSM relative to `body` from the ephemeris; the star's
/// direction at the date with parallax for the CSM's barycentric position, aberrated by the
/// CSM's barycentric velocity (Vsp + V), in BRCS; with optics and a REFSMMAT, the sextant lines
/// of sight, v_brcs = refsmmat' * nb_from_sm' * v_nb; all rotated to body-fixed axes by theta(t).
MarkGeometry mark_geometry(const MarkSighting& sighting, astro::Body body, const SextantMount& mount,
                           const astro::CsmTrajectory& csm);

/// A deck's mark as a MarkSighting (its star resolved in `catalog`).
/// @throws Error(bad_input) naming the card for a star the catalog does not hold.
MarkSighting deck_sighting(const deck::Mark& mark, const astro::StarCatalog& catalog);

/// The deck's REFSMMAT and shaft offset.
SextantMount deck_mount(const deck::Deck& deck);

/// mark_geometry of a deck's mark: deck_sighting, deck_mount and the batch's body.
MarkGeometry mark_geometry(const deck::Deck& deck, const deck::Batch& batch, const deck::Mark& mark,
                           const astro::CsmTrajectory& csm, const astro::StarCatalog& catalog);

/// The CSM's trajectory from `vector` over [start_tt_s, end_tt_s] (widened to its epoch): the
/// predictor's (astro::CsmEphemeris); or, with a trajectory file in `env` (TRAJECTORY), the
/// file's: the file itself when `vector` is the file's state at its epoch and no state transition
/// is asked for, else the file corrected along the force model's Phi (astro::CorrectedTrajectory,
/// docs/model.md §6).
/// @throws Error as the predictor, or bad_input (the file's) for an epoch the file does not cover.
std::unique_ptr<const astro::CsmTrajectory> trajectory_of(const astro::CsmVector& vector, double start_tt_s,
                                                          double end_tt_s,
                                                          const astro::PredictorEnvironment& env,
                                                          const astro::PredictorSettings& settings);

/// The CSM trajectory over a batch's marks from `vector` (trajectory_of) and each mark's geometry
/// along it, in the batch's order. @throws Error as mark_geometry and the predictor (e.g. a time outside the
/// ephemeris).
std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::CsmVector& vector,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog);

/// The span a batch's trajectory covers: its marks (the vector's epoch when it has none) and its
/// SOLVE ... VECTOR AT epoch.
deck::TimeSpan batch_arc_span(const deck::Batch& batch, double epoch_tt_s);

/// A mark's sighting seen from another CSM trajectory: the same star, horizon and theta(t),
/// the vehicle where `csm` has it relative to `body` at the mark's time (body-fixed):
///     r_bf = theta * r_brcs, v_bf = theta * v_brcs.
geometry::Sighting sighting_along(const MarkGeometry& mark, const astro::CsmTrajectory& csm,
                                  astro::Body body);

}  // namespace starhorizon::processing
