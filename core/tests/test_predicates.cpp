// Tests for blcore predicates and segment_intersection.
//
// The reference ("oracle") is an independent exact evaluation: every double
// is converted to an exact dyadic rational m * 2^e with m an arbitrary
// precision integer (a small bigint written below), and the determinants are
// evaluated in that exact arithmetic.  No floating point is involved in the
// oracle.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "blcore/expansion.hpp"
#include "blcore/predicates.hpp"
#include "check.hpp"

using blcore::Vec2;

namespace {

// ---------------------------------------------------------------- bigint ---
// Magnitude: little-endian base-2^32 limbs, no leading zero limbs.
using Mag = std::vector<std::uint32_t>;

void trim(Mag& a) {
  while (!a.empty() && a.back() == 0) a.pop_back();
}

int cmp_mag(const Mag& a, const Mag& b) {
  if (a.size() != b.size()) return a.size() < b.size() ? -1 : 1;
  for (size_t i = a.size(); i-- > 0;) {
    if (a[i] != b[i]) return a[i] < b[i] ? -1 : 1;
  }
  return 0;
}

Mag add_mag(const Mag& a, const Mag& b) {
  Mag r(std::max(a.size(), b.size()) + 1, 0);
  std::uint64_t carry = 0;
  for (size_t i = 0; i < r.size(); ++i) {
    std::uint64_t s = carry;
    if (i < a.size()) s += a[i];
    if (i < b.size()) s += b[i];
    r[i] = static_cast<std::uint32_t>(s);
    carry = s >> 32;
  }
  trim(r);
  return r;
}

Mag sub_mag(const Mag& a, const Mag& b) {  // REQUIRES a >= b
  Mag r(a.size(), 0);
  std::int64_t borrow = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    std::int64_t d = static_cast<std::int64_t>(a[i]) - borrow - (i < b.size() ? b[i] : 0);
    borrow = d < 0;
    if (d < 0) d += (std::int64_t{1} << 32);
    r[i] = static_cast<std::uint32_t>(d);
  }
  trim(r);
  return r;
}

Mag mul_mag(const Mag& a, const Mag& b) {
  if (a.empty() || b.empty()) return {};
  Mag r(a.size() + b.size(), 0);
  for (size_t i = 0; i < a.size(); ++i) {
    std::uint64_t carry = 0;
    for (size_t j = 0; j < b.size(); ++j) {
      std::uint64_t t = static_cast<std::uint64_t>(a[i]) * b[j] + r[i + j] + carry;
      r[i + j] = static_cast<std::uint32_t>(t);
      carry = t >> 32;
    }
    size_t k = i + b.size();
    while (carry) {
      std::uint64_t t = static_cast<std::uint64_t>(r[k]) + carry;
      r[k] = static_cast<std::uint32_t>(t);
      carry = t >> 32;
      ++k;
    }
  }
  trim(r);
  return r;
}

Mag shl_mag(const Mag& a, int bits) {
  if (a.empty() || bits == 0) return a;
  const int limbs = bits / 32, sh = bits % 32;
  Mag r(a.size() + limbs + 1, 0);
  for (size_t i = 0; i < a.size(); ++i) {
    const std::uint64_t v = static_cast<std::uint64_t>(a[i]) << sh;
    r[i + limbs] |= static_cast<std::uint32_t>(v);
    r[i + limbs + 1] |= static_cast<std::uint32_t>(v >> 32);
  }
  trim(r);
  return r;
}

// Exact dyadic rational: (-1)^neg * mag * 2^e.
struct Dy {
  bool neg = false;
  Mag mag;
  int e = 0;
};

Dy from_double(double d) {
  Dy r;
  if (d == 0.0) return r;
  int ex;
  const double f = std::frexp(std::fabs(d), &ex);        // f in [0.5, 1)
  const auto m = static_cast<std::uint64_t>(std::ldexp(f, 53));  // exact
  r.neg = d < 0;
  r.mag = {static_cast<std::uint32_t>(m), static_cast<std::uint32_t>(m >> 32)};
  trim(r.mag);
  r.e = ex - 53;
  return r;
}

int sgn(const Dy& a) { return a.mag.empty() ? 0 : (a.neg ? -1 : 1); }

Dy neg(Dy a) {
  a.neg = !a.neg;
  return a;
}

Dy add(const Dy& a, const Dy& b) {
  if (a.mag.empty()) return b;
  if (b.mag.empty()) return a;
  const int e = std::min(a.e, b.e);
  const Mag am = shl_mag(a.mag, a.e - e), bm = shl_mag(b.mag, b.e - e);
  Dy r;
  r.e = e;
  if (a.neg == b.neg) {
    r.mag = add_mag(am, bm);
    r.neg = a.neg;
  } else {
    const int c = cmp_mag(am, bm);
    if (c == 0) return Dy{};
    if (c > 0) {
      r.mag = sub_mag(am, bm);
      r.neg = a.neg;
    } else {
      r.mag = sub_mag(bm, am);
      r.neg = b.neg;
    }
  }
  return r;
}

Dy sub(const Dy& a, const Dy& b) { return add(a, neg(b)); }

Dy mul(const Dy& a, const Dy& b) {
  Dy r;
  r.mag = mul_mag(a.mag, b.mag);
  if (r.mag.empty()) return Dy{};
  r.neg = a.neg != b.neg;
  r.e = a.e + b.e;
  return r;
}

Dy D(double d) { return from_double(d); }

// ---------------------------------------------------------------- oracles ---
Dy orient_exact(const Vec2& a, const Vec2& b, const Vec2& c) {
  return sub(mul(sub(D(b.x), D(a.x)), sub(D(c.y), D(a.y))),
             mul(sub(D(b.y), D(a.y)), sub(D(c.x), D(a.x))));
}
int orient_sign(const Vec2& a, const Vec2& b, const Vec2& c) { return sgn(orient_exact(a, b, c)); }

int incircle_sign(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const Dy adx = sub(D(a.x), D(d.x)), ady = sub(D(a.y), D(d.y));
  const Dy bdx = sub(D(b.x), D(d.x)), bdy = sub(D(b.y), D(d.y));
  const Dy cdx = sub(D(c.x), D(d.x)), cdy = sub(D(c.y), D(d.y));
  const Dy al = add(mul(adx, adx), mul(ady, ady));
  const Dy bl = add(mul(bdx, bdx), mul(bdy, bdy));
  const Dy cl = add(mul(cdx, cdx), mul(cdy, cdy));
  const Dy det = add(
      add(mul(al, sub(mul(bdx, cdy), mul(cdx, bdy))), mul(bl, sub(mul(cdx, ady), mul(adx, cdy)))),
      mul(cl, sub(mul(adx, bdy), mul(bdx, ady))));
  return sgn(det);
}

