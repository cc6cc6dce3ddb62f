// Fixed point (S4): accuracy and speed of our Q31.32 atan2 and sqrt against libfixmath (Q16.16,
// Debian libfixmath-dev), float and double, and of the full static solve in fixed, float and double,
// on the same inputs in one run. Accuracy is in the counters: max_err / rms_err (atan2 and the
// static solve in degrees, sqrt relative), against double on the double inputs.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

extern "C" {
#include <libfixmath/fix16.h>
}

#include "mwd/algo/fixed.hpp"
#include "mwd/algo/static_solution.hpp"

namespace {

using mwd::algo::Q32;
constexpr double kR2D = 57.295779513082320876798;
constexpr std::size_t kN = 4096;

/// 4096 points on the unit circle (uniform angle), and 4096 sqrt arguments log-uniform in [1e-2, 1e4].
struct Pairs {
  std::array<double, kN> y{}, x{}, v{};
  Pairs() {
    std::mt19937_64 rng(4248);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < kN; ++i) {
      const double a = (u(rng) * 2.0 - 1.0) * 3.141592653589793;
      y[i] = std::sin(a);
      x[i] = std::cos(a);
      v[i] = std::pow(10.0, -2.0 + 6.0 * u(rng));
    }
  }
};
const Pairs& pairs() {
  static const Pairs p;
  return p;
}

struct Err {
  double max = 0, sum_sq = 0;
  void add(double e) {
    max = std::max(max, std::fabs(e));
    sum_sq += e * e;
  }
  void report(benchmark::State& st, double n) const {
    st.counters["max_err"] = max;
    st.counters["rms_err"] = std::sqrt(sum_sq / n);
  }
};

double wrap(double e) {
  if (e > 3.141592653589793) e -= 2 * 3.141592653589793;
  if (e < -3.141592653589793) e += 2 * 3.141592653589793;
  return e;
}

/// One atan2 flavour: `conv` makes its inputs from doubles, `fn` computes, `back` returns radians.
template <class In, class Conv, class Fn, class Back>
void atan2_bench(benchmark::State& st, Conv conv, Fn fn, Back back) {
  const Pairs& p = pairs();
  std::array<In, kN> y{}, x{};
  for (std::size_t i = 0; i < kN; ++i) {
    y[i] = conv(p.y[i]);
    x[i] = conv(p.x[i]);
  }
  Err e;
  for (std::size_t i = 0; i < kN; ++i) e.add(wrap(back(fn(y[i], x[i])) - std::atan2(p.y[i], p.x[i])) * kR2D);
  std::size_t i = 0;
  for (auto _ : st) {
    auto r = fn(y[i], x[i]);
    benchmark::DoNotOptimize(r);
    i = (i + 1) & (kN - 1);
  }
  e.report(st, static_cast<double>(kN));
}

template <class In, class Conv, class Fn, class Back>
void sqrt_bench(benchmark::State& st, Conv conv, Fn fn, Back back) {
  const Pairs& p = pairs();
  std::array<In, kN> v{};
  for (std::size_t i = 0; i < kN; ++i) v[i] = conv(p.v[i]);
  Err e;
  for (std::size_t i = 0; i < kN; ++i) {
    const double want = std::sqrt(p.v[i]);
    e.add((back(fn(v[i])) - want) / want);
  }
  std::size_t i = 0;
  for (auto _ : st) {
    auto r = fn(v[i]);
    benchmark::DoNotOptimize(r);
    i = (i + 1) & (kN - 1);
  }
  e.report(st, static_cast<double>(kN));
}

void BM_Atan2_Q32(benchmark::State& st) {
  atan2_bench<Q32>(st, [](double v) { return Q32(v); }, [](Q32 y, Q32 x) { return atan2(y, x); },
                   [](Q32 r) { return static_cast<double>(r); });
}
void BM_Atan2_Fix16(benchmark::State& st) {
  atan2_bench<fix16_t>(st, [](double v) { return fix16_from_dbl(v); },
                       [](fix16_t y, fix16_t x) { return fix16_atan2(y, x); }, [](fix16_t r) { return fix16_to_dbl(r); });
}
void BM_Atan2_Float(benchmark::State& st) {
  atan2_bench<float>(st, [](double v) { return static_cast<float>(v); }, [](float y, float x) { return std::atan2(y, x); },
                     [](float r) { return static_cast<double>(r); });
}
void BM_Atan2_Double(benchmark::State& st) {
  atan2_bench<double>(st, [](double v) { return v; }, [](double y, double x) { return std::atan2(y, x); },
                      [](double r) { return r; });
}

