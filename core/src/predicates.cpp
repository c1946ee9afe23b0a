// Breakline core -- exact fallbacks for the predicates and exact, correctly
// rounded segment intersection.  See predicates.hpp for the filters and
// expansion.hpp for the arithmetic (Dekker 1971, Knuth TwoSum, Shewchuk 1997).
//
// FP contraction must be OFF for this translation unit: if the compiler fuses
// e.g. `a_big = c - a` (with c = splitter * a) in Dekker's split into
// fma(splitter, a, -a), the split no longer yields 26-bit halves, the partial
// products in TwoProduct stop being exact, and the "error-free" transforms
// (whose proofs count every rounding) silently stop returning the exact error.
// The build must pass -ffp-contract=off: GCC contracts across statements by
// default even under -std=c++20 (verified: GCC 12 -O3 -march=native emits
// vfmadd here without the flag) and ignores the STDC pragma (with a
// -Wunknown-pragmas warning, hence the guard).  Clang and other compilers
// honour the pragma below.
#if defined(__clang__) || !defined(__GNUC__)
#pragma STDC FP_CONTRACT OFF
#endif

#include "blcore/predicates.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>

#include "blcore/expansion.hpp"
#include "wide_integer.hpp"

// ---- Exactness domain of the exact stages ------------------------------------
// Let M be the largest |coordinate| among the inputs of one call, E the
// integer with M * 2^-E in [0.5, 1).  The exact stages first multiply every
// coordinate by 2^-E (skipped when 0 <= E <= 60, which is equivalent for the
// argument below), so overflow is impossible for any finite input.
//
// Every scaled nonzero coordinate c' is a multiple of 2^lowbit(c'), with
// lowbit(c') >= floor(log2 |c'|) - 52.  Let lam be the minimum of these.
// TwoSum/TwoDiff/rounding preserve "multiple of 2^g" (g >= -1074), products
// add the exponents, so every intermediate of a degree-k polynomial in the
// coordinates is a multiple of 2^(k*lam), and every two_product is error-free
// as long as k*lam >= -1074 (expansion.hpp, contract 3).  Hence:
//   orient2d (k = 2): exact if every nonzero coordinate has |c| >= 2^-484 M.
//   incircle (k = 4): exact if every nonzero coordinate has |c| >= 2^-215 M.
//   segment_intersection: N = coord * orient is degree 3, but the rounding
//     test multiplies D (degree 2) by a midpoint m whose last bit is ~2^-54
//     below the result; |result| >= 2^(3 lam - 4) (|D| <= 16 after scaling)
//     so the test polynomial needs 5 lam - 59 >= -1074:
//     correctly rounded if every nonzero coordinate has |c| >= 2^-150 M and
//     the result coordinate is 0 or a normal double (|x| >= 2^-1022); a
//     subnormal result is rounded twice (within 1 ulp).
// Because of the scaling only the *spread* of magnitudes within one call
// matters: e.g. UTM data (|c| up to 1e7, every nonzero |c| >= 1e-30) is well
// inside all three domains, and so is any data set at a uniform magnitude
// anywhere from ~1e-290 to ~1e300 (tested at 2^+-478 ~ 1e+-144).
// Outside the domain (extreme magnitude spread inside one call) the low-order
// bits below 2^-1074 are lost to underflow: the result is still computed
// without UB, NaN or overflow, but the sign may be wrong when the exact value
// is tiny relative to the discarded bits.  The filters in predicates.hpp are
// valid for all finite inputs (they decline to decide instead).

