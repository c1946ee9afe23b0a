#include "blcore/spatial_order.hpp"

#include "hilbert_order.hpp"

namespace blcore {

std::vector<Index> spatial_order(std::span<const Vec2> points) {
  return detail::hilbert_order(points);
}

}  // namespace blcore
