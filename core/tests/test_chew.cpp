// Chew's divide-and-conquer engine: the limit predicates on infinite
// vertices, and the triangulation against the incremental engine.
#include <algorithm>
#include <array>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "blcore/cdt.hpp"
#include "check.hpp"
#include "chew/arena.hpp"
#include "chew/cdt.hpp"
#include "chew/graph.hpp"
#include "chew/sites.hpp"
#include "hilbert_order.hpp"

using blcore::Index;
using blcore::Vec2;
using blcore::detail::chew::Corner;
using blcore::detail::chew::Sites;

namespace {

// Finite points on a small grid (so that ties, which the closed forms hand
// to the polynomial, occur often) and all four corners, twice each.
struct Fixture {
  std::vector<Vec2> pts;
  Sites sites;
  std::vector<int> infinite;
  explicit Fixture(std::mt19937& rng) : pts(make(rng)), sites(pts) {
    for (int k = 0; k < 2; ++k) {
      for (std::int8_t sx : {-1, 1}) {
        for (std::int8_t sy : {-1, 1}) infinite.push_back(sites.add_infinite({sx, sy}));
      }
    }
  }
  static std::vector<Vec2> make(std::mt19937& rng) {
    std::uniform_int_distribution<int> c(-3, 3);
    std::vector<Vec2> p;
    for (int i = 0; i < 12; ++i)
      p.push_back({static_cast<double>(c(rng)), static_cast<double>(c(rng))});
    return p;
  }
};

std::set<std::pair<Index, Index>> edges_of(const blcore::CdtResult& r) {
  std::set<std::pair<Index, Index>> e;
  for (const auto& t : r.triangles) {
    for (int i = 0; i < 3; ++i) {
      const Index a = t[static_cast<size_t>(i)], b = t[static_cast<size_t>((i + 1) % 3)];
      e.insert({std::min(a, b), std::max(a, b)});
    }
  }
  return e;
}

// kAuto's result and the engine it picked.
std::pair<blcore::CdtResult, blcore::Engine> run_auto(
    const std::vector<Vec2>& pts, const std::vector<std::array<Index, 2>>& segs) {
  blcore::Engine used = blcore::Engine::kAuto;
  blcore::CdtResult r = blcore::triangulate(pts, {}, segs, blcore::Engine::kAuto, &used);
  return {std::move(r), used};
}

// n uniform random points in the unit square, then each polyline's vertices
// with a segment between consecutive ones.
struct Pslg {
  std::vector<Vec2> pts;
  std::vector<std::array<Index, 2>> segs;
};
Pslg points_and_polylines(std::mt19937& rng, int n, const std::vector<std::vector<Vec2>>& lines) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Pslg g;
  for (int i = 0; i < n; ++i) g.pts.push_back({u(rng), u(rng)});
  for (const auto& line : lines) {
    for (size_t i = 0; i < line.size(); ++i) {
      g.pts.push_back(line[i]);
      if (i > 0)
        g.segs.push_back(
            {static_cast<Index>(g.pts.size() - 2), static_cast<Index>(g.pts.size() - 1)});
    }
  }
  return g;
}

}  // namespace

TEST_CASE(closed_form_in_circle_tests_match_the_exact_limit) {
  std::mt19937 rng(7);
  long compared = 0;
  for (int round = 0; round < 40; ++round) {
    Fixture f(rng);
    std::vector<int> all(f.infinite);
    for (int i = 0; i < 12; ++i) all.push_back(i);
    std::uniform_int_distribution<size_t> pick(0, all.size() - 1);
    for (int k = 0; k < 4000; ++k) {
      const int a = all[pick(rng)], b = all[pick(rng)], c = all[pick(rng)], d = all[pick(rng)];
      if (a == b || b == c || a == c || d == a || d == b || d == c) continue;
      if (f.sites.orient(a, b, c) <= 0) continue;  // in_circle's precondition
      CHECK_MSG(f.sites.in_circle(a, b, c, d) == f.sites.in_circle_limit(a, b, c, d),
                "a=" << a << " b=" << b << " c=" << c << " d=" << d);
      ++compared;
    }
  }
  CHECK(compared > 50000);
}

