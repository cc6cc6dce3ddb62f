// Prints hashes of Q31.32 results (functions on a grid; the static solution over the sphere), for
// comparison between targets: tests/cross/run_arm_hash.sh builds this for x86-64 and for 32-bit ARM
// (no __int128: the uint64 paths) and runs the ARM build under qemu-user. No gtest: a plain program.
#include <cstdint>
#include <cstdio>

#include "mwd/algo/fixed.hpp"
#include "mwd/algo/static_solution.hpp"

using mwd::algo::Q32;

namespace {
std::uint64_t g_h = 1469598103934665603ull;
void mix(Q32 v) {
  for (int i = 0; i < 8; ++i) {
    g_h ^= (static_cast<std::uint64_t>(v.raw()) >> (8 * i)) & 0xFFu;
    g_h *= 1099511628211ull;
  }
}
}  // namespace

int main() {
  for (int i = -2000; i <= 2000; ++i) {
    const Q32 a = Q32(i) * Q32(0.0123456789);
    mix(sin(a));
    mix(cos(a));
    mix(sqrt(abs(a)));
    mix(hypot(a, Q32(0.3)));
    mix(atan2(a, Q32(0.7) - a));
    mix(a / Q32(0.37));
    mix(a * a * a);
  }
  std::printf("functions %016llx\n", static_cast<unsigned long long>(g_h));
  g_h = 1469598103934665603ull;
  const mwd::algo::SolverConfig<Q32> cfg;
  for (int inc = 0; inc <= 180; inc += 5) {
    for (int azi = 0; azi < 360; azi += 15) {
      for (int tf = 0; tf < 360; tf += 15) {
        mwd::algo::Vec3<Q32> g, m;
        mwd::algo::forward_model<Q32>(mwd::algo::deg2rad(Q32(inc)), mwd::algo::deg2rad(Q32(azi)),
                                      mwd::algo::deg2rad(Q32(tf)), mwd::algo::deg2rad(Q32(60)), g, m);
        const auto s = mwd::algo::solve_static<Q32>(g, m, cfg);
        for (Q32 v : {s.inc_rad, s.azi_rad, s.tf_rad, s.gtotal_g, s.btotal_rel, s.dip_rad}) mix(v);
        mix(Q32(static_cast<long long>(s.flags)));
      }
    }
  }
  std::printf("static_solution %016llx\n", static_cast<unsigned long long>(g_h));
  return 0;
}