namespace blcore {
namespace {

namespace X = expansion;

double pow2(int k) {  // 2^k, REQUIRES -1022 <= k <= 1023
  return std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
}

// E with max|v| * 2^-E in [0.5, 1); returns false if all v are 0.
bool max_exponent(const double* v, int n, int& e) {
  double m = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = std::fabs(v[i]);
    m = a > m ? a : m;  // not std::fmax: no NaN here, and it is an out-of-line call
  }
  if (m == 0.0) return false;
  std::frexp(m, &e);
  return true;
}

// v[i] *= 2^k for all i (exact unless a result is subnormal).
void scale_all(double* v, int n, int k) {
  while (k > 1000) {
    for (int i = 0; i < n; ++i) v[i] *= pow2(1000);
    k -= 1000;
  }
  while (k < -1000) {
    for (int i = 0; i < n; ++i) v[i] *= pow2(-1000);
    k += 1000;
  }
  const double f = pow2(k);
  for (int i = 0; i < n; ++i) v[i] *= f;
}

// Scale into the exactness-safe range (see the domain comment).  Returns
// false if all coordinates are zero.
bool normalize(double* v, int n) {
  int e;
  if (!max_exponent(v, n, e)) return false;
  if (e < 0 || e > 60) scale_all(v, n, -e);
  return true;
}

// h = p*q - r*s exactly; returns length (<= 4).
int two_two_diff_products(double p, double q, double r, double s, double* h) {
  double x[2], y[2];
  X::two_product(p, q, x[1], x[0]);
  X::two_product(r, s, y[1], y[0]);
  y[0] = -y[0];
  y[1] = -y[1];
  return X::sum(2, x, 2, y, h);
}

// h = dx^2 + dy^2 exactly; returns length (<= 4).
int lift(double dx, double dy, double* h) {
  double x[2], y[2];
  X::two_product(dx, dx, x[1], x[0]);
  X::two_product(dy, dy, y[1], y[0]);
  return X::sum(2, x, 2, y, h);
}

// h = e * f exactly.  h needs 2*elen*flen entries; tmp and sc are scratch of
// 2*elen*flen and 2*elen entries.  REQUIRES elen, flen >= 1.
int multiply(int elen, const double* e, int flen, const double* f, double* h, double* tmp,
             double* sc) {
  double* acc = h;
  double* other = tmp;
  int n = X::scale(elen, e, f[0], acc);
  for (int j = 1; j < flen; ++j) {
    const int m = X::scale(elen, e, f[j], sc);
    n = X::sum(n, acc, m, sc, other);
    double* t = acc;
    acc = other;
    other = t;
  }
  if (acc != h)
    for (int i = 0; i < n; ++i) h[i] = acc[i];
  return n;
}

// Exact orientation determinant of (a, b, c) as an expansion (<= 12 terms).
// Coordinates already normalized.
int orient_expansion(double ax, double ay, double bx, double by, double cx, double cy, double* h) {
  double acx, acxt, bcx, bcxt, acy, acyt, bcy, bcyt;
  X::two_diff(ax, cx, acx, acxt);
  X::two_diff(bx, cx, bcx, bcxt);
  X::two_diff(ay, cy, acy, acyt);
  X::two_diff(by, cy, bcy, bcyt);
  if (acxt == 0.0 && bcxt == 0.0 && acyt == 0.0 && bcyt == 0.0) {
    // Common case (Sterbenz: nearby coordinates subtract exactly).
    return two_two_diff_products(acx, bcy, acy, bcx, h);
  }
  // General case: ax*by - ay*bx + bx*cy - by*cx + cx*ay - cy*ax.
  double m1[4], m2[4], m3[4], s12[8];
  const int n1 = two_two_diff_products(ax, by, ay, bx, m1);
  const int n2 = two_two_diff_products(bx, cy, by, cx, m2);
  const int n3 = two_two_diff_products(cx, ay, cy, ax, m3);
  const int n12 = X::sum(n1, m1, n2, m2, s12);
  return X::sum(n12, s12, n3, m3, h);
}

// h = e + s*f for s = +-1, into h (room for elen+flen).
int add_signed(int elen, const double* e, int flen, double* f, bool negate_f, double* h) {
  if (negate_f) X::negate(flen, f);
  return X::sum(elen, e, flen, f, h);
}

bool odd_significand(double q) { return (std::bit_cast<std::uint64_t>(q) & 1u) != 0; }

// Correctly rounded N / D (ties to even).  sd = sign(D) != 0.
double round_quotient(int nlen, const double* N, int dlen, const double* D, int sd) {
  if (X::sign(nlen, N) == 0) return 0.0;
  double q = X::estimate(nlen, N) / X::estimate(dlen, D);
  if (!(q != 0.0) || !std::isfinite(q)) {  // only outside the domain
    q = (X::sign(nlen, N) * sd > 0) ? 0x1p-1022 : -0x1p-1022;
  }
  constexpr int kCap = 256;  // > 2 steps never happen inside the domain
  double sc[256], R[256], T[256];
  for (int iter = 0; iter < kCap; ++iter) {
    // R = N - q D
    int n = X::scale(dlen, D, -q, sc);
    const int rlen = X::sum(nlen, N, n, sc, R);
    // Upper midpoint q + hu (a 2-term expansion, hu = ulp/2):
    //   x > q + hu  <=>  sign(R - hu D) * sign(D) > 0.
    const double up = std::nextafter(q, INFINITY);
    const double hu = (up - q) * 0.5;
    n = X::scale(dlen, D, -hu, sc);
    int tlen = X::sum(rlen, R, n, sc, T);
    const int above_up = X::sign(tlen, T) * sd;
    if (above_up > 0) {
      q = up;
      continue;
    }
    // An exact tie goes to the even neighbour, as IEEE 754 rounding does.
    if (above_up == 0 && odd_significand(q)) return up;
    // Lower midpoint q - hd:  x < q - hd  <=>  sign(R + hd D) * sign(D) < 0.
    const double dn = std::nextafter(q, -INFINITY);
    const double hd = (q - dn) * 0.5;
    n = X::scale(dlen, D, hd, sc);
    tlen = X::sum(rlen, R, n, sc, T);
    const int above_dn = X::sign(tlen, T) * sd;
    if (above_dn < 0) {
      q = dn;
      continue;
    }
    if (above_dn == 0 && odd_significand(q)) return dn;
    break;  // q - hd <= x <= q + hu: q is a nearest double
  }
  return q;
}

double clamp01(double t) {
  if (!(t > 0.0)) return 0.0;  // also maps NaN to 0
  if (t > 1.0) return 1.0;
  return t;
}

// Exact incircle by integer arithmetic when the six coordinate differences
// are integer multiples of one power of two spanning at most 30 bits, as on
// integer or dyadic grids (cocircular lattices: the case that needs the
// exact path most often). Then lifts and minors are below 2^61, their
// products below 2^122 and the sum of three below 2^124: no overflow in
// 128 bits. Returns false (and does nothing) when the data do not fit.
__extension__ typedef __int128 int128;
bool incircle_small_integers(const double* d, double& result) {
  int e;
  if (!max_exponent(d, 6, e)) {
    result = 0.0;
    return true;
  }
  // max|d| < 2^e; scaled by 2^(30-e) every |value| < 2^30. The scaling is
  // exact (power of two, normalized range) and an integer check per value
  // tells whether the data lie on that grid.
  const double f = std::ldexp(1.0, 30 - e);
  std::int64_t q[6];
  for (int i = 0; i < 6; ++i) {
    const double v = d[i] * f;
    if (v != std::trunc(v)) return false;
    q[i] = static_cast<std::int64_t>(v);
  }
  const auto lift = [](std::int64_t x, std::int64_t y) { return int128{x} * x + int128{y} * y; };
  const auto minor = [](std::int64_t p, std::int64_t q2, std::int64_t r, std::int64_t t) {
    return int128{p} * q2 - int128{r} * t;
  };
  const int128 la = lift(q[0], q[1]), lb = lift(q[2], q[3]), lc = lift(q[4], q[5]);
  const int128 det = la * minor(q[2], q[5], q[4], q[3]) + lb * minor(q[4], q[1], q[0], q[5]) +
                     lc * minor(q[0], q[3], q[2], q[1]);
  result = det > 0 ? 1.0 : det < 0 ? -1.0 : 0.0;
  return true;
}

// The in-circle determinant of six doubles (the rounded differences of
// incircle_exact), alift (bdx cdy - cdx bdy) + blift (cdx ady - adx cdy) +
// clift (adx bdy - bdx ady), in double-double arithmetic: Dekker's exact
// products and Knuth's TwoSum for the leading parts, one rounding for the
// trailing ones. Stages B and C need this value only to within a small
// multiple of u^2 times the permanent; the exact expansion of it (four
// 4x4-term products and their sums) costs some thirty times as much.
//
// Error (u = 2^-53; S = |x1 y1| + |x2 y2| of a minor, L its lift, P = sum of
// L S over the three terms, the `permanent` of incircle_exact):
//  * minor x1 y1 - x2 y2 = (p1 + e1) - (p2 + e2) exactly, p1 - p2 = s + t
//    exactly; s + fl(t + fl(e1 - e2)) is off by <= u |e1 - e2| + u |t + ..|
//    <= (2 + 4u) u^2 S, since |e_i| <= u |p_i| and |t| <= u |s|;
//  * lift likewise, off by <= (2 + 4u) u^2 L;
//  * product (g + l)(s + r): g s exact, fl(e + fl(g r + l s)) drops l r and
//    rounds three times: <= 5 u^2 L S (1 + 4u), plus the inputs' errors
//    times the other factor, <= (4 + 16u) u^2 L S: <= 9.5 u^2 L S;
//  * the sum: two exact TwoSums, then four roundings of partial sums of
//    the trailing parts, each below 5 u P: <= 20 u^2 P.
// Total <= 30 u^2 P; kDoubleDoubleErr doubles it. The last addition's
// rounding keeps the sign (fl(x) = 0 iff x = 0, rounding is monotone).
// Underflow: inside the exactness domain (above) every product is
// error-free, as for the exact stages; kGuard covers the rest.
constexpr double kDoubleDoubleErr = 64.0 * 0x1p-53 * 0x1p-53;

struct DoubleDouble {
  double hi, lo;
};

DoubleDouble dd_diff_of_products(double x1, double y1, double x2, double y2) {
  double p1, e1, p2, e2, s, t;
  X::two_product(x1, y1, p1, e1);
  X::two_product(x2, y2, p2, e2);
  X::two_diff(p1, p2, s, t);
  return {s, t + (e1 - e2)};
}

DoubleDouble dd_lift(double x, double y) {
  double q1, f1, q2, f2, g, h;
  X::two_product(x, x, q1, f1);
  X::two_product(y, y, q2, f2);
  X::two_sum(q1, q2, g, h);
  return {g, h + (f1 + f2)};
}

DoubleDouble dd_mul(DoubleDouble a, DoubleDouble b) {
  double p, e;
  X::two_product(a.hi, b.hi, p, e);
  return {p, e + (a.hi * b.lo + a.lo * b.hi)};
}

double incircle_double_double(double adx, double ady, double bdx, double bdy, double cdx,
                              double cdy) {
  const DoubleDouble ta = dd_mul(dd_lift(adx, ady), dd_diff_of_products(bdx, cdy, cdx, bdy));
  const DoubleDouble tb = dd_mul(dd_lift(bdx, bdy), dd_diff_of_products(cdx, ady, adx, cdy));
  const DoubleDouble tc = dd_mul(dd_lift(cdx, cdy), dd_diff_of_products(adx, bdy, bdx, ady));
  double s1, t1, s, t2;
  X::two_sum(ta.hi, tb.hi, s1, t1);
  X::two_sum(s1, tc.hi, s, t2);
  return s + ((((t1 + t2) + ta.lo) + tb.lo) + tc.lo);
}

}  // namespace

