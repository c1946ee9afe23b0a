// The steps of one merge of Chew's engine (core/src/chew/merge.hpp) and its
// merge loop (zip.hpp), each on small strips: hand-made sides for the rung
// list, the merged sides and the region plan; leaves and small strips of a
// builder for the open regions, step 1 and step 2.
#include <algorithm>
#include <array>
#include <memory>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "blcore/cdt.hpp"
#include "check.hpp"
#include "chew/graph.hpp"
#include "chew/merge.hpp"
#include "chew/strips.hpp"

using blcore::Index;
using blcore::Vec2;
using blcore::detail::chew::Crossing;
using blcore::detail::chew::EdgeKind;
using blcore::detail::chew::Edges;
using blcore::detail::chew::GEdge;
using blcore::detail::chew::Graph;
using blcore::detail::chew::kAbove;
using blcore::detail::chew::kBelow;
using blcore::detail::chew::kOpen;
using blcore::detail::chew::Rung;
using blcore::detail::chew::Strip;
using blcore::detail::chew::StripBuilder;
using blcore::detail::chew::StripMerge;

namespace {

// Points (sorted by x, so that vertex ids are ranks) and G-edges between
// them, swept, with a builder over them.
struct Setup {
  std::vector<Vec2> pts;
  Graph graph;
  std::vector<int> below_of, above_of;
  bool clean;
  std::unique_ptr<StripBuilder> builder;

