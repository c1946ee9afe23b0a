// The merge loop of Chew 1989, section 5 (Lee and Schachter's, as written by
// Guibas and Stolfi): the Delaunay edges that cross the shared boundary of
// two strips in one region, found bottom to top.
#pragma once

#include "chew/edges.hpp"
#include "chew/sites.hpp"

namespace blcore::detail::chew {

/// Runs the merge loop from `base` (right end -> left end) up to the edge
/// top_left-top_right, which exists already; top_left = top_right = -1: the
/// region is open upward (kOpen, strips.hpp), and the loop ends at the
/// upper hull's bridge. Vertices below `mid` (and infinite vertices with
/// sx < 0) are the left strip's. G-edges and strip-side edges are never
/// deleted: they are "automatically considered a good candidate".
/// THROWS std::logic_error if the loop runs out of candidates below the top.
void zip(Edges& edges, const Sites& sites, int base, int top_left, int top_right, int mid);

}  // namespace blcore::detail::chew
