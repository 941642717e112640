// Monte Carlo consistency, sighting-plan covariance and consider covariance against each other
// and against closed forms.
#include <cstdio>
#include <thread>
#include <tuple>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/output/analysis_output.hpp"

#include "support.hpp"

namespace sh = starhorizon;
using Truth = sh::deck::ScenarioDispersions::Truth;

namespace {

const auto& catalog = sh::test::bundled_catalog;

sh::deck::Scenario scenario(const std::string& name, Truth truth = Truth::apriori) {
    sh::deck::Scenario s = sh::deck::read_scenario_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/" + name, catalog());
    s.dispersions.truth = truth;
    return s;
}

sh::analysis::MonteCarloResult run(const sh::deck::Scenario& s, int runs, int threads = 2,
                                   std::uint64_t seed = 7) {
    sh::analysis::MonteCarloSettings settings;
    settings.runs = runs;
    settings.threads = threads;
    settings.seed = seed;
    return sh::analysis::monte_carlo(s, settings, catalog());
}

// How far a Monte Carlo statistic may stray from its model value, in its standard errors: 3, a
// false alarm in 0.27 % of the comparisons (two-sided, normal) when the seed or the runs change.
constexpr double sampling_standard_errors = 3.0;

// The sampling error of a standard deviation from n draws is sigma / sqrt(2 n).
void expect_sigma_within_sampling_error(double sample, double model, int n, const char* what) {
    EXPECT_NEAR(sample / model, 1.0, sampling_standard_errors / std::sqrt(2.0 * n))
        << what << ": sample " << sample << ", model " << model;
}

// The share of 300 runs inside the 2-sigma ellipse against 1 - exp(-2) = 0.865: its binomial
// standard error is sqrt(0.865 x 0.135 / 300) = 0.020, so three and a half of them.
constexpr double inside_two_sigma_of_300 = 0.07;

// Runs of the Monte Carlo that checks a deck's plan: the sample sigmas to 3 / sqrt(2 * 2000) =
// 4.7 %, in under a second.
constexpr int plan_monte_carlo_runs = 2000;

}  // namespace

TEST(MonteCarlo, BundledScenariosAreConsistent) {
    for (const char* name : {"apollo8-translunar.json", "apollo10-lunar-approach.json",
                             "apollo8-sequential.json", "apollo8-machine-marks.json"}) {
        const sh::analysis::MonteCarloResult r = run(scenario(name), 300);
        for (const auto& s : r.solutions) {
            SCOPED_TRACE(std::string(name) + " " + s.batch + " method " +
                         std::to_string(static_cast<int>(s.method)));
            EXPECT_EQ(s.failed, 0);
            EXPECT_TRUE(s.consistent())
                << "NEES " << s.nees_mean << " in [" << s.nees_lower << ", " << s.nees_upper
                << "], mean error " << s.mean_error.transpose() << ", SE " << s.standard_error.transpose();
            EXPECT_NEAR(s.inside.two_sigma, s.expected.two_sigma, inside_two_sigma_of_300);
            expect_sigma_within_sampling_error(std::sqrt(s.sample_covariance(0, 0)),
                                               std::sqrt(s.formal_covariance(0, 0)), s.runs, "sigma h");
        }
    }
}

TEST(MonteCarlo, TheSameWhateverTheThreadCount) {
    const sh::deck::Scenario s = scenario("apollo8-translunar.json");
    const sh::analysis::MonteCarloResult one = run(s, 40, 1, 11), three = run(s, 40, 3, 11);
    ASSERT_EQ(one.solutions.size(), three.solutions.size());
    for (std::size_t k = 0; k < one.solutions.size(); ++k) {
        EXPECT_EQ(one.solutions[k].mean_error, three.solutions[k].mean_error);
        EXPECT_EQ(one.solutions[k].sample_covariance, three.solutions[k].sample_covariance);
        EXPECT_EQ(one.solutions[k].nees_mean, three.solutions[k].nees_mean);
    }
    EXPECT_NE(run(s, 40, 2, 12).solutions[0].mean_error(0),
              one.solutions[0].mean_error(0));  // the seed matters
}

