// The merge loop of Chew 1989, section 5, step by step: each side's
// candidate (the ears of the open face closed, the illegal edges deleted),
// the pocket clipped when neither side has one, and the new cross edge.
//
// It is the engine's hot loop: every step deletes an edge of one strip or
// adds a cross edge (section 5's O(v + h)), so it costs what the merges
// rebuild. A horizontal row of points is all hull, fanned to its region's
// infinite corners, and each merge rebuilds one child's fans to the merged
// strip's corners (section 4's limits); that is why regions beside the top
// and bottom sentinels are left open (kOpen, strips.hpp). The helpers are
// members of a class local to this file, so that they are inlined into the
// loop.
#include "chew/zip.hpp"

#include <stdexcept>
#include <vector>

namespace blcore::detail::chew {

namespace {

// One run of the loop. A and B are the ends of the current base (A left,
// B right: basel runs B -> A).
class MergeLoop {
 public:
  MergeLoop(Edges& edges, const Sites& sites, int mid) : edges_(edges), S_(sites), mid_(mid) {}

  void run(int base, int top_left, int top_right) {
    int basel = base;
    for (long guard = 0;; ++guard) {
      const int A = edges_.dest(basel);
      const int B = edges_.org(basel);
      if (A == top_left && B == top_right) return;
      Candidate l = left_candidate(basel, A, B);
      Candidate r = right_candidate(basel, A, B);
      if (!l.valid && !r.valid && top_left < 0)
        return;  // open upward: the base is the upper hull's bridge
      if (!l.valid && !r.valid) clip_pockets(basel, A, B, l, r);
      // Section 5: "the candidate that corresponds to the lower of circles
      // ABC and ABD"; the new edge is the next base.
      const bool right = !l.valid ||
                         (r.valid && S_.in_circle(edges_.dest(l.edge), A, B, edges_.dest(r.edge)));
      if (right) {
        if (A == top_left && edges_.dest(r.edge) == top_right) return;
        basel = edges_.connect(r.edge, Edges::sym(basel), EdgeKind::kDelaunay);
      } else {
        if (B == top_right && edges_.dest(l.edge) == top_left) return;
        basel = edges_.connect(Edges::sym(basel), Edges::sym(l.edge), EdgeKind::kDelaunay);
      }
      if (guard > (1L << 40)) throw std::logic_error("chew: merge loop does not terminate");
    }
  }

 private:
  // A side's candidate edge (from A on the left, from B on the right) and
  // whether its far end is above the base.
  struct Candidate {
    int edge;
    bool valid;
  };

  bool on_left(int v) const { return S_.is_infinite(v) ? S_.corner(v).sx < 0 : v < mid_; }
  bool deletable(int e) const { return edges_.kind(e) == EdgeKind::kDelaunay; }
  bool valid(int e, int A, int B) const { return S_.orient(edges_.dest(e), A, B) > 0; }
  // Section 5: "we test if AC is a good candidate by examining triangle ADC
  // (if it exists)"; the face between e and its successor f counter-clockwise
  // around their origin is that triangle only if it is closed by an edge.
  // Step 1 leaves open faces where infinite vertices were removed.
  bool triangle_between(int e, int f) const {
    const int side = edges_.lnext(e);
    return edges_.dest(side) == edges_.dest(f) && edges_.lnext(side) == Edges::sym(f);
  }

  // "Let C be a candidate where AC is the next edge counterclockwise around
  // A from AB", once the A-edges shown illegal are eliminated.
  Candidate left_candidate(int basel, int A, int B) {
    Candidate c{edges_.onext(Edges::sym(basel)), false};
    c.valid = on_left(edges_.dest(c.edge)) && valid(c.edge, A, B);
    close_left_ears(c, A, B);
    if (c.valid && deletable(c.edge)) delete_left(c, A, B);
    return c;
  }

  // Not in the paper: Lemma 1 keeps finite edges only, so an edge from an
  // infinite vertex may be missing where step 1 opened the strip. If the
  // vertex Y before C along the open face is inside circle ABC (or C is
  // below AB and Y is above), it takes C's place: the ear (Y, C, A) of the
  // open face is closed.
  void close_left_ears(Candidate& c, int A, int B) {
    while (on_left(edges_.dest(c.edge))) {
      const int into_c = Edges::sym(edges_.onext(Edges::sym(c.edge)));  // Y -> C
      const int Y = edges_.org(into_c);
      const int C = edges_.dest(c.edge);
      if (!on_left(Y) || Y == A || !(S_.is_infinite(A) || S_.is_infinite(Y)) ||
          S_.orient(Y, C, A) <= 0) {
        break;
      }
      if (c.valid ? !S_.in_circle(A, B, C, Y) : S_.orient(Y, A, B) <= 0) break;
      c.edge = edges_.connect(Edges::sym(c.edge), into_c, EdgeKind::kDelaunay);
      c.valid = valid(c.edge, A, B);
    }
  }

  // Section 5 (Fig. 6): while D, the far end of the next edge around A, is
  // inside circle ABC, AC is no edge of the CDT and goes. After a deletion
  // the candidate is another edge, whose validity is tested anew; without
  // one it stands (the loop most often deletes nothing).
  void delete_left(Candidate& c, int A, int B) {
    for (bool deleted = false;;) {
      const int next = edges_.onext(c.edge);
      if (!on_left(edges_.dest(next)) || !triangle_between(c.edge, next) ||
          !S_.in_circle(A, B, edges_.dest(c.edge), edges_.dest(next))) {
        if (deleted) c.valid = valid(c.edge, A, B);
        return;
      }
      edges_.remove(c.edge);
      c.edge = next;
      deleted = true;
      if (!deletable(c.edge)) {
        c.valid = valid(c.edge, A, B);
        return;
      }
    }
  }

