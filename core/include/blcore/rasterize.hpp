// Rasterization of a TIN's linear surface onto a north-up grid.
#pragma once

#include <span>
#include <vector>

#include "blcore/tin.hpp"

namespace blcore {

/// A north-up raster: pixel (row r, column c) has its centre at
/// (x0 + (c + 0.5) dx, y_top - (r + 0.5) dy), evaluated in exactly that
/// order in double precision (callers reproducing centres must do the same).
struct RasterGrid {
  double x0;     ///< x of the left edge of column 0
  double y_top;  ///< y of the top edge of row 0
  double dx;     ///< pixel width, > 0
  double dy;     ///< pixel height, > 0 (rows go south)
  int width;
  int height;
};

/// Rows [row_begin, row_end) of the raster of the TIN's linear surface:
/// a row-major float32 array of (row_end - row_begin) * width values. Each
/// pixel gets plane_value() of the triangle owning its centre (the ownership
/// rule of tin.hpp), cast to float, or NaN where no triangle owns it. So a
/// pixel equals float(tin.interpolate_linear(z, {centre})) bit for bit.
///
/// Method: scan conversion. Each triangle visits only the rows whose centre
/// line crosses it; per row a floating-point span estimate is refined with
/// the exact ownership test at its two ends (the owned centres of a row are
/// contiguous because a triangle is convex), and the centres in between are
/// written without tests. A centre on an interior edge is written exactly
/// once; one exactly on a boundary vertex may be written by several
/// triangles, all with that vertex's z. Work is O(pixels + triangles).
///
/// `threads` (0 = std::thread::hardware_concurrency()) split the window
/// into row bands that are handed out dynamically; each band is written by
/// one thread only, from the triangles bucketed to it in a first pass.
///
/// @throws std::invalid_argument for non-finite or non-positive dx/dy,
///         negative sizes, a row window outside [0, height], or
///         z.size() != tin.vertices().size().
std::vector<float> rasterize(const TinIndex& tin, std::span<const double> z, const RasterGrid& grid,
                             int row_begin, int row_end, int threads);

}  // namespace blcore
