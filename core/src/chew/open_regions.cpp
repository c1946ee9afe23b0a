// The regions of a merge beside the top and bottom sentinels (kOpen,
// strips.hpp; not in the paper): left open when both strips' parts there
// are open, else each open part closed first, so that step 1 and the merge
// loop take it as they take any strip's.
#include <stdexcept>
#include <vector>

#include "chew/merge.hpp"

namespace blcore::detail::chew {

void StripMerge::settle_open_regions() {
  std::vector<Rung>& rungs = s_.rungs;
  const std::vector<size_t>& to_zip = s_.to_zip;
  const size_t K = rungs.size();
  open_top_region_ = false;
  if (K >= 2 && rungs[K - 1].edge == graph_.top() && !to_zip.empty() && to_zip.back() == K - 2) {
    const Rung& t = rungs[K - 1];
    open_top_region_ = t.rec_l[kBelow] == kOpen && t.rec_r[kBelow] == kOpen;
    if (!open_top_region_) close_open_parts(false, rungs[K - 1], rungs[K - 2]);
  }
  // Over the bottom sentinel the region also needs the two parts' lower
  // tangent to stay open: found now, from the corners step 1 removes, and
  // joined in step 2.
  open_bottom_region_ = false;
  tangent_ = {-1, -1};
  if (K >= 2 && rungs[0].edge == graph_.bottom() && !to_zip.empty() && to_zip.front() == 0) {
    const Rung& s0 = rungs[0];
    if (s0.rec_l[kAbove] == kOpen && s0.rec_r[kAbove] == kOpen) {
      tangent_ = lower_tangent(rungs[1].rec_l[kBelow], rungs[1].rec_r[kBelow]);
    }
    open_bottom_region_ = tangent_.first >= 0;
    if (!open_bottom_region_) close_open_parts(true, rungs[0], rungs[1]);
  }
}

// A region beside a sentinel that does not stay open: each open part
// (kOpen) is closed. `sentinel` is the sentinel's rung, `inner` the rung on
// the region's other side, s the side of `sentinel` that faces the region
// (of `inner`: the other one).
void StripMerge::close_open_parts(bool bottom, Rung& sentinel, Rung& inner) {
  const int s = bottom ? kAbove : kBelow, t = 1 - s;
  const bool l_open = sentinel.rec_l[s] == kOpen, r_open = sentinel.rec_r[s] == kOpen;
  if ((l_open && !r_open && sentinel.rec_r[s] < 0) ||
      (r_open && !l_open && sentinel.rec_l[s] < 0)) {
    throw std::logic_error("chew: an open part beside no closed one");
  }
  if (l_open) {
    close_part(true, bottom, record(M_.left[static_cast<size_t>(inner.mi_left)], t), inner.rec_l[t],
               record(M_.left[static_cast<size_t>(sentinel.mi_left)], s), sentinel.rec_l[s]);
  }
  if (r_open) {
    close_part(false, bottom, record(M_.right[static_cast<size_t>(inner.mi_right)], t),
               inner.rec_r[t], record(M_.right[static_cast<size_t>(sentinel.mi_right)], s),
               sentinel.rec_r[s]);
  }
}

// Gives an open part (kOpen) of one strip of a merge, under the top
// sentinel or over the bottom one, the two infinite vertices of that
// sentinel it would have had closed: `outer` on the merged strip's side,
// `shared` on the shared boundary (which step 1 then removes like any
// other). The part's hull on the open side runs from near_outer to
// near_shared, the infinite vertices of the G-edge on the region's other
// side (the hull's other edges are fanned to those). `outer` is fanned to
// that whole hull and `shared` to its last vertex only: a triangulation of
// the part that the merge loop takes as it takes a strip's (it deletes what
// is not Delaunay in the merged strip). Written for the left part under the
// top; the others are its mirror images (clockwise for counter-clockwise:
// the right part under the top and the left one over the bottom; twice
// mirrored, the right one over the bottom).
void StripMerge::close_part(bool left_part, bool bottom, int near_outer, int near_shared,
                            int& outer, int& shared) {
  if (near_outer < 0 || near_shared < 0)
    throw std::logic_error("chew: an open region without its corners");
  const bool mirrored = left_part == bottom;
  // Around a vertex: turn(h) is the edge before h counter-clockwise
  // (mirrored: clockwise); `after(h, x)` puts x just after h in that order.
  const auto turn = [&](int h) { return mirrored ? edges_.onext(h) : edges_.oprev(h); };
  const auto after = [&](int h, int x) { edges_.insert_after(mirrored ? edges_.oprev(h) : h, x); };
  const int sx = left_part ? -1 : +1, sy = bottom ? -1 : +1;
  outer = b_.new_infinite(sx, sy);
  shared = b_.new_infinite(-sx, sy);
  // The hull: from the vertex next to near_outer (the last edge of its fan,
  // next to the open face) to the one next to near_shared. hull[i] runs
  // from vertex i to vertex i + 1, the last one to near_shared.
  const int start = turn(edges_.g_edge_at(near_outer));  // near_outer -> the first hull vertex
  std::vector<int>& hull = s_.hull;
  hull.clear();
  for (int e = turn(Edges::sym(start));; e = turn(Edges::sym(e))) {
    hull.push_back(e);
    if (sites_.is_infinite(edges_.dest(e))) break;
    if (hull.size() > static_cast<size_t>(graph_.vertex_count())) {
      throw std::logic_error("chew: open hull walk does not end");
    }
  }
  if (sites_.is_infinite(edges_.dest(start)) || edges_.dest(hull.back()) != near_shared) {
    throw std::logic_error("chew: an open region's hull does not end at its corners");
  }
  // The two strip-side edges, the sentinel's piece, the spoke from the last
  // hull vertex to `shared`, and the fan of `outer`.
  const int side_outer = edges_.make(near_outer, outer, EdgeKind::kBoundary);
  after(start, side_outer);
  const int side_shared = edges_.make(near_shared, shared, EdgeKind::kBoundary);
  after(turn(Edges::sym(hull.back())), side_shared);
  const int last = edges_.org(hull.back());
  const int spoke = edges_.make(last, shared, EdgeKind::kDelaunay);
  after(hull.back(), spoke);
  int prev = Edges::sym(side_outer);  // around `outer`, in turn
  for (size_t i = 0; i < hull.size(); ++i) {
    const int v = edges_.org(hull[i]);
    const int fan = edges_.make(outer, v, EdgeKind::kDelaunay);
    after(prev, fan);
    after(i + 1 < hull.size() ? hull[i] : spoke, Edges::sym(fan));
    prev = fan;
  }
  const int piece = edges_.make(outer, shared, EdgeKind::kG);
  after(prev, piece);
  after(Edges::sym(piece), Edges::sym(spoke));
  after(Edges::sym(spoke), Edges::sym(side_shared));
}

// The lower tangent of the open bottom parts of a region (Guibas and
// Stolfi's walk along both lower hulls), from the hull vertices next to the
// region's corners on the shared boundary: {ldi, rdi}, the edges whose
// origins the base joins, or {-1, -1} if it is not between finite vertices.
std::pair<int, int> StripMerge::lower_tangent(int l_corner, int r_corner) const {
  if (l_corner < 0 || r_corner < 0)
    throw std::logic_error("chew: an open region without its corners");
  const Sites& S = sites_;
  // The hull vertices next to the corners (the last edges of their fans,
  // next to the open face), and the lower hull edges from them: ldi leftward
  // with the outside on its left, rdi rightward with it on its right.
  const int s = edges_.oprev(edges_.g_edge_at(l_corner));
  const int t = edges_.onext(edges_.g_edge_at(r_corner));
  int ldi = edges_.oprev(Edges::sym(s));
  int rdi = edges_.onext(Edges::sym(t));
  // The walk may end at an infinite vertex (the part's corner on the
  // merged strip's side, as when one part is a vertex right above the
  // other's): then {-1, -1}, and the caller closes both parts instead.
  for (int guard = 0;; ++guard) {
    if (S.orient(edges_.org(rdi), edges_.org(ldi), edges_.dest(ldi)) > 0) {
      ldi = edges_.lnext(ldi);
    } else if (S.orient(edges_.org(ldi), edges_.org(rdi), edges_.dest(rdi)) < 0) {
      rdi = edges_.onext(Edges::sym(rdi));  // Rprev
    } else {
      break;
    }
    if (S.is_infinite(edges_.org(ldi)) || S.is_infinite(edges_.org(rdi))) return {-1, -1};
    if (guard > (1 << 30)) throw std::logic_error("chew: lower tangent walk does not end");
  }
  return {ldi, rdi};
}

}  // namespace blcore::detail::chew
