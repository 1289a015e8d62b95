/// Start-up time of the accelbench program (issue 19: commands that write no image start in
/// <= 30 ms): each iteration spawns `accelbench ARGS...` with its output to /dev/null and waits
/// for it; the manual time is the wall time from spawn to exit.
///
///     build/bench/accelbench_bench_startup [--accelbench PATH] [Google Benchmark flags]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern char** environ;

namespace {

std::string g_accelbench = ACCELBENCH_CLI;

/// Run the program once; false if it could not be started or did not exit with status 0.
bool run_once(const std::vector<std::string>& args) {
    std::vector<char*> argv;
    argv.push_back(g_accelbench.data());
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (rc != 0) return false;
    int status = 0;
    if (waitpid(pid, &status, 0) != pid) return false;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void startup(benchmark::State& state, std::vector<std::string> args) {
    for (auto _ : state) {
        const auto t0 = std::chrono::steady_clock::now();
        const bool ok = run_once(args);
        const auto t1 = std::chrono::steady_clock::now();
        if (!ok) {
            state.SkipWithError(("accelbench failed to run: " + g_accelbench).c_str());
            break;
        }
        state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    }
}

} // namespace

int main(int argc, char** argv) {
    // Our own flag first (Google Benchmark rejects flags it does not know).
    std::vector<char*> rest{argv[0]};
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--accelbench") == 0 && i + 1 < argc)
            g_accelbench = argv[++i];
        else
            rest.push_back(argv[i]);
    }
    int n = int(rest.size());
    const std::string scene = std::string(ACCELBENCH_SOURCE_DIR) + "/scenes/cornell-box.json";
    benchmark::RegisterBenchmark("startup/help", startup, std::vector<std::string>{"--help"})
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("startup/list", startup, std::vector<std::string>{"list"})
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark("startup/info", startup, std::vector<std::string>{"info", scene})
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
    benchmark::Initialize(&n, rest.data());
    if (benchmark::ReportUnrecognizedArguments(n, rest.data())) return 2;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
