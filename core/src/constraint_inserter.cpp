#include "constraint_inserter.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <stdexcept>
#include <string>

namespace blcore::detail {

namespace {

// For c != a collinear with a and b: is c on the ray from a through b?
// (c - a) and (b - a) are parallel, so one nonzero component decides.
bool on_ray(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double dx = b.x - a.x;
  return dx != 0 ? (dx > 0) == (c.x - a.x > 0) : (b.y - a.y > 0) == (c.y - a.y > 0);
}

int sign(double v) { return (v > 0) - (v < 0); }

}  // namespace

ConstraintInserter::ConstraintInserter(Mesh& mesh, std::vector<double>& z,
                                       std::span<const std::array<Index, 2>> segments,
                                       std::span<const Index> vertex_map, size_t crossing_limit,
                                       bool count_only)
    : mesh_(mesh),
      z_(z),
      segments_(segments),
      vertex_map_(vertex_map),
      // Each unit of work either finishes a piece or creates a vertex; the
      // bound only guards against rounding cycles that would never end.
      budget_(64 * (segments.size() + vertex_map.size()) + 100000),
      crossing_limit_(crossing_limit),
      count_only_(count_only) {}

Index ConstraintInserter::endpoint(Index segment, int k) const {
  return vertex_map_[static_cast<size_t>(
      segments_[static_cast<size_t>(segment)][static_cast<size_t>(k)])];
}

double ConstraintInserter::z_along(Index segment, double t) const {
  if (z_.empty()) return 0.0;
  const double za = z_[static_cast<size_t>(endpoint(segment, 0))];
  const double zb = z_[static_cast<size_t>(endpoint(segment, 1))];
  return za + t * (zb - za);
}

bool ConstraintInserter::on_input_segment(const Piece& piece, Index x) const {
  // Pieces of a segment that was split at a rounded crossing are not exactly
  // on the input segment, but every vertex that is must still be on the
  // constraint (and is where it gets split). "Between" is strictly inside
  // the current piece in the segment's direction, the measure every split
  // uses (place_between), so the chain keeps progressing.
  if (x == piece.a || x == piece.b || x == kInfinite) return false;
  const Index s0 = endpoint(piece.segment, 0), s1 = endpoint(piece.segment, 1);
  if (piece.a == s0 && piece.b == s1) return false;  // the walk itself sees these
  const Vec2& A = mesh_.point(s0);
  const Vec2& B = mesh_.point(s1);
  const Vec2& p = mesh_.point(x);
  if (orient2d(A, B, p) != 0) return false;
  return place_between(piece.segment, p, piece.a, piece.b) == 0;
}

int ConstraintInserter::place_between(Index segment, const Vec2& p, Index u, Index w) const {
  const Vec2& A = mesh_.point(endpoint(segment, 0));
  const Vec2& B = mesh_.point(endpoint(segment, 1));
  const int forward = dot_sign(mesh_.point(u), mesh_.point(w), A, B);  // u -> w along A -> B?
  if (dot_sign(mesh_.point(u), p, A, B) != forward) return -1;
  if (dot_sign(p, mesh_.point(w), A, B) != forward) return 1;
  return 0;
}

Index ConstraintInserter::segment_of(Index a, Index b) const {
  const auto it = segment_of_edge_.find(key(a, b));
  return it == segment_of_edge_.end() ? -1 : it->second;
}

void ConstraintInserter::mark(Index t, int i, Index segment) {
  if (count_only_) return;
  const Triangle& T = mesh_.tris[static_cast<size_t>(t)];
  if (T.constrained(i)) return;  // overlapping constraints merge
  mesh_.set_constrained_edge(t, i, true);
  segment_of_edge_[key(T.v[static_cast<size_t>(ccw(i))], T.v[static_cast<size_t>(cw(i))])] =
      segment;
}

void ConstraintInserter::unmark(Index a, Index b) {
  segment_of_edge_.erase(key(a, b));
  const auto [t, i] = mesh_.find_edge(a, b);
  if (t == kNone) return;
  mesh_.set_constrained_edge(t, i, false);
  // The flag was all that kept this edge; it must now be locally Delaunay.
  std::vector<std::pair<Index, int>> stack{{t, i}};
  mesh_.legalize(stack, /*around_new_vertex=*/false);
}

void ConstraintInserter::insert(Index s) {
  const Index a = endpoint(s, 0), b = endpoint(s, 1);
  if (a == b) return;  // both ends merged into one vertex
  // A segment with the same ends as one inserted before (either way round)
  // is the same constraint, and its chain is that one's: walking it again
  // would cross its twin's rounded pieces and make crossings between the
  // two. The divide-and-conquer engine drops such duplicates too.
  if (!inserted_.insert(key(a, b)).second) return;
  work_.push_back({a, b, s});
  while (!work_.empty()) {
    const Piece piece = work_.back();
    work_.pop_back();
    if (budget_-- == 0) {
      const Vec2& p = mesh_.point(piece.a);
      throw std::runtime_error("could not resolve constraint crossings near (" +
                               std::to_string(p.x) + ", " + std::to_string(p.y) +
                               ") while inserting segment " + std::to_string(piece.segment));
    }
    insert_piece(piece);
  }
}

void ConstraintInserter::insert_piece(const Piece& piece) {
  const Index a = piece.a, b = piece.b;
  if (a == b) return;
  if (const auto [t, i] = mesh_.find_edge(a, b); t != kNone) {
    mark(t, i, piece.segment);
    return;
  }
  const Vec2& pa = mesh_.point(a);
  const Vec2& pb = mesh_.point(b);

  // Find the triangle (a, u, w) around a whose angle at a holds the ray
  // a->b, or an edge at a that runs along the segment.
  Index cur = kNone;
  int edge = -1;
  Index u = kNone, w = kNone;
  {
    const Index start = mesh_.vertex_tri[static_cast<size_t>(a)];
    Index t = start;
    do {
      const Triangle& T = mesh_.tris[static_cast<size_t>(t)];
      const int k = T.index_of(a);
      const Index tu = T.v[static_cast<size_t>(ccw(k))];
      const Index tw = T.v[static_cast<size_t>(cw(k))];
      if (tu != kInfinite && tw != kInfinite) {
        for (const Index y : {tu, tw}) {
          if (on_input_segment(piece, y)) {
            work_.push_back({y, b, piece.segment});
            work_.push_back({a, y, piece.segment});
            return;
          }
        }
        const double ou = orient2d(pa, pb, mesh_.point(tu));
        const double ow = orient2d(pa, pb, mesh_.point(tw));
        if (ou == 0 && on_ray(pa, pb, mesh_.point(tu))) {
          // Vertex tu lies on the segment: constrain a-tu, go on from tu.
          mark(t, cw(k), piece.segment);
          work_.push_back({tu, b, piece.segment});
          return;
        }
        if (ow == 0 && on_ray(pa, pb, mesh_.point(tw))) {
          mark(t, ccw(k), piece.segment);
          work_.push_back({tw, b, piece.segment});
          return;
        }
        if (ou < 0 && ow > 0) {
          cur = t;
          edge = k;
          u = tu;
          w = tw;
          break;
        }
      }
      t = T.nbr[static_cast<size_t>(cw(k))];
    } while (t != start);
  }
  if (cur == kNone) {
    throw std::logic_error("constraint walk found no start at vertex " + std::to_string(a));
  }

  // Walk across the triangles the segment crosses, u right and w left of it.
  std::vector<std::array<Index, 2>> crossed;
  Index target = kNone;
  for (;;) {
    const Triangle& T = mesh_.tris[static_cast<size_t>(cur)];
    if (T.constrained(edge)) {
      split_at_crossing(piece, u, w, cur);
      return;
    }
    crossed.push_back({u, w});
    const Index n = T.nbr[static_cast<size_t>(edge)];
    const Triangle& N = mesh_.tris[static_cast<size_t>(n)];
    const int j = N.index_of_neighbor(cur);
    const Index x = N.v[static_cast<size_t>(j)];
    if (x == kInfinite) {  // impossible: the segment lies inside the hull
      throw std::logic_error("constraint walk left the convex hull at vertex " + std::to_string(a));
    }
    if (x == b) {
      target = b;
      break;
    }
    if (on_input_segment(piece, x)) {  // nothing changed yet: split and redo
      work_.push_back({x, b, piece.segment});
      work_.push_back({a, x, piece.segment});
      return;
    }
    const double ox = orient2d(pa, pb, mesh_.point(x));
    if (ox == 0) {  // x lies on the segment: this piece ends there
      target = x;
      break;
    }
    // N is (x, w, u) counter-clockwise.
    if (ox < 0) {
      u = x;
      edge = cw(j);  // edge (x, w), opposite u
    } else {
      w = x;
      edge = ccw(j);  // edge (u, x), opposite w
    }
    cur = n;
  }

  crossed_total_ += crossed.size();
  if (crossed_total_ > crossing_limit_) throw CrossingLimitExceeded{};
  if (count_only_) {  // the walk has found where this piece ends: go on from there
    if (target != b) work_.push_back({target, b, piece.segment});
    return;
  }
  const Index last = remove_crossed_edges(a, target, crossed);
  (void)last;
  const auto [t, i] = mesh_.find_edge(a, target);
  if (t == kNone) throw std::logic_error("constraint edge missing after flips");
  mark(t, i, piece.segment);
  // Restore local Delaunayhood: every edge of every triangle the flips
  // created is a candidate, including the boundary of the flipped region,
  // whose inner triangles changed (with a single crossed edge there are no
  // new unconstrained edges at all, only new boundary neighbours).
  std::vector<std::pair<Index, int>> stack;
  const auto push_both_sides = [&](Index p, Index q) {
    const auto [et, ei] = mesh_.find_edge(p, q);
    if (et == kNone) return;
    const Index en = mesh_.tris[static_cast<size_t>(et)].nbr[static_cast<size_t>(ei)];
    for (int k = 0; k < 3; ++k) {
      stack.emplace_back(et, k);
      stack.emplace_back(en, k);
    }
  };
  push_both_sides(a, target);
  for (const auto& e : crossed) push_both_sides(e[0], e[1]);
  mesh_.legalize(stack, /*around_new_vertex=*/false);
  if (target != b) work_.push_back({target, b, piece.segment});
}

Index ConstraintInserter::remove_crossed_edges(Index a, Index target,
                                               std::vector<std::array<Index, 2>>& crossed) {
  // Sloan's flip loop: an edge whose quadrilateral is strictly convex is
  // flipped; if the new edge still crosses a-target it goes back in the
  // queue, otherwise it is kept for the Delaunay restoration. Edges in
  // non-convex quadrilaterals wait; some edge is always flippable, so the
  // loop ends. On return `crossed` holds the new edges.
  const Vec2& pa = mesh_.point(a);
  const Vec2& pt = mesh_.point(target);
  std::deque<std::array<Index, 2>> queue(crossed.begin(), crossed.end());
  crossed.clear();
  size_t guard = 0;
  const size_t guard_limit = 64 * queue.size() * queue.size() + 1024;
  while (!queue.empty()) {
    if (++guard > guard_limit) {
      throw std::runtime_error("constraint flip loop did not converge at vertex " +
                               std::to_string(a));
    }
    const auto [eu, ew] = queue.front();
    queue.pop_front();
    const auto [t, i] = mesh_.find_edge(eu, ew);
    const Triangle& T = mesh_.tris[static_cast<size_t>(t)];
    const Index p = T.v[static_cast<size_t>(i)];
    const Triangle& N = mesh_.tris[static_cast<size_t>(T.nbr[static_cast<size_t>(i)])];
    const Index q = N.v[static_cast<size_t>(N.index_of_neighbor(t))];
    const Vec2& pp = mesh_.point(p);
    const Vec2& pq = mesh_.point(q);
    if (orient2d(pp, mesh_.point(eu), pq) <= 0 || orient2d(pp, pq, mesh_.point(ew)) <= 0) {
      queue.push_back({eu, ew});
      continue;
    }
    mesh_.flip(t, i);
    const int sp = sign(orient2d(pa, pt, pp));
    const int sq = sign(orient2d(pa, pt, pq));
    if (sp * sq < 0) {
      queue.push_back({p, q});
    } else {
      crossed.push_back({p, q});
    }
  }
  return target;
}

void ConstraintInserter::split_at_crossing(const Piece& piece, Index u, Index w, Index hint) {
  const Index other = segment_of(u, w);
  const Index s = piece.segment;
  // Intersect the two INPUT segments so the new vertex is the correctly
  // rounded exact crossing (not the crossing of the current pieces, which
  // earlier rounded crossings may have moved by an ulp).
  const Vec2 A = mesh_.point(endpoint(s, 0)), B = mesh_.point(endpoint(s, 1));
  const Vec2 C = mesh_.point(endpoint(other, 0)), D = mesh_.point(endpoint(other, 1));
  const bool proper = sign(orient2d(A, B, C)) * sign(orient2d(A, B, D)) < 0 &&
                      sign(orient2d(C, D, A)) * sign(orient2d(C, D, B)) < 0;
  SegmentIntersection x;
  double zs = 0, zo = 0;
  if (proper) {
    x = segment_intersection(A, B, C, D);
    zs = z_along(s, x.t_on_p);
    zo = z_along(other, x.t_on_q);
  } else {
    // The input segments do not cross: the pieces do only because earlier
    // crossings were rounded, within an ulp or so of both input segments.
    // Split both at the pieces' crossing, which is as close to both input
    // segments as the rounding allows (or route through a vertex, below).
    x = segment_intersection(mesh_.point(piece.a), mesh_.point(piece.b), mesh_.point(u),
                             mesh_.point(w));
    if (!z_.empty()) {
      const auto lerp = [&](Index p, Index q, double t) {
        const double zp = z_[static_cast<size_t>(p)];
        return zp + t * (z_[static_cast<size_t>(q)] - zp);
      };
      zs = lerp(piece.a, piece.b, x.t_on_p);
      zo = lerp(u, w, x.t_on_q);
    }
  }

  // Lower segment id first, so the record does not depend on which of the
  // two was inserted first.
  const auto record_crossing = [&](Index v) {
    crossings_.push_back(s < other ? ConstraintCrossing{v, {s, other}, {zs, zo}}
                                   : ConstraintCrossing{v, {other, s}, {zo, zs}});
  };
  // Through an end c of either piece instead of a new vertex: s's piece
  // through u or w, or the other segment's piece through piece.a or b;
  // only if c lies strictly inside the piece it would split, so that both
  // chains still progress along their segments.
  const auto can_route_through = [&](Index c) {
    return c == u || c == w ? place_between(s, mesh_.point(c), piece.a, piece.b) == 0
                            : place_between(other, mesh_.point(c), u, w) == 0;
  };
  const auto route_through = [&](Index c) {
    if (proper) record_crossing(c);
    if (c == u || c == w) {
      work_.push_back({c, piece.b, s});
      work_.push_back({piece.a, c, s});
    } else {
      unmark(u, w);
      work_.push_back({u, c, other});
      work_.push_back({c, w, other});
      work_.push_back(piece);
    }
  };
  // An end of either piece within two ulps of the crossing takes it, be it
  // an earlier crossing or an input point (either lies within rounding of
  // both segments; the crossing is recorded there). A new vertex there
  // would be a sliver, and when several segments cross within an ulp of one
  // point (nearly concurrent segments, ends shared near a crossing)
  // separate rounded crossings cascade: the pieces of one segment cross
  // those of another again, and a vertex made for one pair is left on one
  // chain only when a later split reroutes the other segment.
  const double m = std::max(std::abs(x.point.x), std::abs(x.point.y));
  const double snap_distance = std::ldexp(m, -51);
  for (const Index c : {u, w, piece.a, piece.b}) {
    const Vec2& p = mesh_.point(c);
    if (std::abs(p.x - x.point.x) <= snap_distance && std::abs(p.y - x.point.y) <= snap_distance &&
        can_route_through(c)) {
      route_through(c);
      return;
    }
  }
  // The pieces of a segment progress along it. Two crossings within an ulp
  // of each other along one segment can round out of order: the new vertex
  // would then lie at or beyond an end of the piece it splits, and the
  // chain would step back. Route through that end instead (it is as close
  // to the crossing as the rounding).
  if (const int at = place_between(other, x.point, u, w);
      at != 0 && can_route_through(at < 0 ? u : w)) {
    route_through(at < 0 ? u : w);
    return;
  }
  if (const int at = place_between(s, x.point, piece.a, piece.b);
      at != 0 && can_route_through(at < 0 ? piece.a : piece.b)) {
    route_through(at < 0 ? piece.a : piece.b);
    return;
  }

  const Location loc = mesh_.locate(x.point, hint);
  Index v;
  if (loc.kind == LocateKind::kVertex) {
    // The crossing rounds onto an existing vertex: both constraints go
    // through it.
    v = mesh_.tris[static_cast<size_t>(loc.tri)].v[static_cast<size_t>(loc.index)];
  } else {
    v = static_cast<Index>(mesh_.points().size());
    mesh_.points().push_back(x.point);
    if (!z_.empty()) z_.push_back(zs);
    mesh_.vertex_tri.push_back(kNone);
    Index split_a = kNone, split_b = kNone, split_segment = -1;
    if (loc.kind == LocateKind::kEdge) {
      const Triangle& T = mesh_.tris[static_cast<size_t>(loc.tri)];
      if (T.constrained(loc.index)) {
        split_a = T.v[static_cast<size_t>(ccw(loc.index))];
        split_b = T.v[static_cast<size_t>(cw(loc.index))];
        split_segment = segment_of(split_a, split_b);
      }
    }
    mesh_.insert_vertex(v, loc);
    if (split_segment >= 0) {
      // insert_vertex kept the flag on both halves; keep the map in step.
      segment_of_edge_.erase(key(split_a, split_b));
      segment_of_edge_[key(split_a, v)] = split_segment;
      segment_of_edge_[key(v, split_b)] = split_segment;
    }
  }
  // Pieces that meet only because of earlier rounding are no crossing of
  // their segments: the vertex is a rounding artifact, not reported.
  if (proper) record_crossing(v);
  // Unless the new vertex landed exactly on u-w (the usual case), reroute
  // that constraint through it.
  if (v != u && v != w && mesh_.find_edge(u, w).first != kNone) {
    unmark(u, w);
    work_.push_back({u, v, other});
    work_.push_back({v, w, other});
  }
  work_.push_back({v, piece.b, s});
  work_.push_back({piece.a, v, s});
}

}  // namespace blcore::detail