int sign_of(double v) { return (v > 0) - (v < 0); }

// The naive double formulas (what the filters compute, without the bound).
double naive_orient(const Vec2& a, const Vec2& b, const Vec2& c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}
double naive_incircle(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double adx = a.x - d.x, ady = a.y - d.y, bdx = b.x - d.x, bdy = b.y - d.y;
  const double cdx = c.x - d.x, cdy = c.y - d.y;
  return (adx * adx + ady * ady) * (bdx * cdy - cdx * bdy) +
         (bdx * bdx + bdy * bdy) * (cdx * ady - adx * cdy) +
         (cdx * cdx + cdy * cdy) * (adx * bdy - bdx * ady);
}

double nudge(double v, int k) {  // move v by k ulps
  while (k > 0) {
    v = std::nextafter(v, INFINITY);
    --k;
  }
  while (k < 0) {
    v = std::nextafter(v, -INFINITY);
    ++k;
  }
  return v;
}

// Exact check that x is a nearest double to N/Dn: with hu, hd the half-gaps
// above and below x,  x - hd <= N/Dn <= x + hu.
bool is_nearest(double x, const Dy& N, const Dy& Dn) {
  const int sd = sgn(Dn);
  const double up = std::nextafter(x, INFINITY), dn = std::nextafter(x, -INFINITY);
  const Dy mid_up = add(D(x), D((up - x) * 0.5));
  const Dy mid_dn = sub(D(x), D((x - dn) * 0.5));
  const int s_up = sgn(sub(N, mul(mid_up, Dn))) * sd;  // sign(N/Dn - mid_up)
  const int s_dn = sgn(sub(N, mul(mid_dn, Dn))) * sd;
  return s_up <= 0 && s_dn >= 0;
}

// Oracle check of a segment_intersection result.
bool intersection_ok(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1,
                     const blcore::SegmentIntersection& r) {
  const Dy o0 = orient_exact(q0, q1, p0), o1 = orient_exact(q0, q1, p1);
  const Dy Dn = sub(o0, o1);
  const Dy Nx = sub(mul(D(p1.x), o0), mul(D(p0.x), o1));
  const Dy Ny = sub(mul(D(p1.y), o0), mul(D(p0.y), o1));
  return is_nearest(r.point.x, Nx, Dn) && is_nearest(r.point.y, Ny, Dn) && r.t_on_p >= 0.0 &&
         r.t_on_p <= 1.0 && r.t_on_q >= 0.0 && r.t_on_q <= 1.0;
}

bool crosses_properly(const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1) {
  return orient_sign(q0, q1, p0) * orient_sign(q0, q1, p1) < 0 &&
         orient_sign(p0, p1, q0) * orient_sign(p0, p1, q1) < 0;
}

}  // namespace

// ------------------------------------------------------------------ tests ---

TEST_CASE(oracle_self_test) {
  CHECK_EQ(sgn(sub(mul(D(3), D(4)), D(12))), 0);
  CHECK_EQ(sgn(sub(D(0x1p-1074), D(0))), 1);
  CHECK_EQ(sgn(sub(D(1e300), D(std::nextafter(1e300, 2e300)))), -1);
  // (2^53+1)^2 - 2^106 - 2^54 == 1
  const Dy a = add(D(0x1p53), D(1));
  CHECK_EQ(sgn(sub(sub(sub(mul(a, a), D(0x1p106)), D(0x1p54)), D(1))), 0);
  CHECK_EQ(orient_sign({0, 0}, {1, 0}, {0, 1}), 1);
  CHECK_EQ(incircle_sign({1, 0}, {0, 1}, {-1, 0}, {0, 0}), 1);
}

TEST_CASE(error_free_transforms) {
  // Detects FP contraction or x87 excess precision breaking TwoSum/TwoProduct.
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> mant(-1.0, 1.0);
  std::uniform_int_distribution<int> ex(-300, 300);
  int bad = 0;
  for (int i = 0; i < 2000; ++i) {
    const double a = std::ldexp(mant(rng), ex(rng)), b = std::ldexp(mant(rng), ex(rng));
    double x, y;
    blcore::expansion::two_product(a, b, x, y);
    if (sgn(sub(add(D(x), D(y)), mul(D(a), D(b)))) != 0) ++bad;
    blcore::expansion::two_sum(a, b, x, y);
    if (sgn(sub(add(D(x), D(y)), add(D(a), D(b)))) != 0) ++bad;
    blcore::expansion::two_diff(a, b, x, y);
    if (sgn(sub(add(D(x), D(y)), sub(D(a), D(b)))) != 0) ++bad;
    // Split halves must have at most 26 significant bits each.
    double hi, lo;
    blcore::expansion::split(a, hi, lo);
    auto bits = [](double v) {
      if (v == 0.0) return 0;
      int e;
      double f = std::fabs(std::frexp(v, &e));
      int n = 0;
      while (f != 0.0) {
        f = f * 2.0;
        f -= std::floor(f);
        ++n;
      }
      return n;
    };
    if (hi + lo != a || bits(hi) > 26 || bits(lo) > 26) ++bad;
  }
  CHECK_EQ(bad, 0);
  // Expansion sum/scale keep exact values and a correct top-component sign.
  double e[2], f[2], h[4], g[8];
  blcore::expansion::two_product(0.1, 0.3, e[1], e[0]);
  blcore::expansion::two_product(-0.3, 0.1, f[1], f[0]);
  const int n = blcore::expansion::sum(2, e, 2, f, h);
  CHECK_EQ(n, 1);
  CHECK_EQ(h[0], 0.0);
  blcore::expansion::two_product(0.1, 0.7, e[1], e[0]);
  const int m = blcore::expansion::scale(2, e, 1.0 / 3.0, g);
  Dy s;
  for (int i = 0; i < m; ++i) s = add(s, D(g[i]));
  CHECK_EQ(sgn(sub(s, mul(mul(D(0.1), D(0.7)), D(1.0 / 3.0)))), 0);
}

