// Unit tests of the terrain kernels on TINs: point location (ownership rule,
// holes), linear interpolation, rasterization, contours and region labels.
// Small hand-made TINs pin the degenerate cases (queries on edges and
// vertices, pixel centres on edges, vertices exactly at a contour level);
// random TINs check the invariants against brute force.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include "blcore/cdt.hpp"
#include "blcore/contour.hpp"
#include "blcore/rasterize.hpp"
#include "blcore/regions.hpp"
#include "blcore/tin.hpp"
#include "check.hpp"

using blcore::Index;
using blcore::kNoNeighbor;
using blcore::Polyline;
using blcore::TinIndex;
using blcore::Vec2;
using Tri = std::array<Index, 3>;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Mesh {
  std::vector<Vec2> vertices;
  std::vector<Tri> triangles;
  std::vector<Tri> neighbors;
  std::vector<std::array<Index, 2>> constrained_edges;
  TinIndex index() const { return TinIndex(vertices, triangles, neighbors); }
};

Mesh cdt(const std::vector<Vec2>& pts, const std::vector<std::array<Index, 2>>& segs = {}) {
  blcore::CdtResult r = blcore::triangulate(pts, {}, segs);
  return {r.vertices, r.triangles, r.neighbors, r.constrained_edges};
}

// (n x n) lattice of integer points 0..n-1, row-major (id = y * n + x).
std::vector<Vec2> lattice(int n) {
  std::vector<Vec2> pts;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) pts.push_back({double(x), double(y)});
  }
  return pts;
}

std::vector<Vec2> random_points(int n, std::uint32_t seed, double size = 100.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, size);
  std::vector<Vec2> pts(n);
  for (Vec2& p : pts) p = {u(rng), u(rng)};
  return pts;
}

Vec2 centroid(const Mesh& m, Index t) {
  const auto& T = m.triangles[t];
  const Vec2 &a = m.vertices[T[0]], &b = m.vertices[T[1]], &c = m.vertices[T[2]];
  return {(a.x + b.x + c.x) / 3, (a.y + b.y + c.y) / 3};
}

// Drops the triangles `drop` says to, renumbering ids; neighbours that were
// dropped become kNoNeighbor (a hole or a bay in the TIN).
template <class Pred>
Mesh remove_triangles(const Mesh& m, Pred drop) {
  std::vector<Index> new_id(m.triangles.size(), kNoNeighbor);
  Mesh out{m.vertices, {}, {}, m.constrained_edges};
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (drop(static_cast<Index>(t))) continue;
    new_id[t] = static_cast<Index>(out.triangles.size());
    out.triangles.push_back(m.triangles[t]);
  }
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    if (new_id[t] == kNoNeighbor) continue;
    Tri n = m.neighbors[t];
    for (Index& k : n) k = (k == kNoNeighbor) ? kNoNeighbor : new_id[k];
    out.neighbors.push_back(n);
  }
  return out;
}

// Brute force: lowest triangle owning q, and whether any closed triangle contains q.
Index brute_owner(const TinIndex& tin, Vec2 q) {
  for (Index t = 0; t < static_cast<Index>(tin.triangles().size()); ++t) {
    if (tin.owns(t, q)) return t;
  }
  return kNoNeighbor;
}

int owner_count(const TinIndex& tin, Vec2 q) {
  int n = 0;
  for (Index t = 0; t < static_cast<Index>(tin.triangles().size()); ++t) n += tin.owns(t, q);
  return n;
}

bool in_closed_triangle(const TinIndex& tin, Vec2 q) {
  for (const Tri& T : tin.triangles()) {
    const auto V = tin.vertices();
    if (blcore::orient2d(V[T[0]], V[T[1]], q) >= 0 && blcore::orient2d(V[T[1]], V[T[2]], q) >= 0 &&
        blcore::orient2d(V[T[2]], V[T[0]], q) >= 0) {
      return true;
    }
  }
  return false;
}

