// Loop overhead of the installed Google Benchmark library (Debian's libbenchmark is a debug
// build): see reports/README.md, "Google Benchmark's debug build". Not part of the build:
//   g++ -O2 -std=c++17 reports/gb_overhead.cpp -o /tmp/gb_overhead -lbenchmark -lpthread
//   /tmp/gb_overhead --benchmark_min_time=0.5
#include <benchmark/benchmark.h>
#include <chrono>

static void empty_loop(benchmark::State& state) {
    for (auto _ : state) benchmark::ClobberMemory();
}
BENCHMARK(empty_loop);

static void pause_resume(benchmark::State& state) {
    for (auto _ : state) {
        state.PauseTiming();
        state.ResumeTiming();
    }
}
BENCHMARK(pause_resume);

static void manual_time(benchmark::State& state) {
    for (auto _ : state) state.SetIterationTime(1e-6);
}
BENCHMARK(manual_time)->UseManualTime();

BENCHMARK_MAIN();