TEST_CASE(infinite_vertices_follow_the_limit_geometry) {
  const std::vector<Vec2> pts{{0, 0}, {1, 0}, {0, 1}, {5, 5}};
  Sites s(pts);
  const int bottom_left = s.add_infinite({-1, -1});
  const int bottom_right = s.add_infinite({1, -1});
  const int top_left = s.add_infinite({-1, 1});
  // (0,0) -> (1,0): a corner below is to the right, one above to the left.
  CHECK(s.orient(0, 1, bottom_left) < 0);
  CHECK(s.orient(0, 1, top_left) > 0);
  // Opposite corners are never collinear with a finite vertex.
  CHECK(s.orient(0, bottom_right, top_left) != 0);
  // Circle through two bottom corners and (0,1): everything lower is inside.
  CHECK(s.in_circle(bottom_left, bottom_right, 2, 0));
  CHECK(!s.in_circle(bottom_left, bottom_right, 2, 3));
  // A finite circle never holds an infinite vertex; a chord's inside is in.
  CHECK(!s.in_circle(0, 1, 2, top_left));
  const std::vector<Vec2> line{{0, 0}, {2, 0}, {1, 0}};
  Sites t(line);
  const int up = t.add_infinite({1, 1});
  CHECK(t.in_circle(0, 1, up, 2));
}

TEST_CASE(same_cdt_as_incremental_on_random_graphs_without_crossings) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 4 + static_cast<int>(rng() % 60);
    std::vector<Vec2> pts(static_cast<size_t>(n));
    for (Vec2& p : pts) p = {u(rng), u(rng)};
    std::vector<std::array<Index, 2>> segs;
    for (int k = 0; k < static_cast<int>(rng() % 12); ++k) {
      const auto a = static_cast<Index>(rng() % static_cast<unsigned>(n));
      const auto b = static_cast<Index>(rng() % static_cast<unsigned>(n));
      if (a != b) segs.push_back({a, b});
    }
    const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
    const auto dc = blcore::triangulate(pts, {}, segs, blcore::Engine::kChew);
    CHECK_EQ(inc.vertices.size(), dc.vertices.size());
    if (inc.vertices.size() != static_cast<size_t>(n)) continue;  // crossings: rounded vertices
    CHECK_MSG(edges_of(inc) == edges_of(dc), "trial " << trial);
    CHECK(inc.constrained_edges.size() == dc.constrained_edges.size());
    ++compared;
  }
  CHECK(compared > 100);
}

