// The front ends' shared rules (starhorizon/frontend/): exit statuses and failures, the option
// number rule, telling a scenario from a deck, and the outputs (never over an input, whole or
// not at all, nothing left behind by a signal or a terminate).

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "starhorizon/analysis/monte_carlo.hpp"
#include "starhorizon/analysis/plan.hpp"
#include "starhorizon/astro/star_catalog.hpp"
#include "starhorizon/deck/deck.hpp"
#include "starhorizon/deck/scenario.hpp"
#include "starhorizon/error.hpp"
#include "starhorizon/frontend/exit_status.hpp"
#include "starhorizon/frontend/inputs.hpp"
#include "starhorizon/frontend/numbers.hpp"
#include "starhorizon/frontend/outputs.hpp"
#include "starhorizon/processing/process.hpp"

namespace sh = starhorizon;
namespace fe = starhorizon::frontend;
namespace fs = std::filesystem;
using fe::ExitStatus;

namespace {

const fs::path source_dir = STARHORIZON_SOURCE_DIR;

// A fresh folder of the test's own, removed afterwards.
class Scratch {
public:
    Scratch() {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        path_ =
            fs::path(::testing::TempDir()) / ("starhorizon-frontend-" + std::string(info->test_suite_name()) +
                                              "-" + info->name() + "-" + std::to_string(::getpid()));
        fs::remove_all(path_);
        fs::create_directories(path_);
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;
    ~Scratch() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    [[nodiscard]] std::string operator/(const std::string& name) const { return (path_ / name).string(); }
    [[nodiscard]] const fs::path& path() const { return path_; }
    // The names in the folder, sorted.
    [[nodiscard]] std::vector<std::string> names() const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename().string());
        std::sort(out.begin(), out.end());
        return out;
    }

private:
    fs::path path_;
};

void write_file(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

fe::Outputs::Writer text(const std::string& t) {
    return [t](std::ostream& os) { os << t; };
}

template <typename F>
fe::Failure failure_thrown(F f) {
    try {
        f();
    } catch (...) {
        return fe::failure_of(std::current_exception());
    }
    ADD_FAILURE() << "nothing thrown";
    return {};
}

template <typename F>
std::string message_thrown(F f) {
    return failure_thrown(f).message;
}

}  // namespace

// --- exit statuses ---------------------------------------------------------------------------

TEST(ExitStatus, OfAnErrorCode) {
    EXPECT_EQ(fe::exit_status_for(sh::ErrorCode::bad_input), ExitStatus::bad_input);
    EXPECT_EQ(fe::exit_status_for(sh::ErrorCode::io), ExitStatus::bad_input);
    for (const auto code : {sh::ErrorCode::invalid_argument, sh::ErrorCode::singular_matrix,
                            sh::ErrorCode::star_occulted, sh::ErrorCode::not_converged}) {
        EXPECT_EQ(fe::exit_status_for(code), ExitStatus::internal) << sh::to_string(code);
    }
    EXPECT_EQ(fe::exit_status_for_code("bad_input"), ExitStatus::bad_input);
    EXPECT_EQ(fe::exit_status_for_code("io"), ExitStatus::bad_input);
    EXPECT_EQ(fe::exit_status_for_code("gimbal_lock"), ExitStatus::internal);
    EXPECT_EQ(fe::exit_status_for_code("usage"), ExitStatus::usage);
    EXPECT_EQ(fe::exit_status_for_code("internal"), ExitStatus::internal);
    EXPECT_EQ(fe::exit_status_for_code("no such code"), ExitStatus::internal);
}

