// Ownership (issue 18, "safe ownership"): what the API lets a program copy or move it may copy,
// move and destroy in any order. The estimator keeps no reference to a model (the model is passed
// to each run); the types that do own a model own it, or share it (the batch problem); the ones
// that cannot be copied safely (the navigation model, its cache guarded by a mutex; the Monte
// Carlo) refuse it at compile time. Under AddressSanitizer (make sanitize) a dangling reference
// here is a heap-use-after-free, not a quiet pass.
#include <map>
#include <memory>
#include <type_traits>
#include <utility>

#include "support.hpp"

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/estimation/bayes_estimator.hpp"
#include "starhorizon/processing/batch_problem.hpp"
#include "starhorizon/processing/estimate.hpp"
#include "starhorizon/processing/navigation.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;
namespace sp = starhorizon::processing;

// What may be copied is copyable; what may not be is refused by the compiler.
static_assert(std::is_copy_constructible_v<sh::estimation::BayesEstimator<2>>);
static_assert(std::is_copy_constructible_v<sp::StarHorizonEstimator>);
static_assert(std::is_copy_constructible_v<sp::BatchProblem>);
static_assert(std::is_copy_constructible_v<sp::MethodProblem>);
static_assert(std::is_copy_constructible_v<sp::Solution>);
static_assert(!std::is_copy_constructible_v<sp::NavigationModel>);
static_assert(!std::is_copy_assignable_v<sp::NavigationModel>);
static_assert(!std::is_move_constructible_v<sp::NavigationModel>);
static_assert(!std::is_copy_constructible_v<sh::analysis::MonteCarlo>);
static_assert(std::is_move_constructible_v<sh::analysis::MonteCarlo>);

namespace {

const sh::deck::Deck& deck(const char* name) {
    static std::map<std::string, sh::deck::Deck> decks;
    auto it = decks.find(name);
    if (it == decks.end()) {
        it = decks
                 .emplace(name, sh::deck::read_deck_file(
                                    std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/" + name,
                                    sh::test::bundled_catalog()))
                 .first;
    }
    return it->second;
}

// The first batch's problem of a bundled deck, on the heap (so that destroying it frees it).
std::unique_ptr<sp::BatchProblem> problem_of(const sh::deck::Deck& d) {
    const sh::astro::StarCatalog catalog = sh::deck::catalog_with_user_stars(sh::test::bundled_catalog(), d);
    const sh::astro::PredictorEnvironment env = sp::deck_environment(d, {});
    const sp::StartVector start = sp::start_vector(d, d.batches.front(), {}, env);
    return std::make_unique<sp::BatchProblem>(
        std::make_shared<const sp::BatchGeometry>(
            sp::make_batch_geometry(d, 0, start.vector, catalog, env, {})),
        sp::BatchCarry{});
}

void expect_same(const sp::Solution& a, const sp::Solution& b) {
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a.iterations.size(), b.iterations.size());
    EXPECT_EQ(a.state().x, b.state().x);
    EXPECT_EQ(a.state().covariance, b.state().covariance);
}

}  // namespace

