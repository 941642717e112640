// The processor end to end on simulated decks whose truth is known: the simulator writes the deck,
// the reader reads it back as text, the processor estimates; and the bundled decks are what their
// scenarios make.
#include <fstream>
#include <sstream>

#include "starhorizon/analysis/simulator.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/processing/process.hpp"

#include "support.hpp"

namespace sh = starhorizon;

namespace {

const auto& catalog = sh::test::bundled_catalog;
namespace tol = sh::test::tol;

// A noise-free deck at the truth: its OBS cards round the trunnion angles to 1e-9 deg (8.7e-9
// mrad at most), so prefit residuals are that, under a nanoradian; h moves by their effect over
// dm/dh (0.009 to 0.045 mrad/km here), under a millimetre a mark: 10 cm and a nanoradian say "at
// the truth" with room.
constexpr double at_truth_mrad = 1e-6;
constexpr double at_truth_h_km = 1e-4;

std::string read_text(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error("cannot read " + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::string scenario_path(const std::string& name) {
    return std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/" + name;
}

// Simulate, write the deck as text, read it back, process it.
struct Processed {
    sh::analysis::Simulation sim;
    sh::deck::Deck deck;
    sh::processing::ProcessResult result;
};

Processed simulate_and_process(const sh::deck::Scenario& scenario, std::uint64_t seed = 1) {
    Processed run;
    run.sim = sh::analysis::simulate(scenario, seed, catalog());
    const std::string text = sh::deck::write_deck(run.sim.deck);
    run.deck = sh::deck::read_deck(text, "simulated.deck", catalog());
    run.result =
        sh::processing::process_deck(run.deck, sh::deck::catalog_with_user_stars(catalog(), run.deck));
    return run;
}

sh::deck::Scenario translunar(double noise_mrad, bool apriori_at_truth) {
    sh::deck::Scenario s = sh::deck::read_scenario_file(scenario_path("apollo8-translunar.json"), catalog());
    s.batches[0].noise_mrad = noise_mrad;
    if (apriori_at_truth) {
        s.batches[0].batch.apriori = {false, 0,  s.batches[0].true_h_km, s.batches[0].true_bias_mrad, 10.0,
                                      0.1,   0.0};
    }
    return s;
}

}  // namespace

TEST(Pipeline, NoiseFreeDeckAtTruthHasNoResiduals) {
    const Processed run = simulate_and_process(translunar(0.0, true));
    ASSERT_TRUE(run.result.ok()) << (run.result.batches[0].error ? *run.result.batches[0].error : "");
    const sh::processing::BatchRun& batch = run.result.batches.at(0);
    ASSERT_EQ(batch.solutions.size(), 2U);
    for (const sh::processing::Solution& est : batch.solutions) {
        double worst = 0.0;
        for (const auto& o : est.iterations.front().residuals) {
            ASSERT_TRUE(o.used) << o.rejection;
            worst = std::max(worst, std::fabs(o.residual));
        }
        std::cout << "method " << static_cast<int>(est.method) << ": worst prefit residual at the truth "
                  << worst * 1e3 << " microrad\n";
        EXPECT_LT(worst, at_truth_mrad);
        EXPECT_NEAR(est.state().h_km(), 26.0, at_truth_h_km);
        EXPECT_NEAR(est.state().bias_mrad(), 0.03, at_truth_mrad);
    }
}

TEST(Pipeline, NoisyDeckRecoversTheTruthWithinThreeSigma) {
    for (std::uint64_t seed : {1, 2, 3, 4, 5}) {
        const Processed run = simulate_and_process(translunar(0.05, false), seed);
        ASSERT_TRUE(run.result.ok());
        const auto& sols = run.result.batches.at(0).solutions;
        const sh::processing::State& s1 = sols.at(0).state();
        const sh::processing::State& s2 = sols.at(1).state();
        EXPECT_LT(std::fabs(s1.h_km() - 26.0), 3 * s1.sigma_h_km()) << seed;
        EXPECT_LT(std::fabs(s1.bias_mrad() - 0.03), 3 * s1.sigma_bias_mrad()) << seed;
        EXPECT_LT(std::fabs(s2.h_km() - 26.0), 3 * s2.sigma_h_km()) << seed;
        EXPECT_LT(std::fabs(s1.h_km() - s2.h_km()), s1.sigma_h_km()) << seed;
        EXPECT_LT(std::fabs(s1.bias_mrad() - s2.bias_mrad()), s1.sigma_bias_mrad()) << seed;
        EXPECT_TRUE(sols.at(0).converged && sols.at(1).converged);
    }
}

TEST(Pipeline, NearOnlyDeckShowsTheStrongCorrelation) {
    sh::deck::Scenario s = translunar(0.05, false);
    for (auto& p : s.batches[0].sightings) p.horizon = sh::geometry::Horizon::near;
    const Processed near_only = simulate_and_process(s);
    const Processed mixed = simulate_and_process(translunar(0.05, false));
    const double rho_near = near_only.result.batches[0].solutions[0].state().rho();
    const double rho_mixed = mixed.result.batches[0].solutions[0].state().rho();
    std::cout << "correlation of h and bT: near only " << rho_near << ", near and far " << rho_mixed << "\n";
    EXPECT_GT(rho_near, 0.8);
    EXPECT_LT(std::fabs(rho_mixed), rho_near);
}

TEST(Pipeline, SequentialBatchTakesThePreviousSolution) {
    const Processed run = simulate_and_process(
        sh::deck::read_scenario_file(scenario_path("apollo8-sequential.json"), catalog()));
    ASSERT_TRUE(run.result.ok());
    const sh::processing::State& first = run.result.batches[0].solutions[0].state();
    const sh::processing::State& second = run.result.batches[1].solutions[0].apriori();
    EXPECT_DOUBLE_EQ(second.h_km(), first.h_km());
    EXPECT_DOUBLE_EQ(second.sigma_bias_mrad(), first.sigma_bias_mrad());
    EXPECT_DOUBLE_EQ(second.rho(), first.rho());
    const sh::processing::State& last = run.result.batches[1].solutions[0].state();
    EXPECT_LT(last.sigma_h_km(), first.sigma_h_km());  // more information
    EXPECT_LT(std::fabs(last.h_km() - 26.0), 3 * last.sigma_h_km());
}

TEST(Pipeline, MachineMarksAndMoonHorizon) {
    for (const char* name : {"apollo8-machine-marks.json", "apollo10-lunar-approach.json"}) {
        SCOPED_TRACE(name);
        const sh::deck::Scenario s = sh::deck::read_scenario_file(scenario_path(name), catalog());
        const Processed run = simulate_and_process(s);
        ASSERT_TRUE(run.result.ok());
        for (const auto& est : run.result.batches[0].solutions) {
            const sh::processing::State& sol = est.state();
            EXPECT_LT(std::fabs(sol.h_km() - s.batches[0].true_h_km), 3 * sol.sigma_h_km());
            EXPECT_LT(std::fabs(sol.bias_mrad() - s.batches[0].true_bias_mrad), 3 * sol.sigma_bias_mrad());
        }
    }
}

TEST(Pipeline, BundledDecksAreWhatTheirScenariosMake) {
    // data/decks/NAME.deck = starhorizon simulate data/scenarios/NAME.json --seed 1
    for (const char* name : {"apollo8-translunar", "apollo8-sequential", "apollo10-lunar-approach",
                             "apollo8-machine-marks", "apollo8-uncertain-vector"}) {
        SCOPED_TRACE(name);
        sh::deck::Scenario s =
            sh::deck::read_scenario_file(scenario_path(std::string(name) + ".json"), catalog());
        s.deck.source = std::string(name) + ".deck";
        const std::string made = sh::deck::write_deck(sh::analysis::simulate(s, 1, catalog()).deck);
        EXPECT_EQ(made, read_text(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name + ".deck"))
            << "regenerate with: build/bin/starhorizon simulate data/scenarios/" << name
            << ".json --deck data/decks/" << name << ".deck";
    }
}

TEST(Pipeline, EditCardRemovesABlunderAsIfTheMarkWereNotThere) {
    sh::deck::Scenario s = translunar(0.05, false);
    s.batches[0].batch.edit_k = 4.0;
    sh::analysis::Simulation sim = sh::analysis::simulate(s, 3, catalog());
    sh::deck::Batch& batch = sim.deck.batches[0];
    batch.marks[7].trunnion_rad += 1e-3;  // a 1 mrad blunder
    const sh::deck::Deck with_blunder =
        sh::deck::read_deck(sh::deck::write_deck(sim.deck), "blunder.deck", catalog());
    sh::deck::Deck without = sim.deck;
    without.batches[0].marks.erase(without.batches[0].marks.begin() + 7);
    without.batches[0].edit_k.reset();
    const auto a = sh::processing::process_deck(with_blunder, catalog());
    const auto b = sh::processing::process_deck(without, catalog());
    ASSERT_TRUE(a.ok() && b.ok());
    for (std::size_t m = 0; m < 2; ++m) {
        const sh::processing::Solution& edited = a.batches[0].solutions[m];
        const sh::processing::Solution& clean = b.batches[0].solutions[m];
        EXPECT_TRUE(edited.final_iteration().residuals[7].edited());
        EXPECT_EQ(edited.final_iteration().statistics.used, 29);
        // The same sums, the edited mark at weight 0: the same solution to rounding.
        EXPECT_REL_NEAR(edited.state().h_km(), clean.state().h_km(), tol::closed_form);
        EXPECT_REL_NEAR(edited.state().bias_mrad(), clean.state().bias_mrad(), tol::closed_form);
    }
}

// process_deck's progress (ProcessOptions::progress, the CLI's progress line): one call after each
// iteration of each method's estimate, in the order they run; within a fit the iterations count
// 1, 2, ... and the last fit's are the solution's (an editing deck refits: its fits count up).
TEST(Pipeline, ProgressFollowsEveryIteration) {
    for (const char* name : {"apollo8-translunar.deck", "apollo8-sequential.deck",
                             "apollo8-uncertain-vector.deck", "apollo8-navigation.deck"}) {
        SCOPED_TRACE(name);
        const sh::deck::Deck deck =
            sh::deck::read_deck_file(std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name, catalog());
        std::vector<sh::processing::ProcessProgress> calls;
        sh::processing::ProcessOptions options;
        options.progress = [&calls](const sh::processing::ProcessProgress& p) { calls.push_back(p); };
        const sh::processing::ProcessResult r = sh::processing::process_deck(deck, catalog(), options);
        std::size_t at = 0;
        for (std::size_t b = 0; b < r.batches.size(); ++b) {
            for (const sh::processing::Solution& s : r.batches[b].solutions) {
                int fit = 0, last_fit_iterations = 0;
                while (at < calls.size() && calls[at].batch == b && calls[at].method == s.method) {
                    const sh::processing::ProcessProgress& p = calls[at++];
                    EXPECT_EQ(p.batches, deck.batches.size());
                    EXPECT_EQ(p.iteration.iterations, deck.batches[b].iterations);
                    if (p.iteration.fit != fit) {
                        EXPECT_EQ(p.iteration.fit, fit + 1);
                        EXPECT_EQ(p.iteration.iteration, 1);
                        fit = p.iteration.fit;
                    } else {
                        EXPECT_EQ(p.iteration.iteration, last_fit_iterations + 1);
                    }
                    last_fit_iterations = p.iteration.iteration;
                }
                EXPECT_GE(fit, 1);
                EXPECT_EQ(static_cast<std::size_t>(last_fit_iterations) + 1, s.iterations.size());
            }
        }
        EXPECT_EQ(at, calls.size());
    }
}
