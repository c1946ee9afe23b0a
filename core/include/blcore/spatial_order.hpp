// A memory layout that follows space.
#pragma once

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

}  // namespace blcore