TEST_CASE(nested_constraints_every_delaunay_edge_would_cross) {
  // The adversarial benchmark's input (bench/inputs.py) at m = 200:
  // segment j from (-1 - j d, j e) to (L + 1 + j d, j e), m points above and
  // m below.
  const int m = 200;
  std::vector<Vec2> pts;
  std::vector<std::array<Index, 2>> segs;
  for (int j = 0; j < m; ++j) {
    pts.push_back({-1.0 - j * 0.01, j * 1e-5});
    pts.push_back({1001.0 + j * 0.01, j * 1e-5});
    segs.push_back({2 * j, 2 * j + 1});
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> x(0.0, 1000.0);
  for (double y : {1.0, -1.0}) {
    std::vector<double> xs(m);
    for (double& v : xs) v = x(rng);
    std::sort(xs.begin(), xs.end());
    for (double v : xs) pts.push_back({v, y});
  }
  const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
  const auto dc = blcore::triangulate(pts, {}, segs, blcore::Engine::kChew);
  CHECK_EQ(dc.triangles.size(), inc.triangles.size());
  CHECK(edges_of(inc) == edges_of(dc));
  // Every segment crosses ~2m Delaunay edges, far past kAuto's 2 (n + m)
  // crossed edges in all: kAuto switches to divide and conquer.
  const auto [au, used] = run_auto(pts, segs);
  CHECK(used == blcore::Engine::kChew);
  CHECK(edges_of(au) == edges_of(inc));
}

TEST_CASE(auto_stays_incremental_on_short_segments) {
  // Terrain-like: segments between near neighbours cross few edges.
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<Vec2>> lines(20);  // 20 polylines of 20 vertices, 0.01 apart
  for (int k = 0; k < 20; ++k) {
    for (int i = 0; i < 20; ++i)
      lines[k].push_back({0.1 + 0.01 * i, 0.05 * k + 0.01 + 0.001 * u(rng)});
  }
  const auto [pts, segs] = points_and_polylines(rng, 2000, lines);
  const auto [au, used] = run_auto(pts, segs);
  CHECK(used == blcore::Engine::kIncremental);
  const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
  CHECK(au.triangles == inc.triangles);
}

TEST_CASE(auto_census_decides_before_any_flip) {
  // kAuto first walks (a sample of) the segments through the Delaunay
  // triangulation without flipping. One long segment between two rows of
  // 499 points crosses ~1000 edges, under the limit of 2 (n + m); ten
  // stacked ones, ~10,000, over the limit of 2 (n + m) = 2056, and the
  // census switches to divide and conquer before the first flip. (Ten
  // copies of one segment would not: both the census and the insertion
  // skip a segment whose ends match an earlier one.)
  std::vector<Vec2> pts{{-1.0, 0.0}, {1001.0, 0.0}};
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> x(0.0, 1000.0);
  for (double y : {1.0, -1.0}) {
    for (int i = 0; i < 499; ++i) pts.push_back({x(rng), y});
  }
  const std::vector<std::array<Index, 2>> one{{0, 1}};
  const auto [single, used_single] = run_auto(pts, one);
  CHECK(used_single == blcore::Engine::kIncremental);
  std::vector<std::array<Index, 2>> stacked{{0, 1}};
  for (int j = 1; j < 10; ++j) {
    stacked.push_back({static_cast<Index>(pts.size()), static_cast<Index>(pts.size() + 1)});
    pts.push_back({-1.0 - j, 0.01 * j});
    pts.push_back({1001.0 + j, 0.01 * j});
  }
  const auto [au, used] = run_auto(pts, stacked);
  CHECK(used == blcore::Engine::kChew);
  const auto inc = blcore::triangulate(pts, {}, stacked, blcore::Engine::kIncremental);
  CHECK(edges_of(au) == edges_of(inc));
  CHECK(run_auto(pts, {stacked.front()}).second ==
        blcore::Engine::kIncremental);  // one is not enough
}

TEST_CASE(split_builders_give_the_same_cdt_as_incremental) {
  // Big enough for the top two levels to run in sub-builders (on other
  // cores when spare): 30,000 random points and 200 polylines of 50
  // vertices in disjoint horizontal bands (so no two segments cross).
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double band = 1.0 / 200;
  std::vector<std::vector<Vec2>> lines(200);
  for (int k = 0; k < 200; ++k) {
    std::vector<double> xs(50);
    for (double& x : xs) x = u(rng);
    std::sort(xs.begin(), xs.end());
    for (double x : xs) lines[k].push_back({x, k * band + 0.5 * band * u(rng)});
  }
  const auto [pts, segs] = points_and_polylines(rng, 30000, lines);
  const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
  const auto dc = blcore::triangulate(pts, {}, segs, blcore::Engine::kChew);
  CHECK_EQ(inc.vertices.size(), pts.size());
  CHECK_EQ(dc.triangles.size(), inc.triangles.size());
  CHECK(edges_of(inc) == edges_of(dc));
  // The same input again gives the same triangles in the same order.
  const auto again = blcore::triangulate(pts, {}, segs, blcore::Engine::kChew);
  CHECK(again.triangles == dc.triangles);
}

TEST_CASE(sweep_heights_agree_with_the_geometric_order) {
  // below() compares ranks from the sweep; on every pair of G-edges over a
  // common strip boundary they must give the geometric order: the later
  // left end against the other edge's line (both directions checked).
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec2> pts;
  for (int i = 0; i < 600; ++i) pts.push_back({u(rng), u(rng)});
  std::sort(pts.begin(), pts.end(), [](const Vec2& a, const Vec2& b) { return a.x < b.x; });
  // Polylines through the points of 12 horizontal bands, left to right:
  // edges of one band never cross those of another, and fans of long and
  // short edges overlap in x every way.
  std::vector<blcore::detail::chew::GEdge> edges;
  std::vector<int> last(12, -1);
  for (int r = 0; r < static_cast<int>(pts.size()); ++r) {
    const int band = std::min(11, static_cast<int>(pts[static_cast<size_t>(r)].y * 12));
    if (u(rng) < 0.7) continue;  // not on its band's polyline: edges span wider
    if (last[static_cast<size_t>(band)] >= 0) edges.push_back({last[static_cast<size_t>(band)], r});
    last[static_cast<size_t>(band)] = r;
  }
  blcore::detail::chew::Graph graph(pts, edges);
  std::vector<int> below_of, above_of;
  CHECK(graph.sweep(below_of, above_of));
  const auto geometric = [&](int g, int h) {  // g below h where both pass
    const auto& a = edges[static_cast<size_t>(g)];
    const auto& b = edges[static_cast<size_t>(h)];
    const auto P = [&](int v) { return pts[static_cast<size_t>(v)]; };
    if (a.lo >= b.lo) return blcore::orient2d(P(b.lo), P(b.hi), P(a.lo == b.lo ? a.hi : a.lo)) < 0;
    return blcore::orient2d(P(a.lo), P(a.hi), P(b.lo)) > 0;
  };
  int pairs = 0, wrong = 0;
  for (int g = 0; g < static_cast<int>(edges.size()); ++g) {
    for (int h = 0; h < static_cast<int>(edges.size()); ++h) {
      const auto& a = edges[static_cast<size_t>(g)];
      const auto& b = edges[static_cast<size_t>(h)];
      if (g == h || std::max(a.lo, b.lo) >= std::min(a.hi, b.hi)) continue;  // no common boundary
      ++pairs;
      if (graph.below(g, h) != geometric(g, h)) ++wrong;
    }
    CHECK(graph.below(graph.bottom(), g) && graph.below(g, graph.top()));
  }
  std::printf("  %d pairs over a common boundary, %d ordered wrongly\n", pairs, wrong);
  CHECK(pairs > 2000);
  CHECK_EQ(wrong, 0);
}

TEST_CASE(sweep_finds_a_conflict_in_either_half) {
  // The sweep runs in two halves (left to right up to the middle rank, right
  // to left down to it); a crossing, a vertex inside an edge or an overlap
  // must be found wherever it lies, also next to the middle. Conflicts are
  // placed above banded, non-crossing polylines at 41 positions across.
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec2> base;
  for (int i = 0; i < 600; ++i) base.push_back({u(rng), u(rng)});
  // The graph borrows its points: `sorted` must outlive it.
  const auto graph_of = [&](const std::vector<Vec2>& extra,
                            const std::vector<std::array<int, 2>>& extra_edges,
                            std::vector<Vec2>& sorted) {
    std::vector<Vec2> pts = base;
    pts.insert(pts.end(), extra.begin(), extra.end());
    std::vector<int> order(pts.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const Vec2 &p = pts[static_cast<size_t>(a)], &q = pts[static_cast<size_t>(b)];
      return p.x != q.x ? p.x < q.x : p.y < q.y;
    });
    std::vector<int> rank(pts.size());
    sorted.clear();
    for (size_t k = 0; k < order.size(); ++k) {
      rank[static_cast<size_t>(order[k])] = static_cast<int>(k);
      sorted.push_back(pts[static_cast<size_t>(order[k])]);
    }
    std::vector<blcore::detail::chew::GEdge> edges;
    std::vector<int> last(12, -1);
    for (int r = 0; r < static_cast<int>(sorted.size()); ++r) {
      if (sorted[static_cast<size_t>(r)].y > 1.0) continue;
      const int band = std::min(11, static_cast<int>(sorted[static_cast<size_t>(r)].y * 12));
      if (last[static_cast<size_t>(band)] >= 0)
        edges.push_back({last[static_cast<size_t>(band)], r});
      last[static_cast<size_t>(band)] = r;
    }
    for (const auto& [a, b] : extra_edges) {
      const int ra = rank[base.size() + static_cast<size_t>(a)],
                rb = rank[base.size() + static_cast<size_t>(b)];
      edges.push_back({std::min(ra, rb), std::max(ra, rb)});
    }
    std::sort(edges.begin(), edges.end(), [](const auto& p, const auto& q) {
      return p.lo != q.lo ? p.lo < q.lo : p.hi < q.hi;
    });
    return blcore::detail::chew::Graph(sorted, std::move(edges));
  };
  std::vector<int> below_of, above_of;
  {
    std::vector<Vec2> sorted;
    auto clean = graph_of({}, {}, sorted);
    CHECK(clean.sweep(below_of, above_of));
  }
  int found = 0, placed = 0;
  const double d = 0.004;
  for (int k = 0; k <= 40; ++k) {
    const double x = 0.01 + 0.98 * k / 40.0, y = 1.5;
    const std::vector<std::pair<std::vector<Vec2>, std::vector<std::array<int, 2>>>> conflicts = {
        {{{x - d, y - d}, {x + d, y + d}, {x - d, y + d}, {x + d, y - d}},
         {{0, 1}, {2, 3}}},  // crossing
        {{{x - d, y}, {x + d, y}, {x, y}}, {{0, 1}}},  // vertex inside
        {{{x - d, y}, {x + d, y}, {x, y}, {x + 2 * d, y}}, {{0, 1}, {2, 3}}},  // overlap
    };
    for (const auto& [pts, edges] : conflicts) {
      std::vector<Vec2> sorted;
      auto graph = graph_of(pts, edges, sorted);
      ++placed;
      found += !graph.sweep(below_of, above_of);
    }
  }
  CHECK_EQ(found, placed);
}