  // The mirror images: "Let D be a candidate where BD is the next edge
  // clockwise around B from BA".
  Candidate right_candidate(int basel, int A, int B) {
    Candidate c{edges_.oprev(basel), false};
    c.valid = !on_left(edges_.dest(c.edge)) && valid(c.edge, A, B);
    close_right_ears(c, A, B);
    if (c.valid && deletable(c.edge)) delete_right(c, A, B);
    return c;
  }

  void close_right_ears(Candidate& c, int A, int B) {
    while (!on_left(edges_.dest(c.edge))) {
      const int out_of_d = edges_.lnext(c.edge);  // D -> X
      const int X = edges_.dest(out_of_d);
      const int D = edges_.dest(c.edge);
      if (on_left(X) || X == B || !(S_.is_infinite(B) || S_.is_infinite(X)) ||
          S_.orient(B, D, X) <= 0) {
        break;
      }
      if (c.valid ? !S_.in_circle(A, B, D, X) : S_.orient(X, A, B) <= 0) break;
      c.edge = Edges::sym(edges_.connect(out_of_d, c.edge, EdgeKind::kDelaunay));
      c.valid = valid(c.edge, A, B);
    }
  }

  void delete_right(Candidate& c, int A, int B) {
    for (bool deleted = false;;) {
      const int next = edges_.oprev(c.edge);
      if (on_left(edges_.dest(next)) || !triangle_between(next, c.edge) ||
          !S_.in_circle(A, B, edges_.dest(c.edge), edges_.dest(next))) {
        if (deleted) c.valid = valid(c.edge, A, B);
        return;
      }
      edges_.remove(c.edge);
      c.edge = next;
      deleted = true;
      if (!deletable(c.edge)) {
        c.valid = valid(c.edge, A, B);
        return;
      }
    }
  }

  // Not in the paper: neither side offers a vertex above the base, so the
  // open face beyond the candidates is a pocket left by step 1 whose floor
  // is reflex. It is clipped from the infinite vertex that closes it (the
  // right side's first), and the candidates are looked for again.
  void clip_pockets(int basel, int A, int B, Candidate& l, Candidate& r) {
    if (clip_pocket(r.edge, /*right_side=*/true)) {
      r.edge = edges_.oprev(basel);
      r.valid = !on_left(edges_.dest(r.edge)) && valid(r.edge, A, B);
    } else if (clip_pocket(Edges::sym(l.edge), /*right_side=*/false)) {
      l.edge = edges_.onext(Edges::sym(basel));
      l.valid = on_left(edges_.dest(l.edge)) && valid(l.edge, A, B);
    }
    if (!l.valid && !r.valid) throw std::logic_error("chew: merge loop ran out of candidates");
  }

  // Walks the open face from `start` (whose origin is the stuck base end) and
  // closes every ear (p, q, g) whose far corner g is an infinite vertex of the
  // same strip, from g backwards, so that the base end gains an edge to g.
  // Returns true if any ear was closed. The walk stops at the other strip.
  bool clip_pocket(int start, bool right_side);

  Edges& edges_;
  const Sites& S_;
  int mid_;
};

bool MergeLoop::clip_pocket(int start, bool right_side) {
  const auto mine = [&](int v) { return on_left(v) != right_side; };
  // The face walked is left of the right side's candidate edge (ccw), or
  // right of the left side's (cw): follow lnext, or the reverse of it.
  const auto step = [&](int e) {
    return right_side ? edges_.lnext(e) : Edges::sym(edges_.onext(e));
  };
  std::vector<int> chain{start};  // edges: chain[i] runs from vertex i to i+1
  bool clipped = false;
  for (int guard = 0; guard < (1 << 20); ++guard) {
    const int e = step(chain.back());
    const int v = right_side ? edges_.dest(e) : edges_.org(e);
    if (!mine(v) || e == start) break;
    chain.push_back(e);
    if (!S_.is_infinite(v)) continue;
    // v closes the pocket: cut ears (a, b, v) backwards while convex.
    while (chain.size() >= 2) {
      const int e1 = chain[chain.size() - 2];  // a -> b (right side) or b -> a
      const int e2 = chain.back();
      const int a = right_side ? edges_.org(e1) : edges_.dest(e1);
      const int b = right_side ? edges_.dest(e1) : edges_.org(e1);
      if ((right_side ? S_.orient(a, b, v) : S_.orient(v, b, a)) <= 0) break;
      const int cut = Edges::sym(right_side ? edges_.connect(e2, e1, EdgeKind::kDelaunay)
                                            : edges_.connect(e1, e2, EdgeKind::kDelaunay));
      chain.pop_back();
      chain.back() = cut;
      clipped = true;
    }
    break;
  }
  return clipped;
}

}  // namespace

void zip(Edges& edges, const Sites& sites, int base, int top_left, int top_right, int mid) {
  MergeLoop(edges, sites, mid).run(base, top_left, top_right);
}

}  // namespace blcore::detail::chew
