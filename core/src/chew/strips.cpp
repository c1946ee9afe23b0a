// The recursion of Chew 1989 (section 2): leaf strips (section 3), pairs,
// the split between threads, and each merge as the steps of merge.hpp.
#include "chew/strips.hpp"

#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <memory>
#include <stdexcept>

#include "chew/merge.hpp"
#include "chew/threads.hpp"
#include "chew/zip.hpp"

namespace blcore::detail::chew {

namespace {

// The top two levels of the recursion are split off (up to four
// sub-builders): enough for the cores we run on. A split below
// kSplitMinVertices is not worth a thread: a thread costs ~0.1 ms, and
// 2048 vertices are ~3 ms of work, so a split pays from there on.
constexpr int kSplitDepth = 2;
constexpr int kSplitMinVertices = 2048;
// The id ranges of the top merge's helper (merge's `aside`) are planned
// under this key, which no builder's first rank can be. It only frees ids.
constexpr int kAsideLo = -1;

}  // namespace

// An infinite vertex of a leaf, counter-clockwise around its vertex v, with
// the kind of its edge from v and of the strip-side edge to the next one
// (none across the slit between the two sides of one of v's G-edges).
struct Spoke {
  int vertex;
  EdgeKind spoke;
  bool joined;
  EdgeKind join;
};

// Buffers leaf() reuses across calls (merge()'s are MergeScratch). Members,
// not thread_local statics: in the shared library every use of a
// thread_local costs a __tls_get_addr call.
struct StripBuilder::Scratch {
  std::vector<int> lefts, rights, spoke;
  std::vector<Spoke> ring;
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

std::shared_ptr<StripBuilder::Arena> StripBuilder::Arena::plan_for(const Graph& graph,
                                                                   double slack) {
  // Estimated ids for ranks lo..hi-1 (k ranks, e G-edge ends): 5k + 2e edge
  // ids and 2k + 2e infinite vertices, as slots, each of which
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
  // merges free.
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
      scratch_(std::make_unique<Scratch>()),
      merge_scratch_(std::make_unique<MergeScratch>()) {}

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
  const bool open_bottom = alone && !open_top &&
                           below_of_[static_cast<size_t>(v)] == graph_.bottom();
  const auto fill_side = [&](std::vector<Crossing>& side, int sx, const std::vector<int>& own) {
    side.reserve(own.size() + 2);  // one allocation, not one per growth
    side.push_back(
        {below_of_[static_cast<size_t>(v)], open_bottom ? kOpen : new_infinite(sx, -1), -1});
    for (int g : own) side.push_back({g, new_infinite(sx, -1), new_infinite(sx, +1)});
    side.push_back(
        {above_of_[static_cast<size_t>(v)], -1, open_top ? kOpen : new_infinite(sx, +1)});
  };
  fill_side(s.left, -1, lefts);
  fill_side(s.right, +1, rights);

  // The infinite vertices counter-clockwise around v.
  std::vector<Spoke>& ring = scratch_->ring;
  ring.clear();
  if (!open_bottom)
    ring.push_back({s.right.front().above, EdgeKind::kDelaunay, !open_top, EdgeKind::kBoundary});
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
  return graph_.incident(v).empty() && graph_.incident(v + 1).empty() &&
         below_of_[i] == below_of_[i + 1] && above_of_[i] == above_of_[i + 1];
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
// A pair costs about half of two leaves and their merge, and without
// G-edges most leaves pair up.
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
    const int v_down = edges_.make(v, LB, EdgeKind::kDelaunay),
              w_down = edges_.make(w, RB, EdgeKind::kDelaunay);
    const int g_below = edges_.make(LB, RB, EdgeKind::kG);
    ring({g_below, Edges::sym(v_down)});
    ring({Edges::sym(w_down), Edges::sym(g_below)});
    chew::zip(edges_, sites_, Edges::sym(g_below), -1, -1, w);
    return s;
  }
  // Open downward (kOpen): without LB, RB, from the edge w-v up, which is
  // then the lower hull (not so for w right above v: the hull is LA, v, RA).
  if (below == graph_.bottom() && sites_.point(v).x != sites_.point(w).x) {
    const int LA = new_infinite(-1, +1), RA = new_infinite(+1, +1);
    Strip s{v, w + 1, {{below, kOpen, -1}, {above, -1, LA}}, {{below, kOpen, -1}, {above, -1, RA}}};
    const int v_up = edges_.make(v, LA, EdgeKind::kDelaunay),
              w_up = edges_.make(w, RA, EdgeKind::kDelaunay);
    const int g_above = edges_.make(LA, RA, EdgeKind::kG);
    const int base = edges_.make(w, v, EdgeKind::kDelaunay);
    ring({Edges::sym(base), v_up});
    ring({w_up, base});
    ring({Edges::sym(v_up), g_above});
    ring({Edges::sym(g_above), Edges::sym(w_up)});
    chew::zip(edges_, sites_, base, LA, RA, w);
    return s;
  }
  const int LB = new_infinite(-1, -1), LA = new_infinite(-1, +1);
  const int RB = new_infinite(+1, -1), RA = new_infinite(+1, +1);
  Strip s{v, w + 1, {{below, LB, -1}, {above, -1, LA}}, {{below, RB, -1}, {above, -1, RA}}};
  const int v_up = edges_.make(v, LA, EdgeKind::kDelaunay),
            v_down = edges_.make(v, LB, EdgeKind::kDelaunay);
  const int w_down = edges_.make(w, RB, EdgeKind::kDelaunay),
            w_up = edges_.make(w, RA, EdgeKind::kDelaunay);
  const int left = edges_.make(LA, LB, EdgeKind::kBoundary),
            right = edges_.make(RB, RA, EdgeKind::kBoundary);
  const int g_below = edges_.make(LB, RB, EdgeKind::kG),
            g_above = edges_.make(LA, RA, EdgeKind::kG);
  ring({v_up, v_down});
  ring({w_down, w_up});
  ring({g_below, Edges::sym(v_down), Edges::sym(left)});
  ring({left, Edges::sym(v_up), g_above});
  ring({right, Edges::sym(w_down), Edges::sym(g_below)});
  ring({Edges::sym(g_above), Edges::sym(w_up), Edges::sym(right)});
  chew::zip(edges_, sites_, Edges::sym(g_below), LA, RA, w);
  return s;
}

// Section 5: the steps of merge.hpp, in turn.
Strip StripBuilder::merge(Strip&& L, Strip&& R, StripBuilder* aside) {
  StripMerge m(*this, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  m.settle_open_regions();
  m.strip_shared_side(aside);
  if (aside != nullptr)
    absorb(std::move(*aside));  // its freed ids, for the joins and the merge loop
  m.join_pieces();
  m.zip_regions();
  return std::move(m.merged());
}

}  // namespace blcore::detail::chew
