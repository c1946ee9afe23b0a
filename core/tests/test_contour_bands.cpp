// Unit tests of contour_bands() on small hand-made lattice TINs: level lines
// through vertices and along whole edges (constant-z edges), a ridge exactly
// at a level, a peak exactly at a level, holes, and bad levels.
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

#include "blcore/contour_bands.hpp"
#include "blcore/tin.hpp"
#include "check.hpp"

using blcore::BandPolygon;
using blcore::BandStats;
using blcore::Index;
using blcore::kNoNeighbor;
using blcore::TinIndex;
using blcore::Vec2;
using Tri = std::array<Index, 3>;

namespace {

struct Lattice {
  std::vector<Vec2> vertices;
  std::vector<double> z;
  std::vector<Tri> triangles;
  std::vector<Tri> neighbors;
};

// An n x n lattice of unit squares, each split by its diagonal; squares in
// `skip` (row-major ids) are left out (holes). z = f(x, y).
template <class F>
Lattice lattice(int n, F f, std::vector<int> skip = {}) {
  Lattice m;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      m.vertices.push_back({double(i), double(j)});
      m.z.push_back(f(double(i), double(j)));
    }
  }
  auto id = [n](int i, int j) { return Index(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      bool skipped = false;
      for (int s : skip) skipped |= s == j * n + i;
      if (skipped) continue;
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  // neighbour i is across the edge opposite vertex i
  std::map<std::pair<Index, Index>, Index> edge_owner;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      edge_owner[{m.triangles[t][(k + 1) % 3], m.triangles[t][(k + 2) % 3]}] = Index(t);
    }
  }
  for (const Tri& T : m.triangles) {
    Tri nb{};
    for (int k = 0; k < 3; ++k) {
      const auto it = edge_owner.find({T[(k + 2) % 3], T[(k + 1) % 3]});
      nb[k] = it == edge_owner.end() ? kNoNeighbor : it->second;
    }
    m.neighbors.push_back(nb);
  }
  return m;
}

double ring_area(const std::vector<Vec2>& r) {
  double a = 0;
  for (size_t i = 0; i + 1 < r.size(); ++i) a += r[i].x * r[i + 1].y - r[i + 1].x * r[i].y;
  return 0.5 * a;
}

double band_area(const std::vector<BandPolygon>& band) {
  double a = 0;
  for (const auto& p : band) {
    for (const auto& r : p.rings) a += ring_area(r);  // holes are negative
  }
  return a;
}

std::vector<std::vector<BandPolygon>> bands(const Lattice& m, std::vector<double> levels,
                                            BandStats* stats = nullptr) {
  const TinIndex tin(m.vertices, m.triangles, m.neighbors);
  return blcore::contour_bands(tin, m.z, levels, stats);
}

}  // namespace

TEST_CASE(plane_with_a_level_along_whole_edges) {
  // z = x: level 1 runs exactly along the vertical edges at x = 1.
  const Lattice m = lattice(2, [](double x, double) { return x; });
  BandStats stats;
  const auto b = bands(m, {0.5, 1.0, 1.5}, &stats);
  REQUIRE(b.size() == 4);
  for (const auto& band : b) {
    REQUIRE(band.size() == 1);
    CHECK_EQ(band[0].rings.size(), size_t(1));
    CHECK_EQ(band_area(band), 1.0);
    const auto& r = band[0].rings[0];
    CHECK(r.front().x == r.back().x && r.front().y == r.back().y);
    CHECK(ring_area(r) > 0);  // shell counter-clockwise
  }
  CHECK_EQ(stats.orphan_holes, size_t(0));
  CHECK_EQ(stats.extra_shells, size_t(0));
  CHECK_EQ(stats.cancelled_edges, size_t(0));
}