  Setup(std::vector<Vec2> points, std::vector<GEdge> edges)
      : pts(std::move(points)), graph(pts, sorted(std::move(edges))) {
    clean = graph.sweep(below_of, above_of);
    if (clean) builder = std::make_unique<StripBuilder>(graph, below_of, above_of, 2.0);
  }
  static std::vector<GEdge> sorted(std::vector<GEdge> e) {
    std::sort(e.begin(), e.end(), [](const GEdge& a, const GEdge& b) {
      return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi;
    });
    return e;
  }
  int bottom() const { return graph.bottom(); }
  int top() const { return graph.top(); }
  // The id of G-edge lo-hi.
  int g(int lo, int hi) const {
    for (int k = 0; k < graph.edge_count() - 2; ++k) {
      if (graph.edge(k).lo == lo && graph.edge(k).hi == hi) return k;
    }
    return -1;
  }
};

// Every step of the merge, in StripBuilder::merge's order.
Strip merge_by_steps(StripBuilder& b, Strip& L, Strip& R) {
  StripMerge m(b, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  m.settle_open_regions();
  m.strip_shared_side(nullptr);
  m.join_pieces();
  m.zip_regions();
  return std::move(m.merged());
}

using EdgeSet = std::set<std::pair<int, int>>;

// The edges between finite vertices of a builder's triangulation.
EdgeSet finite_edges(const StripBuilder& b) {
  EdgeSet out;
  const Edges& E = b.edges();
  for (const auto& r : E.id_ranges()) {
    for (int id = r.first; id < r.next; ++id) {
      const int e = 2 * id;
      if (!E.alive(e) || b.sites().is_infinite(E.org(e)) || b.sites().is_infinite(E.dest(e)))
        continue;
      out.insert({std::min(E.org(e), E.dest(e)), std::max(E.org(e), E.dest(e))});
    }
  }
  return out;
}

// The edges of the incremental engine's CDT of the same graph.
EdgeSet incremental_edges(const Setup& s) {
  std::vector<std::array<Index, 2>> segs;
  for (int k = 0; k < s.graph.edge_count() - 2; ++k)
    segs.push_back({s.graph.edge(k).lo, s.graph.edge(k).hi});
  const auto r = blcore::triangulate(s.pts, {}, segs, blcore::Engine::kIncremental);
  EdgeSet out;
  for (const auto& t : r.triangles) {
    for (size_t i = 0; i < 3; ++i)
      out.insert({std::min(t[i], t[(i + 1) % 3]), std::max(t[i], t[(i + 1) % 3])});
  }
  return out;
}

// Ring size of v: the number of edges out of it.
int degree(const Edges& E, int v) {
  const int first = E.out_of(v);
  if (first < 0) return 0;
  int n = 0;
  int e = first;
  do {
    ++n;
    e = E.onext(e);
  } while (e != first && n < 1000);
  return n;
}

// Six vertices and three G-edges across the boundary between ranks 2 and 3:
// g2 = 2-3 (y = -2) below g0 = 0-5 (y = 0) below g1 = 1-4 (y = 2).
Setup three_rungs() {
  return Setup({{0, 0}, {1, 2}, {2, -2}, {3, -2}, {4, 2}, {5, 0}}, {{0, 5}, {1, 4}, {2, 3}});
}

}  // namespace

// list_rungs, section 3: the two sides merged by height into one list, one
// rung for a G-edge both sides track, each knowing where its ends are and
// the infinite vertices each strip has on it.
TEST_CASE(rung_list_merges_both_sides_by_height) {
  Setup s = three_rungs();
  REQUIRE(s.clean);
  const int g0 = s.g(0, 5), g1 = s.g(1, 4), g2 = s.g(2, 3);
  // L: ranks 0..2, R: rank 3 alone; the records are made-up vertex ids.
  Strip L{0, 3, {}, {{s.bottom(), 100, -1}, {g0, 101, 102}, {g1, 103, 104}, {s.top(), -1, 105}}};
  Strip R{3, 4, {{s.bottom(), 200, -1}, {g2, 201, 202}, {g0, 203, 204}, {s.top(), -1, 205}}, {}};
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  const std::vector<Rung>& r = m.rungs();
  REQUIRE(r.size() == 5);
  const int order[5] = {s.bottom(), g2, g0, g1, s.top()};
  const int li[5] = {0, -1, 1, 2, 3}, ri[5] = {0, 1, 2, -1, 3};
  for (size_t k = 0; k < 5; ++k) {
    CHECK_EQ(r[k].edge, order[k]);
    CHECK_EQ(r[k].li, li[k]);
    CHECK_EQ(r[k].ri, ri[k]);
  }
  CHECK(r[1].left_real && r[1].right_real);   // g2: 2-3
  CHECK(r[2].left_real && !r[2].right_real);  // g0: 0-5 leaves R on the right
  CHECK(!r[0].left_real && !r[4].right_real);  // sentinels
  CHECK_EQ(r[2].rec_l[kAbove], 101);
  CHECK_EQ(r[2].rec_l[kBelow], 102);
  CHECK_EQ(r[2].rec_r[kAbove], 203);
  CHECK_EQ(r[2].rec_r[kBelow], 204);
  CHECK_EQ(r[1].rec_l[kAbove], -1);
  CHECK_EQ(m.carried(), 0u);
}

// list_rungs, not in the paper: a rung that L alone tracks, between two
// others that L alone tracks, with L's infinite vertices on both sides, is
// carried over whole: it is no rung, the rung below it holds the run.
TEST_CASE(rung_list_carries_runs_of_one_strip_whole) {
  // g_k from (k, k) to (10 + k, k), k = 0..3, nested ends; rank 4 at (5, -1)
  // under them all.
  std::vector<Vec2> pts{{0, 0},  {1, 1},  {2, 2},  {3, 3}, {5, -1},
                        {10, 0}, {11, 1}, {12, 2}, {13, 3}};
  Setup s(pts, {{0, 5}, {1, 6}, {2, 7}, {3, 8}});
  REQUIRE(s.clean);
  const int g[4] = {s.g(0, 5), s.g(1, 6), s.g(2, 7), s.g(3, 8)};
  Strip L{0,
          4,
          {},
          {{s.bottom(), 100, -1},
           {g[0], 101, 102},
           {g[1], 103, 104},
           {g[2], 105, 106},
           {g[3], 107, 108},
           {s.top(), -1, 109}}};
  Strip R{4, 5, {{s.bottom(), 200, -1}, {g[0], -1, 201}}, {{s.bottom(), 300, -1}, {g[0], -1, 301}}};
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  const std::vector<Rung>& r = m.rungs();
  REQUIRE(r.size() == 5);  // bottom, g0, g1 (holding g2), g3, top
  CHECK_EQ(r[2].edge, g[1]);
  CHECK_EQ(r[3].edge, g[3]);
  CHECK_EQ(r[2].run_first, 3);  // L.right[3]: g2
  CHECK_EQ(r[2].run_count, 1);
  CHECK_EQ(m.carried(), 1u);
  // merge_sides copies the run to M's right side, after its holder.
  m.merge_sides();
  const std::vector<Crossing>& right = m.merged().right;
  REQUIRE(right.size() == 6);
  const int expected[6] = {s.bottom(), g[0], g[1], g[2], g[3], s.top()};
  for (size_t k = 0; k < 6; ++k) CHECK_EQ(right[k].edge, expected[k]);
  CHECK_EQ(right[3].above, 105);  // g2's crossing, with L's infinite vertices
  CHECK_EQ(right[3].below, 106);
  CHECK_EQ(r[3].mi_right, 4);
}

// merge_sides, section 3: M's right side is R's, plus the rungs that cross
// R and that R did not track, by height; each rung learns its index there.
TEST_CASE(merged_sides_add_the_rungs_a_side_did_not_track) {
  Setup s = three_rungs();
  REQUIRE(s.clean);
  const int g0 = s.g(0, 5), g1 = s.g(1, 4), g2 = s.g(2, 3);
  Strip L{0,
          3,
          {{s.bottom(), 10, -1}, {s.top(), -1, 11}},
          {{s.bottom(), 100, -1}, {g0, 101, 102}, {g1, 103, 104}, {s.top(), -1, 105}}};
  Strip R{3,
          4,
          {{s.bottom(), 200, -1}, {g2, 201, 202}, {g0, 203, 204}, {s.top(), -1, 205}},
          {{s.bottom(), 300, -1}, {s.top(), -1, 301}}};
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  m.merge_sides();
  const Strip& M = m.merged();
  CHECK_EQ(M.lo, 0);
  CHECK_EQ(M.hi, 4);
  REQUIRE(M.left.size() == 2);  // L's left side: nothing new crosses it
  CHECK_EQ(M.left[1].below, 11);
  REQUIRE(M.right.size() == 4);  // bottom, g0, g1 (new: R did not track them), top
  const int expected[4] = {s.bottom(), g0, g1, s.top()};
  for (size_t k = 0; k < 4; ++k) CHECK_EQ(M.right[k].edge, expected[k]);
  CHECK_EQ(M.right[0].above, 300);  // the old entries keep their records
  CHECK_EQ(M.right[3].below, 301);
  CHECK(M.right[1].above == -1 && M.right[1].below == -1);  // new ones have none yet
  const std::vector<Rung>& r = m.rungs();
  const int mi_right[5] = {0, -1, 1, 2, 3};  // g2 ends in R: it crosses no outer side
  const int mi_left[5] = {0, -1, -1, -1, 1};
  for (size_t k = 0; k < 5; ++k) {
    CHECK_EQ(r[k].mi_right, mi_right[k]);
    CHECK_EQ(r[k].mi_left, mi_left[k]);
  }
}

// plan_regions: a region either strip has a vertex in is zipped, but one
// that only L reaches (with L's infinite vertices on both rungs) moves
// whole: its two infinite vertices go to M's right side, off the rungs.
TEST_CASE(regions_only_one_strip_reaches_move_whole) {
  Setup s = three_rungs();
  REQUIRE(s.clean);
  const int g0 = s.g(0, 5), g1 = s.g(1, 4), g2 = s.g(2, 3);
  // R reaches nothing above g0 (no record there) but the region under the
  // top sentinel (205).
  Strip L{0,
          3,
          {{s.bottom(), 10, -1}, {s.top(), -1, 11}},
          {{s.bottom(), 100, -1}, {g0, 101, 102}, {g1, 103, 104}, {s.top(), -1, 105}}};
  Strip R{3,
          4,
          {{s.bottom(), 200, -1}, {g2, 201, 202}, {g0, -1, 204}, {s.top(), -1, 205}},
          {{s.bottom(), 300, -1}, {s.top(), -1, 301}}};
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  // Regions: 0 bottom-g2, 1 g2-g0, 2 g0-g1 (L only), 3 g1-top.
  CHECK(m.regions_to_zip() == std::vector<size_t>({0, 1, 3}));
  CHECK(m.needs_left(2) && !m.needs_right(2));
  CHECK(m.needs_left(3) && m.needs_right(3));
  const std::vector<Rung>& r = m.rungs();
  const Strip& M = m.merged();
  CHECK_EQ(M.right[static_cast<size_t>(r[2].mi_right)].above, 101);  // g0's, seen from above
  CHECK_EQ(M.right[static_cast<size_t>(r[3].mi_right)].below, 104);  // g1's, seen from below
  CHECK_EQ(r[2].rec_l[kAbove], -1);
  CHECK_EQ(r[3].rec_l[kBelow], -1);
  CHECK(r[2].kept[kAbove] && r[3].kept[kBelow]);
  CHECK(!r[2].kept[kBelow] && !r[3].kept[kAbove]);
}

// settle_open_regions (kOpen): two lone vertices under the top sentinel
// merge into a region that stays open; beside a closed part, the open one
// is closed first (close_part), with the sentinel's infinite vertices.
TEST_CASE(open_top_region_stays_open_or_its_open_part_is_closed) {
  {
    Setup s({{0, 0}, {1, 0.5}}, {});
    REQUIRE(s.clean);
    Strip L = s.builder->leaf(0), R = s.builder->leaf(1);
    CHECK_EQ(L.right.back().below, kOpen);
    StripMerge m(*s.builder, L, R);
    m.list_rungs();
    m.merge_sides();
    m.plan_regions();
    m.settle_open_regions();
    CHECK(m.open_top_region());
    CHECK(!m.open_bottom_region());
    CHECK_EQ(m.merged().left.back().below, kOpen);
    CHECK_EQ(m.merged().right.back().below, kOpen);
    m.strip_shared_side(nullptr);
    m.join_pieces();
    m.zip_regions();
    CHECK(finite_edges(*s.builder) == EdgeSet({{0, 1}}));
  }
  {
    // Rank 0 alone under the top (open), ranks 1 and 2 on a G-edge (closed).
    Setup s({{0, 0}, {1, 0.5}, {2, -0.3}}, {{1, 2}});
    REQUIRE(s.clean);
    Strip L = s.builder->leaf(0), R = s.builder->build(1, 3);
    CHECK_EQ(L.right.back().below, kOpen);
    CHECK(R.left.back().below >= 0);
    StripMerge m(*s.builder, L, R);
    m.list_rungs();
    m.merge_sides();
    m.plan_regions();
    m.settle_open_regions();
    CHECK(!m.open_top_region());
    const Rung& top = m.rungs().back();
    REQUIRE(top.rec_l[kBelow] >= 0);  // the shared side's new infinite vertex, for step 1
    CHECK(m.merged().left.back().below >= 0);  // and the outer side's
    CHECK(s.builder->sites().is_infinite(top.rec_l[kBelow]));
    CHECK(s.builder->edges().g_edge_at(top.rec_l[kBelow]) >= 0);  // its piece of the top sentinel
    m.strip_shared_side(nullptr);
    m.join_pieces();
    m.zip_regions();
    CHECK(finite_edges(*s.builder) == incremental_edges(s));
  }
}

// settle_open_regions over the bottom sentinel: two lone vertices under a
// G-edge and over the bottom stay open downward, from their lower tangent.
TEST_CASE(open_bottom_region_stays_open_from_the_lower_tangent) {
  Setup s({{0, 10}, {1, 0}, {2, 0.5}, {3, 10}}, {{0, 3}});
  REQUIRE(s.clean);
  Strip L = s.builder->leaf(1), R = s.builder->leaf(2);
  CHECK_EQ(L.right.front().above, kOpen);
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  m.settle_open_regions();
  CHECK(m.open_bottom_region());
  CHECK(!m.open_top_region());
  m.strip_shared_side(nullptr);
  m.join_pieces();
  m.zip_regions();
  CHECK(finite_edges(*s.builder).count({1, 2}) == 1);  // the lower tangent, joined in step 2
}

// strip_shared_side, step 1's first half: every infinite vertex left on the
// shared boundary keeps its G-edge piece and nothing else.
TEST_CASE(step_1_strips_the_shared_side_to_its_g_edge_pieces) {
  Setup s({{0, 0}, {1, 2}, {2, -1}, {3, 1}, {4, 3}, {5, -2}}, {{0, 5}, {1, 4}});
  REQUIRE(s.clean);
  Strip L = s.builder->build(0, 3), R = s.builder->build(3, 6);
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  m.settle_open_regions();
  std::vector<std::pair<int, int>> before;  // (vertex, degree) on the shared side
  for (const Rung& r : m.rungs()) {
    for (int side : {kAbove, kBelow}) {
      for (int v : {r.rec_l[side], r.rec_r[side]}) {
        if (v >= 0) before.push_back({v, degree(s.builder->edges(), v)});
      }
    }
  }
  CHECK(before.size() >= 4);
  CHECK(std::any_of(before.begin(), before.end(), [](const auto& p) { return p.second > 1; }));
  m.strip_shared_side(nullptr);
  const Edges& E = s.builder->edges();
  int checked = 0;
  for (const Rung& r : m.rungs()) {
    for (int side : {kAbove, kBelow}) {
      for (const auto& [v, piece] :
           {std::pair{r.rec_l[side], r.piece_l[side]}, std::pair{r.rec_r[side], r.piece_r[side]}}) {
        if (v < 0) continue;
        CHECK_EQ(degree(E, v), 1);
        CHECK_EQ(E.out_of(v), piece);
        CHECK(E.kind(piece) == EdgeKind::kG);
        ++checked;
      }
    }
  }
  CHECK_EQ(checked, static_cast<int>(before.size()));
}

// join_pieces, step 1's second half: each rung a region needs is one G-edge
// from its left end to its right end (a vertex where the G-edge ends in the
// strip, else an infinite vertex on M's side), and the shared side's
// infinite vertices are gone.
TEST_CASE(step_1_joins_each_rung_and_releases_the_shared_side) {
  Setup s({{0, 0}, {1, 2}, {2, -1}, {3, 1}, {4, 3}, {5, -2}}, {{0, 5}, {1, 4}});
  REQUIRE(s.clean);
  Strip L = s.builder->build(0, 3), R = s.builder->build(3, 6);
  StripMerge m(*s.builder, L, R);
  m.list_rungs();
  m.merge_sides();
  m.plan_regions();
  m.settle_open_regions();
  m.strip_shared_side(nullptr);
  std::vector<int> shared;
  for (const Rung& r : m.rungs()) {
    for (int v : {r.rec_l[kAbove], r.rec_l[kBelow], r.rec_r[kAbove], r.rec_r[kBelow]}) {
      if (v >= 0) shared.push_back(v);
    }
  }
  m.join_pieces();
  const Edges& E = s.builder->edges();
  int joined = 0;
  for (const Rung& r : m.rungs()) {
    for (int side : {kAbove, kBelow}) {
      if (r.side[side] < 0) continue;
      CHECK_EQ(E.org(r.side[side]), r.end_l[side]);
      CHECK_EQ(E.dest(r.side[side]), r.end_r[side]);
      CHECK(E.kind(r.side[side]) == EdgeKind::kG);
      if (r.left_real) CHECK_EQ(r.end_l[side], s.graph.edge(r.edge).lo);
      if (r.right_real) CHECK_EQ(r.end_r[side], s.graph.edge(r.edge).hi);
      ++joined;
    }
  }
  CHECK(joined >= 4);
  const int g05 = s.g(0, 5), g14 = s.g(1, 4);
  for (const Rung& r : m.rungs()) {
    if (r.edge == g05 || r.edge == g14) CHECK(r.side[kAbove] >= 0 && r.side[kBelow] >= 0);
  }
  for (int v : shared) CHECK_EQ(E.out_of(v), -1);
}

// zip_regions and the merge loop (step 2): three strips of a small random
// graph merged step by step, the last two and then the first with their
// merge, give the CDT the incremental engine gives. Where a zipped region
// has no vertex of the left strip, step 2 first closes it with the strip
// side between the two rungs' infinite vertices.
TEST_CASE(step_2_zips_every_region_to_the_cdt) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int compared = 0, sides_closed = 0;
  const auto has_edge = [](const Edges& E, int a, int b) {
    const int first = E.out_of(a);
    if (first < 0) return false;
    int e = first;
    do {
      if (E.dest(e) == b) return true;
      e = E.onext(e);
    } while (e != first);
    return false;
  };
  for (int trial = 0; trial < 600; ++trial) {
    const int n = 6 + static_cast<int>(rng() % 24);
    std::vector<Vec2> pts(static_cast<size_t>(n));
    for (Vec2& p : pts) p = {u(rng), u(rng)};
    std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) { return a.x < b.x; });
    std::vector<GEdge> edges;
    for (int k = 0; k < static_cast<int>(rng() % 9); ++k) {
      // Long segments (ends in the outer thirds) cross the middle strip.
      const int a = static_cast<int>(rng() % static_cast<unsigned>(n / 3 + 1));
      const int b = n - 1 - static_cast<int>(rng() % static_cast<unsigned>(n / 3 + 1));
      const GEdge e = k % 2 == 0 ? GEdge{std::min(a, b), std::max(a, b)}
                                 : GEdge{static_cast<int>(rng() % static_cast<unsigned>(n)), b};
      if (e.lo >= e.hi) continue;
      if (std::none_of(edges.begin(), edges.end(),
                       [&](const GEdge& f) { return f.lo == e.lo && f.hi == e.hi; })) {
        edges.push_back(e);
      }
    }
    Setup s(pts, edges);
    if (!s.clean) continue;  // crossing segments: not the engine's input
    const int m1 = 1 + static_cast<int>(rng() % static_cast<unsigned>(n - 2));
    const int m2 = m1 + 1 + static_cast<int>(rng() % static_cast<unsigned>(n - m1 - 1));
    Strip B = s.builder->build(m1, m2), C = s.builder->build(m2, n);
    StripMerge m(*s.builder, B, C);
    m.list_rungs();
    m.merge_sides();
    m.plan_regions();
    m.settle_open_regions();
    m.strip_shared_side(nullptr);
    m.join_pieces();
    m.zip_regions();
    for (size_t k : m.regions_to_zip()) {
      if (m.needs_left(k)) continue;
      const Rung& a = m.rungs()[k];
      const Rung& b = m.rungs()[k + 1];
      CHECK(has_edge(s.builder->edges(), a.end_l[kAbove], b.end_l[kBelow]));
      ++sides_closed;
    }
    Strip BC = std::move(m.merged());
    Strip A = s.builder->build(0, m1);
    merge_by_steps(*s.builder, A, BC);
    CHECK_MSG(finite_edges(*s.builder) == incremental_edges(s),
              "trial " << trial << " n " << n << " at " << m1 << ", " << m2);
    ++compared;
  }
  std::printf("  %d merges compared, %d left strip sides closed in step 2\n", compared,
              sides_closed);
  CHECK(compared > 200);
}

// The merge loop's deletion (section 5, Fig. 6): L's triangle 0-1-2 has the
// edge 1-2, which R's vertex 3, inside circle 0-1-2, makes illegal: the
// merge deletes it and joins 0-3.
TEST_CASE(merge_loop_deletes_the_edges_the_other_strip_makes_illegal) {
  Setup s({{0, 0}, {1, 1}, {1.1, -1}, {1.3, 0}}, {});
  REQUIRE(s.clean);
  Strip L = s.builder->build(0, 3);
  CHECK(finite_edges(*s.builder).count({1, 2}) == 1);
  Strip R = s.builder->leaf(3);
  merge_by_steps(*s.builder, L, R);
  const EdgeSet e = finite_edges(*s.builder);
  CHECK(e.count({1, 2}) == 0);
  CHECK(e.count({0, 3}) == 1);
  CHECK(e == incremental_edges(s));
}
