// The Monte Carlo's and the plans' text and JSON (analysis_output.hpp).

#include "starhorizon/output/analysis_output.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "starhorizon/astro/time.hpp"
#include "starhorizon/starhorizon.hpp"

namespace starhorizon {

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

}  // namespace

std::string format_monte_carlo(const MonteCarloResult& r) {
    std::ostringstream out;
    const bool solves_vector =
        std::any_of(r.solutions.begin(), r.solutions.end(), [](const MonteCarloSolution& s) {
            return std::find(s.parameters.begin(), s.parameters.end(), "x") != s.parameters.end();
        });
    out << "STARHORIZON " << version() << "   MONTE CARLO   " << r.scenario << "\n"
        << fmt::format(
               "  {} RUNS, SEED {}, {} THREADS; {}{}\n", r.runs, r.seed, r.threads, r.truth_dispersion,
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
        if (s.runs < 2) continue;
        // The shares inside the 1-, 2-, 3-sigma ellipses (two parameters) or ellipsoids.
        const auto print_shares = [&](const char* shape) {
            out << fmt::format(
                "  INSIDE THE 1-, 2-, 3-SIGMA {}  {:>5.1f} %  {:>5.1f} %  {:>5.1f} %   (EXPECTED {:>4.1f} %  "
                "{:>4.1f} %  {:>4.1f} %)\n",
                shape, 100 * s.inside.one_sigma, 100 * s.inside.two_sigma, 100 * s.inside.three_sigma,
                100 * s.expected.one_sigma, 100 * s.expected.two_sigma, 100 * s.expected.three_sigma);
        };
        if (s.parameters.size() != 2 || s.parameters[0] != "h" || s.parameters[1] != "bias") {
            // A batch with a SOLVE card: every solved parameter, one line each.
            out << "  PARAMETER      MEAN ERROR (+- 1 S.E.)      SAMPLE SIGMA   FORMAL SIGMA   UNIT\n";
            for (std::size_t a = 0; a < s.parameters.size(); ++a) {
                const auto i = static_cast<Eigen::Index>(a);
                const auto [unit, scale] = printed_unit(s.parameters[a]);
                out << fmt::format("  {:<8} {:>13.6f} +- {:>10.6f}   {:>13.6f}  {:>13.6f}   {}\n",
                                   s.parameters[a], scale * s.mean_error(i), scale * s.standard_error(i),
                                   scale * std::sqrt(s.sample_covariance_state(i, i)),
                                   scale * std::sqrt(s.formal_covariance_state(i, i)), unit);
            }
            out << fmt::format("  NEES MEAN {:.4f} ({} PARAMETERS)   95 % BOUNDS [{:.4f}, {:.4f}]   {}\n",
                               s.nees_mean, s.parameters.size(), s.nees_lower, s.nees_upper,
                               s.consistent() ? "CONSISTENT" : "NOT CONSISTENT");
            print_shares("ELLIPSOIDS");
            continue;
        }
        out << "                                  H (KM)                BT (MRAD)         RHO\n";
        out << fmt::format("  MEAN ERROR (+- 1 S.E.)  {:>9.5f} +- {:>8.5f}    {:>9.6f} +- {:>8.6f}\n",
                           s.mean_error_h_km, s.standard_error_h_km, s.mean_error_bias_mrad,
                           s.standard_error_bias_mrad);
        const auto sigmas = [&](const char* label, const Eigen::Matrix2d& c) {
            out << fmt::format("  {:<22}  {:>9.5f}                {:>9.6f}            {:>8.4f}\n", label,
                               std::sqrt(c(0, 0)), std::sqrt(c(1, 1)), rho_of(c));
        };
        sigmas("SAMPLE SIGMA", s.sample_covariance);
        sigmas("FORMAL SIGMA (MEAN P)", s.formal_covariance);
        if (s.consider_covariance) sigmas("CONSIDER SIGMA", *s.consider_covariance);
        out << fmt::format("  NEES MEAN {:.4f}   95 % BOUNDS [{:.4f}, {:.4f}]   {}\n", s.nees_mean,
                           s.nees_lower, s.nees_upper, s.consistent() ? "CONSISTENT" : "NOT CONSISTENT");
        print_shares("ELLIPSES");
    }
    return out.str();
}