// The Monte Carlo in parts (as the Python package's Dask client runs it): chunks of any size,
// made by separate MonteCarlo objects as separate processes would, fold to the same JSON, bit for
// bit, as monte_carlo() in one piece. A two-batch scenario, and a SOLVE H BIAS VECTOR one (its
// outcomes of 8 parameters; few runs: under the sanitizers each re-predicting run is slow).
TEST(MonteCarlo, ChunksFoldToTheSameStatistics) {
    using Chunks = std::vector<std::pair<int, int>>;
    for (const auto& [name, runs, chunks] :
         {std::tuple<const char*, int, Chunks>{"apollo8-sequential.json", 13, {{0, 1}, {1, 6}, {6, 13}}},
          std::tuple<const char*, int, Chunks>{"apollo8-onboard.json", 3, {{0, 1}, {1, 3}}}}) {
        SCOPED_TRACE(name);
        const sh::deck::Scenario s = scenario(name);
        sh::analysis::MonteCarloSettings settings;
        settings.runs = runs;
        settings.threads = 1;
        settings.seed = 5;
        const std::string whole =
            sh::output::monte_carlo_json(sh::analysis::monte_carlo(s, settings, catalog()));
        sh::analysis::MonteCarlo folded(s, settings, catalog());
        for (const auto& [begin, end] : chunks) {
            const sh::analysis::MonteCarlo worker(s, settings, catalog());
            const sh::analysis::MonteCarloChunk chunk = worker.run(begin, end);
            ASSERT_EQ(chunk.outcomes.size(), static_cast<std::size_t>(end - begin));
            ASSERT_EQ(chunk.outcomes.front().size(), folded.slots());
            folded.add(chunk);
        }
        EXPECT_EQ(sh::output::monte_carlo_json(folded.result()), whole);
    }
}

TEST(MonteCarlo, ChunksOutOfOrderOrIncompleteAreRefused) {
    const sh::deck::Scenario s = scenario("apollo8-translunar.json");
    sh::analysis::MonteCarloSettings settings;
    settings.runs = 4;
    settings.threads = 1;
    sh::analysis::MonteCarlo mc(s, settings, catalog());
    const sh::analysis::MonteCarloChunk first = mc.run(0, 2), second = mc.run(2, 4);
    EXPECT_THROW(mc.add(second), sh::Error);  // a gap: runs 0-1 not added
    mc.add(first);
    EXPECT_THROW((void)mc.result(), sh::Error);   // half the runs
    EXPECT_THROW(mc.add(first), sh::Error);       // the same chunk twice
    EXPECT_THROW((void)mc.run(3, 5), sh::Error);  // past the runs
    sh::analysis::MonteCarloChunk bad =
        second;  // its second run's outcome not of (h, bT): nothing of it folds
    bad.outcomes[1][0].error = Eigen::VectorXd::Zero(3);
    EXPECT_THROW(mc.add(bad), sh::Error);
    mc.add(second);
    EXPECT_EQ(mc.result().solutions.front().runs, 4);
}
// A batch solving for (h, bT) from the vector its predecessor solved for (APRIORI PREVIOUS after
// SOLVE H BIAS VECTOR): each run starts from its own carried vector, and the consider covariance,
// with the carried (h, bT)'s correlation with that vector, is the sample covariance (without the
// cross terms the h sigma was 0.70 km against a sample 0.83 km, NEES 2.45 over [1.81, 2.20]).
TEST(MonteCarlo, DefaultBatchAfterASolvedVectorIsConsistent) {
    sh::deck::Scenario s = scenario("apollo8-navigation.json");
    s.batches[1].batch.solve = sh::deck::SolveSet{};
    const sh::analysis::MonteCarloResult r = run(s, 300);
    ASSERT_EQ(r.solutions.size(), 2U);
    const sh::analysis::MonteCarloSolution& second = r.solutions[1];
    ASSERT_EQ(second.runs, 300);
    ASSERT_TRUE(second.consider_covariance);
    EXPECT_TRUE(second.consistent()) << "NEES " << second.nees_mean << " in [" << second.nees_lower << ", "
                                     << second.nees_upper << "]";
    const Eigen::Matrix2d& c = *second.consider_covariance;
    expect_sigma_within_sampling_error(std::sqrt(second.sample_covariance(0, 0)), std::sqrt(c(0, 0)), 300,
                                       "sigma h");
    expect_sigma_within_sampling_error(std::sqrt(second.sample_covariance(1, 1)), std::sqrt(c(1, 1)), 300,
                                       "sigma bT");
}

