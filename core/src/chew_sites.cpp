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

// q = (ux W, uy W^2), r = (wx W, wy W^2): the W^3 term is u x w; for
// opposite corners the next terms are 2 uy px W^2 - 2 ux py W.
int Sites::orient_two_infinite(int p, int q, int r) const {
  const Corner u = corner(q);
  const Corner w = corner(r);
  if (const int cross = u.sx * w.sy - u.sy * w.sx; cross != 0) return sign(cross);
  if (u.sx == w.sx) return 0;  // the same corner: no orientation
  const Vec2& P = point(p);
  if (P.x != 0) return u.sy * sign(P.x);
  return -u.sx * sign(P.y);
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
  // All at infinity: W^3 times the orientation of the corners themselves.
  const Corner a = corner(p), b = corner(q), c = corner(r);
  return sign((b.sx - a.sx) * (c.sy - a.sy) - (b.sy - a.sy) * (c.sx - a.sx));
}

// The circle through finite a, b and an infinite c is the open half-plane
// left of a->b (c lies there since a, b, c are counter-clockwise).
bool Sites::circle_one_infinite(int a, int b, int d) const {
  return orient2d(point(a), point(b), point(d)) > 0;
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
  if (A.x != 0) return compare(D.x, A.x) == -sign(A.x);
  if (A.y != 0) return compare(D.x, A.x) == u.sx * u.sy * sign(A.y);
  return false;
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
