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

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/special_functions/gamma.hpp>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/geometry/cdu.hpp"
#include "starhorizon/processing/navigation.hpp"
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
    NavigationArc arc;  // a batch with a SOLVE card: the trajectories its estimates re-predict
    // ... and the nominal a priori vector's trajectory with Phi, which every run starts from
    // (shared; the partials frozen at it, navigation.hpp).
    std::vector<std::shared_ptr<const PredictedArc>> nominal_arcs;  // one a method
    // Method 1's observations on the nominal geometry at the batch's own a priori h, the same in
    // every run: computed once (the estimator's geometry is the nominal one in every run).
    std::shared_ptr<const estimation::ObservationsAtAltitude> prefit;
};

// A run's estimate of one batch and method: its error (estimate - truth) and covariance over the
// solved parameters, (h, bT) by default.
template <int N>
struct Outcome {
    static constexpr Eigen::Index size = N > 0 ? N : 0;
    bool ok = false;
    estimation::Vector<N> error = estimation::Vector<N>::Zero(size);
    estimation::Matrix<N> covariance = estimation::Matrix<N>::Zero(size, size);
};
struct RunOutcome {
    Outcome<2> two;                  // the default (h, bT)
    Outcome<Eigen::Dynamic> solved;  // a batch with a SOLVE card
};

