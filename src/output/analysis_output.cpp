// The Monte Carlo's and the plans' text and JSON (analysis_output.hpp).

#include "starhorizon/output/analysis_output.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "json_parts.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/version.hpp"
#include "util/json_stream.hpp"

namespace starhorizon::output {

using analysis::MonteCarloResult;
using analysis::MonteCarloSolution;
using analysis::PlannedMark;
using analysis::PlannedSolution;
using analysis::PlanResult;
using nlohmann::json;

namespace {

double rho_of(const Eigen::Matrix2d& c) {
    const double d = std::sqrt(c(0, 0) * c(1, 1));
    return d > 0.0 ? c(0, 1) / d : 0.0;
}

json matrix_json(const Eigen::Matrix2d& m) {
    return json::array({json::array({m(0, 0), m(0, 1)}), json::array({m(1, 0), m(1, 1)})});
}

json matrix_json(const Eigen::MatrixXd& m) {
    json rows = json::array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
        json row = json::array();
        for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
        rows.push_back(row);
    }
    return rows;
}

json vector_json(const Eigen::VectorXd& v) {
    json out = json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
    return out;
}

// The unit of a solved parameter's errors as the Monte Carlo prints them (the vector's velocity
// in m/s, its position in km).
std::pair<const char*, double> printed_unit(const std::string& name) {
    if (name == "h") return {"KM", 1.0};
    if (name == "bias") return {"MRAD", 1.0};
    if (name.size() == 2 && name[0] == 'v') return {"M/S", 1000.0};
    return {"KM", 1.0};
}

// The solved parameters of a plan, and each one's sigma in a state.
std::vector<std::string> parameter_names(const PlannedSolution& s) {
    std::vector<std::string> names;
    if (!s.apriori_state) return names;
    for (const int i : s.apriori_state->solved_indices())
        names.push_back(processing::state_parameters()[static_cast<std::size_t>(i)].name);
    return names;
}

Eigen::VectorXd sigmas(const processing::State& state) {
    return state.solved_covariance().diagonal().cwiseMax(0.0).cwiseSqrt();
}

// A Monte Carlo solution's (h, bT) part, read by name: zero where a parameter is not solved for.
struct Horizon {
    Eigen::Vector2d mean_error = Eigen::Vector2d::Zero(), standard_error = Eigen::Vector2d::Zero();
    Eigen::Matrix2d sample = Eigen::Matrix2d::Zero(), formal = Eigen::Matrix2d::Zero();
    std::optional<Eigen::Matrix2d> consider;
};

Horizon horizon(const MonteCarloSolution& s) {
    Horizon h;
    if (s.runs < 2) return h;  // no statistics
    const int at[2] = {s.index("h"), s.index("bias")};
    for (int i = 0; i < 2; ++i) {
        if (at[i] < 0 || s.mean_error.size() == 0) continue;
        h.mean_error(i) = s.mean_error(at[i]);
        h.standard_error(i) = s.standard_error(at[i]);
    }
    for (int i = 0; i < 2; ++i) {
        for (int k = 0; k < 2; ++k) {
            if (at[i] < 0 || at[k] < 0) continue;
            if (s.sample_covariance.size() > 0) {
                h.sample(i, k) = s.sample_covariance(at[i], at[k]);
                h.formal(i, k) = s.formal_covariance(at[i], at[k]);
            }
            if (s.consider_covariance) {
                if (!h.consider) h.consider = Eigen::Matrix2d::Zero();
                (*h.consider)(i, k) = (*s.consider_covariance)(at[i], at[k]);
            }
        }
    }
    return h;
}

}  // namespace

