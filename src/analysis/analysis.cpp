// Monte Carlo consistency and sighting-plan covariance.

#include "starhorizon/analysis/analysis.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <mutex>
#include <system_error>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <boost/math/distributions/chi_squared.hpp>
#include <nlohmann/json.hpp>

#include "util/normal_random.hpp"
#include "starhorizon/astro/time.hpp"
#include "starhorizon/constants.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/output/report.hpp"
#include "starhorizon/starhorizon.hpp"
#include "util/text.hpp"

namespace starhorizon {

namespace {

using nlohmann::json;

// A Monte Carlo needs only x and P: the final residuals are not evaluated (unless editing).
EstimatorSettings mc_settings(const deck::Batch& batch, Method method) {
    EstimatorSettings s = batch_estimator_settings(batch, method);
    s.evaluate_final_residuals = false;
    return s;
}

// ---------------------------------------------------------------------------------------------
// Monte Carlo

struct BatchModel {
    const deck::Batch* batch = nullptr;
    geometry::Ellipsoid truth_reference{1.0, 1.0, 1.0};
    geometry::Ellipsoid estimator_reference{1.0, 1.0, 1.0};
    std::vector<MarkGeometry> marks;  // the nominal trajectory's geometry
    double first_tt_s = 0.0, last_tt_s = 0.0;
    double true_h_km = 0.0, true_bias_mrad = 0.0, noise_mrad = 0.0;
    bool machine_marks = false;  // readings rounded to trunnion CDU counts, as the deck would carry them
    std::vector<Method> methods;
};

struct RunOutcome {
    bool ok = false;
    Eigen::Vector2d error = Eigen::Vector2d::Zero();
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
};

double chi_square_quantile(double dof, double p) {
    return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

// The statistics of one batch and method, accumulated run by run (Welford's update for the
// mean and the sample covariance), so that no run is kept.
struct StreamingStatistics {
    std::optional<Eigen::Matrix2d> consider;  // with a dispersed vector: the NEES's covariance
    int n = 0;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Matrix2d m2 = Eigen::Matrix2d::Zero();  // sum (e - mean)(e - mean)'
    Eigen::Matrix2d formal_sum = Eigen::Matrix2d::Zero();
    double nees_sum = 0.0;
    std::array<int, 3> inside{};

    void add(const RunOutcome& o) {
        if (!o.ok) return;
        ++n;
        const Eigen::Vector2d d = o.error - mean;
        mean += d / n;
        m2 += d * (o.error - mean).transpose();
        formal_sum += o.covariance;
        const Eigen::Matrix2d& p = consider ? *consider : o.covariance;
        const double nees = o.error.dot(p.inverse() * o.error);
        nees_sum += nees;
        for (int k = 0; k < 3; ++k) inside[static_cast<std::size_t>(k)] += nees <= (k + 1) * (k + 1);
    }

    [[nodiscard]] MonteCarloSolution solution(int runs) const {
        MonteCarloSolution s;
        s.consider_covariance = consider;
        s.runs = n;
        s.failed = runs - n;
        if (n < 2) return s;
        const double count = n;
        s.mean_error = mean;
        s.formal_covariance = formal_sum / count;
        s.sample_covariance = 0.5 * (m2 + m2.transpose()) / (count - 1.0);
        s.standard_error = (s.sample_covariance.diagonal() / count).cwiseSqrt();
        s.nees_mean = nees_sum / count;
        s.nees_lower = chi_square_quantile(2.0 * count, 0.025) / count;
        s.nees_upper = chi_square_quantile(2.0 * count, 0.975) / count;
        for (int k = 0; k < 3; ++k) {
            s.inside[static_cast<std::size_t>(k)] = inside[static_cast<std::size_t>(k)] / count;
            s.expected[static_cast<std::size_t>(k)] = 1.0 - std::exp(-0.5 * (k + 1) * (k + 1));
        }
        return s;
    }
};

}  // namespace

bool MonteCarloSolution::consistent() const {
    return nees_mean >= nees_lower && nees_mean <= nees_upper && std::fabs(mean_error.x()) < 3.0 * standard_error.x() &&
           std::fabs(mean_error.y()) < 3.0 * standard_error.y();
}

MonteCarloResult monte_carlo(const Scenario& scenario, const MonteCarloSettings& settings,
                             const astro::StarCatalog& catalog, const ProcessOptions& options) {
    if (settings.runs < 2) throw Error(ErrorCode::invalid_argument, "a Monte Carlo needs at least 2 runs");
    const ScenarioDispersions& disp = scenario.dispersions;

    // The nominal deck: the scenario without noise, its geometry on the nominal trajectory.
    Scenario nominal = scenario;
    for (auto& b : nominal.batches) b.noise_mrad = 0.0;
    const Simulation sim = simulate(nominal, 1, catalog, options);
    const deck::Deck& deck = sim.deck;
    const astro::StarCatalog all_stars = deck::catalog_with_user_stars(catalog, deck);
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    const astro::CsmVector vector = deck_vector(deck);

    std::vector<BatchModel> models;
    for (std::size_t b = 0; b < deck.batches.size(); ++b) {
        const deck::Batch& batch = deck.batches[b];
        BatchModel m;
        m.batch = &batch;
        m.truth_reference = batch_reference(batch);
        m.estimator_reference = settings.estimator_reference ? *settings.estimator_reference : m.truth_reference;
        m.first_tt_s = batch.marks.front().time.tt_s;
        m.last_tt_s = batch.marks.back().time.tt_s;
        const astro::CsmEphemeris csm(vector, m.first_tt_s, m.last_tt_s, env, options.predictor);
        for (const auto& mark : batch.marks) m.marks.push_back(mark_geometry(deck, batch, mark, csm, all_stars));
        m.true_h_km = scenario.batches[b].true_h_km;
        m.true_bias_mrad = scenario.batches[b].true_bias_mrad;
        m.noise_mrad = scenario.batches[b].noise_mrad;
        m.machine_marks = scenario.batches[b].machine_marks;
        m.methods = batch_methods(batch);
        models.push_back(std::move(m));
    }

    // With a dispersed vector the NEES uses the consider covariance at the nominal trajectory.
    std::vector<std::optional<Eigen::Matrix2d>> consider;
    if (disp.vector) {
        const ProcessResult nominal_result = process_deck(deck, all_stars, options);
        for (const auto& run : nominal_result.batches) {
            for (const auto& est : run.solutions) {
                consider.push_back(est.consider ? std::optional<Eigen::Matrix2d>(est.consider->with_vector.covariance)
                                                : std::nullopt);
            }
        }
    }
    Eigen::Matrix<double, 6, 6> vector_root = Eigen::Matrix<double, 6, 6>::Zero();
    if (disp.vector) {
        // A square root of the (semi-definite) covariance: L = V sqrt(D).
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(*deck.vector_covariance);
        vector_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    }
    Eigen::Matrix2d truth_root = Eigen::Matrix2d::Zero();  // for Truth::apriori
    if (disp.truth == ScenarioDispersions::Truth::apriori) {
        const Eigen::Matrix2d b0 = apriori_covariance(apriori_from_card(deck.batches.front().apriori));
        const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(b0);
        truth_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
    }

    std::size_t slots = 0;
    for (const auto& m : models) slots += m.methods.size();
    // One run into its row of outcomes (a slot a batch and method).
    const auto one_run = [&](int r, std::vector<RunOutcome>& row) {
        detail::StandardNormal normal(settings.seed, static_cast<std::uint64_t>(r));
        Eigen::Vector2d truth_offset(normal(), normal());
        Eigen::Matrix<double, 6, 1> vector_offset;
        for (int k = 0; k < 6; ++k) vector_offset(k) = normal();
        if (disp.truth == ScenarioDispersions::Truth::apriori) truth_offset = truth_root * truth_offset;
        std::optional<astro::CsmVector> true_vector;
        if (disp.vector) {
            true_vector = vector;
            const Eigen::Matrix<double, 6, 1> dx = vector_root * vector_offset;
            true_vector->brcs.r_km += dx.head<3>();
            true_vector->brcs.v_km_s += dx.tail<3>();
        }
        std::vector<std::pair<Method, Solution>> previous;  // the previous batch's solutions
        std::size_t slot = 0;
        for (const BatchModel& m : models) {
            double h = m.true_h_km, bias = m.true_bias_mrad;
            if (disp.truth == ScenarioDispersions::Truth::apriori) {
                h = m.batch->apriori.h_km + truth_offset.x();
                bias = m.batch->apriori.bias_mrad + truth_offset.y();
                if (m.batch->apriori.from_previous) {  // the first batch's draw holds for the run
                    h = deck.batches.front().apriori.h_km + truth_offset.x();
                    bias = deck.batches.front().apriori.bias_mrad + truth_offset.y();
                }
            } else if (disp.truth == ScenarioDispersions::Truth::sigmas) {
                h += disp.sigma_h_km * truth_offset.x();
                bias += disp.sigma_bias_mrad * truth_offset.y();
            }
            std::optional<astro::CsmEphemeris> truth_csm;
            if (true_vector) truth_csm.emplace(*true_vector, m.first_tt_s, m.last_tt_s, env, options.predictor);
            std::vector<MarkInput> inputs;
            bool ok = true;
            for (const MarkGeometry& g : m.marks) {
                MarkInput in = g.input;
                geometry::Sighting truth = g.input.sighting;
                if (truth_csm) {
                    const astro::StateVector s = truth_csm->state_brcs(m.batch->body, g.tt_s);
                    truth.r_vehicle_km = g.body_fixed_from_brcs * s.r_km;
                    truth.v_vehicle_km_s = g.body_fixed_from_brcs * s.v_km_s;
                }
                try {
                    const geometry::ComputedObservation obs =
                        geometry::computed_observation_method1(m.truth_reference, h, bias * 1e-3, truth);
                    in.measured_rad = obs.m_rad + m.noise_mrad * 1e-3 * normal();
                    if (m.machine_marks) {
                        in.measured_rad = geometry::cdu::trunnion_rad(geometry::cdu::trunnion_counts(in.measured_rad));
                    }
                    // The sextant on the true horizon seen from the true position (geometric line).
                    in.u_landmark = (obs.r_horizon_km - truth.r_vehicle_km).normalized();
                } catch (const Error&) {
                    ok = false;
                }
                inputs.push_back(in);
            }
            std::vector<std::pair<Method, Solution>> solutions;
            for (const Method method : m.methods) {
                RunOutcome& out = row[slot++];
                out = RunOutcome{};
                if (!ok || (m.batch->apriori.from_previous && previous.empty())) continue;
                const Apriori apriori = batch_apriori(*m.batch, previous);
                const EstimateResult est =
                    StarHorizonEstimator(m.estimator_reference, inputs, mc_settings(*m.batch, method)).run(apriori);
                if (!est.ok()) continue;
                const Solution& s = est.final_iteration().solution;
                out.ok = true;
                out.error = Eigen::Vector2d(s.h_km - h, s.bias_mrad - bias);
                out.covariance = s.covariance;
                solutions.emplace_back(method, s);
            }
            previous = solutions;
        }
    };

    // The runs go in rounds of at most `round_runs`: the threads share a round's runs, then the
    // calling thread folds its outcomes into the statistics in run order. The sums are the same
    // whatever the threads, and memory does not grow with the run count.
    const int wanted = settings.threads > 0 ? settings.threads
                                            : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
    constexpr int round_runs = 4096;
    std::vector<std::vector<RunOutcome>> rows(static_cast<std::size_t>(std::min(settings.runs, round_runs)),
                                              std::vector<RunOutcome>(slots));
    std::vector<StreamingStatistics> statistics(slots);
    for (std::size_t slot = 0; slot < slots; ++slot) {
        if (disp.vector && slot < consider.size()) statistics[slot].consider = consider[slot];
    }
    std::atomic<int> done{0};
    int threads_used = 1;
    auto last_progress = std::chrono::steady_clock::now();
    for (int begin = 0; begin < settings.runs; begin += round_runs) {
        const int end = std::min(settings.runs, begin + round_runs);
        std::atomic<int> next{begin};
        std::atomic<bool> failed{false};
        std::mutex error_mutex;
        std::string error;
        const auto work = [&](bool caller) {
            try {
                for (int r = next++; r < end && !failed; r = next++) {
                    one_run(r, rows[static_cast<std::size_t>(r - begin)]);
                    ++done;
                    // The calling thread works too, and says how far it has come.
                    if (caller && settings.progress &&
                        std::chrono::steady_clock::now() - last_progress > std::chrono::milliseconds(500)) {
                        settings.progress(done.load(), settings.runs);
                        last_progress = std::chrono::steady_clock::now();
                    }
                }
            } catch (const std::exception& e) {
                const std::lock_guard<std::mutex> lock(error_mutex);
                if (error.empty()) error = e.what();
                failed = true;
            }
        };
        std::vector<std::thread> pool;
        for (int t = 1; t < wanted; ++t) {
            try {
                pool.emplace_back(work, false);
            } catch (const std::system_error&) {
                break;  // the system starts no more threads: the ones started share the runs
            }
        }
        threads_used = std::max(threads_used, 1 + static_cast<int>(pool.size()));
        work(true);
        for (auto& th : pool) th.join();
        if (!error.empty()) throw Error(ErrorCode::bad_input, "Monte Carlo run failed: " + error);
        for (int r = begin; r < end; ++r) {
            const std::vector<RunOutcome>& row = rows[static_cast<std::size_t>(r - begin)];
            for (std::size_t slot = 0; slot < slots; ++slot) statistics[slot].add(row[slot]);
        }
    }

    MonteCarloResult result;
    result.scenario = scenario.source;
    result.runs = settings.runs;
    result.threads = threads_used;
    result.seed = settings.seed;
    result.vector_dispersed = disp.vector;
    result.truth_dispersion = disp.truth == ScenarioDispersions::Truth::fixed     ? "fixed truth"
                              : disp.truth == ScenarioDispersions::Truth::apriori ? "truth drawn from the a priori N(x0, B0)"
                                                                                  : "truth dispersed by sigmas";
    std::size_t slot = 0;
    for (const BatchModel& model : models) {
        for (const Method method : model.methods) {
            MonteCarloSolution s = statistics[slot].solution(settings.runs);
            s.batch = model.batch->name;
            s.method = method;
            result.solutions.push_back(s);
            ++slot;
        }
    }
    return result;
}

namespace {

double rho_of(const Eigen::Matrix2d& c) {
    const double d = std::sqrt(c(0, 0) * c(1, 1));
    return d > 0.0 ? c(0, 1) / d : 0.0;
}

json matrix_json(const Eigen::Matrix2d& m) {
    return json::array({json::array({m(0, 0), m(0, 1)}), json::array({m(1, 0), m(1, 1)})});
}

}  // namespace

std::string format_monte_carlo(const MonteCarloResult& r) {
    std::ostringstream out;
    out << "STARHORIZON " << version() << "   MONTE CARLO   " << r.scenario << "\n"
        << text::format("  %d RUNS, SEED %llu, %d THREADS; %s%s\n", r.runs, static_cast<unsigned long long>(r.seed),
                         r.threads, r.truth_dispersion.c_str(),
                         r.vector_dispersed ? "; CSM VECTOR DISPERSED WITH ITS COVARIANCE (NEES ON THE CONSIDER COVARIANCE)"
                                            : "");
    for (const MonteCarloSolution& s : r.solutions) {
        out << "\n"
            << text::format("BATCH %s   METHOD %d   %d RUNS (%d FAILED)\n", s.batch.c_str(), static_cast<int>(s.method),
                             s.runs, s.failed);
        if (s.runs < 2) continue;
        out << "                                  H (KM)                BT (MRAD)         RHO\n";
        out << text::format("  MEAN ERROR (+- 1 S.E.)  %9.5f +- %8.5f    %9.6f +- %8.6f\n", s.mean_error.x(),
                             s.standard_error.x(), s.mean_error.y(), s.standard_error.y());
        const auto sigmas = [&](const char* label, const Eigen::Matrix2d& c) {
            out << text::format("  %-22s  %9.5f                %9.6f            %8.4f\n", label, std::sqrt(c(0, 0)),
                                 std::sqrt(c(1, 1)), rho_of(c));
        };
        sigmas("SAMPLE SIGMA", s.sample_covariance);
        sigmas("FORMAL SIGMA (MEAN P)", s.formal_covariance);
        if (s.consider_covariance) sigmas("CONSIDER SIGMA", *s.consider_covariance);
        out << text::format("  NEES MEAN %.4f   95 %% BOUNDS [%.4f, %.4f]   %s\n", s.nees_mean, s.nees_lower,
                             s.nees_upper, s.consistent() ? "CONSISTENT" : "NOT CONSISTENT");
        out << text::format("  INSIDE THE 1-, 2-, 3-SIGMA ELLIPSES  %5.1f %%  %5.1f %%  %5.1f %%   (EXPECTED %4.1f %%  %4.1f %%  %4.1f %%)\n",
                             100 * s.inside[0], 100 * s.inside[1], 100 * s.inside[2], 100 * s.expected[0],
                             100 * s.expected[1], 100 * s.expected[2]);
    }
    return out.str();
}

std::string monte_carlo_json(const MonteCarloResult& r) {
    json solutions = json::array();
    for (const MonteCarloSolution& s : r.solutions) {
        solutions.push_back({{"batch", s.batch},
                             {"method", static_cast<int>(s.method)},
                             {"runs", s.runs},
                             {"failed", s.failed},
                             {"mean_error_h_km", s.mean_error.x()},
                             {"mean_error_bias_mrad", s.mean_error.y()},
                             {"standard_error_h_km", s.standard_error.x()},
                             {"standard_error_bias_mrad", s.standard_error.y()},
                             {"sample_covariance", matrix_json(s.sample_covariance)},
                             {"formal_covariance", matrix_json(s.formal_covariance)},
                             {"consider_covariance", s.consider_covariance ? matrix_json(*s.consider_covariance) : json(nullptr)},
                             {"nees_mean", s.nees_mean},
                             {"nees_bounds_95", {s.nees_lower, s.nees_upper}},
                             {"inside_sigma_ellipses", {s.inside[0], s.inside[1], s.inside[2]}},
                             {"expected_inside", {s.expected[0], s.expected[1], s.expected[2]}},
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

// ---------------------------------------------------------------------------------------------
// Plans

PlanResult plan_deck(const deck::Deck& deck, const astro::StarCatalog& catalog, const ProcessOptions& options) {
    PlanResult plan;
    plan.source = deck.source;
    const astro::StarCatalog all_stars = deck::catalog_with_user_stars(catalog, deck);
    const astro::PredictorEnvironment env = deck_environment(deck, options);
    const astro::CsmVector vector = deck_vector(deck);
    std::vector<std::pair<Method, Solution>> previous;  // the previous batch's planned solutions
    for (const deck::Batch& batch : deck.batches) {
        std::vector<MarkGeometry> marks;
        std::vector<MarkInput> inputs;
        std::vector<PlannedSolution> current;
        try {
            const astro::CsmEphemeris csm(vector, batch.marks.front().time.tt_s, batch.marks.back().time.tt_s, env,
                                          options.predictor);
            for (const auto& mark : batch.marks) {
                marks.push_back(mark_geometry(deck, batch, mark, csm, all_stars));
                inputs.push_back(marks.back().input);
            }
        } catch (const Error& e) {
            // As the processor: a batch that cannot be predicted is not planned, and says why.
            for (const Method method : batch_methods(batch)) {
                PlannedSolution ps;
                ps.batch = batch.name;
                ps.method = method;
                ps.failure = std::string("the batch could not be processed: ") + e.what();
                current.push_back(ps);
            }
            plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
            previous.clear();
            continue;
        }
        for (const Method method : batch_methods(batch)) {
            PlannedSolution ps;
            ps.batch = batch.name;
            ps.method = method;
            Apriori apriori;
            try {
                apriori = batch_apriori(batch, previous);
            } catch (const Error& e) {
                ps.failure = e.what();
                current.push_back(ps);
                continue;
            }
            ps.apriori = Solution{apriori.h_km, apriori.bias_mrad, apriori_covariance(apriori), apriori.sigma_h_km,
                                  apriori.sigma_bias_mrad, apriori.rho};
            // The estimator's normal equations at x0, and its singularity test.
            const StarHorizonEstimator estimator(batch_reference(batch), inputs, batch_estimator_settings(batch, method));
            const std::vector<ObservationResult> obs = estimator.evaluate(apriori.h_km, apriori.bias_mrad);
            const estimation::Prior<2> prior = prior_of(apriori);
            const std::optional<Eigen::Matrix2d> inverse = estimation::invert_normal(
                estimation::normal_equations(obs, prior, prior.x0).normal, estimation::EstimatorSettings{}.min_reciprocal_condition);
            const Eigen::Matrix2d p = inverse ? *inverse : Eigen::Matrix2d::Zero();
            if (!inverse) {
                ps.failure = "the normal matrix is singular: h and bT are not separable from these sightings; give a priori sigmas";
            } else {
                ps.planned = make_solution(apriori.h_km, apriori.bias_mrad, p);
            }
            for (std::size_t j = 0; j < obs.size(); ++j) {
                PlannedMark m;
                m.card = marks[j].card;
                m.tt_s = marks[j].tt_s;
                m.star = marks[j].star_code.empty() ? marks[j].star_name : marks[j].star_code;
                m.star_name = marks[j].star_name;
                m.horizon = marks[j].horizon;
                m.range_km = marks[j].csm_brcs.r_km.norm();
                m.rejection = obs[j].rejection;
                m.weight = obs[j].weight;
                if (obs[j].evaluated()) {
                    m.dm_dh_mrad_per_km = dm_dh_mrad_per_km(obs[j]);
                    const Eigen::Vector2d a = obs[j].partials.transpose();
                    // det(N - w a a') = det N (1 - w a' P a): the fraction of det P the mark removes.
                    if (ps.planned && obs[j].used) m.information_fraction = obs[j].weight * a.dot(p * a);
                }
                ps.marks.push_back(m);
            }
            current.push_back(ps);
        }
        plan.solutions.insert(plan.solutions.end(), current.begin(), current.end());
        previous.clear();
        for (const auto& p : current) {
            if (p.planned) previous.emplace_back(p.method, *p.planned);
        }
    }
    return plan;
}

PlanResult plan_scenario(const Scenario& scenario, const astro::StarCatalog& catalog, const ProcessOptions& options) {
    Scenario quiet = scenario;
    for (auto& b : quiet.batches) b.noise_mrad = 0.0;
    // Through its cards, so that each planned mark has the card it would have in the deck.
    const deck::Deck simulated = simulate(quiet, 1, catalog, options).deck;
    PlanResult plan = plan_deck(deck::read_deck(deck::write_deck(simulated), simulated.source, catalog), catalog, options);
    plan.source = scenario.source;
    return plan;
}

std::string format_plan(const PlanResult& plan) {
    std::ostringstream out;
    out << "STARHORIZON " << version() << "   SIGHTING PLAN   " << plan.source << "\n"
        << "  A POSTERIORI COVARIANCE FROM THE PLANNED MARKS ALONE (PARTIALS AT THE A PRIORI; NO MEASUREMENT)\n";
    for (const PlannedSolution& s : plan.solutions) {
        out << "\n" << text::format("BATCH %s   METHOD %d\n", s.batch.c_str(), static_cast<int>(s.method));
        out << "                 SIG H (KM)  SIG BT (MRAD)       RHO\n";
        if (s.apriori) {
            out << text::format("  A PRIORI      %11.4f %14.6f %9.5f\n", s.apriori->sigma_h_km, s.apriori->sigma_bias_mrad,
                                 s.apriori->rho);
        }
        if (s.failure) {
            out << "  NO PLAN: " << *s.failure << "\n";
            continue;
        }
        out << text::format("  PLANNED       %11.4f %14.6f %9.5f\n", s.planned->sigma_h_km, s.planned->sigma_bias_mrad,
                             s.planned->rho);
        out << "\n  CARD  TIME (UTC)                   STAR               N/F  RANGE (KM)  DM/DH (MRAD/KM)  INFORMATION (DROP IN DET P)\n";
        for (const PlannedMark& m : s.marks) {
            const std::string star = m.star == m.star_name ? m.star : m.star + " " + m.star_name;
            std::string line = text::format("  %4d  %-27s  %-18s %s  %11.1f ", m.card, astro::format_utc(m.tt_s).c_str(),
                                             star.c_str(), (std::string(" ") + geometry::to_string(m.horizon) + " ").c_str(),
                                             m.range_km);
            if (!m.rejection.empty()) {
                line += " REJECTED: " + m.rejection;
            } else {
                const int bar = static_cast<int>(std::lround(20.0 * m.information_fraction));
                line += text::format(" %15.8f  %6.2f %% %s", m.dm_dh_mrad_per_km, 100.0 * m.information_fraction,
                                      std::string(static_cast<std::size_t>(std::clamp(bar, 0, 20)), '*').c_str());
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
            marks.push_back({{"card", m.card},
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
        solutions.push_back({{"batch", s.batch},
                             {"method", static_cast<int>(s.method)},
                             {"apriori", s.apriori ? sol(*s.apriori) : json(nullptr)},
                             {"planned", s.planned ? sol(*s.planned) : json(nullptr)},
                             {"failure", s.failure ? json(*s.failure) : json(nullptr)},
                             {"marks", marks}});
    }
    return json{{"version", version()}, {"source", plan.source}, {"solutions", solutions}}.dump(1) + "\n";
}

}  // namespace starhorizon
