// Leaf strips and the merge of two adjacent strips (Chew 1989, sections 3-5).
#include "chew/strips.hpp"

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <stdexcept>

#include "chew/threads.hpp"

namespace blcore::detail::chew {

namespace {

constexpr int kAbove = 0;  // the side of a G-edge seen from above it (y = -inf)
constexpr int kBelow = 1;

int& record(Crossing& c, int side) { return side == kAbove ? c.above : c.below; }

// The top two levels of the recursion are split off (up to four
// sub-builders): enough for the cores we run on. A split below
// kSplitMinVertices is not worth a thread. 2048: a thread costs ~0.1 ms and
// 2048 vertices ~3 ms of work; on the adversarial input with m = 1000 and
// 2000 (4,000 and 8,000 vertices, under the former 8192) the build went
// from 12.3 to 5.4 ms and from 26.2 to 14.7 ms (best of 30).
constexpr int kSplitDepth = 2;
constexpr int kSplitMinVertices = 2048;
// The id ranges of the top merge's helper (merge's `aside`) are planned
// under this key, which no builder's first rank can be. It only frees ids.
constexpr int kAsideLo = -1;
// Below this many rungs the top merge strips both sides on one thread
// (~60 ns an infinite vertex, up to 4 a rung; a thread costs ~0.1 ms).
constexpr size_t kParallelStripRungs = 1024;

}  // namespace

// A G-edge crossing the shared boundary of a merge (a "rung"), with what
// the merge learns of it on either side.
struct Rung {
  int edge;
  int li = -1, ri = -1;           // index in L.right / R.left, or -1
  bool left_real = false, right_real = false;
  int piece_l[2] = {-1, -1};      // from L's infinite vertex to the left end
  int piece_r[2] = {-1, -1};      // from R's infinite vertex to the right end
  int end_l[2] = {-1, -1}, end_r[2] = {-1, -1};
  int side[2] = {-1, -1};         // the joined edge, left end -> right end
  int rec_l[2] = {-1, -1};        // L's infinite vertex on each side, or -1
  int rec_r[2] = {-1, -1};        // R's infinite vertex on each side, or -1
  bool kept[2] = {false, false};  // this side's infinite vertex moved to M
  int mi_left = -1, mi_right = -1;  // index in M.left / M.right, if it crosses there
  // A run of rungs carried over whole (see merge): L.right or R.left
  // entries run_first.. (run_count of them), just above this rung.
  int run_first = -1, run_count = 0;
};

// An infinite vertex of a leaf, counter-clockwise around its vertex v, with
// the kind of its edge from v and of the strip-side edge to the next one
// (none across the slit between the two sides of one of v's G-edges).
struct Spoke {
  int vertex;
  EdgeKind spoke;
  bool joined;
  EdgeKind join;
};

// Buffers leaf() and merge() reuse across calls (neither nests in itself).
// Members, not thread_local statics: in the shared library every use of a
// thread_local costs a __tls_get_addr call, 5% of the adversarial build.
struct StripBuilder::Scratch {
  std::vector<int> lefts, rights, spoke;   // leaf
  std::vector<Spoke> ring;                 // leaf
  std::vector<Rung> rungs;                 // merge
  std::vector<char> need_l, need_r;        // merge
  std::vector<size_t> to_zip;              // merge: regions for step 2, bottom to top
  std::vector<int> released;               // merge
  std::vector<int> removed;                // Edges::remove_all_but_g
};

// The id ranges of every builder of one recursion, planned before any
// runs (so they depend on the input only, not on the timing of threads),
// and the arrays they index.
struct StripBuilder::Arena {
  struct Ranges {
    int lo;  // the first rank of the builder (0: the top one)
    int edge_first, edge_last, slot_first, slot_last;  // slots: see Sites
  };
  std::vector<Ranges> plan;
  std::unique_ptr<Edges::Store> edges;

  const Ranges& of(int lo) const {
    for (const Ranges& r : plan) {
      if (r.lo == lo) return r;
    }
    throw std::logic_error("chew: no id ranges planned for a builder");
  }
  IdPool edge_ids(int lo) const {
    IdPool pool;
    pool.add_range(of(lo).edge_first, of(lo).edge_last);
    return pool;
  }
  IdPool infinite_slots(int lo) const {
    IdPool pool;
    pool.add_range(of(lo).slot_first, of(lo).slot_last);
    return pool;
  }

