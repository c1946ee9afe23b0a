// A memory layout that follows space.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "blcore/cdt.hpp"

namespace blcore {

/// Indices of `points` in Hilbert-curve order over their bounding box (ties
/// by index). Renumbering a mesh's vertices, and its triangles by their
/// centroids, in this order puts neighbours next to each other in memory,
/// which is what point location, rasterisation and contouring are bound by
/// on large surveys whose points arrive shuffled.
std::vector<Index> spatial_order(std::span<const Vec2> points);

/// A mesh renumbered by spatially_ordered().
struct OrderedMesh {
  std::vector<double> vertices;  ///< rows of the input's columns, row-major
  std::vector<std::array<Index, 3>> triangles, neighbors;
  std::vector<std::array<Index, 2>> edges;
};

/// The mesh renumbered in spatial_order(): vertices (rows of `columns`
/// values, x and y first) by position, triangles by their centroids
/// (taken as x[a] + x[b] + x[c], y likewise: the curve is fitted to the
/// bounding box, so the factor 3 does not matter); the triangles' vertex
/// ids and the neighbour ids (kNoNeighbor stays) follow, and each edge (a
/// vertex pair, in its row) gets the new ids, the lower first. The two
/// orders are computed at once when a core is spare.
/// @throws std::invalid_argument for a vertex or neighbour id out of range,
/// or `columns` < 2.
OrderedMesh spatially_ordered(std::span<const double> vertices, size_t columns,
                              std::span<const std::array<Index, 3>> triangles,
                              std::span<const std::array<Index, 3>> neighbors,
                              std::span<const std::array<Index, 2>> edges);

}  // namespace blcore
