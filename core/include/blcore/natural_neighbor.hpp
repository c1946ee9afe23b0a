// Natural neighbour (Sibson 1980) interpolation on a constrained TIN.
//
// Sibson's coordinate of a vertex v at a query q is the share of the Voronoi
// cell that q would steal from v if it were inserted. Inserting q into a
// Delaunay triangulation replaces the cavity of triangles whose circumcircle
// contains q (Bowyer 1981, Watson 1981) by a fan around q; the stolen areas
// come from the circumcentres of the old cavity triangles and of the new fan
// triangles (Watson's construction, as in Boissonnat & Cazals 2002).
//
// Breaklines: the cavity is the *constrained* one: it never grows across a
// constrained edge, exactly as inserting q into the CDT would not flip one.
// So no vertex on the far side of a breakline influences q, and the surface
// keeps its break along the line.
//
// Where the construction has no finite answer the result falls back to the
// linear (facet) value, which is documented per case below:
//  * q exactly on a cavity boundary edge (a breakline or the TIN boundary):
//    linear along that edge (so on a breakline the surface is the line);
//  * the cavity reaches the TIN boundary (the Voronoi cells of boundary
//    vertices are unbounded, so the stolen areas are not finite);
//  * a stolen area comes out non-positive (possible only next to
//    constraints, where the constrained cavity is not a Delaunay one).
// q exactly at a vertex returns that vertex's z; outside the TIN, NaN.
#pragma once

#include <array>
#include <span>
#include <vector>

#include "blcore/tin.hpp"

namespace blcore {

/// Per-query result statistics, for tests and diagnostics.
struct NaturalNeighborStats {
  size_t sibson = 0;          ///< answered by Sibson's coordinates
  size_t linear_fallback = 0; ///< answered by the facet plane (see above)
  size_t outside = 0;         ///< NaN: outside the TIN
};

/// Natural neighbour heights at `queries` (NaN outside the TIN).
/// `constrained_edges` are vertex pairs (either order) that the cavity may
/// not cross. REQUIRES: z.size() == tin.vertices().size().
std::vector<double> interpolate_natural_neighbor(
    const TinIndex& tin, std::span<const double> z,
    std::span<const std::array<Index, 2>> constrained_edges, std::span<const Vec2> queries,
    NaturalNeighborStats* stats = nullptr);

}  // namespace blcore