// (a) inputs on which the naive formula gets the sign wrong.
TEST_CASE(orient_naive_fails_exact_right) {
  // Kettner et al.'s classroom example: a = (0.5, 0.5) perturbed on a grid of
  // ulps, b = (12, 12), c = (24, 24).
  const Vec2 b{12, 12}, c{24, 24};
  int naive_wrong = 0, exact_wrong = 0, total = 0;
  for (int i = 0; i < 128; ++i) {
    for (int j = 0; j < 128; ++j) {
      const Vec2 a{nudge(0.5, i), nudge(0.5, j)};
      const int truth = orient_sign(a, b, c);
      ++total;
      if (sign_of(naive_orient(a, b, c)) != truth) ++naive_wrong;
      if (sign_of(blcore::orient2d(a, b, c)) != truth) ++exact_wrong;
    }
  }
  std::printf("  orient2d classroom grid: %d/%d naive signs wrong\n", naive_wrong, total);
  CHECK(naive_wrong >= 1000);
  CHECK_EQ(exact_wrong, 0);

  // Random near-collinear triples: c on the line a-b, rounded, nudged.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-100.0, 100.0), T(-0.5, 1.5);
  std::uniform_int_distribution<int> K(-3, 3);
  naive_wrong = exact_wrong = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec2 a{U(rng), U(rng)}, bb{U(rng), U(rng)};
    const double t = T(rng);
    const Vec2 cc{nudge(a.x + t * (bb.x - a.x), K(rng)), nudge(a.y + t * (bb.y - a.y), K(rng))};
    const int truth = orient_sign(a, bb, cc);
    if (sign_of(naive_orient(a, bb, cc)) != truth) ++naive_wrong;
    if (sign_of(blcore::orient2d(a, bb, cc)) != truth) ++exact_wrong;
  }
  std::printf("  orient2d random near-collinear: %d/20000 naive signs wrong\n", naive_wrong);
  CHECK(naive_wrong >= 100);
  CHECK_EQ(exact_wrong, 0);
}

TEST_CASE(incircle_naive_fails_exact_right) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ang(0.0, 6.283185307179586), cen(-50.0, 50.0),
      rad(0.5, 30.0);
  int naive_wrong = 0, exact_wrong = 0, total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const double cx = cen(rng), cy = cen(rng), r = rad(rng);
    auto on_circle = [&](double t) { return Vec2{cx + r * std::cos(t), cy + r * std::sin(t)}; };
    const Vec2 a = on_circle(ang(rng)), b = on_circle(ang(rng)), c = on_circle(ang(rng));
    const Vec2 d0 = on_circle(ang(rng));
    for (int i = -8; i <= 8; ++i) {
      for (int j = -8; j <= 8; ++j) {
        const Vec2 d{nudge(d0.x, i), nudge(d0.y, j)};
        const int truth = incircle_sign(a, b, c, d);
        ++total;
        if (sign_of(naive_incircle(a, b, c, d)) != truth) ++naive_wrong;
        if (sign_of(blcore::incircle(a, b, c, d)) != truth) ++exact_wrong;
      }
    }
  }
  std::printf("  incircle near-cocircular: %d/%d naive signs wrong\n", naive_wrong, total);
  CHECK(naive_wrong >= 200);
  CHECK_EQ(exact_wrong, 0);
}

// The j-th of the adversarial benchmark's isosceles trapezoids (nested
// constraints' ends, nearly cocircular), at UTM offsets for some j: a, b, c
// and the fourth
// corner, which lies on the circle of the other three in exact arithmetic.
std::array<Vec2, 4> nested_trapezoid(int j) {
  const double x0 = j % 2 ? 500000.0 : 0.0, y0 = j % 3 ? 5000000.0 : 0.0;
  const double d = 0.01 * (1 + j % 7), e = 1e-5 * (1 + j % 5);
  const int k = j % 1000;
  return {Vec2{x0 - 1.0 - k * d, y0 + k * e}, Vec2{x0 + 1001.0 + k * d, y0 + k * e},
          Vec2{x0 + 1001.0 + (k + 1) * d, y0 + (k + 1) * e},
          Vec2{x0 - 1.0 - (k + 1) * d, y0 + (k + 1) * e}};
}

TEST_CASE(incircle_inexact_differences_adaptive_stages_agree_with_the_oracle) {
  // Nearly cocircular points whose differences are not exact doubles, so
  // that the adaptive stages B and C (and the full expansion after them)
  // decide: isosceles trapezoids like the nested constraints, at UTM
  // offsets, and circle points nudged by a few ulps.
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int total = 0, wrong = 0, zeros = 0;
  for (int j = 0; j < 3000; ++j) {
    const auto [a, b, c, dd] = nested_trapezoid(j);
    for (const Vec2& q : {dd, Vec2{nudge(dd.x, 1), dd.y}, Vec2{dd.x, nudge(dd.y, -1)}}) {
      const int truth = incircle_sign(a, b, c, q);
      zeros += truth == 0;
      ++total;
      if (sign_of(blcore::incircle(a, b, c, q)) != truth) ++wrong;
    }
  }
  for (int trial = 0; trial < 3000; ++trial) {
    const double cx = 4e5 + 2e5 * unit(rng), cy = 5e6 + 1e6 * unit(rng), r = 0.01 + 100 * unit(rng);
    const auto on = [&](double t) { return Vec2{cx + r * std::cos(t), cy + r * std::sin(t)}; };
    const Vec2 a = on(6.28 * unit(rng)), b = on(6.28 * unit(rng)), c = on(6.28 * unit(rng));
    const Vec2 q = on(6.28 * unit(rng));
    const Vec2 qn{nudge(q.x, static_cast<int>(rng() % 9) - 4),
                  nudge(q.y, static_cast<int>(rng() % 9) - 4)};
    const int truth = incircle_sign(a, b, c, qn);
    zeros += truth == 0;
    ++total;
    if (sign_of(blcore::incircle(a, b, c, qn)) != truth) ++wrong;
  }
  std::printf("  incircle, inexact differences: %d cases, %d cocircular, %d wrong\n", total, zeros,
              wrong);
  CHECK_EQ(wrong, 0);
}