TEST_CASE(ridge_exactly_at_the_level_is_inside_the_band_below) {
  // z = 1 - |x - 1|: the ridge x = 1 is at exactly 1, between lower facets.
  const Lattice m = lattice(2, [](double x, double) { return 1.0 - std::fabs(x - 1.0); });
  const auto b = bands(m, {1.0});
  REQUIRE(b.size() == 2);
  REQUIRE(b[0].size() == 1);
  CHECK_EQ(b[0][0].rings.size(), size_t(1));  // no slit along the ridge
  CHECK_EQ(band_area(b[0]), 4.0);
  CHECK(b[1].empty());  // the region at >= 1 has no area
}

TEST_CASE(valley_exactly_at_the_level_is_inside_the_band_above) {
  const Lattice m = lattice(2, [](double x, double) { return std::fabs(x - 1.0); });
  const auto b = bands(m, {0.0});
  CHECK(b[0].empty());
  REQUIRE(b[1].size() == 1);
  CHECK_EQ(b[1][0].rings.size(), size_t(1));
  CHECK_EQ(band_area(b[1]), 4.0);
}

TEST_CASE(peak_at_a_level_and_a_flat_plateau) {
  const Lattice peak = lattice(2, [](double x, double y) { return x == 1 && y == 1 ? 1.0 : 0.0; });
  auto b = bands(peak, {1.0});
  CHECK(b[1].empty());
  CHECK_EQ(band_area(b[0]), 4.0);
  // a flat lattice at exactly a level lies in the band above it
  const Lattice flat = lattice(3, [](double, double) { return 5.0; });
  b = bands(flat, {4.0, 5.0, 6.0});
  CHECK(b[0].empty() && b[1].empty() && b[3].empty());
  REQUIRE(b[2].size() == 1);
  CHECK_EQ(band_area(b[2]), 9.0);
}

TEST_CASE(holes_and_bands_that_touch_at_a_point) {
  // A 3 x 3 lattice without its centre square: one polygon with one hole.
  const Lattice ring = lattice(3, [](double, double) { return 0.0; }, {4});
  auto b = bands(ring, {});
  REQUIRE(b.size() == 1 && b[0].size() == 1);
  REQUIRE(b[0][0].rings.size() == 2);
  CHECK(ring_area(b[0][0].rings[1]) < 0);  // hole clockwise
  CHECK_EQ(band_area(b[0]), 8.0);
  // Two squares meeting only at a corner (the others removed): two polygons.
  const Lattice bow = lattice(2, [](double, double) { return 0.0; }, {1, 2});
  b = bands(bow, {});
  REQUIRE(b[0].size() == 2);
  CHECK_EQ(b[0][0].rings.size(), size_t(1));
  CHECK_EQ(band_area(b[0]), 2.0);
}

TEST_CASE(saddle_areas_sum_to_the_domain) {
  const Lattice m = lattice(6, [](double x, double y) { return (x - 3) * (y - 3); });
  BandStats stats;
  const auto b = bands(m, {-4.0, -1.0, 0.0, 1.0, 4.0}, &stats);
  double total = 0;
  for (const auto& band : b) total += band_area(band);
  CHECK_NEAR(total, 36.0, 1e-12);
  CHECK_EQ(stats.orphan_holes + stats.extra_shells, size_t(0));
  // Level 0 runs along x = 3 and y = 3. The positive quadrants would meet
  // only at (3, 3), but the diagonals (3,2)-(4,3) and (2,3)-(3,4) are at 0
  // too, so triangles (3,2),(4,3),(3,3) and (2,3),(3,3),(3,4) are flat at
  // exactly 0, in band [0, 1): they join the quadrants into one polygon.
  CHECK_EQ(b[3].size(), size_t(1));
  CHECK_EQ(b[2].size(), size_t(2));  // [-1, 0): the negative quadrants, apart
}

TEST_CASE(bad_levels_are_refused) {
  const Lattice m = lattice(1, [](double x, double) { return x; });
  bool threw = false;
  try {
    bands(m, {1.0, 1.0});
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
  threw = false;
  try {
    bands(m, {std::nan("")});
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
}