TEST(ExitStatus, OfAProcessedDeckAndItsPlan) {
    const auto catalog = sh::astro::StarCatalog::bundled();
    const auto status = [&](const fs::path& path) {
        const sh::deck::Deck deck = sh::deck::read_deck_file(path.string(), catalog);
        return fe::exit_status_for(
            sh::processing::process_deck(deck, sh::deck::catalog_with_user_stars(catalog, deck)));
    };
    EXPECT_EQ(status(source_dir / "data/decks/apollo8-translunar.deck"), ExitStatus::done);
    EXPECT_EQ(status(source_dir / "tests/decks/verdict/no-marks-used.deck"), ExitStatus::not_solved);
    EXPECT_EQ(status(source_dir / "tests/decks/verdict/small-batch-blunder.deck"), ExitStatus::suspect);
    EXPECT_EQ(fe::verdict_line(ExitStatus::not_solved), "a batch could not be solved (see the report)");
    EXPECT_EQ(fe::verdict_line(ExitStatus::done), "");

    const sh::deck::Deck outside =
        sh::deck::read_deck_file((source_dir / "tests/decks/cli/outside-ephemeris.deck").string(), catalog);
    EXPECT_EQ(fe::exit_status_for(sh::analysis::plan_deck(outside, catalog)), ExitStatus::not_solved);
    EXPECT_EQ(fe::exit_status_for_prediction(sh::processing::process_deck(outside, catalog)),
              ExitStatus::not_solved);
    EXPECT_EQ(fe::exit_status_for(sh::analysis::PlanResult{}), ExitStatus::done);
    // A batch whose estimate cannot be solved is still predicted (`ephem` exits 0).
    const sh::deck::Deck unsolved =
        sh::deck::read_deck_file((source_dir / "tests/decks/verdict/no-marks-used.deck").string(), catalog);
    EXPECT_EQ(fe::exit_status_for_prediction(sh::processing::process_deck(unsolved, catalog)),
              ExitStatus::done);
}

TEST(ExitStatus, OfEachKindOfException) {
    fe::Failure f = failure_thrown([] { throw fe::UsageError("--json 'x' is the deck"); });
    EXPECT_EQ(f.status, ExitStatus::usage);
    EXPECT_EQ(f.code, "usage");
    EXPECT_EQ(f.message, "starhorizon: --json 'x' is the deck");

    f = failure_thrown([] { throw sh::Error(sh::ErrorCode::bad_input, "x.deck: card 3: bad"); });
    EXPECT_EQ(f.status, ExitStatus::bad_input);
    EXPECT_EQ(f.code, "bad_input");
    EXPECT_EQ(f.message, "x.deck: card 3: bad");

    f = failure_thrown([] { throw sh::Error(sh::ErrorCode::singular_matrix, "singular"); });
    EXPECT_EQ(f.status, ExitStatus::internal);
    EXPECT_EQ(f.code, "singular_matrix");

    f = failure_thrown([] { throw std::bad_alloc(); });
    EXPECT_EQ(f.status, ExitStatus::internal);
    EXPECT_EQ(f.code, "internal");
    EXPECT_TRUE(f.out_of_memory);
    EXPECT_EQ(f.message, "starhorizon: out of memory");

    f = failure_thrown([] { throw std::logic_error("vector::_M_range_check"); });
    EXPECT_EQ(f.status, ExitStatus::internal);
    EXPECT_EQ(f.code, "internal");
    EXPECT_FALSE(f.out_of_memory);
    EXPECT_EQ(f.message, "starhorizon: internal error: vector::_M_range_check");

    f = failure_thrown([] { throw 42; });
    EXPECT_EQ(f.status, ExitStatus::internal);
    EXPECT_EQ(f.message, "starhorizon: internal error: an exception of unknown type");
}

// --- numbers ---------------------------------------------------------------------------------

