// Q31.32 fixed point: the scalar for processors without an FPU (S4).
//
// Format. Signed 64-bit storage, 32 fractional bits: value = raw · 2⁻³². Range ±2³¹ (≈ ±2.1e9),
// resolution 2⁻³² ≈ 2.3e-10. One type serves the whole pipeline, because the algorithm code is
// shared with float and double and must not change: it carries magnetometer values in nT (~1e5),
// temperature polynomials (dt³ ~ 1e7), supply volts, g with ~1e-7 resolution, angles in rad and
// time differences from 1 µs to seconds. No 32-bit Q format holds that range and resolution.
//
// Arithmetic (all integer, no floating point at run time, bit-identical on every target):
//   + − × ÷ round to nearest (ties away from zero) and saturate at the rails ±(2⁶³−1)·2⁻³².
//   The rails are sticky, like infinities: any operation with a saturated operand gives a rail, and
//   isfinite() is false at the rails, so saturated results are caught by the algorithms' checks.
//   Division by zero gives the rail with the numerator's sign (+ for 0/0).
//   Products are 64×64→128 bits and quotients 128/64 bits, written with uint64 arithmetic only
//   (32-bit ARM has no __int128); where the compiler has unsigned __int128 it is used as a fast
//   path, and tests/unit/test_fixed.cpp proves both paths give the same bits.
//   The portable product is four 32×32→64 partial products. On armv6-m (Cortex-M0: MULS only, no
//   UMULL, no divide, no CLZ; MWD_FIXED_ARMV6M) each partial product is built from four 16×16→32
//   MULS instead of a __aeabi_lmul call, and partial products with a zero factor word are skipped;
//   mul_shift takes its shift as a template argument (constant shifts, no __lshrdi3/__ashldi3).
//   The Q31.32 product there sums the words' partial products shifted into place (no 128-bit
//   product, mul_q32_mag); + − × are out-of-line kernels on raw int64 (in and out in registers;
//   a Q32 by value would return through memory); the division's reciprocal digit comes from a
//   table and two Newton steps, and isqrt64 above 2³² from one Karatsuba square-root step.
//   tests: mwd_fixed_armv6m_tests builds that code on the host (MWD_FIXED_FORCE_ARMV6M) and
//   compares it with the __int128 paths. Q32(double) at run time is computed from the IEEE fields
//   (integer only), at compile time with double arithmetic; both give the same bits (tested).
//   No signed overflow anywhere: magnitudes are handled in unsigned arithmetic.
// Functions (found by ADL from algo/scalar.hpp): sqrt, hypot (exact integer square root of a
// 128-bit value, rounded to nearest), atan2 (octant reduction, the ratio rounded to 2⁻³², cubic
// Taylor segments on a 128-entry table; ≈ 2.5e-10 rad), sin/cos (range reduction by n·π/2 in
// 128 bits, Taylor polynomials of degrees 13/14 on [−π/4, π/4] in Q2.62; correctly rounded to
// Q31.32 over the tested range), abs, isfinite. The polynomials' products (sin/cos, atan2) leave
// out the low words' product (< 4·2⁻⁶², mul_q62_short) on every target.
// The tables are computed at compile time (constexpr double arithmetic: exactly rounded IEEE
// operations, so every compiler produces the same integers).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

#include <Eigen/Core>