// With a fixed truth and no vector dispersion, every run's marks are made along the scenario's
// true_vector_offset, as `simulate` makes them: the mean error of the runs is the error of the
// noise-free deck's estimate (the a priori's pull toward the deck's vector), not zero.
TEST(MonteCarlo, FixedTruthUsesTheTrueVectorOffset) {
    sh::deck::Scenario s = scenario("apollo8-navigation.json", Truth::fixed);
    s.dispersions.vector = false;
    s.true_vector_offset = (Eigen::Matrix<double, 6, 1>() << 6.0, -5.0, 4.0, 0.005, -0.004, 0.003).finished();
    sh::deck::Scenario noise_free = s;
    for (auto& b : noise_free.batches) b.noise_mrad = 0.0;
    const sh::analysis::Simulation sim = sh::analysis::simulate(noise_free, 1, catalog());
    ASSERT_TRUE(sim.true_vector);
    const sh::processing::ProcessResult p = sh::processing::process_deck(sim.deck, catalog());
    ASSERT_TRUE(p.batches[0].ok());
    const sh::processing::Solution& est = p.batches[0].solutions[0];
    ASSERT_TRUE(est.solves_vector());
    Eigen::Matrix<double, 6, 1> expected;
    expected << est.state().vector().brcs.r_km - sim.true_vector->brcs.r_km,
        est.state().vector().brcs.v_km_s - sim.true_vector->brcs.v_km_s;

    const sh::analysis::MonteCarloResult r = run(s, 100);
    const sh::analysis::MonteCarloSolution& first = r.solutions[0];
    ASSERT_EQ(first.runs, 100);
    ASSERT_EQ(first.parameters.size(), 8U);
    bool biased = false;
    for (Eigen::Index k = 0; k < 6; ++k) {
        const double se = first.standard_error(2 + k);
        EXPECT_NEAR(first.mean_error(2 + k), expected(k),
                    sampling_standard_errors * se + 1e-3 * std::fabs(expected(k)))
            << first.parameters[static_cast<std::size_t>(2 + k)];
        biased = biased || std::fabs(expected(k)) > 5.0 * se;  // the test can tell the offset from none
    }
    EXPECT_TRUE(biased);
}

TEST(MonteCarlo, InjectedModelErrorIsDetected) {
    // The estimator on a sphere while the truth is the Fischer ellipsoid (21 km of flattening).
    sh::analysis::MonteCarloSettings settings;
    settings.runs = 200;
    settings.threads = 2;
    settings.estimator_reference = sh::geometry::Ellipsoid::sphere(6378.166);
    const sh::analysis::MonteCarloResult r =
        sh::analysis::monte_carlo(scenario("apollo8-translunar.json"), settings, catalog());
    for (const auto& s : r.solutions) {
        EXPECT_FALSE(s.consistent());
        EXPECT_GT(s.nees_mean, s.nees_upper) << "NEES " << s.nees_mean;
    }
}

TEST(Plan, MatchesTheMonteCarloSampleCovariance) {
    const sh::deck::Scenario s = scenario("apollo8-translunar.json");
    const sh::analysis::PlanResult plan = sh::analysis::plan_scenario(s, catalog());
    const sh::analysis::MonteCarloResult mc = run(s, 400);
    ASSERT_EQ(plan.solutions.size(), mc.solutions.size());
    for (std::size_t k = 0; k < plan.solutions.size(); ++k) {
        ASSERT_TRUE(plan.solutions[k].planned);
        const sh::processing::State& p = *plan.solutions[k].planned;
        const Eigen::MatrixXd& c = mc.solutions[k].sample_covariance;
        expect_sigma_within_sampling_error(std::sqrt(c(0, 0)), p.sigma_h_km(), mc.solutions[k].runs,
                                           "sigma h");
        expect_sigma_within_sampling_error(std::sqrt(c(1, 1)), p.sigma_bias_mrad(), mc.solutions[k].runs,
                                           "sigma bT");
        // A sample correlation's standard error is (1 - rho^2) / sqrt(n), at most 1 / sqrt(n).
        EXPECT_NEAR(c(0, 1) / std::sqrt(c(0, 0) * c(1, 1)), p.rho(),
                    sampling_standard_errors / std::sqrt(mc.solutions[k].runs));
    }
}