// (b) algebraic contract.
TEST_CASE(incircle_exact_differences_beyond_small_integers_agree_with_the_oracle) {
  // Points on a dyadic grid (exact differences) spanning more than the 30
  // bits incircle_small_integers takes, nearly or exactly cocircular: the
  // double-double value of the determinant decides unless it is within its
  // error bound of zero, then the exact expansion does.
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int total = 0, wrong = 0, zeros = 0;
  const double grid = std::ldexp(1.0, -20);
  const auto snap = [&](double v) { return std::round(v / grid) * grid; };
  for (int trial = 0; trial < 4000; ++trial) {
    const double cx = snap(1e3 * unit(rng)), cy = snap(1e3 * unit(rng));
    const double r = trial % 2 ? 3e3 : 5.0 + 50.0 * unit(rng);
    const auto on = [&](double t) {
      return Vec2{snap(cx + r * std::cos(t)), snap(cy + r * std::sin(t))};
    };
    const Vec2 a = on(6.28 * unit(rng)), b = on(6.28 * unit(rng)), c = on(6.28 * unit(rng));
    Vec2 q = on(6.28 * unit(rng));
    q.x += grid * static_cast<double>(static_cast<int>(rng() % 3) - 1);
    // And an exactly cocircular one: a and its mirror images in the grid
    // lines through the centre (a rectangle), shifted by one grid step.
    const Vec2 ax{2 * cx - a.x, a.y}, axy{2 * cx - a.x, 2 * cy - a.y}, ay{a.x, 2 * cy - a.y};
    const Vec2 nudged{ay.x, ay.y + grid * static_cast<double>(trial % 3 - 1)};
    for (const auto& quad :
         {std::array<Vec2, 4>{a, b, c, q}, std::array<Vec2, 4>{a, ax, axy, nudged}}) {
      const int truth = incircle_sign(quad[0], quad[1], quad[2], quad[3]);
      zeros += truth == 0;
      ++total;
      if (sign_of(blcore::incircle(quad[0], quad[1], quad[2], quad[3])) != truth) ++wrong;
    }
  }
  std::printf("  incircle, exact differences on a 2^-20 grid: %d cases, %d cocircular, %d wrong\n",
              total, zeros, wrong);
  CHECK(zeros > 100);
  CHECK_EQ(wrong, 0);
}

TEST_CASE(orient_and_incircle_symmetries) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0), T(-1.0, 2.0);
  std::uniform_int_distribution<int> K(-2, 2);
  int bad_orient = 0, bad_incircle = 0, zeros = 0;
  for (int i = 0; i < 5000; ++i) {
    const Vec2 a{U(rng), U(rng)}, b{U(rng), U(rng)};
    const double t = T(rng);
    const Vec2 c{nudge(a.x + t * (b.x - a.x), K(rng)), nudge(a.y + t * (b.y - a.y), K(rng))};
    const int s = sign_of(blcore::orient2d(a, b, c));
    zeros += s == 0;
    if (s != sign_of(blcore::orient2d(b, c, a)) || s != sign_of(blcore::orient2d(c, a, b)) ||
        s != -sign_of(blcore::orient2d(c, b, a)) || s != -sign_of(blcore::orient2d(b, a, c)) ||
        s != -sign_of(blcore::orient2d(a, c, b)) || s != orient_sign(a, b, c))
      ++bad_orient;
  }
  CHECK_EQ(bad_orient, 0);
  (void)zeros;
  // Exactly collinear dyadic triples in all 6 orders.
  for (int i = 0; i < 200; ++i) {
    const Vec2 a{std::ldexp(double(i * 37 % 101), -3), std::ldexp(double(i * 53 % 97), -5)};
    const Vec2 d{std::ldexp(double(i % 13 + 1), -7), std::ldexp(double(i % 7) - 3, -6)};
    const Vec2 b{a.x + 3 * d.x, a.y + 3 * d.y}, c{a.x - 5 * d.x, a.y - 5 * d.y};
    CHECK(blcore::orient2d(a, b, c) == 0.0 && blcore::orient2d(b, c, a) == 0.0 &&
          blcore::orient2d(c, b, a) == 0.0 && blcore::orient2d(b, a, c) == 0.0);
  }
  for (int i = 0; i < 3000; ++i) {
    // Near-cocircular quadruples on the unit circle.
    Vec2 p[4];
    for (auto& q : p) {
      const double t = U(rng) * 3.141592653589793;
      q = {nudge(std::cos(t), K(rng)), nudge(std::sin(t), K(rng))};
    }
    const int s = sign_of(blcore::incircle(p[0], p[1], p[2], p[3]));
    // incircle is the 4x4 determinant |x y x^2+y^2 1|: alternating in all
    // four arguments.
    if (s != -sign_of(blcore::incircle(p[1], p[0], p[2], p[3])) ||
        s != sign_of(blcore::incircle(p[1], p[2], p[0], p[3])) ||
        s != -sign_of(blcore::incircle(p[0], p[1], p[3], p[2])) ||
        s != -sign_of(blcore::incircle(p[3], p[1], p[2], p[0])) ||
        s != sign_of(blcore::incircle(p[3], p[2], p[1], p[0])) ||
        s != incircle_sign(p[0], p[1], p[2], p[3]))
      ++bad_incircle;
  }
  CHECK_EQ(bad_incircle, 0);
}

