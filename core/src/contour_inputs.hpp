// What the contour kernels (lines and bands) share: their argument checks and
// the point where an edge crosses a level.
#pragma once

#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

#include "blcore/predicates.hpp"

namespace blcore::detail {

/// The point of edge pa -> pb (z za -> zb, za != zb, h strictly between or
/// equal to one end) at level h: pa + s (pb - pa) with s = (h - za) / (zb - za).
/// Where a difference overflows (coordinates or z near +-1e308 on both sides
/// of 0), the same point is computed from halves, which cannot overflow, so
/// the crossing stays finite; elsewhere the arithmetic is the plain formula.
inline Vec2 level_crossing(const Vec2& pa, const Vec2& pb, double za, double zb, double h) {
  if (za == h) return pa;
  if (zb == h) return pb;
  double s = (h - za) / (zb - za);
  if (!std::isfinite(s)) s = (0.5 * h - 0.5 * za) / (0.5 * zb - 0.5 * za);
  auto along = [s](double a, double b) {
    const double d = b - a;
    return std::isfinite(d) ? a + s * d : 2.0 * (0.5 * a + s * (0.5 * b - 0.5 * a));
  };
  return {along(pa.x, pb.x), along(pa.y, pb.y)};
}

/// Throws std::invalid_argument naming the first problem: z not one value
/// per vertex, a non-finite z (by vertex), or a non-finite level (by index).
inline void check_contour_inputs(size_t vertex_count, std::span<const double> z,
                                 std::span<const double> levels) {
  if (z.size() != vertex_count) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(vertex_count) + " vertices");
  }
  for (size_t v = 0; v < z.size(); ++v) {
    if (!std::isfinite(z[v])) {
      throw std::invalid_argument("z of vertex " + std::to_string(v) + " is not finite");
    }
  }
  for (size_t k = 0; k < levels.size(); ++k) {
    if (!std::isfinite(levels[k])) {
      throw std::invalid_argument("level " + std::to_string(k) + " is not finite");
    }
  }
}

}  // namespace blcore::detail
