#include "starhorizon/analysis/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/geometry/observation.hpp"
#include "starhorizon/geometry/optics.hpp"
#include "util/normal_random.hpp"

namespace starhorizon::analysis {

using processing::MarkGeometry;

namespace {

// ---------------------------------------------------------------------------------------------
// Simulating.

// NB <- BRCS rotation that puts the sextant's landmark line on L and its star line on S.
Eigen::Matrix3d nb_from_brcs_for(const Eigen::Vector3d& landmark_brcs, const Eigen::Vector3d& star_brcs,
                                 const Eigen::Vector3d& landmark_nb, const Eigen::Vector3d& star_nb) {
    const auto triad = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        Eigen::Matrix3d m;
        m.col(0) = a.normalized();
        m.col(1) = a.cross(b).normalized();
        m.col(2) = m.col(0).cross(m.col(1));
        return m;
    };
    return triad(landmark_nb, star_nb) * triad(landmark_brcs, star_brcs).transpose();
}

struct OpticsSolution {
    double shaft_rad = 0.0;
    geometry::GimbalAngles gimbals;
};

// The attitude for a mark: the scenario's shaft angle, or the one (by 1 deg) keeping |MG| least.
OpticsSolution attitude(const Eigen::Vector3d& landmark_brcs, const Eigen::Vector3d& star_brcs,
                        double trunnion_rad, const Eigen::Matrix3d& refsmmat, double eps,
                        const std::optional<double>& shaft_deg) {
    OpticsSolution best;
    double best_mg = 1e9;
    const Eigen::Vector3d l_nb = geometry::landmark_los_nb(eps);
    for (int k = 0; k < 360; ++k) {
        const double sa = shaft_deg ? *shaft_deg * constants::deg_to_rad : k * constants::deg_to_rad;
        const Eigen::Vector3d s_nb = geometry::star_los_nb({sa, trunnion_rad}, eps);
        const Eigen::Matrix3d nb_from_sm =
            nb_from_brcs_for(landmark_brcs, star_brcs, l_nb, s_nb) * refsmmat.transpose();
        try {
            const geometry::GimbalAngles g = geometry::gimbal_angles(nb_from_sm);
            if (std::fabs(g.middle_rad) < best_mg) {
                best_mg = std::fabs(g.middle_rad);
                best = {geometry::detail::wrap_two_pi(sa), g};
            }
        } catch (const Error&) {
            // gimbal lock at this roll
        }
        if (shaft_deg) break;
    }
    if (best_mg > 10.0) {
        throw Error(ErrorCode::gimbal_lock, "no attitude avoids gimbal lock");
    }
    return best;
}

// A reading as an OBS card prints it: degrees rounded to `decimals` places (trunnion 9, shaft and
// gimbals 6: 2e-11 and 2e-8 rad), so that the card fits in 80 columns and reads back exactly.
double card_degrees(double rad, int decimals) {
    const double scale = std::pow(10.0, decimals);
    return std::round(rad * constants::rad_to_deg * scale) / scale * constants::deg_to_rad;
}

std::string describe(const deck::ScenarioBatch& b, const deck::PlannedSighting& s, std::size_t k) {
    std::ostringstream os;
    os << "batch " << b.batch.name << ", sighting " << k + 1 << " (star " << s.star << ", "
       << geometry::to_string(s.horizon) << ")";
    return os.str();
}

}  // namespace

