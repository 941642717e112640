#pragma once
/// @file process.hpp
/// The processor (docs/model.md §2): deck -> batches -> CSM ephemeris -> each mark's body-fixed geometry
/// -> the estimator for each requested method -> results the report and JSON writers read.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "starhorizon/astro/ephemeris.hpp"
#include "starhorizon/astro/predictor.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/onboard.hpp"
#include "starhorizon/processing/quality.hpp"

namespace starhorizon {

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

/// A batch's ONBOARD card done (docs/model.md §10): the CMC's P23 incorporation replayed over
/// the batch's marks from the batch's a priori vector, once with the altitude the CMC had loaded
/// and once with the ground solution's h; both take the ground's bT as the CMC's TRUNBIAS (its
/// R57 calibration), theta = Tr - bT, so they differ in the horizon altitude only.
struct OnboardComparison {
    int card = 0;                         ///< the ONBOARD card
    astro::CsmVector start;               ///< the onboard vector before the marks (the batch's a priori)
    std::optional<OnboardReplay> loaded;  ///< with the loaded altitude
    std::optional<OnboardReplay> ground;  ///< with the ground solution's h (none without one)
    double ground_h_km = 0.0, ground_bias_mrad = 0.0;
    int ground_method = 0;                        ///< the solution whose h and bT were taken (0: none)
    std::optional<VectorSolution> ground_vector;  ///< that solution's vector, when it solved for one
    std::optional<std::string> error;             ///< the replay could not be made
    /// Why a replay is not to be trusted (OnboardReplay::suspect, the loaded one's first), or
    /// nothing: it makes the batch SUSPECT (exit status 5).
    [[nodiscard]] std::optional<std::string> suspect() const;
};

/// Everything computed for one batch.
struct BatchRun {
    std::size_t batch_index = 0;                   ///< into Deck::batches
    double brcs_year = 0.0;                        ///< the Besselian year of the BRCS used
    geometry::Ellipsoid reference{1.0, 1.0, 1.0};  ///< a0, b0, c0 of the horizon body
    std::vector<MarkGeometry> marks;
    std::vector<EstimateResult> solutions;     ///< one a requested method, method 1 first
    std::vector<Verdict> verdicts;             ///< the verdict on each solution, same order
    std::optional<OnboardComparison> onboard;  ///< with an ONBOARD card
    std::optional<std::string> error;          ///< the batch could not be processed
    /// Processed, and every estimate solved (suspect or not).
    [[nodiscard]] bool ok() const;
    /// Some solution is suspect (quality.hpp), or the ONBOARD replay is (OnboardComparison).
    [[nodiscard]] bool suspect() const;
};

struct ProcessResult {
    std::string ephemeris_description;  ///< the SPK file used, for the report
    std::vector<BatchRun> batches;
    /// Every batch processed and every estimate solved.
    [[nodiscard]] bool ok() const;
    /// Some solution is suspect: solved, but a careful analyst would not take it as it is.
    [[nodiscard]] bool suspect() const;
};

/// What the processor reads besides the deck.
struct ProcessOptions {
    /// The solar-system ephemeris; null: the deck's EPHEMERIS file, else the bundled excerpt.
    std::shared_ptr<const astro::SolarSystemEphemeris> ephemeris;
    astro::PredictorSettings predictor;
};

/// The BRCS year of a deck: its BRCS card, else the Besselian year nearest its first mark.
double deck_brcs_year(const deck::Deck& deck);

/// The CSM vector of a deck in library units (km, km/s; e.r. and e.r./hour converted with the
/// deck's ERADIUS).
astro::CsmVector deck_vector(const deck::Deck& deck);

/// The reference ellipsoid of a batch.
geometry::Ellipsoid batch_reference(const deck::Batch& batch);

/// The solar-system ephemeris for a deck: options.ephemeris, else its EPHEMERIS file, else the
/// bundled excerpt.
std::shared_ptr<const astro::SolarSystemEphemeris> deck_ephemeris(const deck::Deck& deck,
                                                                  const ProcessOptions& options);

/// What the predictor reads for a deck: its ephemeris, its BRCS (deck_brcs_year) and UT1 - UTC.
astro::PredictorEnvironment deck_environment(const deck::Deck& deck, const ProcessOptions& options);

/// The methods a batch runs, method 1 first.
std::vector<Method> batch_methods(const deck::Batch& batch);

/// The estimator settings of a batch for one method (iterations, SC, EDIT).
EstimatorSettings batch_estimator_settings(const deck::Batch& batch, Method method);

/// The a priori of an APRIORI card (not PREVIOUS), or of a solution (for APRIORI PREVIOUS).
Apriori apriori_from_card(const deck::AprioriCard& card);
Apriori apriori_from_solution(const Solution& solution);

/// A batch's final solution by one method: what the next batch's APRIORI PREVIOUS reads.
struct MethodSolution {
    Method method = Method::trunnion;
    Solution solution;
    /// With the vector solved for: the vector and its covariance, which APRIORI PREVIOUS carries.
    std::optional<VectorSolution> vector;
};

/// A batch's a priori: its APRIORI card, or for APRIORI PREVIOUS the previous batch's final
/// solution of the method the card names (the last method run when it names none).
/// @param[in] previous  the previous batch's final solutions, in the order its methods ran
/// @throws Error(bad_input) for APRIORI PREVIOUS without such a solution.
Apriori batch_apriori(const deck::Batch& batch, const std::vector<MethodSolution>& previous);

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
                           const astro::CsmEphemeris& csm);

