// Breakline core -- floating-point expansion arithmetic.
//
// An *expansion* is a finite sequence e[0..n) of doubles whose exact
// (real-number) sum represents a value.  Every routine here keeps the
// components sorted by increasing magnitude and *nonoverlapping* (the lowest
// set bit of a larger component lies above the highest set bit of a smaller
// one), so the largest component e[n-1] carries the sign of the whole value.
// Zero components are eliminated, except that the value 0 is the one-element
// expansion {0.0}.
//
// The methods are the published ones, re-implemented from the papers:
//   * TwoSum: Knuth, TAOCP vol. 2, 4.2.2 (Møller 1965).  Error-free for any
//     two finite doubles whose sum does not overflow, in round-to-nearest.
//   * Split / TwoProduct: Dekker 1971, "A floating-point technique for
//     extending the available precision", Numer. Math. 18 (split attributed
//     to Veltkamp).  FMA free.
//   * Expansion sum with zero elimination and scale_expansion:
//     J. R. Shewchuk 1997, "Adaptive Precision Floating-Point Arithmetic and
//     Fast Robust Geometric Predicates", DCG 18:305-363, Theorems 13 and 19
//     (FAST-EXPANSION-SUM, SCALE-EXPANSION).  These theorems assume
//     round-to-nearest-even, which is the IEEE-754 default.
//
// Validity contract (applies to every function below):
//   1. IEEE-754 binary64, round-to-nearest-even, no FP contraction.  A fused
//      multiply-add formed by the compiler from e.g. `x - ahi*bhi` makes the
//      rounding error of the product disappear from one place but not the
//      others, so the "error-free" identities below stop being identities.
//      Every translation unit that includes this header must therefore be
//      compiled with -ffp-contract=off (GCC contracts by default, even with
//      -std=c++20, whenever FMA is available, e.g. -march=native).
//      x87 extended precision (FLT_EVAL_METHOD != 0) is not supported.
//   2. No overflow: |a|, |b| and all results stay below ~2^996 (the split
//      multiplies by 2^27+1).
//   3. No underflow in products: two_product(a, b) is error-free when the
//      exact product a*b is a multiple of 2^-1074, e.g. when a is a multiple
//      of 2^ea, b of 2^eb and ea + eb >= -1074.  (Additions never lose bits
//      to underflow: a sum that lands in the subnormal range is exact.)
//   The predicates arrange (2) and (3) by scaling their inputs by a power of
//   two; see predicates.cpp for the resulting input domain.
#pragma once

#include <cmath>

namespace blcore::expansion {

// x + y == a + b exactly, x = fl(a + b).  (Knuth's TwoSum; 6 flops.)
inline void two_sum(double a, double b, double& x, double& y) {
  x = a + b;
  const double b_virtual = x - a;
  const double a_virtual = x - b_virtual;
  const double b_round = b - b_virtual;
  const double a_round = a - a_virtual;
  y = a_round + b_round;
}

// x + y == a - b exactly, x = fl(a - b).
inline void two_diff(double a, double b, double& x, double& y) {
  x = a - b;
  const double b_virtual = a - x;
  const double a_virtual = x + b_virtual;
  const double b_round = b_virtual - b;
  const double a_round = a - a_virtual;
  y = a_round + b_round;
}

// Veltkamp/Dekker split: hi + lo == a, hi and lo each fit in 26 bits (plus a
// sign), so products of halves are exact.  REQUIRES |a| < 2^996.
inline void split(double a, double& hi, double& lo) {
  constexpr double kSplitter = 134217729.0;  // 2^27 + 1
  const double c = kSplitter * a;
  const double a_big = c - a;
  hi = c - a_big;
  lo = a - hi;
}

// x + y == a * b exactly with b already split into (bhi, blo).
inline void two_product_presplit(double a, double b, double bhi, double blo, double& x, double& y) {
  x = a * b;
  double ahi, alo;
  split(a, ahi, alo);
  const double err1 = x - ahi * bhi;
  const double err2 = err1 - alo * bhi;
  const double err3 = err2 - ahi * blo;
  y = alo * blo - err3;
}

// x + y == a * b exactly, x = fl(a * b).  (Dekker's TwoProduct, no FMA.)
inline void two_product(double a, double b, double& x, double& y) {
  double bhi, blo;
  split(b, bhi, blo);
  two_product_presplit(a, b, bhi, blo, x, y);
}

// h = e + f.  Returns the length of h (>= 1).  h must not alias e or f and
// must have room for elen + flen components.  REQUIRES elen + flen >= 1.
// Shewchuk's FAST-EXPANSION-SUM (merge by magnitude, then a TwoSum chain),
// with zero elimination.  TwoSum is used throughout (FastTwoSum would be valid
// for the first step only); the result is exact unconditionally and
// nonoverlapping by Shewchuk's Theorem 13.
inline int sum(int elen, const double* e, int flen, const double* f, double* h) {
  int i = 0, j = 0, n = 0;
  auto next = [&]() -> double {
    if (j >= flen || (i < elen && std::fabs(e[i]) <= std::fabs(f[j]))) return e[i++];
    return f[j++];
  };
  double q = next();
  for (int k = 1; k < elen + flen; ++k) {
    const double g = next();
    double s, t;
    two_sum(q, g, s, t);
    if (t != 0.0) h[n++] = t;
    q = s;
  }
  if (q != 0.0 || n == 0) h[n++] = q;
  return n;
}

// h = e * b.  Returns the length of h (>= 1); h needs room for 2*elen
// components and must not alias e.  REQUIRES elen >= 1.
// Shewchuk's SCALE-EXPANSION (Theorem 19) with zero elimination.
inline int scale(int elen, const double* e, double b, double* h) {
  double bhi, blo;
  split(b, bhi, blo);
  int n = 0;
  double q, t;
  two_product_presplit(e[0], b, bhi, blo, q, t);
  if (t != 0.0) h[n++] = t;
  for (int i = 1; i < elen; ++i) {
    double p_hi, p_lo, s, u;
    two_product_presplit(e[i], b, bhi, blo, p_hi, p_lo);
    two_sum(q, p_lo, s, u);
    if (u != 0.0) h[n++] = u;
    two_sum(p_hi, s, q, u);  // Shewchuk proves |p_hi| >= |s|; TwoSum is safe anyway
    if (u != 0.0) h[n++] = u;
  }
  if (q != 0.0 || n == 0) h[n++] = q;
  return n;
}

// e := -e (in place).
inline void negate(int elen, double* e) {
  for (int i = 0; i < elen; ++i) e[i] = -e[i];
}

// Sign of the exact value: the sign of the largest (last) component.
inline int sign(int elen, const double* e) {
  const double top = e[elen - 1];
  return (top > 0.0) - (top < 0.0);
}

// A double approximation of the value (components summed from small to large;
// relative error a small multiple of 2^-53 for nonoverlapping input).
inline double estimate(int elen, const double* e) {
  double s = e[0];
  for (int i = 1; i < elen; ++i) s += e[i];
  return s;
}

}  // namespace blcore::expansion
