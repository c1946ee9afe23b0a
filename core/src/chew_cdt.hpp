// Chew's divide-and-conquer engine behind blcore::triangulate(..., kChew).
#pragma once

#include <array>
#include <span>

#include "blcore/cdt.hpp"

namespace blcore::detail::chew {

/// Triangulates a clean planar straight-line graph: fills out.triangles,
/// out.neighbors, out.constrained_edges(+_segment) and out.vertex_map
/// (duplicates merged into the lowest index, segments between duplicates
/// dropped). Returns false, leaving `out` untouched, when the graph is not
/// clean (crossing or overlapping segments, a point inside a segment) or has
/// no triangle (fewer than three distinct points, all collinear): the caller
/// then resolves it with the incremental engine's preprocessing.
bool triangulate_clean(std::span<const Vec2> points,
                       std::span<const std::array<Index, 2>> segments, CdtResult& out);

}  // namespace blcore::detail::chew
