// Filled contour bands (the polygons between consecutive levels) of a TIN's
// linear surface, exact on the facets.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "blcore/tin.hpp"

namespace blcore {

/// One polygon of a band: rings[0] is the shell (counter-clockwise), the
/// others are its holes (clockwise), as RFC 7946 orders them. Each ring is
/// closed (its first point repeated last). A hole may touch the shell or
/// another hole at a single point, never along a segment.
struct BandPolygon {
  std::vector<std::vector<Vec2>> rings;
};

/// What contour_bands() met; anomalies are zero on every valid TIN (they
/// count rounding artefacts the dissolve had to repair, see the .cpp).
struct BandStats {
  std::size_t pieces = 0;             ///< (triangle, band) pieces of positive area
  std::size_t boundary_edges = 0;     ///< directed boundary edges traced into rings
  std::size_t cancelled_edges = 0;    ///< opposite edge pairs removed (rounding slits)
  std::size_t orphan_holes = 0;       ///< holes whose component had no shell
  std::size_t extra_shells = 0;       ///< components with more than one shell
};

/// The bands of the linear surface between consecutive `levels`.
///
/// `levels` h_0 < h_1 < ... < h_{L-1} (strictly increasing) cut the surface
/// into L + 1 bands: band b is {p : h_{b-1} <= z(p) < h_b} with h_{-1} = -inf
/// and h_L = +inf (the same "z >= h is above" rule as contours(), so band
/// boundaries are exactly the contour lines: each crossing is the same
/// double, computed from the edge's lower-id endpoint, and a vertex at a
/// level is that vertex exactly). Result[b] lists band b's polygons, each
/// the closure of one edge-connected set of band-b triangle pieces (pieces
/// touching only at a point are separate polygons).
///
/// Method: every triangle is clipped into its band pieces by the level lines
/// (a triangle inside one band is one piece); the pieces of a band are
/// dissolved without a general polygon union, because which piece edges are
/// boundaries follows from the TIN's structure:
///  * a level line through a triangle's interior bounds the bands on its two
///    sides (the upper one on its left);
///  * an edge whose z varies has the same band on both sides of every point
///    between its crossings, so it is interior unless it has no neighbour
///    (the TIN boundary, a hole), where its pieces between crossings bound
///    their bands;
///  * an edge at constant z = c (a level line along an edge, a lake shore)
///    bounds, on each side, the band that side's triangle has next to it:
///    band(c) if the third vertex is at or above c, the band just below c
///    otherwise; it is a boundary where the two sides differ.
/// Pieces are connected across an edge where both sides have the same band
/// next to it (union-find). Boundary edges are chained into rings at each
/// node by taking the first outgoing edge clockwise from the incoming one
/// (the minimal sector, exact angular order by orient2d), which keeps every
/// ring simple; each ring's polygon is the component of its pieces, the
/// counter-clockwise ring is its shell, the clockwise ones its holes.
/// Cost: O(T log L + pieces + output log output).
///
/// Flat triangles (lakes) belong whole to the band of their z; a lake at
/// exactly a level lies in the band above the level.
///
/// @throws std::invalid_argument if z.size() != tin.vertices().size(), a z
///         or level is not finite, or levels are not strictly increasing.
std::vector<std::vector<BandPolygon>> contour_bands(const TinIndex& tin, std::span<const double> z,
                                                    std::span<const double> levels,
                                                    BandStats* stats = nullptr);

}  // namespace blcore