bool on_boundary_vertex(const TinIndex& tin, Vec2 q) {
  const auto V = tin.vertices();
  for (size_t t = 0; t < tin.triangles().size(); ++t) {
    for (int i = 0; i < 3; ++i) {
      if (tin.neighbors()[t][i] != kNoNeighbor) continue;
      for (int k : {1, 2}) {
        const Vec2& v = V[tin.triangles()[t][(i + k) % 3]];
        if (v.x == q.x && v.y == q.y) return true;
      }
    }
  }
  return false;
}

// Every query kind on the lattice: vertices, edge midpoints (all exactly
// representable), cell centres, random points, and points outside.
std::vector<Vec2> lattice_queries(int n) {
  std::vector<Vec2> q;
  for (int y = -2; y <= 2 * n; ++y) {
    for (int x = -2; x <= 2 * n; ++x) q.push_back({x * 0.5, y * 0.5});
  }
  for (Vec2 p : random_points(500, 7, n - 1.0)) q.push_back(p);
  q.push_back({kNaN, 1.0});
  q.push_back({1.0, kNaN});
  return q;
}

void check_location(const TinIndex& tin, const std::vector<Vec2>& queries) {
  const std::vector<Index> got = tin.locate(queries);
  for (size_t i = 0; i < queries.size(); ++i) {
    const Vec2 q = queries[i];
    CHECK_MSG(got[i] == brute_owner(tin, q), "q=(" << q.x << "," << q.y << ") got " << got[i]);
    // Coverage: every point of the closed domain belongs to some triangle.
    CHECK_MSG((got[i] != kNoNeighbor) == in_closed_triangle(tin, q),
              "q=(" << q.x << "," << q.y << ")");
    // Uniqueness: only boundary vertices may have several owners.
    if (got[i] != kNoNeighbor && !on_boundary_vertex(tin, q)) {
      CHECK_MSG(owner_count(tin, q) == 1, "q=(" << q.x << "," << q.y << ")");
    }
  }
}

double terrain_z(Vec2 p) {
  return 50.0 + 20.0 * std::sin(p.x * 0.07) * std::cos(p.y * 0.05) + 0.3 * p.x;
}

std::vector<double> z_of(const std::vector<Vec2>& v, double (*f)(Vec2)) {
  std::vector<double> z(v.size());
  for (size_t i = 0; i < v.size(); ++i) z[i] = f(v[i]);
  return z;
}

}  // namespace

// ---------------------------------------------------------------- location

TEST_CASE(locate_on_lattice_vertices_edges_and_outside) {
  const Mesh m = cdt(lattice(5));
  const TinIndex tin = m.index();
  check_location(tin, lattice_queries(5));
  CHECK_EQ(tin.locate(Vec2{-0.5, 2.0}), kNoNeighbor);
  CHECK_EQ(tin.locate(Vec2{2.0, 4.0 + 1e-12}), kNoNeighbor);
  CHECK(tin.locate(Vec2{2.0, 4.0}) != kNoNeighbor);  // on the hull edge
  CHECK(tin.locate(Vec2{4.0, 4.0}) != kNoNeighbor);  // hull corner
}

TEST_CASE(locate_with_holes_and_a_bay) {
  const Mesh full = cdt(lattice(7));
  // A hole around (2.5, 2.5) and a bay cut from the right side: queries in
  // them are outside, their rims still belong to the remaining triangles.
  const Mesh m = remove_triangles(full, [&](Index t) {
    const Vec2 c = centroid(full, t);
    const bool hole = c.x > 2 && c.x < 3 && c.y > 2 && c.y < 3;
    const bool bay = c.x > 4 && c.y > 1 && c.y < 5;
    return hole || bay;
  });
  const TinIndex tin = m.index();
  check_location(tin, lattice_queries(7));
  CHECK_EQ(tin.locate(Vec2{2.5, 2.5}), kNoNeighbor);
  CHECK_EQ(tin.locate(Vec2{5.5, 3.0}), kNoNeighbor);
  CHECK(tin.locate(Vec2{2.0, 2.5}) != kNoNeighbor);
  CHECK(tin.locate(Vec2{6.0, 0.5}) != kNoNeighbor);
}