namespace mwd::algo {
namespace fixed {

namespace detail {

struct U128 {
  std::uint64_t hi = 0, lo = 0;
};

constexpr std::uint64_t kMask32 = 0xFFFFFFFFull;

// MWD_FIXED_ARMV6M: the primitives for cores without a 32×32→64 multiply, a divide or CLZ
// (armv6-m: Cortex-M0/M0+/M1). Defined there, and by MWD_FIXED_FORCE_ARMV6M so that a host test
// builds the same code and compares its bits with the __int128 paths.
#if defined(__ARM_ARCH_6M__) || defined(MWD_FIXED_FORCE_ARMV6M)
#define MWD_FIXED_ARMV6M 1
#endif
// armv6-m: the arithmetic kernels out of line (see Q32's operators).
#if defined(MWD_FIXED_ARMV6M) && (defined(__GNUC__) || defined(__clang__))
#define MWD_FIXED_OUTLINE __attribute__((noinline))
#else
#define MWD_FIXED_OUTLINE
#endif
// armv6-m compiled for the target (not the host's MWD_FIXED_FORCE_ARMV6M): + and × as naked
// Thumb-1 functions (add_raw_thumb1, mul_raw_thumb1: the common cases in assembly, a call of the
// C++ for the rest), the word products in inline assembly. GCC's code for the same C++ keeps
// 64-bit values on the stack (eight low registers) and spends ~130 instructions on a product;
// the assembly ~50 with its call. Same bits as the C++: the image's self-test
// (firmware/app/mcu_main.cpp) compares both on random and edge operands, and the cortex-m0 tests
// compare the image's results with the host's (__int128 arithmetic).
#if defined(__ARM_ARCH_6M__) && defined(__GNUC__) && !defined(MWD_FIXED_NO_ASM)
#define MWD_FIXED_THUMB1_ASM 1
#endif
// For the few tiny helpers on every path that -Os would otherwise call out of line.
#if defined(__GNUC__) || defined(__clang__)
#define MWD_FIXED_INLINE inline __attribute__((always_inline))
#else
#define MWD_FIXED_INLINE inline
#endif

/// 32×32→64 unsigned product. armv6-m has only MULS (32×32→32), and GCC calls __aeabi_lmul
/// (a 64×64 product) for a widening uint64 multiply; four 16×16→32 products (Hacker's Delight
/// mulhu, no carries to propagate) are about 20 instructions instead.
#if defined(MWD_FIXED_THUMB1_ASM)
// In Thumb-1 assembly on the target (GCC's code for the C++ below takes ~25 instructions; this
// 17): not constexpr there (no asm in constant evaluation before C++20; nothing needs it).
MWD_FIXED_INLINE std::uint64_t mul32x32(std::uint32_t a, std::uint32_t b) {
  std::uint32_t al = a, bl = b, ah, bh, t;
  __asm__(
      ".syntax unified\n\t"
      "lsrs %[ah], %[al], #16\n\t"
      "uxth %[al], %[al]\n\t"
      "lsrs %[bh], %[bl], #16\n\t"
      "uxth %[bl], %[bl]\n\t"
      "movs %[t], %[al]\n\t"
      "muls %[t], %[bl]\n\t"        // p00 = al·bl
      "muls %[al], %[bh]\n\t"       // p01 = al·bh
      "muls %[bh], %[ah]\n\t"       // p11 = bh·ah
      "muls %[ah], %[bl]\n\t"       // p10 = ah·bl
      "adds %[al], %[al], %[ah]\n\t"  // mid = p01 + p10, carry of weight 2⁴⁸
      "bcc 1f\n\t"
      "movs %[ah], #1\n\t"
      "lsls %[ah], %[ah], #16\n\t"
      "adds %[bh], %[bh], %[ah]\n"
      "1:\n\t"
      "lsrs %[ah], %[al], #16\n\t"
      "lsls %[al], %[al], #16\n\t"
      "adds %[t], %[t], %[al]\n\t"  // low word
      "adcs %[bh], %[ah]"             // high word
      : [al] "+l"(al), [bl] "+l"(bl), [ah] "=&l"(ah), [bh] "=&l"(bh), [t] "=&l"(t)
      :
      : "cc");
  return (static_cast<std::uint64_t>(bh) << 32) | t;
}
#endif
/// mul32x32 in C++ (the assembly's reference in the image's self-test).
MWD_FIXED_INLINE constexpr std::uint64_t mul32x32_c(std::uint32_t a, std::uint32_t b) {
#if defined(MWD_FIXED_ARMV6M)
  const std::uint32_t a0 = a & 0xFFFFu, a1 = a >> 16, b0 = b & 0xFFFFu, b1 = b >> 16;
  const std::uint32_t p00 = a0 * b0;
  const std::uint32_t t = a1 * b0 + (p00 >> 16);      // ≤ (2¹⁶−1)² + 2¹⁶ − 1 < 2³²
  const std::uint32_t w = a0 * b1 + (t & 0xFFFFu);    // likewise
  const std::uint32_t hi = a1 * b1 + (t >> 16) + (w >> 16);
  const std::uint32_t lo = (w << 16) | (p00 & 0xFFFFu);
  return (static_cast<std::uint64_t>(hi) << 32) | lo;
#else
  return static_cast<std::uint64_t>(a) * b;  // one UMULL (or a mul instruction) elsewhere
#endif
}
#if !defined(MWD_FIXED_THUMB1_ASM)
MWD_FIXED_INLINE constexpr std::uint64_t mul32x32(std::uint32_t a, std::uint32_t b) { return mul32x32_c(a, b); }
#define MWD_FIXED_MUL_CONSTEXPR constexpr
#else
#define MWD_FIXED_MUL_CONSTEXPR inline  // mul32x32 is assembly there
#endif

constexpr std::uint32_t lo32(std::uint64_t v) { return static_cast<std::uint32_t>(v); }
constexpr std::uint32_t hi32(std::uint64_t v) { return static_cast<std::uint32_t>(v >> 32); }

/// Full 64×64→128 product, uint64 arithmetic only: four 32×32→64 partial products (on armv6-m
/// only those whose factors are both non-zero: values below 1.0 have a zero high word).
MWD_FIXED_MUL_CONSTEXPR U128 mul_u64_portable(std::uint64_t a, std::uint64_t b) {
  const std::uint32_t a0 = lo32(a), a1 = hi32(a), b0 = lo32(b), b1 = hi32(b);
#if defined(MWD_FIXED_ARMV6M)
  const std::uint64_t p00 = mul32x32(a0, b0);
  const std::uint64_t p01 = b1 != 0 ? mul32x32(a0, b1) : 0;
  const std::uint64_t p10 = a1 != 0 ? mul32x32(a1, b0) : 0;
  const std::uint64_t p11 = a1 != 0 && b1 != 0 ? mul32x32(a1, b1) : 0;
#else
  const std::uint64_t p00 = mul32x32(a0, b0), p01 = mul32x32(a0, b1), p10 = mul32x32(a1, b0),
                      p11 = mul32x32(a1, b1);
#endif
  const std::uint64_t mid = (p00 >> 32) + (p01 & kMask32) + (p10 & kMask32);
  U128 r;
  r.lo = (mid << 32) | (p00 & kMask32);
  r.hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
  return r;
}

constexpr int clz64(std::uint64_t v) {
  int n = 0;
  if (v == 0) return 64;
  while (!(v & (1ull << 63))) {
    v <<= 1;
    ++n;
  }
  return n;
}

/// Leading zeros of a non-zero 32-bit word by binary search (armv6-m has no CLZ; __builtin_clz
/// would be a library call there).
MWD_FIXED_INLINE constexpr int clz32_soft(std::uint32_t x) {
  int n = 0;
  if (x < 0x10000u) {
    n += 16;
    x <<= 16;
  }
  if (x < 0x1000000u) {
    n += 8;
    x <<= 8;
  }
  if (x < 0x10000000u) {
    n += 4;
    x <<= 4;
  }
  if (x < 0x40000000u) {
    n += 2;
    x <<= 2;
  }
  if (x < 0x80000000u) n += 1;
  return n;
}

inline int clz64_fast(std::uint64_t v) {
#if defined(MWD_FIXED_ARMV6M)
  return v == 0 ? 64 : (hi32(v) != 0 ? clz32_soft(hi32(v)) : 32 + clz32_soft(lo32(v)));
#elif defined(__GNUC__) || defined(__clang__)
  return v == 0 ? 64 : __builtin_clzll(v);
#else
  return clz64(v);
#endif
}

#if defined(MWD_FIXED_ARMV6M)
// The 128/64 division on armv6-m, on 32-bit words and without any library call (no __udivmoddi4,
// __clzdi2 or 64-bit shift helpers): Knuth's algorithm D in base β = 2³² on the normalised divisor;
// each quotient digit is estimated from the top two numerator words and the top divisor word by a
// 2-by-1 division with a precomputed reciprocal (Möller & Granlund, "Improved division by
// invariant integers", 2011), which gives floor((u2·β + u1)/d1), then corrected downwards (at most
// twice, Knuth's theorem B) against the full divisor. The quotient and remainder are exact, so the
// bits equal those of the generic path below (tested against __int128 by mwd_fixed_armv6m_tests).

/// floor((β² − 1)/d) − β for a normalised 32-bit d (d ≥ 2³¹, β = 2³²): the quotient of
/// (~d)·β + (β − 1) by d (~d < d), bit by bit (the reference reciprocal32 is tested against).
inline std::uint32_t reciprocal32_bitwise(std::uint32_t d) {
  std::uint32_t r = ~d, q = 0;
  for (int i = 0; i < 32; ++i) {
    const std::uint32_t top = r >> 31;
    r = (r << 1) | 1u;  // the low word of the numerator is all ones
    q <<= 1;
    if (top != 0 || r >= d) {
      r -= d;
      q |= 1u;
    }
  }
  return q;
}

#endif

/// Table of the reciprocal's first estimate: entry i (d in [(1024 + i)·2²¹, (1025 + i)·2²¹)) is
/// the top 16 bits of floor(2⁶⁴/((1025 + i)·2²¹)) − 2³², so that 2³² + (entry << 16) is at most
/// 2⁶⁴/d and at least 2⁶⁴/d·(1 − 2⁻¹⁰) − 2¹⁶ (2 KiB of flash).
struct RecipTable {
  std::uint16_t v[1024] = {};
  constexpr RecipTable() {
    for (int i = 0; i < 1024; ++i) {
      const std::uint64_t den = static_cast<std::uint64_t>(1025 + i) << 21;  // ≤ 2³²
      // floor(2⁶⁴/den) − 2³² = floor((2⁶⁴ − 2³²·den)/den), without 2⁶⁴: den > 2³¹.
      const std::uint64_t num = (0 - (den << 32));  // 2⁶⁴ − 2³²·den (mod 2⁶⁴; 0 when den = 2³²)
      v[i] = static_cast<std::uint16_t>((num / den) >> 16);
    }
  }
};
inline constexpr RecipTable kRecip{};

/// One Newton step V' = V + floor(V·e/2⁶⁴), e = 2⁶⁴ − d·V, on V = 2³² + v ≤ 2⁶⁴/d (an estimate from
/// below stays below: 1/d − x' = d·(1/d − x)²); returns v'.
MWD_FIXED_INLINE std::uint32_t recip_step(std::uint32_t d, std::uint32_t v) {
  const std::uint64_t e = 0 - ((static_cast<std::uint64_t>(d) << 32) + mul32x32(d, v));  // > 0, < 2⁶³
  // V·e = e·2³² + v·e; v·e = B·2³² + A with A = v·e_lo, B = v·e_hi.
  const std::uint64_t a = mul32x32(v, lo32(e)), b = mul32x32(v, hi32(e));
  return v + hi32(e + b + hi32(a));
}

/// reciprocal32 without its exact correction: at most 2 below it (relative 2⁻³¹), for quotients
/// that need no exact floor (~40 Cortex-M0 instructions fewer); every target computes the same
/// (the table and the steps, not a division), so the host replays the M0's bits.
inline std::uint32_t reciprocal32_near(std::uint32_t d) {
  if (d == 0x80000000u) return 0xFFFFFFFFu;  // 2⁶⁴/d = 2³³ exactly: the one V that reaches 2³³
  std::uint32_t v = static_cast<std::uint32_t>(kRecip.v[(d >> 21) - 1024u]) << 16;
  v = recip_step(d, v);
  return recip_step(d, v);
}

/// The table's estimate and one Newton step: relative error below 2⁻¹⁹ (from the table's 2⁻¹⁰,
/// squared, and the step's floors), never above the true value; for weights and node spacings
/// that need no more (~60 Cortex-M0 instructions fewer than reciprocal32_near).
inline std::uint32_t reciprocal32_coarse(std::uint32_t d) {
  if (d == 0x80000000u) return 0xFFFFFFFFu;
  return recip_step(d, static_cast<std::uint32_t>(kRecip.v[(d >> 21) - 1024u]) << 16);
}

#if defined(MWD_FIXED_ARMV6M)
/// floor((β² − 1)/d) − β for a normalised 32-bit d (d ≥ 2³¹): the table's estimate (relative
/// error ≤ 2⁻¹⁰), two Newton steps (error then below 2 units), and the exact correction against
/// the remainder (β² − 1) − d·(β + v). (Against the bitwise loop: M0 `none` −4 k and `auto` −16 k
/// instructions per frame, README S6.)
inline std::uint32_t reciprocal32(std::uint32_t d) {
  if (d == 0x80000000u) return 0xFFFFFFFFu;  // 2⁶⁴/d = 2³³ exactly: the one V that reaches 2³³
  std::uint32_t v = reciprocal32_near(d);
  // r = (2⁶⁴ − 1) − d·(2³² + v) ≥ 0 (v is at most the true value); step up while r ≥ d.
  std::uint64_t r = ~((static_cast<std::uint64_t>(d) << 32) + mul32x32(d, v));
  while (r >= d) {
    r -= d;
    ++v;
  }
  return v;
}

/// floor((u1·β + u0)/d) for a normalised d and u1 < d, by the reciprocal v (Möller & Granlund).
MWD_FIXED_INLINE std::uint32_t div2by1(std::uint32_t u1, std::uint32_t u0, std::uint32_t d, std::uint32_t v) {
  const std::uint64_t p = mul32x32(v, u1) + (static_cast<std::uint64_t>(u1) << 32) + u0 + (1ull << 32);
  std::uint32_t q = hi32(p);
  std::uint32_t r = u0 - q * d;
  if (r > lo32(p)) {
    --q;
    r += d;
  }
  if (r >= d) ++q;
  return q;
}

/// One quotient digit of (u2·β² + u1·β + u0)/d, d = d1·β + d0 normalised, (u2·β + u1) < d;
/// the remainder (< d) in `r`.
MWD_FIXED_INLINE std::uint32_t div3by2(std::uint32_t u2, std::uint32_t u1, std::uint32_t u0, std::uint64_t d,
                                       std::uint32_t v, std::uint64_t& r) {
  const std::uint32_t d1 = hi32(d), d0 = lo32(d);
  std::uint32_t q = u2 >= d1 ? 0xFFFFFFFFu : div2by1(u2, u1, d1, v);
  const std::uint64_t t = mul32x32(q, d0), s = mul32x32(q, d1);
  const std::uint64_t plo = (static_cast<std::uint64_t>(lo32(s)) << 32) + t;
  const std::uint32_t phi = hi32(s) + static_cast<std::uint32_t>(plo < t);
  const std::uint64_t ulo = (static_cast<std::uint64_t>(u1) << 32) | u0;
  std::uint64_t rl = ulo - plo;
  std::uint32_t r2 = u2 - phi - static_cast<std::uint32_t>(ulo < plo);
  while (r2 != 0) {
    --q;
    const std::uint64_t n = rl + d;
    r2 += static_cast<std::uint32_t>(n < rl);
    rl = n;
  }
  r = rl;
  return q;
}

/// (hi:lo) / d as div_u128_portable below (same contract, same quotient and remainder).
inline std::uint64_t div_u128_armv6m(std::uint64_t hi, std::uint64_t lo, std::uint64_t d, std::uint64_t& rem) {
  if (hi >= d) {
    rem = 0;
    return ~0ull;
  }
  std::uint32_t d1 = hi32(d), d0 = lo32(d), n3 = hi32(hi), n2 = lo32(hi), n1 = hi32(lo), n0 = lo32(lo);
  const bool word = d1 == 0;  // d < 2³², so hi < 2³²: shift everything by one word
  if (word) {
    d1 = d0;
    d0 = 0;
    n3 = n2;
    n2 = n1;
    n1 = n0;
    n0 = 0;
  }
  const int s = clz32_soft(d1);
  if (s != 0) {
    const int t = 32 - s;
    d1 = (d1 << s) | (d0 >> t);
    d0 <<= s;
    n3 = (n3 << s) | (n2 >> t);
    n2 = (n2 << s) | (n1 >> t);
    n1 = (n1 << s) | (n0 >> t);
    n0 <<= s;
  }
  const std::uint64_t dn = (static_cast<std::uint64_t>(d1) << 32) | d0;
  const std::uint32_t v = reciprocal32(d1);
  std::uint64_t r = 0;
  const std::uint32_t q1 = div3by2(n3, n2, n1, dn, v, r);
  const std::uint32_t q0 = div3by2(hi32(r), lo32(r), n0, dn, v, r);
  std::uint32_t rh = hi32(r), rl = lo32(r);
  if (s != 0) {
    rl = (rl >> s) | (rh << (32 - s));
    rh >>= s;
  }
  rem = word ? rh : (static_cast<std::uint64_t>(rh) << 32) | rl;
  return (static_cast<std::uint64_t>(q1) << 32) | q0;
}
#endif

/// (hi:lo) / d with hi < d (the quotient fits 64 bits), uint64 arithmetic only: long division in
/// base 2³² on the normalised divisor (two quotient digits, each estimated from the top digits and
/// corrected at most twice). Returns the quotient, the remainder in `rem`.
/// hi ≥ d (so also d = 0) is outside the contract, which every caller checks or proves; it returns
/// the quotient 2⁶⁴ − 1 and the remainder 0, like div_u128 below, instead of shifting by 64 bits.
inline std::uint64_t div_u128_portable(std::uint64_t hi, std::uint64_t lo, std::uint64_t d, std::uint64_t& rem) {
#if defined(MWD_FIXED_ARMV6M)
  return div_u128_armv6m(hi, lo, d, rem);
#else
  if (hi >= d) {
    rem = 0;
    return ~0ull;
  }
  const int s = clz64_fast(d);  // < 64: d > hi ≥ 0
  const std::uint64_t b = 1ull << 32;
  d <<= s;
  const std::uint64_t d1 = d >> 32, d0 = d & kMask32;
  // Normalised: the top bit is set, so d1 ≥ 2³¹. (Unreachable otherwise; the test tells the static
  // analyser, which cannot follow __builtin_clzll, that n32 / d1 below does not divide by zero.)
  if (d1 < (1ull << 31)) {
    rem = 0;
    return ~0ull;
  }
  const std::uint64_t n32 = s == 0 ? hi : (hi << s) | (lo >> (64 - s));
  const std::uint64_t n10 = lo << s;
  const std::uint64_t n1 = n10 >> 32, n0 = n10 & kMask32;

  std::uint64_t q1 = n32 / d1, r = n32 - q1 * d1;
  while (q1 >= b || q1 * d0 > ((r << 32) | n1)) {
    --q1;
    r += d1;
    if (r >= b) break;
  }
  const std::uint64_t n21 = ((n32 << 32) | n1) - q1 * d;  // wraps as intended: the true value < d
  std::uint64_t q0 = n21 / d1;
  r = n21 - q0 * d1;
  while (q0 >= b || q0 * d0 > ((r << 32) | n0)) {
    --q0;
    r += d1;
    if (r >= b) break;
  }
  rem = (((n21 << 32) | n0) - q0 * d) >> s;
  return (q1 << 32) | q0;
#endif
}

// MWD_FIXED_PORTABLE_ONLY: build the uint64-only paths everywhere (a test does, on x86-64).
#if defined(__SIZEOF_INT128__) && !defined(MWD_FIXED_PORTABLE_ONLY)
inline constexpr bool kHaveInt128 = true;
__extension__ typedef unsigned __int128 u128_native;
inline U128 mul_u64(std::uint64_t a, std::uint64_t b) {
  const u128_native p = static_cast<u128_native>(a) * b;
  return U128{static_cast<std::uint64_t>(p >> 64), static_cast<std::uint64_t>(p)};
}
inline std::uint64_t div_u128(std::uint64_t hi, std::uint64_t lo, std::uint64_t d, std::uint64_t& rem) {
  if (hi >= d) {  // outside the contract: as div_u128_portable
    rem = 0;
    return ~0ull;
  }
  const u128_native n = (static_cast<u128_native>(hi) << 64) | lo;
  const auto q = static_cast<std::uint64_t>(n / d);
  rem = static_cast<std::uint64_t>(n - static_cast<u128_native>(q) * d);
  return q;
}
#else
inline constexpr bool kHaveInt128 = false;
inline U128 mul_u64(std::uint64_t a, std::uint64_t b) { return mul_u64_portable(a, b); }
inline std::uint64_t div_u128(std::uint64_t hi, std::uint64_t lo, std::uint64_t d, std::uint64_t& rem) {
  return div_u128_portable(hi, lo, d, rem);
}
#endif

/// Two's-complement negation of a 128-bit value.
constexpr U128 neg128(U128 v) {
  U128 r{~v.hi, ~v.lo};
  r.lo += 1;
  if (r.lo == 0) r.hi += 1;
  return r;
}
constexpr U128 add128(U128 a, U128 b) {
  U128 r{a.hi + b.hi, a.lo + b.lo};
  if (r.lo < a.lo) r.hi += 1;
  return r;
}

/// Signed 64×64 product shifted right by Sh (0 < Sh < 128), rounded to nearest (ties away from
/// zero); `ok` false when the result does not fit int64 (then the result is meaningless).
/// Sh is a template argument: the shifts of the 128-bit product are then constant (on a 32-bit
/// core a choice of words and two constant shifts, instead of calls to __lshrdi3/__ashldi3).
template <int Sh>
inline std::int64_t mul_shift(std::int64_t a, std::int64_t b, bool& ok) {
  static_assert(Sh > 0 && Sh < 128, "shift out of range");
  const bool neg = (a < 0) != (b < 0);
  const std::uint64_t ua = a < 0 ? 0 - static_cast<std::uint64_t>(a) : static_cast<std::uint64_t>(a);
  const std::uint64_t ub = b < 0 ? 0 - static_cast<std::uint64_t>(b) : static_cast<std::uint64_t>(b);
  U128 p = mul_u64(ua, ub);
  std::uint64_t mag_hi = 0, mag = 0;
  // The shift counts are masked to 0..63: unchanged in the branch that is taken, and no
  // out-of-range constant shift in the discarded ones (cppcheck evaluates those too).
  if constexpr (Sh >= 65) {
    p = add128(p, U128{1ull << ((Sh - 65) & 63), 0});
    mag = p.hi >> ((Sh - 64) & 63);
  } else if constexpr (Sh == 64) {
    p = add128(p, U128{0, 1ull << 63});
    mag = p.hi;
  } else {
    p = add128(p, U128{0, 1ull << ((Sh - 1) & 63)});
    mag_hi = p.hi >> (Sh & 63);
    mag = (p.lo >> (Sh & 63)) | (p.hi << ((64 - Sh) & 63));
  }
  ok = mag_hi == 0 && mag < static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  const std::int64_t m = static_cast<std::int64_t>(mag & 0x7FFFFFFFFFFFFFFFull);
  return neg ? -m : m;
}

#if defined(MWD_FIXED_ARMV6M)
/// The Q31.32 product of two magnitudes on 32-bit words: floor((ua·ub + 2³¹)/2³²), false when it
/// is ≥ 2⁶³ − 1 (the bits and the verdict of mul_shift<32>). With ua = a1·2³² + a0 (likewise ub)
/// it is a1·b1·2³² + a1·b0 + a0·b1 + floor((a0·b0 + 2³¹)/2³²): the 128-bit product is never
/// formed, a zero high word (a value below 1) skips its partial products, and a1·b1 is one
/// MULS when both high words are below 2¹⁶ (any value below 65 536).
MWD_FIXED_INLINE bool mul_q32_mag(std::uint64_t ua, std::uint64_t ub, std::uint64_t& out) {
  const std::uint32_t a0 = lo32(ua), a1 = hi32(ua), b0 = lo32(ub), b1 = hi32(ub);
  std::uint64_t m = (mul32x32(a0, b0) + 0x80000000u) >> 32;  // < 2³²; no wrap: a0·b0 ≤ 2⁶⁴ − 2³³ + 1
  if (a1 != 0) m += mul32x32(a1, b0);                         // < 2³² + (2³² − 1)²: no wrap
  if (b1 != 0) {
    const std::uint64_t p = mul32x32(a0, b1);
    m += p;
    if (m < p) return false;  // ≥ 2⁶⁴
    if (a1 != 0) {
      std::uint32_t hh = 0;
      if ((a1 | b1) < 0x10000u) {
        hh = a1 * b1;  // < 2³²
      } else {
        const std::uint64_t q = mul32x32(a1, b1);
        if (hi32(q) != 0) return false;
        hh = lo32(q);
      }
      if (hh >= 0x80000000u) return false;  // a1·b1·2³² ≥ 2⁶³
      const std::uint64_t add = static_cast<std::uint64_t>(hh) << 32;
      m += add;
      if (m < add) return false;
    }
  }
  if (m >= 0x7FFFFFFFFFFFFFFFull) return false;
  out = m;
  return true;
}
#endif

#if defined(MWD_FIXED_THUMB1_ASM)
/// The operand pairs Q32's assembly sum (add_raw_thumb1) takes itself: neither operand nor the
/// sum has a rail's high word (0x7FFFFFFF or 0x80000000) and the sum does not overflow; then it
/// is the plain two's-complement sum.
MWD_FIXED_INLINE constexpr bool add_thumb1_fits(std::int64_t a, std::int64_t b) {
  const auto ua = static_cast<std::uint64_t>(a), ub = static_cast<std::uint64_t>(b), us = ua + ub;
  const std::uint32_t kRail = 0x80000001u;  // x + 0x80000001 ≤ 1 only for a rail's high word
  return (((ua ^ us) & (ub ^ us)) >> 63) == 0 && hi32(ua) + kRail > 1u && hi32(ub) + kRail > 1u &&
         hi32(us) + kRail > 1u;
}
/// Q32 a + b (raw values; the bits of Q32::add_raw_c) as one Thumb-1 function: the pairs of
/// add_thumb1_fits in assembly, the others by a call of add_raw_c. Naked, defined after Q32.
template <int kOneCopy = 0>  // a template: one copy in the image (naked functions cannot be inline)
__attribute__((naked)) std::int64_t add_raw_thumb1(std::int64_t a, std::int64_t b);

/// The operands Q32's assembly product (mul_raw_thumb1) takes itself: magnitudes' high words
/// a1, b1 < 2¹⁶ with a1·b1 < 2³⁰. There floor((|a|·|b| + 2³¹)/2³²) = a1·b1·2³² + a1·b0 + a0·b1 +
/// hi(a0·b0 + 2³¹) < 2⁶² + 2⁵⁰: never a rail or an overflow (the rails' high words are 2³¹ − 1).
/// The cross products are two MULS each, a1·b1 one, a0·b0 four 16×16 MULS.
MWD_FIXED_INLINE constexpr bool mul_thumb1_fits(std::int64_t a, std::int64_t b) {
  const std::uint64_t ua = a < 0 ? 0 - static_cast<std::uint64_t>(a) : static_cast<std::uint64_t>(a);
  const std::uint64_t ub = b < 0 ? 0 - static_cast<std::uint64_t>(b) : static_cast<std::uint64_t>(b);
  const std::uint32_t a1 = hi32(ua), b1 = hi32(ub);
  return ((a1 | b1) >> 16) == 0 && ((a1 * b1) >> 30) == 0;
}
/// Q32 a·b (the raw values; the bits of Q32::mul_raw_c) as one Thumb-1 function: the operands of
/// mul_thumb1_fits in assembly, every other pair (rails, large values) by a call of mul_raw_c.
/// Naked (AAPCS by hand: a in r0:r1, b in r2:r3, the product in r0:r1), defined after Q32.
template <int kOneCopy = 0>  // a template: one copy in the image (naked functions cannot be inline)
__attribute__((naked)) std::int64_t mul_raw_thumb1(std::int64_t a, std::int64_t b);
#endif

/// Rounded-to-nearest integer square root of a 128-bit value, bit by bit (the reference that the
/// fast isqrt128 below is tested against).
inline std::uint64_t isqrt128_bitwise(U128 n) {
  // Remainder and root as 128-bit values; the root of a 128-bit number fits 64 bits.
  U128 rem{0, 0};
  std::uint64_t root = 0;
  int top = n.hi ? 64 + 63 - clz64_fast(n.hi) : (n.lo ? 63 - clz64_fast(n.lo) : -1);
  if (top < 0) return 0;
  for (int i = top / 2; i >= 0; --i) {
    // Bring down two bits: rem = rem·4 + bits(2i+1, 2i) of n.
    const int bit = 2 * i;
    const std::uint64_t two = bit >= 64 ? (n.hi >> (bit - 64)) & 3u : (n.lo >> bit) & 3u;
    rem = U128{(rem.hi << 2) | (rem.lo >> 62), (rem.lo << 2) | two};
    // Trial: (4·root + 1) as 128 bits.
    const U128 trial{root >> 62, (root << 2) | 1u};
    root <<= 1;
    if (rem.hi > trial.hi || (rem.hi == trial.hi && rem.lo >= trial.lo)) {
      rem = add128(rem, neg128(trial));
      root |= 1u;
    }
  }
  // n = root² + rem; round up when n > root² + root, i.e. rem > root.
  if (rem.hi != 0 || rem.lo > root) ++root;
  return root;
}

constexpr bool less128(U128 a, U128 b) { return a.hi < b.hi || (a.hi == b.hi && a.lo < b.lo); }

/// floor(√v) of a 64-bit value, bit by bit, branch-free (the test is data-dependent, so a branch
/// would be mispredicted half the time).
#if defined(MWD_FIXED_ARMV6M)
/// floor(√v) of a non-zero 32-bit value, bit by bit on one word.
MWD_FIXED_INLINE std::uint32_t isqrt32_floor(std::uint32_t v32) {
  std::uint32_t root32 = 0, bit32 = 1u << ((31 - clz32_soft(v32)) & ~1);
  while (bit32 != 0) {
    const std::uint32_t t = root32 + bit32;
    const std::uint32_t take = 0u - static_cast<std::uint32_t>(v32 >= t);
    v32 -= t & take;
    root32 = (root32 >> 1) + (bit32 & take);
    bit32 >>= 2;
  }
  return root32;
}
#endif

inline std::uint64_t isqrt64_floor(std::uint64_t v) {
  if (v == 0) return 0;
#if defined(MWD_FIXED_ARMV6M)
  // armv6-m, on 32-bit words (a variable 64-bit shift is a library call there). Below 2³²: the
  // one-word loop. Above: one step of the Karatsuba square root (P. Zimmermann, INRIA RR-3805,
  // 1999) from the one-word root of the top word. The value is first shifted left by an even 2k
  // so that its top word is ≥ 2³⁰ (the step's condition), and the root shifted back by k:
  // floor(√(v·4ᵏ)) >> k = floor(√v).
  if (hi32(v) == 0) return isqrt32_floor(lo32(v));
  std::uint32_t h = hi32(v), l = lo32(v);
  const int k = clz32_soft(h) >> 1;  // 0..15
  if (k != 0) {
    h = (h << (2 * k)) | (l >> (32 - 2 * k));
    l <<= 2 * k;
  }
  // v·4ᵏ = h·2³² + a1·2¹⁶ + a0. (s1, r1) = sqrtrem(h): s1 ∈ [2¹⁵, 2¹⁶), r1 ≤ 2·s1.
  const std::uint32_t s1 = isqrt32_floor(h), r1 = h - s1 * s1;
  const std::uint32_t a1 = l >> 16, a0 = l & 0xFFFFu;
  // (q, u) = divrem(r1·2¹⁶ + a1, 2·s1), the numerator halved first so that it fits a word
  // (floor(floor(x/2)/s1) = floor(x/(2·s1))); q ≤ 2¹⁶.
  const std::uint32_t n2 = (r1 << 15) | (a1 >> 1);
  // s1 ≥ 2¹⁵ since h ≥ 2³⁰. (Unreachable otherwise; the test tells the static analyser, which
  // cannot follow the normalisation, that the division below does not divide by zero.)
  if (s1 == 0) return 0;
  const std::uint32_t q = n2 / s1;
  const std::uint32_t u = ((n2 - q * s1) << 1) | (a1 & 1u);
  // s = s1·2¹⁶ + q; the remainder u·2¹⁶ + a0 − q² negative: s − 1 (once suffices). s may wrap to
  // 0 (s1 = 2¹⁶ − 1, q = 2¹⁶) only when that correction follows: the root is below 2³².
  std::uint32_t sq = (s1 << 16) + q;
  const std::uint64_t pos = (static_cast<std::uint64_t>(u) << 16) + a0;
  const std::uint64_t q2 = q >= 0x10000u ? (std::uint64_t{1} << 32) : static_cast<std::uint64_t>(q * q);
  if (pos < q2) --sq;
  return sq >> k;
#else
  std::uint64_t root = 0, bit = 1ull << ((63 - clz64_fast(v)) & ~1);
  while (bit != 0) {
    const std::uint64_t t = root + bit;
    const std::uint64_t take = 0 - static_cast<std::uint64_t>(v >= t);  // all ones or zero
    v -= t & take;
    root = (root >> 1) + (bit & take);
    bit >>= 2;
  }
  return root;
#endif
}

/// Rounded-to-nearest integer square root of a 128-bit value: the root of the top 64 bits (even
/// shift) as a first estimate from above, one Newton step (n/x by a 128/64 division), an exact
/// correction by at most a few units, then rounding. uint64 arithmetic only.
inline std::uint64_t isqrt128(U128 n) {
  if (n.hi == 0) {
    const std::uint64_t r = isqrt64_floor(n.lo);
    return n.lo - r * r > r ? r + 1 : r;  // n − r² > r ⇔ n > (r + ½)²
  }
  if (n.hi == ~0ull) return ~0ull;  // √n ≥ 2⁶⁴ − 1: the largest root that fits (saturated)
  const int bits = 128 - clz64_fast(n.hi);
  const int e = (bits - 63) & ~1;  // even, so that the top part has 63 or 64 bits
  const std::uint64_t top = e >= 64 ? n.hi : (n.hi << (64 - e)) | (n.lo >> e);
  const std::uint64_t r0 = isqrt64_floor(top) + 1;  // ≤ 2³²
  // x ≥ √n (e ≥ 2 here); 2⁶⁴ − 1 when the shift would overflow (√n < 2⁶⁴ anyway).
  std::uint64_t x = r0 >= (1ull << (64 - e / 2)) ? ~0ull : r0 << (e / 2);
  std::uint64_t rem = 0;
  const std::uint64_t q = div_u128(n.hi, n.lo, x, rem);  // n/x < 2⁶⁴ since x ≥ √n
  x = (x >> 1) + (q >> 1) + (x & q & 1u);                 // (x + n/x)/2 without overflow
  // Exact floor: adjust while x² > n or (x+1)² ≤ n.
  while (less128(n, mul_u64(x, x))) --x;
  while (x != ~0ull && !less128(n, mul_u64(x + 1, x + 1))) ++x;
  // Round: n − x² > x.
  const U128 r = add128(n, neg128(mul_u64(x, x)));
  if ((r.hi != 0 || r.lo > x) && x != ~0ull) ++x;
  return x;
}

// ---- compile-time tables (constexpr double; only exactly rounded + − × ÷ are used) ----

constexpr double kPi = 3.14159265358979323846;

/// atan(x) for 0 ≤ x ≤ 1 in double, for the tables: Taylor series, with atan(x) = π/4 +
/// atan((x − 1)/(x + 1)) above 0.4142 (the reduced argument is then within ±0.4142).
constexpr double atan_ct(double x) {
  double off = 0;
  if (x > 0.41421356237309503) {
    x = (x - 1.0) / (x + 1.0);
    off = kPi / 4;
  }
  const double x2 = x * x;
  double term = x, sum = 0;
  for (int k = 0; k < 60; ++k) {
    sum += term / static_cast<double>(2 * k + 1);
    term *= -x2;
  }
  return off + sum;
}

constexpr std::int64_t to_q(double v, int frac_bits) {
  double s = v;
  for (int i = 0; i < frac_bits; ++i) s *= 2.0;
  const bool neg = s < 0;
  if (neg) s = -s;
  auto t = static_cast<std::int64_t>(s);
  if (s - static_cast<double>(t) >= 0.5) ++t;
  return neg ? -t : t;
}

constexpr int kAtanSegBits = 7;  ///< 128 segments on [0, 1]
constexpr int kAtanSegs = 1 << kAtanSegBits;

/// Per segment (centre c = (i + ½)/128): atan(c), atan'(c), atan''(c)/2, atan'''(c)/6, in Q2.62.
/// Per segment: atan at the centre in Q2.62 (c0) and the cubic's other coefficients rounded to
/// Q1.31 (c31[k − 1] = a_k): with |d| ≤ 2⁻⁸ their 2⁻³² moves the value by 2⁻⁴⁰ at most, and
/// 32-bit words halve the table (2.5 KiB instead of 4).
struct AtanTable {
  std::int64_t c0[kAtanSegs]{};
  std::int32_t c31[kAtanSegs][3]{};
};
constexpr AtanTable make_atan_table() {
  AtanTable t{};
  auto q31 = [](std::int64_t q62) { return static_cast<std::int32_t>((q62 + (std::int64_t{1} << 30)) >> 31); };
  for (int i = 0; i < kAtanSegs; ++i) {
    const double c = (static_cast<double>(i) + 0.5) / kAtanSegs;
    const double u = 1.0 / (1.0 + c * c);
    t.c0[i] = to_q(atan_ct(c), 62);
    t.c31[i][0] = q31(to_q(u, 62));
    t.c31[i][1] = q31(to_q(-c * u * u, 62));
    t.c31[i][2] = q31(to_q((3.0 * c * c - 1.0) / 3.0 * u * u * u, 62));
  }
  return t;
}
inline constexpr AtanTable kAtan = make_atan_table();

/// 1/n! in Q2.62 for n = 0..17 (the Taylor coefficients of sin and cos).
struct InvFact {
  std::int64_t v[18]{};
};
constexpr InvFact make_inv_fact() {
  InvFact f{};
  double x = 1.0;
  for (int n = 0; n < 18; ++n) {
    if (n > 0) x /= static_cast<double>(n);
    f.v[n] = to_q(x, 62);
  }
  return f;
}
inline constexpr InvFact kInvFact = make_inv_fact();

/// The sin/cos polynomials' Q2.62 product for |a|, |b| ≤ 2⁶² (values within ±1; every operand of
/// those polynomials is: r ∈ [−π/4, π/4], r² ≤ 0.62, 1/k! ≤ 1, and each Horner partial sum):
/// (|a|·|b| + 2⁶¹) >> 62 with the low words' product a0·b0 left out (it is below 2⁶⁴, so below
/// 4 units of 2⁻⁶², 2⁻³⁰ of the Q31.32 LSB the results are rounded to). Three 32×32 products on
/// every target (the same bits everywhere) instead of the 128-bit product.
inline std::int64_t mul_q62_short(std::int64_t a, std::int64_t b) {
  const bool neg = (a < 0) != (b < 0);
  const std::uint64_t ua = a < 0 ? 0 - static_cast<std::uint64_t>(a) : static_cast<std::uint64_t>(a);
  const std::uint64_t ub = b < 0 ? 0 - static_cast<std::uint64_t>(b) : static_cast<std::uint64_t>(b);
  const std::uint32_t a0 = lo32(ua), a1 = hi32(ua), b0 = lo32(ub), b1 = hi32(ub);  // a1, b1 ≤ 2³⁰
  // (a1·b1·2⁶⁴ + (a1·b0 + a0·b1)·2³² + 2⁶¹) >> 62; the cross sum is below 2⁶³.
  const std::uint64_t cross = mul32x32(a1, b0) + mul32x32(a0, b1);
  const std::uint64_t m = (mul32x32(a1, b1) << 2) + ((cross + (1u << 29)) >> 30);
  const auto r = static_cast<std::int64_t>(m);  // ≤ 2⁶² + 1
  return neg ? -r : r;
}

constexpr std::int64_t kPiQ61 = 0x6487ED5110B4611BLL;     // π·2⁶¹ (truncated)
constexpr std::int64_t kPiO2Q61 = 0x3243F6A8885A308DLL;   // π/2·2⁶¹
constexpr std::int64_t kPiO2Q62 = 0x6487ED5110B4611ALL;   // π/2·2⁶²
constexpr std::int64_t kTwoOverPiQ62 = 0x28BE60DB9391054ALL;  // 2/π·2⁶²

constexpr std::int64_t kMaxRaw = std::numeric_limits<std::int64_t>::max();

/// Q32 raw value of a double, rounded to nearest (ties away from zero); NaN and |v| ≥ 2³¹
/// saturate (NaN to the positive rail). Double arithmetic: the constexpr reference.
constexpr std::int64_t from_double_arith(double v) {
  if (!(v == v)) return kMaxRaw;
  if (v >= 2147483648.0) return kMaxRaw;  // also keeps constexpr evaluation free of overflow
  if (v <= -2147483648.0) return -kMaxRaw;
  const double s = v * 4294967296.0;
  if (s >= 9223372036854775807.0) return kMaxRaw;
  if (s <= -9223372036854775807.0) return -kMaxRaw;
  const bool neg = s < 0;
  const double a = neg ? -s : s;
  auto t = static_cast<std::int64_t>(a);  // in range: a < 2⁶³
  if (a - static_cast<double>(t) >= 0.5) ++t;
  if (t >= kMaxRaw) t = kMaxRaw - 1;
  return neg ? -t : t;
}

/// raw·2⁻³² as a double from the integer (round to nearest even to 53 bits: the bits of
/// static_cast<double>(raw)·2⁻³², tested), for cores without a double FPU, where that is a
/// library conversion and a library product.
inline double to_double_bits(std::int64_t raw) {
  if (raw == 0) return 0.0;
  const bool neg = raw < 0;
  std::uint64_t m = neg ? 0 - static_cast<std::uint64_t>(raw) : static_cast<std::uint64_t>(raw);
  int top = 63 - clz64_fast(m);  // the leading bit's position
  if (top <= 52) {
    m <<= 52 - top;
  } else {
    const int sh = top - 52;  // 1..10
    const std::uint64_t low = (std::uint64_t{1} << sh) - 1, half = (low >> 1) + 1;
    const std::uint64_t rem = m & low;
    m >>= sh;
    if (rem > half || (rem == half && (m & 1u) != 0)) ++m;
    if ((m >> 53) != 0) {  // rounded up to the next power of two
      m >>= 1;
      ++top;
    }
  }
  const std::uint64_t biased = static_cast<unsigned>(top) + 991u;  // top − 32 + 1023: 991..1054, always normal
  const std::uint64_t bits = (neg ? 1ull << 63 : 0) | (biased << 52) | (m & ((1ull << 52) - 1));
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}

/// The same bits as from_double_arith from the IEEE-754 binary64 fields, integer arithmetic only.
/// |v| = M·2^(E−1075) (M with the hidden bit), so |v|·2³² = M·2^(E−1043) exactly; below 2³¹ that
/// is M shifted left, or M shifted right with the half added first (round half up on the
/// magnitude = ties away from zero, what the reference's a − trunc(a) ≥ ½ test does exactly).
inline std::int64_t from_double_bits(double v) {
  std::uint64_t bits = 0;
  static_assert(sizeof bits == sizeof v, "binary64");
  std::memcpy(&bits, &v, sizeof bits);
  const bool neg = (bits >> 63) != 0;
  const auto e = static_cast<int>((bits >> 52) & 0x7FFu);
  std::uint64_t m = bits & ((1ull << 52) - 1);
  if (e == 0x7FF) return m != 0 || !neg ? kMaxRaw : -kMaxRaw;  // NaN (either sign) or ±∞
  if (e >= 1023 + 31) return neg ? -kMaxRaw : kMaxRaw;       // |v| ≥ 2³¹
  int sh = 1043;                                              // right shift of M
  if (e != 0) {
    m |= 1ull << 52;
    sh -= e;
  } else {
    sh -= 1;  // subnormal: M·2^(1−1075)
  }
  std::uint64_t t = 0;
  if (sh <= 0) {
    t = m << -sh;  // −sh ≤ 10 here: < 2⁶³
  } else if (sh < 64) {
    t = (m + (1ull << (sh - 1))) >> sh;
  }  // sh ≥ 64: |v|·2³² < 2⁻¹¹, rounds to 0
  const auto r = static_cast<std::int64_t>(t);
  return neg ? -r : r;
}

}  // namespace detail

/// Q31.32 fixed point (see the file comment).
// cppcheck-suppress noConstructor ; the default constructor is trivial on purpose (like double's)
class Q32 {
 public:
  static constexpr std::int64_t kMaxRaw = std::numeric_limits<std::int64_t>::max();
  static constexpr int kFracBits = 32;

