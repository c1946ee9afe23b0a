// Linear (facet) interpolation on a TIN.
#include <limits>
#include <stdexcept>
#include <string>

#include "blcore/tin.hpp"

namespace blcore {

double TinIndex::plane_value(Index t, std::span<const double> z, Vec2 q) const {
  const auto& T = triangles_[t];
  return Facet(vertices_[T[0]], vertices_[T[1]], vertices_[T[2]], z[T[0]], z[T[1]], z[T[2]])
      .value(q);
}

std::vector<double> TinIndex::interpolate_linear(std::span<const double> z,
                                                 std::span<const Vec2> queries) const {
  if (z.size() != vertices_.size()) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(vertices_.size()) + " vertices");
  }
  std::vector<double> out(queries.size(), std::numeric_limits<double>::quiet_NaN());
  locate_many(queries, cache_friendly_order(queries), out, z, {});
  return out;
}

}  // namespace blcore
