// The whole process: `starhorizon process data/decks/apollo8-translunar.deck` as a user runs it
// (exec, dynamic loading, the star catalog, the SPK file, the deck, the prediction, both
// methods, the report to /dev/null). Goal: at least 3 times faster than the code before the
// structure step (26 ms on the EPYC CI machine).
// Run: make bench, or build/bin/bench_startup; STARHORIZON_CLI=/path/to/starhorizon measures
// another build of the CLI side by side (the README's figures: the commit before that step).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

namespace {

// The CLI beside this benchmark (build/bin), unless STARHORIZON_CLI names another.
std::string cli_path() {
    if (const char* given = std::getenv("STARHORIZON_CLI")) return given;
    char self[PATH_MAX];
    const ssize_t n = ::readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) throw std::runtime_error("cannot find the benchmark's own path");
    const std::string exe(self, static_cast<std::size_t>(n));
    return exe.substr(0, exe.rfind('/') + 1) + "starhorizon";
}

// Runs the CLI once, its output to /dev/null; throws unless it exits 0.
void run_once(const std::string& cli, const std::string& deck) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    std::vector<std::string> args = {cli, "process", deck};
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int spawned = posix_spawn(&pid, cli.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) throw std::runtime_error("cannot start " + cli);
    int status = 0;
    if (::waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        throw std::runtime_error(cli + " process " + deck + " failed");
    }
}

void BM_WholeProcessTranslunarDeck(benchmark::State& state) {
    const std::string cli = cli_path();
    const std::string deck = std::string(STARHORIZON_SOURCE_DIR) + "/data/decks/apollo8-translunar.deck";
    for (auto _ : state) run_once(cli, deck);
    state.SetLabel(cli);
}
BENCHMARK(BM_WholeProcessTranslunarDeck)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
