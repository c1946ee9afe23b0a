// The argument checks shared by the contour kernels (lines and bands).
#pragma once

#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

namespace blcore::detail {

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
