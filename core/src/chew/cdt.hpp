// Chew's divide-and-conquer engine behind blcore::triangulate(..., kChew).
#pragma once

#include <array>
#include <span>

#include "blcore/cdt.hpp"

namespace blcore::detail::chew {

/// Triangulates a clean planar straight-line graph: fills out.vertices (the
/// points as given), out.triangles,
/// out.neighbors, out.constrained_edges(+_segment) and out.vertex_map
/// (duplicates merged into the lowest index, segments between duplicates
/// dropped). Returns false, leaving `out` untouched, when the graph is not
/// clean (crossing or overlapping segments, a point inside a segment) or has
/// no triangle (fewer than three distinct points, all collinear): the caller
/// then resolves it with the incremental engine's preprocessing.
/// `initial_slack`: the builders' first id reserve, in times the estimate
/// (see StripBuilder); each retry has four times more. For tests.
bool triangulate_clean(std::span<const Vec2> points, std::span<const std::array<Index, 2>> segments,
                       CdtResult& out, double initial_slack = 2);

}  // namespace blcore::detail::chew