void BM_Sqrt_Q32(benchmark::State& st) {
  sqrt_bench<Q32>(st, [](double v) { return Q32(v); }, [](Q32 v) { return sqrt(v); },
                  [](Q32 r) { return static_cast<double>(r); });
}
void BM_Sqrt_Fix16(benchmark::State& st) {
  sqrt_bench<fix16_t>(st, [](double v) { return fix16_from_dbl(v); }, [](fix16_t v) { return fix16_sqrt(v); },
                      [](fix16_t r) { return fix16_to_dbl(r); });
}
void BM_Sqrt_Float(benchmark::State& st) {
  sqrt_bench<float>(st, [](double v) { return static_cast<float>(v); }, [](float v) { return std::sqrt(v); },
                    [](float r) { return static_cast<double>(r); });
}
void BM_Sqrt_Double(benchmark::State& st) {
  sqrt_bench<double>(st, [](double v) { return v; }, [](double v) { return std::sqrt(v); }, [](double r) { return r; });
}

/// The full static solve on 4096 poses (inclination 3°..177°, any azimuth/toolface, dip ±70°):
/// solves/s, and the max angle difference (inc, azi, tf) from double on the same poses.
template <class T>
void BM_StaticSolveVsDouble(benchmark::State& st) {
  static const auto inputs = [] {
    struct In {
      std::array<mwd::algo::Vec3<double>, kN> g, m;
    } in;
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (std::size_t i = 0; i < kN; ++i)
      mwd::algo::forward_model<double>(0.05 + 3.04 * u(rng), 6.28 * u(rng), 6.28 * u(rng), -1.2 + 2.4 * u(rng), in.g[i],
                                       in.m[i]);
    return in;
  }();
  std::array<mwd::algo::Vec3<T>, kN> g, m;
  for (std::size_t i = 0; i < kN; ++i) {
    g[i] = inputs.g[i].template cast<T>();
    m[i] = inputs.m[i].template cast<T>();
  }
  const mwd::algo::SolverConfig<T> cfg;
  const mwd::algo::SolverConfig<double> cfg_d;
  double max_err = 0;
  for (std::size_t i = 0; i < kN; ++i) {
    const auto s = mwd::algo::solve_static<T>(g[i], m[i], cfg);
    const auto d = mwd::algo::solve_static<double>(inputs.g[i], inputs.m[i], cfg_d);
    for (double e : {static_cast<double>(s.inc_rad) - d.inc_rad, static_cast<double>(s.azi_rad) - d.azi_rad,
                     static_cast<double>(s.tf_rad) - d.tf_rad})
      max_err = std::max(max_err, std::fabs(wrap(e)) * kR2D);
  }
  std::size_t i = 0;
  for (auto _ : st) {
    auto s = mwd::algo::solve_static<T>(g[i], m[i], cfg);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & (kN - 1);
  }
  st.counters["max_err"] = max_err;
  st.counters["solves_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_Atan2_Q32)->Name("Fixed/atan2/ours_Q31.32");
BENCHMARK(BM_Atan2_Fix16)->Name("Fixed/atan2/libfixmath_Q16.16");
BENCHMARK(BM_Atan2_Float)->Name("Fixed/atan2/float");
BENCHMARK(BM_Atan2_Double)->Name("Fixed/atan2/double");
BENCHMARK(BM_Sqrt_Q32)->Name("Fixed/sqrt/ours_Q31.32");
BENCHMARK(BM_Sqrt_Fix16)->Name("Fixed/sqrt/libfixmath_Q16.16");
BENCHMARK(BM_Sqrt_Float)->Name("Fixed/sqrt/float");
BENCHMARK(BM_Sqrt_Double)->Name("Fixed/sqrt/double");
BENCHMARK(BM_StaticSolveVsDouble<Q32>)->Name("Fixed/StaticSolve/fixed");
BENCHMARK(BM_StaticSolveVsDouble<float>)->Name("Fixed/StaticSolve/float");
BENCHMARK(BM_StaticSolveVsDouble<double>)->Name("Fixed/StaticSolve/double");
