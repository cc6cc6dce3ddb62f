// mwd-bench: measured speed of the algorithm core. `mwd-bench` runs the Google Benchmark suite
// (all Google Benchmark flags apply, e.g. --benchmark_filter=Static); `mwd-bench dynamic` the
// accuracy benchmark of the correction methods (bench/dynamic.cpp).
#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <exception>
#include <random>

#include <string>

#include "directional.hpp"
#include "dynamic.hpp"
#include "mwd/algo/static_solution.hpp"
#include "mwd/sim/run.hpp"

namespace {

template <class T>
struct Inputs {
  static constexpr std::size_t kN = 1024;
  std::array<mwd::algo::Vec3<T>, kN> g, m;
  Inputs() {
    std::mt19937_64 rng(42);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < kN; ++i) {
      mwd::algo::Vec3<double> gd, md;
      mwd::algo::forward_model<double>(0.05 + 3.0 * u(rng), 6.28 * u(rng), 6.28 * u(rng), -1.2 + 2.4 * u(rng), gd, md);
      g[i] = gd.cast<T>();
      m[i] = md.cast<T>();
    }
  }
};

template <class T>
void BM_StaticSolve(benchmark::State& state) {
  static const Inputs<T> in;
  const mwd::algo::SolverConfig<T> cfg;
  std::size_t i = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop variable is unused by design
    auto s = mwd::algo::solve_static<T>(in.g[i], in.m[i], cfg);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & (Inputs<T>::kN - 1);
  }
  state.counters["solves_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

/// Simulated frames through the whole firmware path on one core: simulated probe physics and ADC
/// codes → sampler → front end (calibration, fault checks) → pipeline (method) → result.
void BM_SimulatedFrames(benchmark::State& state) {
  mwd::sim::RunConfig cfg;
  cfg.sc.profile = state.range(1) ? mwd::sim::Profile::kSine : mwd::sim::Profile::kStatic;
  cfg.frames = 100000;
  cfg.pipe.method = static_cast<mwd::fw::Method>(state.range(0));
  std::uint64_t frames = 0;
  for (auto _ : state) {  // NOLINT(clang-analyzer-deadcode.DeadStores): Google Benchmark's loop variable is unused by design
    mwd::sim::RunResult r;
    if (mwd::sim::run_scenario(cfg, r) != nullptr) state.SkipWithError("run failed");
    frames += r.err.frames;
    benchmark::DoNotOptimize(r);
  }
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(mwd::fw::to_string(cfg.pipe.method)) + (state.range(1) ? " sine" : " static"));
}

}  // namespace

BENCHMARK(BM_SimulatedFrames)->Args({0, 0})->Args({0, 1})->Args({3, 1})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_StaticSolve<double>)->Name("StaticSolve/double");
BENCHMARK(BM_StaticSolve<float>)->Name("StaticSolve/float");

static int tool_main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "dynamic") return mwd::bench::dynamic_main(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "directional") return mwd::bench::directional_main(argc, argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// An exception escaping main would end the program without a word (std::terminate): report it.
int main(int argc, char** argv) {
  try {
    return tool_main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mwd-bench: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "mwd-bench: unknown exception\n");
  }
  return 2;
}