  static std::shared_ptr<Arena> plan_for(const Graph& graph, double slack);
};

std::shared_ptr<StripBuilder::Arena> StripBuilder::Arena::plan_for(const Graph& graph, double slack) {
  // Estimated ids for ranks lo..hi-1 (k ranks, e G-edge ends): 5k + 2e edge
  // ids and 2k + 2e infinite vertices (an earlier store's reserve, 10k + 4e
  // half-edges, held 1.3 times what was used), as slots, each of which
  // holds an infinite vertex of each corner (Sites), so that one corner may
  // take all of them.
  const int n = graph.vertex_count();
  auto arena = std::make_shared<Arena>();
  size_t edge_ids = 0, slots = static_cast<size_t>(Sites::first_slot(n));
  const auto plan = [&](int lo, int own_hi) {
    const double k = own_hi - lo, e = k > 0 ? graph.ends_in(lo, own_hi) : 0;
    const auto edges = static_cast<size_t>(slack * (5 * k + 2 * e)) + 16;
    const auto infinite = static_cast<size_t>(slack * (2 * k + 2 * e)) + 16;
    if (2 * (edge_ids + edges) > INT32_MAX || 4 * (slots + infinite) > INT32_MAX) {
      throw std::length_error("chew: too many edges for 32-bit ids");
    }
    arena->plan.push_back({lo, static_cast<int>(edge_ids), static_cast<int>(edge_ids + edges),
                           static_cast<int>(slots), static_cast<int>(slots + infinite)});
    edge_ids += edges;
    slots += infinite;
  };
  // The top builder, then one sub-builder for each right half build_split
  // hands to another. Each is sized for the ranks it builds leaf by leaf
  // (the left end of its range): the merges above them reuse the ids the
  // merges free (on the benchmarks none needed a fresh one).
  const auto own_end = [&](int lo, int hi, int depth) {
    for (; depth > 0 && hi - lo >= kSplitMinVertices; --depth) hi = lo + (hi - lo) / 2;
    return hi;
  };
  const auto plan_split = [&](auto& self, int lo, int hi, int depth) -> void {
    if (depth == 0 || hi - lo < kSplitMinVertices) return;
    const int mid = lo + (hi - lo) / 2;
    plan(mid, own_end(mid, hi, depth - 1));
    self(self, mid, hi, depth - 1);
    self(self, lo, mid, depth - 1);
  };
  plan(0, own_end(0, n, kSplitDepth));
  plan_split(plan_split, 0, n, kSplitDepth);
  plan(kAsideLo, kAsideLo);  // the top merge's helper: the minimum (16 of each)
  arena->edges = std::make_unique<Edges::Store>(edge_ids, 4 * slots);
  return arena;
}

StripBuilder::StripBuilder(const Graph& graph, std::span<const int> below_of,
                           std::span<const int> above_of, double slack)
    : StripBuilder(graph, below_of, above_of, Arena::plan_for(graph, slack), 0) {}

StripBuilder::StripBuilder(const StripBuilder& parent, int lo)
    : StripBuilder(parent.graph_, parent.below_of_, parent.above_of_, parent.arena_, lo) {}

StripBuilder::StripBuilder(const Graph& graph, std::span<const int> below_of,
                           std::span<const int> above_of, std::shared_ptr<Arena> arena, int lo)
    : graph_(graph),
      arena_(std::move(arena)),
      sites_(graph.sites().finite(), arena_->infinite_slots(lo)),
      edges_(*arena_->edges, arena_->edge_ids(lo)),
      below_of_(below_of),
      above_of_(above_of),
      scratch_(std::make_unique<Scratch>()) {}

StripBuilder::~StripBuilder() = default;

Strip StripBuilder::build_all() { return build_split(0, graph_.vertex_count(), kSplitDepth); }

// The same recursion as build(), with the right half of the top levels made
// by a sub-builder (its own ids, in ranges of the same arrays, so the halves
// share nothing mutable), on another thread when one is spare. The halves
// are then merged as usual.
Strip StripBuilder::build_split(int lo, int hi, int depth) {
  if (depth == 0 || hi - lo < kSplitMinVertices) return build(lo, hi);
  const int mid = lo + (hi - lo) / 2;
  StripBuilder right(*this, mid);
  Strip L{}, R{};
  run_both([&] { R = right.build_split(mid, hi, depth - 1); },
           [&] { L = build_split(lo, mid, depth - 1); });
  absorb(std::move(right));
  if (depth < kSplitDepth) return merge(std::move(L), std::move(R));
  // The top merge, with a core to spare once the halves are built.
  StripBuilder aside(*this, kAsideLo);
  return merge(std::move(L), std::move(R), &aside);
}

void StripBuilder::absorb(StripBuilder&& other) {
  sites_.absorb(std::move(other.sites_));
  edges_.absorb(std::move(other.edges_));
}

// Section 2: strips of one vertex each, merged pairwise.
Strip StripBuilder::build(int lo, int hi) {
  if (hi - lo == 1) return leaf(lo);
  if (hi - lo == 2 && pairs_up(lo)) return pair(lo);
  const int mid = lo + (hi - lo) / 2;
  Strip L = build(lo, mid);
  Strip R = build(mid, hi);
  return merge(std::move(L), std::move(R));
}

// Section 3: a strip with one vertex v has one region, bounded by the
// G-edges immediately below and above v. Its CDT is the fan from v to the
// infinite vertices around it: where those edges and v's own G-edges cross
// the strip sides, plus the sides themselves between consecutive crossings.
Strip StripBuilder::leaf(int v) {
  Strip s{v, v + 1, {}, {}};
  edges_.note_new_vertex(v);
  std::vector<int>& lefts = scratch_->lefts;
  std::vector<int>& rights = scratch_->rights;
  lefts.clear();
  rights.clear();
  for (int g : graph_.incident(v)) (graph_.edge(g).hi == v ? lefts : rights).push_back(g);
  const auto by_height = [&](int g, int h) { return graph_.below(g, h); };
  std::sort(lefts.begin(), lefts.end(), by_height);
  std::sort(rights.begin(), rights.end(), by_height);
  // Open (kOpen) upward: no G-edge of its own, and the top sentinel above;
  // else downward: no G-edge of its own, and the bottom sentinel below.
  const bool alone = lefts.empty() && rights.empty();
  const bool open_top = alone && above_of_[static_cast<size_t>(v)] == graph_.top();
  const bool open_bottom = alone && !open_top && below_of_[static_cast<size_t>(v)] == graph_.bottom();
  const auto fill_side = [&](std::vector<Crossing>& side, int sx, const std::vector<int>& own) {
    side.reserve(own.size() + 2);  // one allocation, not one per growth
    side.push_back({below_of_[static_cast<size_t>(v)], open_bottom ? kOpen : new_infinite(sx, -1), -1});
    for (int g : own) side.push_back({g, new_infinite(sx, -1), new_infinite(sx, +1)});
    side.push_back({above_of_[static_cast<size_t>(v)], -1, open_top ? kOpen : new_infinite(sx, +1)});
  };
  fill_side(s.left, -1, lefts);
  fill_side(s.right, +1, rights);

  // The infinite vertices counter-clockwise around v.
  std::vector<Spoke>& ring = scratch_->ring;
  ring.clear();
  if (!open_bottom) ring.push_back({s.right.front().above, EdgeKind::kDelaunay, !open_top, EdgeKind::kBoundary});
  for (size_t i = 1; i + 1 < s.right.size(); ++i) {
    ring.push_back({s.right[i].below, EdgeKind::kG, false, EdgeKind::kBoundary});
    ring.push_back({s.right[i].above, EdgeKind::kG, true, EdgeKind::kBoundary});
  }
  if (!open_top) {
    ring.push_back({s.right.back().below, EdgeKind::kDelaunay, true, EdgeKind::kG});
    ring.push_back({s.left.back().below, EdgeKind::kDelaunay, !open_bottom, EdgeKind::kBoundary});
  }
  for (size_t i = s.left.size() - 2; i >= 1; --i) {
    ring.push_back({s.left[i].above, EdgeKind::kG, false, EdgeKind::kBoundary});
    ring.push_back({s.left[i].below, EdgeKind::kG, true, EdgeKind::kBoundary});
  }
  if (!open_bottom) ring.push_back({s.left.front().above, EdgeKind::kDelaunay, true, EdgeKind::kG});

  const size_t n = ring.size();
  std::vector<int>& spoke = scratch_->spoke;
  spoke.assign(n, -1);
  for (size_t i = 0; i < n; ++i) {
    spoke[i] = edges_.make(v, ring[i].vertex, ring[i].spoke);
    if (i > 0) edges_.insert_after(spoke[i - 1], spoke[i]);
  }
  for (size_t i = 0; i < n; ++i) {
    if (!ring[i].joined) continue;
    const size_t j = (i + 1) % n;
    const int c = edges_.make(ring[i].vertex, ring[j].vertex, ring[i].join);
    // Triangle (v, ring[i], ring[j]) is counter-clockwise: around ring[i]
    // the side edge comes just before the spoke, around ring[j] just after.
    edges_.insert_after(edges_.oprev(Edges::sym(spoke[i])), c);
    edges_.insert_after(Edges::sym(spoke[j]), Edges::sym(c));
  }
  return s;
}

// Vertices v and v + 1 have no G-edge of their own and lie in one region
// (below_of and above_of agree), so that their merge has two rungs and
// one region to zip.
bool StripBuilder::pairs_up(int v) const {
  const auto i = static_cast<size_t>(v);
  return graph_.incident(v).empty() && graph_.incident(v + 1).empty() && below_of_[i] == below_of_[i + 1] &&
         above_of_[i] == above_of_[i + 1];
}

// merge(leaf(v), leaf(v + 1)) for a pair that pairs_up, without making and
// then stripping the four infinite vertices of the shared side: what step
// 1 would leave is made directly, and the merge loop closes it. That is
// each vertex's spokes to its outer corners, the outer sides, and the
// G-edges below and above joined across:
//
//      LA ------------------- RA      (the G-edge above; LA at (-W, W^3))
//      | \                  / |
//      |  v                 w  |      open between v and w
//      | /                   \ |
//      LB ------------------- RB      (the G-edge below; LB at (-W, -W^2))
//
// Rings, counter-clockwise (section 4's limit positions): around LB: RB, v,
// LA; around LA: LB, v, RA; around RB: RA, w, LB; around RA: LA, w, RB.
// On uniform_1e6 (no G-edges) a pair took 0.43 us against 0.77 us for two
// leaves and their merge (timed per call): 81 ms of each thread's 860.
// Under the top sentinel (kOpen) LA and RA are not made: the merge loop
// runs from the G-edge below up to the edge v-w, the upper hull.
Strip StripBuilder::pair(int v) {
  const int w = v + 1;
  edges_.note_new_vertex(v);
  edges_.note_new_vertex(w);
  const int below = below_of_[static_cast<size_t>(v)], above = above_of_[static_cast<size_t>(v)];
  const auto ring = [&](std::initializer_list<int> ccw) {
    for (auto h = ccw.begin(); h + 1 != ccw.end(); ++h) edges_.insert_after(*h, *(h + 1));
  };
  if (above == graph_.top()) {  // open upward (kOpen): the same without LA, RA
    const int LB = new_infinite(-1, -1), RB = new_infinite(+1, -1);
    Strip s{v, w + 1, {{below, LB, -1}, {above, -1, kOpen}}, {{below, RB, -1}, {above, -1, kOpen}}};
    const int v_down = edges_.make(v, LB, EdgeKind::kDelaunay), w_down = edges_.make(w, RB, EdgeKind::kDelaunay);
    const int g_below = edges_.make(LB, RB, EdgeKind::kG);
    ring({g_below, Edges::sym(v_down)});
    ring({Edges::sym(w_down), Edges::sym(g_below)});
    zip(Edges::sym(g_below), -1, -1, w);
    return s;
  }
  // Open downward (kOpen): without LB, RB, from the edge w-v up, which is
  // then the lower hull (not so for w right above v: the hull is LA, v, RA).
  if (below == graph_.bottom() && sites_.point(v).x != sites_.point(w).x) {
    const int LA = new_infinite(-1, +1), RA = new_infinite(+1, +1);
    Strip s{v, w + 1, {{below, kOpen, -1}, {above, -1, LA}}, {{below, kOpen, -1}, {above, -1, RA}}};
    const int v_up = edges_.make(v, LA, EdgeKind::kDelaunay), w_up = edges_.make(w, RA, EdgeKind::kDelaunay);
    const int g_above = edges_.make(LA, RA, EdgeKind::kG);
    const int base = edges_.make(w, v, EdgeKind::kDelaunay);
    ring({Edges::sym(base), v_up});
    ring({w_up, base});
    ring({Edges::sym(v_up), g_above});
    ring({Edges::sym(g_above), Edges::sym(w_up)});
    zip(base, LA, RA, w);
    return s;
  }
  const int LB = new_infinite(-1, -1), LA = new_infinite(-1, +1);
  const int RB = new_infinite(+1, -1), RA = new_infinite(+1, +1);
  Strip s{v, w + 1, {{below, LB, -1}, {above, -1, LA}}, {{below, RB, -1}, {above, -1, RA}}};
  const int v_up = edges_.make(v, LA, EdgeKind::kDelaunay), v_down = edges_.make(v, LB, EdgeKind::kDelaunay);
  const int w_down = edges_.make(w, RB, EdgeKind::kDelaunay), w_up = edges_.make(w, RA, EdgeKind::kDelaunay);
  const int left = edges_.make(LA, LB, EdgeKind::kBoundary), right = edges_.make(RB, RA, EdgeKind::kBoundary);
  const int g_below = edges_.make(LB, RB, EdgeKind::kG), g_above = edges_.make(LA, RA, EdgeKind::kG);
  ring({v_up, v_down});
  ring({w_down, w_up});
  ring({g_below, Edges::sym(v_down), Edges::sym(left)});
  ring({left, Edges::sym(v_up), g_above});
  ring({right, Edges::sym(w_down), Edges::sym(g_below)});
  ring({Edges::sym(g_above), Edges::sym(w_up), Edges::sym(right)});
  zip(Edges::sym(g_below), LA, RA, w);
  return s;
}

int StripBuilder::g_edge_at(int vertex) const {
  const int first = edges_.out_of(vertex);
  if (first < 0) throw std::logic_error("chew: infinite vertex without edges");
  int e = first;
  do {
    if (edges_.kind(e) == EdgeKind::kG) return e;
    e = edges_.onext(e);
  } while (e != first);
  throw std::logic_error("chew: infinite vertex without its G-edge");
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
void StripBuilder::close_part(bool left_part, bool bottom, int near_outer, int near_shared, int& outer,
                              int& shared) {
  if (near_outer < 0 || near_shared < 0) throw std::logic_error("chew: an open region without its corners");
  const bool mirrored = left_part == bottom;
  // Around a vertex: turn(h) is the edge before h counter-clockwise
  // (mirrored: clockwise); `after(h, x)` puts x just after h in that order.
  const auto turn = [&](int h) { return mirrored ? edges_.onext(h) : edges_.oprev(h); };
  const auto after = [&](int h, int x) { edges_.insert_after(mirrored ? edges_.oprev(h) : h, x); };
  const int sx = left_part ? -1 : +1, sy = bottom ? -1 : +1;
  outer = new_infinite(sx, sy);
  shared = new_infinite(-sx, sy);
  // The hull: from the vertex next to near_outer (the last edge of its fan,
  // next to the open face) to the one next to near_shared. hull[i] runs
  // from vertex i to vertex i + 1, the last one to near_shared.
  const int start = turn(g_edge_at(near_outer));  // near_outer -> the first hull vertex
  std::vector<int>& hull = scratch_->spoke;
  hull.clear();
  for (int e = turn(Edges::sym(start));; e = turn(Edges::sym(e))) {
    hull.push_back(e);
    if (sites_.is_infinite(edges_.dest(e))) break;
    if (hull.size() > static_cast<size_t>(graph_.vertex_count())) throw std::logic_error("chew: open hull walk does not end");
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

std::pair<int, int> StripBuilder::lower_tangent(int l_corner, int r_corner) const {
  if (l_corner < 0 || r_corner < 0) throw std::logic_error("chew: an open region without its corners");
  const Sites& S = sites_;
  // The hull vertices next to the corners (the last edges of their fans,
  // next to the open face), and the lower hull edges from them: ldi leftward
  // with the outside on its left, rdi rightward with it on its right.
  const int s = edges_.oprev(g_edge_at(l_corner));
  const int t = edges_.onext(g_edge_at(r_corner));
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

// Section 5. Step 1 removes the infinite vertices on the shared boundary and
// joins the pieces of each G-edge crossing it; step 2 runs the merge loop in
// each region between consecutive crossing G-edges ("rungs").
Strip StripBuilder::merge(Strip&& L, Strip&& R, StripBuilder* aside) {
  const int mid = R.lo;

  std::vector<Rung>& rungs = scratch_->rungs;
  rungs.clear();
  // At most one a crossing of the two sides; reserved once, the rungs of
  // the top merge (16k at m = 16,000, 92 bytes each) were copied through
  // every doubling of the scratch, with the page faults of each.
  rungs.reserve(L.right.size() + R.left.size());
  // The rungs bottom to top: L.right and R.left merged by height.
  size_t i = 0, j = 0;
  const auto next_rung = [&](Rung& r) {
    if (i == L.right.size() && j == R.left.size()) return false;
    r = Rung{};
    if (j == R.left.size() ||
        (i < L.right.size() && L.right[i].edge != R.left[j].edge &&
         graph_.below(L.right[i].edge, R.left[j].edge))) {
      r.edge = L.right[i].edge;
      r.li = static_cast<int>(i++);
    } else if (i == L.right.size() || L.right[i].edge != R.left[j].edge) {
      r.edge = R.left[j].edge;
      r.ri = static_cast<int>(j++);
    } else {
      r.edge = L.right[i].edge;
      r.li = static_cast<int>(i++);
      r.ri = static_cast<int>(j++);
    }
    const GEdge& e = graph_.edge(r.edge);
    r.left_real = e.lo >= L.lo;
    r.right_real = e.hi < R.hi;
    for (int s : {kAbove, kBelow}) {
      if (r.li >= 0) r.rec_l[s] = record(L.right[static_cast<size_t>(r.li)], s);
      if (r.ri >= 0) r.rec_r[s] = record(R.left[static_cast<size_t>(r.ri)], s);
    }
    return true;
  };
  // Not in the paper: a rung is carried over whole when it and both its
  // neighbours are one strip's alone (an end in that strip, crossing the
  // other one entirely) and the two regions beside it hold infinite
  // vertices of that strip only. Both regions would be moved (move_region
  // below: the other strip has no vertex between such rungs, or it would
  // track them), and moving them only copies the rung's crossing, with its
  // two infinite vertices, to the merged strip's far side. The copy is all
  // that is done; the region from the rung below the run to the one above
  // is moved as one. On adversarial_16000 (each strip's nested segment
  // ends cross the strip next to it) it took each half's merges from 206k
  // rung records to 107k, the nested ends' share from O(n log n) to O(n).
  // The time it saves is small (the call's instructions fell by 0.2%,
  // callgrind; the median of 30 fresh processes by ~0.6 ms, within the
  // noise): what a merge spends beside its merge loop is mostly step 1's
  // stripping of infinite vertices, not the rung records.
  enum class Alone { kNo, kLeft, kRight };
  const auto alone = [](const Rung& r) {
    if (r.li >= 0 && r.ri < 0 && r.left_real && !r.right_real) return Alone::kLeft;
    if (r.ri >= 0 && r.li < 0 && r.right_real && !r.left_real) return Alone::kRight;
    return Alone::kNo;
  };
  const auto recs = [](const Rung& r, Alone a) { return a == Alone::kLeft ? r.rec_l : r.rec_r; };
  size_t carried = 0;
  {
    Rung seen[3];  // the rung before, this one and the next one, in turn
    int at = 1;      // this one's slot (the slots rotate: a Rung is 92 bytes)
    bool have_before = false, have = next_rung(seen[1]), have_after = have && next_rung(seen[2]);
    while (have) {
      const Rung& before = seen[(at + 2) % 3];
      const Rung& r = seen[at];
      const Rung& after = seen[(at + 1) % 3];
      const Alone a = have_before && have_after ? alone(r) : Alone::kNo;
      if (a != Alone::kNo && alone(before) == a && alone(after) == a && recs(before, a)[kAbove] >= 0 &&
          recs(r, a)[kBelow] >= 0 && recs(r, a)[kAbove] >= 0 && recs(after, a)[kBelow] >= 0) {
        Rung& holder = rungs.back();  // the run's first rung: `before` or the one before the run
        if (holder.run_count++ == 0) holder.run_first = a == Alone::kLeft ? r.li : r.ri;
        ++carried;
      } else {
        rungs.push_back(r);
      }
      at = (at + 1) % 3;  // the one before is this one; the slot it held is the next one's
      have_before = true;
      have = have_after;
      if (have) have_after = next_rung(seen[(at + 1) % 3]);
    }
  }

  // The merged strip's sides: each old outer side plus the rungs that cross
  // it and that the old strip did not track (they crossed an empty region),
  // merged by height (all of them cross the old outer side); each rung that
  // crosses learns its index there.
  const auto merged_side = [&](std::vector<Crossing>& old, bool left, int Rung::*index) {
    const auto crosses = [&](const Rung& r) {
      return !(left ? r.left_real : r.right_real);
    };
    // The runs carried to this side: R.left's (to M.left) or L.right's.
    const std::vector<Crossing>& source = left ? R.left : L.right;
    const auto carries = [&](const Rung& r) { return r.run_count > 0 && (r.ri >= 0) == left; };
    // Most often every crossing rung is tracked already: then the old side
    // is the merged one, and `out` is only started at the first rung new to
    // it (with the old entries below, so the indices given so far hold).
    std::vector<Crossing> out;
    bool adds = false;
    size_t i = 0;
    const auto start_adding = [&] {  // out becomes old's entries below i
      if (adds) return;
      adds = true;
      out.reserve(old.size() + rungs.size() + carried);
      out.assign(old.begin(), old.begin() + static_cast<std::ptrdiff_t>(i));
    };
    for (Rung& r : rungs) {
      if (!crosses(r)) continue;
      for (; i < old.size() && graph_.below(old[i].edge, r.edge); ++i) {
        if (adds) out.push_back(old[i]);
      }
      const bool tracked = i < old.size() && old[i].edge == r.edge;
      if (!tracked) start_adding();
      if (adds) out.push_back(tracked ? old[i] : Crossing{r.edge});
      r.*index = static_cast<int>(adds ? out.size() - 1 : i);
      if (tracked) ++i;
      if (carries(r)) {
        start_adding();
        const auto first = source.begin() + r.run_first;
        out.insert(out.end(), first, first + r.run_count);
        // The old side has nothing between the run's rungs (see above).
        if (i < old.size() && graph_.below(old[i].edge, out.back().edge)) {
          throw std::logic_error("chew: a carried run is not consecutive on the merged side");
        }
      }
    }
    if (!adds) return std::move(old);
    out.insert(out.end(), old.begin() + static_cast<std::ptrdiff_t>(i), old.end());
    return out;
  };
  Strip M{L.lo, R.hi, merged_side(L.left, true, &Rung::mi_left),
          merged_side(R.right, false, &Rung::mi_right)};

  const size_t K = rungs.size();
  // A region between rungs k and k+1 needs the merge loop if either strip
  // has a vertex there; a strip has one iff one of the rungs has an end in
  // it or the strip's triangulation reaches the rung from that region.
  std::vector<char>& need_l = scratch_->need_l;
  std::vector<char>& need_r = scratch_->need_r;
  std::vector<size_t>& to_zip = scratch_->to_zip;  // regions for step 2, bottom to top
  need_l.assign(K, 0);
  need_r.assign(K, 0);
  to_zip.clear();
  to_zip.reserve(K);

  // A region only one strip has vertices in is already triangulated there:
  // its infinite vertices on the shared boundary sit at the same corners as
  // those the merged strip needs on its outer side (an infinite vertex is
  // nothing but its corner, section 4), and the other strip adds no vertex
  // and no G-edge between the two rungs, so the merge loop would rebuild the
  // same triangles. Those two infinite vertices move to the merged strip's
  // outer side with their edges, and the region is left as it is.
  const auto move_region = [&](Rung& a, Rung& b, int (Rung::*rec)[2], std::vector<Crossing>& outer,
                               int Rung::*outer_index) {
    int& up = outer[static_cast<size_t>(a.*outer_index)].above;
    int& down = outer[static_cast<size_t>(b.*outer_index)].below;
    if (up != -1 || down != -1) throw std::logic_error("chew: moved region's outer side is taken");
    up = (a.*rec)[kAbove];
    down = (b.*rec)[kBelow];
    // Off the shared boundary: step 1, which goes by the rungs' records,
    // must neither strip nor release them.
    (a.*rec)[kAbove] = -1;
    (b.*rec)[kBelow] = -1;
    a.kept[kAbove] = true;
    b.kept[kBelow] = true;
  };
  // One pass: a region's need reads records that the moves of the regions
  // before it do not touch (a move clears the above side of its lower rung
  // and the below side of its upper one).
  for (size_t k = 0; k + 1 < K; ++k) {
    Rung& a = rungs[k];
    Rung& b = rungs[k + 1];
    // (An open region's kOpen record moves like an infinite vertex.)
    need_l[k] = a.left_real || b.left_real || a.rec_l[kAbove] != -1 || b.rec_l[kBelow] != -1;
    need_r[k] = a.right_real || b.right_real || a.rec_r[kAbove] != -1 || b.rec_r[kBelow] != -1;
    if (need_l[k] && !need_r[k] && a.rec_l[kAbove] != -1 && b.rec_l[kBelow] != -1) {
      move_region(a, b, &Rung::rec_l, M.right, &Rung::mi_right);
    } else if (need_r[k] && !need_l[k] && a.rec_r[kAbove] != -1 && b.rec_r[kBelow] != -1) {
      move_region(a, b, &Rung::rec_r, M.left, &Rung::mi_left);
    } else if (need_l[k] || need_r[k]) {
      to_zip.push_back(k);
    }
  }

  // A region beside a sentinel stays open in M if both strips' parts there
  // are open (kOpen); else each open part is closed first. `sentinel` is
  // the sentinel's rung, `inner` the rung on the region's other side, s the
  // side of `sentinel` that faces the region (of `inner`: the other one).
  const auto close_open_parts = [&](bool bottom, Rung& sentinel, Rung& inner) {
    const int s = bottom ? kAbove : kBelow, t = 1 - s;
    const bool l_open = sentinel.rec_l[s] == kOpen, r_open = sentinel.rec_r[s] == kOpen;
    if ((l_open && !r_open && sentinel.rec_r[s] < 0) || (r_open && !l_open && sentinel.rec_l[s] < 0)) {
      throw std::logic_error("chew: an open part beside no closed one");
    }
    if (l_open) {
      close_part(true, bottom, record(M.left[static_cast<size_t>(inner.mi_left)], t), inner.rec_l[t],
                 record(M.left[static_cast<size_t>(sentinel.mi_left)], s), sentinel.rec_l[s]);
    }
    if (r_open) {
      close_part(false, bottom, record(M.right[static_cast<size_t>(inner.mi_right)], t), inner.rec_r[t],
                 record(M.right[static_cast<size_t>(sentinel.mi_right)], s), sentinel.rec_r[s]);
    }
  };
  bool open_top_region = false;
  if (K >= 2 && rungs[K - 1].edge == graph_.top() && !to_zip.empty() && to_zip.back() == K - 2) {
    const Rung& t = rungs[K - 1];
    open_top_region = t.rec_l[kBelow] == kOpen && t.rec_r[kBelow] == kOpen;
    if (!open_top_region) close_open_parts(false, rungs[K - 1], rungs[K - 2]);
  }
  // Over the bottom sentinel the region also needs the two parts' lower
  // tangent to stay open: found now, from the corners step 1 removes, and
  // joined in step 2.
  bool open_bottom_region = false;
  std::pair<int, int> tangent{-1, -1};
  if (K >= 2 && rungs[0].edge == graph_.bottom() && !to_zip.empty() && to_zip.front() == 0) {
    const Rung& s0 = rungs[0];
    if (s0.rec_l[kAbove] == kOpen && s0.rec_r[kAbove] == kOpen) {
      tangent = lower_tangent(rungs[1].rec_l[kBelow], rungs[1].rec_r[kBelow]);
    }
    open_bottom_region = tangent.first >= 0;
    if (!open_bottom_region) close_open_parts(true, rungs[0], rungs[1]);
  }

  // Step 1, first half: the infinite vertices on the shared boundary (those
  // not moved: every one is a record of exactly one rung) keep only their
  // G-edge pieces, so finding the piece is one step. Stripping one never
  // touches another's piece: only edges that are not G-edges go.
  const auto strip = [&](StripBuilder& b, Rung& r, int s, int (Rung::*rec)[2], int (Rung::*piece)[2]) {
    const int v = (r.*rec)[s];
    if (v < 0) return;
    b.edges_.remove_all_but_g(v, b.scratch_->removed);
    (r.*piece)[s] = b.g_edge_at(v);
  };
  if (aside == nullptr) {
    // Rung by rung, both sides: stripping all of one side first (as the top
    // merge does, below) measured slower in the other merges (terrain_1e6
    // median 1.08 -> 1.13 s, 6 alternating runs; adversarial_16000 +1.6 ms).
    // Not traced; likely the order of the freed ids, which the merge loop
    // reuses last-freed first.
    for (Rung& r : rungs) {
      for (int s : {kAbove, kBelow}) {
        strip(*this, r, s, &Rung::rec_l, &Rung::piece_l);
        strip(*this, r, s, &Rung::rec_r, &Rung::piece_r);
      }
    }
  } else {
    // Until the pieces are joined, L's and R's triangulations share no
    // edge and no vertex: L's side is stripped here and R's by `aside`
    // (its own free ids, so the two share nothing mutable), on another core
    // when there is one and enough to strip. On adversarial_16000 the top
    // merge strips 64k infinite vertices, ~4 ms on one core.
    // The infinite vertices are scattered in memory: each one's out entry
    // is fetched kFar rungs ahead and its first half-edge kNear ahead.
    const auto strip_side = [&](StripBuilder& b, int (Rung::*rec)[2], int (Rung::*piece)[2]) {
      constexpr size_t kFar = 16, kNear = 8;
      for (size_t k = 0; k < rungs.size(); ++k) {
        for (int s : {kAbove, kBelow}) {
          if (k + kFar < rungs.size() && (rungs[k + kFar].*rec)[s] >= 0) {
            b.edges_.prefetch_out((rungs[k + kFar].*rec)[s]);
          }
          if (k + kNear < rungs.size() && (rungs[k + kNear].*rec)[s] >= 0) {
            b.edges_.prefetch_ring((rungs[k + kNear].*rec)[s]);
          }
        }
        for (int s : {kAbove, kBelow}) strip(b, rungs[k], s, rec, piece);
      }
    };
    run_both([&] { strip_side(*aside, &Rung::rec_r, &Rung::piece_r); },
             [&] { strip_side(*this, &Rung::rec_l, &Rung::piece_l); }, rungs.size() >= kParallelStripRungs);
    absorb(std::move(*aside));  // its freed ids, for the joins and the merge loop
  }

  // Step 1, second half: join the pieces of each rung.
  const auto end_at = [&](std::vector<Crossing>& side, int index, int sx, int s) {
    int& v = record(side[static_cast<size_t>(index)], s);
    if (v == kOpen) throw std::logic_error("chew: an open region's side reached the joins");
    if (v < 0) v = new_infinite(sx, s == kAbove ? -1 : +1);
    return v;
  };
  const auto left_end = [&](Rung& r, int s) {
    return r.left_real ? graph_.edge(r.edge).lo : end_at(M.left, r.mi_left, -1, s);
  };
  const auto right_end = [&](Rung& r, int s) {
    return r.right_real ? graph_.edge(r.edge).hi : end_at(M.right, r.mi_right, +1, s);
  };
  std::vector<int>& released = scratch_->released;
  released.clear();
  released.reserve(4 * rungs.size());  // up to four infinite vertices a rung
  for (size_t k = 0; k < K; ++k) {
    if (open_top_region && k + 1 == K) break;  // an open sentinel: nothing to join
    if (open_bottom_region && k == 0) continue;
    Rung& r = rungs[k];
    const bool needed[2] = {k + 1 < K && (need_l[k] || need_r[k]),
                            k > 0 && (need_l[k - 1] || need_r[k - 1])};
    const bool has_pieces = r.rec_l[kAbove] >= 0 || r.rec_l[kBelow] >= 0 ||
                            r.rec_r[kAbove] >= 0 || r.rec_r[kBelow] >= 0;
    // Nothing to join, remove or release (most rungs of moved regions).
    if (!has_pieces && !(needed[kAbove] && !r.kept[kAbove]) && !(needed[kBelow] && !r.kept[kBelow])) {
      continue;
    }
    const bool single = r.left_real && r.right_real;  // one edge, both sides
    for (int s : {kAbove, kBelow}) {
      if (r.kept[s]) continue;  // its region was moved whole
      if (!needed[s] || (single && s == kBelow && needed[kAbove])) {
        if (r.piece_l[s] >= 0) edges_.remove(r.piece_l[s]);
        if (r.piece_r[s] >= 0) edges_.remove(r.piece_r[s]);
        continue;
      }
      const int a = r.end_l[s] = left_end(r, s);
      const int b = r.end_r[s] = right_end(r, s);
      const int hl = r.piece_l[s], hr = r.piece_r[s];
      if (hl >= 0) {  // hl runs from L's infinite vertex to a: re-anchor it at b
        edges_.detach(hl);
        edges_.set_org(hl, b);
        if (hr >= 0) {
          edges_.insert_after(Edges::sym(hr), hl);
          edges_.remove(hr);
        }
        r.side[s] = Edges::sym(hl);
      } else if (hr >= 0) {
        edges_.detach(hr);
        edges_.set_org(hr, a);
        r.side[s] = hr;
      } else {
        r.side[s] = edges_.make(a, b, EdgeKind::kG);
      }
    }
    if (single) {
      const int s = r.side[kAbove] >= 0 ? kAbove : kBelow;
      r.side[1 - s] = r.side[s];
      r.end_l[1 - s] = r.end_l[s];
      r.end_r[1 - s] = r.end_r[s];
    }
    for (int v : {r.rec_l[kAbove], r.rec_l[kBelow], r.rec_r[kAbove], r.rec_r[kBelow]}) {
      if (v >= 0) released.push_back(v);
    }
  }
  // Released once every rung is joined, so that no new infinite vertex of
  // this merge reuses one.
  for (int v : released) {
    if (edges_.out_of(v) >= 0) throw std::logic_error("chew: boundary vertex kept an edge");
    sites_.release(v);
  }

  // Step 2, region by region, bottom to top. Where one strip has no vertex
  // in the region, its side of the region is the strip side between the two
  // rungs' infinite vertices.
  for (const size_t k : to_zip) {
    Rung& a = rungs[k];
    Rung& b = rungs[k + 1];
    if (!need_l[k]) {
      const int c = edges_.make(a.end_l[kAbove], b.end_l[kBelow], EdgeKind::kBoundary);
      edges_.insert_after(a.side[kAbove], c);
      edges_.insert_after(b.side[kBelow], Edges::sym(c));
    }
    if (!need_r[k]) {
      const int c = edges_.make(a.end_r[kAbove], b.end_r[kBelow], EdgeKind::kBoundary);
      edges_.insert_after(Edges::sym(a.side[kAbove]), c);
      edges_.insert_after(Edges::sym(b.side[kBelow]), Edges::sym(c));
    }
    const int base = open_bottom_region && k == 0
                         ? edges_.connect(Edges::sym(tangent.second), tangent.first, EdgeKind::kDelaunay)
                         : Edges::sym(a.side[kAbove]);
    zip(base, b.end_l[kBelow], b.end_r[kBelow], mid);
  }

  return M;
}

// Walks the open face from `start` (whose origin is the stuck base end) and
// closes every ear (p, q, g) whose far corner g is an infinite vertex of the
// same strip, from g backwards, so that the base end gains an edge to g.
// Returns true if any ear was closed. The walk stops at the other strip.
bool StripBuilder::clip_pocket(int start, bool right_side, int mid) {
  const Sites& S = sites_;
  const auto mine = [&](int v) {
    const bool left = S.is_infinite(v) ? S.corner(v).sx < 0 : v < mid;
    return left != right_side;
  };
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
    if (!S.is_infinite(v)) continue;
    // v closes the pocket: cut ears (a, b, v) backwards while convex.
    while (chain.size() >= 2) {
      const int e1 = chain[chain.size() - 2];  // a -> b (right side) or b -> a
      const int e2 = chain.back();
      const int a = right_side ? edges_.org(e1) : edges_.dest(e1);
      const int b = right_side ? edges_.dest(e1) : edges_.org(e1);
      if ((right_side ? S.orient(a, b, v) : S.orient(v, b, a)) <= 0) break;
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

// The merge loop of section 5 (Lee and Schachter's, as written by Guibas
// and Stolfi), from `base` (right end -> left end) up to the edge
// top_left-top_right, which exists already. G-edges and strip-side edges
// are never deleted: they are "automatically considered a good candidate".
//
// What it costs (counted with an instrumented build): on adversarial_16000
// this loop is about half of the engine's instructions (callgrind, 551M
// of ~1.0G). Its steps per point are 14 on
// uniform_1e6 (vertical strips only: thin strips share long boundaries)
// and 7.5 on terrain_1e6. adversarial_16000 took 710k steps for 64k
// points, 482k of them for the two point rows. Why, as section 4's limits
// give it (derived, not traced): a horizontal row is all hull, fanned to
// its region's infinite corners, and each merge rebuilds one child's fans
// to the merged strip's corners. Steps whose new edge
// ended at an infinite vertex of the enclosing rectangle's sentinels: 28%
// of the adversarial steps, 22% on uniform, 2.5% on terrain. Leaving the
// regions beside the sentinels open (kOpen) took the steps counted per
// candidate choice on adversarial_16000 from 760k to 638k (the top) and to
// 518k (the bottom too), and the process's instructions from 1,605M to
// 1,475M (callgrind; the engine's part is ~1.0G); on uniform_1e6, which has
// no G-edge and so opens only the top, from 14.0M to 12.1M steps, and its
// build from 0.83-0.89 to 0.75-0.78 s. On adversarial_16000 the median of
// 30 fresh processes (alternating, the package imported from source) went
// from 53.5 to 48.5 ms.
void StripBuilder::zip(int base, int top_left, int top_right, int mid) {
  const Sites& S = sites_;
  const auto on_left = [&](int v) {
    return S.is_infinite(v) ? S.corner(v).sx < 0 : v < mid;
  };
  const auto deletable = [&](int e) { return edges_.kind(e) == EdgeKind::kDelaunay; };
  // Section 5: "we test if AC is a good candidate by examining triangle ADC
  // (if it exists)"; the face between e and its successor f counter-clockwise
  // around their origin is that triangle only if it is closed by an edge.
  // Step 1 leaves open faces where infinite vertices were removed.
  const auto triangle_between = [&](int e, int f) {
    const int side = edges_.lnext(e);
    return edges_.dest(side) == edges_.dest(f) && edges_.lnext(side) == Edges::sym(f);
  };
  int basel = base;
  for (long guard = 0;; ++guard) {
    const int A = edges_.dest(basel);
    const int B = edges_.org(basel);
    if (A == top_left && B == top_right) return;
    const auto valid = [&](int e) { return S.orient(edges_.dest(e), A, B) > 0; };

    int lcand = edges_.onext(Edges::sym(basel));
    bool lvalid = on_left(edges_.dest(lcand)) && valid(lcand);
    // Lemma 1 keeps finite edges only: an edge from an infinite vertex may be
    // missing where step 1 opened the strip. If the vertex before C along the
    // open face is inside circle ABC (or C is below AB and it is above), it
    // takes C's place: the ear (Y, C, A) of the open face is closed.
    while (on_left(edges_.dest(lcand))) {
      const int into_c = Edges::sym(edges_.onext(Edges::sym(lcand)));  // Y -> C
      const int Y = edges_.org(into_c);
      const int C = edges_.dest(lcand);
      if (!on_left(Y) || Y == A || !(S.is_infinite(A) || S.is_infinite(Y)) ||
          S.orient(Y, C, A) <= 0) {
        break;
      }
      if (lvalid ? !S.in_circle(A, B, C, Y) : S.orient(Y, A, B) <= 0) break;
      lcand = edges_.connect(Edges::sym(lcand), into_c, EdgeKind::kDelaunay);
      lvalid = valid(lcand);
    }
    // After a deletion the candidate is another edge, whose validity is
    // tested anew; without one it stands (one orientation test saved: the
    // loop most often deletes nothing).
    if (lvalid && deletable(lcand)) {
      for (bool deleted = false;;) {
        const int next = edges_.onext(lcand);
        if (!on_left(edges_.dest(next)) || !triangle_between(lcand, next) ||
            !S.in_circle(A, B, edges_.dest(lcand), edges_.dest(next))) {
          if (deleted) lvalid = valid(lcand);
          break;
        }
        edges_.remove(lcand);
        lcand = next;
        deleted = true;
        if (!deletable(lcand)) {
          lvalid = valid(lcand);
          break;
        }
      }
    }
    int rcand = edges_.oprev(basel);
    bool rvalid = !on_left(edges_.dest(rcand)) && valid(rcand);
    while (!on_left(edges_.dest(rcand))) {  // the mirror image
      const int out_of_d = edges_.lnext(rcand);  // D -> X
      const int X = edges_.dest(out_of_d);
      const int D = edges_.dest(rcand);
      if (on_left(X) || X == B || !(S.is_infinite(B) || S.is_infinite(X)) ||
          S.orient(B, D, X) <= 0) {
        break;
      }
      if (rvalid ? !S.in_circle(A, B, D, X) : S.orient(X, A, B) <= 0) break;
      rcand = Edges::sym(edges_.connect(out_of_d, rcand, EdgeKind::kDelaunay));
      rvalid = valid(rcand);
    }
    if (rvalid && deletable(rcand)) {
      for (bool deleted = false;;) {
        const int next = edges_.oprev(rcand);
        if (on_left(edges_.dest(next)) || !triangle_between(next, rcand) ||
            !S.in_circle(A, B, edges_.dest(rcand), edges_.dest(next))) {
          if (deleted) rvalid = valid(rcand);
          break;
        }
        edges_.remove(rcand);
        rcand = next;
        deleted = true;
        if (!deletable(rcand)) {
          rvalid = valid(rcand);
          break;
        }
      }
    }
    if (!lvalid && !rvalid && top_left < 0) return;  // open upward: the base is the upper hull's bridge
    if (!lvalid && !rvalid) {
      // Neither side offers a vertex above the base: the open face beyond
      // the candidates is a pocket left by step 1 whose floor is reflex. Clip
      // it from the infinite vertex that closes it, then look again.
      if (clip_pocket(rcand, /*right_side=*/true, mid)) {
        rcand = edges_.oprev(basel);
        rvalid = !on_left(edges_.dest(rcand)) && valid(rcand);
      } else if (clip_pocket(Edges::sym(lcand), /*right_side=*/false, mid)) {
        lcand = edges_.onext(Edges::sym(basel));
        lvalid = on_left(edges_.dest(lcand)) && valid(lcand);
      }
      if (!lvalid && !rvalid) throw std::logic_error("chew: merge loop ran out of candidates");
    }
    const bool right = !lvalid || (rvalid && S.in_circle(edges_.dest(lcand), A, B, edges_.dest(rcand)));
    if (right) {
      if (A == top_left && edges_.dest(rcand) == top_right) return;
      basel = edges_.connect(rcand, Edges::sym(basel), EdgeKind::kDelaunay);
    } else {
      if (B == top_right && edges_.dest(lcand) == top_left) return;
      basel = edges_.connect(Edges::sym(basel), Edges::sym(lcand), EdgeKind::kDelaunay);
    }
    if (guard > (1L << 40)) throw std::logic_error("chew: merge loop does not terminate");
  }
}

}  // namespace blcore::detail::chew