// The radix sort against a comparison sort, on coordinates chosen
// to tie: few distinct values (runs of equal x and equal (x, y)), both
// zeros, both signs, and magnitudes from subnormal to 1e300, so that some
// digit passes are skipped and others are not, random values and values
// that differ only in their lowest bits.
TEST_CASE(lexicographic_order_is_x_then_y_then_index) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> any(-1e3, 1e3);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> values = {0.0,   -0.0,   1.0,       -1.0,     0.5, 3e-310, -3e-310,
                                  1e300, -1e300, 500000.25, 500000.5, 5e6, -2.0};
    for (int k = 0; k < 4; ++k) values.push_back(any(rng));
    // Values that differ only in their lowest digits (bits 0-10, 11-21).
    for (int k = 1; k < 4; ++k)
      values.insert(values.end(), {1000 + k * 0x1p-31, 1000 + k * 0x1p-43});
    std::uniform_int_distribution<size_t> pick(0, trial % 2 == 0 ? 3 : values.size() - 1);
    // Every 50th trial has 16k to 215k points: long runs of equal x across
    // many radix buckets.
    std::vector<Vec2> pts(trial % 50 == 49 ? 16384 + 997 * static_cast<size_t>(trial)
                                           : 1 + trial * 7 % 300);
    for (Vec2& p : pts) p = {values[pick(rng)], values[pick(rng)]};
    std::vector<Index> expected(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) expected[i] = static_cast<Index>(i);
    std::sort(expected.begin(), expected.end(), [&](Index a, Index b) {
      const Vec2 &p = pts[static_cast<size_t>(a)], &q = pts[static_cast<size_t>(b)];
      return p.x != q.x ? p.x < q.x : p.y != q.y ? p.y < q.y : a < b;
    });
    CHECK(blcore::detail::lexicographic_order(pts) == expected);
  }
}