std::string format_monte_carlo(const MonteCarloResult& r) {
    std::ostringstream out;
    const bool solves_vector = std::any_of(r.solutions.begin(), r.solutions.end(),
                                           [](const MonteCarloSolution& s) { return s.index("x") >= 0; });
    out << "STARHORIZON " << version() << "   MONTE CARLO   " << r.scenario << "\n"
        << fmt::format(
               "  {} RUNS, SEED {}, {} THREAD{}; {}{}\n", r.runs, r.seed, r.threads,
               r.threads == 1 ? "" : "S", r.truth_dispersion,
               r.vector_dispersed
                   ? (solves_vector
                          ? "; CSM VECTOR DISPERSED WITH ITS COVARIANCE (NEES ON THE CONSIDER "
                            "COVARIANCE WHERE THE VECTOR IS NOT SOLVED FOR)"
                          : "; CSM VECTOR DISPERSED WITH ITS COVARIANCE (NEES ON THE CONSIDER COVARIANCE)")
                   : "");
    for (const MonteCarloSolution& s : r.solutions) {
        out << "\n"
            << fmt::format("BATCH {}   METHOD {}   {} RUNS ({} FAILED)\n", s.batch,
                           static_cast<int>(s.method), s.runs, s.failed);
        if (s.runs < 2) {
            out << "  NO STATISTICS: FEWER THAN 2 SUCCESSFUL RUNS, NOT CONSISTENT\n";
            continue;
        }
        if (s.editing) {
            out << fmt::format(
                "  EDITED MARKS A RUN  MEAN {:.3f}  LARGEST {}  RUNS WITH AN EDIT {:.1f} %  (THE SCENARIO "
                "MAKES NO "
                "BLUNDER: EVERY EDIT LEFT OUT A GOOD MARK)\n",
                s.edited_mean, s.edited_max, 100.0 * s.runs_with_edits / s.runs);
        }
        // The shares inside the 1-, 2-, 3-sigma ellipses (two parameters) or ellipsoids.
        const auto print_shares = [&](const char* shape) {
            out << fmt::format(
                "  INSIDE THE 1-, 2-, 3-SIGMA {}  {:>5.1f} %  {:>5.1f} %  {:>5.1f} %   (EXPECTED {:>4.1f} %  "
                "{:>4.1f} %  {:>4.1f} %)\n",
                shape, 100 * s.inside.one_sigma, 100 * s.inside.two_sigma, 100 * s.inside.three_sigma,
                100 * s.expected.one_sigma, 100 * s.expected.two_sigma, 100 * s.expected.three_sigma);
        };
        if (s.parameters.size() != 2 || s.parameters[0] != "h" || s.parameters[1] != "bias") {
            // Any other SOLVE set: every solved parameter, one line each.
            out << "  PARAMETER      MEAN ERROR (+- 1 S.E.)      SAMPLE SIGMA   FORMAL SIGMA   UNIT\n";
            for (std::size_t a = 0; a < s.parameters.size(); ++a) {
                const auto i = static_cast<Eigen::Index>(a);
                const auto [unit, scale] = printed_unit(s.parameters[a]);
                out << fmt::format("  {:<8} {:>13.6f} +- {:>10.6f}   {:>13.6f}  {:>13.6f}   {}\n",
                                   s.parameters[a], scale * s.mean_error(i), scale * s.standard_error(i),
                                   scale * std::sqrt(s.sample_covariance(i, i)),
                                   scale * std::sqrt(s.formal_covariance(i, i)), unit);
            }
            out << fmt::format(
                "  NEES MEAN {:.4f} ({} PARAMETERS)   BOUNDS [{:.4f}, {:.4f}]   BIAS P {:.3g}   {}\n",
                s.nees_mean, s.parameters.size(), s.nees_lower, s.nees_upper, s.bias_p,
                s.consistent() ? "CONSISTENT" : "NOT CONSISTENT");
            print_shares("ELLIPSOIDS");
            if (s.sample_vector_rsw && s.formal_vector_rsw) {
                out << "  THE VECTOR IN THE NAVIGATION FRAME (AT THE NOMINAL VECTOR)   SAMPLE SIGMA   FORMAL "
                       "SIGMA\n";
                const char* axes[3] = {"RADIAL", "ALONG-TRACK", "CROSS-TRACK"};
                for (int k = 0; k < 3; ++k) {
                    out << fmt::format("    R {:<12} {:>44.6f}  {:>13.6f}   KM\n", axes[k],
                                       s.sample_vector_rsw->sigma_position_km(k),
                                       s.formal_vector_rsw->sigma_position_km(k));
                }
                for (int k = 0; k < 3; ++k) {
                    out << fmt::format("    V {:<12} {:>44.6f}  {:>13.6f}   M/S\n", axes[k],
                                       1000.0 * s.sample_vector_rsw->sigma_velocity_km_s(k),
                                       1000.0 * s.formal_vector_rsw->sigma_velocity_km_s(k));
                }
            }
            continue;
        }
        const Horizon h = horizon(s);
        out << "                                  H (KM)                BT (MRAD)         RHO\n";
        out << fmt::format("  MEAN ERROR (+- 1 S.E.)  {:>9.5f} +- {:>8.5f}    {:>9.6f} +- {:>8.6f}\n",
                           h.mean_error(0), h.standard_error(0), h.mean_error(1), h.standard_error(1));
        const auto sigmas = [&](const char* label, const Eigen::Matrix2d& c) {
            out << fmt::format("  {:<22}  {:>9.5f}                {:>9.6f}            {:>8.4f}\n", label,
                               std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), rho_of(c));
        };
        sigmas("SAMPLE SIGMA", h.sample);
        sigmas("FORMAL SIGMA (MEAN P)", h.formal);
        if (h.consider) sigmas("CONSIDER SIGMA", *h.consider);
        out << fmt::format("  NEES MEAN {:.4f}   BOUNDS [{:.4f}, {:.4f}]   BIAS P {:.3g}   {}\n", s.nees_mean,
                           s.nees_lower, s.nees_upper, s.bias_p,
                           s.consistent() ? "CONSISTENT" : "NOT CONSISTENT");
        print_shares("ELLIPSES");
    }
    return out.str();
}

