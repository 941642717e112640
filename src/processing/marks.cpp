// Each mark's geometry at its time (marks.hpp).

#include "starhorizon/processing/marks.hpp"

#include <algorithm>

#include "starhorizon/astro/frames.hpp"
#include "starhorizon/astro/trajectory_file.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/aberration.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/geometry/optics.hpp"

namespace starhorizon::processing {

MarkSighting deck_sighting(const deck::Mark& mark, const astro::StarCatalog& catalog) {
    const astro::Star* star = catalog.find(mark.star);
    if (star == nullptr) {
        throw Error(ErrorCode::bad_input,
                    "card " + std::to_string(mark.card) + ": unknown star '" + mark.star + "'");
    }
    MarkSighting s;
    s.card = mark.card;
    s.tt_s = mark.time.tt_s;
    s.star = *star;
    s.horizon = mark.horizon;
    s.trunnion_rad = mark.trunnion_rad;
    s.weight_k = mark.weight;
    if (mark.optics) s.optics = MarkSighting::Optics{mark.optics->shaft_rad, mark.optics->gimbals};
    return s;
}

SextantMount deck_mount(const deck::Deck& deck) {
    return {deck.refsmmat, deck.shaft_offset_rad};
}

MarkGeometry mark_geometry(const deck::Deck& deck, const deck::Batch& batch, const deck::Mark& mark,
                           const astro::CsmTrajectory& csm, const astro::StarCatalog& catalog) {
    return mark_geometry(deck_sighting(mark, catalog), batch.body, deck_mount(deck), csm);
}

MarkGeometry mark_geometry(const MarkSighting& sighting, astro::Body body, const SextantMount& mount,
                           const astro::CsmTrajectory& csm) {
    const astro::PredictorEnvironment& env = csm.environment();
    const Eigen::Matrix3d& brcs_from_gcrs = env.brcs_from_gcrs;
    const double t = sighting.tt_s;
    const astro::Star& star = sighting.star;
    MarkGeometry g;
    g.card = sighting.card;
    g.tt_s = t;
    g.star_code = star.code;
    g.star_name = star.name;
    g.horizon = sighting.horizon;
    g.csm_brcs = csm.state_brcs(body, t);

    // The star at the date for an observer at the CSM (parallax), aberrated by the CSM's velocity
    // relative to the barycentre, Vsp + V (69-FM-326 eq. 19).
    const astro::StateVector body_bary =
        env.ephemeris->state(astro::solar_body(body), astro::SolarBody::solar_system_barycenter, t);
    const Eigen::Vector3d observer_bary_km = body_bary.r_km + brcs_from_gcrs.transpose() * g.csm_brcs.r_km;
    const Eigen::Vector3d um_brcs =
        brcs_from_gcrs * astro::star_direction_gcrs(star, t, observer_bary_km, brcs_from_gcrs);
    g.u_star_catalog_brcs = um_brcs;
    g.v_body_barycentric_brcs_km_s = brcs_from_gcrs * body_bary.v_km_s;
    g.u_star_brcs =
        geometry::apparent_star_direction(um_brcs, g.v_body_barycentric_brcs_km_s, g.csm_brcs.v_km_s);

    const Eigen::Matrix3d theta = csm.body_fixed_from_brcs(body, t);
    g.body_fixed_from_brcs = theta;
    g.input.sighting.r_vehicle_km = theta * g.csm_brcs.r_km;
    g.input.sighting.v_vehicle_km_s = theta * g.csm_brcs.v_km_s;
    g.input.sighting.u_star = theta * g.u_star_brcs;
    g.input.sighting.horizon = sighting.horizon;
    g.input.measured_rad = sighting.trunnion_rad;
    g.input.weight_k = sighting.weight_k;

    // Sextant lines of sight: v_brcs = refsmmat' * nb_from_sm' * v_nb (docs/model.md §5).
    if (sighting.optics && mount.refsmmat) {
        const Eigen::Matrix3d brcs_from_nb =
            mount.refsmmat->transpose() * geometry::nb_from_sm(sighting.optics->gimbals).transpose();
        const double eps = mount.shaft_offset_rad;
        g.star_los_brcs =
            brcs_from_nb * geometry::star_los_nb({sighting.optics->shaft_rad, sighting.trunnion_rad}, eps);
        g.landmark_los_brcs = brcs_from_nb * geometry::landmark_los_nb(eps);
        // The landmark line is an apparent direction (the CSM moves): method 2's plane takes the
        // geometric one, unit(U' - V/c) to first order (a (v/c)^2 ~ 1e-10 rad approximation).
        g.input.u_landmark =
            theta * (*g.landmark_los_brcs - g.csm_brcs.v_km_s / constants::speed_of_light_km_s).normalized();
        // SFOV and NROT, the sextant's diagnostics: they depend on the geometry, not on the state.
        const Eigen::Vector3d un =
            theta * brcs_from_nb * geometry::measurement_plane_normal_nb(sighting.optics->shaft_rad, eps);
        g.sfov_deg = geometry::star_fov_error_rad(g.input.sighting.u_star, un) * constants::rad_to_deg;
        try {
            g.nrot_deg = geometry::normal_rotation_error_rad(g.input.sighting.u_star,
                                                             g.input.sighting.r_vehicle_km, un) *
                         constants::rad_to_deg;
        } catch (const Error&) {
            g.nrot_deg.reset();  // star along the radius: no vertical plane
        }
    }
    return g;
}

std::unique_ptr<const astro::CsmTrajectory> trajectory_of(const astro::CsmVector& vector, double start_tt_s,
                                                          double end_tt_s,
                                                          const astro::PredictorEnvironment& env,
                                                          const astro::PredictorSettings& settings) {
    if (!env.trajectory)
        return std::make_unique<const astro::CsmEphemeris>(vector, start_tt_s, end_tt_s, env, settings);
    const double start = std::min(start_tt_s, vector.epoch_tt_s), end = std::max(end_tt_s, vector.epoch_tt_s);
    const astro::CsmVector reference = astro::file_vector(*env.trajectory, vector.epoch_tt_s, env);
    const bool same = reference.central_body == vector.central_body &&
                      reference.brcs.r_km == vector.brcs.r_km && reference.brcs.v_km_s == vector.brcs.v_km_s;
    if (same && !settings.state_transition) {
        return std::make_unique<const astro::FileTrajectory>(env.trajectory, start, end, env);
    }
    auto file_reference = std::make_shared<const astro::FileReference>(env.trajectory, vector.epoch_tt_s,
                                                                       start, end, env, settings);
    return std::make_unique<const astro::CorrectedTrajectory>(std::move(file_reference), vector);
}

deck::TimeSpan batch_arc_span(const deck::Batch& batch, double epoch_tt_s) {
    deck::TimeSpan span = deck::batch_span(batch);
    if (span.empty()) span.add(epoch_tt_s);
    if (batch.vector_at) span.add(batch.vector_at->tt_s);
    return span;
}

std::vector<MarkGeometry> batch_geometry(const deck::Deck& deck, const deck::Batch& batch,
                                         const astro::CsmVector& vector,
                                         const astro::PredictorEnvironment& env,
                                         const astro::PredictorSettings& predictor,
                                         const astro::StarCatalog& catalog) {
    const deck::TimeSpan span = batch_arc_span(batch, vector.epoch_tt_s);
    const auto csm = trajectory_of(vector, span.first_tt_s, span.last_tt_s, env, predictor);
    std::vector<MarkGeometry> marks;
    marks.reserve(batch.marks.size());
    for (const auto& mark : batch.marks) marks.push_back(mark_geometry(deck, batch, mark, *csm, catalog));
    return marks;
}

geometry::Sighting sighting_along(const MarkGeometry& mark, const astro::CsmTrajectory& csm,
                                  astro::Body body) {
    geometry::Sighting sighting = mark.input.sighting;
    const astro::StateVector s = csm.state_brcs(body, mark.tt_s);
    sighting.r_vehicle_km = mark.body_fixed_from_brcs * s.r_km;
    sighting.v_vehicle_km_s = mark.body_fixed_from_brcs * s.v_km_s;
    return sighting;
}

}  // namespace starhorizon::processing
