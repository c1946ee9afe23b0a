// Exact orientation and in-circle tests with Chew's infinite vertices; see
// chew/sites.hpp for the limit that defines them.
#include "chew/sites.hpp"

#include <algorithm>
#include <utility>
#include <vector>

#include "blcore/expansion.hpp"

namespace blcore::detail::chew {

namespace {

int sign(double v) { return (v > 0) - (v < 0); }
int compare(double a, double b) { return (a > b) - (a < b); }

// Exact polynomials in W with expansion coefficients, for the in-circle
// tests whose limit needs more than the leading term of one factor. The
// components live in a per-thread bump arena reset by every test, so the
// many small temporaries cost no allocation.
namespace ex = blcore::expansion;

class Arena {
 public:
  double* take(size_t n) {
    if (used_ + n > blocks_[current_].size()) {
      if (++current_ == blocks_.size()) blocks_.emplace_back(std::max<size_t>(n, 1 << 14));
      if (blocks_[current_].size() < n) blocks_[current_].resize(n);
      used_ = 0;
    }
    double* p = blocks_[current_].data() + used_;
    used_ += n;
    return p;
  }
  void reset() {
    current_ = 0;
    used_ = 0;
  }

 private:
  std::vector<std::vector<double>> blocks_{std::vector<double>(1 << 14)};
  size_t current_ = 0, used_ = 0;
};

thread_local Arena arena;

struct Exact {  // a nonoverlapping expansion; n == 0 is zero
  const double* p = nullptr;
  int n = 0;
};

Exact constant(double v) {
  if (v == 0) return {};
  double* h = arena.take(1);
  h[0] = v;
  return {h, 1};
}

Exact exact_add(Exact a, Exact b) {
  if (a.n == 0) return b;
  if (b.n == 0) return a;
  double* h = arena.take(static_cast<size_t>(a.n + b.n));
  int n = ex::sum(a.n, a.p, b.n, b.p, h);
  if (n == 1 && h[0] == 0.0) n = 0;
  return {h, n};
}

Exact exact_neg(Exact a) {
  double* h = arena.take(static_cast<size_t>(a.n));
  for (int i = 0; i < a.n; ++i) h[i] = -a.p[i];
  return {h, a.n};
}

Exact exact_mul(Exact a, Exact b) {
  Exact acc;
  if (a.n == 0 || b.n == 0) return acc;
  for (int k = 0; k < b.n; ++k) {
    double* t = arena.take(2 * static_cast<size_t>(a.n));
    acc = exact_add(acc, {t, ex::scale(a.n, a.p, b.p[k], t)});
  }
  return acc;
}

constexpr int kTerms = 11;  // degree <= 10: dx (1) + dy (3) + lift (6)

struct Poly {  // coefficient k multiplies W^k
  Exact c[kTerms];
};

Poly poly_add(const Poly& a, const Poly& b, bool subtract = false) {
  Poly r;
  for (int k = 0; k < kTerms; ++k)
    r.c[k] = exact_add(a.c[k], subtract ? exact_neg(b.c[k]) : b.c[k]);
  return r;
}

Poly poly_mul(const Poly& a, const Poly& b) {
  Poly r;
  for (int i = 0; i < kTerms; ++i) {
    if (a.c[i].n == 0) continue;
    for (int j = 0; i + j < kTerms; ++j) {
      if (b.c[j].n != 0) r.c[i + j] = exact_add(r.c[i + j], exact_mul(a.c[i], b.c[j]));
    }
  }
  return r;
}

int poly_sign(const Poly& p) {  // sign for W -> inf: the top nonzero term
  for (int k = kTerms; k-- > 0;) {
    if (p.c[k].n != 0) {
      if (const int s = ex::sign(p.c[k].n, p.c[k].p); s != 0) return s;
    }
  }
  return 0;
}

// A floating-point evaluation of the same polynomial with a running
// magnitude (the sum of the absolute values of everything that went into
// each coefficient): a static filter in the manner of Shewchuk's. A
// coefficient whose magnitude is exactly 0 is exactly 0; one larger than
// kFilterErr times its magnitude has the computed sign. The bound is loose
// on purpose (the evaluation has fewer than 16 rounding levels).
constexpr double kFilterErr = 0x1p-44;

struct FPoly {
  double v[kTerms] = {};
  double m[kTerms] = {};
  bool finite[kTerms] = {};  // a finite coordinate went in (else v is an exact integer)
};

FPoly fpoly_add(const FPoly& a, const FPoly& b, bool subtract = false) {
  FPoly r;
  for (int k = 0; k < kTerms; ++k) {
    r.v[k] = subtract ? a.v[k] - b.v[k] : a.v[k] + b.v[k];
    r.m[k] = a.m[k] + b.m[k];
    r.finite[k] = a.finite[k] || b.finite[k];
  }
  return r;
}

FPoly fpoly_mul(const FPoly& a, const FPoly& b) {
  FPoly r;
  for (int i = 0; i < kTerms; ++i) {
    if (a.m[i] == 0) continue;
    for (int j = 0; i + j < kTerms; ++j) {
      if (b.m[j] == 0) continue;
      r.v[i + j] += a.v[i] * b.v[j];
      r.m[i + j] += a.m[i] * b.m[j];
      r.finite[i + j] = r.finite[i + j] || a.finite[i] || b.finite[j];
    }
  }
  return r;
}

// +1 / -1, or 0 when the filter cannot tell.
int fpoly_sign(const FPoly& p) {
  for (int k = kTerms; k-- > 0;) {
    if (p.m[k] == 0 || (!p.finite[k] && p.v[k] == 0)) continue;  // exactly zero
    if (p.v[k] > kFilterErr * p.m[k]) return 1;
    if (p.v[k] < -kFilterErr * p.m[k]) return -1;
    return 0;
  }
  return 0;
}

}  // namespace

Sites::Sites(std::span<const Vec2> finite) : finite_(finite) {
  for (IdPool& pool : slots_)
    pool.add_range(first_slot(real_count()), first_slot(real_count()) + kOwnInfinite);
}

// r = (sx W, sy W^2): (q - p) x (r - p) = (qx - px) sy W^2 - (qy - py) sx W + O(1).
int Sites::orient_one_infinite(int p, int q, int r) const {
  const Vec2& P = point(p);
  const Vec2& Q = point(q);
  const Corner c = corner(r);
  if (const int dx = compare(Q.x, P.x); dx != 0) return dx * c.sy;
  return -compare(Q.y, P.y) * c.sx;
}

// q = (ux W, uy W^eu), r = (wx W, wy W^ew) with e = 2 below, 3 above:
// (q - p) x (r - p) = ux wy W^(1+ew) - uy wx W^(1+eu) + lower terms, and
// the lower terms only matter for one corner taken twice.
int Sites::orient_two_infinite(int /*p*/, int q, int r) const {
  const Corner u = corner(q);
  const Corner w = corner(r);
  const int eu = rate(u), ew = rate(w);
  if (ew > eu) return u.sx * w.sy;
  if (eu > ew) return -u.sy * w.sx;
  return sign(u.sx * w.sy - u.sy * w.sx);  // 0 for the same corner
}

int Sites::orient_corners(int p, int q, int r) const {
  const bool ip = is_infinite(p), iq = is_infinite(q), ir = is_infinite(r);
  const int count = ip + iq + ir;
  if (count == 0) return sign(orient2d(point(p), point(q), point(r)));
  if (count == 1) {  // rotate (orientation is cyclic) so that r is infinite
    if (ip) return orient_one_infinite(q, r, p);
    if (iq) return orient_one_infinite(r, p, q);
    return orient_one_infinite(p, q, r);
  }
  if (count == 2) {  // rotate so that p is finite
    if (!ip) return orient_two_infinite(p, q, r);
    if (!iq) return orient_two_infinite(q, r, p);
    return orient_two_infinite(r, p, q);
  }
  // All at infinity: (q - p) x (r - p) collected by powers of W.
  const Corner a = corner(p), b = corner(q), c = corner(r);
  int coef[5] = {0, 0, 0, 0, 0};
  coef[1 + rate(c)] += (b.sx - a.sx) * c.sy;
  coef[1 + rate(a)] += a.sy * (c.sx - b.sx);
  coef[1 + rate(b)] -= b.sy * (c.sx - a.sx);
  return coef[4] != 0 ? sign(coef[4]) : sign(coef[3]);
}

// The circle through finite a, b and an infinite c is the open half-plane
// left of a->b (c lies there since a, b, c are counter-clockwise), plus the
// open chord between a and b: a chord's inner points are inside every
// circle through its ends.
bool Sites::circle_one_infinite(int a, int b, int d) const {
  const Vec2 &A = point(a), &B = point(b), &D = point(d);
  const double o = orient2d(A, B, D);
  if (o != 0) return o > 0;
  const auto before = [](const Vec2& p, const Vec2& q) {
    return p.x != q.x ? p.x < q.x : p.y < q.y;
  };
  return before(A, B) ? before(A, D) && before(D, B) : before(B, D) && before(D, A);
}

// The in-circle determinant of Shewchuk's form (translated to d) as a
// polynomial in W, each infinite vertex at (sx W, sy W^rate).
namespace {

// Shewchuk's in-circle determinant (translated to d) over a polynomial type:
// coords(v, x, y) gives a vertex's coordinate polynomials, add(p, q, minus)
// and mul(p, q) the arithmetic. One formula for the filter and the exact path.
template <class P, class Coords, class Add, class Mul>
P incircle_polynomial(const int (&abc)[3], int d, Coords coords, Add add, Mul mul) {
  P xd, yd;
  coords(d, xd, yd);
  P dx[3], dy[3], lift[3];
  for (int i = 0; i < 3; ++i) {
    P x, y;
    coords(abc[i], x, y);
    dx[i] = add(x, xd, true);
    dy[i] = add(y, yd, true);
    lift[i] = add(mul(dx[i], dx[i]), mul(dy[i], dy[i]), false);
  }
  const auto minor = [&](const P* p, const P* q) {
    return add(mul(p[1], q[2]), mul(p[2], q[1]), true);
  };
  P det = mul(dx[0], minor(dy, lift));
  det = add(det, mul(dy[0], minor(dx, lift)), true);
  return add(det, mul(lift[0], minor(dx, dy)), false);
}

}  // namespace

bool Sites::in_circle_limit(int a, int b, int c, int d) const {
  const int abc[3] = {a, b, c};
  // Filter first (exact whenever the coordinates stay far from under- and
  // overflow: products of up to four of them must be exact-or-normal).
  bool safe = true;
  for (int v : {a, b, c, d}) {
    if (is_infinite(v)) continue;
    for (double t : {point(v).x, point(v).y}) {
      const double m = t < 0 ? -t : t;
      safe = safe && (m == 0 || (m > 0x1p-240 && m < 0x1p240));
    }
  }
  if (safe) {
    const auto coords = [&](int v, FPoly& x, FPoly& y) {
      x = FPoly{};
      y = FPoly{};
      if (!is_infinite(v)) {
        x.v[0] = point(v).x;
        x.m[0] = point(v).x < 0 ? -point(v).x : point(v).x;
        y.v[0] = point(v).y;
        y.m[0] = point(v).y < 0 ? -point(v).y : point(v).y;
        x.finite[0] = y.finite[0] = true;
        return;
      }
      const Corner k = corner(v);
      x.v[1] = k.sx;
      x.m[1] = 1;
      y.v[rate(k)] = k.sy;
      y.m[rate(k)] = 1;
    };
    const FPoly det = incircle_polynomial<FPoly>(abc, d, coords, fpoly_add, fpoly_mul);
    if (const int sgn = fpoly_sign(det); sgn != 0) return sgn > 0;
    bool all_zero = true;
    for (int k = 0; k < kTerms; ++k)
      all_zero = all_zero && (det.m[k] == 0 || (!det.finite[k] && det.v[k] == 0));
    if (all_zero) return false;
  }
  arena.reset();
  const auto coords = [&](int v, Poly& x, Poly& y) {
    x = Poly{};
    y = Poly{};
    if (!is_infinite(v)) {
      x.c[0] = constant(point(v).x);
      y.c[0] = constant(point(v).y);
      return;
    }
    const Corner k = corner(v);
    x.c[1] = constant(k.sx);
    y.c[rate(k)] = constant(k.sy);
  };
  return poly_sign(incircle_polynomial<Poly>(abc, d, coords, poly_add, poly_mul)) > 0;
}

// Closed forms of the limit for the common cases (each checked against
// in_circle_limit by the C++ tests); anything else, and every tie, goes to
// the exact polynomial.
bool Sites::in_circle(int a, int b, int c, int d) const {
  // Rotating (a, b, c) cyclically keeps the circle: one infinite vertex is
  // put last, two infinite ones after the finite one.
  const int R = real_count();
  switch ((a >= R) | (b >= R) << 1 | (c >= R) << 2) {
    case 0:  // a finite circle holds no point at infinity
      return is_infinite(d) ? false : incircle(point(a), point(b), point(c), point(d)) > 0;
    case 1: return circle_with_one_infinite(b, c, a, d);
    case 2: return circle_with_one_infinite(c, a, b, d);
    case 4: return circle_with_one_infinite(a, b, c, d);
    case 3: return circle_with_two_infinite(c, a, b, d);
    case 5: return circle_with_two_infinite(b, c, a, d);
    case 6: return circle_with_two_infinite(a, b, c, d);
    default: break;
  }
  if (!is_infinite(d)) {
    // Three distinct corners: a circle of radius ~W^3 about a point ~W^3
    // away that holds every finite point (when a, b, c are ccw).
    const Corner x = corner(a), y = corner(b), z = corner(c);
    const auto same = [](Corner s, Corner t) { return s.sx == t.sx && s.sy == t.sy; };
    if (!same(x, y) && !same(y, z) && !same(x, z)) return orient(a, b, c) > 0;
  }
  return in_circle_limit(a, b, c, d);
}

// p, q finite, r infinite.
bool Sites::circle_with_one_infinite(int p, int q, int r, int d) const {
  if (!is_infinite(d)) return circle_one_infinite(p, q, d);
  // Both far: d is inside iff it lies on the circle's side of line pq and
  // is nearer than the circle's far point r, i.e. approaches more slowly.
  const Corner cr = corner(r), cd = corner(d);
  if (rate(cd) > rate(cr)) return false;
  if (rate(cd) < rate(cr)) return orient(p, q, d) > 0;
  if (cd.sx == cr.sx) return false;  // the same corner: on the circle
  // Same rate, other side: the centre lies ~W^rate out along the normal
  // of pq, and d is inside iff that normal leans towards d in x.
  if (const int up = compare(point(q).y, point(p).y); up != 0) return up == cr.sx;
  // pq horizontal: the centre is above its midpoint, so d is inside iff
  // that midpoint lies on d's side of x = 0 (on the circle if at 0).
  return compare(point(p).x, -point(q).x) == -cr.sx;
}

// p finite, q and r infinite.
bool Sites::circle_with_two_infinite(int p, int q, int r, int d) const {
  const Corner u = corner(q), w = corner(r);
  if (u.sx == w.sx && u.sy == w.sy) return false;  // one corner twice: no circle
  const int lower_sx = u.sy < 0 ? u.sx : w.sx;
  if (is_infinite(d)) {
    // Through p and two corners on one side (both below, above, left or
    // right): a circle of their scale that no other corner reaches. Through
    // opposite corners: a circle bulging far to the lower corner's side,
    // which holds the corners on that side.
    const Corner e = corner(d);
    const bool repeats = (e.sx == u.sx && e.sy == u.sy) || (e.sx == w.sx && e.sy == w.sy);
    return u.sx != w.sx && u.sy != w.sy && !repeats && e.sx == lower_sx;
  }
  const Vec2 &A = point(p), &D = point(d);
  const int dx = compare(D.x, A.x), dy = compare(D.y, A.y);
  if (u.sy == w.sy) {  // both below or both above: the circle is centred on x = 0
    if (dy != 0) return dy == u.sy;
    return (D.x < 0 ? -D.x : D.x) < (A.x < 0 ? -A.x : A.x);
  }
  if (u.sx == w.sx && dx != 0) return dx == u.sx;  // both left or both right
  if (u.sx != w.sx && dx != 0) return dx == lower_sx;  // opposite corners
  return dy > 0;  // vertical ties: the centre is ~W^3 up
}

}  // namespace blcore::detail::chew
