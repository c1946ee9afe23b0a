#include "blcore/spatial_order.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "chew/threads.hpp"
#include "hilbert_order.hpp"

namespace blcore {

std::vector<Index> spatial_order(std::span<const Vec2> points) {
  return detail::hilbert_order(points);
}

namespace {

void check_ids(std::span<const std::array<Index, 3>> rows, Index lo, Index end, const char* what) {
  for (size_t r = 0; r < rows.size(); ++r) {
    for (Index id : rows[r]) {
      if (id < lo || id >= end) {
        throw std::invalid_argument(std::string(what) + " row " + std::to_string(r) + ": id " +
                                    std::to_string(id) + " out of range");
      }
    }
  }
}

}  // namespace

OrderedMesh spatially_ordered(std::span<const double> vertices, size_t columns,
                              std::span<const std::array<Index, 3>> triangles,
                              std::span<const std::array<Index, 3>> neighbors,
                              std::span<const std::array<Index, 2>> edges) {
  if (columns < 2) throw std::invalid_argument("vertices need x and y columns");
  if (neighbors.size() != triangles.size()) {
    throw std::invalid_argument("neighbors has " + std::to_string(neighbors.size()) +
                                " rows, triangles has " + std::to_string(triangles.size()));
  }
  const size_t n = vertices.size() / columns;
  const auto n_ids = static_cast<Index>(n);
  check_ids(triangles, 0, n_ids, "triangles");
  check_ids(neighbors, kNoNeighbor, static_cast<Index>(triangles.size()), "neighbors");
  for (size_t r = 0; r < edges.size(); ++r) {
    if (edges[r][0] < 0 || edges[r][0] >= n_ids || edges[r][1] < 0 || edges[r][1] >= n_ids) {
      throw std::invalid_argument("edges row " + std::to_string(r) + ": vertex id out of range");
    }
  }
  std::vector<Vec2> xy(n);
  for (size_t i = 0; i < n; ++i) xy[i] = {vertices[i * columns], vertices[i * columns + 1]};

  std::vector<Index> order, t_order;
  detail::chew::run_both(
      [&] {
        std::vector<Vec2> centroid3(triangles.size());
        for (size_t t = 0; t < triangles.size(); ++t) {
          const Vec2 &a = xy[triangles[t][0]], &b = xy[triangles[t][1]], &c = xy[triangles[t][2]];
          centroid3[t] = {a.x + b.x + c.x, a.y + b.y + c.y};
        }
        t_order = detail::hilbert_order(centroid3);
      },
      [&] { order = detail::hilbert_order(xy); });

  OrderedMesh out;
  std::vector<Index> new_vertex(n);
  for (size_t i = 0; i < n; ++i) new_vertex[order[i]] = static_cast<Index>(i);
  out.vertices.resize(n * columns);
  for (size_t i = 0; i < n; ++i) {
    const double* row = vertices.data() + static_cast<size_t>(order[i]) * columns;
    std::copy(row, row + columns, out.vertices.data() + i * columns);
  }
  std::vector<Index> new_triangle(triangles.size());
  for (size_t j = 0; j < t_order.size(); ++j) new_triangle[t_order[j]] = static_cast<Index>(j);
  out.triangles.resize(triangles.size());
  out.neighbors.resize(triangles.size());
  for (size_t j = 0; j < t_order.size(); ++j) {
    const auto t = static_cast<size_t>(t_order[j]);
    for (int k = 0; k < 3; ++k) {
      out.triangles[j][k] = new_vertex[triangles[t][k]];
      const Index nb = neighbors[t][k];
      out.neighbors[j][k] = nb == kNoNeighbor ? kNoNeighbor : new_triangle[nb];
    }
  }
  out.edges.resize(edges.size());
  for (size_t r = 0; r < edges.size(); ++r) {
    const Index a = new_vertex[edges[r][0]], b = new_vertex[edges[r][1]];
    out.edges[r] = {std::min(a, b), std::max(a, b)};
  }
  return out;
}

}  // namespace blcore