std::string monte_carlo_json(const MonteCarloResult& r) {
    json solutions = json::array();
    for (const MonteCarloSolution& s : r.solutions) {
        solutions.push_back(
            {{"batch", s.batch},
             {"method", static_cast<int>(s.method)},
             {"runs", s.runs},
             {"failed", s.failed},
             {"mean_error_h_km", s.mean_error_h_km},
             {"mean_error_bias_mrad", s.mean_error_bias_mrad},
             {"standard_error_h_km", s.standard_error_h_km},
             {"standard_error_bias_mrad", s.standard_error_bias_mrad},
             {"sample_covariance", matrix_json(s.sample_covariance)},
             {"formal_covariance", matrix_json(s.formal_covariance)},
             {"consider_covariance",
              s.consider_covariance ? matrix_json(*s.consider_covariance) : json(nullptr)},
             {"nees_mean", s.nees_mean},
             {"nees_bounds_95", {s.nees_lower, s.nees_upper}},
             {"inside_sigma_ellipses", {s.inside.one_sigma, s.inside.two_sigma, s.inside.three_sigma}},
             {"expected_inside", {s.expected.one_sigma, s.expected.two_sigma, s.expected.three_sigma}},
             {"parameters", s.parameters},
             {"mean_error", vector_json(s.mean_error)},
             {"standard_error", vector_json(s.standard_error)},
             {"sample_covariance_state", matrix_json(s.sample_covariance_state)},
             {"formal_covariance_state", matrix_json(s.formal_covariance_state)},
             {"consider_covariance_state",
              s.consider_covariance_state ? matrix_json(*s.consider_covariance_state) : json(nullptr)},
             {"consistent", s.consistent()}});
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

std::string format_plan(const PlanResult& plan) {
    std::ostringstream out;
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
        out << fmt::format("  PLANNED       {:>11.4f} {:>14.6f} {:>9.5f}\n", s.planned->sigma_h_km,
                           s.planned->sigma_bias_mrad, s.planned->rho);
        if (s.parameters.size() != 2 || s.parameters[0] != "h" || s.parameters[1] != "bias") {
            out << "\n  SOLVED PARAMETER   A PRIORI SIGMA   PLANNED SIGMA   UNIT\n";
            for (std::size_t a = 0; a < s.parameters.size(); ++a) {
                const auto i = static_cast<Eigen::Index>(a);
                const auto [unit, scale] = printed_unit(s.parameters[a]);
                const double before = s.apriori_sigmas(i);
                out << fmt::format("  {:<16} {:>16} {:>15.6f}   {}\n", s.parameters[a],
                                   before > 0.0 ? fmt::format("{:.6f}", scale * before) : std::string("NONE"),
                                   scale * s.planned_sigmas(i), unit);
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
    }
    return out.str();
}

std::string plan_json(const PlanResult& plan) {
    json solutions = json::array();
    for (const PlannedSolution& s : plan.solutions) {
        json marks = json::array();
        for (const PlannedMark& m : s.marks) {
            marks.push_back(
                {{"card", m.card},
                 {"time_utc", astro::format_utc(m.tt_s)},
                 {"tt_s", m.tt_s},
                 {"star", m.star},
                 {"star_name", m.star_name},
                 {"horizon", geometry::to_string(m.horizon)},
                 {"range_km", m.range_km},
                 {"dm_dh_mrad_per_km", m.rejection.empty() ? json(m.dm_dh_mrad_per_km) : json(nullptr)},
                 {"weight", m.weight},
                 {"information_fraction", m.information_fraction},
                 {"rejection", m.rejection.empty() ? json(nullptr) : json(m.rejection)}});
        }
        const auto sol = [](const Solution& x) {
            return json{{"h_km", x.h_km},
                        {"bias_mrad", x.bias_mrad},
                        {"sigma_h_km", x.sigma_h_km},
                        {"sigma_bias_mrad", x.sigma_bias_mrad},
                        {"rho", x.rho},
                        {"covariance", matrix_json(x.covariance)}};
        };
        solutions.push_back(
            {{"batch", s.batch},
             {"method", static_cast<int>(s.method)},
             {"apriori", s.apriori ? sol(*s.apriori) : json(nullptr)},
             {"planned", s.planned ? sol(*s.planned) : json(nullptr)},
             {"failure", s.failure ? json(*s.failure) : json(nullptr)},
             {"parameters", s.parameters},
             {"apriori_sigmas", vector_json(s.apriori_sigmas)},
             {"planned_sigmas", s.planned ? vector_json(s.planned_sigmas) : json(nullptr)},
             {"planned_covariance", s.planned ? matrix_json(s.planned_covariance) : json(nullptr)},
             {"marks", marks}});
    }
    return json{{"version", version()}, {"source", plan.source}, {"solutions", solutions}}.dump(1) + "\n";
}

}  // namespace starhorizon