double chi_square_quantile(double dof, double p) {
    return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

// The statistics of one batch and method, accumulated run by run (Welford's update for the
// mean and the sample covariance), so that no run is kept. N: the solved parameters' count.
template <int N>
struct StreamingStatistics {
    std::optional<estimation::Matrix<N>> consider;  // with a dispersed vector: the NEES's covariance
    int n = 0;
    estimation::Vector<N> mean;
    estimation::Matrix<N> m2;  // sum (e - mean)(e - mean)'
    estimation::Matrix<N> formal_sum;
    double nees_sum = 0.0;
    std::array<int, 3> inside{};

    void add(const Outcome<N>& o) {
        if (!o.ok) return;
        if (n == 0) {
            const Eigen::Index d = o.error.size();
            mean = estimation::Vector<N>::Zero(d);
            m2 = estimation::Matrix<N>::Zero(d, d);
            formal_sum = estimation::Matrix<N>::Zero(d, d);
        }
        ++n;
        const estimation::Vector<N> d = o.error - mean;
        mean += d / n;
        m2 += d * (o.error - mean).transpose();
        formal_sum += o.covariance;
        const estimation::Matrix<N>& p = consider ? *consider : o.covariance;
        const double nees = o.error.dot(p.inverse() * o.error);
        nees_sum += nees;
        for (int k = 0; k < 3; ++k) inside[static_cast<std::size_t>(k)] += nees <= (k + 1) * (k + 1);
    }

    // The statistics; `parameters` the solved parameters' names, in the state's order.
    [[nodiscard]] MonteCarloSolution solution(int runs, const std::vector<std::string>& parameters) const {
        MonteCarloSolution s;
        s.parameters = parameters;
        if (consider) s.consider_covariance_state = Eigen::MatrixXd(*consider);
        s.runs = n;
        s.failed = runs - n;
        if (n < 2) return s;
        const double count = n;
        const auto dim = static_cast<double>(parameters.size());
        s.mean_error = mean;
        s.formal_covariance_state = formal_sum / count;
        s.sample_covariance_state = 0.5 * (m2 + m2.transpose()) / (count - 1.0);
        s.standard_error = (s.sample_covariance_state.diagonal() / count).cwiseSqrt();
        // The (h, bT) members, where they are solved for.
        for (std::size_t a = 0; a < parameters.size(); ++a) {
            const int i = parameters[a] == "h" ? 0 : parameters[a] == "bias" ? 1 : -1;
            if (i < 0) continue;
            const auto ia = static_cast<Eigen::Index>(a);
            (i == 0 ? s.mean_error_h_km : s.mean_error_bias_mrad) = mean(ia);
            (i == 0 ? s.standard_error_h_km : s.standard_error_bias_mrad) = s.standard_error(ia);
            for (std::size_t b = 0; b < parameters.size(); ++b) {
                const int k = parameters[b] == "h" ? 0 : parameters[b] == "bias" ? 1 : -1;
                if (k < 0) continue;
                const auto ib = static_cast<Eigen::Index>(b);
                s.formal_covariance(i, k) = s.formal_covariance_state(ia, ib);
                s.sample_covariance(i, k) = s.sample_covariance_state(ia, ib);
                if (consider) {
                    if (!s.consider_covariance) s.consider_covariance = Eigen::Matrix2d::Zero();
                    (*s.consider_covariance)(i, k) = (*consider)(ia, ib);
                }
            }
        }
        s.nees_mean = nees_sum / count;
        s.nees_lower = chi_square_quantile(dim * count, 0.025) / count;
        s.nees_upper = chi_square_quantile(dim * count, 0.975) / count;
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

}  // namespace

bool MonteCarloSolution::consistent() const {
    bool unbiased = true;
    for (Eigen::Index i = 0; i < mean_error.size(); ++i) {
        unbiased = unbiased && std::fabs(mean_error(i)) < 3.0 * standard_error(i);
    }
    return nees_mean >= nees_lower && nees_mean <= nees_upper && unbiased;
}

// The Monte Carlo's set-up (the nominal deck, its geometry and trajectories, the square roots of
// the dispersions), its runs, and the statistics folded so far.
struct MonteCarlo::Impl {
    Scenario scenario;
    MonteCarloSettings settings;
    ProcessOptions options;
    Simulation sim;  // the nominal deck: the models point into its batches
    astro::StarCatalog all_stars;
    astro::PredictorEnvironment env;
    astro::CsmVector vector;
    std::vector<BatchModel> models;
    // With a dispersed vector the NEES uses the consider covariance at the nominal trajectory.
    // (A batch that solves for the vector has no consider covariance: P holds the vector.)
    std::vector<std::optional<Eigen::MatrixXd>> consider;
    Eigen::Matrix<double, 6, 6> vector_root = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix2d truth_root = Eigen::Matrix2d::Zero();  // for Truth::apriori
    std::size_t slots = 0;              // a slot a batch and method, batch order, method 1 first
    std::vector<bool> navigation_slot;  // the slot's batch has a SOLVE card
    // The slot's batch solves for (h, bT) from the vector the previous batch solved for (APRIORI
    // PREVIOUS after a SOLVE ... VECTOR batch): each run's estimate starts from that run's vector,
    // whose error the NEES takes through the consider covariance.
    std::vector<bool> carried_slot;
    std::vector<Eigen::Index> slot_dimension;  // the solved parameters' count
    std::vector<StreamingStatistics<2>> statistics;
    std::vector<StreamingStatistics<Eigen::Dynamic>> solved_statistics;
    int added = 0;  // runs folded so far
    int threads_used = 1;

    Impl(const Scenario& scenario_in, const MonteCarloSettings& settings_in,
         const astro::StarCatalog& catalog, const ProcessOptions& options_in)
        : scenario(scenario_in), settings(settings_in), options(options_in) {
        if (settings.runs < 2)
            throw Error(ErrorCode::invalid_argument, "a Monte Carlo needs at least 2 runs");
        const ScenarioDispersions& disp = scenario.dispersions;

        // The nominal deck: the scenario without noise, its geometry on the nominal trajectory.
        Scenario nominal = scenario;
        for (auto& b : nominal.batches) b.noise_mrad = 0.0;
        sim = simulate(nominal, 1, catalog, options);
        const deck::Deck& deck = sim.deck;
        all_stars = deck::catalog_with_user_stars(catalog, deck);
        env = deck_environment(deck, options);
        vector = deck_vector(deck);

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
            const deck::TimeSpan arc_span = batch_arc_span(batch, vector.epoch_tt_s);
            m.arc = {arc_span.first_tt_s, arc_span.last_tt_s, env, options.predictor};
            if (!batch.solve.is_default() && !batch.apriori.from_previous) {
                for (const Method method : m.methods) {
                    const NavigationModel nominal_model(m.estimator_reference, batch.body, m.marks, method,
                                                        batch.solve,
                                                        {batch.apriori.h_km, batch.apriori.bias_mrad, vector},
                                                        m.arc, deck.vector_covariance.has_value());
                    m.nominal_arcs.push_back(nominal_model.predicted(
                        (Vector6() << vector.brcs.r_km, vector.brcs.v_km_s).finished()));
                }
            }
            if (batch.solve.is_default() && !batch.apriori.from_previous &&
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
        // (A batch that solves for the vector has no consider covariance: P holds the vector.)
        // (Only for a batch that does not solve for the vector: the nominal deck's estimate, which
        // re-predicts the trajectory each iterate when it does, is not needed otherwise.)
        const bool considered = std::any_of(deck.batches.begin(), deck.batches.end(),
                                            [](const deck::Batch& b) { return !b.solve.vector; });
        bool carried = false;
        for (std::size_t b = 0; b < deck.batches.size(); ++b) carried = carried || carries_vector(b);
        if ((disp.vector && considered) || carried) {
            const ProcessResult nominal_result = process_deck(deck, all_stars, options);
            for (const auto& run : nominal_result.batches) {
                for (const auto& est : run.solutions) {
                    std::optional<Eigen::MatrixXd> c;
                    if (est.consider) {
                        // Restricted to the solved parameters (h and bT, or one of them).
                        const Eigen::Matrix2d& full = est.consider->with_vector.covariance;
                        std::vector<int> idx;
                        if (est.parameters.empty() || est.solves_h()) idx.push_back(0);
                        if (est.parameters.empty() || est.solves_bias()) idx.push_back(1);
                        Eigen::MatrixXd sub(static_cast<Eigen::Index>(idx.size()),
                                            static_cast<Eigen::Index>(idx.size()));
                        for (std::size_t a = 0; a < idx.size(); ++a) {
                            for (std::size_t b = 0; b < idx.size(); ++b) {
                                sub(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) =
                                    full(idx[a], idx[b]);
                            }
                        }
                        c = sub;
                    }
                    consider.push_back(c);
                }
            }
        }
        if (disp.vector) {
            // A square root of the (semi-definite) covariance: L = V sqrt(D).
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(*deck.vector_covariance);
            vector_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
        }
        if (disp.truth == ScenarioDispersions::Truth::apriori) {
            const Eigen::Matrix2d b0 = apriori_covariance(apriori_from_card(deck.batches.front().apriori));
            const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(b0);
            truth_root = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
        }

        for (std::size_t b = 0; b < models.size(); ++b) {
            slots += models[b].methods.size();
            for (std::size_t k = 0; k < models[b].methods.size(); ++k) {
                navigation_slot.push_back(!models[b].batch->solve.is_default());
                carried_slot.push_back(carries_vector(b));
                slot_dimension.push_back(
                    static_cast<Eigen::Index>(solve_parameters(models[b].batch->solve).size()));
            }
        }
        statistics.resize(slots);
        solved_statistics.resize(slots);
        for (std::size_t slot = 0; slot < slots; ++slot) {
            if ((disp.vector || carried_slot[slot]) && slot < consider.size() && consider[slot]) {
                if (consider[slot]->rows() == 2) statistics[slot].consider = Eigen::Matrix2d(*consider[slot]);
                solved_statistics[slot].consider = *consider[slot];
            }
        }
    }

    // A batch solving for (h, bT) alone from the vector its predecessor solved for.
    [[nodiscard]] bool carries_vector(std::size_t b) const {
        const std::vector<deck::Batch>& batches = sim.deck.batches;
        return b > 0 && b < batches.size() && batches[b].solve.is_default() &&
               batches[b].apriori.from_previous && batches[b - 1].solve.vector;
    }

    // One run into its row of outcomes.
    void run_one(int r, std::vector<RunOutcome>& row) const {
        const ScenarioDispersions& disp = scenario.dispersions;
        const deck::Deck& deck = sim.deck;
        detail::StandardNormal normal(settings.seed, static_cast<std::uint64_t>(r));
        Eigen::Vector2d truth_offset(normal(), normal());
        Eigen::Matrix<double, 6, 1> vector_offset;
        for (int k = 0; k < 6; ++k) vector_offset(k) = normal();
        if (disp.truth == ScenarioDispersions::Truth::apriori) truth_offset = truth_root * truth_offset;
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
            const bool navigation = !m.batch->solve.is_default();
            std::vector<MarkGeometry> measured;  // a SOLVE batch: the nominal geometry, this run's readings
            if (navigation && ok) {
                measured = m.marks;
                for (std::size_t j = 0; j < measured.size(); ++j) {
                    MarkGeometry& g = measured[j];
                    g.input.measured_rad = inputs[j].measured_rad;
                    // The sextant's line as method 2 reads it: the true geometric line, aberrated.
                    if (inputs[j].u_landmark) {
                        g.landmark_los_brcs = (g.body_fixed_from_brcs.transpose() * *inputs[j].u_landmark +
                                               g.csm_brcs.v_km_s / constants::speed_of_light_km_s)
                                                  .normalized();
                    }
                }
            }
            for (std::size_t k = 0; k < m.methods.size(); ++k) {
                const Method method = m.methods[k];
                RunOutcome& out = row[slot++];
                out = RunOutcome{};
                if (!ok || (m.batch->apriori.from_previous && previous.empty())) continue;
                const Apriori apriori = batch_apriori(*m.batch, previous);
                if (navigation) {
                    const BatchVector start = batch_vector(deck, *m.batch, previous);
                    NavigationModel model(m.estimator_reference, m.batch->body, measured, method,
                                          m.batch->solve, {apriori.h_km, apriori.bias_mrad, start.vector},
                                          m.arc, start.covariance.has_value());
                    model.freeze_partials(true);
                    if (!start.from_previous && k < m.nominal_arcs.size()) model.share_arc(m.nominal_arcs[k]);
                    const EstimateResult est = estimate_navigation(model, mc_settings(*m.batch, method),
                                                                   navigation_apriori(apriori, start));
                    if (!est.ok()) continue;
                    const IterationRecord& last = est.final_iteration();
                    const astro::CsmVector truth_vector = true_vector ? *true_vector : vector;
                    out.solved.ok = true;
                    out.solved.error = last.state - model.solved(NavigationState{h, bias, truth_vector});
                    out.solved.covariance = last.state_covariance;
                    solutions.push_back({method, last.solution, est.vector});
                    continue;
                }
                const BatchVector start = batch_vector(deck, *m.batch, previous);
                if (start.from_previous) {
                    // As the processor does: the geometry along the vector the previous batch
                    // solved for in this run, the same readings and sextant lines.
                    const deck::TimeSpan span = batch_arc_span(*m.batch, start.vector.epoch_tt_s);
                    const astro::CsmEphemeris csm(start.vector, span.first_tt_s, span.last_tt_s, env,
                                                  options.predictor);
                    std::vector<MarkInput> carried = inputs;
                    for (std::size_t j = 0; j < carried.size(); ++j)
                        carried[j].sighting = sighting_along(m.marks[j], csm, m.batch->body);
                    const StarHorizonEstimator estimator(m.estimator_reference, std::move(carried),
                                                         mc_settings(*m.batch, method));
                    record_two(estimator.run(apriori), h, bias, out, solutions, method);
                    continue;
                }
                StarHorizonEstimator estimator(m.estimator_reference, inputs, mc_settings(*m.batch, method));
                if (method == Method::trunnion && m.prefit) estimator.share_observations(m.prefit);
                record_two(estimator.run(apriori), h, bias, out, solutions, method);
            }
            previous = solutions;
        }
    }

    // A (h, bT) estimate's outcome against the truth (h, bias), and its solution for the next batch.
    static void record_two(const EstimateResult& est, double h, double bias, RunOutcome& out,
                           std::vector<MethodSolution>& solutions, Method method) {
        if (!est.ok()) return;
        const Solution& s = est.final_iteration().solution;
        out.two.ok = true;
        out.two.error = Eigen::Vector2d(s.h_km - h, s.bias_mrad - bias);
        out.two.covariance = s.covariance;
        solutions.push_back({method, s, std::nullopt});
    }
};

MonteCarlo::MonteCarlo(const Scenario& scenario, const MonteCarloSettings& settings,
                       const astro::StarCatalog& catalog, const ProcessOptions& options)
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
    std::size_t first = 0;
    for (const BatchModel& model : impl_->models) {
        if (slot < first + model.methods.size()) {
            std::vector<std::string> names;
            for (const auto& parameter : solve_parameters(model.batch->solve))
                names.push_back(parameter.name);
            return names;
        }
        first += model.methods.size();
    }
    throw Error(ErrorCode::invalid_argument,
                "Monte Carlo slot " + std::to_string(slot) + " of " + std::to_string(impl_->slots));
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
    chunk.outcomes.reserve(rows.size());
    for (const std::vector<RunOutcome>& row : rows) {
        std::vector<MonteCarloOutcome>& out = chunk.outcomes.emplace_back(m.slots);
        for (std::size_t slot = 0; slot < m.slots; ++slot) {
            if (m.navigation_slot[slot]) {
                out[slot] = {row[slot].solved.ok, row[slot].solved.error, row[slot].solved.covariance};
            } else {
                out[slot] = {row[slot].two.ok, row[slot].two.error, row[slot].two.covariance};
            }
        }
    }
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
            const Eigen::Index d = m.slot_dimension[slot];
            if (o.ok && (o.error.size() != d || o.covariance.rows() != d || o.covariance.cols() != d)) {
                throw Error(ErrorCode::invalid_argument, "Monte Carlo outcome of slot " +
                                                             std::to_string(slot) + " is not of its " +
                                                             std::to_string(d) + " solved parameters");
            }
        }
    }
    for (const std::vector<MonteCarloOutcome>& row : chunk.outcomes) {
        for (std::size_t slot = 0; slot < m.slots; ++slot) {
            const MonteCarloOutcome& o = row[slot];
            if (m.navigation_slot[slot]) {
                Outcome<Eigen::Dynamic> solved;
                solved.ok = o.ok;
                solved.error = o.error;
                solved.covariance = o.covariance;
                m.solved_statistics[slot].add(solved);
            } else {
                Outcome<2> two;
                two.ok = o.ok;
                if (o.ok) {
                    two.error = o.error;
                    two.covariance = o.covariance;
                }
                m.statistics[slot].add(two);
            }
        }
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
    const MonteCarloSettings& settings = m.settings;
    const ScenarioDispersions& disp = m.scenario.dispersions;
    const auto& statistics = m.statistics;
    const auto& solved_statistics = m.solved_statistics;
    const int threads_used = m.threads_used;
    const auto& models = m.models;
    const Scenario& scenario = m.scenario;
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
            std::vector<std::string> names;
            for (const auto& parameter : solve_parameters(model.batch->solve))
                names.push_back(parameter.name);
            MonteCarloSolution s = model.batch->solve.is_default()
                                       ? statistics[slot].solution(settings.runs, names)
                                       : solved_statistics[slot].solution(settings.runs, names);
            s.batch = model.batch->name;
            s.method = method;
            result.solutions.push_back(s);
            ++slot;
        }
    }
    return result;
}

MonteCarloResult monte_carlo(const Scenario& scenario, const MonteCarloSettings& settings,
                             const astro::StarCatalog& catalog, const ProcessOptions& options) {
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

}  // namespace starhorizon
