// Regions of a TIN separated by constrained edges (lakes, islands, domain
// boundaries): the building block for inside/outside classification.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "blcore/tin.hpp"

namespace blcore {

/// Labels the triangles so that two triangles share a label iff they are
/// connected through a chain of neighbours across unconstrained edges.
/// Labels are 0, 1, ... in order of each region's lowest triangle id, so a
/// caller can classify a region with one test on any of its triangles.
///
/// @param constrained_edges vertex-id pairs in either order (e.g. the
///        constrained_edges of a CdtResult); pairs that are not edges of the
///        TIN are ignored.
/// @throws std::invalid_argument for a vertex id out of range.
std::vector<Index> label_regions(const TinIndex& tin,
                                 std::span<const std::array<Index, 2>> constrained_edges);

}  // namespace blcore