std::string monte_carlo_json(const MonteCarloResult& r) {
    json solutions = json::array();
    for (const MonteCarloSolution& s : r.solutions) {
        const Horizon h = horizon(s);
        solutions.push_back(
            {{"batch", s.batch},
             {"method", static_cast<int>(s.method)},
             {"runs", s.runs},
             {"failed", s.failed},
             {"mean_error_h_km", h.mean_error(0)},
             {"mean_error_bias_mrad", h.mean_error(1)},
             {"standard_error_h_km", h.standard_error(0)},
             {"standard_error_bias_mrad", h.standard_error(1)},
             {"sample_covariance", matrix_json(h.sample)},
             {"formal_covariance", matrix_json(h.formal)},
             {"consider_covariance", h.consider ? matrix_json(*h.consider) : json(nullptr)},
             {"nees_mean", s.runs >= 2 ? json(s.nees_mean) : json(nullptr)},
             {"nees_bounds", {s.nees_lower, s.nees_upper}},
             {"bias_statistic", s.bias_statistic},
             {"bias_p", s.bias_p},
             {"test_level", MonteCarloSolution::test_level},
             {"inside_sigma_ellipses", {s.inside.one_sigma, s.inside.two_sigma, s.inside.three_sigma}},
             {"expected_inside", {s.expected.one_sigma, s.expected.two_sigma, s.expected.three_sigma}},
             {"parameters", s.parameters},
             {"mean_error", vector_json(s.mean_error)},
             {"standard_error", vector_json(s.standard_error)},
             {"sample_covariance_state", matrix_json(s.sample_covariance)},
             {"formal_covariance_state", matrix_json(s.formal_covariance)},
             {"consider_covariance_state",
              s.consider_covariance ? matrix_json(*s.consider_covariance) : json(nullptr)},
             {"consistent", s.consistent()},
             {"vector_rsw",
              s.sample_vector_rsw && s.formal_vector_rsw
                  ? json{{"sample_sigma_position_km", vector_json(s.sample_vector_rsw->sigma_position_km)},
                         {"sample_sigma_velocity_km_s",
                          vector_json(s.sample_vector_rsw->sigma_velocity_km_s)},
                         {"formal_sigma_position_km", vector_json(s.formal_vector_rsw->sigma_position_km)},
                         {"formal_sigma_velocity_km_s",
                          vector_json(s.formal_vector_rsw->sigma_velocity_km_s)},
                         {"sample_correlation",
                          matrix_json(Eigen::MatrixXd(s.sample_vector_rsw->correlation))},
                         {"formal_correlation",
                          matrix_json(Eigen::MatrixXd(s.formal_vector_rsw->correlation))}}
                  : json(nullptr)},
             {"editing", s.editing ? json{{"edited_mean", s.edited_mean},
                                          {"edited_max", s.edited_max},
                                          {"runs_with_edits", s.runs_with_edits},
                                          {"good_marks_edited_mean", s.edited_mean}}
                                   : json(nullptr)}});
    }
    return json{{"version", version()},
                {"scenario", r.scenario},
                {"runs", r.runs},
                {"threads", r.threads},
                {"seed", r.seed},
                {"truth", r.truth_dispersion},
                {"vector_dispersed", r.vector_dispersed},
                {"solutions", solutions}}
               .dump(1) +
           "\n";
}

