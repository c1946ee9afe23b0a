// Contour lines (isolines) of a TIN's linear surface, traced on the facets.
#pragma once

#include <span>
#include <vector>

#include "blcore/tin.hpp"

namespace blcore {

struct Polyline {
  std::vector<Vec2> points;  ///< a closed ring repeats its first point last
  /// True iff the first and last points are equal: a chain around a cycle of
  /// triangles, or one that leaves and returns through the same boundary
  /// vertex lying exactly at the level.
  bool closed = false;
};

/// The contours of the linear surface at each level, in the order of
/// `levels` (one list of polylines per level; duplicate levels give equal
/// lists).
///
/// Rules (after the classic TIN contouring of e.g. Watson, "Contouring: A
/// Guide to the Analysis and Display of Spatial Data", 1992, made symbolic):
///  * A vertex counts as *above* level h iff z >= h, else *below*: the
///    symbolic perturbation "h is infinitesimally lower" (simulation of
///    simplicity, Edelsbrunner & Muecke 1990). An edge is crossed iff its
///    endpoints are on different sides, so a vertex exactly at h never
///    breaks or doubles a line, and a flat triangle at exactly h produces
///    nothing.
///  * The crossing on edge (a, b), a the lower vertex id, is
///    a + t (b - a) with t = (h - za) / (zb - za) (exactly a if za == h,
///    exactly b if zb == h): the two triangles sharing an edge compute the
///    same bits, so polylines chain without gaps.
///  * Higher ground (the above side) is always on the LEFT of the direction
///    of travel.
///  * Segments are chained across shared edges; a line that reaches an edge
///    with no neighbour (the TIN boundary, or a hole) ends there, otherwise
///    it closes into a ring (see Polyline::closed). Consecutive identical
///    points (where the line passes through a vertex at h) are merged.
///  * Limits of the perturbation, where the region above h has no area: a
///    lone peak exactly at h gives an infinitesimal ring, i.e. a single
///    point, which is dropped; a ridge of edges exactly at h between lower
///    facets is bounded on both sides, so it is traced once from each side
///    (two coincident lines in opposite directions, or a spike p, q, p
///    within one line). Only there is "higher on the left" vacuous.
/// Cost: O(T log L + output) for T triangles and L levels (each triangle
/// only visits the levels in (min z, max z] of its vertices).
///
/// @throws std::invalid_argument if z.size() != tin.vertices().size() or a
///         z or level is NaN or infinite.
std::vector<std::vector<Polyline>> contours(const TinIndex& tin, std::span<const double> z,
                                            std::span<const double> levels);

}  // namespace blcore