TEST_CASE(locate_random_tin_matches_brute_force) {
  const Mesh full = cdt(random_points(300, 11));
  const Mesh m = remove_triangles(full, [&](Index t) {
    const Vec2 c = centroid(full, t);
    return std::hypot(c.x - 50, c.y - 50) < 15;
  });
  const TinIndex tin = m.index();
  std::vector<Vec2> q = random_points(2000, 12, 110.0);
  for (Vec2& p : q) p = {p.x - 5, p.y - 5};
  for (const Vec2& v : m.vertices) q.push_back(v);
  for (const Tri& T : m.triangles) {  // edge points (rounded, so near edges)
    q.push_back({(m.vertices[T[0]].x + m.vertices[T[1]].x) / 2,
                 (m.vertices[T[0]].y + m.vertices[T[1]].y) / 2});
  }
  check_location(tin, q);
}

TEST_CASE(borrowing_index_reads_the_callers_arrays) {
  const Mesh m = cdt(random_points(300, 13));
  using S = TinIndex::Storage;
  const TinIndex copy = m.index();
  const TinIndex borrowed(m.vertices, m.triangles, m.neighbors, S::kBorrow, S::kBorrow);
  CHECK(!copy.borrows_vertices() && !copy.borrows_topology());
  CHECK(borrowed.borrows_vertices() && borrowed.borrows_topology());
  CHECK(borrowed.vertices().data() == m.vertices.data());
  CHECK(borrowed.triangles().data() == m.triangles.data());
  CHECK(copy.triangles().data() != m.triangles.data());
  const std::vector<Vec2> q = random_points(1000, 14, 100.0);
  CHECK(borrowed.locate(q) == copy.locate(q));
  // Moving an index that owns its copy keeps its spans valid.
  TinIndex moved = m.index();
  const TinIndex target = std::move(moved);
  CHECK(target.locate(q) == copy.locate(q));
}

TEST_CASE(tin_rejects_invalid_meshes) {
  const std::vector<Vec2> v = {{0, 0}, {1, 0}, {0, 1}};
  const std::vector<Tri> ccw = {{0, 1, 2}}, cw = {{0, 2, 1}}, bad_id = {{0, 1, 3}};
  const std::vector<Tri> none = {{-1, -1, -1}}, self = {{0, -1, -1}};
  bool threw = false;
  try {
    TinIndex(v, cw, none);
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
  threw = false;
  try {
    TinIndex(v, bad_id, none);
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
  threw = false;
  try {
    TinIndex(v, ccw, self);
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
  const TinIndex ok(v, ccw, none);
  CHECK_EQ(ok.locate(Vec2{0.25, 0.25}), 0);
  const TinIndex empty({}, {}, {});
  CHECK_EQ(empty.locate(Vec2{0, 0}), kNoNeighbor);
}

// ----------------------------------------------------------- interpolation

TEST_CASE(interpolate_linear_reproduces_a_plane_and_vertex_values) {
  const Mesh m = cdt(random_points(200, 3));
  const TinIndex tin = m.index();
  std::vector<double> plane(m.vertices.size()), rough(m.vertices.size());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1000, 1000);
  for (size_t i = 0; i < m.vertices.size(); ++i) {
    plane[i] = 2.5 * m.vertices[i].x - 1.25 * m.vertices[i].y + 7.0;
    rough[i] = u(rng);
  }
  std::vector<Vec2> q = random_points(1000, 4);
  const std::vector<double> zp = tin.interpolate_linear(plane, q);
  for (size_t i = 0; i < q.size(); ++i) {
    if (std::isnan(zp[i])) {
      CHECK_EQ(tin.locate(q[i]), kNoNeighbor);
      continue;
    }
    CHECK_NEAR(zp[i], 2.5 * q[i].x - 1.25 * q[i].y + 7.0, 1e-10);
  }
  // At a vertex: that vertex's z exactly, whatever triangle owns it.
  const std::vector<double> zv = tin.interpolate_linear(rough, m.vertices);
  for (size_t i = 0; i < m.vertices.size(); ++i) CHECK_EQ(zv[i], rough[i]);
  const std::vector<double> out = tin.interpolate_linear(rough, std::vector<Vec2>{{-1, -1}});
  CHECK(std::isnan(out[0]));
  bool threw = false;
  try {
    tin.interpolate_linear(std::vector<double>(3), q);
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
}

// ----------------------------------------------------------- rasterization

namespace {

void check_raster_matches_interpolation(const Mesh& m, const std::vector<double>& z,
                                        const blcore::RasterGrid& g, int threads) {
  const TinIndex tin = m.index();
  const std::vector<float> img = blcore::rasterize(tin, z, g, 0, g.height, threads);
  REQUIRE(img.size() == static_cast<size_t>(g.width) * g.height);
  std::vector<Vec2> centres;
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      centres.push_back({g.x0 + (c + 0.5) * g.dx, g.y_top - (r + 0.5) * g.dy});
    }
  }
  const std::vector<double> ref = tin.interpolate_linear(z, centres);
  int covered = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const float want = static_cast<float>(ref[i]);
    const bool same = std::isnan(want) ? std::isnan(img[i]) : img[i] == want;
    CHECK_MSG(same, "pixel " << i << " at (" << centres[i].x << "," << centres[i].y
                             << "): " << img[i] << " vs " << want);
    covered += !std::isnan(want);
  }
  CHECK(covered > 0);
  // Windows written separately and other thread counts give the same bits.
  std::vector<float> pieced;
  for (int r0 = 0; r0 < g.height; r0 += 7) {
    const std::vector<float> part = blcore::rasterize(tin, z, g, r0, std::min(g.height, r0 + 7), 3);
    pieced.insert(pieced.end(), part.begin(), part.end());
  }
  REQUIRE(pieced.size() == img.size());
  CHECK(std::memcmp(pieced.data(), img.data(), img.size() * sizeof(float)) == 0);
}

}  // namespace

