// The Monte Carlo (monte_carlo.hpp): N simulated decks of a scenario, each estimated, and the
// consistency statistics of their errors.

#include "starhorizon/analysis/monte_carlo.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <new>
#include <system_error>
#include <thread>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/special_functions/gamma.hpp>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "util/normal_random.hpp"

namespace starhorizon::analysis {

namespace {

using processing::BatchCarry;
using processing::BatchGeometry;
using processing::BatchProblem;
using processing::MarkGeometry;
using processing::MarkReading;
using processing::Solution;
using processing::State;

// A batch of the scenario as every run sees it: its nominal geometry (along the deck's vector),
// the truth behind its marks, and what the runs' problems share.
struct BatchModel {
    std::shared_ptr<const BatchGeometry> geometry;
    geometry::Ellipsoid truth_reference{1.0, 1.0, 1.0};
    double first_tt_s = 0.0, last_tt_s = 0.0;  // the marks' span (the truth's trajectory)
    double true_h_km = 0.0, true_bias_mrad = 0.0, noise_mrad = 0.0;
    bool machine_marks = false;  // readings rounded to trunnion CDU counts, as the deck would carry them
    std::size_t methods = 0;
    // The nominal problem's computations every run from the same a priori repeats (a batch that
    // does not take its a priori from the one before it).
    std::shared_ptr<const processing::SharedComputations> shared;
};

// A run's estimate of one batch and method: its error (estimate - truth) and covariance over the
// solved parameters.
using RunOutcome = MonteCarloOutcome;

double chi_square_quantile(double dof, double p) {
    return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

// The statistics of one batch and method, accumulated run by run (Welford's update for the
// mean and the sample covariance), so that no run is kept.
struct StreamingStatistics {
    std::optional<Eigen::MatrixXd> consider;  // with a dispersed vector: the NEES's covariance
    int n = 0;
    Eigen::VectorXd mean;
    Eigen::MatrixXd m2;  // sum (e - mean)(e - mean)'
    Eigen::MatrixXd formal_sum;
    double nees_sum = 0.0;
    std::array<int, 3> inside{};
    bool editing = false;
    long long edited_sum = 0;
    int edited_max = 0, runs_with_edits = 0;

    void add(const MonteCarloOutcome& o) {
        if (!o.ok) return;
        edited_sum += o.edited;
        edited_max = std::max(edited_max, o.edited);
        runs_with_edits += o.edited > 0 ? 1 : 0;
        if (n == 0) {
            const Eigen::Index d = o.error.size();
            mean = Eigen::VectorXd::Zero(d);
            m2 = Eigen::MatrixXd::Zero(d, d);
            formal_sum = Eigen::MatrixXd::Zero(d, d);
        }
        ++n;
        const Eigen::VectorXd d = o.error - mean;
        mean += d / n;
        m2 += d * (o.error - mean).transpose();
        formal_sum += o.covariance;
        const Eigen::MatrixXd& p = consider ? *consider : o.covariance;
        const double nees = o.error.dot(p.inverse() * o.error);
        nees_sum += nees;
        for (int k = 0; k < 3; ++k) inside[static_cast<std::size_t>(k)] += nees <= (k + 1) * (k + 1);
    }

    // The statistics; `parameters` the solved parameters' names, in the state's order.
    [[nodiscard]] MonteCarloSolution solution(int runs, const std::vector<std::string>& parameters) const {
        MonteCarloSolution s;
        s.parameters = parameters;
        s.consider_covariance = consider;
        s.runs = n;
        s.failed = runs - n;
        s.editing = editing;
        s.edited_max = edited_max;
        s.runs_with_edits = runs_with_edits;
        if (n > 0) s.edited_mean = static_cast<double>(edited_sum) / n;
        if (n < 2) return s;
        const double count = n;
        const auto dim = static_cast<double>(parameters.size());
        s.mean_error = mean;
        s.formal_covariance = formal_sum / count;
        s.sample_covariance = 0.5 * (m2 + m2.transpose()) / (count - 1.0);
        s.standard_error = (s.sample_covariance.diagonal() / count).cwiseSqrt();
        s.nees_mean = nees_sum / count;
        s.nees_lower = chi_square_quantile(dim * count, 0.25 * MonteCarloSolution::test_level) / count;
        s.nees_upper = chi_square_quantile(dim * count, 1.0 - 0.25 * MonteCarloSolution::test_level) / count;
        // The mean errors together (Hotelling's T^2, chi-square(d) for many runs).
        const Eigen::LDLT<Eigen::MatrixXd> sample(s.sample_covariance);
        if (sample.info() == Eigen::Success && (sample.vectorD().array() > 0.0).all()) {
            s.bias_statistic = count * s.mean_error.dot(sample.solve(s.mean_error));
            s.bias_p = boost::math::gamma_q(0.5 * dim, 0.5 * s.bias_statistic);
        }
        s.inside = {inside[0] / count, inside[1] / count, inside[2] / count};
        // The chi-square(dim) CDF at k^2: 1 - exp(-k^2/2) for two parameters.
        const auto share = [&](double k) {
            return parameters.size() == 2 ? 1.0 - std::exp(-0.5 * k * k)
                                          : boost::math::gamma_p(0.5 * dim, 0.5 * k * k);
        };
        s.expected = {share(1.0), share(2.0), share(3.0)};
        return s;
    }
};

// The marks an estimate's residual editing left out: the last mean-and-sigma (or robust) pass's,
// and one a leave-one-out pass.
int edited_marks(const std::vector<estimation::EditPass>& passes) {
    int edited = 0;
    for (const estimation::EditPass& p : passes) {
        if (p.test == estimation::EditTest::leave_one_out)
            edited += static_cast<int>(p.edited.size());
        else
            edited = static_cast<int>(p.edited.size());
    }
    return edited;
}

}  // namespace

int MonteCarloSolution::index(const std::string& name) const {
    for (std::size_t a = 0; a < parameters.size(); ++a) {
        if (parameters[a] == name) return static_cast<int>(a);
    }
    return -1;
}

bool MonteCarloSolution::consistent() const {
    // No statistics without two successful runs: nothing to be consistent with.
    if (runs < 2) return false;
    return nees_mean >= nees_lower && nees_mean <= nees_upper && bias_p >= 0.5 * test_level;
}

// The Monte Carlo's set-up (the nominal deck, its geometry, the square roots of the dispersions),
// its runs, and the statistics folded so far.
struct MonteCarlo::Impl {
    deck::Scenario scenario;
    MonteCarloSettings settings;
    processing::ProcessOptions options;
    Simulation sim;  // the nominal deck
    astro::PredictorEnvironment env;
    astro::CsmVector vector;
    std::vector<BatchModel> models;
    processing::ProblemOptions problem_options;  // how every run's problems estimate
    Eigen::Matrix<double, 6, 6> vector_root = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix2d truth_root = Eigen::Matrix2d::Zero();  // for Truth::apriori
    std::size_t slots = 0;  // a slot a batch and method, batch order, method 1 first
    std::vector<std::vector<std::string>> slot_parameters;  // the solved parameters' names
    std::vector<StreamingStatistics> statistics;
    int added = 0;  // runs folded so far
    int threads_used = 1;

