// Linear (facet) interpolation on a TIN.
#include <limits>
#include <stdexcept>
#include <string>

#include "blcore/tin.hpp"

namespace blcore {

double TinIndex::plane_value(Index t, std::span<const double> z, Vec2 q) const {
  const auto& T = triangles_[t];
  const Vec2& a = vertices_[T[0]];
  const Vec2& b = vertices_[T[1]];
  const Vec2& c = vertices_[T[2]];
  // A query on a vertex gets that vertex's z bit for bit (the formula below
  // would round it); this also makes every triangle of a fan agree there.
  for (Index v : T) {
    if (vertices_[v].x == q.x && vertices_[v].y == q.y) return z[v];
  }
  // Barycentric weights as sub-triangle areas taken relative to q, so large
  // (e.g. UTM) coordinates cancel before any product is formed.
  const double ax = a.x - q.x, ay = a.y - q.y;
  const double bx = b.x - q.x, by = b.y - q.y;
  const double cx = c.x - q.x, cy = c.y - q.y;
  const double wa = bx * cy - by * cx;  // area (q, b, c)
  const double wb = cx * ay - cy * ax;  // area (q, c, a)
  const double wc = ax * by - ay * bx;  // area (q, a, b)
  // Relative to z[a] so that a flat triangle (a lake) gives its level
  // exactly: both differences are then zero, whatever the weights.
  const double za = z[T[0]];
  return za + (wb * (z[T[1]] - za) + wc * (z[T[2]] - za)) / (wa + wb + wc);
}

std::vector<double> TinIndex::interpolate_linear(std::span<const double> z,
                                                 std::span<const Vec2> queries) const {
  if (z.size() != vertices_.size()) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(vertices_.size()) + " vertices");
  }
  std::vector<double> out(queries.size(), std::numeric_limits<double>::quiet_NaN());
  for (size_t i : cache_friendly_order(queries)) {
    const Index t = locate(queries[i]);
    if (t != kNoNeighbor) out[i] = plane_value(t, z, queries[i]);
  }
  return out;
}

}  // namespace blcore
