// The JSON copy of the report (docs/json-schema.md).

#include <cmath>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "json_parts.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/quality.hpp"
#include "starhorizon/version.hpp"
#include "util/json_stream.hpp"

namespace starhorizon::output {

namespace {

using nlohmann::json;
using processing::BatchRun;
using processing::index_bias;
using processing::index_h;
using processing::Iteration;
using processing::MarkGeometry;
using processing::MarkResidual;
using processing::Method;
using processing::OnboardComparison;
using processing::OnboardReplay;
using processing::OnboardUpdate;
using processing::Solution;
using processing::State;
using processing::Verdict;

json optional_value(const std::optional<double>& v) {
    return v ? json(*v) : json(nullptr);
}
json vector3(const Eigen::Vector3d& v) {
    return json::array({v.x(), v.y(), v.z()});
}

json solution_json(const State& s) {
    const Eigen::Matrix2d c = s.horizon_covariance();
    return {{"h_km", s.h_km()},
            {"bias_mrad", s.bias_mrad()},
            {"bias_counts", geometry::cdu::trunnion_counts_from_mrad(s.bias_mrad())},
            {"sigma_h_km", s.sigma_h_km()},
            {"sigma_bias_mrad", s.sigma_bias_mrad()},
            {"sigma_bias_counts", geometry::cdu::trunnion_counts_from_mrad(s.sigma_bias_mrad())},
            {"rho", s.rho()},
            {"covariance", json::array({json::array({c(0, 0), c(0, 1)}), json::array({c(1, 0), c(1, 1)})})}};
}

json iteration_json(const Iteration& it) {
    json j = solution_json(it.state);
    j["iteration"] = it.iteration;
    j["mu_mrad"] = optional_value(it.statistics.mu);
    j["sigma_mrad"] = optional_value(it.statistics.sigma);
    j["S"] = it.statistics.cost;
    j["used"] = it.statistics.used;
    j["correction_h_km"] = it.correction(index_h);
    j["correction_bias_mrad"] = it.correction(index_bias);
    return j;
}

}  // namespace

nlohmann::json observability_json(const processing::ObservabilityCheck& c) {
    using nlohmann::json;
    json shares = json::object();
    for (const processing::ObservabilityCheck::Share& share : c.shares)
        shares[processing::state_parameters()[static_cast<std::size_t>(share.index)].name] = share.share;
    const auto name = [](int i) {
        return i >= 0 ? json(processing::state_parameters()[static_cast<std::size_t>(i)].name)
                      : json(nullptr);
    };
    return {{"tested", c.tested},
            {"mark_shares", shares},
            {"min_share", c.min_share},
            {"weakest", name(c.weakest)},
            {"largest_correlation",
             {{"parameters", {name(c.correlated_a), name(c.correlated_b)}}, {"rho", c.correlation}}},
            {"max_correlation", c.max_correlation},
            {"min_leverage", c.min_leverage},
            {"marks_with_weight", c.marks_with_weight},
            {"marks_used", c.marks_used},
            {"marks_information", c.marks_information},
            {"passed", c.passed()}};
}

namespace {

json checks_json(const BatchRun& run, const Verdict& v) {
    const auto card = [&](int mark) {
        return mark >= 0 ? json(run.marks().at(static_cast<std::size_t>(mark)).card) : json(nullptr);
    };
    const processing::ResidualScaleCheck& rs = v.residual_scale;
    const processing::LeaveOneOutCheck& lo = v.leave_one_out;
    const processing::BoundsCheck& b = v.bounds;
    const processing::FieldOfViewCheck& fv = v.field_of_view;
    return {{"residual_scale",
             {{"tested", rs.tested},
              {"S", rs.cost},
              {"dof", rs.dof},
              {"p", rs.p},
              {"p_lower", rs.p_lower},
              {"passed", rs.passed}}},
            {"leave_one_out",
             {{"tested", lo.tested},
              {"card", card(lo.mark)},
              {"largest_t", lo.largest_t},
              {"limit", lo.limit},
              {"passed", lo.passed}}},
            {"bounds",
             {{"h_range_km", {b.h_min_km, b.h_max_km}},
              {"h_passed", b.h_passed},
              {"max_abs_bias_mrad", b.max_abs_bias_mrad},
              {"bias_passed", b.bias_passed},
              {"max_range_km", b.max_range_km},
              {"farthest_card", card(b.farthest_mark)},
              {"farthest_km", b.farthest_km},
              {"range_passed", b.range_passed}}},
            {"observability", observability_json(v.observability)},
            {"field_of_view",
             {{"tested", fv.tested},
              {"worst_card", card(fv.worst_mark)},
              {"worst_abs_sfov_deg", fv.tested ? json(fv.worst_deg) : json(nullptr)},
              {"outside", fv.outside},
              {"max_abs_sfov_deg", fv.max_abs_sfov_deg},
              {"passed", fv.passed}}}};
}

json card_time_json(const deck::CardTime& t) {
    return {{"time", format_card_time(t)}, {"time_utc", astro::format_utc(t.tt_s)}, {"tt_s", t.tt_s}};
}

// One mark's row of the final table.
json observation_json(const deck::Batch& batch, const BatchRun& run, const Solution& est,
                      const ReportOptions& options, std::size_t k) {
    const Iteration& prefit = est.iterations.front();
    const Iteration& last = est.final_iteration();
    const deck::Mark& mark = batch.marks[k];
    const MarkGeometry& m = run.marks()[k];
    const MarkResidual& o = last.residuals[k];
    const MarkResidual& o0 = prefit.residuals[k];
    json j = card_time_json(mark.time);
    j["card"] = mark.card;
    j["star"] = m.star_code.empty() ? m.star_name : m.star_code;
    j["star_name"] = m.star_name;
    j["horizon"] = geometry::to_string(mark.horizon);
    j["trunnion_deg"] = mark.trunnion_rad * constants::rad_to_deg;
    j["weight_k"] = mark.weight;
    j["prefit_residual_mrad"] = o0.evaluated() ? json(o0.residual) : json(nullptr);
    j["residual_mrad"] = o.evaluated() ? json(o.residual) : json(nullptr);
    j["computed_mrad"] = o.evaluated() ? json(o.computed) : json(nullptr);
    j["dm_dh_mrad_per_km"] = o.evaluated() ? json(o.dm_dh_mrad_per_km) : json(nullptr);
    j["effective_height_km"] = o.evaluated() ? json(processing::effective_height_km(last, o)) : json(nullptr);
    j["weight"] = o.weight;
    j["used"] = o.used;
    j["rejection"] = o.evaluated() ? json(nullptr) : json(o.rejection);
    j["edit"] = o.edited() ? json(o.edit) : json(nullptr);
    j["r_horizon_km"] = o.evaluated() ? vector3(est.horizon_points_km.at(k)) : json(nullptr);
    j["range_km"] = m.csm_brcs.r_km.norm();
    if (est.method == Method::line_of_sight || m.sfov_deg) {
        j["sfov_deg"] = optional_value(m.sfov_deg);
        j["nrot_deg"] = optional_value(m.nrot_deg);
    }
    j["nrot_flag"] = m.nrot_deg && std::fabs(*m.nrot_deg) > options.nrot_flag_deg;
    return j;
}

json deck_json(const deck::Deck& deck) {
    json notes = json::array();
    for (const auto& n : deck.notes) notes.push_back({{"card", n.card}, {"text", n.text}});
    json j{{"source", deck.source},
           {"title", deck.title},
           {"notes", notes},
           {"date_zero", std::to_string(deck.date_zero.year) + "-" + (deck.date_zero.month < 10 ? "0" : "") +
                             std::to_string(deck.date_zero.month) + "-" +
                             (deck.date_zero.day < 10 ? "0" : "") + std::to_string(deck.date_zero.day)},
           {"times", deck.times == deck::TimeBase::get ? "GET" : "GMT"},
           {"earth_radius_km", deck.earth_radius_unit_km},
           {"ut1_utc_s", deck.dut1_s},
           {"shaft_offset_deg", deck.shaft_offset_rad * constants::rad_to_deg}};
    j["liftoff"] = deck.liftoff ? card_time_json(*deck.liftoff) : json(nullptr);
    json v = card_time_json(deck.vector.epoch);
    v["card"] = deck.vector.card;
    v["body"] = astro::to_string(deck.vector.body);
    v["r_er"] = vector3(deck.vector.r_er);
    v["v_er_per_hr"] = vector3(deck.vector.v_er_per_hr);
    v["r_km"] = vector3(deck.vector.r_er * deck.earth_radius_unit_km);
    v["v_km_s"] = vector3(deck.vector.v_er_per_hr * deck.earth_radius_unit_km / 3600.0);
    if (deck.trajectory_path) {
        // The file gives the states: the vector is at most an epoch (docs/json-schema.md).
        for (const char* key : {"r_er", "v_er_per_hr", "r_km", "v_km_s"}) v[key] = nullptr;
        if (!deck.vector.given) v = nullptr;
    }
    j["vector"] = v;
    if (deck.refsmmat) {
        json m = json::array();
        for (int i = 0; i < 3; ++i) m.push_back(vector3(deck.refsmmat->row(i).transpose()));
        j["refsmmat"] = m;
    } else {
        j["refsmmat"] = nullptr;
    }
    return j;
}

// A solution's members but its final table (`observations`, streamed after them).
json solution_summary_json(const deck::Batch& batch, const BatchRun& run, const Solution& est,
                           const Verdict& verdict) {
    json s;
    s["method"] = static_cast<int>(est.method);
    s["status"] = to_string(processing::solution_status(est, verdict));
    s["suspect"] = verdict.suspect;
    s["suspect_reasons"] = verdict.reasons;
    s["checks"] = est.failure ? json(nullptr) : checks_json(run, verdict);
    s["apriori"] = solution_json(est.iterations.front().state);
    json iterations = json::array();
    for (const auto& it : est.iterations) iterations.push_back(iteration_json(it));
    s["iterations"] = iterations;
    s["converged"] = est.converged;
    s["failure"] = est.failure ? json(*est.failure) : json(nullptr);
    // The solved parameters, their values and covariance at the final iterate.
    const Eigen::VectorXd values = est.state().solved_values();
    const Eigen::MatrixXd solved_covariance = est.state().solved_covariance();
    json names = json::array(), state = json::array(), covariance = json::array();
    for (const auto& parameter : est.parameters) names.push_back(parameter.name);
    for (Eigen::Index a = 0; a < values.size(); ++a) {
        state.push_back(values(a));
        json row = json::array();
        for (Eigen::Index b = 0; b < values.size(); ++b) row.push_back(solved_covariance(a, b));
        covariance.push_back(row);
    }
    s["parameters"] = names;
    s["state"] = state;
    s["state_covariance"] = covariance;
    if (est.solves_vector()) {
        const astro::CsmVector solved = est.state().vector(), apriori = est.apriori().vector();
        const auto matrix6 = [](const Eigen::Matrix<double, 6, 6>& m) {
            json rows = json::array();
            for (int i = 0; i < 6; ++i) {
                json row = json::array();
                for (int k = 0; k < 6; ++k) row.push_back(m(i, k));
                rows.push_back(row);
            }
            return rows;
        };
        // The navigation frame: radial, along-track, cross-track at the vector (its own axes).
        const auto rsw = [&](const astro::StateVector& at, const Eigen::Matrix<double, 6, 6>& covariance) {
            const processing::RswCovariance c = processing::rsw_covariance(at, covariance);
            return json{{"sigma_position_km", vector3(c.sigma_position_km)},
                        {"sigma_velocity_km_s", vector3(c.sigma_velocity_km_s)},
                        {"correlation", matrix6(c.correlation)},
                        {"covariance", matrix6(c.covariance)}};
        };
        s["vector"] = {{"tt_s", solved.epoch_tt_s},
                       {"central_body", astro::to_string(solved.central_body)},
                       {"r_brcs_km", vector3(solved.brcs.r_km)},
                       {"v_brcs_km_s", vector3(solved.brcs.v_km_s)},
                       {"covariance", matrix6(est.state().vector_covariance())},
                       {"rsw", rsw(solved.brcs, est.state().vector_covariance())},
                       {"apriori",
                        {{"r_brcs_km", vector3(apriori.brcs.r_km)},
                         {"v_brcs_km_s", vector3(apriori.brcs.v_km_s)},
                         {"covariance", matrix6(est.apriori().vector_covariance())},
                         {"rsw", rsw(apriori.brcs, est.apriori().vector_covariance())}}}};
        // The solved vector at its report epoch (SOLVE ... VECTOR AT, or the last mark).
        s["vector"]["at"] = nullptr;
        if (est.vector_at) {
            const processing::VectorAtEpoch& at = *est.vector_at;
            const bool card = at.source == processing::VectorEpochSource::solve_card;
            json epoch = card_time_json(card ? *batch.vector_at : batch.marks.back().time);
            epoch["source"] = card ? "solve_card" : "last_mark";
            epoch["r_brcs_km"] = vector3(at.brcs.r_km);
            epoch["v_brcs_km_s"] = vector3(at.brcs.v_km_s);
            epoch["covariance"] = matrix6(at.covariance);
            epoch["rsw"] = rsw(at.brcs, at.covariance);
            epoch["state_transition"] = matrix6(at.phi);
            s["vector"]["at"] = epoch;
        }
    } else {
        s["vector"] = nullptr;
    }
    if (est.consider) {
        const processing::Consider& c = *est.consider;
        json cov = json::array();
        for (int i = 0; i < 6; ++i) {
            json row = json::array();
            for (int k = 0; k < 6; ++k) row.push_back(c.vector_covariance(i, k));
            cov.push_back(row);
        }
        json sh = json::array(), sb = json::array();
        for (int k = 0; k < 6; ++k) {
            sh.push_back(c.sensitivity(0, k));
            sb.push_back(c.sensitivity(1, k));
        }
        s["consider"] = {{"noise_only", solution_json(c.noise_only)},
                         {"with_vector", solution_json(c.with_vector)},
                         {"dh_dx0", sh},
                         {"dbias_dx0", sb},
                         {"vector_covariance", cov}};
    } else {
        s["consider"] = nullptr;
    }
    if (batch.edit_k) {
        json passes = json::array();
        for (const estimation::EditPass& pass : est.editing) {
            json cards = json::array();
            for (int m : pass.edited) cards.push_back(run.marks().at(static_cast<std::size_t>(m)).card);
            const char* test = pass.test == estimation::EditTest::robust     ? "median_mad"
                               : pass.test == estimation::EditTest::mu_sigma ? "mu_sigma"
                                                                             : "leave_one_out";
            passes.push_back(
                {{"pass", pass.pass},
                 {"test", test},
                 {"largest_t",
                  pass.test == estimation::EditTest::leave_one_out ? json(pass.largest_t) : json(nullptr)},
                 {"robust", pass.robust},
                 {"centre_mrad", pass.centre},
                 {"scale_mrad", pass.scale},
                 {"edited_cards", cards}});
        }
        s["editing"] = {{"k", *batch.edit_k}, {"passes", passes}};
    } else {
        s["editing"] = nullptr;
    }
    return s;
}

json state_json(const astro::StateVector& v) {
    return {{"r_brcs_km", vector3(v.r_km)}, {"v_brcs_km_s", vector3(v.v_km_s)}};
}

json onboard_json(const OnboardComparison& c) {
    const auto run_json = [](const OnboardReplay& r) {
        json updates = json::array();
        for (const OnboardUpdate& u : r.updates) {
            json b = json::array(), dx = json::array(), sig = json::array();
            for (int i = 0; i < 6; ++i) {
                b.push_back(u.b(i));
                dx.push_back(u.correction(i));
                sig.push_back(u.sigmas_after(i));
            }
            updates.push_back({{"card", u.card},
                               {"tt_s", u.tt_s},
                               {"incorporated", u.incorporated},
                               {"skipped", u.skipped.empty() ? json(nullptr) : json(u.skipped)},
                               {"computed_deg", u.computed_rad * constants::rad_to_deg},
                               {"measured_deg", u.measured_rad * constants::rad_to_deg},
                               {"range_m", u.range_m},
                               {"delta_q_m", u.delta_q_m},
                               {"variance_m2", u.variance_m2},
                               {"predicted_sigma_m", u.predicted_sigma_m},
                               {"b", b},
                               {"correction_km_km_s", dx},
                               {"sigmas_after_km_km_s", sig}});
        }
        json cov = json::array();
        for (int i = 0; i < 6; ++i) {
            json row = json::array();
            for (int k = 0; k < 6; ++k) row.push_back(r.covariance_at_epoch(i, k));
            cov.push_back(row);
        }
        json last = state_json(r.final_at_last_mark);
        last["tt_s"] = r.final_tt_s;
        return json{{"h_km", r.settings.horizon_altitude_km},
                    {"w_position_km", r.settings.w_position_km},
                    {"w_velocity_km_s", r.settings.w_velocity_km_s},
                    {"updates", updates},
                    {"suspect", r.suspect() ? json(*r.suspect()) : json(nullptr)},
                    {"largest_normalized_residual", r.largest_normalized_residual()},
                    {"final_at_epoch", state_json(r.final_at_epoch)},
                    {"covariance_at_epoch", cov},
                    {"final_at_last_mark", last}};
    };
    json j{{"card", c.card},
           {"error", c.error ? json(*c.error) : json(nullptr)},
           {"start", state_json(c.start.brcs)},
           {"ground_method", c.ground_method == 0 ? json(nullptr) : json(c.ground_method)},
           {"ground_h_km", c.ground_method == 0 ? json(nullptr) : json(c.ground_h_km)},
           {"ground_bias_mrad", c.ground_method == 0 ? json(nullptr) : json(c.ground_bias_mrad)},
           {"ground_vector", c.ground_vector ? state_json(*c.ground_vector) : json(nullptr)}};
    j["loaded"] = c.loaded ? run_json(*c.loaded) : json(nullptr);
    j["ground"] = c.ground ? run_json(*c.ground) : json(nullptr);
    return j;
}

}  // namespace

void write_json(std::ostream& os, const deck::Deck& deck, const processing::ProcessResult& result,
                const ReportOptions& options) {
    using Stream = detail::JsonStream;
    Stream out(os);
    json root{{"version", version()},
              {"ephemeris", result.ephemeris_description},
              {"ok", result.ok() && !result.suspect()}};
    if (result.trajectory_description) {
        root["trajectory"] = {
            {"file", std::filesystem::path(result.trajectory_path.value_or("")).filename().string()},
            {"description", *result.trajectory_description}};
    }
    const auto write_deck = [&](Stream& s) {
        s.write_object(deck_json(deck),
                       {{"cards", Stream::array_of(deck.cards, [](Stream& c, const auto& card) {
                             c.value({{"number", card.number}, {"text", card.text}});
                         })}});
    };
    const auto write_batch = [&](Stream& s, const BatchRun& run) {
        const deck::Batch& batch = deck.batches.at(run.batch_index);
        json b{{"name", batch.name},
               {"card", batch.card},
               {"body", astro::to_string(batch.body)},
               {"ellipsoid",
                {{"name", batch.ellipsoid.name},
                 {"a_km", batch.ellipsoid.a_km},
                 {"b_km", batch.ellipsoid.b_km},
                 {"c_km", batch.ellipsoid.c_km}}},
               {"brcs_year", run.brcs_year},
               {"trunnion_sigma_mrad", batch.trunnion_sigma_mrad},
               {"iterations_requested", batch.iterations},
               {"apriori_from_previous", batch.apriori.from_previous},
               {"solve",
                [&] {
                    json names = json::array();
                    for (const auto& parameter : processing::solve_parameters(batch.solve))
                        names.push_back(parameter.name);
                    return names;
                }()},
               {"onboard", run.onboard ? onboard_json(*run.onboard) : json(nullptr)},
               {"input_hints", run.input_hints},
               {"error", run.error ? json(*run.error) : json(nullptr)}};
        if (run.trajectory_drift) {
            b["trajectory_drift"] = {
                {"position_km", run.trajectory_drift->position_km},
                {"velocity_km_s", run.trajectory_drift->velocity_km_s},
                {"position_at_utc", astro::format_utc(run.trajectory_drift->position_at_tt_s)}};
        }
        const auto write_marks = [&](Stream& m) {
            m.begin_array();
            for (const MarkGeometry& g : run.marks()) {
                m.value({{"card", g.card},
                         {"tt_s", g.tt_s},
                         {"star", g.star_code.empty() ? g.star_name : g.star_code},
                         {"r_brcs_km", vector3(g.csm_brcs.r_km)},
                         {"v_brcs_km_s", vector3(g.csm_brcs.v_km_s)},
                         {"u_star_brcs", vector3(g.u_star_brcs)}});
            }
            m.end_array();
        };
        const auto write_solutions = [&](Stream& list) {
            list.begin_array();
            for (std::size_t k = 0; k < run.solutions.size(); ++k) {
                const Solution& est = run.solutions[k];
                list.write_object(solution_summary_json(batch, run, est, run.verdicts.at(k)),
                                  {{"observations", [&](Stream& o) {
                                        o.begin_array();
                                        for (std::size_t j = 0; j < est.final_iteration().residuals.size();
                                             ++j) {
                                            o.value(observation_json(batch, run, est, options, j));
                                        }
                                        o.end_array();
                                    }}});
            }
            list.end_array();
        };
        s.write_object(b, {{"marks", write_marks}, {"solutions", write_solutions}});
    };
    out.write_object(root,
                     {{"deck", write_deck}, {"batches", Stream::array_of(result.batches, write_batch)}});
    os << "\n";
}

std::string format_json(const deck::Deck& deck, const processing::ProcessResult& result,
                        const ReportOptions& options) {
    std::ostringstream out;
    write_json(out, deck, result, options);
    return out.str();
}

}  // namespace starhorizon::output
