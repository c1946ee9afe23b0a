// Unit tests of the triangulation: topology and the CDT property on small
// hand-made inputs and on random ones, including every degenerate kind the
// core promises to handle. The Python suite checks the same with an
// independent exact checker; these run under ASan/UBSan in `make test`.
#include <algorithm>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "blcore/cdt.hpp"
#include "cdt_invariants.hpp"
#include "check.hpp"

using blcore::CdtResult;
using blcore::Index;
using blcore::Vec2;
using Segments = std::vector<std::array<Index, 2>>;

namespace {

CdtResult run(const std::vector<Vec2>& pts, const Segments& segs = {}) {
  return blcore::triangulate(pts, {}, segs);
}

int violations(const CdtResult& r) { return bltest::cdt_violations(r); }

CdtResult sorted_edges(CdtResult r) {
  std::sort(r.constrained_edges.begin(), r.constrained_edges.end());
  return r;
}

bool has_constrained(const CdtResult& r, Index a, Index b) {
  return std::find(r.constrained_edges.begin(), r.constrained_edges.end(),
                   std::array<Index, 2>{std::min(a, b), std::max(a, b)}) !=
         r.constrained_edges.end();
}

}  // namespace

TEST_CASE(square_has_two_triangles) {
  const auto r = sorted_edges(run({{0, 0}, {1, 0}, {1, 1}, {0, 1}}));
  CHECK_EQ(r.triangles.size(), size_t{2});
  CHECK_EQ(violations(r), 0);
}

TEST_CASE(constraint_forces_the_other_diagonal) {
  // Points chosen so the Delaunay diagonal is 1-3; the constraint 0-2 must win.
  const std::vector<Vec2> pts{{0, 0}, {2, -1}, {4, 0}, {2, 1}};
  const auto free_tri = run(pts);
  const auto r = sorted_edges(run(pts, {{0, 2}}));
  CHECK(has_constrained(r, 0, 2));
  CHECK_EQ(violations(r), 0);
  CHECK_EQ(r.triangles.size(), size_t{2});
  CHECK_EQ(free_tri.constrained_edges.size(), size_t{0});
}

TEST_CASE(duplicates_merge_into_lowest_index) {
  const auto r = run({{0, 0}, {1, 0}, {0, 1}, {1, 0}, {0, 0}, {1, 1}});
  CHECK_EQ(r.vertex_map[3], 1);
  CHECK_EQ(r.vertex_map[4], 0);
  CHECK_EQ(r.vertex_map[5], 5);
  for (const auto& T : r.triangles) {
    for (Index v : T) CHECK(v != 3 && v != 4);
  }
  CHECK_EQ(violations(sorted_edges(r)), 0);
}

TEST_CASE(collinear_input_gives_no_triangles_but_keeps_constraints) {
  const auto r = sorted_edges(run({{0, 0}, {2, 2}, {1, 1}, {3, 3}, {1, 1}}, {{0, 3}}));
  CHECK_EQ(r.triangles.size(), size_t{0});
  CHECK_EQ(r.vertex_map[4], 2);
  CHECK_EQ(r.constrained_edges.size(), size_t{3});  // 0-2, 2-1, 1-3
  CHECK(has_constrained(r, 0, 2) && has_constrained(r, 1, 2) && has_constrained(r, 1, 3));
  CHECK_EQ(run({}).triangles.size(), size_t{0});
  CHECK_EQ(run({{5, 5}}).triangles.size(), size_t{0});
}

TEST_CASE(constraint_through_vertices_is_split) {
  // Segment 0-1 passes exactly through 2 and 3.
  const auto r = sorted_edges(run({{0, 0}, {3, 3}, {1, 1}, {2, 2}, {0, 3}, {3, 0}}, {{0, 1}}));
  CHECK(has_constrained(r, 0, 2) && has_constrained(r, 2, 3) && has_constrained(r, 1, 3));
  CHECK_EQ(r.constrained_edges.size(), size_t{3});
  CHECK_EQ(violations(r), 0);
}