void write_plan(std::ostream& out, const PlanResult& plan) {
    out << "STARHORIZON " << version() << "   SIGHTING PLAN   " << plan.source << "\n"
        << "  A POSTERIORI COVARIANCE FROM THE PLANNED MARKS ALONE (PARTIALS AT THE A PRIORI; NO "
           "MEASUREMENT)\n";
    for (const PlannedSolution& s : plan.solutions) {
        out << "\n" << fmt::format("BATCH {}   METHOD {}\n", s.batch, static_cast<int>(s.method));
        out << "                 SIG H (KM)  SIG BT (MRAD)       RHO\n";
        if (s.apriori) {
            out << fmt::format("  A PRIORI      {:>11.4f} {:>14.6f} {:>9.5f}\n", s.apriori->sigma_h_km,
                               s.apriori->sigma_bias_mrad, s.apriori->rho);
        }
        if (s.failure) {
            out << "  NO PLAN: " << *s.failure << "\n";
            continue;
        }
        out << fmt::format("  PLANNED       {:>11.4f} {:>14.6f} {:>9.5f}\n", s.planned->sigma_h_km(),
                           s.planned->sigma_bias_mrad(), s.planned->rho());
        const std::vector<std::string> names = parameter_names(s);
        if (names.size() != 2 || names[0] != "h" || names[1] != "bias") {
            out << "\n  SOLVED PARAMETER   A PRIORI SIGMA   PLANNED SIGMA   UNIT\n";
            const Eigen::VectorXd before = sigmas(*s.apriori_state), after = sigmas(*s.planned);
            for (std::size_t a = 0; a < names.size(); ++a) {
                const auto i = static_cast<Eigen::Index>(a);
                const auto [unit, scale] = printed_unit(names[a]);
                out << fmt::format(
                    "  {:<16} {:>16} {:>15.6f}   {}\n", names[a],
                    before(i) > 0.0 ? fmt::format("{:.6f}", scale * before(i)) : std::string("NONE"),
                    scale * after(i), unit);
            }
            if (s.planned->solves_vector()) {
                // The navigation frame at the a priori vector: radial, along-track, cross-track.
                const astro::StateVector at = s.apriori_state->vector().brcs;
                const processing::RswCovariance b =
                    processing::rsw_covariance(at, s.apriori_state->vector_covariance());
                const processing::RswCovariance a =
                    processing::rsw_covariance(at, s.planned->vector_covariance());
                const char* axes[3] = {"radial", "along-track", "cross-track"};
                out << "  IN THE NAVIGATION FRAME (RADIAL, ALONG-TRACK, CROSS-TRACK AT THE A PRIORI "
                       "VECTOR)\n";
                for (int k = 0; k < 3; ++k) {
                    out << fmt::format("  {:<16} {:>16.6f} {:>15.6f}   km\n", fmt::format("r {}", axes[k]),
                                       b.sigma_position_km(k), a.sigma_position_km(k));
                }
                for (int k = 0; k < 3; ++k) {
                    out << fmt::format("  {:<16} {:>16.6f} {:>15.6f}   m/s\n", fmt::format("v {}", axes[k]),
                                       1000.0 * b.sigma_velocity_km_s(k), 1000.0 * a.sigma_velocity_km_s(k));
                }
            }
        }
        out << "\n  CARD  TIME (UTC)                   STAR               N/F  RANGE (KM)  DM/DH (MRAD/KM)  "
               "INFORMATION (DROP IN DET P)\n";
        for (const PlannedMark& m : s.marks) {
            const std::string star = m.star == m.star_name ? m.star : m.star + " " + m.star_name;
            std::string line =
                fmt::format("  {:4}  {:<27}  {:<18} {}  {:>11.1f} ", m.card, astro::format_utc(m.tt_s), star,
                            std::string(" ") + geometry::to_string(m.horizon) + " ", m.range_km);
            if (!m.rejection.empty()) {
                line += " REJECTED: " + m.rejection;
            } else {
                const int bar = static_cast<int>(std::lround(20.0 * m.information_fraction));
                line += fmt::format(" {:>15.8f}  {:>6.2f} % {}", m.dm_dh_mrad_per_km,
                                    100.0 * m.information_fraction,
                                    std::string(static_cast<std::size_t>(std::clamp(bar, 0, 20)), '*'));
            }
            out << line << "\n";
        }
        if (s.observability && s.observability->tested) {
            const processing::ObservabilityCheck& ob = *s.observability;
            std::string shares;
            for (const processing::ObservabilityCheck::Share& share : ob.shares) {
                shares +=
                    fmt::format("{}{} {:.1f}%", shares.empty() ? "" : " ",
                                processing::state_parameters()[static_cast<std::size_t>(share.index)].name,
                                100.0 * std::fmax(share.share, 0.0));
            }
            out << fmt::format(
                "\n  OBSERVABILITY  FROM THE MARKS {} (MIN {:g}%); |RHO| {:.4f} (MAX {:g}): {}\n", shares,
                100.0 * ob.min_share, std::fabs(ob.correlation), ob.max_correlation,
                ob.passed() ? "DETERMINED" : "UNDETERMINED");
            for (const std::string& why : s.undetermined) out << "  UNDETERMINED: " << why << "\n";
        }
    }
}