// An estimator run on a model that is destroyed afterwards, and copies of the estimator (and of
// the star-horizon estimator, which owns its model) that outlive the original.
TEST(Ownership, EstimatorsCopiedMovedAndDestroyedInAnyOrder) {
    const sh::deck::Deck& d = deck("apollo8-translunar.deck");
    const std::unique_ptr<sp::BatchProblem> problem = problem_of(d);
    std::vector<sh::estimation::MarkInput> inputs;
    for (const auto& m : problem->marks()) inputs.push_back(m.input);
    const auto settings = sp::estimator_settings(6, 0.05, {sp::index_h, sp::index_bias});
    const sp::Apriori apriori{24.0, 0.0, 10.0, 0.1, 0.0};

    auto original = std::make_unique<sp::StarHorizonEstimator>(sp::batch_reference(d.batches.front()), inputs,
                                                               sh::estimation::Method::trunnion, settings);
    const sp::Solution want = original->run(apriori);
    sp::StarHorizonEstimator copy = *original;
    sp::StarHorizonEstimator assigned(sp::batch_reference(d.batches.front()),
                                      std::vector<sh::estimation::MarkInput>{},
                                      sh::estimation::Method::trunnion, settings);
    assigned = *original;
    sp::StarHorizonEstimator moved = std::move(*original);
    original.reset();  // the copies must not read the original's model
    expect_same(copy.run(apriori), want);
    expect_same(assigned.run(apriori), want);
    expect_same(moved.run(apriori), want);

    // The generic estimator holds settings only: one estimator, many models, in any order.
    auto estimator = std::make_unique<sh::estimation::BayesEstimator<2>>(settings);
    const sh::estimation::BayesEstimator<2> estimator_copy = *estimator;
    estimator.reset();
    const auto prior = sh::estimation::Prior<2>::from_covariance(Eigen::Vector2d(24.0, 0.0),
                                                                 sp::apriori_covariance(apriori));
    sh::estimation::Estimate<2> e;
    {
        const sh::estimation::StarHorizonModel model(sp::batch_reference(d.batches.front()), inputs,
                                                     sh::estimation::Method::trunnion);
        e = estimator_copy.run(model, prior);
    }  // the model is gone; its estimate is the caller's
    ASSERT_TRUE(e.ok());
    EXPECT_EQ(e.iterations.back().x(0), want.state().h_km());
}

// A batch problem (its models shared, its geometry shared) copied and moved, the original
// destroyed before the copies solve: the default (h, bT) problem and a SOLVE H BIAS VECTOR one.
TEST(Ownership, BatchProblemsCopiedMovedAndDestroyedInAnyOrder) {
    for (const char* name : {"apollo8-uncertain-vector.deck", "apollo8-navigation.deck"}) {
        SCOPED_TRACE(name);
        std::unique_ptr<sp::BatchProblem> original = problem_of(deck(name));
        const sp::Solution want = original->methods().front().solve();
        const sp::BatchProblem copy = *original;
        const sp::MethodProblem method = original->methods().front();
        sp::BatchProblem moved = std::move(*original);
        original.reset();
        expect_same(copy.methods().front().solve(), want);
        expect_same(method.solve(), want);
        expect_same(moved.methods().front().solve(), want);
        // A solution and the processed batch that holds it outlive the problem.
        sp::BatchRun run;
        {
            const sp::BatchProblem scoped = moved;
            run.geometry = std::make_shared<const std::vector<sp::MarkGeometry>>(scoped.marks());
            run.solutions.push_back(scoped.methods().front().solve());
        }
        const sp::BatchRun run_copy = run;
        run = sp::BatchRun{};
        EXPECT_EQ(run_copy.marks().size(), copy.marks().size());
        expect_same(run_copy.solutions.front(), want);
    }
}

// A Monte Carlo moved before it runs, and its chunks folded by a second one (as another process
// would), the first destroyed in between.
TEST(Ownership, MonteCarloMovedAndDestroyed) {
    const sh::deck::Scenario scenario = sh::deck::read_scenario_file(
        std::string(STARHORIZON_SOURCE_DIR) + "/data/scenarios/apollo8-translunar.json",
        sh::test::bundled_catalog());
    sh::analysis::MonteCarloSettings settings;
    settings.runs = 4;
    settings.threads = 2;
    auto first = std::make_unique<sh::analysis::MonteCarlo>(scenario, settings, sh::test::bundled_catalog());
    sh::analysis::MonteCarlo moved = std::move(*first);
    first.reset();
    const sh::analysis::MonteCarloChunk chunk = moved.run(0, 4);
    sh::analysis::MonteCarlo folder(scenario, settings, sh::test::bundled_catalog());
    folder.add(chunk);
    const sh::analysis::MonteCarloResult a = folder.result();
    const sh::analysis::MonteCarloResult b =
        sh::analysis::monte_carlo(scenario, settings, sh::test::bundled_catalog());
    ASSERT_EQ(a.solutions.size(), b.solutions.size());
    for (std::size_t k = 0; k < a.solutions.size(); ++k)
        EXPECT_EQ(a.solutions[k].mean_error, b.solutions[k].mean_error);
}