  /// Trivial, like double's: a default-initialised Q32 is indeterminate (`Q32 v{}`, `T a[N] = {}`
  /// and `T(0)` are zero). Arrays and Eigen temporaries that are written before they are read then
  /// cost no zeroing (on the Cortex-M0: a memset of each, ~1 instruction a byte).
  Q32() = default;

  /// From double, rounded to nearest; NaN and |v| ≥ 2³¹ saturate (NaN to the positive rail).
  constexpr explicit Q32(double v) : raw_(from_double(v)) {}
  constexpr explicit Q32(float v) : raw_(from_double(static_cast<double>(v))) {}
  constexpr explicit Q32(int v) : raw_(from_int(v)) {}
  constexpr explicit Q32(long v) : raw_(from_int(static_cast<long long>(v))) {}
  constexpr explicit Q32(long long v) : raw_(from_int(v)) {}
  constexpr explicit Q32(unsigned v) : raw_(from_int(static_cast<long long>(v))) {}
  constexpr explicit Q32(unsigned long v) : raw_(v >= (1ul << 31) ? kMaxRaw : from_int(static_cast<long long>(v))) {}
  constexpr explicit Q32(unsigned long long v)
      : raw_(v >= (1ull << 31) ? kMaxRaw : from_int(static_cast<long long>(v))) {}