Simulation simulate(const deck::Scenario& scenario, std::uint64_t seed,
                    const astro::StarCatalog& base_catalog, const processing::ProcessOptions& options) {
    Simulation sim;
    sim.deck = scenario.deck;
    deck::Deck& d = sim.deck;
    const astro::StarCatalog catalog = deck::catalog_with_user_stars(base_catalog, d);
    detail::StandardNormal unit_normal(seed);

    // The BRCS: the scenario's year, else the one nearest the first planned sighting.
    if (!d.brcs_year) {
        deck::TimeSpan planned;
        for (const auto& b : scenario.batches)
            for (const auto& s : b.sightings) planned.add(deck::tt_of_clock(d, s.clock_s));
        d.brcs_year = astro::nearest_besselian_year(planned.empty() ? 1e300 : planned.first_tt_s);
    }
    const astro::PredictorEnvironment env = processing::deck_environment(d, options);
    // The marks are made along the true vector: the deck's, or it plus the scenario's offset; with
    // a trajectory file, along the file (corrected by the offset along its Phi), from its state at
    // the vector's epoch, else at each batch's first sighting.
    const auto true_vector_at = [&](double first_sighting_tt_s) {
        astro::CsmVector v =
            env.trajectory
                ? astro::file_vector(*env.trajectory,
                                     d.vector.given ? d.vector.epoch.tt_s : first_sighting_tt_s, env)
                : processing::deck_vector(d);
        if (scenario.true_vector_offset) {
            v.brcs.r_km += scenario.true_vector_offset->head<3>();
            v.brcs.v_km_s += scenario.true_vector_offset->tail<3>();
            sim.true_vector = v;
        }
        return v;
    };
    std::size_t auto_next = 0;

    for (const deck::ScenarioBatch& sb : scenario.batches) {
        deck::Batch batch = sb.batch;
        SimulatedBatch truth{batch.name, sb.true_h_km, sb.true_bias_mrad, sb.noise_mrad, {}};
        deck::TimeSpan span;
        for (const auto& s : sb.sightings) span.add(deck::tt_of_clock(d, s.clock_s));
        if (span.empty())
            span.first_tt_s = 1e300, span.last_tt_s = -1e300;  // as the predictor takes no sightings
        const astro::CsmVector vector = true_vector_at(span.first_tt_s);
        const auto trajectory =
            processing::trajectory_of(vector, span.first_tt_s, span.last_tt_s, env, options.predictor);
        const astro::CsmTrajectory& csm = *trajectory;
        const geometry::Ellipsoid reference = processing::batch_reference(batch);
        const bool optics = batch.methods != deck::MethodSelection::trunnion;

        for (std::size_t k = 0; k < sb.sightings.size(); ++k) {
            const deck::PlannedSighting& plan = sb.sightings[k];
            deck::Mark mark;
            mark.time = {plan.clock_s, d.times, deck::tt_of_clock(d, plan.clock_s)};
            mark.horizon = plan.horizon;
            mark.weight = plan.weight;

            // The true model at (h, bT); AUTO tries the catalog's stars in turn.
            geometry::ComputedObservation obs;
            MarkGeometry g;
            const std::size_t tries = plan.star == "AUTO" ? catalog.stars().size() : 1;
            std::string last_error;
            bool found = false;
            for (std::size_t t = 0; t < tries && !found; ++t) {
                mark.star = plan.star == "AUTO"
                                ? catalog.stars()[(auto_next + t) % catalog.stars().size()].name
                                : plan.star;
                try {
                    g = processing::mark_geometry(d, batch, mark, csm, catalog);
                    obs = geometry::computed_observation_method1(reference, sb.true_h_km,
                                                                 sb.true_bias_mrad * 1e-3, g.input.sighting);
                    const double ta_deg = (obs.m_rad - sb.true_bias_mrad * 1e-3) * constants::rad_to_deg;
                    if (plan.star == "AUTO" &&
                        (ta_deg < sb.auto_min_trunnion_deg || ta_deg > sb.auto_max_trunnion_deg)) {
                        last_error = "no catalog star with a trunnion angle in the AUTO window";
                        continue;
                    }
                    if (!(ta_deg > 0.0 && ta_deg < 90.0)) {
                        last_error =
                            "trunnion angle " + std::to_string(ta_deg) + " deg is outside [0, 90) deg";
                        continue;
                    }
                    found = true;
                    if (plan.star == "AUTO") auto_next = (auto_next + t + 1) % catalog.stars().size();
                } catch (const Error& e) {
                    last_error = e.what();
                }
            }
            if (!found) {
                throw Error(ErrorCode::bad_input,
                            scenario.source + ": " + describe(sb, plan, k) + ": " + last_error);
            }
            if (plan.star == "AUTO") {
                const astro::Star* s = catalog.find(mark.star);
                mark.star = s->code.empty() ? s->name : s->code;
            }
            double noise = 0.0;
            const SimulatedReading reading = simulated_reading(
                reference, sb.true_h_km, sb.true_bias_mrad, g.input.sighting,
                [&] { return noise = sb.noise_mrad * 1e-3 * unit_normal(); }, sb.machine_marks);
            obs = reading.truth;
            // An OBS card carries the reading in degrees to 9 places; a MARK card its CDU count.
            mark.trunnion_rad =
                sb.machine_marks ? reading.trunnion_rad : card_degrees(reading.trunnion_rad, 9);
            if (optics) {
                // The sextant on the apparent horizon and the apparent star.
                const Eigen::Matrix3d theta = csm.body_fixed_from_brcs(batch.body, mark.time.tt_s);
                const Eigen::Vector3d landmark_brcs = theta.transpose() * obs.u_apparent_los;
                const double ta =
                    std::atan2(landmark_brcs.cross(g.u_star_brcs).norm(), landmark_brcs.dot(g.u_star_brcs));
                const OpticsSolution o =
                    attitude(landmark_brcs, g.u_star_brcs, ta, *d.refsmmat, d.shaft_offset_rad, sb.shaft_deg);
                mark.optics = deck::OpticsReadout{
                    card_degrees(o.shaft_rad, 6),
                    {card_degrees(o.gimbals.inner_rad, 6), card_degrees(o.gimbals.middle_rad, 6),
                     card_degrees(o.gimbals.outer_rad, 6)}};
            }
            if (sb.machine_marks) {
                deck::MarkCounts counts;
                counts.trunnion = reading.trunnion_counts;
                if (mark.optics) {
                    // (counts from the rounded degrees: the rounding is far below a count)
                    counts.shaft = geometry::cdu::angle_counts(mark.optics->shaft_rad);
                    counts.inner = geometry::cdu::angle_counts(mark.optics->gimbals.inner_rad);
                    counts.middle = geometry::cdu::angle_counts(mark.optics->gimbals.middle_rad);
                    counts.outer = geometry::cdu::angle_counts(mark.optics->gimbals.outer_rad);
                    mark.optics = deck::OpticsReadout{
                        geometry::cdu::shaft_rad(*counts.shaft),
                        {geometry::cdu::gimbal_rad(*counts.inner), geometry::cdu::gimbal_rad(*counts.middle),
                         geometry::cdu::gimbal_rad(*counts.outer)}};
                }
                mark.counts = counts;
            }
            truth.marks.push_back({0, mark.time.tt_s, mark.star, mark.horizon, obs.m_rad, noise,
                                   mark.trunnion_rad, g.csm_brcs.r_km.norm()});
            batch.marks.push_back(mark);
        }
        // Marks in time order, as the reader sorts them.
        std::vector<std::size_t> order(batch.marks.size());
        for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return batch.marks[a].time.tt_s < batch.marks[b].time.tt_s;
        });
        deck::Batch sorted = batch;
        SimulatedBatch sorted_truth = truth;
        for (std::size_t k = 0; k < order.size(); ++k) {
            sorted.marks[k] = batch.marks[order[k]];
            sorted_truth.marks[k] = truth.marks[order[k]];
        }
        d.batches.push_back(std::move(sorted));
        sim.truth.push_back(std::move(sorted_truth));
    }
    return sim;
}

std::string write_simulated_deck(Simulation& sim) {
    deck::WrittenDeck written = deck::write_deck_cards(sim.deck);
    for (std::size_t b = 0; b < sim.truth.size(); ++b) {
        for (std::size_t k = 0; k < sim.truth[b].marks.size(); ++k)
            sim.truth[b].marks[k].card = written.mark_cards.at(b).at(k);
    }
    return std::move(written.text);
}

}  // namespace starhorizon::analysis