TEST(Plan, MarksOfAScenarioCarryTheCardsOfItsDeck) {
    // The planned marks are numbered as the deck simulate writes numbers them, and the star's
    // code and name are apart, as in process's JSON.
    const sh::deck::Scenario s = scenario("apollo8-translunar.json");
    const sh::analysis::PlanResult plan = sh::analysis::plan_scenario(s, catalog());
    const sh::deck::Deck deck = sh::deck::read_deck(
        sh::deck::write_deck(sh::analysis::simulate(s, 1, catalog()).deck), "d", catalog());
    ASSERT_FALSE(plan.solutions.empty());
    const auto& marks = plan.solutions[0].marks;
    ASSERT_EQ(marks.size(), deck.batches[0].marks.size());
    for (std::size_t k = 0; k < marks.size(); ++k) {
        EXPECT_EQ(marks[k].card, deck.batches[0].marks[k].card);
        EXPECT_GT(marks[k].card, 0);
        EXPECT_EQ(marks[k].star.find(' '), std::string::npos) << marks[k].star;
        EXPECT_FALSE(marks[k].star_name.empty());
    }
}

TEST(Plan, InformationFractionsByHand) {
    // Without a priori, sum_j w_j a_j' P a_j = trace(P N) = 2; and leaving the mark with the most
    // information out multiplies det P by 1 / (1 - f_j).
    sh::deck::Scenario s = scenario("apollo8-translunar.json");
    s.batches[0].batch.apriori = {false, 0, 24.0, 0.0, 0.0, 0.0, 0.0};
    s.batches[0].batch.methods = sh::deck::MethodSelection::trunnion;
    const sh::analysis::PlanResult plan = sh::analysis::plan_scenario(s, catalog());
    const sh::analysis::PlannedSolution& p = plan.solutions.at(0);
    ASSERT_TRUE(p.planned);
    double sum = 0.0;
    std::size_t best = 0;
    for (std::size_t j = 0; j < p.marks.size(); ++j) {
        sum += p.marks[j].information_fraction;
        if (p.marks[j].information_fraction > p.marks[best].information_fraction) best = j;
    }
    EXPECT_NEAR(sum, 2.0, sh::test::tol::normal_matrix_inverse);
    sh::deck::Scenario fewer = s;
    fewer.batches[0].sightings.erase(fewer.batches[0].sightings.begin() + static_cast<long>(best));
    // The AUTO stars must stay the same: name them.
    const sh::analysis::Simulation sim = sh::analysis::simulate(s, 1, catalog());
    for (std::size_t j = 0, k = 0; j < s.batches[0].sightings.size(); ++j) {
        if (j == best) continue;
        fewer.batches[0].sightings[k++].star = sim.deck.batches[0].marks[j].star;
    }
    const sh::analysis::PlanResult without = sh::analysis::plan_scenario(fewer, catalog());
    const double det = p.planned->solved_covariance().determinant();
    const double det_without = without.solutions.at(0).planned->solved_covariance().determinant();
    EXPECT_NEAR(det / det_without, 1.0 - p.marks[best].information_fraction,
                sh::test::tol::normal_matrix_inverse);
}

namespace {

// The planned covariance worked by hand from the marks the plan reports: each usable mark j adds
// w_j a_j a_j' to the information, a_j = (dm/dh, dm/dbT) = (dm/dh, 1) (the bias adds to the
// trunnion angle), and the APRIORI card adds B0^-1; P is the inverse of the 2 x 2 sum, written
// out (for a card with both sigmas, as the deck's). Shares the partials with the library, not its
// sums, prior or inversion.
Eigen::Matrix2d planned_covariance_by_hand(const sh::deck::AprioriCard& card,
                                           const std::vector<sh::analysis::PlannedMark>& marks) {
    const double sh2 = card.sigma_h_km * card.sigma_h_km, sb2 = card.sigma_bias_mrad * card.sigma_bias_mrad;
    const double det_b0 = sh2 * sb2 * (1.0 - card.rho * card.rho);
    double nhh = sb2 / det_b0, nhb = -card.rho * card.sigma_h_km * card.sigma_bias_mrad / det_b0,
           nbb = sh2 / det_b0;
    for (const sh::analysis::PlannedMark& m : marks) {
        if (!m.rejection.empty()) continue;
        nhh += m.weight * m.dm_dh_mrad_per_km * m.dm_dh_mrad_per_km;
        nhb += m.weight * m.dm_dh_mrad_per_km;
        nbb += m.weight;
    }
    const double det = nhh * nbb - nhb * nhb;
    Eigen::Matrix2d p;
    p << nbb / det, -nhb / det, -nhb / det, nhh / det;
    return p;
}

// The plan text's line for a solution, as format_plan prints it: sigma h to 4 decimals, sigma bT
// to 6, rho to 5, what a reader of the plan sees.
std::string planned_line(double sigma_h_km, double sigma_bias_mrad, double rho) {
    char line[80];
    std::snprintf(line, sizeof line, "  PLANNED       %11.4f %14.6f %9.5f\n", sigma_h_km, sigma_bias_mrad,
                  rho);
    return line;
}

}  // namespace