TEST_CASE(overlapping_constraints_merge) {
  const auto r = sorted_edges(
      run({{0, 0}, {2, 0}, {1, 0}, {3, 0}, {1, 2}, {2, -2}}, {{0, 1}, {2, 3}, {0, 3}}));
  CHECK_EQ(r.constrained_edges.size(), size_t{3});  // 0-2, 2-1, 1-3
  CHECK_EQ(violations(r), 0);
}

TEST_CASE(crossing_constraints_split_at_exact_point) {
  // The diagonals of a square cross at (1, 1), exactly representable.
  const auto r = sorted_edges(run({{0, 0}, {2, 0}, {2, 2}, {0, 2}}, {{0, 2}, {1, 3}}));
  REQUIRE(r.vertices.size() == 5);
  CHECK_EQ(r.vertices[4].x, 1.0);
  CHECK_EQ(r.vertices[4].y, 1.0);
  REQUIRE(r.crossings.size() == 1);
  CHECK_EQ(r.crossings[0].vertex, 4);
  CHECK_EQ(r.triangles.size(), size_t{4});
  CHECK_EQ(r.constrained_edges.size(), size_t{4});
  CHECK_EQ(violations(r), 0);
}

TEST_CASE(crossing_interpolates_z_along_both_segments) {
  const std::vector<Vec2> pts{{0, 0}, {4, 0}, {4, 4}, {0, 4}};
  const std::vector<double> z{0.0, 10.0, 20.0, 30.0};
  const Segments segs{{0, 2}, {1, 3}};
  const auto r = blcore::triangulate(pts, z, segs);
  REQUIRE(r.crossings.size() == 1);
  CHECK_NEAR(r.crossings[0].z[0], 10.0, 1e-12);  // midway 0 -> 20
  CHECK_NEAR(r.crossings[0].z[1], 20.0, 1e-12);  // midway 10 -> 30
  REQUIRE(r.z.size() == 5);
}

TEST_CASE(three_constraints_through_one_point) {
  const auto r = sorted_edges(
      run({{0, 0}, {2, 2}, {2, 0}, {0, 2}, {1, -1}, {1, 3}}, {{0, 1}, {2, 3}, {4, 5}}));
  // All three pass through (1, 1): the first crossing creates it, the third
  // segment passes exactly through it.
  CHECK_EQ(r.vertices.size(), size_t{7});
  CHECK_EQ(violations(r), 0);
  CHECK_EQ(r.constrained_edges.size(), size_t{6});
}

TEST_CASE(bad_input_is_reported_with_its_index) {
  bool threw = false;
  try {
    run({{0, 0}, {1, std::numeric_limits<double>::quiet_NaN()}, {0, 1}});
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("point 1") != std::string::npos;
  }
  CHECK(threw);
  threw = false;
  try {
    run({{0, 0}, {1, 0}, {0, 1}}, {{0, 1}, {2, 7}});
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("segment 1") != std::string::npos;
  }
  CHECK(threw);
  threw = false;
  try {
    run({{0, 0}, {1, 0}, {0, 1}}, {{1, 1}});
  } catch (const std::invalid_argument& e) {
    threw = std::string(e.what()).find("segment 0") != std::string::npos;
  }
  CHECK(threw);
}

TEST_CASE(cocircular_lattice_with_constraints) {
  std::vector<Vec2> pts;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) pts.push_back({static_cast<double>(i), static_cast<double>(j)});
  }
  Segments segs{{0, 899}, {29, 870}, {5, 875}};  // both diagonals and a column
  const auto r = sorted_edges(run(pts, segs));
  CHECK_EQ(violations(r), 0);
  CHECK(r.triangles.size() >= size_t{2 * 29 * 29});
}

TEST_CASE(random_crossing_segments_at_utm_coordinates) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ux(500000.0, 500000.002), uy(5000000.0, 5000000.002);
  for (int round = 0; round < 30; ++round) {
    std::vector<Vec2> pts(60);
    for (auto& p : pts) p = {ux(rng), uy(rng)};
    Segments segs;
    std::uniform_int_distribution<Index> pick(0, 59);
    for (int s = 0; s < 8; ++s) {
      const Index a = pick(rng), b = pick(rng);
      if (a != b) segs.push_back({a, b});
    }
    const auto r = sorted_edges(run(pts, segs));
    CHECK_MSG(violations(r) == 0, "round " << round);
  }
}
