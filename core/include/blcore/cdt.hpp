// Constrained Delaunay triangulation of a planar straight-line graph.
//
// This is the public entry point of the core. The CDT we build is the one
// defined in Chew, "Constrained Delaunay Triangulations" (1989), section 1:
// every input segment is a union of output edges, and every other edge has a
// circle through its endpoints whose interior holds no vertex visible from
// both endpoints. Equivalently (the flip lemma used by the implementation):
// every unconstrained interior edge is locally Delaunay.
//
// Conventions
//  * Coordinates are doubles in any planar unit; no tolerance is applied:
//    two points are duplicates only if both coordinates are bit-for-bit equal
//    (up to +0 == -0).
//  * Triangles are counter-clockwise (x to the right, y up).
//  * neighbors[t][i] is the triangle across the edge opposite vertex i of
//    triangle t, or kNoNeighbor on the convex hull (CGAL's convention).
//  * Vertex ids 0..n-1 are the input points in input order; vertices created
//    where constraints cross are appended after them.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "blcore/predicates.hpp"

namespace blcore {

using Index = std::int32_t;
inline constexpr Index kNoNeighbor = -1;

/// A vertex created where two constraints cross, and the heights the two
/// constraints give it there (each linearly interpolated along its own input
/// segment). Deciding which height wins is the caller's policy.
struct ConstraintCrossing {
  Index vertex;                   ///< id of the vertex (>= n)
  std::array<Index, 2> segments;  ///< the two input segment ids, lower first
  std::array<double, 2> z;        ///< z along segments[0] and segments[1]
};

struct CdtResult {
  std::vector<Vec2> vertices;                   ///< N >= n vertex positions
  std::vector<double> z;                        ///< N heights, or empty
  std::vector<std::array<Index, 3>> triangles;  ///< CCW vertex ids
  std::vector<std::array<Index, 3>> neighbors;  ///< opposite-vertex rule
  std::vector<std::array<Index, 2>> constrained_edges;  ///< (a < b)
  std::vector<Index> constrained_edge_segment;  ///< an input segment per edge
  std::vector<Index> vertex_map;  ///< n entries: canonical vertex per input
  std::vector<ConstraintCrossing> crossings;
};

/// Builds the CDT of `points` (optionally with one z per point) and
/// `segments` (pairs of indices into points).
///
/// Handles, exactly: duplicate points (merged into the lowest input index),
/// collinear runs, points on constraints (the constraint is split there),
/// overlapping collinear constraints (merged), crossing constraints (split
/// at a new vertex whose coordinates are the correctly rounded exact
/// intersection), fewer than three points or all points collinear (a result
/// with no triangles; constrained_edges still lists the pieces).
///
/// @throws std::invalid_argument naming the offending index for NaN/inf
///         coordinates, out-of-range segment indices and segments from a
///         point to itself.
/// @throws std::runtime_error if constraint crossings cannot be resolved
///         within a bounded amount of work (never observed; a guard against
///         hangs on adversarial rounding).
CdtResult triangulate(std::span<const Vec2> points, std::span<const double> z,
                      std::span<const std::array<Index, 2>> segments);

/// How the CDT is built; every engine gives a CDT of the same graph (the
/// same one when no four vertices are cocircular).
enum class Engine {
  /// Incremental Delaunay insertion, then constraint insertion by flips
  /// (Sloan). Fastest on typical terrain; O(n^2) when many constraints cross
  /// many Delaunay edges.
  kIncremental,
  /// Chew's divide-and-conquer (1989): vertical strips of one vertex merged
  /// pairwise, G-edges that leave a strip ending at infinite vertices on its
  /// sides, regions between crossing G-edges merged bottom to top
  /// (sections 2-5). O(n log n) (the paper's bound; BENCHMARKS.md has the
  /// measured growth) for graphs without crossings, however many
  /// Delaunay edges the segments would cross. Graphs with crossing segments
  /// or points inside segments are first resolved exactly as kIncremental
  /// resolves them (and pay what that costs); the CDT of the resolved graph
  /// is then built by divide and conquer. The two top levels of the
  /// recursion run on a second core when one is free (up to four
  /// sub-builders, always split the same way, so the output does not depend
  /// on the core count).
  kChew,
  /// kIncremental while the segments cross at most kAutoCrossingsPerElement
  /// * (n + m) Delaunay edges in all (typical terrain: a few per segment),
  /// else kChew from scratch. A walk of up to 1024 evenly spaced segments
  /// through the Delaunay triangulation, before any flip, predicts the
  /// total; the insertion's own count is the guarantee. As fast as
  /// kIncremental on typical input, O(n log n) on graphs without crossings
  /// however the constraints lie.
  kAuto,
};

/// Engine::kAuto's switch point, in crossed Delaunay edges per point plus
/// segment.
inline constexpr std::size_t kAutoCrossingsPerElement = 2;

/// `used` (if not null) receives the engine that built the result
/// (kIncremental or kChew for kAuto).
CdtResult triangulate(std::span<const Vec2> points, std::span<const double> z,
                      std::span<const std::array<Index, 2>> segments, Engine engine,
                      Engine* used = nullptr);

}  // namespace blcore