  static constexpr Q32 from_raw(std::int64_t r) { return Q32(RawTag{}, r < -kMaxRaw ? -kMaxRaw : r); }
  constexpr std::int64_t raw() const { return raw_; }
  static constexpr Q32 max_value() { return from_raw(kMaxRaw - 1); }  ///< largest finite value
  static constexpr Q32 rail(bool negative) { return from_raw(negative ? -kMaxRaw : kMaxRaw); }
  /// At a rail. The high word of a rail is 0x7FFFFFFF or 0x80000000: that test first (two
  /// compares on a 32-bit core), the full one only then.
  MWD_FIXED_INLINE constexpr bool saturated() const {
    const auto hi = static_cast<std::uint32_t>(static_cast<std::uint64_t>(raw_) >> 32);
    return rail_word(hi) && (raw_ == kMaxRaw || raw_ == -kMaxRaw);
  }

  constexpr explicit operator double() const {
#if defined(MWD_FIXED_ARMV6M) && (defined(__GNUC__) || defined(__clang__))
    // At run time from the bits (no double FPU there: a conversion and a product in software).
    if (!__builtin_is_constant_evaluated()) return detail::to_double_bits(raw_);
#endif
    return static_cast<double>(raw_) * (1.0 / 4294967296.0);
  }
  constexpr explicit operator float() const { return static_cast<float>(static_cast<double>(*this)); }
  /// Truncates towards zero, like a float→int conversion; the rails give INT_MIN/INT_MAX-like ends.
  constexpr explicit operator int() const {
    const std::int64_t i = raw_ / (std::int64_t{1} << 32);
    return i > std::numeric_limits<int>::max()   ? std::numeric_limits<int>::max()
           : i < std::numeric_limits<int>::min() ? std::numeric_limits<int>::min()
                                                 : static_cast<int>(i);
  }