// A comb: every point alone in the region between two long segments whose
// ends are far off, so the middle strips track two crossings a point.
// Built from a reserve of 1/1000 of the estimate, the engine runs out of
// ids and starts over with four times more, six times (it still ran out
// at 1.024 times the estimate; at 2, the default, it does not): the result
// must not depend on that.
TEST_CASE(running_out_of_ids_starts_over_with_the_same_cdt) {
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> u(0.0, 1000.0);
  std::vector<Vec2> pts;
  std::vector<std::array<Index, 2>> segs;
  const int m = 1500;
  for (int j = 0; j < m; ++j) {
    pts.push_back({-1.0 - 0.001 * j, static_cast<double>(j)});
    pts.push_back({1001.0 + 0.001 * j, static_cast<double>(j)});
    segs.push_back({2 * j, 2 * j + 1});
  }
  for (int j = 0; j + 1 < m; ++j) pts.push_back({u(rng), j + 0.5});
  blcore::CdtResult planned, restarted;
  REQUIRE(blcore::detail::chew::triangulate_clean(pts, segs, planned));
  REQUIRE(blcore::detail::chew::triangulate_clean(pts, segs, restarted, 1e-3));
  CHECK(!planned.triangles.empty());
  CHECK(edges_of(planned) == edges_of(restarted));
  const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
  CHECK(edges_of(inc) == edges_of(planned));
}