namespace detail {

// Exact incircle in fixed point. Every nonzero double is m 2^e with m odd;
// with lo the least such e over the eight coordinates and |v| < 2^hi for
// all of them, every coordinate is an integer multiple of 2^lo below
// 2^(hi - lo) in magnitude. When hi - lo <= 124 the coordinates, as
// integers, are below 2^124, their differences below 2^125, the 2 x 2
// minors and the lifts below 2^251, the three products below 2^502 and
// their sum below 2^504: it fits in eight 64-bit limbs, and the
// determinant of the differences is evaluated exactly in WideInt, an order
// of magnitude cheaper than the expansion of the raw 4 x 4 determinant
// below (the top merge of nested constraints makes thousands of such calls
// on nearly cocircular trapezoids). The span covers surveys in any
// projected CRS (UTM to the micrometre: ~45 bits) and the adversarial
// benchmark's nested constraints (~80 bits); a wider span (a coordinate 1e-30 next to 1e3)
// returns false and the expansion decides. Scale-free, so it needs no
// normalize() and has no underflow domain.
bool incircle_fixed_point(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d,
                          double& result) {
  const double v[8] = {a.x, a.y, b.x, b.y, c.x, c.y, d.x, d.y};
  std::uint64_t mant[8];
  int expo[8];
  int lo = 1 << 20, hi = -(1 << 20);
  for (int i = 0; i < 8; ++i) {
    const auto bits = std::bit_cast<std::uint64_t>(v[i]);
    const int field = static_cast<int>((bits >> 52) & 0x7ff);
    if (field == 0x7ff) return false;  // not finite: not this path's to decide
    std::uint64_t m = bits & ((std::uint64_t{1} << 52) - 1);
    int e = -1074;  // subnormal
    if (field != 0) {
      m |= std::uint64_t{1} << 52;
      e = field - 1075;
    }
    if (m == 0) {
      mant[i] = 0;
      continue;
    }
    const int tz = std::countr_zero(m);
    mant[i] = m >> tz;
    expo[i] = e + tz;
    lo = std::min(lo, expo[i]);
    hi = std::max(hi, expo[i] + static_cast<int>(std::bit_width(mant[i])));
  }
  if (hi < lo) {  // all zero
    result = 0.0;
    return true;
  }
  if (hi - lo > 124) return false;
  Int128 q[8];
  for (int i = 0; i < 8; ++i) {
    const Int128 magnitude =
        mant[i] == 0 ? 0 : static_cast<Int128>(static_cast<UInt128>(mant[i]) << (expo[i] - lo));
    q[i] = v[i] < 0 ? -magnitude : magnitude;
  }
  using W2 = WideInt<2>;
  const W2 adx = W2::from(q[0] - q[6]), ady = W2::from(q[1] - q[7]);
  const W2 bdx = W2::from(q[2] - q[6]), bdy = W2::from(q[3] - q[7]);
  const W2 cdx = W2::from(q[4] - q[6]), cdy = W2::from(q[5] - q[7]);
  const auto lift = [](const W2& x, const W2& y) { return product(x, x) + product(y, y); };
  const auto minor = [](const W2& p, const W2& q2, const W2& r, const W2& t) {
    return product(p, q2) - product(r, t);
  };
  const WideInt<8> det = product(lift(adx, ady), minor(bdx, cdy, cdx, bdy)) +
                         product(lift(bdx, bdy), minor(cdx, ady, adx, cdy)) +
                         product(lift(cdx, cdy), minor(adx, bdy, bdx, ady));
  result = static_cast<double>(det.sign());
  return true;
}

double orient2d_exact(const Vec2& a, const Vec2& b, const Vec2& c) {
  // Three points on one horizontal or vertical line (rows and columns of
  // gridded surveys) are collinear; no expansion needed to see it.
  if ((a.y == b.y && b.y == c.y) || (a.x == b.x && b.x == c.x)) return 0.0;
  double v[6] = {a.x, a.y, b.x, b.y, c.x, c.y};
  if (!normalize(v, 6)) return 0.0;
  double h[16];
  const int n = orient_expansion(v[0], v[1], v[2], v[3], v[4], v[5], h);
  return h[n - 1];
}

int dot_sign(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  // The filter is orient2d's with the subtraction an addition: two rounded
  // differences per product, one product, one sum (the bound in
  // predicates.hpp counts exactly that).
  const double px = q.x - p.x, py = q.y - p.y, dx = b.x - a.x, dy = b.y - a.y;
  const double l = px * dx, r = py * dy;
  const double dot = l + r;
  if (std::fabs(dot) > kOrientErrA * (std::fabs(l) + std::fabs(r)) + kUnderflowGuard) {
    return (dot > 0) - (dot < 0);
  }
  double v[8] = {p.x, p.y, q.x, q.y, a.x, a.y, b.x, b.y};
  if (!normalize(v, 8)) return 0;
  double ex[2], ey[2], fx[2], fy[2];
  X::two_diff(v[2], v[0], ex[1], ex[0]);
  X::two_diff(v[3], v[1], ey[1], ey[0]);
  X::two_diff(v[6], v[4], fx[1], fx[0]);
  X::two_diff(v[7], v[5], fy[1], fy[0]);
  double tmp[8], sc[4], xs[8], ys[8], total[16];
  const int nx = multiply(2, ex, 2, fx, xs, tmp, sc);
  const int ny = multiply(2, ey, 2, fy, ys, tmp, sc);
  const int n = X::sum(nx, xs, ny, ys, total);
  return X::sign(n, total);
}

double incircle_exact(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  double v[8] = {a.x, a.y, b.x, b.y, c.x, c.y, d.x, d.y};
  if (!normalize(v, 8)) return 0.0;
  const double ax = v[0], ay = v[1], bx = v[2], by = v[3];
  const double cx = v[4], cy = v[5], dx = v[6], dy = v[7];

  double adx, adxt, bdx, bdxt, cdx, cdxt, ady, adyt, bdy, bdyt, cdy, cdyt;
  X::two_diff(ax, dx, adx, adxt);
  X::two_diff(bx, dx, bdx, bdxt);
  X::two_diff(cx, dx, cdx, cdxt);
  X::two_diff(ay, dy, ady, adyt);
  X::two_diff(by, dy, bdy, bdyt);
  X::two_diff(cy, dy, cdy, cdyt);

  double tmp[512], sc[64];
  // The determinant of the rounded differences, exactly: det = alift*(bdx
  // cdy - cdx bdy) + blift*(cdx ady - adx cdy) + clift*(adx bdy - bdx ady);
  // each product <= 4x4 -> 32 terms.
  double det[96];
  const auto rounded_difference_det = [&] {
    double m[4], l[4], t1[32], t2[32], t3[32], s12[64];
    int nm = two_two_diff_products(bdx, cdy, cdx, bdy, m);
    int nl = lift(adx, ady, l);
    const int n1 = multiply(nm, m, nl, l, t1, tmp, sc);
    nm = two_two_diff_products(cdx, ady, adx, cdy, m);
    nl = lift(bdx, bdy, l);
    const int n2 = multiply(nm, m, nl, l, t2, tmp, sc);
    nm = two_two_diff_products(adx, bdy, bdx, ady, m);
    nl = lift(cdx, cdy, l);
    const int n3 = multiply(nm, m, nl, l, t3, tmp, sc);
    const int n12 = X::sum(n1, t1, n2, t2, s12);
    return X::sum(n12, s12, n3, t3, det);
  };
  constexpr double kGuard = 0x1p-1000;
  const double permanent = (std::fabs(bdx * cdy) + std::fabs(cdx * bdy)) * (adx * adx + ady * ady) +
                           (std::fabs(cdx * ady) + std::fabs(adx * cdy)) * (bdx * bdx + bdy * bdy) +
                           (std::fabs(adx * bdy) + std::fabs(bdx * ady)) * (cdx * cdx + cdy * cdy);
  // The rounded-difference determinant, to within dd_err (see above).
  const double approx_b = incircle_double_double(adx, ady, bdx, bdy, cdx, cdy);
  const double dd_err = kDoubleDoubleErr * permanent + kGuard;
  if (adxt == 0.0 && bdxt == 0.0 && cdxt == 0.0 && adyt == 0.0 && bdyt == 0.0 && cdyt == 0.0) {
    // Differences exact: the rounded-difference determinant is the answer;
    // its sign is that of approx_b unless approx_b is within dd_err of 0.
    if (std::fabs(approx_b) > dd_err) return approx_b;
    const double diffs[6] = {adx, ady, bdx, bdy, cdx, cdy};
    if (double r; incircle_small_integers(diffs, r)) return r;
    if (double r; incircle_fixed_point(a, b, c, d, r)) return r;
    return det[rounded_difference_det() - 1];
  }

  // Inexact differences (e.g. nearly cocircular points far from the
  // origin): Shewchuk's adaptive stages B and C (1997, section 4.4, the
  // incircle of his Figure 21) before the full expansion below, which costs
  // ten times more. Stage B is the rounded-difference determinant, off the
  // true one by at most kB * permanent; stage C adds the first-order terms
  // in the difference tails, off by at most kC * permanent + kR * |det|.
  // Shewchuk evaluates stage B exactly; approx_b is within dd_err of it,
  // which is added to both bounds.
  // The bounds are Shewchuk's (iccerrboundB, iccerrboundC, resulterrbound)
  // for exactly this evaluation order, with u = 2^-53; they assume no
  // underflow, which after normalize() (|coordinate| < 1) can only lose
  // absolute amounts below 2^-1000 in these few hundred operations, hence
  // kGuard.
  constexpr double u = 0x1p-53;
  constexpr double kB = (4.0 + 48.0 * u) * u;
  constexpr double kC = (44.0 + 576.0 * u) * u * u;
  constexpr double kR = (3.0 + 8.0 * u) * u;
  double approx = approx_b;
  if (std::fabs(approx) > kB * permanent + dd_err) return approx;
  approx += ((adx * adx + ady * ady) * ((bdx * cdyt + cdy * bdxt) - (bdy * cdxt + cdx * bdyt)) +
             2.0 * (adx * adxt + ady * adyt) * (bdx * cdy - bdy * cdx)) +
            ((bdx * bdx + bdy * bdy) * ((cdx * adyt + ady * cdxt) - (cdy * adxt + adx * cdyt)) +
             2.0 * (bdx * bdxt + bdy * bdyt) * (cdx * ady - cdy * adx)) +
            ((cdx * cdx + cdy * cdy) * ((adx * bdyt + bdy * adxt) - (ady * bdxt + bdx * adyt)) +
             2.0 * (cdx * cdxt + cdy * cdyt) * (adx * bdy - ady * bdx));
  if (std::fabs(approx) > kC * permanent + kR * std::fabs(approx) + dd_err) return approx;
  if (double r; incircle_fixed_point(a, b, c, d, r)) return r;

  // General case, raw coordinates (4x4 determinant, Laplace along the lift
  // column):  det = |a|^2 O(b,c,d) - |b|^2 O(a,c,d) + |c|^2 O(a,b,d)
  //               - |d|^2 O(a,b,c),  O(p,q,r) = pq + qr + rp,
  // where pq = p.x q.y - p.y q.x.
  double ab[4], ac[4], ad[4], bc[4], bd[4], cd[4];
  const int nab = two_two_diff_products(ax, by, ay, bx, ab);
  const int nac = two_two_diff_products(ax, cy, ay, cx, ac);
  const int nad = two_two_diff_products(ax, dy, ay, dx, ad);
  const int nbc = two_two_diff_products(bx, cy, by, cx, bc);
  const int nbd = two_two_diff_products(bx, dy, by, dx, bd);
  const int ncd = two_two_diff_products(cx, dy, cy, dx, cd);

  // O(x,y,z) = first + second - third (third negated in place on a copy).
  auto orient3 = [](int n1, const double* e1, int n2, const double* e2, int n3, const double* e3,
                    double* out) {
    double s[8], neg[4] = {};
    const int ns = X::sum(n1, e1, n2, e2, s);
    for (int i = 0; i < n3; ++i) neg[i] = -e3[i];
    return X::sum(ns, s, n3, neg, out);
  };
  double o[12], l[4], t[4][96];
  int nt[4];
  int no = orient3(nbc, bc, ncd, cd, nbd, bd, o);  // O(b,c,d) = bc + cd - bd
  int nl = lift(ax, ay, l);
  nt[0] = multiply(no, o, nl, l, t[0], tmp, sc);
  no = orient3(nac, ac, ncd, cd, nad, ad, o);  // O(a,c,d) = ac + cd - ad
  nl = lift(bx, by, l);
  nt[1] = multiply(no, o, nl, l, t[1], tmp, sc);
  X::negate(nt[1], t[1]);
  no = orient3(nab, ab, nbd, bd, nad, ad, o);  // O(a,b,d) = ab + bd - ad
  nl = lift(cx, cy, l);
  nt[2] = multiply(no, o, nl, l, t[2], tmp, sc);
  no = orient3(nab, ab, nbc, bc, nac, ac, o);  // O(a,b,c) = ab + bc - ac
  nl = lift(dx, dy, l);
  nt[3] = multiply(no, o, nl, l, t[3], tmp, sc);
  X::negate(nt[3], t[3]);

  double s01[192], s23[192], full[384];
  const int n01 = X::sum(nt[0], t[0], nt[1], t[1], s01);
  const int n23 = X::sum(nt[2], t[2], nt[3], t[3], s23);
  const int n = X::sum(n01, s01, n23, s23, full);
  return full[n - 1];
}

}  // namespace detail

