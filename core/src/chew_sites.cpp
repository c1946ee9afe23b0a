// Exact orientation and in-circle tests with Chew's infinite vertices; see
// chew_sites.hpp for the limit that defines them.
#include "chew_sites.hpp"

#include <utility>

namespace blcore::detail::chew {

namespace {

int sign(double v) { return (v > 0) - (v < 0); }
int compare(double a, double b) { return (a > b) - (a < b); }

}  // namespace

int Sites::add_infinite(Corner c, int lo, int hi) {
  if (!free_.empty()) {
    const int v = free_.back();
    free_.pop_back();
    infinite_[static_cast<size_t>(v - real_count())] = {c, lo, hi};
    return v;
  }
  infinite_.push_back({c, lo, hi});
  return capacity() - 1;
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

int Sites::orient(int p, int q, int r) const {
  // An infinite vertex on a ray from a finite one in the test: use the
  // ray's far end (orient(X, Y, X + t(E - X)) = t orient(X, Y, E)).
  int v[3] = {p, q, r};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3 && is_infinite(v[i]); ++j) {
      if (const int e = ray_end(v[i], v[j]); e >= 0) v[i] = e;
    }
  }
  return orient_corners(v[0], v[1], v[2]);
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
  const auto before = [](const Vec2& p, const Vec2& q) { return p.x != q.x ? p.x < q.x : p.y < q.y; };
  return before(A, B) ? before(A, D) && before(D, B) : before(B, D) && before(D, A);
}

// The circle through finite a and infinite b, c: a half-plane bounded by a
// line through a. Two bottom (or two top) corners: a horizontal line, the
// inside towards the corners' side. Two left (or right) corners: a vertical
// line, likewise. Opposite corners: the line through them is vertical
// through the origin, so the circle is bounded by the vertical line through
// a and holds the origin's side.
bool Sites::circle_two_infinite(int a, int b, int c, int d) const {
  // Through a and a point far out on a ray from a: the half-plane bounded
  // by the ray's line, on the side of the other (farther) infinite vertex.
  for (auto [ray, other] : {std::pair{b, c}, std::pair{c, b}}) {
    if (const int e = ray_end(ray, a); e >= 0 && ray_end(other, a) < 0) {
      const int side = orient(a, e, other);
      return side != 0 && sign(orient2d(point(a), point(e), point(d))) == side;
    }
  }
  const Corner u = corner(b), w = corner(c);
  const Vec2& A = point(a);
  const Vec2& D = point(d);
  if (u.sy == w.sy && u.sx != w.sx) return compare(D.y, A.y) == u.sy;
  if (u.sx == w.sx && u.sy != w.sy) return compare(D.x, A.x) == u.sx;
  if (u.sx == w.sx) return false;  // the same corner
  // Opposite corners: the chord between them runs almost vertically, far
  // out on the side of the lower (less distant) corner, so the circle near
  // a is bounded by the near-vertical line through a (tilted as the chord)
  // and holds that side; points straight above a are inside.
  const int lower_sx = u.sy < 0 ? u.sx : w.sx;
  if (const int dx = compare(D.x, A.x); dx != 0) return dx == lower_sx;
  return D.y > A.y;
}

bool Sites::in_circle(int a, int b, int c, int d) const {
  if (is_infinite(d)) return false;  // no finite circle holds a point at infinity
  const bool ia = is_infinite(a), ib = is_infinite(b), ic = is_infinite(c);
  const int count = ia + ib + ic;
  if (count == 0) return incircle(point(a), point(b), point(c), point(d)) > 0;
  if (count == 1) {  // rotate so that the infinite vertex is c
    if (ia) return circle_one_infinite(b, c, d);
    if (ib) return circle_one_infinite(c, a, d);
    return circle_one_infinite(a, b, d);
  }
  if (count == 2) {  // rotate so that the finite vertex is a
    if (!ia) return circle_two_infinite(a, b, c, d);
    if (!ib) return circle_two_infinite(b, c, a, d);
    return circle_two_infinite(c, a, b, d);
  }
  // Three distinct corners: the limit circle is centred at the origin with
  // radius ~W^2 and holds every finite point.
  return orient(a, b, c) > 0;
}

}  // namespace blcore::detail::chew