TEST(OptionNumbers, WholeNumbersAreDecimalDigitsOnly) {
    EXPECT_EQ(fe::parse_whole_number("--runs", "16", 2, 100), 16U);
    EXPECT_EQ(fe::parse_whole_number("--runs", "0016", 2, 100), 16U);
    EXPECT_EQ(fe::parse_whole_number("--seed", "18446744073709551615", 0, fe::max_seed), fe::max_seed);
    for (const char* bad : {"0x10", "+4", " 4", "4 ", "-1", "1e3", "4.0", "", "0b101", "\t4", "4\n",
                            "18446744073709551616", "1", "101"}) {
        const fe::Failure f = failure_thrown([&] { fe::parse_whole_number("--runs", bad, 2, 100); });
        EXPECT_EQ(f.status, ExitStatus::usage) << bad;
        EXPECT_EQ(f.message,
                  "starhorizon: --runs '" + std::string(bad) + "' is not a whole number from 2 to 100");
    }
}

TEST(OptionNumbers, RealNumbersFollowTheDeckGrammar) {
    EXPECT_EQ(fe::parse_real("--brcs", "1970"), 1970.0);
    EXPECT_EQ(fe::parse_real("--brcs", "+1970"), 1970.0);  // as a BRCS card reads it
    EXPECT_EQ(fe::parse_real("--brcs", "1.9695e3"), 1969.5);
    EXPECT_EQ(fe::parse_real("--brcs", "-.5"), -0.5);
    const auto why = [](const char* t) {
        const fe::Failure f = failure_thrown([&] { fe::parse_real("--brcs", t); });
        EXPECT_EQ(f.status, ExitStatus::bad_input) << t;
        return f.message;
    };
    EXPECT_EQ(why("0x7B2"), "--brcs '0x7B2' is not a number");
    EXPECT_EQ(why(" 1970"), "--brcs ' 1970' is not a number");
    EXPECT_EQ(why("1970 "), "--brcs '1970 ' is not a number");
    EXPECT_EQ(why(""), "--brcs '' is not a number");
    EXPECT_EQ(why("++1970"), "--brcs '++1970' is not a number");
    EXPECT_EQ(why("nan"), "--brcs 'nan' is not a finite number");
    EXPECT_EQ(why("inf"), "--brcs 'inf' is not a finite number");
    EXPECT_EQ(why("1e400"), "--brcs '1e400' is out of the range of a double");
}

// --- deck or scenario ------------------------------------------------------------------------

TEST(InputKind, TheFirstByteThatIsNotWhiteSpace) {
    const Scratch dir;
    write_file(dir / "s.json", std::string(70000, ' ') + "\n\t{\"title\": \"x\"}");
    EXPECT_EQ(fe::input_kind(dir / "s.json"), fe::InputKind::scenario);
    write_file(dir / "d.deck", "\n\nTITLE X\nEND\n");
    EXPECT_EQ(fe::input_kind(dir / "d.deck"), fe::InputKind::deck);
    write_file(dir / "[.deck", "[1, 2]");  // JSON, but no scenario: the deck reader says what it is
    EXPECT_EQ(fe::input_kind(dir / "[.deck"), fe::InputKind::deck);
    write_file(dir / "empty", "");
    EXPECT_EQ(fe::input_kind(dir / "empty"), fe::InputKind::deck);
    write_file(dir / "blank", std::string(fe::max_leading_space_bytes - 1, ' '));
    EXPECT_EQ(fe::input_kind(dir / "blank"), fe::InputKind::deck);  // ends within the bound: an empty deck
}

TEST(InputKind, StopsAfterABoundedStretchOfWhiteSpace) {
    const Scratch dir;
    write_file(dir / "spaces", std::string(fe::max_leading_space_bytes, ' ') + "{}");
    const fe::Failure f = failure_thrown([&] { fe::input_kind(dir / "spaces"); });
    EXPECT_EQ(f.status, ExitStatus::bad_input);
    EXPECT_EQ(f.message, "spaces: the first 1000000 bytes are white space: neither a deck nor a scenario");
    // An endless stream of spaces (a pipe) stops there too.
    const std::string fifo = dir / "fifo";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const pid_t writer = ::fork();
    ASSERT_GE(writer, 0);
    if (writer == 0) {
        const int fd = ::open(fifo.c_str(), O_WRONLY);
        const std::string block(4096, ' ');
        while (::write(fd, block.data(), block.size()) > 0) {
        }
        ::_exit(0);  // the reader closed: SIGPIPE or EPIPE
    }
    EXPECT_EQ(failure_thrown([&] { fe::input_kind(fifo); }).status, ExitStatus::bad_input);
    ::kill(writer, SIGKILL);
    ::waitpid(writer, nullptr, 0);
    EXPECT_EQ(failure_thrown([&] { fe::input_kind(dir / "missing"); }).code, "io");
    EXPECT_EQ(failure_thrown([&] { fe::input_kind(dir.path().string()); }).code, "io");
}

