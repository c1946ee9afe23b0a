// Triangulation data structure operations: split, flip, locate, legalize.
// See mesh.hpp for the layout and the ghost-triangle convention.
#include "mesh.hpp"

#include <cassert>

namespace blcore::detail {

Index Mesh::new_triangle(Index a, Index b, Index c) {
  tris.push_back(Triangle{{a, b, c}, {kNone, kNone, kNone}, 0});
  return static_cast<Index>(tris.size() - 1);
}

void Mesh::link(Index t, int i, Index n) {
  tris[static_cast<size_t>(t)].nbr[static_cast<size_t>(i)] = n;
}

void Mesh::touch(Index t) {
  for (Index v : tris[static_cast<size_t>(t)].v) {
    if (v != kInfinite) vertex_tri[static_cast<size_t>(v)] = t;
  }
}

void Mesh::init(Index a, Index b, Index c) {
  const Index t = new_triangle(a, b, c);
  // Ghosts on the outer side of each hull edge; the outside is to the left
  // of the reversed edge.
  const Index ga = new_triangle(c, b, kInfinite);  // across (b, c)
  const Index gb = new_triangle(a, c, kInfinite);  // across (c, a)
  const Index gc = new_triangle(b, a, kInfinite);  // across (a, b)
  tris[static_cast<size_t>(t)].nbr = {ga, gb, gc};
  // Each ghost: nbr[2] is the real triangle; the ghost-ghost links join
  // ghosts that share a (hull vertex, infinity) edge.
  tris[static_cast<size_t>(ga)].nbr = {gc, gb, t};
  tris[static_cast<size_t>(gb)].nbr = {ga, gc, t};
  tris[static_cast<size_t>(gc)].nbr = {gb, ga, t};
  touch(t);
}

bool Mesh::in_generalized_circle(const Triangle& t, const Vec2& p) const {
  const int k = t.index_of(kInfinite);
  if (k < 0) { return incircle(point(t.v[0]), point(t.v[1]), point(t.v[2]), p) > 0; }
  // Ghost (a, b, inf): the limit of circles through a and b is the open
  // half-plane left of a->b plus the open segment ab; a point on the segment
  // cannot reach here (it would have been located on that edge), and a
  // collinear point outside it must not be flipped in (degenerate triangle).
  const Vec2& a = point(t.v[static_cast<size_t>(ccw(k))]);
  const Vec2& b = point(t.v[static_cast<size_t>(cw(k))]);
  return orient2d(a, b, p) > 0;
}

bool Mesh::should_flip(Index t, int i) const {
  const Triangle& T = tris[static_cast<size_t>(t)];
  if (T.constrained(i)) return false;
  const Index x = T.v[static_cast<size_t>(i)];
  if (x == kInfinite) return false;  // a hull edge seen from its ghost
  const Triangle& N = tris[static_cast<size_t>(T.nbr[static_cast<size_t>(i)])];
  return in_generalized_circle(N, point(x));
}

void Mesh::flip(Index t, int i) {
  // Before: t = (p, u, v) and n = (w, v, u) share edge u-v.
  // After:  t = (p, u, w) and n = (p, w, v) share edge p-w.
  // Outer neighbours: A across v-p, B across p-u (from t); C across u-w,
  // D across w-v (from n). Constraint flags travel with their edges.
  Triangle& T = tris[static_cast<size_t>(t)];
  const Index p = T.v[static_cast<size_t>(i)];
  const Index u = T.v[static_cast<size_t>(ccw(i))];
  const Index v = T.v[static_cast<size_t>(cw(i))];
  const Index A = T.nbr[static_cast<size_t>(ccw(i))];  // across (v, p)
  const Index B = T.nbr[static_cast<size_t>(cw(i))];   // across (p, u)
  const bool cA = T.constrained(ccw(i));
  const bool cB = T.constrained(cw(i));
  const Index n = T.nbr[static_cast<size_t>(i)];
  Triangle& N = tris[static_cast<size_t>(n)];
  const int j = N.index_of_neighbor(t);
  assert(j >= 0 && !T.constrained(i));
  const Index w = N.v[static_cast<size_t>(j)];
  const Index C = N.nbr[static_cast<size_t>(ccw(j))];  // across (u, w)
  const Index D = N.nbr[static_cast<size_t>(cw(j))];   // across (w, v)
  const bool cC = N.constrained(ccw(j));
  const bool cD = N.constrained(cw(j));

  T.v = {p, u, w};
  T.nbr = {C, n, B};
  T.cons = static_cast<std::uint8_t>((cC ? 1u : 0u) | (cB ? 4u : 0u));
  N.v = {p, w, v};
  N.nbr = {D, A, t};
  N.cons = static_cast<std::uint8_t>((cD ? 1u : 0u) | (cA ? 2u : 0u));

  Triangle& TC = tris[static_cast<size_t>(C)];
  TC.nbr[static_cast<size_t>(TC.index_of_neighbor(n))] = t;
  Triangle& TA = tris[static_cast<size_t>(A)];
  TA.nbr[static_cast<size_t>(TA.index_of_neighbor(t))] = n;
  touch(t);
  touch(n);
}

void Mesh::legalize(std::vector<std::pair<Index, int>>& stack, bool around_new_vertex) {
  // Lawson's algorithm: a flip replaces one edge and can only spoil the
  // four edges of its quadrilateral, so those are re-examined. When every
  // candidate started opposite a new vertex p (index 0), only the two edges
  // opposite p need it: the edges at p are Delaunay (classic argument, e.g.
  // Guibas & Stolfi 1985); flip() keeps p at index 0 for exactly this.
  while (!stack.empty()) {
    const auto [t, i] = stack.back();
    stack.pop_back();
    if (!should_flip(t, i)) continue;
    const Index n = tris[static_cast<size_t>(t)].nbr[static_cast<size_t>(i)];
    flip(t, i);
    stack.emplace_back(t, 0);
    stack.emplace_back(n, 0);
    if (!around_new_vertex) {  // the two edges at the apex too
      stack.emplace_back(t, 2);
      stack.emplace_back(n, 1);
    }
  }
}

Location Mesh::locate(const Vec2& p, Index hint) const {
  Index t = hint;
  if (tris[static_cast<size_t>(t)].is_ghost()) {
    const Triangle& G = tris[static_cast<size_t>(t)];
    t = G.nbr[static_cast<size_t>(G.index_of(kInfinite))];
  }
  Index came_from = kNone;
  // A step bound far above any real walk; past it we fall back to a scan so
  // that no input can make location loop forever.
  size_t budget = 4 * tris.size() + 64;
  for (;;) {
    const Triangle& T = tris[static_cast<size_t>(t)];
    const int start = static_cast<int>((rng_ = rng_ * 1664525u + 1013904223u) >> 30) % 3;
    bool moved = false;
    for (int k = 0; k < 3; ++k) {
      const int i = (start + k) % 3;
      const Index n = T.nbr[static_cast<size_t>(i)];
      if (n == came_from) continue;
      const Vec2& a = point(T.v[static_cast<size_t>(ccw(i))]);
      const Vec2& b = point(T.v[static_cast<size_t>(cw(i))]);
      if (orient2d(a, b, p) < 0) {
        const Triangle& NT = tris[static_cast<size_t>(n)];
        if (NT.is_ghost()) { return {LocateKind::kOutside, n, NT.index_of(kInfinite)}; }
        came_from = t;
        t = n;
        moved = true;
        break;
      }
    }
    if (!moved) break;
    if (--budget == 0) {
      // Exhaustive scan: the first real triangle whose closure holds p.
      for (size_t s = 0; s < tris.size(); ++s) {
        const Triangle& S = tris[s];
        if (S.is_ghost()) continue;
        bool inside = true;
        for (int i = 0; i < 3 && inside; ++i) {
          inside = orient2d(point(S.v[static_cast<size_t>(ccw(i))]),
                            point(S.v[static_cast<size_t>(cw(i))]), p) >= 0;
        }
        if (inside) {
          t = static_cast<Index>(s);
          break;
        }
      }
      break;
    }
  }
  const Triangle& T = tris[static_cast<size_t>(t)];
  int zero_edge = -1;
  for (int i = 0; i < 3; ++i) {
    const Vec2& q = point(T.v[static_cast<size_t>(i)]);
    if (q.x == p.x && q.y == p.y) return {LocateKind::kVertex, t, i};
  }
  for (int i = 0; i < 3; ++i) {
    const Vec2& a = point(T.v[static_cast<size_t>(ccw(i))]);
    const Vec2& b = point(T.v[static_cast<size_t>(cw(i))]);
    const double o = orient2d(a, b, p);
    if (o < 0) {
      // Only reachable after the scan found nothing (p outside the hull and
      // the walk gave up): treat as outside through this edge.
      const Index n = T.nbr[static_cast<size_t>(i)];
      return {LocateKind::kOutside, n, tris[static_cast<size_t>(n)].index_of(kInfinite)};
    }
    if (o == 0) zero_edge = i;
  }
  if (zero_edge >= 0) return {LocateKind::kEdge, t, zero_edge};
  return {LocateKind::kFace, t, -1};
}

Index Mesh::insert_vertex(Index p, const Location& loc) {
  std::vector<std::pair<Index, int>>& stack = flip_stack_;  // reused: no allocation per vertex
  stack.clear();
  const Index t = loc.tri;
  if (loc.kind == LocateKind::kFace || loc.kind == LocateKind::kOutside) {
    // Split (a, b, c) into (p, b, c), (p, c, a), (p, a, b); a ghost splits
    // the same way into one real triangle and two ghosts.
    const Triangle T = tris[static_cast<size_t>(t)];
    const Index a = T.v[0], b = T.v[1], c = T.v[2];
    const Index t2 = new_triangle(p, c, a);
    const Index t3 = new_triangle(p, a, b);
    Triangle& T1 = tris[static_cast<size_t>(t)];
    T1.v = {p, b, c};
    T1.nbr = {T.nbr[0], t2, t3};
    T1.cons = T.constrained(0) ? 1 : 0;
    Triangle& T2 = tris[static_cast<size_t>(t2)];
    T2.nbr = {T.nbr[1], t3, t};
    T2.cons = T.constrained(1) ? 1 : 0;
    Triangle& T3 = tris[static_cast<size_t>(t3)];
    T3.nbr = {T.nbr[2], t, t2};
    T3.cons = T.constrained(2) ? 1 : 0;
    Triangle& Nb = tris[static_cast<size_t>(T.nbr[1])];
    Nb.nbr[static_cast<size_t>(Nb.index_of_neighbor(t))] = t2;
    Triangle& Nc = tris[static_cast<size_t>(T.nbr[2])];
    Nc.nbr[static_cast<size_t>(Nc.index_of_neighbor(t))] = t3;
    touch(t);
    touch(t2);
    touch(t3);
    stack.emplace_back(t, 0);
    stack.emplace_back(t2, 0);
    stack.emplace_back(t3, 0);
  } else {
    assert(loc.kind == LocateKind::kEdge);
    // Split edge (a, b) of t = (c, a, b) and of its neighbour n = (d, b, a)
    // into four triangles around p; both halves inherit the constraint flag.
    const int i = loc.index;
    const Triangle T = tris[static_cast<size_t>(t)];
    const Index c = T.v[static_cast<size_t>(i)];
    const Index a = T.v[static_cast<size_t>(ccw(i))];
    const Index b = T.v[static_cast<size_t>(cw(i))];
    const Index n = T.nbr[static_cast<size_t>(i)];
    const Triangle N = tris[static_cast<size_t>(n)];
    const int j = N.index_of_neighbor(t);
    const Index d = N.v[static_cast<size_t>(j)];
    const Index n_bc = T.nbr[static_cast<size_t>(ccw(i))];
    const Index n_ca = T.nbr[static_cast<size_t>(cw(i))];
    const Index n_ad = N.nbr[static_cast<size_t>(ccw(j))];
    const Index n_db = N.nbr[static_cast<size_t>(cw(j))];
    const std::uint8_t f_bc = T.constrained(ccw(i)) ? 1 : 0;
    const std::uint8_t f_ca = T.constrained(cw(i)) ? 1 : 0;
    const std::uint8_t f_ad = N.constrained(ccw(j)) ? 1 : 0;
    const std::uint8_t f_db = N.constrained(cw(j)) ? 1 : 0;
    const std::uint8_t f_ab = T.constrained(i) ? 1 : 0;
    const Index t2 = new_triangle(p, b, c);
    const Index n2 = new_triangle(p, a, d);
    Triangle& T1 = tris[static_cast<size_t>(t)];
    T1.v = {p, c, a};
    T1.nbr = {n_ca, n2, t2};
    T1.cons = static_cast<std::uint8_t>(f_ca | (f_ab << 1));
    Triangle& T2 = tris[static_cast<size_t>(t2)];
    T2.nbr = {n_bc, t, n};
    T2.cons = static_cast<std::uint8_t>(f_bc | (f_ab << 2));
    Triangle& N1 = tris[static_cast<size_t>(n)];
    N1.v = {p, d, b};
    N1.nbr = {n_db, t2, n2};
    N1.cons = static_cast<std::uint8_t>(f_db | (f_ab << 1));
    Triangle& N2 = tris[static_cast<size_t>(n2)];
    N2.nbr = {n_ad, n, t};
    N2.cons = static_cast<std::uint8_t>(f_ad | (f_ab << 2));
    Triangle& Xbc = tris[static_cast<size_t>(n_bc)];
    Xbc.nbr[static_cast<size_t>(Xbc.index_of_neighbor(t))] = t2;
    Triangle& Xad = tris[static_cast<size_t>(n_ad)];
    Xad.nbr[static_cast<size_t>(Xad.index_of_neighbor(n))] = n2;
    touch(t);
    touch(t2);
    touch(n);
    touch(n2);
    stack.emplace_back(t, 0);
    stack.emplace_back(t2, 0);
    stack.emplace_back(n, 0);
    stack.emplace_back(n2, 0);
  }
  legalize(stack, /*around_new_vertex=*/true);
  return vertex_tri[static_cast<size_t>(p)];
}

std::pair<Index, int> Mesh::find_edge(Index a, Index b) const {
  // Rotate around a and around b in lockstep: the cost is the smaller of the
  // two degrees. Constraints often end at fan centres of degree O(n) (long
  // breaklines through dense points), where rotating around that end alone
  // would make every lookup linear.
  Index ta = vertex_tri[static_cast<size_t>(a)];
  Index tb = vertex_tri[static_cast<size_t>(b)];
  if (ta == kNone || tb == kNone) return {kNone, -1};
  const Index start_a = ta, start_b = tb;
  bool a_done = false, b_done = false;
  while (!a_done || !b_done) {
    if (!a_done) {
      const Triangle& T = tris[static_cast<size_t>(ta)];
      const int k = T.index_of(a);
      if (T.v[static_cast<size_t>(ccw(k))] == b) return {ta, cw(k)};
      ta = T.nbr[static_cast<size_t>(cw(k))];  // clockwise around a
      a_done = ta == start_a;
    }
    if (!b_done) {
      // The directed edge a->b is b->a's twin: find b with a after it
      // clockwise, i.e. the triangle where a precedes b.
      const Triangle& T = tris[static_cast<size_t>(tb)];
      const int k = T.index_of(b);
      if (T.v[static_cast<size_t>(cw(k))] == a) return {tb, ccw(k)};
      tb = T.nbr[static_cast<size_t>(cw(k))];
      b_done = tb == start_b;
    }
  }
  return {kNone, -1};
}

void Mesh::set_constrained_edge(Index t, int i, bool on) {
  Triangle& T = tris[static_cast<size_t>(t)];
  T.set_constrained(i, on);
  const Index n = T.nbr[static_cast<size_t>(i)];
  Triangle& N = tris[static_cast<size_t>(n)];
  N.set_constrained(N.index_of_neighbor(t), on);
}

}  // namespace blcore::detail