  constexpr Q32 operator-() const { return from_raw(-raw_); }
  constexpr Q32 operator+() const { return *this; }

  // + − × on raw values (add_raw, mul_raw below); the operators only wrap them. On armv6-m the
  // kernels are out of line: there an int64 travels in two registers each way, while a Q32 by
  // value is returned through memory (AAPCS), and inlining every use costs too much flash.
  friend MWD_FIXED_INLINE constexpr Q32 operator+(Q32 a, Q32 b) { return raw_result(add_raw(a.raw_, b.raw_)); }
  friend MWD_FIXED_INLINE constexpr Q32 operator-(Q32 a, Q32 b) {
    return raw_result(add_raw(a.raw_, -b.raw_));  // −b: raw is never INT64_MIN (from_raw)
  }
  friend MWD_FIXED_INLINE Q32 operator*(Q32 a, Q32 b) { return raw_result(mul_raw(a.raw_, b.raw_)); }
  friend inline Q32 operator/(Q32 a, Q32 b) {
    const bool neg = (a.raw_ < 0) != (b.raw_ < 0);
    if (a.saturated() || b.saturated() || b.raw_ == 0) {
      if (b.saturated() && !a.saturated()) return Q32();  // finite / rail → 0
      return rail(b.raw_ == 0 ? a.raw_ < 0 : neg);
    }
    const std::uint64_t ua = mag(a.raw_), ub = mag(b.raw_);
    // (ua · 2³²) / ub; the quotient fits 64 bits when (ua >> 32) < ub.
    const std::uint64_t hi = ua >> 32, lo = ua << 32;
    if (hi >= ub) return rail(neg);
    std::uint64_t rem = 0;
    std::uint64_t q = detail::div_u128(hi, lo, ub, rem);
    if (rem >= ub - rem) ++q;  // round to nearest, ties away from zero
    if (q >= static_cast<std::uint64_t>(kMaxRaw)) return rail(neg);
    const auto m = static_cast<std::int64_t>(q);
    return from_raw(neg ? -m : m);
  }

  MWD_FIXED_INLINE Q32& operator+=(Q32 o) { return *this = *this + o; }
  MWD_FIXED_INLINE Q32& operator-=(Q32 o) { return *this = *this - o; }
  MWD_FIXED_INLINE Q32& operator*=(Q32 o) { return *this = *this * o; }
  Q32& operator/=(Q32 o) { return *this = *this / o; }

  friend constexpr bool operator==(Q32 a, Q32 b) { return a.raw_ == b.raw_; }
  friend constexpr bool operator!=(Q32 a, Q32 b) { return a.raw_ != b.raw_; }
  friend constexpr bool operator<(Q32 a, Q32 b) { return a.raw_ < b.raw_; }
  friend constexpr bool operator>(Q32 a, Q32 b) { return a.raw_ > b.raw_; }
  friend constexpr bool operator<=(Q32 a, Q32 b) { return a.raw_ <= b.raw_; }
  friend constexpr bool operator>=(Q32 a, Q32 b) { return a.raw_ >= b.raw_; }

  static constexpr std::uint64_t mag(std::int64_t r) {
    return r < 0 ? 0 - static_cast<std::uint64_t>(r) : static_cast<std::uint64_t>(r);
  }

 private:
  /// The high word of a rail (0x7FFFFFFF or 0x80000000).
  static MWD_FIXED_INLINE constexpr bool rail_word(std::uint32_t hi) { return hi == 0x7FFFFFFFu || hi == 0x80000000u; }
  /// A kernel's result, which is never INT64_MIN.
  static MWD_FIXED_INLINE constexpr Q32 raw_result(std::int64_t r) { return Q32(RawTag{}, r); }
  struct RawTag {};
  constexpr Q32(RawTag /*tag*/, std::int64_t r) : raw_(r) {}
  static constexpr bool saturated_raw(std::int64_t r) { return from_raw(r).saturated(); }
  static constexpr std::int64_t rail_raw(bool negative) { return negative ? -kMaxRaw : kMaxRaw; }

  /// a + b: a rail operand gives its rail (the first one's), an overflow the rail of a's sign;
  /// a sum at INT64_MIN becomes the negative rail.
#if defined(MWD_FIXED_THUMB1_ASM)
  MWD_FIXED_INLINE static constexpr std::int64_t add_raw(std::int64_t a, std::int64_t b) {
    if (!__builtin_is_constant_evaluated()) return detail::add_raw_thumb1(a, b);
    return add_raw_c(a, b);
  }
#else
  MWD_FIXED_OUTLINE static constexpr std::int64_t add_raw(std::int64_t a, std::int64_t b) { return add_raw_c(a, b); }
#endif

 public:
  /// add_raw in C++: every case (the reference of the assembly's; the image's self-test).
  static constexpr std::int64_t add_raw_c(std::int64_t a, std::int64_t b) {
    const auto ua = static_cast<std::uint64_t>(a), ub = static_cast<std::uint64_t>(b);
    // Both high words away from the rails': no rail operand.
    const auto ha = static_cast<std::uint32_t>(ua >> 32), hb = static_cast<std::uint32_t>(ub >> 32);
    if (rail_word(ha) || rail_word(hb)) {
      if (saturated_raw(a)) return rail_raw(a < 0);
      if (saturated_raw(b)) return rail_raw(b < 0);
    }
    const std::uint64_t s = ua + ub;
    // Overflow: both operands have the sign the sum does not have.
    if ((((ua ^ s) & (ub ^ s)) >> 63) != 0) return rail_raw(a < 0);
    const auto r = static_cast<std::int64_t>(s);
    return r < -kMaxRaw ? -kMaxRaw : r;
  }

 private:
  /// a·b rounded to nearest (ties away from zero); a rail operand or an overflow gives the rail
  /// of the product's sign.
#if defined(MWD_FIXED_THUMB1_ASM)
  MWD_FIXED_INLINE static std::int64_t mul_raw(std::int64_t a, std::int64_t b) { return detail::mul_raw_thumb1(a, b); }
#else
  MWD_FIXED_OUTLINE static std::int64_t mul_raw(std::int64_t a, std::int64_t b) { return mul_raw_c(a, b); }
#endif

 public:
  /// mul_raw in C++: every case (the reference of the assembly's; the image's self-test).
  static std::int64_t mul_raw_c(std::int64_t a, std::int64_t b) {
    const bool neg = (a < 0) != (b < 0);
    if (saturated_raw(a) || saturated_raw(b)) return rail_raw(neg);
#if defined(MWD_FIXED_ARMV6M)
    std::uint64_t m = 0;
    if (!detail::mul_q32_mag(mag(a), mag(b), m)) return rail_raw(neg);
    // m < 2⁶³ − 1: not a rail, and −m is above −kMaxRaw.
    return neg ? -static_cast<std::int64_t>(m) : static_cast<std::int64_t>(m);
#else
    bool ok = true;
    const std::int64_t r = detail::mul_shift<kFracBits>(a, b, ok);
    return ok ? from_raw(r).raw_ : rail_raw(neg);  // INT64_MIN becomes the negative rail
#endif
  }

 private:
  // cppcheck-suppress unusedPrivateFunction ; false positive: used by the constructors' member initializers
  static constexpr std::int64_t from_double(double v) {
#if defined(__GNUC__) || defined(__clang__)
    // At run time from the bits (without an FPU double arithmetic is a library call each).
    if (!__builtin_is_constant_evaluated()) return detail::from_double_bits(v);
#endif
    return detail::from_double_arith(v);
  }
  // cppcheck-suppress unusedPrivateFunction ; false positive: used by the constructors' member initializers
  static constexpr std::int64_t from_int(long long v) {
    if (v >= (1LL << 31)) return kMaxRaw;
    if (v <= -(1LL << 31)) return -kMaxRaw;
    return static_cast<std::int64_t>(static_cast<std::uint64_t>(v) << 32);
  }