// --- outputs ---------------------------------------------------------------------------------

TEST(Outputs, AnOutputIsNeverAnInput) {
    const Scratch dir;
    write_file(dir / "x.deck", "TITLE KEEP\n");
    fs::create_symlink(dir / "x.deck", dir / "link.json");
    fs::create_directory(dir / "sub");
    for (const std::string& out : {dir / "x.deck", dir / "link.json", dir / "sub/../x.deck"}) {
        fe::Outputs outputs;
        outputs.input("the deck", dir / "x.deck");
        outputs.output("--json", out, text("{}"));
        const fe::Failure f = failure_thrown([&] { outputs.write_all(); });
        EXPECT_EQ(f.status, ExitStatus::usage) << out;
        EXPECT_EQ(f.message, "starhorizon: --json '" + out + "' is the deck '" + (dir / "x.deck") +
                                 "', an input: refusing to overwrite it");
    }
    EXPECT_EQ(read_file(dir / "x.deck"), "TITLE KEEP\n");
    EXPECT_EQ(dir.names(), (std::vector<std::string>{"link.json", "sub", "x.deck"}));
}

TEST(Outputs, StandardOutputAppendedToAnInputIsRefused) {
    const Scratch dir;
    write_file(dir / "x.deck", "TITLE KEEP\n");
    const int saved = ::dup(STDOUT_FILENO);
    const int fd = ::open((dir / "x.deck").c_str(), O_WRONLY | O_APPEND);
    ::dup2(fd, STDOUT_FILENO);  // as a shell's `>> x.deck`
    fe::Outputs outputs;
    outputs.input("the deck", dir / "x.deck");
    outputs.primary("--report", "", text("the report"));
    const std::string message = message_thrown([&] { outputs.write_all(); });
    ::dup2(saved, STDOUT_FILENO);
    ::close(fd);
    ::close(saved);
    EXPECT_EQ(message, "starhorizon: --report - (standard output) is the deck '" + (dir / "x.deck") +
                           "', an input: refusing to overwrite it");
    EXPECT_EQ(read_file(dir / "x.deck"), "TITLE KEEP\n");
}

TEST(Outputs, TwoOutputsNeverShareAFile) {
    const Scratch dir;
    fe::Outputs same;
    same.output("--report", dir / "out.txt", text("a"));
    same.output("--json", dir.path().string() + "/./out.txt", text("b"));
    EXPECT_EQ(failure_thrown([&] { same.check(); }).status, ExitStatus::usage);
    fe::Outputs both;
    both.primary("--report", "-", text("a"));
    both.output("--json", "-", text("b"));
    EXPECT_NE(message_thrown([&] { both.check(); }).find("would mix on standard output"), std::string::npos);
    fe::Outputs null;  // the null device takes any number of them
    null.output("--report", "/dev/null", text("a"));
    null.output("--json", "/dev/null", text("b"));
    EXPECT_NO_THROW(null.write_all());
    EXPECT_TRUE(dir.names().empty());
}