// (c) cocircular lattices are exactly 0; one-ulp nudges get the right sign.
TEST_CASE(incircle_cocircular_lattice) {
  std::vector<Vec2> pts;  // all integer points on x^2 + y^2 = 65^2
  for (int x = -65; x <= 65; ++x)
    for (int y = -65; y <= 65; ++y)
      if (x * x + y * y == 65 * 65) pts.push_back({double(x), double(y)});
  REQUIRE(pts.size() == 36);

  struct Xf {
    double ox, oy;
    int k;
  };
  const Xf transforms[] = {{0, 0, 0},    {0.5, -0.25, -3}, {5e5, 5e6, 0},       {5e5, 5e6, -20},
                           {0, 0, -400}, {0, 0, 400},      {0.125, 0.375, -10}, {123456.5, 0, 10}};
  int nonzero = 0, checked = 0, bad_nudge = 0, bad_radial = 0;
  for (const Xf& xf : transforms) {
    std::vector<Vec2> q;
    for (const Vec2& p : pts) {
      // (p + offset) * 2^k: exact for these offsets.
      q.push_back({std::ldexp(p.x + xf.ox, xf.k), std::ldexp(p.y + xf.oy, xf.k)});
    }
    const int n = int(q.size());
    for (int i = 0; i < n; i += 1)
      for (int j = i + 1; j < n; j += 2)
        for (int k = j + 1; k < n; k += 3)
          for (int l = 0; l < n; l += 5) {
            if (l == i || l == j || l == k) continue;
            ++checked;
            if (blcore::incircle(q[i], q[j], q[k], q[l]) != 0.0) ++nonzero;
          }
    // Nudges: move one point off the circle by one ulp; compare with oracle
    // and with geometry (radially inward => inside).
    std::mt19937_64 rng(5);
    std::uniform_int_distribution<int> P(0, n - 1);
    for (int t = 0; t < 150; ++t) {
      const int i = P(rng), j = P(rng), k = P(rng), l = P(rng);
      if (i == j || i == k || j == k || l == i || l == j || l == k) continue;
      for (int dir = -1; dir <= 1; dir += 2) {
        // A zero coordinate is moved to +-2^-150 * scale instead of one ulp
        // (a subnormal next to 65 is outside the documented exact domain).
        auto step = [&](double v) {
          return v != 0.0 ? nudge(v, dir) : std::ldexp(double(dir), xf.k - 150);
        };
        const Vec2 d{step(q[l].x), q[l].y};
        if (sign_of(blcore::incircle(q[i], q[j], q[k], d)) != incircle_sign(q[i], q[j], q[k], d))
          ++bad_nudge;
        const Vec2 e{q[l].x, step(q[l].y)};
        if (sign_of(blcore::incircle(q[i], q[j], q[k], e)) != incircle_sign(q[i], q[j], q[k], e))
          ++bad_nudge;
      }
    }
    // Radial nudge of the point (65, 0) + offset (transformed).
    const Vec2 east{std::ldexp(65 + xf.ox, xf.k), std::ldexp(0 + xf.oy, xf.k)};
    const Vec2 a{std::ldexp(0 + xf.ox, xf.k), std::ldexp(65 + xf.oy, xf.k)};
    const Vec2 b{std::ldexp(-65 + xf.ox, xf.k), std::ldexp(0 + xf.oy, xf.k)};
    const Vec2 c{std::ldexp(0 + xf.ox, xf.k), std::ldexp(-65 + xf.oy, xf.k)};  // a,b,c CCW
    const Vec2 inside{std::nextafter(east.x, -INFINITY), east.y};
    const Vec2 outside{std::nextafter(east.x, INFINITY), east.y};
    if (!(blcore::incircle(a, b, c, inside) > 0)) ++bad_radial;
    if (!(blcore::incircle(a, b, c, outside) < 0)) ++bad_radial;
    if (!(blcore::incircle(a, b, c, east) == 0)) ++bad_radial;
    if (!(blcore::incircle(c, b, a, inside) < 0)) ++bad_radial;  // CW flips
  }
  CHECK(checked > 10000);
  CHECK_EQ(nonzero, 0);
  CHECK_EQ(bad_nudge, 0);
  CHECK_EQ(bad_radial, 0);
}

// (d) UTM-magnitude inputs with 0.1 mm spacing.
TEST_CASE(utm_magnitudes) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> E(400000.0, 600000.0), N(5000000.0, 5100000.0),
      U(-1.0, 1.0);
  std::uniform_int_distribution<int> I(-50, 50);
  int bad = 0, naive_wrong = 0, zeros = 0;
  for (int t = 0; t < 12000; ++t) {
    // Points on a 0.1 mm lattice (as doubles) along a random direction.
    const Vec2 o{E(rng), N(rng)};
    const double dx = U(rng), dy = U(rng);
    auto at = [&](int k, int off) {
      return Vec2{o.x + k * 1e-4 * dx, o.y + k * 1e-4 * dy + off * 1e-4};
    };
    const Vec2 a = at(I(rng), 0), b = at(I(rng), 0);
    Vec2 c = at(I(rng), I(rng) % 2);
    if (t % 2) c = {nudge(c.x, I(rng) % 4), nudge(c.y, I(rng) % 4)};  // ulp-level offsets
    Vec2 a2 = a, b2 = b;
    if (t % 3 != 2) {
      // Long (up to ~200 km) near-collinear triples: c on line ab up to rounding.
      a2 = {E(rng), N(rng)};
      b2 = {E(rng), N(rng)};
      const double s = 0.5 * (U(rng) + 1.0);
      c = {nudge(a2.x + s * (b2.x - a2.x), I(rng) % 2), a2.y + s * (b2.y - a2.y)};
    }
    const int truth = orient_sign(a2, b2, c);
    zeros += truth == 0;
    if (sign_of(blcore::orient2d(a2, b2, c)) != truth) ++bad;
    if (sign_of(naive_orient(a2, b2, c)) != truth) ++naive_wrong;
  }
  std::printf("  UTM orient: %d/12000 naive signs wrong, %d exactly collinear\n", naive_wrong,
              zeros);
  CHECK_EQ(bad, 0);
  CHECK(naive_wrong > 0);

  // Near-cocircular UTM points: 0.5 m circle, d within a few 0.1 mm of it.
  int bad_ic = 0, ic_naive_wrong = 0;
  std::uniform_real_distribution<double> ang(0.0, 6.283185307179586), R(0.05, 0.5);
  for (int t = 0; t < 12000; ++t) {
    const Vec2 o{E(rng), N(rng)};
    const double r = (t % 3 == 0) ? 2e5 * R(rng) : R(rng);  // also 10..100 km circles
    auto on = [&](double th, double dr) {
      return Vec2{o.x + (r + dr) * std::cos(th), o.y + (r + dr) * std::sin(th)};
    };
    const Vec2 a = on(ang(rng), 0), b = on(ang(rng), 0), c = on(ang(rng), 0);
    Vec2 d = on(ang(rng), (t % 7 - 3) * 1e-5);  // within 30 um of the circle
    if (t % 2) {  // on the circle up to rounding, then moved by a few ulps
      d = on(ang(rng), 0);
      d = {nudge(d.x, I(rng) % 8), nudge(d.y, I(rng) % 8)};
    }
    const int truth = incircle_sign(a, b, c, d);
    if (sign_of(blcore::incircle(a, b, c, d)) != truth) ++bad_ic;
    if (sign_of(naive_incircle(a, b, c, d)) != truth) ++ic_naive_wrong;
  }
  std::printf("  UTM incircle: %d/12000 naive signs wrong\n", ic_naive_wrong);
  CHECK_EQ(bad_ic, 0);
  CHECK(ic_naive_wrong > 0);

  // A 0.1 mm grid square at UTM magnitude is exactly cocircular only if the
  // coordinates are exact; use a dyadic grid (2^-13 m ~ 0.12 mm).
  const double g = 0x1p-13;
  const Vec2 s0{512345.0, 5123456.0};
  const Vec2 s1{s0.x + g, s0.y}, s2{s0.x + g, s0.y + g}, s3{s0.x, s0.y + g};
  CHECK_EQ(blcore::incircle(s0, s1, s2, s3), 0.0);
  CHECK_EQ(blcore::orient2d(s0, s2, Vec2{s0.x + 2 * g, s0.y + 2 * g}), 0.0);
  CHECK(blcore::orient2d(s0, s1, s2) > 0);
}