  std::int64_t raw_;
};

#if defined(MWD_FIXED_THUMB1_ASM)
/// The assembly's way out for the operands it does not take (C linkage: called from its asm).
extern "C" __attribute__((used)) inline std::int64_t mwd_q32_mul_raw_c(std::int64_t a, std::int64_t b) {
  return Q32::mul_raw_c(a, b);
}
extern "C" __attribute__((used)) inline std::int64_t mwd_q32_add_raw_c(std::int64_t a, std::int64_t b) {
  return Q32::add_raw_c(a, b);
}
namespace detail {
template <int kOneCopy>
__attribute__((naked)) std::int64_t add_raw_thumb1(std::int64_t /*a*/, std::int64_t /*b*/) {
  __asm__(
      ".syntax unified\n\t"
      "push {r4, r5, lr}\n\t"
      "ldr r4, 7f\n\t"  // 0x80000001: x + it <= 1 only for a rail's high word
      "adds r5, r1, r4\n\t"
      "cmp r5, #1\n\t"
      "bls 9f\n\t"
      "adds r5, r3, r4\n\t"
      "cmp r5, #1\n\t"
      "bls 9f\n\t"
      "adds r0, r0, r2\n\t"
      "adcs r1, r3\n\t"
      "bvs 8f\n\t"  // signed overflow
      "adds r4, r1, r4\n\t"
      "cmp r4, #1\n\t"
      "bls 8f\n\t"
      "pop {r4, r5, pc}\n"
      "8:\n\t"
      "subs r0, r0, r2\n\t"  // a again: the sum less b
      "sbcs r1, r3\n"
      "9:\n\t"
      "pop {r4, r5}\n\t"
      "sub sp, #4\n\t"  // 8-byte alignment for the call
      "bl mwd_q32_add_raw_c\n\t"
      "add sp, #4\n\t"
      "pop {pc}\n\t"
      ".p2align 2\n"
      "7:\n\t"
      ".word 0x80000001");
}
// The operands stay on the stack for the call of mul_raw_c; r7's bit 31 is the product's sign.
// GCC reports a naked function's frame as 0 bytes: tests/mcu/stack_budget.py (NAKED) charges both
// functions' pushes and their calls of the C++ (keep it in step with the assembly).
template <int kOneCopy>
__attribute__((naked)) std::int64_t mul_raw_thumb1(std::int64_t /*a*/, std::int64_t /*b*/) {
  __asm__(
      ".syntax unified\n\t"
      "push {r0, r1, r2, r3, r4, r5, r6, r7, lr}\n\t"
      "movs r7, r1\n\t"
      "eors r7, r3\n\t"
      "cmp r1, #0\n\t"  // |a|
      "bge 1f\n\t"
      "movs r4, #0\n\t"
      "rsbs r0, r0, #0\n\t"
      "sbcs r4, r1\n\t"
      "movs r1, r4\n"
      "1:\n\t"
      "cmp r3, #0\n\t"  // |b|
      "bge 2f\n\t"
      "movs r4, #0\n\t"
      "rsbs r2, r2, #0\n\t"
      "sbcs r4, r3\n\t"
      "movs r3, r4\n"
      "2:\n\t"
      "movs r4, r1\n\t"  // mul_thumb1_fits: a1, b1 < 2^16, a1*b1 < 2^30
      "orrs r4, r3\n\t"
      "beq 7f\n\t"  // both below 1: a0*b0 alone
      "lsrs r4, r4, #16\n\t"
      "bne 9f\n\t"
      "movs r6, r1\n\t"
      "muls r6, r3\n\t"  // (r6:r5) = a1*b1*2^32 + a1*b0 + a0*b1
      "lsrs r4, r6, #30\n\t"
      "bne 9f\n\t"
      "movs r5, #0\n\t"
      "cmp r1, #0\n\t"
      "beq 3f\n\t"
      "uxth r4, r2\n\t"
      "muls r4, r1\n\t"  // a1*b0l
      "movs r5, r4\n\t"
      "lsrs r4, r2, #16\n\t"
      "muls r4, r1\n\t"  // a1*b0h
      "lsls r1, r4, #16\n\t"
      "lsrs r4, r4, #16\n\t"
      "adds r5, r5, r1\n\t"
      "adcs r6, r4\n"
      "3:\n\t"
      "cmp r3, #0\n\t"
      "beq 4f\n\t"
      "uxth r4, r0\n\t"
      "muls r4, r3\n\t"  // a0l*b1
      "movs r1, #0\n\t"
      "adds r5, r5, r4\n\t"
      "adcs r6, r1\n\t"
      "lsrs r4, r0, #16\n\t"
      "muls r4, r3\n\t"  // a0h*b1
      "lsls r1, r4, #16\n\t"
      "lsrs r4, r4, #16\n\t"
      "adds r5, r5, r1\n\t"
      "adcs r6, r4\n"
      "4:\n\t"
      "uxth r1, r0\n\t"  // a0*b0 from 16-bit halves
      "lsrs r0, r0, #16\n\t"
      "uxth r3, r2\n\t"
      "lsrs r2, r2, #16\n\t"
      "movs r4, r1\n\t"
      "muls r4, r3\n\t"  // p00
      "muls r1, r2\n\t"  // p01 = a0l*b0h
      "muls r2, r0\n\t"  // p11 = b0h*a0h
      "muls r0, r3\n\t"  // p10 = a0h*b0l
      "adds r1, r1, r0\n\t"
      "bcc 5f\n\t"
      "movs r0, #1\n\t"
      "lsls r0, r0, #16\n\t"
      "adds r2, r2, r0\n"
      "5:\n\t"
      "lsrs r0, r1, #16\n\t"
      "lsls r1, r1, #16\n\t"
      "adds r4, r4, r1\n\t"  // low word of a0*b0
      "adcs r2, r0\n\t"      // its high word
      "lsrs r4, r4, #31\n\t"
      "adds r2, r2, r4\n\t"  // hi(a0*b0 + 2^31)
      "movs r1, #0\n\t"
      "adds r0, r5, r2\n\t"
      "adcs r1, r6\n\t"
      "cmp r7, #0\n\t"  // the sign
      "bge 6f\n\t"
      "movs r4, #0\n\t"
      "rsbs r0, r0, #0\n\t"
      "sbcs r4, r1\n\t"
      "movs r1, r4\n"
      "6:\n\t"
      "add sp, #16\n\t"
      "pop {r4, r5, r6, r7, pc}\n"
      "7:\n\t"  // both below 1: the rounded high word of a0*b0 alone (at most 2^32 - 1)
      "uxth r1, r0\n\t"
      "lsrs r0, r0, #16\n\t"
      "uxth r3, r2\n\t"
      "lsrs r2, r2, #16\n\t"
      "movs r4, r1\n\t"
      "muls r4, r3\n\t"  // p00
      "muls r1, r2\n\t"  // p01
      "muls r2, r0\n\t"  // p11
      "muls r0, r3\n\t"  // p10
      "adds r1, r1, r0\n\t"
      "bcc 8f\n\t"
      "movs r0, #1\n\t"
      "lsls r0, r0, #16\n\t"
      "adds r2, r2, r0\n"
      "8:\n\t"
      "lsrs r0, r1, #16\n\t"
      "lsls r1, r1, #16\n\t"
      "adds r4, r4, r1\n\t"
      "adcs r0, r2\n\t"
      "lsrs r4, r4, #31\n\t"
      "adds r0, r0, r4\n\t"
      "movs r1, #0\n\t"
      "cmp r7, #0\n\t"
      "bge 6b\n\t"
      "rsbs r0, r0, #0\n\t"  // -(0:r0): the high word -1 unless r0 was 0
      "sbcs r1, r1\n\t"
      "b 6b\n"
      "9:\n\t"
      "pop {r0, r1, r2, r3, r4, r5, r6, r7}\n\t"
      "sub sp, #4\n\t"  // 8-byte alignment for the call
      "bl mwd_q32_mul_raw_c\n\t"
      "add sp, #4\n\t"
      "pop {pc}");
}

}  // namespace detail
#endif

// ---- functions, found by argument-dependent lookup ----

inline bool isfinite(Q32 v) { return !v.saturated(); }
inline bool isnan(Q32 /*v*/) { return false; }
inline bool isinf(Q32 v) { return v.saturated(); }
inline Q32 abs(Q32 v) { return v < Q32() ? -v : v; }

/// √v, rounded to nearest; v < 0 gives 0 (there is no NaN), a rail gives the positive rail.
inline Q32 sqrt(Q32 v) {
  if (v.saturated()) return Q32::rail(false);
  if (!(v > Q32())) return Q32();
  const std::uint64_t r = static_cast<std::uint64_t>(v.raw());
  // √(r·2⁻³²)·2³² = √(r·2³²)
  return Q32::from_raw(static_cast<std::int64_t>(detail::isqrt128(detail::U128{r >> 32, r << 32})));
}

namespace detail {
/// 1/√m' at the centres of 48 segments of m' ∈ [1/4, 1) (m' = m·2⁻³², segment m >> 26), in Q2.30:
/// sqrt_fast's first estimate (relative error below 2⁻⁷; 192 bytes of flash).
struct RsqrtTable {
  std::uint32_t v[48] = {};
  constexpr RsqrtTable() {
    for (int i = 0; i < 48; ++i) {
      const double mid = (16.0 + i + 0.5) / 64.0;
      // 1/√mid by Newton in double (constexpr: no std::sqrt), from 1.5 (1/√mid ∈ (1, 2]).
      double y = 1.5;
      for (int k = 0; k < 8; ++k) y = y * (3.0 - mid * y * y) / 2.0;
      v[i] = static_cast<std::uint32_t>(to_q(y, 30));
    }
  }
};
inline constexpr RsqrtTable kRsqrt{};

/// y ≈ 1/√(m·2⁻³²) in Q2.30 for m ∈ [2³⁰, 2³²): the table, then y ← y·(3 − m'y²)/2 three times
/// (the table's 2⁻⁷ → below 2⁻³⁰); sqrt_fast's and rsqrt_fast's common first step.
MWD_FIXED_INLINE std::uint32_t rsqrt_word(std::uint32_t m) {
  std::uint32_t y = kRsqrt.v[(m >> 26) - 16u];
  for (int k = 0; k < 3; ++k) {
    const auto y2 = static_cast<std::uint32_t>((mul32x32(y, y) + (1u << 30)) >> 31);  // y²·2²⁹ ≤ 2³¹
    const std::uint32_t my2 = hi32(mul32x32(m, y2) + 0x80000000u);                   // m'y²·2²⁹
    const std::uint32_t t = (3u << 29) - my2;                                        // (3 − m'y²)·2²⁹
    y = static_cast<std::uint32_t>((mul32x32(y, t) + (1u << 29)) >> 30);             // Q2.30
  }
  return y;
}
}  // namespace detail

/// √v on 32-bit words, for the norms of the static solution and the tracker (their noise is
/// ~1e-4): the root of v's top 32 significant bits, exact for those bits (floor, then rounded
/// where the result has fewer bits than that), so within 2⁻³¹ relative (test_fixed.cpp); exact
/// squares whose root has at most 32 significant bits (1, 4, 0.25, …) give their root exactly.
/// From 1/√ by a table and three Newton steps (nine word products), then a correction of the root
/// against its square (a step or two: the Newton root is within a few units): measured ~490
/// Cortex-M0 instructions a call against sqrt's ~1 000 (README S6). v ≤ 0 gives 0 and a rail the
/// positive rail, as sqrt.
inline Q32 sqrt_fast(Q32 v) {
  if (v.saturated()) return Q32::rail(false);
  if (!(v > Q32())) return Q32();
  using detail::hi32;
  using detail::mul32x32;
  const auto x = static_cast<std::uint64_t>(v.raw());  // 1 ≤ x < 2⁶³
  const int s = detail::clz64_fast(x) & ~1;              // even: 0..62
  const std::uint64_t xn = x << s;                        // ∈ [2⁶², 2⁶⁴)
  const std::uint32_t m = hi32(xn);                       // ∈ [2³⁰, 2³²)
  const std::uint32_t y = detail::rsqrt_word(m);  // ≈ 1/√(m·2⁻³²) in Q2.30
  // r = ⌊√xn⌋ (< 2³²): from m'·y, then stepped to the floor against r² (xn's low word included).
  std::uint64_t r = (mul32x32(m, y) + (1u << 29)) >> 30;  // √m'·2³², ≈ √xn
  if (r > 0xFFFFFFFFu) r = 0xFFFFFFFFu;
  while (r > 0 && mul32x32(static_cast<std::uint32_t>(r), static_cast<std::uint32_t>(r)) > xn) --r;
  while (r < 0xFFFFFFFFu && mul32x32(static_cast<std::uint32_t>(r + 1), static_cast<std::uint32_t>(r + 1)) <= xn) ++r;
  // √(x·2³²) = √xn·2¹⁶/2^(s/2).
  const int sh = 16 - s / 2;  // 16 .. −15
  std::uint64_t q = r;
  if (sh > 0) {
    q = r << sh;
  } else if (sh < 0) {
    q = (r + (1ull << (-sh - 1))) >> -sh;
  }
  return Q32::from_raw(static_cast<std::int64_t>(q));
}

/// 1/√v on 32-bit words, within 2⁻²⁸ relative or one LSB (test_fixed.cpp): sqrt_fast's table
/// and its three Newton steps on v's top 32 significant bits, without a root's correction. For a
/// norm that divides: the tracker's amplitude prior takes |Zp| = n·(1/√n) and Zs·conj(Zp)/|Zp|
/// with one product each, where sqrt_fast and a reciprocal took ~830 Cortex-M0 instructions
/// (M0 auto: −387 a frame). v ≤ 0 and a rail give the positive rail (not finite: the caller's
/// checks see it).
inline Q32 rsqrt_fast(Q32 v) {
  if (v.saturated() || !(v > Q32())) return Q32::rail(false);
  using detail::hi32;
  const auto x = static_cast<std::uint64_t>(v.raw());  // 1 ≤ x < 2⁶³
  const int s = detail::clz64_fast(x) & ~1;              // even: 0..62
  const std::uint32_t m = hi32(x << s);                   // ∈ [2³⁰, 2³²): m' = m·2⁻³²
  const std::uint32_t y = detail::rsqrt_word(m);  // ≈ 1/√m' in Q2.30
  // v = m'·2^(32 − s), so 1/√v = y·2⁻³⁰·2^(s/2 − 16): raw = y·2^(s/2 − 14).
  const int sh = s / 2 - 14;  // −14..17
  std::uint64_t q = y;
  if (sh > 0) {
    q <<= sh;
  } else if (sh < 0) {
    q = (q + (1ull << (-sh - 1))) >> -sh;
  }
  return Q32::from_raw(static_cast<std::int64_t>(q));
}

namespace detail {
/// floor((2⁶⁴ − 1)/d) − 2³² for a normalised d (d ≥ 2³¹), the value of reciprocal32, on every
/// target: on armv6-m reciprocal32 itself (no 64-bit division there), elsewhere the quotient's low
/// word (the quotient lies in [2³², 2³³)).
MWD_FIXED_INLINE std::uint32_t reciprocal32_any(std::uint32_t d) {
#if defined(MWD_FIXED_ARMV6M)
  return reciprocal32(d);
#else
  return static_cast<std::uint32_t>(~0ull / d);
#endif
}
}  // namespace detail

/// 1/v to a relative error below 2⁻³⁰, for a reciprocal that is multiplied by next (recip_ in
/// scalar.hpp). It is not the rounded quotient Q32(1)/v: it is the reciprocal of v's top 32
/// significant bits, floor((2⁶⁴ − 1)/d1) or up to 2 below it (reciprocal32_near: each error below
/// 2⁻³¹ relative), shifted into place (by words) and rounded: about 230 instructions on a Cortex-M0
/// against a division's ~1 000. The same bits on every target. 1/0 gives the positive rail, 1/rail 0 (as Q32(1)/v does), and a quotient beyond
/// the range (|v| = 2⁻³²) its rail.
inline Q32 recip(Q32 v) {
  if (v.saturated()) return Q32();
  if (v.raw() == 0) return Q32::rail(false);
  const bool neg = v.raw() < 0;
  const std::uint64_t u = Q32::mag(v.raw());  // 1 ≤ u < 2⁶³
  const int n = detail::clz64_fast(u);         // 1..63
  if (n >= 63) return Q32::rail(neg);           // u = 1: 2⁶⁴ is beyond the range
  if (n < 1) return Q32::from_raw(neg ? -1 : 1);  // u ≥ 2⁶³: not a Q32 magnitude (for the analyser)
  // The shifts by words below: by a variable count a 64-bit shift is a library call on the M0.
  const std::uint32_t uh = detail::hi32(u), ul = detail::lo32(u);
  const std::uint32_t d1 = n >= 32 ? ul << (n - 32) : (uh << n) | (ul >> (32 - n));  // hi32(u << n) ≥ 2³¹
  // 2⁶⁴/u = 2^(64+n)/(u·2ⁿ) with u·2ⁿ ∈ [d1·2³², (d1 + 1)·2³²), so 2⁶⁴/u ≈ r·2^(n−32).
  const std::uint64_t r = (1ull << 32) + detail::reciprocal32_near(d1);  // < 2³³; at most 2 below the floor
  std::uint64_t q = r;
  if (n < 32) {
    const int sh = 32 - n;                                  // 1..31
    const std::uint64_t t = r + (1u << (sh - 1));            // rounded; < 2³⁴
    const std::uint32_t th = detail::hi32(t), tl = detail::lo32(t);
    q = (static_cast<std::uint64_t>(th >> sh) << 32) | ((tl >> sh) | (th << (32 - sh)));
  } else if (n > 32) {
    // r << k, k = n − 32 ≤ 30: below 2³³·2³⁰ = 2⁶³, and r < 2³³ − 1 when n = 62 (u ≥ 2).
    const int k = n - 32;
    const std::uint32_t rh = detail::hi32(r), rl = detail::lo32(r);
    q = (static_cast<std::uint64_t>((rh << k) | (rl >> (32 - k))) << 32) | (rl << k);
  }
  const auto m = static_cast<std::int64_t>(q);
  return Q32::from_raw(neg ? -m : m);
}

/// √(a² + b²) without intermediate overflow (exact 128-bit sum of squares).
inline Q32 hypot(Q32 a, Q32 b) {
  if (a.saturated() || b.saturated()) return Q32::rail(false);
  const detail::U128 s = detail::add128(detail::mul_u64(Q32::mag(a.raw()), Q32::mag(a.raw())),
                                        detail::mul_u64(Q32::mag(b.raw()), Q32::mag(b.raw())));
  const std::uint64_t h = detail::isqrt128(s);
  if (h >= static_cast<std::uint64_t>(Q32::kMaxRaw)) return Q32::rail(false);
  return Q32::from_raw(static_cast<std::int64_t>(h));
}

/// √(a² + b²) > t, exactly (a² + b² > t² on the 128-bit squares; no root): hypot(a, b) > t but
/// for the values whose root rounds down onto t. A saturated operand compares as hypot gives it.
inline bool hypot_exceeds(Q32 a, Q32 b, Q32 t) {
  if (a.saturated() || b.saturated() || t.saturated()) return hypot(a, b) > t;
  if (t.raw() < 0) return true;
  const detail::U128 s = detail::add128(detail::mul_u64(Q32::mag(a.raw()), Q32::mag(a.raw())),
                                        detail::mul_u64(Q32::mag(b.raw()), Q32::mag(b.raw())));
  const auto ut = static_cast<std::uint64_t>(t.raw());
  return detail::less128(detail::mul_u64(ut, ut), s);
}

namespace detail {
/// round(num·2³²/den) for 0 ≤ num ≤ den, den > 0 (at most 2³²): atan2's ratio. On armv6-m one
/// digit of the 3-by-2 division (div_u128 computes two); elsewhere div_u128. The same bits on every
/// target (round half up on the exact remainder).
inline std::uint64_t ratio_q32(std::uint64_t num, std::uint64_t den) {
  if (num >= den) return 1ull << 32;  // num = den
#if defined(MWD_FIXED_ARMV6M)
  const int s = clz64_fast(den);
  const std::uint64_t dn = den << s, nn = num << s;  // nn < dn, dn ≥ 2⁶³
  std::uint64_t r = 0;
  const std::uint32_t q = div3by2(hi32(nn), lo32(nn), 0, dn, reciprocal32(hi32(dn)), r);
  return r >= dn - r ? std::uint64_t{q} + 1 : q;  // r and dn − r: the remainder's, times 2^s
#else
  std::uint64_t rem = 0;
  const std::uint64_t q = div_u128(num >> 32, num << 32, den, rem);
  return rem >= den - rem ? q + 1 : q;
#endif
}
}  // namespace detail

/// atan2(y, x) in (−π, π]; atan2(0, 0) = 0; a saturated argument gives the positive rail.
inline Q32 atan2(Q32 y, Q32 x) {
  if (y.saturated() || x.saturated()) return Q32::rail(false);
  const std::uint64_t ax = Q32::mag(x.raw()), ay = Q32::mag(y.raw());
  if (ax == 0 && ay == 0) return Q32();
  const bool swap = ay > ax;
  const std::uint64_t num = swap ? ax : ay, den = swap ? ay : ax;
  // t = num/den ∈ [0, 1] in Q2.62, from the quotient rounded to 2⁻³² (ratio_q32): its error,
  // ≤ 2⁻³³, moves the angle by at most 1.2e-10 rad (atan′ ≤ 1); one quotient digit instead of two
  // saves ~120 Cortex-M0 instructions an atan2 (measured: −614 a frame, 5 atan2).
  std::uint64_t t = detail::ratio_q32(num, den) << 30;
  constexpr int kShift = 62 - detail::kAtanSegBits;
  std::uint64_t seg = t >> kShift;
  if (seg >= static_cast<std::uint64_t>(detail::kAtanSegs)) seg = detail::kAtanSegs - 1;
  const std::int64_t centre = static_cast<std::int64_t>((seg << kShift) + (1ull << (kShift - 1)));
  const std::int64_t d = static_cast<std::int64_t>(t) - centre;  // |d| ≤ 2⁵⁵
  const std::int32_t* c = detail::kAtan.c31[seg];
  auto q62 = [](std::int32_t q31) { return static_cast<std::int64_t>(static_cast<std::uint64_t>(std::int64_t{q31}) << 31); };
  // Every factor within ±1 (|d| ≤ 2⁵⁵, the coefficients and partial sums of atan on [0, 1]).
  std::int64_t p = q62(c[2]);
  p = detail::mul_q62_short(p, d) + q62(c[1]);
  p = detail::mul_q62_short(p, d) + q62(c[0]);
  p = detail::mul_q62_short(p, d) + detail::kAtan.c0[seg];  // atan(t) in Q2.62, within [0, π/4]
  if (p < 0) p = 0;
  std::int64_t a = (p + 1) >> 1;               // Q2.61
  if (swap) a = detail::kPiO2Q61 - a;
  if (x.raw() < 0) a = detail::kPiQ61 - a;
  // Q2.61 → Q31.32, rounded to nearest (a ≥ 0 here).
  std::int64_t q = (a + (std::int64_t{1} << 28)) >> 29;
  if (y.raw() < 0) q = -q;
  return Q32::from_raw(q);
}

/// atan2 within 1e-9 rad (test_fixed.cpp) on 32-bit words, for the static solution's reported
/// angles (their noise is ~1e-4 rad): the ratio t = num/den ≤ 1 from the reciprocal of den's top
/// word (within 2⁻³¹), then atan's per-segment cubic (atan2's table) with word products. One
/// reciprocal and five word products against atan2's 3-by-2 division and Q2.62 products: measured
/// ~620 Cortex-M0 instructions a call against atan2's ~860 (README S6). Not for the tracker's raw
/// phase: that one starts the cold Gauss–Newton, whose static variant-4 frame then left the
/// fixed-against-double tolerance. Rails and (0, 0) as atan2.
inline Q32 atan2_fast(Q32 y, Q32 x) {
  if (y.saturated() || x.saturated()) return Q32::rail(false);
  using detail::hi32;
  using detail::lo32;
  using detail::mul32x32;
  const std::uint64_t ax = Q32::mag(x.raw()), ay = Q32::mag(y.raw());
  if (ax == 0 && ay == 0) return Q32();
  const bool swap = ay > ax;
  const std::uint64_t num = swap ? ax : ay, den = swap ? ay : ax;
  // t·2³² ≈ nn/d1 with nn, dn = num, den normalised (dn's top bit set) and d1 = dn's top word:
  // (nn·(2³² + v)) >> 64, v ≈ reciprocal32(d1). Leaving dn's low word out overestimates t by at
  // most 2⁻³¹·t, v's 2 units at most underestimate it by 2⁻³¹·t; the floors take at most 2⁻³² more.
  std::uint64_t t = 1ull << 32;
  if (num != den) {
    const int sh = detail::clz64_fast(den);
    // The shifts by words (by a variable count a 64-bit shift is a library call on the M0).
    std::uint64_t nn = num;
    std::uint32_t d1 = hi32(den);
    if (sh >= 32) {
      nn = static_cast<std::uint64_t>(lo32(num) << (sh - 32)) << 32;
      d1 = lo32(den) << (sh - 32);
    } else if (sh > 0) {
      nn = (static_cast<std::uint64_t>((hi32(num) << sh) | (lo32(num) >> (32 - sh))) << 32) | (lo32(num) << sh);
      d1 = (hi32(den) << sh) | (lo32(den) >> (32 - sh));
    }
    const std::uint32_t v = detail::reciprocal32_near(d1);  // at most 2 below: −2⁻³¹·t at most
    const std::uint32_t nh = hi32(nn), nl = lo32(nn);
    const std::uint64_t inner = mul32x32(nh, v) + nl + hi32(mul32x32(nl, v));  // ≤ 2⁶⁴ − 1
    t = static_cast<std::uint64_t>(nh) + hi32(inner);
    if (t > (1ull << 32)) t = 1ull << 32;
  }
  // Segment i of 128 (centre (i + ½)/128), d = t − centre with |d| ≤ 2⁻⁸ as D = d·2³⁸.
  std::uint64_t seg = t >> 25;
  if (seg >= static_cast<std::uint64_t>(detail::kAtanSegs)) seg = detail::kAtanSegs - 1;
  const auto d32 = static_cast<std::int32_t>(static_cast<std::int64_t>(t) - static_cast<std::int64_t>((seg << 25) + (1u << 24)));
  const bool dneg = d32 < 0;
  const std::uint32_t ud = static_cast<std::uint32_t>(dneg ? -d32 : d32) << 6;  // |d|·2³⁸ ≤ 2³⁰
  const std::int32_t* c = detail::kAtan.c31[seg];
  // Signed word × |d|: (|a|·ud) >> 38 with the sign of a·d, a in Q1.31.
  auto times_d = [&](std::int64_t a31) -> std::int64_t {  // a·d·2³¹
    const bool an = a31 < 0;
    const std::uint64_t m = (mul32x32(static_cast<std::uint32_t>(an ? -a31 : a31), ud) + (1ull << 37)) >> 38;
    return an != dneg ? -static_cast<std::int64_t>(m) : static_cast<std::int64_t>(m);
  };
  const std::int64_t u1 = c[1] + times_d(c[2]);  // (a2 + a3·d)·2³¹
  const std::int64_t u2 = c[0] + times_d(u1);    // (a1 + (a2 + a3·d)·d)·2³¹, in [2³⁰, 2³¹]
  // a0 + u2·d in Q2.61: u2·|d|·2⁶⁹ >> 8.
  const std::uint64_t pm = (mul32x32(static_cast<std::uint32_t>(u2), ud) + 128u) >> 8;
  std::int64_t a = (detail::kAtan.c0[seg] >> 1) + (dneg ? -static_cast<std::int64_t>(pm) : static_cast<std::int64_t>(pm));
  if (a < 0) a = 0;
  if (swap) a = detail::kPiO2Q61 - a;
  if (x.raw() < 0) a = detail::kPiQ61 - a;
  std::int64_t q = (a + (std::int64_t{1} << 28)) >> 29;  // Q2.61 → Q31.32, rounded (a ≥ 0)
  if (y.raw() < 0) q = -q;
  return Q32::from_raw(q);
}

namespace detail {
/// A sin/cos series tail in 32-bit words: coefficient k of c_0 − x·(c_1 − x·(c_2 − …)) is
/// 1/(first + 2k)! scaled by 2^shift_k (each fills its word); the step from k+1 to k multiplies
/// by x (Q0.32) and shifts by shift_{k+1} − shift_k. Returns x2·tail at the scale 2^shift_0.
struct SinCosTail {
  std::uint32_t c[6];
  int down[6];  ///< down[k]: shift_k − shift_{k−1} (k ≥ 1)
  int n;
};
constexpr SinCosTail make_sincos_tail(int first, const int (&shift)[6], int n) {
  SinCosTail t{};
  double f = 1.0;
  for (int i = 2; i <= first; ++i) f /= static_cast<double>(i);  // 1/first!
  for (int k = 0; k < n; ++k) {
    if (k > 0) f /= static_cast<double>((first + 2 * k - 1) * (first + 2 * k));
    t.c[k] = static_cast<std::uint32_t>(to_q(f, shift[k]));
    t.down[k] = k > 0 ? shift[k] - shift[k - 1] : 0;
  }
  t.n = n;
  return t;
}
inline constexpr SinCosTail kSinTail = make_sincos_tail(5, {38, 44, 50, 57, 64, 0}, 5);  // 1/5! .. 1/13!
inline constexpr SinCosTail kCosTail = make_sincos_tail(4, {36, 41, 47, 53, 60, 68}, 6);  // 1/4! .. 1/14!
// Below |r| = 1/8 (small angles: a de-rotation's, the usual case) three terms of each: the first
// one left out, r⁴·r⁶/11! (sin) or r⁴·r⁶/10! (cos), is below 3e-16, against the 2⁻³³ (1.2e-10) to
// which the results are rounded. Two and three word products fewer.
inline constexpr SinCosTail kSinTailSmall = make_sincos_tail(5, {38, 44, 50, 57, 64, 0}, 3);  // 1/5! .. 1/9!
inline constexpr SinCosTail kCosTailSmall = make_sincos_tail(4, {36, 41, 47, 53, 60, 68}, 3);  // 1/4! .. 1/8!
static_assert(kSinTail.c[0] > (1u << 31) && kSinTail.c[4] > (1u << 31) && kCosTail.c[0] > (1u << 31) &&
                  kCosTail.c[5] > (1u << 31),
              "each tail coefficient fills its word");
MWD_FIXED_INLINE std::uint32_t sincos_tail(std::uint32_t x2, std::uint32_t x, const SinCosTail& t) {
  std::uint32_t v = t.c[t.n - 1];
  for (int k = t.n - 1; k >= 1; --k) v = t.c[k - 1] - (hi32(mul32x32(x, v) + 0x80000000u) >> t.down[k]);
  return hi32(mul32x32(x2, v) + 0x80000000u);
}

/// sin and cos of a Q31.32 angle: n = round(v·2/π), r = v − n·π/2 (128-bit), Taylor polynomials on
/// r ∈ [−π/4, π/4] in Q2.62, then the quadrant.
inline void sincos(Q32 v, Q32& s_out, Q32& c_out) {
  if (v.saturated()) {
    s_out = c_out = Q32::rail(false);
    return;
  }
  // n = round(v·2/π): raw·(2/π·2⁶²) is v·2/π in units of 2⁻⁹⁴. Below 0.78 (< π/4: |v·2/π| <
  // 0.4966) n is 0 and r = v exactly, raw·2³⁰: that shortcut (small angles, e.g. a de-rotation's)
  // skips the reduction's products and gives its bits.
  constexpr std::int64_t kNoReduction = 3350074491;  // 0.78·2³²
  std::int64_t n = 0, r = 0;
  if (v.raw() < kNoReduction && v.raw() > -kNoReduction) {
    r = static_cast<std::int64_t>(static_cast<std::uint64_t>(v.raw()) << 30);  // |r| < 2⁶²
  } else {
    bool ok = true;
    n = mul_shift<62 + 32>(v.raw(), kTwoOverPiQ62, ok);
    // r·2⁶² = raw·2³⁰ − n·(π/2·2⁶²), in 128-bit two's complement; the result fits 64 bits.
    const std::uint64_t ur = Q32::mag(v.raw());
    U128 xr{ur >> 34, ur << 30};
    if (v.raw() < 0) xr = neg128(xr);
    U128 np = mul_u64(Q32::mag(n), static_cast<std::uint64_t>(kPiO2Q62));
    if (n >= 0) np = neg128(np);
    r = static_cast<std::int64_t>(add128(xr, np).lo);
  }
  const std::int64_t r2 = mul_q62_short(r, r);  // |r| ≤ π/4 (+ the rounding of n)
  // sin r = r·(1 − r²/3! + r⁴·S(r²)),  cos r = 1 − r²/2 + r⁴·C(r²), with the series' tails
  //     S = 1/5! − r²/7! + r⁴/9! − r⁶/11! + r⁸/13!,  C = 1/4! − r²/6! + … + r⁸/12! − r¹⁰/14!
  // (the first terms left out are below 2⁻⁴⁴). r⁴·S < 0.0032 and r⁴·C < 0.016, so the tails need
  // 32 bits only: Horner on unsigned words (every partial sum of these alternating series is
  // positive), each coefficient scaled to fill its word (sincos_tail), every step rounded. Their
  // error is below 2⁻³⁵, against the 2⁻³³ to which the results are rounded: the largest error of
  // sin and cos over 273 598 angles in [−100, 100] rad went from 1.16e-10 to 1.34e-10, and on
  // Fixed.OutputHash's grid 18 of 1 001 angles moved by one LSB. 13 word products and 3 Q2.62
  // ones instead of 15 Q2.62 ones. The leading terms stay in Q2.62.
  const auto w2 = static_cast<std::uint32_t>((static_cast<std::uint64_t>(r2) + (1u << 29)) >> 30);  // r²
  const std::uint32_t w4 = hi32(mul32x32(w2, w2) + 0x80000000u);  // r⁴ (both Q0.32)
  const bool small = r < (std::int64_t{1} << 59) && r > -(std::int64_t{1} << 59);  // |r| < 1/8
  const std::uint64_t ts = static_cast<std::uint64_t>(sincos_tail(w4, w2, small ? kSinTailSmall : kSinTail))
                           << 24;  // r⁴·S, Q2.62
  const std::uint64_t tc = static_cast<std::uint64_t>(sincos_tail(w4, w2, small ? kCosTailSmall : kCosTail))
                           << 26;  // r⁴·C, Q2.62
  const std::int64_t ps = mul_q62_short(
      kInvFact.v[0] - mul_q62_short(r2, kInvFact.v[3]) + static_cast<std::int64_t>(ts), r);
  const std::int64_t pc = kInvFact.v[0] - ((r2 + 1) >> 1) + static_cast<std::int64_t>(tc);
  // Q2.62 → Q31.32, rounded (symmetrically).
  auto to32 = [](std::int64_t x) {
    const std::uint64_t m = Q32::mag(x);
    const auto q = static_cast<std::int64_t>((m + (1ull << 29)) >> 30);
    return Q32::from_raw(x < 0 ? -q : q);
  };
  const Q32 s = to32(ps), c = to32(pc);
  switch (static_cast<std::uint64_t>(n) & 3u) {
    case 0: s_out = s; c_out = c; break;
    case 1: s_out = c; c_out = -s; break;
    case 2: s_out = -s; c_out = -c; break;
    default: s_out = -c; c_out = s; break;
  }
}
}  // namespace detail

/// sin and cos within 1e-9 (measured 5.1e-10 on [−16, 16]: test_fixed.cpp), on 32-bit words only, for
/// the places that need no more: the tracker's linearisation and the de-rotation, whose errors
/// are then ~1e-7° against a 1e-3° tolerance and a noise of 1e-2°. |v| < 16 (phases; beyond, and
/// rails, it is sincos). The reduction takes 2/π to 64 bits (its error stays below 2⁻⁶⁰·|v|), r =
/// f·π/2 from the quadrant fraction f in Q0.32, and the polynomials are sincos's, with the leading
/// terms in Q0.32 words too: 10 word products for a small angle (|v| < 1/8, a de-rotation's), 19
/// with the reduction, against sincos's 64-bit reduction and Q2.62 products (Cortex-M0: measured
/// ~490 instructions a call on the image's mix, against sincos's ~800; README S6).
/// sin 0 = 0 and cos 0 = 1 exactly; sin(−v) = −sin v.
inline void sincos_fast(Q32 v, Q32& s_out, Q32& c_out) {
  constexpr std::int64_t kMaxArg = std::int64_t{1} << 36;  // 16 rad
  const std::int64_t raw = v.raw();
  if (v.saturated() || raw >= kMaxArg || raw <= -kMaxArg) {
    detail::sincos(v, s_out, c_out);
    return;
  }
  using detail::hi32;
  using detail::lo32;
  using detail::mul32x32;
  const std::uint64_t a = Q32::mag(raw);  // |v|·2³², < 2³⁶
  constexpr std::uint64_t kNoReduction = 3350074491u;  // 0.78·2³² (< π/4: n = 0, r = |v|)
  std::uint32_t u = 0, n = 0;  // |r| in Q0.32, the quadrant of |v|
  bool rneg = false;
  if (a < kNoReduction) {
    u = static_cast<std::uint32_t>(a);
  } else {
    // x·2³² = a·(2/π·2⁶⁴)/2⁶⁴ with 2/π·2⁶⁴ = C1·2³² + C0 and a = ah·2³² + al (ah < 16).
    constexpr std::uint64_t kC = static_cast<std::uint64_t>(detail::kTwoOverPiQ62) << 2;
    constexpr std::uint32_t kC1 = static_cast<std::uint32_t>(kC >> 32), kC0 = static_cast<std::uint32_t>(kC);
    const std::uint32_t ah = hi32(a), al = lo32(a);
    const std::uint64_t t = mul32x32(al, kC1) + mul32x32(ah, kC0) + hi32(mul32x32(al, kC0));  // < 2⁶⁴
    // x·2³², rounded on t's low word (the bits below are within 2⁻³² of the quadrant).
    const std::uint64_t x = static_cast<std::uint64_t>(ah) * kC1 + hi32(t) + (lo32(t) >> 31);
    n = hi32(x + 0x80000000u);  // round(x)
    const auto f = static_cast<std::int64_t>(x - (static_cast<std::uint64_t>(n) << 32));  // [−2³¹, 2³¹]
    rneg = f < 0;
    const auto uf = static_cast<std::uint32_t>(rneg ? -f : f);  // |f|·2³² ≤ 2³¹
    constexpr auto kPiO2 = static_cast<std::uint32_t>((detail::kPiO2Q62 + (std::int64_t{1} << 30)) >> 31);  // Q1.31
    u = static_cast<std::uint32_t>((mul32x32(uf, kPiO2) + (1u << 30)) >> 31);  // |r|·2³² ≤ (π/4)·2³²
  }
  // sin r = r − r·(r²/3! − r⁴·S),  cos r = 1 − (r²/2 − r⁴·C): S and C as in sincos.
  const std::uint32_t w = hi32(mul32x32(u, u) + 0x80000000u);   // r², Q0.32
  const std::uint32_t w4 = hi32(mul32x32(w, w) + 0x80000000u);  // r⁴
  const bool small = u < (1u << 29);                            // |r| < 1/8
  const std::uint32_t ts = detail::sincos_tail(w4, w, small ? detail::kSinTailSmall : detail::kSinTail);  // ·2³⁸
  const std::uint32_t tc = detail::sincos_tail(w4, w, small ? detail::kCosTailSmall : detail::kCosTail);  // ·2³⁶
  constexpr std::uint32_t kSixth = 0x2AAAAAABu;  // 2³²/6, rounded
  const std::uint32_t xs = hi32(mul32x32(w, kSixth) + 0x80000000u) - ((ts + 32u) >> 6);
  const std::uint32_t sr = u - hi32(mul32x32(u, xs) + 0x80000000u);  // sin |r|, Q0.32
  const std::uint32_t yc = ((w + 1u) >> 1) - ((tc + 8u) >> 4);
  const Q32 sn = Q32::from_raw(rneg ? -static_cast<std::int64_t>(sr) : static_cast<std::int64_t>(sr));
  const Q32 cs = Q32::from_raw((std::int64_t{1} << 32) - yc);
  Q32 s, c;  // NOLINT(cppcoreguidelines-pro-type-member-init): the switch writes both
  switch (n & 3u) {
    case 0: s = sn; c = cs; break;
    case 1: s = cs; c = -sn; break;
    case 2: s = -sn; c = -cs; break;
    default: s = -cs; c = sn; break;
  }
  s_out = raw < 0 ? -s : s;
  c_out = c;
}

inline Q32 sin(Q32 v) {
  Q32 s{}, c{};
  detail::sincos(v, s, c);
  return s;
}
inline Q32 cos(Q32 v) {
  Q32 s{}, c{};
  detail::sincos(v, s, c);
  return c;
}
/// Both at once (one reduction and one pair of polynomials; the bits of sin() and cos()).
inline void sincos(Q32 v, Q32& s, Q32& c) { detail::sincos(v, s, c); }

}  // namespace fixed

using Q32 = fixed::Q32;

}  // namespace mwd::algo

