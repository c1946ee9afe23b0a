// Natural-neighbour interpolation: linear precision, vertices exact, the
// cavity blocked by constraints (run under ASan/UBSan by `make test`; the
// Python suite compares against Sibson's Voronoi-area definition).
#include <cmath>
#include <random>
#include <vector>

#include "blcore/cdt.hpp"
#include "blcore/natural_neighbor.hpp"
#include "blcore/tin.hpp"
#include "check.hpp"

using blcore::Index;
using blcore::Vec2;

TEST_CASE(reproduces_planes_and_vertices) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  std::vector<Vec2> pts(500);
  for (auto& p : pts) p = {u(rng), u(rng)};
  const auto cdt = blcore::triangulate(pts, {}, {});
  std::vector<double> z(cdt.vertices.size());
  for (size_t i = 0; i < z.size(); ++i)
    z[i] = 2.0 + 0.5 * cdt.vertices[i].x - 0.25 * cdt.vertices[i].y;
  const blcore::TinIndex tin(cdt.vertices, cdt.triangles, cdt.neighbors);
  std::vector<Vec2> q;
  for (int i = 0; i < 200; ++i) q.push_back({20 + 0.6 * u(rng), 20 + 0.6 * u(rng)});
  q.push_back(cdt.vertices[7]);
  blcore::NaturalNeighborStats stats;
  const auto v = blcore::interpolate_natural_neighbor(tin, z, {}, q, &stats);
  for (size_t i = 0; i < q.size(); ++i) {
    CHECK_NEAR(v[i], 2.0 + 0.5 * q[i].x - 0.25 * q[i].y, 1e-9);
  }
  CHECK_EQ(v.back(), z[7]);
  CHECK(stats.sibson > 190);
}

TEST_CASE(constraint_blocks_the_cavity) {
  // Left half at 0, right half at 10, a constraint along x = 0 at height 0.
  std::vector<Vec2> pts;
  std::vector<double> z;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.05, 5.0), v(-5.0, 5.0);
  for (int i = 0; i < 60; ++i) {
    pts.push_back({-u(rng), v(rng)});
    z.push_back(0.0);
    pts.push_back({u(rng), v(rng)});
    z.push_back(10.0);
  }
  const Index a = static_cast<Index>(pts.size());
  pts.push_back({0, -6});
  pts.push_back({0, 6});
  z.push_back(0.0);
  z.push_back(0.0);
  const std::vector<std::array<Index, 2>> segs{{a, a + 1}};
  const auto cdt = blcore::triangulate(pts, z, segs);
  const blcore::TinIndex tin(cdt.vertices, cdt.triangles, cdt.neighbors);
  std::vector<Vec2> q;
  for (int i = -4; i <= 4; ++i) q.push_back({-0.01, static_cast<double>(i)});
  const auto blocked = blcore::interpolate_natural_neighbor(tin, cdt.z, cdt.constrained_edges, q);
  // The same points without the constraint: heights leak across x = 0.
  const auto dt = blcore::triangulate(pts, z, {});
  const blcore::TinIndex free_tin(dt.vertices, dt.triangles, dt.neighbors);
  const auto free = blcore::interpolate_natural_neighbor(free_tin, dt.z, {}, q);
  for (size_t i = 0; i < q.size(); ++i) {
    CHECK_EQ(blocked[i], 0.0);
    CHECK(free[i] > 0.0);
  }
}