TEST(Outputs, TheBundledDataAndAnSpkFilesProvenanceAreInputs) {
    const Scratch dir;
    fs::create_directories(dir.path() / "data/stars");
    fs::create_directories(dir.path() / "data/ephemeris");
    write_file(dir / "data/stars/catalog.tsv", "stars");
    write_file(dir / "data/ephemeris/x.provenance", "provenance");
    const char* before = std::getenv("STARHORIZON_DATA_DIR");
    const std::string saved = before ? before : "";
    ::setenv("STARHORIZON_DATA_DIR", (dir / "data").c_str(), 1);
    for (const char* name : {"data/stars/catalog.tsv", "data/ephemeris/x.provenance"}) {
        fe::Outputs outputs;
        fe::add_bundled_inputs(outputs);
        outputs.output("--json", dir / name, text("{}"));
        EXPECT_NE(message_thrown([&] { outputs.check(); }).find("is the bundled data file"),
                  std::string::npos)
            << name;
    }
    if (before) {
        ::setenv("STARHORIZON_DATA_DIR", saved.c_str(), 1);
    } else {
        ::unsetenv("STARHORIZON_DATA_DIR");
    }
    // The library's own data folder (the build's data/), found without the variable.
    fe::Outputs own;
    fe::add_bundled_inputs(own);
    own.output("--json", (source_dir / "data/ephemeris/de440-1960-2040.provenance").string(), text("{}"));
    EXPECT_EQ(failure_thrown([&] { own.check(); }).status, ExitStatus::usage);
    // A checked SPK file's provenance, though it does not exist yet.
    fe::Outputs spk;
    fe::add_spk_inputs(spk, "the SPK file", dir / "y.bsp");
    spk.output("--json", dir / "y.provenance", text("{}"));
    EXPECT_NE(message_thrown([&] { spk.check(); }).find("is its provenance file"), std::string::npos);
    EXPECT_EQ(read_file(dir / "data/ephemeris/x.provenance"), "provenance");
}

TEST(Outputs, WrittenWholeOrNotAtAll) {
    const Scratch dir;
    write_file(dir / "old.txt", "old");
    ::chmod((dir / "old.txt").c_str(), 0640);
    {
        fe::Outputs outputs;
        outputs.output("--report", dir / "old.txt", text("new"));
        outputs.output("--json", dir / "new.json", [](std::ostream& os) {
            os << std::string(100000, 'x');
            throw sh::Error(sh::ErrorCode::singular_matrix, "the writer failed");
        });
        EXPECT_EQ(message_thrown([&] { outputs.write_all(); }), "the writer failed");
    }
    EXPECT_EQ(dir.names(), (std::vector<std::string>{"old.txt"}));
    EXPECT_EQ(read_file(dir / "old.txt"), "old");
    {
        fe::Outputs outputs;
        outputs.output("--report", dir / "old.txt", text("new"));
        outputs.output("--json", "/dev/full", text(std::string(100000, 'x')));
        EXPECT_EQ(message_thrown([&] { outputs.write_all(); }),
                  "cannot write --json '/dev/full': No space left on device");
    }
    EXPECT_EQ(read_file(dir / "old.txt"), "old");
    {
        fe::Outputs outputs;
        outputs.output("--report", dir / "old.txt", text("new"));
        outputs.output("--json", dir / "nowhere/x.json", text("{}"));
        EXPECT_EQ(failure_thrown([&] { outputs.write_all(); }).code, "io");
    }
    {
        fe::Outputs outputs;
        outputs.output("--report", dir / "old.txt", text("new"));
        outputs.output("--json", dir / "new.json", text("{}"));
        outputs.write_all();
    }
    EXPECT_EQ(dir.names(), (std::vector<std::string>{"new.json", "old.txt"}));
    EXPECT_EQ(read_file(dir / "old.txt"), "new");
    struct stat st {};
    ASSERT_EQ(::stat((dir / "old.txt").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 07777, 0640U);  // the mode the file had
}

// A signal that arrives while the outputs are written removes the temporary files and ends the
// process as the signal would have.
class OutputsSignal : public ::testing::TestWithParam<int> {};

TEST_P(OutputsSignal, LeavesNoTemporaryFile) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    const Scratch dir;
    const int signal_number = GetParam();
    EXPECT_EXIT(
        {
            std::signal(signal_number, SIG_DFL);
            fe::Outputs outputs;
            outputs.output("--report", dir / "report.txt", text(std::string(100000, 'r')));
            outputs.output("--json", dir / "out.json", [signal_number](std::ostream& os) {
                os << std::string(100000, 'j');
                os.flush();
                std::raise(signal_number);
            });
            outputs.write_all();
            std::exit(0);
        },
        ::testing::KilledBySignal(signal_number), "");
    EXPECT_TRUE(dir.names().empty());
}