    Impl(const deck::Scenario& scenario_in, const MonteCarloSettings& settings_in,
         const astro::StarCatalog& catalog, const processing::ProcessOptions& options_in)
        : scenario(scenario_in), settings(settings_in), options(options_in) {
        if (settings.runs < 2)
            throw Error(ErrorCode::invalid_argument, "a Monte Carlo needs at least 2 runs");
        const deck::ScenarioDispersions& disp = scenario.dispersions;

        // The nominal deck: the scenario without noise, its geometry on the nominal trajectory.
        deck::Scenario nominal = scenario;
        for (auto& b : nominal.batches) b.noise_mrad = 0.0;
        sim = simulate(nominal, 1, catalog, options);
        const deck::Deck& deck = sim.deck;
        const astro::StarCatalog all_stars = deck::catalog_with_user_stars(catalog, deck);
        env = processing::deck_environment(deck, options);
        // The run's vector: the deck's (with a trajectory file, the file's at the first batch's epoch).
        vector = deck.batches.empty() ? processing::deck_vector(deck)
                                      : processing::deck_vector(deck, deck.batches.front(), env);
        problem_options.final_residuals = false;  // a Monte Carlo needs only x and P
        problem_options.vector_at = false;
        problem_options.freeze_partials = true;
        problem_options.consider_covariance = false;  // the nominal one, below
        problem_options.estimator_reference = settings.estimator_reference;

        // With a dispersed or carried vector the NEES uses the consider covariance at the nominal
        // trajectory (a batch that solves for the vector has none: its P holds the vector).
        std::optional<processing::ProcessResult> processed;
        if (deck.vector_covariance) processed = processing::process_deck(deck, all_stars, options);
        BatchCarry nominal_carry;
        for (std::size_t b = 0; b < deck.batches.size(); ++b) {
            const deck::Batch& batch = deck.batches[b];
            BatchModel m;
            m.geometry = std::make_shared<const BatchGeometry>(processing::make_batch_geometry(
                deck, b, processing::deck_vector(deck, batch, env), all_stars, env, options.predictor));
            m.truth_reference = processing::batch_reference(batch);
            const deck::TimeSpan span = deck::batch_span(batch);
            m.first_tt_s = span.first_tt_s;
            m.last_tt_s = span.last_tt_s;
            m.true_h_km = scenario.batches[b].true_h_km;
            m.true_bias_mrad = scenario.batches[b].true_bias_mrad;
            m.noise_mrad = scenario.batches[b].noise_mrad;
            m.machine_marks = scenario.batches[b].machine_marks;
            m.methods = processing::batch_methods(batch).size();
            if (!batch.apriori.from_previous) {
                m.shared = BatchProblem(m.geometry, {}, problem_options).share();
            }
            const bool carried =
                processing::start_vector(deck, batch, nominal_carry, env).carried.has_value();
            const processing::BatchRun* nominal_run = processed ? &processed->batches[b] : nullptr;
            for (std::size_t k = 0; k < m.methods; ++k) {
                std::vector<std::string> names;
                for (const auto& parameter : processing::solve_parameters(batch.solve))
                    names.push_back(parameter.name);
                slot_parameters.push_back(names);
                StreamingStatistics st;
                st.editing = batch.edit_k.has_value();
                if (nominal_run && k < nominal_run->solutions.size() && nominal_run->solutions[k].consider &&
                    (disp.vector || carried))
                    st.consider = nominal_run->solutions[k].consider->with_vector.solved_covariance();
                statistics.push_back(st);
                ++slots;
            }
            nominal_carry =
                nominal_run && nominal_run->ok() ? BatchCarry::of(nominal_run->solutions) : BatchCarry{};
            models.push_back(std::move(m));
        }
        if (disp.vector) {
            // A square root of the (semi-definite) covariance: L = V sqrt(D).
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(*deck.vector_covariance);
            vector_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
        }
        if (disp.truth == deck::ScenarioDispersions::Truth::apriori) {
            const deck::AprioriCard& a = deck.batches.front().apriori;
            const Eigen::Matrix2d b0 =
                processing::apriori_covariance({a.h_km, a.bias_mrad, a.sigma_h_km, a.sigma_bias_mrad, a.rho});
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(b0);
            truth_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
        }
    }