namespace std {
template <>
class numeric_limits<mwd::algo::Q32> {
 public:
  static constexpr bool is_specialized = true;
  static constexpr bool is_signed = true;
  static constexpr bool is_integer = false;
  static constexpr bool is_exact = true;
  static constexpr bool has_infinity = false;
  static constexpr bool has_quiet_NaN = false;
  static constexpr bool has_signaling_NaN = false;
  static constexpr int digits = 63;
  static constexpr int digits10 = 18;
  static constexpr int radix = 2;
  static constexpr mwd::algo::Q32 min() { return mwd::algo::Q32::from_raw(1); }
  static constexpr mwd::algo::Q32 lowest() { return -mwd::algo::Q32::max_value(); }
  static constexpr mwd::algo::Q32 max() { return mwd::algo::Q32::max_value(); }
  static constexpr mwd::algo::Q32 epsilon() { return mwd::algo::Q32::from_raw(1); }
  static constexpr mwd::algo::Q32 round_error() { return mwd::algo::Q32(0.5); }
  static constexpr mwd::algo::Q32 infinity() { return mwd::algo::Q32::rail(false); }
  static constexpr mwd::algo::Q32 quiet_NaN() { return mwd::algo::Q32::rail(false); }
  static constexpr mwd::algo::Q32 denorm_min() { return mwd::algo::Q32::from_raw(1); }
};
}  // namespace std

namespace Eigen {
template <>
struct NumTraits<mwd::algo::Q32> : GenericNumTraits<mwd::algo::Q32> {
  using Q = mwd::algo::Q32;
  typedef Q Real;
  typedef Q NonInteger;
  typedef Q Literal;
  typedef Q Nested;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 2,
    MulCost = 8
  };
  static constexpr Q epsilon() { return Q::from_raw(1); }
  static constexpr Q dummy_precision() { return Q::from_raw(1 << 12); }  // ≈ 1e-6
  static constexpr Q highest() { return Q::max_value(); }
  static constexpr Q lowest() { return -Q::max_value(); }
  static constexpr Q infinity() { return Q::rail(false); }
  static constexpr Q quiet_NaN() { return Q::rail(false); }
  static constexpr int digits10() { return 9; }
  static constexpr int digits() { return 63; }
};
}  // namespace Eigen