// Wide magnitude ranges: overflow / underflow in the filter, inexact
// differences (general exact paths).
TEST_CASE(extreme_and_mixed_magnitudes) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_int_distribution<int> K(-2, 2), S(-480, 480), W(-40, 40);
  int bad_o = 0, bad_i = 0;
  for (int t = 0; t < 6000; ++t) {
    // Uniform scale 2^s (covers ~1e-145 .. 1e145), near-degenerate.
    const int s = S(rng);
    const Vec2 a{std::ldexp(U(rng), s), std::ldexp(U(rng), s)};
    const Vec2 b{std::ldexp(U(rng), s), std::ldexp(U(rng), s)};
    const double tt = U(rng);
    const Vec2 c{nudge(a.x + tt * (b.x - a.x), K(rng)), nudge(a.y + tt * (b.y - a.y), K(rng))};
    if (sign_of(blcore::orient2d(a, b, c)) != orient_sign(a, b, c)) ++bad_o;
    if (t % 3 == 0) {
      // incircle domain: magnitudes 1e-60 .. 1e60 uniformly, cocircular-ish.
      const int s4 = s / 8;
      Vec2 p[4];
      for (auto& q : p) {
        const double th = U(rng) * 3.14159;
        q = {std::ldexp(nudge(std::cos(th), K(rng)), s4),
             std::ldexp(nudge(std::sin(th), K(rng)), s4)};
      }
      if (sign_of(blcore::incircle(p[0], p[1], p[2], p[3])) !=
          incircle_sign(p[0], p[1], p[2], p[3]))
        ++bad_i;
    }
    // Mixed magnitudes within one call (inexact differences): each coordinate
    // gets its own exponent in [-40, 40].
    const Vec2 m1{std::ldexp(U(rng), W(rng)), std::ldexp(U(rng), W(rng))};
    const Vec2 m2{std::ldexp(U(rng), W(rng)), std::ldexp(U(rng), W(rng))};
    const Vec2 m3{nudge(m1.x + tt * (m2.x - m1.x), K(rng)),
                  nudge(m1.y + tt * (m2.y - m1.y), K(rng))};
    if (sign_of(blcore::orient2d(m1, m2, m3)) != orient_sign(m1, m2, m3)) ++bad_o;
    if (t % 3 == 1) {
      const Vec2 m4{std::ldexp(U(rng), W(rng)), std::ldexp(U(rng), W(rng))};
      if (sign_of(blcore::incircle(m1, m2, m3, m4)) != incircle_sign(m1, m2, m3, m4)) ++bad_i;
      // A cocircular quadruple with inexact differences: lattice circle at
      // an offset whose differences are not representable... use 4 points of
      // the 5-circle around a center with a long mantissa.
      const double cx = 1.0 + 0x1p-52, cy = 3.0;
      const Vec2 c1{cx + 3 * 0x1p-30, cy + 4 * 0x1p-30}, c2{cx - 4 * 0x1p-30, cy + 3 * 0x1p-30};
      const Vec2 c3{cx - 5 * 0x1p-30, cy}, c4{cx, cy - 5 * 0x1p-30};
      if (blcore::incircle(c1, c2, c3, c4) != 0.0) ++bad_i;
    }
  }
  // Very large / very small uniform magnitudes where the filter overflows or
  // underflows and must decline.
  const double big[] = {1e150, 1e100, 1e76, 1e-76, 1e-100, 1e-140};
  for (double m : big) {
    const Vec2 a{0.5 * m, 0.5 * m}, b{12 * m, 12 * m};
    for (int i = 0; i < 40; ++i) {
      const Vec2 c{nudge(24 * m, i - 20), nudge(24 * m, 20 - i)};
      if (sign_of(blcore::orient2d(a, b, c)) != orient_sign(a, b, c)) ++bad_o;
    }
    if (m <= 1e76 && m >= 1e-76) {
      const Vec2 p{m, 0}, q{0, m}, r{-m, 0}, s{0, -m};
      if (blcore::incircle(p, q, r, s) != 0.0) ++bad_i;
      if (!(blcore::incircle(p, q, r, Vec2{0, std::nextafter(-m, 0.0)}) > 0)) ++bad_i;
      if (!(blcore::incircle(p, q, r, Vec2{0, std::nextafter(-m, -INFINITY)}) < 0)) ++bad_i;
    }
  }
  CHECK_EQ(bad_o, 0);
  CHECK_EQ(bad_i, 0);
  CHECK_EQ(blcore::orient2d({0, 0}, {0, 0}, {0, 0}), 0.0);
  CHECK_EQ(blcore::incircle({0, 0}, {0, 0}, {0, 0}, {0, 0}), 0.0);
  CHECK(blcore::orient2d({0, 0}, {0x1p-1074, 0}, {0, 0x1p-1074}) > 0);  // subnormal
  CHECK(blcore::orient2d({1e300, 1e300}, {-1e300, 1e300}, {0, -1e300}) > 0);
}

// (e) segment intersection.
TEST_CASE(segment_intersection_exact_points) {
  using blcore::segment_intersection;
  auto r = segment_intersection({0, 0}, {4, 4}, {0, 4}, {4, 0});
  CHECK_EQ(r.point.x, 2.0);
  CHECK_EQ(r.point.y, 2.0);
  CHECK_EQ(r.t_on_p, 0.5);
  CHECK_EQ(r.t_on_q, 0.5);

  // Random representable intersection points X with small integer
  // directions: p0 = X - s d1, p1 = X + t d1 (all exactly representable).
  std::mt19937_64 rng(19);
  std::uniform_int_distribution<int> small(-9, 9), big(-1000000, 1000000), sc(1, 8);
  int bad = 0, checked = 0;
  for (int t = 0; t < 3000; ++t) {
    const int k = (t % 3 == 0) ? -14 : (t % 3 == 1 ? 0 : -3);  // grid 2^k
    Vec2 X;
    if (t % 2 == 0)
      X = {512345.0 + std::ldexp(big(rng), k) * 1e-3, 5123456.0 + std::ldexp(big(rng), k) * 1e-3};
    else
      X = {std::ldexp(big(rng), k), std::ldexp(big(rng), k)};
    // Keep X on the 2^k grid (the 1e-3 factor above may not be): round.
    X = {std::ldexp(std::nearbyint(std::ldexp(X.x, -k)), k),
         std::ldexp(std::nearbyint(std::ldexp(X.y, -k)), k)};
    const double g = std::ldexp(1.0, k);
    const Vec2 d1{small(rng) * g, small(rng) * g}, d2{small(rng) * g, small(rng) * g};
    if (d1.x * d2.y - d1.y * d2.x == 0) continue;  // parallel / degenerate
    const double s1 = sc(rng), t1 = sc(rng), s2 = sc(rng), t2 = sc(rng);
    const Vec2 p0{X.x - s1 * d1.x, X.y - s1 * d1.y}, p1{X.x + t1 * d1.x, X.y + t1 * d1.y};
    const Vec2 q0{X.x - s2 * d2.x, X.y - s2 * d2.y}, q1{X.x + t2 * d2.x, X.y + t2 * d2.y};
    if (!crosses_properly(p0, p1, q0, q1)) continue;
    ++checked;
    const auto res = segment_intersection(p0, p1, q0, q1);
    if (res.point.x != X.x || res.point.y != X.y) ++bad;
    if (std::fabs(res.t_on_p - s1 / (s1 + t1)) > 1e-12 ||
        std::fabs(res.t_on_q - s2 / (s2 + t2)) > 1e-12)
      ++bad;
  }
  CHECK(checked > 2000);
  CHECK_EQ(bad, 0);
}