TEST_CASE(rasterize_centres_on_edges_and_vertices) {
  // Centres at multiples of 0.5 hit lattice vertices, edges and diagonals,
  // including the hull and the rim of a hole.
  const Mesh full = cdt(lattice(6));
  const Mesh m = remove_triangles(full, [&](Index t) {
    const Vec2 c = centroid(full, t);
    return c.x > 2 && c.x < 3 && c.y > 2 && c.y < 3;
  });
  std::vector<double> z(m.vertices.size());
  for (size_t i = 0; i < z.size(); ++i)
    z[i] = 3 * m.vertices[i].x + 17 * m.vertices[i].y * m.vertices[i].y;
  check_raster_matches_interpolation(m, z, {-0.75, 5.75, 0.5, 0.5, 14, 14}, 1);
  check_raster_matches_interpolation(m, z, {-0.75, 5.75, 0.5, 0.5, 14, 14}, 2);
}

TEST_CASE(rasterize_random_terrain) {
  const Mesh full = cdt(random_points(400, 21));
  const Mesh m = remove_triangles(full, [&](Index t) {
    const Vec2 c = centroid(full, t);
    return std::hypot(c.x - 30, c.y - 60) < 12;
  });
  const std::vector<double> z = z_of(m.vertices, terrain_z);
  check_raster_matches_interpolation(m, z, {-3.1, 104.2, 0.73, 0.61, 150, 180}, 2);
}

TEST_CASE(rasterize_validates_arguments) {
  const Mesh m = cdt(lattice(3));
  const TinIndex tin = m.index();
  const std::vector<double> z(m.vertices.size(), 1.0);
  int threw = 0;
  try {
    blcore::rasterize(tin, z, {0, 2, 0, 1, 2, 2}, 0, 2, 1);
  } catch (const std::invalid_argument&) { ++threw; }
  try {
    blcore::rasterize(tin, z, {0, 2, 1, 1, 2, 2}, 1, 3, 1);
  } catch (const std::invalid_argument&) { ++threw; }
  try {
    blcore::rasterize(tin, {}, {0, 2, 1, 1, 2, 2}, 0, 2, 1);
  } catch (const std::invalid_argument&) { ++threw; }
  CHECK_EQ(threw, 3);
  CHECK(blcore::rasterize(tin, z, {0, 2, 1, 1, 2, 2}, 1, 1, 1).empty());
  const std::vector<float> img = blcore::rasterize(tin, z, {0, 2, 1, 1, 3, 3}, 0, 3, 1);
  CHECK(img[0] == 1.0f && std::isnan(img[2]) && std::isnan(img[8]));
}

// ---------------------------------------------------------------- contours