/// A deck's mark as a MarkSighting (its star resolved in `catalog`).
/// @throws Error(bad_input) naming the card for a star the catalog does not hold.
MarkSighting deck_sighting(const deck::Mark& mark, const astro::StarCatalog& catalog);

/// The deck's REFSMMAT and shaft offset.
SextantMount deck_mount(const deck::Deck& deck);

/// mark_geometry of a deck's mark: deck_sighting, deck_mount and the batch's body.
MarkGeometry mark_geometry(const deck::Deck& deck, const deck::Batch& batch, const deck::Mark& mark,
                           const astro::CsmEphemeris& csm, const astro::StarCatalog& catalog);

/// The CSM ephemeris over a batch's marks (from the deck's vector) and each mark's geometry
/// along it, in the batch's order.
/// @throws Error as mark_geometry and the predictor (e.g. a time outside the ephemeris).
std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog);
/// The same along the trajectory of another vector (APRIORI PREVIOUS after a vector solution).
std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::CsmVector& vector,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog);

/// The span a batch's trajectory covers: its marks and the vector's epoch.
deck::TimeSpan batch_arc_span(const deck::Batch& batch, double epoch_tt_s);

/// The vector a batch starts from and its covariance: the deck's VECTOR and VECSIGMA/VECCOV, or
/// for APRIORI PREVIOUS the vector the previous batch solved for (when it did).
struct BatchVector {
    astro::CsmVector vector;
    std::optional<Eigen::Matrix<double, 6, 6>> covariance;
    bool from_previous = false;  ///< the previous batch's solution
    /// From the previous batch: its joint covariance of (h, bT, X0) (VectorSolution).
    std::optional<Eigen::Matrix<double, 8, 8>> joint_covariance;
};
BatchVector batch_vector(const deck::Deck& deck, const deck::Batch& batch,
                         const std::vector<MethodSolution>& previous);

/// A mark's sighting seen from another CSM trajectory: the same star, horizon and theta(t),
/// the vehicle where `csm` has it relative to `body` at the mark's time (body-fixed):
///     r_bf = theta * r_brcs, v_bf = theta * v_brcs.
geometry::Sighting sighting_along(const MarkGeometry& mark, const astro::CsmEphemeris& csm, astro::Body body);

/// The ONBOARD replays of a processed batch (OnboardComparison), from the vector it started from.
OnboardComparison onboard_comparison(const deck::Batch& batch, const BatchRun& run,
                                     const astro::CsmVector& start, const astro::PredictorEnvironment& env,
                                     const astro::PredictorSettings& predictor);

/// Processes every batch of a deck. A batch that cannot be processed (e.g. a singular normal
/// matrix, a time outside the ephemeris) is reported in its BatchRun and the others go on.
/// @param[in] catalog  the catalog with the deck's user stars (deck::catalog_with_user_stars)
ProcessResult process_deck(const deck::Deck& deck, const astro::StarCatalog& catalog,
                           const ProcessOptions& options = {});

}  // namespace starhorizon