    // One run into its row of outcomes.
    void run_one(int r, std::vector<RunOutcome>& row) const {
        const deck::ScenarioDispersions& disp = scenario.dispersions;
        const deck::Deck& deck = sim.deck;
        detail::StandardNormal normal(settings.seed, static_cast<std::uint64_t>(r));
        // The draws in a fixed order: a constructor's arguments are evaluated in an order the
        // language leaves open (GCC took the second first, clang the first: the same seed gave
        // other runs). GCC's order, which the results have always had.
        const double bias_draw = normal();
        const double h_draw = normal();
        Eigen::Vector2d truth_offset(h_draw, bias_draw);
        Eigen::Matrix<double, 6, 1> vector_offset;
        for (int k = 0; k < 6; ++k) vector_offset(k) = normal();
        if (disp.truth == deck::ScenarioDispersions::Truth::apriori) truth_offset = truth_root * truth_offset;
        // The marks are made along the true vector: drawn about the deck's (the a priori's mean)
        // with its covariance when dispersed, else the deck's plus the scenario's
        // true_vector_offset (sim.true_vector), as `simulate` makes them.
        std::optional<astro::CsmVector> true_vector = sim.true_vector;
        if (disp.vector) {
            true_vector = vector;
            const Eigen::Matrix<double, 6, 1> dx = vector_root * vector_offset;
            true_vector->brcs.r_km += dx.head<3>();
            true_vector->brcs.v_km_s += dx.tail<3>();
        }
        BatchCarry previous;  // the previous batch's solutions
        std::size_t slot = 0;
        for (const BatchModel& m : models) {
            const deck::Batch& batch = *m.geometry->batch;
            double h = m.true_h_km, bias = m.true_bias_mrad;
            if (disp.truth == deck::ScenarioDispersions::Truth::apriori) {
                h = batch.apriori.h_km + truth_offset.x();
                bias = batch.apriori.bias_mrad + truth_offset.y();
                if (batch.apriori.from_previous) {  // the first batch's draw holds for the run
                    h = deck.batches.front().apriori.h_km + truth_offset.x();
                    bias = deck.batches.front().apriori.bias_mrad + truth_offset.y();
                }
            } else if (disp.truth == deck::ScenarioDispersions::Truth::sigmas) {
                h += disp.sigma_h_km * truth_offset.x();
                bias += disp.sigma_bias_mrad * truth_offset.y();
            }
            // This run's readings of the marks, made along the true trajectory.
            std::unique_ptr<const astro::CsmTrajectory> truth_csm;
            if (true_vector)
                truth_csm = processing::trajectory_of(*true_vector, m.first_tt_s, m.last_tt_s, env,
                                                      options.predictor);
            const std::vector<MarkGeometry>& marks = *m.geometry->marks;
            std::vector<MarkReading> readings;
            readings.reserve(marks.size());
            bool seen = true;
            for (const MarkGeometry& g : marks) {
                const geometry::Sighting truth =
                    truth_csm ? processing::sighting_along(g, *truth_csm, batch.body) : g.input.sighting;
                try {
                    const SimulatedReading reading = simulated_reading(
                        m.truth_reference, h, bias, truth, [&] { return m.noise_mrad * 1e-3 * normal(); },
                        m.machine_marks);
                    readings.push_back({reading.trunnion_rad, reading.u_landmark});
                } catch (const Error&) {
                    seen = false;
                    readings.push_back({g.input.measured_rad, std::nullopt});
                }
            }
            for (std::size_t k = 0; k < m.methods; ++k) row[slot + k] = RunOutcome{};
            std::vector<Solution> solutions;
            if (seen && !(batch.apriori.from_previous && previous.states.empty())) {
                processing::ProblemOptions o = problem_options;
                o.shared = m.shared;
                const BatchProblem problem(m.geometry, previous, o, readings);
                State truth;
                truth.x << h, bias, astro::stacked((true_vector ? *true_vector : vector).brcs);
                for (std::size_t k = 0; k < problem.methods().size(); ++k) {
                    Solution s = problem.methods()[k].solve();
                    if (!s.ok()) continue;
                    truth.solved = s.state().solved;
                    RunOutcome& out = row[slot + k];
                    out.ok = true;
                    out.error = s.state().solved_values() - truth.solved_values();
                    out.covariance = s.state().solved_covariance();
                    out.edited = edited_marks(s.editing);
                    solutions.push_back(std::move(s));
                }
            }
            slot += m.methods;
            previous = BatchCarry::of(solutions);
        }
    }
};

MonteCarlo::MonteCarlo(const deck::Scenario& scenario, const MonteCarloSettings& settings,
                       const astro::StarCatalog& catalog, const processing::ProcessOptions& options)
    : impl_(std::make_unique<Impl>(scenario, settings, catalog, options)) {}
MonteCarlo::~MonteCarlo() = default;
MonteCarlo::MonteCarlo(MonteCarlo&&) noexcept = default;
MonteCarlo& MonteCarlo::operator=(MonteCarlo&&) noexcept = default;

int MonteCarlo::runs() const {
    return impl_->settings.runs;
}

std::size_t MonteCarlo::slots() const {
    return impl_->slots;
}

std::vector<std::string> MonteCarlo::parameters(std::size_t slot) const {
    if (slot >= impl_->slots) {
        throw Error(ErrorCode::invalid_argument,
                    "Monte Carlo slot " + std::to_string(slot) + " of " + std::to_string(impl_->slots));
    }
    return impl_->slot_parameters[slot];
}

MonteCarloChunk MonteCarlo::run(int begin, int end) const {
    const Impl& m = *impl_;
    const MonteCarloSettings& settings = m.settings;
    if (begin < 0 || end > settings.runs || begin >= end) {
        throw Error(ErrorCode::invalid_argument, "Monte Carlo runs [" + std::to_string(begin) + ", " +
                                                     std::to_string(end) + ") are not within [0, " +
                                                     std::to_string(settings.runs) + ")");
    }
    const int wanted = settings.threads > 0
                           ? settings.threads
                           : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
    std::vector<std::vector<RunOutcome>> rows(static_cast<std::size_t>(end - begin),
                                              std::vector<RunOutcome>(m.slots));
    std::atomic<int> next{begin};
    std::atomic<int> done{0};
    std::atomic<bool> failed{false}, cancelled{false};
    std::mutex error_mutex;
    std::string error;
    std::exception_ptr out_of_memory;
    auto last_progress = std::chrono::steady_clock::now();
    const auto work = [&](bool caller) {
        try {
            for (int r = next++; r < end && !failed; r = next++) {
                if (caller && settings.cancelled && settings.cancelled()) {
                    cancelled = failed = true;
                    break;
                }
                m.run_one(r, rows[static_cast<std::size_t>(r - begin)]);
                ++done;
                // The calling thread works too, and says how far it has come.
                if (caller && settings.progress &&
                    std::chrono::steady_clock::now() - last_progress > std::chrono::milliseconds(500)) {
                    settings.progress(begin + done.load(), settings.runs);
                    last_progress = std::chrono::steady_clock::now();
                }
            }
        } catch (const std::bad_alloc&) {
            const std::lock_guard<std::mutex> lock(error_mutex);
            if (!out_of_memory) out_of_memory = std::current_exception();  // not the scenario's fault
            failed = true;
        } catch (const std::exception& e) {
            const std::lock_guard<std::mutex> lock(error_mutex);
            if (error.empty()) error = e.what();
            failed = true;
        }
    };
    std::vector<std::thread> pool;
    for (int t = 1; t < std::min(wanted, end - begin); ++t) {
        try {
            pool.emplace_back(work, false);
        } catch (const std::system_error&) {
            break;  // the system starts no more threads: the ones started share the runs
        }
    }
    work(true);
    for (auto& th : pool) th.join();
    if (cancelled) throw MonteCarloCancelled();
    if (out_of_memory) std::rethrow_exception(out_of_memory);
    if (!error.empty()) throw Error(ErrorCode::bad_input, "Monte Carlo run failed: " + error);

    MonteCarloChunk chunk;
    chunk.begin = begin;
    chunk.threads = 1 + static_cast<int>(pool.size());
    chunk.outcomes = std::move(rows);
    return chunk;
}

void MonteCarlo::add(const MonteCarloChunk& chunk) {
    Impl& m = *impl_;
    const auto count = static_cast<int>(chunk.outcomes.size());
    if (chunk.begin != m.added || m.added + count > m.settings.runs) {
        throw Error(ErrorCode::invalid_argument, "Monte Carlo chunk of runs [" + std::to_string(chunk.begin) +
                                                     ", " + std::to_string(chunk.begin + count) +
                                                     ") added after runs [0, " + std::to_string(m.added) +
                                                     ") of " + std::to_string(m.settings.runs) +
                                                     ": chunks go in run order, without gaps");
    }
    // The whole chunk is checked before any run of it is folded: a bad chunk folds nothing.
    for (const std::vector<MonteCarloOutcome>& row : chunk.outcomes) {
        if (row.size() != m.slots) {
            throw Error(ErrorCode::invalid_argument, "Monte Carlo chunk row of " +
                                                         std::to_string(row.size()) + " outcomes, expected " +
                                                         std::to_string(m.slots));
        }
        for (std::size_t slot = 0; slot < m.slots; ++slot) {
            const MonteCarloOutcome& o = row[slot];
            const auto d = static_cast<Eigen::Index>(m.slot_parameters[slot].size());
            if (o.ok && (o.error.size() != d || o.covariance.rows() != d || o.covariance.cols() != d)) {
                throw Error(ErrorCode::invalid_argument, "Monte Carlo outcome of slot " +
                                                             std::to_string(slot) + " is not of its " +
                                                             std::to_string(d) + " solved parameters");
            }
        }
    }
    for (const std::vector<MonteCarloOutcome>& row : chunk.outcomes) {
        for (std::size_t slot = 0; slot < m.slots; ++slot) m.statistics[slot].add(row[slot]);
    }
    m.added += count;
    m.threads_used = std::max(m.threads_used, chunk.threads);
}

MonteCarloResult MonteCarlo::result() const {
    const Impl& m = *impl_;
    if (m.added != m.settings.runs) {
        throw Error(ErrorCode::invalid_argument, "Monte Carlo result asked after " + std::to_string(m.added) +
                                                     " of its " + std::to_string(m.settings.runs) + " runs");
    }
    const deck::ScenarioDispersions& disp = m.scenario.dispersions;
    MonteCarloResult result;
    result.scenario = m.scenario.source;
    result.runs = m.settings.runs;
    result.threads = m.threads_used;
    result.seed = m.settings.seed;
    result.vector_dispersed = disp.vector;
    result.truth_dispersion = disp.truth == deck::ScenarioDispersions::Truth::fixed ? "fixed truth"
                              : disp.truth == deck::ScenarioDispersions::Truth::apriori
                                  ? "truth drawn from the a priori N(x0, B0)"
                                  : "truth dispersed by sigmas";
    std::size_t slot = 0;
    for (const BatchModel& model : m.models) {
        for (const processing::Method method : processing::batch_methods(*model.geometry->batch)) {
            MonteCarloSolution s = m.statistics[slot].solution(m.settings.runs, m.slot_parameters[slot]);
            s.batch = model.geometry->batch->name;
            s.method = method;
            if (const int x = s.index("x"); x >= 0 && s.runs >= 2) {
                s.sample_vector_rsw =
                    processing::rsw_covariance(m.vector.brcs, s.sample_covariance.block<6, 6>(x, x));
                s.formal_vector_rsw =
                    processing::rsw_covariance(m.vector.brcs, s.formal_covariance.block<6, 6>(x, x));
            }
            result.solutions.push_back(s);
            ++slot;
        }
    }
    return result;
}

MonteCarloResult monte_carlo(const deck::Scenario& scenario, const MonteCarloSettings& settings,
                             const astro::StarCatalog& catalog, const processing::ProcessOptions& options) {
    // The runs go in rounds of at most `round_runs`: the threads share a round's runs, then the
    // outcomes are folded into the statistics in run order. The sums are the same whatever the
    // threads, and memory does not grow with the run count.
    MonteCarlo mc(scenario, settings, catalog, options);
    constexpr int round_runs = 4096;
    for (int begin = 0; begin < settings.runs; begin += round_runs) {
        mc.add(mc.run(begin, std::min(settings.runs, begin + round_runs)));
    }
    return mc.result();
}

}  // namespace starhorizon::analysis