// The adversarial benchmark's input at m = 1200 (big enough for the split
// builders), once as it is and once with the segments in pairs that share
// their left end: every left end there has two G-edges crossing the merges
// above it.
TEST_CASE(nested_constraints_with_shared_ends_give_the_same_cdt_as_incremental) {
  for (const bool pairs : {false, true}) {
    const int m = 1200;
    std::vector<Vec2> pts;
    std::vector<std::array<Index, 2>> segs;
    Index left = -1;
    for (int j = 0; j < m; ++j) {
      if (!pairs || j % 2 == 0) {  // else: segment j - 1's left end
        left = static_cast<Index>(pts.size());
        pts.push_back({-1.0 - j * 0.01, j * 1e-5});
      }
      pts.push_back({1001.0 + j * 0.01, j * 1e-5});
      segs.push_back({left, static_cast<Index>(pts.size() - 1)});
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(0.0, 1000.0);
    for (double y : {1.0, -1.0}) {
      for (int i = 0; i < m; ++i) pts.push_back({x(rng), y});
    }
    const auto inc = blcore::triangulate(pts, {}, segs, blcore::Engine::kIncremental);
    const auto dc = blcore::triangulate(pts, {}, segs, blcore::Engine::kChew);
    CHECK_EQ(dc.triangles.size(), inc.triangles.size());
    CHECK_MSG(edges_of(inc) == edges_of(dc), "pairs " << pairs);
  }
}

// The id pools of the builders: freed ids first (last freed first), then
// fresh ones range by range; a pool absorbed keeps its ids; running out
// throws, and every id handed out is in exactly one of the ranges reported.
TEST_CASE(id_pool_hands_out_each_id_once) {
  using blcore::detail::chew::IdPool;
  using blcore::detail::chew::IdsExhausted;
  IdPool a, b;
  a.add_range(0, 3);
  b.add_range(10, 12);
  CHECK_EQ(a.take(), 0);
  CHECK_EQ(a.take(), 1);
  a.release(0);
  CHECK_EQ(a.take(), 0);  // the freed one before a fresh one
  CHECK_EQ(b.take(), 10);
  b.release(10);
  a.absorb(std::move(b));
  CHECK_EQ(a.take(), 10);  // b's freed id
  CHECK_EQ(a.take(), 2);  // a's own range before b's
  CHECK_EQ(a.take(), 11);
  bool threw = false;
  try {
    a.take();
  } catch (const IdsExhausted&) { threw = true; }
  CHECK(threw);
  int handed = 0;
  for (const IdPool::Range& r : a.ranges()) handed += r.next - r.first;
  CHECK_EQ(handed, 5);  // 0, 1, 2 and 10, 11
  IdPool empty;
  threw = false;
  try {
    empty.take();
  } catch (const IdsExhausted&) { threw = true; }
  CHECK(threw);
}