TEST(Plan, DeckAndSingularCase) {
    // A deck's plan is P = (sum w a a' + B0^-1)^-1 of its marks' partials at the a priori: against
    // that sum worked by hand, and against the scatter of the estimates of its scenario's Monte
    // Carlo (the bundled deck is what the scenario makes); it reads no measured angle; near-only
    // marks at one range without a priori are singular and say so.
    const auto deck = sh::deck::read_deck_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck", catalog());
    const sh::analysis::PlanResult plan = sh::analysis::plan_deck(deck, catalog());
    ASSERT_EQ(plan.solutions.size(), 2U);
    const std::string text = sh::output::format_plan(plan);
    const nlohmann::json json = nlohmann::json::parse(sh::output::plan_json(plan));
    for (std::size_t k = 0; k < plan.solutions.size(); ++k) {
        const sh::analysis::PlannedSolution& s = plan.solutions[k];
        SCOPED_TRACE("method " + std::to_string(static_cast<int>(s.method)));
        ASSERT_TRUE(s.planned);
        ASSERT_EQ(s.marks.size(), deck.batches[0].marks.size());
        const Eigen::Matrix2d p = planned_covariance_by_hand(deck.batches[0].apriori, s.marks);
        const double sigma_h = std::sqrt(p(0, 0)), sigma_bias = std::sqrt(p(1, 1));
        const double rho = p(0, 1) / (sigma_h * sigma_bias);
        EXPECT_REL_NEAR(s.planned->sigma_h_km(), sigma_h, sh::test::tol::closed_form);
        EXPECT_REL_NEAR(s.planned->sigma_bias_mrad(), sigma_bias, sh::test::tol::closed_form);
        EXPECT_NEAR(s.planned->rho(), rho, sh::test::tol::closed_form);
        // Each mark's information is its leverage w a' P a.
        for (const sh::analysis::PlannedMark& m : s.marks) {
            const Eigen::Vector2d a(m.dm_dh_mrad_per_km, 1.0);
            EXPECT_NEAR(m.information_fraction, m.weight * a.dot(p * a), sh::test::tol::closed_form)
                << "card " << m.card;
        }
        // The text prints these numbers under the batch's heading, the JSON holds them.
        const std::string heading =
            "BATCH TLC1   METHOD " + std::to_string(static_cast<int>(s.method)) + "\n";
        const std::size_t at = text.find(heading);
        ASSERT_NE(at, std::string::npos) << heading;
        EXPECT_EQ(text.find("  PLANNED", at), text.find(planned_line(sigma_h, sigma_bias, rho), at))
            << "wanted " << planned_line(sigma_h, sigma_bias, rho) << "in\n"
            << text.substr(at, 400);
        const nlohmann::json& planned = json.at("solutions").at(k).at("planned");
        EXPECT_REL_NEAR(planned.at("sigma_h_km").get<double>(), sigma_h, sh::test::tol::closed_form);
        EXPECT_REL_NEAR(planned.at("sigma_bias_mrad").get<double>(), sigma_bias, sh::test::tol::closed_form);
        EXPECT_EQ(json.at("solutions").at(k).at("marks").size(), s.marks.size());
    }
    // The linear P is the estimates' scatter: the deck's scenario, its truth drawn from the same
    // a priori, estimated over many runs.
    const sh::analysis::MonteCarloResult mc =
        run(scenario("apollo8-translunar.json"), plan_monte_carlo_runs, 2, 19);
    ASSERT_EQ(mc.solutions.size(), plan.solutions.size());
    for (std::size_t k = 0; k < plan.solutions.size(); ++k) {
        const sh::processing::State& p = *plan.solutions[k].planned;
        const sh::analysis::MonteCarloSolution& m = mc.solutions[k];
        ASSERT_EQ(m.failed, 0);
        std::cout << "method " << static_cast<int>(m.method) << ": sigma h planned " << p.sigma_h_km()
                  << " km, sample " << std::sqrt(m.sample_covariance(0, 0)) << "; sigma bT planned "
                  << p.sigma_bias_mrad() << " mrad, sample " << std::sqrt(m.sample_covariance(1, 1)) << " ("
                  << m.runs << " runs)\n";
        expect_sigma_within_sampling_error(std::sqrt(m.sample_covariance(0, 0)), p.sigma_h_km(), m.runs,
                                           "sigma h");
        expect_sigma_within_sampling_error(std::sqrt(m.sample_covariance(1, 1)), p.sigma_bias_mrad(), m.runs,
                                           "sigma bT");
    }
    auto changed = deck;
    for (auto& m : changed.batches[0].marks) m.trunnion_rad = 0.5;  // measurements do not enter
    EXPECT_DOUBLE_EQ(sh::analysis::plan_deck(changed, catalog()).solutions[0].planned->sigma_h_km(),
                     plan.solutions[0].planned->sigma_h_km());
    auto one_mark = deck;
    one_mark.batches[0].marks.resize(1);
    one_mark.batches[0].apriori = {false, 0, 24.0, 0.0, 0.0, 0.0, 0.0};
    const sh::analysis::PlanResult singular = sh::analysis::plan_deck(one_mark, catalog());
    ASSERT_TRUE(singular.solutions[0].failure);
    EXPECT_NE(singular.solutions[0].failure->find("not separable"), std::string::npos);
    EXPECT_NE(sh::output::format_plan(singular).find("  NO PLAN: " + *singular.solutions[0].failure),
              std::string::npos);
}