namespace {

// Gradient of the plane of triangle t.
Vec2 gradient(const TinIndex& tin, const std::vector<double>& z, Index t) {
  const auto& T = tin.triangles()[t];
  const Vec2 &a = tin.vertices()[T[0]], &b = tin.vertices()[T[1]], &c = tin.vertices()[T[2]];
  const double ux = b.x - a.x, uy = b.y - a.y, vx = c.x - a.x, vy = c.y - a.y;
  const double du = z[T[1]] - z[T[0]], dv = z[T[2]] - z[T[0]];
  const double det = ux * vy - uy * vx;
  return {(du * vy - dv * uy) / det, (dv * ux - du * vx) / det};
}

// Every vertex at the level, rings closed, higher ground on the left, no
// repeated consecutive points. Returns the number of polylines checked.
size_t check_contours(const TinIndex& tin, const std::vector<double>& z,
                      const std::vector<double>& levels) {
  const auto all = blcore::contours(tin, z, levels);
  REQUIRE(all.size() == levels.size());
  const double scale = 1.0 + *std::max_element(z.begin(), z.end(), [](double a, double b) {
                         return std::fabs(a) < std::fabs(b);
                       });
  size_t n = 0;
  for (size_t k = 0; k < levels.size(); ++k) {
    const double h = levels[k];
    for (const Polyline& line : all[k]) {
      ++n;
      REQUIRE(line.points.size() >= 2);
      // A point on a boundary edge may round to just outside the TIN: then
      // evaluate it on the plane of its segment's triangle.
      std::vector<double> at = tin.interpolate_linear(z, line.points);
      for (size_t i = 0; i < at.size(); ++i) {
        if (!std::isnan(at[i])) continue;
        const size_t j = (i == 0) ? 1 : i - 1;
        const Vec2 mid = {(line.points[i].x + line.points[j].x) / 2,
                          (line.points[i].y + line.points[j].y) / 2};
        const Index t = tin.locate(mid);
        REQUIRE(t != kNoNeighbor);
        at[i] = tin.plane_value(t, z, line.points[i]);
      }
      for (double v : at) CHECK_MSG(std::fabs(v - h) <= 1e-9 * std::fabs(scale), v << " vs " << h);
      const Vec2 &f = line.points.front(), &b = line.points.back();
      CHECK_EQ(line.closed, f.x == b.x && f.y == b.y);
      for (size_t i = 0; i + 1 < line.points.size(); ++i) {
        const Vec2 p = line.points[i], q = line.points[i + 1];
        CHECK(p.x != q.x || p.y != q.y);
        const Vec2 mid = {(p.x + q.x) / 2, (p.y + q.y) / 2};
        const Index t = tin.locate(mid);
        REQUIRE(t != kNoNeighbor);
        const Vec2 g = gradient(tin, z, t);
        // left normal of p->q is (-(q.y - p.y), q.x - p.x)
        CHECK_MSG(-(q.y - p.y) * g.x + (q.x - p.x) * g.y > 0, "level " << h);
      }
    }
  }
  return n;
}

}  // namespace