TEST_CASE(segment_intersection_correctly_rounded) {
  using blcore::segment_intersection;
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int checked = 0, bad = 0, not_naive = 0;
  auto run = [&](const Vec2& p0, const Vec2& p1, const Vec2& q0, const Vec2& q1) {
    if (!crosses_properly(p0, p1, q0, q1)) return;
    ++checked;
    const auto r = segment_intersection(p0, p1, q0, q1);
    if (!intersection_ok(p0, p1, q0, q1, r)) ++bad;
    // How often would the plain double formula be off?
    const double o0 = blcore::orient2d(q0, q1, p0), o1 = blcore::orient2d(q0, q1, p1);
    const double t = o0 / (o0 - o1);
    if (p0.x + t * (p1.x - p0.x) != r.point.x) ++not_naive;
  };
  for (int i = 0; i < 1500; ++i) {
    // Unit-box segments.
    run({U(rng), U(rng)}, {U(rng), U(rng)}, {U(rng), U(rng)}, {U(rng), U(rng)});
    // UTM coordinates, sub-millimetre segments (lengths ~ 1 mm).
    const Vec2 o{500000.0 + 1e5 * U(rng), 5000000.0 + 1e5 * U(rng)};
    auto pt = [&] { return Vec2{o.x + 1e-3 * U(rng), o.y + 1e-3 * U(rng)}; };
    run(pt(), pt(), pt(), pt());
    // UTM, long segments crossing at a shallow angle.
    const Vec2 a0{o.x - 500 * (1 + U(rng)), o.y - 300 * (1 + U(rng))};
    const Vec2 a1{o.x + 500 * (1 + U(rng)), o.y + 300 * (1 + U(rng))};
    const Vec2 b0{nudge(a0.x, 1000), nudge(a0.y, -1000)}, b1{nudge(a1.x, -1000), nudge(a1.y, 1000)};
    run(a0, a1, b0, b1);
    // Tiny and huge uniform magnitudes (1e-144 .. 1e144).
    const int s = (i % 2 ? 1 : -1) * 478;
    run({std::ldexp(U(rng), s), std::ldexp(U(rng), s)},
        {std::ldexp(U(rng), s), std::ldexp(U(rng), s)},
        {std::ldexp(U(rng), s), std::ldexp(U(rng), s)},
        {std::ldexp(U(rng), s), std::ldexp(U(rng), s)});
    // Crossing near the origin with large endpoints (tiny results).
    const double L = 1e6;
    const double e1 = U(rng) * 1e-9, e2 = U(rng) * 1e-9;
    run({-L, -L + e1}, {L, L + e2}, {-L, L + e2}, {L, -L + e1});
  }
  std::printf("  segment_intersection: %d checked, naive x differs in %d\n", checked, not_naive);
  CHECK(checked > 3000);
  CHECK_EQ(bad, 0);
  CHECK(not_naive > 0);
}

// Found by the Python property tests: the exact crossing x lies exactly
// halfway between two doubles; the result must be the even one (as Python's
// correctly rounded float(Fraction) gives), not merely either neighbour.
TEST_CASE(intersection_ties_round_to_even) {
  const blcore::Vec2 a{500001.0016, 5000000.0005}, b{500001.0, 5000000.0007};
  const blcore::Vec2 c{500001.0, 5000000.0005}, d{500001.0016, 5000000.0007};
  const auto x = blcore::segment_intersection(a, b, c, d);
  CHECK_EQ(x.point.x, 500001.00080000004);
  CHECK_EQ(x.point.y, 5000000.0006);
}

// The integer fast path of the exact incircle (differences on a common
// power-of-two grid spanning <= 30 bits) against the oracle: random small
// integer and dyadic points, many of them cocircular, at several offsets
// and scales, and values just past the 30-bit limit (which must fall back).
TEST_CASE(incircle_integer_path_matches_oracle) {
  std::mt19937_64 rng(11);
  long disagreements = 0, zeros = 0, cases = 0;
  for (const double scale : {1.0, 0.25, 1024.0, 0x1p-20}) {
    for (const double offset : {0.0, 1000.0, 5e6}) {
      for (const std::int64_t range :
           {std::int64_t{4}, std::int64_t{1} << 29, std::int64_t{3} << 29}) {
        std::uniform_int_distribution<std::int64_t> pick(-range, range);
        for (int i = 0; i < 400; ++i) {
          Vec2 p[4];
          for (auto& q : p) {
            q = {offset + scale * static_cast<double>(pick(rng)),
                 offset + scale * static_cast<double>(pick(rng))};
          }
          const int got = sign_of(blcore::incircle(p[0], p[1], p[2], p[3]));
          const int truth = incircle_sign(p[0], p[1], p[2], p[3]);
          ++cases;
          zeros += truth == 0;
          disagreements += got != truth;
        }
      }
    }
  }
  CHECK_EQ(disagreements, 0L);
  CHECK_MSG(zeros > 100, "only " << zeros << " cocircular cases of " << cases);
}