TEST(Consider, EqualsTheNoiseCovarianceWithoutVectorUncertainty) {
    auto deck = sh::deck::read_deck_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck", catalog());
    deck.vector_covariance = Eigen::Matrix<double, 6, 6>::Zero();
    const sh::processing::ProcessResult r = sh::processing::process_deck(deck, catalog());
    for (const auto& est : r.batches[0].solutions) {
        ASSERT_TRUE(est.consider);
        EXPECT_LE(
            (est.consider->with_vector.horizon_covariance() - est.consider->noise_only.horizon_covariance())
                .norm(),
            sh::test::tol::few_roundings);
        EXPECT_REL_NEAR(est.consider->noise_only.sigma_h_km(), est.state().sigma_h_km(),
                        sh::test::tol::closed_form);
    }
}

TEST(Consider, MatchesAMonteCarloWithDispersedVectors) {
    // Position 2 km and velocity 1 m/s (1-sigma, each axis) at the epoch: the estimates' scatter
    // follows the consider covariance, not the noise-only one.
    sh::deck::Scenario s = scenario("apollo8-translunar.json");
    Eigen::Matrix<double, 6, 6> px = Eigen::Matrix<double, 6, 6>::Zero();
    px.diagonal() << 4.0, 4.0, 4.0, 1e-6, 1e-6, 1e-6;
    s.deck.vector_covariance = px;
    s.dispersions.vector = true;
    s.batches[0].batch.methods = sh::deck::MethodSelection::trunnion;
    const sh::analysis::MonteCarloResult mc = run(s, 250);
    const sh::analysis::MonteCarloSolution& m = mc.solutions.at(0);
    ASSERT_TRUE(m.consider_covariance);
    std::cout << "sigma h: sample " << std::sqrt(m.sample_covariance(0, 0)) << " km, consider "
              << std::sqrt((*m.consider_covariance)(0, 0)) << ", noise only "
              << std::sqrt(m.formal_covariance(0, 0)) << "\n";
    expect_sigma_within_sampling_error(std::sqrt(m.sample_covariance(0, 0)),
                                       std::sqrt((*m.consider_covariance)(0, 0)), m.runs, "sigma h");
    expect_sigma_within_sampling_error(std::sqrt(m.sample_covariance(1, 1)),
                                       std::sqrt((*m.consider_covariance)(1, 1)), m.runs, "sigma bT");
    EXPECT_TRUE(m.consistent()) << "NEES " << m.nees_mean;
    EXPECT_GT(std::sqrt(m.sample_covariance(0, 0)), 1.5 * std::sqrt(m.formal_covariance(0, 0)));
}