TEST_CASE(contours_on_random_terrain) {
  const Mesh full = cdt(random_points(500, 31));
  const Mesh m = remove_triangles(full, [&](Index t) {
    const Vec2 c = centroid(full, t);
    return std::hypot(c.x - 70, c.y - 40) < 10;
  });
  const TinIndex tin = m.index();
  const std::vector<double> z = z_of(m.vertices, terrain_z);
  std::vector<double> levels;
  for (double h = 20; h <= 90; h += 2.5) levels.push_back(h);
  levels.push_back(45.0);  // duplicate level: same lines again
  const size_t n = check_contours(tin, z, levels);
  CHECK(n > 20);
  const auto all = blcore::contours(tin, z, levels);
  const size_t k45 = static_cast<size_t>(std::find(levels.begin(), levels.end(), 45.0) -
                                         levels.begin());
  REQUIRE(all[k45].size() == all.back().size());
  // Open lines end on the boundary (hull or hole rim): both ends lie on an
  // edge without neighbour, up to the rounding of the crossing point.
  auto on_boundary = [&](Vec2 p) {
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      for (int i = 0; i < 3; ++i) {
        if (m.neighbors[t][i] != kNoNeighbor) continue;
        const Vec2 a = m.vertices[m.triangles[t][(i + 1) % 3]];
        const Vec2 b = m.vertices[m.triangles[t][(i + 2) % 3]];
        const double len = std::hypot(b.x - a.x, b.y - a.y);
        const double dist = std::fabs((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / len;
        const double along = ((p.x - a.x) * (b.x - a.x) + (p.y - a.y) * (b.y - a.y)) / len;
        if (dist < 1e-12 * 100 && along > -1e-12 && along < len + 1e-12) return true;
      }
    }
    return false;
  };
  size_t open = 0, closed = 0;
  for (const auto& level : all) {
    for (const Polyline& l : level) {
      (l.closed ? closed : open)++;
      if (!l.closed) {
        CHECK(on_boundary(l.points.front()));
        CHECK(on_boundary(l.points.back()));
      }
    }
  }
  CHECK(open > 0);
  CHECK(closed > 0);
}

TEST_CASE(contour_through_vertices_exactly_at_level_is_unbroken) {
  // z = x on a 5x5 lattice: level 2 passes exactly through the column of
  // vertices x = 2, which count as above. One open line, x == 2 exactly,
  // running south (higher ground, x > 2, on its left).
  const Mesh m = cdt(lattice(5));
  const TinIndex tin = m.index();
  std::vector<double> z(m.vertices.size());
  for (size_t i = 0; i < z.size(); ++i) z[i] = m.vertices[i].x;
  const auto all = blcore::contours(tin, z, std::vector<double>{2.0});
  REQUIRE(all.size() == 1);
  REQUIRE(all[0].size() == 1);
  const Polyline& line = all[0][0];
  CHECK(!line.closed);
  CHECK_EQ(line.points.size(), size_t{5});
  for (size_t i = 0; i < line.points.size(); ++i) {
    CHECK_EQ(line.points[i].x, 2.0);
    CHECK_EQ(line.points[i].y, 4.0 - static_cast<double>(i));
  }
  check_contours(tin, z, {0.5, 1.0, 2.0, 3.0, 3.5});
}

TEST_CASE(contour_flat_triangles_at_level_give_nothing) {
  const Mesh m = cdt(lattice(5));
  const TinIndex tin = m.index();
  std::vector<double> flat(m.vertices.size(), 5.0);
  const auto none = blcore::contours(tin, flat, std::vector<double>{5.0, 4.0, 6.0});
  for (const auto& level : none) CHECK(level.empty());
  // A plateau at exactly 2 for x >= 2 next to a slope: its rim x == 2 is one
  // line; the flat triangles inside add nothing.
  std::vector<double> plateau(m.vertices.size());
  for (size_t i = 0; i < plateau.size(); ++i) plateau[i] = std::min(m.vertices[i].x, 2.0);
  const auto rim = blcore::contours(tin, plateau, std::vector<double>{2.0});
  REQUIRE(rim[0].size() == 1);
  CHECK_EQ(rim[0][0].points.size(), size_t{5});
  for (const Vec2& p : rim[0][0].points) CHECK_EQ(p.x, 2.0);
}

TEST_CASE(contour_ridge_exactly_at_level_is_traced_from_both_sides) {
  // z = -|x - 2|: the ridge x == 2 is exactly at level 0 with lower ground
  // on both sides, the limit of a thin region above the (perturbed) level:
  // two lines along x == 2, one each way; level -0.5 has one per flank.
  const Mesh m = cdt(lattice(5));
  const TinIndex tin = m.index();
  std::vector<double> z(m.vertices.size());
  for (size_t i = 0; i < z.size(); ++i) z[i] = -std::fabs(m.vertices[i].x - 2);
  const auto all = blcore::contours(tin, z, std::vector<double>{0.0, -0.5});
  REQUIRE(all[0].size() == 2);
  std::vector<Vec2> back = all[0][1].points;
  std::reverse(back.begin(), back.end());
  REQUIRE(back.size() == all[0][0].points.size());
  for (size_t i = 0; i < back.size(); ++i) {
    CHECK_EQ(back[i].x, 2.0);
    CHECK_EQ(all[0][0].points[i].x, back[i].x);
    CHECK_EQ(all[0][0].points[i].y, back[i].y);
  }
  CHECK_EQ(all[1].size(), size_t{2});
  check_contours(tin, z, {-0.5, -1.0, -1.5});
}

TEST_CASE(contour_ring_around_a_hill_is_closed_and_counter_clockwise) {
  const Mesh m = cdt(lattice(9));
  const TinIndex tin = m.index();
  std::vector<double> z(m.vertices.size());
  for (size_t i = 0; i < z.size(); ++i) {
    const double dx = m.vertices[i].x - 4, dy = m.vertices[i].y - 4;
    z[i] = 100 - dx * dx - dy * dy;
  }
  const auto all = blcore::contours(tin, z, std::vector<double>{95.5, 100.0});
  REQUIRE(all[0].size() == 1);
  const Polyline& ring = all[0][0];
  CHECK(ring.closed);
  double area2 = 0;
  for (size_t i = 0; i + 1 < ring.points.size(); ++i) {
    area2 += ring.points[i].x * ring.points[i + 1].y - ring.points[i + 1].x * ring.points[i].y;
  }
  CHECK(area2 > 0);  // hill inside, on the left: counter-clockwise
  CHECK(all[1].empty());  // the summit vertex alone is at 100: a point, dropped
  check_contours(tin, z, {95.5, 99.0, 90.0, 70.0, 64.0});
}

TEST_CASE(contours_validate_inputs) {
  const Mesh m = cdt(lattice(3));
  const TinIndex tin = m.index();
  std::vector<double> z(m.vertices.size(), 1.0);
  int threw = 0;
  try {
    blcore::contours(tin, z, std::vector<double>{kNaN});
  } catch (const std::invalid_argument&) { ++threw; }
  z[4] = kNaN;
  try {
    blcore::contours(tin, z, std::vector<double>{1.0});
  } catch (const std::invalid_argument&) { ++threw; }
  try {
    blcore::contours(tin, {}, std::vector<double>{1.0});
  } catch (const std::invalid_argument&) { ++threw; }
  CHECK_EQ(threw, 3);
}

// ------------------------------------------------------------------ regions

TEST_CASE(regions_separated_by_a_constrained_ring) {
  // Lattice 0..6 with a constrained square ring (1,1)-(5,1)-(5,5)-(1,5).
  const auto id = [](int x, int y) { return static_cast<Index>(y * 7 + x); };
  const Mesh m = cdt(
      lattice(7),
      {{id(1, 1), id(5, 1)}, {id(5, 1), id(5, 5)}, {id(5, 5), id(1, 5)}, {id(1, 5), id(1, 1)}});
  const TinIndex tin = m.index();
  const std::vector<Index> label = blcore::label_regions(tin, m.constrained_edges);
  REQUIRE(label.size() == m.triangles.size());
  std::set<Index> inside, outside;
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Vec2 c = centroid(m, static_cast<Index>(t));
    (c.x > 1 && c.x < 5 && c.y > 1 && c.y < 5 ? inside : outside).insert(label[t]);
  }
  CHECK_EQ(inside.size(), size_t{1});
  CHECK_EQ(outside.size(), size_t{1});
  CHECK(*inside.begin() != *outside.begin());
  CHECK_EQ(label[0], 0);  // labels in order of lowest triangle id
  // Without constraints everything is one region; a hole splitting the TIN
  // in two gives two.
  const std::vector<Index> one = blcore::label_regions(tin, {});
  CHECK(std::all_of(one.begin(), one.end(), [](Index l) { return l == 0; }));
  const Mesh cut = remove_triangles(m, [&](Index t) {
    const Vec2 c = centroid(m, t);
    return c.x > 3 && c.x < 4;
  });
  const std::vector<Index> two = blcore::label_regions(cut.index(), {});
  CHECK_EQ(*std::max_element(two.begin(), two.end()), 1);
  const std::vector<std::array<Index, 2>> bad = {{0, 99}};
  bool threw = false;
  try {
    blcore::label_regions(tin, bad);
  } catch (const std::invalid_argument&) { threw = true; }
  CHECK(threw);
}