// The fixed-point path called directly (the adaptive stages in front of it
// decide most cases): spans from a few bits to the 124-bit limit, signs,
// zeros, subnormals, exactly cocircular sets; and past the limit it declines.
TEST_CASE(incircle_fixed_point_matches_oracle) {
  std::mt19937_64 rng(53);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  long cases = 0, wrong = 0, zeros = 0, declined = 0;
  const auto check = [&](const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    double s = 7.0;
    if (!blcore::detail::incircle_fixed_point(a, b, c, d, s)) {
      ++declined;
      CHECK_EQ(s, 7.0);  // left as it was
      return;
    }
    const int truth = incircle_sign(a, b, c, d);
    ++cases;
    zeros += truth == 0;
    wrong += static_cast<int>(s) != truth;
    CHECK(s == -1.0 || s == 0.0 || s == 1.0);
  };
  // The nested constraints' trapezoids (spans ~65-80 bits), at offsets, nudged.
  for (int j = 0; j < 2000; ++j) {
    const auto [a, b, c, q] = nested_trapezoid(j);
    check(a, b, c, q);
    check(a, b, c, Vec2{nudge(q.x, static_cast<int>(rng() % 5) - 2), nudge(q.y, 1)});
  }
  // Exactly cocircular rectangles on a dyadic grid, centre far off, and
  // one corner nudged by one grid step.
  for (int t = 0; t < 2000; ++t) {
    const double grid = std::ldexp(1.0, -static_cast<int>(rng() % 60));
    const double cx = std::round(3e5 * unit(rng) / grid) * grid,
                 cy = std::round(4e6 * unit(rng) / grid) * grid;
    const double hx = std::round((1 + 1e3 * unit(rng)) / grid) * grid,
                 hy = std::round((1 + 1e3 * unit(rng)) / grid) * grid;
    const Vec2 a{cx - hx, cy - hy}, b{cx + hx, cy - hy}, c{cx + hx, cy + hy};
    check(a, b, c, Vec2{cx - hx, cy + hy + grid * static_cast<double>(t % 3 - 1)});
  }
  // The extremes of the span: mantissas of 53 ones at the top, single bits
  // at the bottom, any signs; the top exponent picked so the span is 124 or
  // 125 bits (declined).
  for (int t = 0; t < 4000; ++t) {
    const int top = t % 2 ? 124 - 53 : 125 - 53;
    Vec2 p[4];
    double* coords = &p[0].x;
    for (int i = 0; i < 8; ++i) {
      const int kind = static_cast<int>(rng() % 4);
      double v = kind == 0 ? 0.0 : kind == 1 ? 1.0 : std::ldexp(0x1.fffffffffffffp52, top);
      if (kind == 3) v = std::ldexp(static_cast<double>(rng() >> 11), top);
      coords[i] = rng() % 2 ? -v : v;
    }
    coords[static_cast<int>(rng() % 8)] = 1.0;                                 // the low bit
    coords[static_cast<int>(rng() % 8)] = std::ldexp(0x1.fffffffffffffp52, top);  // the top
    if (coords[0] == coords[2] && coords[1] == coords[3]) continue;
    check(p[0], p[1], p[2], p[3]);
  }
  // Subnormal and tiny coordinates: a narrow span at any magnitude.
  for (int t = 0; t < 1000; ++t) {
    Vec2 p[4];
    for (auto& q : p) {
      q = {std::ldexp(static_cast<double>(rng() % 4096) - 2048, -1074),
           std::ldexp(static_cast<double>(rng() % 4096) - 2048, -1074)};
    }
    check(p[0], p[1], p[2], p[3]);
  }
  // A span far beyond the limit is declined.
  double s = 7.0;
  CHECK(!blcore::detail::incircle_fixed_point({1e-30, 0}, {1e3, 0}, {0, 1e3}, {5, 5}, s));
  // So is a non-finite coordinate, also next to huge finite ones (read as a
  // number, an infinity would be 2^1024, within the span of 2^1000).
  const double big = 0x1p1000;
  CHECK(!blcore::detail::incircle_fixed_point({INFINITY, big}, {big, 0}, {0, big}, {big, big}, s));
  CHECK_EQ(s, 7.0);
  std::printf("  incircle fixed point: %ld decided (%ld cocircular), %ld declined, %ld wrong\n",
              cases, zeros, declined, wrong);
  CHECK_EQ(wrong, 0L);
  CHECK(zeros > 500);
  CHECK(declined > 1000);
  CHECK(cases > 9000);
}

TEST_CASE(dot_sign_matches_oracle_near_perpendicular) {
  // (q - p) . (b - a) for q - p nearly perpendicular to b - a, at UTM
  // offsets, nudged by ulps: the filter fails and the expansion decides.
  std::mt19937_64 rng(61);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int cases = 0, wrong = 0, zeros = 0, naive_wrong = 0;
  for (int t = 0; t < 6000; ++t) {
    const double x0 = t % 2 ? 5e5 : 0.0, y0 = t % 3 ? 5e6 : 0.0;
    const double ang = 6.28 * unit(rng), len = 1e-3 + 10 * unit(rng);
    const Vec2 a{x0 + unit(rng), y0 + unit(rng)};
    const Vec2 b{a.x + len * std::cos(ang), a.y + len * std::sin(ang)};
    const Vec2 p{x0 + unit(rng), y0 + unit(rng)};
    // q = p + s * perp(b - a), then nudged; exactly perpendicular when the
    // direction is axis-aligned.
    const double s = 0.1 + unit(rng);
    Vec2 q{p.x - s * (b.y - a.y), p.y + s * (b.x - a.x)};
    if (t % 5 == 0) q = {p.x, p.y + s};  // with b - a horizontal below
    const Vec2 bb = t % 5 == 0 ? Vec2{a.x + len, a.y} : b;
    q.x = nudge(q.x, static_cast<int>(rng() % 5) - 2);
    const Dy dot = add(mul(sub(D(q.x), D(p.x)), sub(D(bb.x), D(a.x))),
                       mul(sub(D(q.y), D(p.y)), sub(D(bb.y), D(a.y))));
    const int truth = sgn(dot);
    const int got = blcore::detail::dot_sign(p, q, a, bb);
    const double naive = (q.x - p.x) * (bb.x - a.x) + (q.y - p.y) * (bb.y - a.y);
    ++cases;
    zeros += truth == 0;
    wrong += got != truth;
    naive_wrong += sign_of(naive) != truth;
  }
  std::printf("  dot_sign: %d cases, %d zero, %d naive signs wrong, %d wrong\n", cases, zeros,
              naive_wrong, wrong);
  CHECK(naive_wrong > 100);
  CHECK(zeros > 100);
  CHECK_EQ(wrong, 0);
}