SegmentIntersection segment_intersection(const Vec2& p0, const Vec2& p1, const Vec2& q0,
                                         const Vec2& q1) {
  double v[8] = {p0.x, p0.y, p1.x, p1.y, q0.x, q0.y, q1.x, q1.y};
  int e;
  if (!max_exponent(v, 8, e)) return {{0.0, 0.0}, 0.0, 0.0};  // precondition violated
  scale_all(v, 8, -e);  // always: the result is rescaled exactly afterwards
  const double p0x = v[0], p0y = v[1], p1x = v[2], p1y = v[3];
  const double q0x = v[4], q0y = v[5], q1x = v[6], q1y = v[7];

  // o0 = O(q0,q1,p0), o1 = O(q0,q1,p1): exact, opposite signs by contract.
  double o0[16], o1[16], D[32];
  const int n0 = orient_expansion(q0x, q0y, q1x, q1y, p0x, p0y, o0);
  const int n1 = orient_expansion(q0x, q0y, q1x, q1y, p1x, p1y, o1);
  const int sd = X::sign(n0, o0);
  assert(sd != 0 && X::sign(n1, o1) == -sd && "segments must cross properly");

  // D = o0 - o1 (sign of o0); intersection coordinate = (c1 o0 - c0 o1) / D.
  double o1neg[16] = {};
  for (int i = 0; i < n1; ++i) o1neg[i] = -o1[i];
  const int nd = X::sum(n0, o0, n1, o1neg, D);

  auto coordinate = [&](double c0, double c1) {
    double a[32], b[32], N[64];
    const int na = X::scale(n0, o0, c1, a);
    const int nb = X::scale(n1, o1neg, c0, b);  // -c0 * o1
    const int nn = X::sum(na, a, nb, b, N);
    return round_quotient(nn, N, nd, D, sd);
  };
  const double x = coordinate(p0x, p1x);
  const double y = coordinate(p0y, p1y);

  SegmentIntersection r;
  r.point = {std::ldexp(x, e), std::ldexp(y, e)};
  r.t_on_p = clamp01(X::estimate(n0, o0) / X::estimate(nd, D));

  // Parameter along q from r0 = O(p0,p1,q0), r1 = O(p0,p1,q1).
  double r0[16], r1[16], Dq[32];
  const int m0 = orient_expansion(p0x, p0y, p1x, p1y, q0x, q0y, r0);
  const int m1 = orient_expansion(p0x, p0y, p1x, p1y, q1x, q1y, r1);
  assert(X::sign(m0, r0) * X::sign(m1, r1) < 0 && "segments must cross properly");
  const int mq = add_signed(m0, r0, m1, r1, /*negate_f=*/true, Dq);
  r.t_on_q = clamp01(X::estimate(m0, r0) / X::estimate(mq, Dq));
  return r;
}

}  // namespace blcore
