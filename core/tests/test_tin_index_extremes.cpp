// Point location on TINs at the ends of the double range: subnormal extents,
// extents that overflow (hi - lo > DBL_MAX), and non-finite queries. Every
// query must give the triangle that brute force over owns() gives (or none),
// and nothing may read outside the grid (run under ASan + UBSan by ctest).
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "blcore/tin.hpp"
#include "check.hpp"

using blcore::Index;
using blcore::kNoNeighbor;
using blcore::TinIndex;
using blcore::Vec2;
using Tri = std::array<Index, 3>;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Two triangles on the quadrilateral (u, 0), (2u, 0), (2u, 2u), (0, u):
// the same shape at any unit u.
struct Quad {
  std::vector<Vec2> vertices;
  std::vector<Tri> triangles{{0, 1, 2}, {0, 2, 3}};
  std::vector<Tri> neighbors{{kNoNeighbor, 1, kNoNeighbor}, {kNoNeighbor, kNoNeighbor, 0}};
  explicit Quad(double u, double shift = 0)
      : vertices{{u + shift, 0}, {2 * u + shift, 0}, {2 * u + shift, 2 * u}, {shift, u}} {}
};

Index brute_owner(const TinIndex& tin, Vec2 q) {
  for (Index t = 0; t < static_cast<Index>(tin.triangles().size()); ++t) {
    if (tin.owns(t, q)) return t;
  }
  return kNoNeighbor;
}

void check_queries(const TinIndex& tin, double u, double shift) {
  std::vector<Vec2> queries;
  for (int i = -1; i <= 5; ++i) {
    for (int j = -1; j <= 5; ++j) queries.push_back({shift + i * u / 2, j * u / 2});
  }
  queries.push_back({kNaN, 0});
  queries.push_back({0, kNaN});
  queries.push_back({kInf, u});
  queries.push_back({-kInf, -kInf});
  queries.push_back({shift + 1.5 * u, kInf});
  // The many-query path (sorted by cell) as well as the single one.
  std::vector<Vec2> many;
  for (int r = 0; r < 40; ++r) many.insert(many.end(), queries.begin(), queries.end());
  const std::vector<Index> got = tin.locate(many);
  for (size_t i = 0; i < many.size(); ++i) {
    const Index want = brute_owner(tin, many[i]);
    CHECK_MSG(got[i] == want, "query (" << many[i].x << ", " << many[i].y << ") at unit " << u);
    CHECK(tin.locate(many[i]) == want);
  }
  CHECK(tin.locate(Vec2{shift + 1.5 * u, 0.5 * u}) != kNoNeighbor);
}

}  // namespace

TEST_CASE(subnormal_extent_locates_exactly) {
  for (double u : {0x1p-1074, 0x1p-1070, 1e-320, 0x1p-1000, 0x1p-962}) {
    const Quad q(u);
    const TinIndex tin(q.vertices, q.triangles, q.neighbors);
    check_queries(tin, u, 0);
  }
}

TEST_CASE(extent_beyond_the_largest_double_locates_exactly) {
  // A unit of 2^1021: the quad spans 2^1022 .. 2^1023 on x after the shift,
  // and hi - lo over both axes together can overflow on the diagonal pair.
  for (double u : {0x1p960, 0x1p1000, 0x1p1021}) {
    const Quad q(u, -u);
    const TinIndex tin(q.vertices, q.triangles, q.neighbors);
    check_queries(tin, u, -u);
  }
  // hi.x - lo.x overflows: vertices at -1.5e308 and +1.5e308.
  const std::vector<Vec2> v{{-1.5e308, 0}, {1.5e308, 0}, {1.5e308, 1e308}, {-1.5e308, 1e308}};
  const std::vector<Tri> t{{0, 1, 2}, {0, 2, 3}};
  const std::vector<Tri> n{{kNoNeighbor, 1, kNoNeighbor}, {kNoNeighbor, kNoNeighbor, 0}};
  const TinIndex tin(v, t, n);
  for (Vec2 q :
       {Vec2{0, 5e307}, Vec2{-1e308, 1e307}, Vec2{1.4e308, 9e307}, Vec2{kInf, 0}, Vec2{0, kNaN}}) {
    CHECK(tin.locate(q) == brute_owner(tin, q));
  }
  CHECK(tin.locate(Vec2{0, 5e307}) != kNoNeighbor);
}

TEST_CASE(mixed_scales_on_one_axis_locate_exactly) {
  // Tiny in y, ordinary in x: one axis gets one cell, the other many.
  // Strip i: a = (i, 0), b = (i, e), c = (i + 1, 0), d = (i + 1, e), split
  // into (a, c, d) and (a, d, b); neighbour j is opposite vertex j.
  const int k = 64;
  const double e = 0x1p-1070;
  std::vector<Vec2> v;
  std::vector<Tri> t, n;
  for (int i = 0; i <= k; ++i) {
    v.push_back({static_cast<double>(i), 0});
    v.push_back({static_cast<double>(i), e});
  }
  for (Index i = 0; i < k; ++i) {
    const Index a = 2 * i, b = 2 * i + 1, c = 2 * i + 2, d = 2 * i + 3;
    t.push_back({a, c, d});
    t.push_back({a, d, b});
    n.push_back({i + 1 < k ? 2 * (i + 1) + 1 : kNoNeighbor, 2 * i + 1, kNoNeighbor});
    n.push_back({kNoNeighbor, i > 0 ? 2 * (i - 1) : kNoNeighbor, 2 * i});
  }
  const TinIndex tin(v, t, n);
  for (int i = 0; i < 4 * k; ++i) {
    const Vec2 q{i * 0.25 + 0.1, e / 2};
    CHECK(tin.locate(q) == brute_owner(tin, q));
    CHECK(tin.locate(q) != kNoNeighbor);
  }
}