std::string format_plan(const PlanResult& plan) {
    std::ostringstream out;
    write_plan(out, plan);
    return out.str();
}

void write_plan_json(std::ostream& out, const PlanResult& plan) {
    using Stream = detail::JsonStream;
    const auto apriori_json = [](const processing::Apriori& a) {
        return json{{"h_km", a.h_km},
                    {"bias_mrad", a.bias_mrad},
                    {"sigma_h_km", a.sigma_h_km},
                    {"sigma_bias_mrad", a.sigma_bias_mrad},
                    {"rho", a.rho},
                    {"covariance", matrix_json(processing::apriori_covariance(a))}};
    };
    const auto planned_json = [](const processing::State& x) {
        return json{{"h_km", x.h_km()},
                    {"bias_mrad", x.bias_mrad()},
                    {"sigma_h_km", x.sigma_h_km()},
                    {"sigma_bias_mrad", x.sigma_bias_mrad()},
                    {"rho", x.rho()},
                    {"covariance", matrix_json(Eigen::Matrix2d(x.horizon_covariance()))}};
    };
    const auto write_solution = [&](Stream& stream, const PlannedSolution& s) {
        const json small{
            {"batch", s.batch},
            {"method", static_cast<int>(s.method)},
            {"apriori", s.apriori ? apriori_json(*s.apriori) : json(nullptr)},
            {"planned", s.planned ? planned_json(*s.planned) : json(nullptr)},
            {"failure", s.failure ? json(*s.failure) : json(nullptr)},
            {"parameters", parameter_names(s)},
            {"apriori_sigmas", s.apriori_state ? vector_json(sigmas(*s.apriori_state)) : json::array()},
            {"planned_sigmas", s.planned ? vector_json(sigmas(*s.planned)) : json(nullptr)},
            {"planned_covariance", s.planned ? matrix_json(s.planned->solved_covariance()) : json(nullptr)},
            {"observability", s.observability ? observability_json(*s.observability) : json(nullptr)},
            {"planned_vector_rsw",
             s.planned && s.planned->solves_vector()
                 ? [&] {
                       const processing::RswCovariance c = processing::rsw_covariance(
                           s.apriori_state->vector().brcs, s.planned->vector_covariance());
                       return json{{"sigma_position_km", vector_json(c.sigma_position_km)},
                                   {"sigma_velocity_km_s", vector_json(c.sigma_velocity_km_s)},
                                   {"correlation", matrix_json(Eigen::MatrixXd(c.correlation))}};
                   }()
                 : json(nullptr)},
            {"undetermined_reasons", s.undetermined}};
        stream.write_object(
            small,
            {{"marks", [&](Stream& marks) {
                  marks.begin_array();
                  for (const PlannedMark& m : s.marks) {
                      marks.value({{"card", m.card},
                                   {"time_utc", astro::format_utc(m.tt_s)},
                                   {"tt_s", m.tt_s},
                                   {"star", m.star},
                                   {"star_name", m.star_name},
                                   {"horizon", geometry::to_string(m.horizon)},
                                   {"range_km", m.range_km},
                                   {"dm_dh_mrad_per_km",
                                    m.rejection.empty() ? json(m.dm_dh_mrad_per_km) : json(nullptr)},
                                   {"weight", m.weight},
                                   {"information_fraction", m.information_fraction},
                                   {"rejection", m.rejection.empty() ? json(nullptr) : json(m.rejection)}});
                  }
                  marks.end_array();
              }}});
    };
    Stream stream(out);
    stream.write_object({{"version", version()}, {"source", plan.source}},
                        {{"solutions", Stream::array_of(plan.solutions, write_solution)}});
    out << "\n";
}

std::string plan_json(const PlanResult& plan) {
    std::ostringstream out;
    write_plan_json(out, plan);
    return out.str();
}

}  // namespace starhorizon::output