INSTANTIATE_TEST_SUITE_P(Signals, OutputsSignal, ::testing::Values(SIGTERM, SIGINT, SIGHUP, SIGPIPE),
                         [](const auto& info) {
                             switch (info.param) {
                                 case SIGTERM:
                                     return std::string("SIGTERM");
                                 case SIGINT:
                                     return std::string("SIGINT");
                                 case SIGHUP:
                                     return std::string("SIGHUP");
                                 default:
                                     return std::string("SIGPIPE");
                             }
                         });

TEST(Outputs, ASignalThatIsHandledIsLeftToItsHandler) {
    const Scratch dir;
    static volatile std::sig_atomic_t seen = 0;
    const auto previous = std::signal(SIGUSR1, [](int) { seen = 1; });
    fe::Outputs outputs;
    outputs.output("--json", dir / "out.json", [](std::ostream& os) {
        os << "{}";
        std::raise(SIGUSR1);
    });
    outputs.write_all();
    std::signal(SIGUSR1, previous);
    EXPECT_EQ(seen, 1);
    EXPECT_EQ(read_file(dir / "out.json"), "{}");
}

namespace {

// An exception thrown where no exception may go (as nlohmann::json's destructor, which allocates
// while it frees a large tree, throws std::bad_alloc): std::terminate.
void (*volatile throw_bad_alloc)() = [] { throw std::bad_alloc(); };
void out_of_memory_in_a_destructor() noexcept {
    throw_bad_alloc();
}

}  // namespace

TEST(Outputs, TerminateLeavesNoTemporaryFileAndExits4) {
    GTEST_FLAG_SET(death_test_style, "threadsafe");
    const Scratch dir;
    EXPECT_EXIT(
        {
            fe::install_terminate_handler();
            fe::Outputs outputs;
            outputs.output("--report", dir / "report.txt", text("report"));
            outputs.output("--json", dir / "out.json", [](std::ostream& os) {
                os << std::string(100000, 'j');
                out_of_memory_in_a_destructor();
            });
            outputs.write_all();
            std::exit(0);
        },
        ::testing::ExitedWithCode(4), "^starhorizon: out of memory\n$");
    EXPECT_TRUE(dir.names().empty());
}

// --- the Monte Carlo's cancellation hook -----------------------------------------------------

TEST(MonteCarloCancel, StopsBetweenRuns) {
    const auto catalog = sh::astro::StarCatalog::bundled();
    const sh::deck::Scenario scenario = sh::deck::read_scenario_file(
        (source_dir / "data/scenarios/apollo8-translunar.json").string(), catalog);
    sh::analysis::MonteCarloSettings settings;
    settings.runs = 5000;
    settings.threads = 2;
    int asked = 0;
    int stop_after = 3;
    settings.cancelled = [&] { return ++asked > stop_after; };
    const sh::analysis::MonteCarlo mc(scenario, settings, catalog);
    EXPECT_THROW((void)mc.run(0, settings.runs), sh::analysis::MonteCarloCancelled);
    EXPECT_EQ(asked, 4);
    stop_after = settings.runs;  // never: every run made
    EXPECT_EQ(mc.run(0, 10).outcomes.size(), 10U);
}
