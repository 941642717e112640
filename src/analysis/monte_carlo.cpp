// The Monte Carlo (monte_carlo.hpp): N simulated decks of a scenario, each estimated, and the
// consistency statistics of their errors.

#include "starhorizon/analysis/monte_carlo.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <system_error>
#include <thread>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <boost/math/distributions/chi_squared.hpp>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "util/normal_random.hpp"

namespace starhorizon {

namespace {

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
    // Method 1's observations on the nominal geometry at the batch's own a priori h, the same in
    // every run: computed once (the estimator's geometry is the nominal one in every run).
    std::shared_ptr<const estimation::ObservationsAtAltitude> prefit;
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
        s.mean_error_h_km = mean.x();
        s.mean_error_bias_mrad = mean.y();
        s.formal_covariance = formal_sum / count;
        s.sample_covariance = 0.5 * (m2 + m2.transpose()) / (count - 1.0);
        s.standard_error_h_km = std::sqrt(s.sample_covariance(0, 0) / count);
        s.standard_error_bias_mrad = std::sqrt(s.sample_covariance(1, 1) / count);
        s.nees_mean = nees_sum / count;
        s.nees_lower = chi_square_quantile(2.0 * count, 0.025) / count;
        s.nees_upper = chi_square_quantile(2.0 * count, 0.975) / count;
        s.inside = {inside[0] / count, inside[1] / count, inside[2] / count};
        const auto share = [](double k) { return 1.0 - std::exp(-0.5 * k * k); };  // chi-square(2) CDF at k^2
        s.expected = {share(1.0), share(2.0), share(3.0)};
        return s;
    }
};

}  // namespace

bool MonteCarloSolution::consistent() const {
    return nees_mean >= nees_lower && nees_mean <= nees_upper &&
           std::fabs(mean_error_h_km) < 3.0 * standard_error_h_km &&
           std::fabs(mean_error_bias_mrad) < 3.0 * standard_error_bias_mrad;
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
        m.estimator_reference =
            settings.estimator_reference ? *settings.estimator_reference : m.truth_reference;
        const deck::TimeSpan span = deck::batch_span(batch);
        m.first_tt_s = span.first_tt_s;
        m.last_tt_s = span.last_tt_s;
        m.marks = batch_geometry(deck, batch, env, options.predictor, all_stars);
        m.true_h_km = scenario.batches[b].true_h_km;
        m.true_bias_mrad = scenario.batches[b].true_bias_mrad;
        m.noise_mrad = scenario.batches[b].noise_mrad;
        m.machine_marks = scenario.batches[b].machine_marks;
        m.methods = batch_methods(batch);
        if (!batch.apriori.from_previous &&
            std::find(m.methods.begin(), m.methods.end(), Method::trunnion) != m.methods.end()) {
            std::vector<MarkInput> nominal;
            nominal.reserve(m.marks.size());
            for (const MarkGeometry& g : m.marks) nominal.push_back(g.input);
            const estimation::StarHorizonModel model(m.estimator_reference, std::move(nominal),
                                                     Method::trunnion,
                                                     mc_settings(batch, Method::trunnion).newton);
            m.prefit = std::make_shared<const estimation::ObservationsAtAltitude>(
                model.observations_at(batch.apriori.h_km));
        }
        models.push_back(std::move(m));
    }

    // With a dispersed vector the NEES uses the consider covariance at the nominal trajectory.
    std::vector<std::optional<Eigen::Matrix2d>> consider;
    if (disp.vector) {
        const ProcessResult nominal_result = process_deck(deck, all_stars, options);
        for (const auto& run : nominal_result.batches) {
            for (const auto& est : run.solutions) {
                consider.push_back(est.consider
                                       ? std::optional<Eigen::Matrix2d>(est.consider->with_vector.covariance)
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
        std::vector<MethodSolution> previous;  // the previous batch's solutions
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
            if (true_vector)
                truth_csm.emplace(*true_vector, m.first_tt_s, m.last_tt_s, env, options.predictor);
            std::vector<MarkInput> inputs;
            inputs.reserve(m.marks.size());
            bool ok = true;
            for (const MarkGeometry& g : m.marks) {
                MarkInput in = g.input;
                const geometry::Sighting truth =
                    truth_csm ? sighting_along(g, *truth_csm, m.batch->body) : g.input.sighting;
                try {
                    const geometry::ComputedObservation obs =
                        geometry::computed_observation_method1(m.truth_reference, h, bias * 1e-3, truth);
                    in.measured_rad = obs.m_rad + m.noise_mrad * 1e-3 * normal();
                    if (m.machine_marks) {
                        in.measured_rad =
                            geometry::cdu::trunnion_rad(geometry::cdu::trunnion_counts(in.measured_rad));
                    }
                    // The sextant on the true horizon seen from the true position (geometric line).
                    in.u_landmark = (obs.r_horizon_km - truth.r_vehicle_km).normalized();
                } catch (const Error&) {
                    ok = false;
                }
                inputs.push_back(in);
            }
            std::vector<MethodSolution> solutions;
            for (const Method method : m.methods) {
                RunOutcome& out = row[slot++];
                out = RunOutcome{};
                if (!ok || (m.batch->apriori.from_previous && previous.empty())) continue;
                const Apriori apriori = batch_apriori(*m.batch, previous);
                StarHorizonEstimator estimator(m.estimator_reference, inputs, mc_settings(*m.batch, method));
                if (method == Method::trunnion && m.prefit) estimator.share_observations(m.prefit);
                const EstimateResult est = estimator.run(apriori);
                if (!est.ok()) continue;
                const Solution& s = est.final_iteration().solution;
                out.ok = true;
                out.error = Eigen::Vector2d(s.h_km - h, s.bias_mrad - bias);
                out.covariance = s.covariance;
                solutions.push_back({method, s});
            }
            previous = solutions;
        }
    };

    // The runs go in rounds of at most `round_runs`: the threads share a round's runs, then the
    // calling thread folds its outcomes into the statistics in run order. The sums are the same
    // whatever the threads, and memory does not grow with the run count.
    const int wanted = settings.threads > 0
                           ? settings.threads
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
    result.truth_dispersion = disp.truth == ScenarioDispersions::Truth::fixed ? "fixed truth"
                              : disp.truth == ScenarioDispersions::Truth::apriori
                                  ? "truth drawn from the a priori N(x0, B0)"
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

}  // namespace starhorizon
