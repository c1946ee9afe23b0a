// breakline._core.TinIndex: the terrain kernels (location, interpolation,
// rasterization, contours, region labels) over one prepared TIN.
//
// Inputs are read in place (C-contiguous float64 / int32, checked by
// nanobind); the index copies the mesh, so later changes to the caller's
// arrays do not affect it, unless told to borrow arrays that cannot change. Every kernel runs with the GIL released (the
// index is immutable, so concurrent calls from several Python threads are
// safe). Outputs take over the C++ buffers (ndarray_out.hpp).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <array>
#include <span>
#include <utility>
#include <vector>

#include "blcore/contour.hpp"
#include "blcore/contour_bands.hpp"
#include "blcore/natural_neighbor.hpp"
#include "blcore/rasterize.hpp"
#include "blcore/regions.hpp"
#include "blcore/tin.hpp"
#include "ndarray_out.hpp"

namespace nb = nanobind;

namespace {

using blcore::Index;
using blcore::TinIndex;
using blcore::Vec2;

using blpy::EdgesIn;
using blpy::pairs;
using blpy::points;
using blpy::PointsIn;
using blpy::TrianglesIn;
using blpy::triples;
using blpy::values;
using blpy::ValuesIn;

void init(TinIndex* self, PointsIn vertices, TrianglesIn triangles, TrianglesIn neighbors,
          bool borrow_vertices, bool borrow_topology) {
  using S = TinIndex::Storage;
  nb::gil_scoped_release unlocked;
  new (self)
      TinIndex(points(vertices), triples(triangles), triples(neighbors),
               borrow_vertices ? S::kBorrow : S::kCopy, borrow_topology ? S::kBorrow : S::kCopy);
}

blpy::Column<Index> locate(const TinIndex& tin, PointsIn queries) {
  std::vector<Index> out;
  {
    nb::gil_scoped_release unlocked;
    out = tin.locate(points(queries));
  }
  return blpy::column<Index>(std::move(out));
}

blpy::Column<double> interpolate_linear(const TinIndex& tin, ValuesIn z, PointsIn queries) {
  std::vector<double> out;
  {
    nb::gil_scoped_release unlocked;
    out = tin.interpolate_linear(values(z), points(queries));
  }
  return blpy::column<double>(std::move(out));
}

nb::object interpolate_natural_neighbor(const TinIndex& tin, ValuesIn z, PointsIn queries,
                                        EdgesIn constrained_edges, bool with_stats) {
  std::vector<double> out;
  blcore::NaturalNeighborStats stats;
  {
    nb::gil_scoped_release unlocked;
    out = blcore::interpolate_natural_neighbor(tin, values(z), pairs(constrained_edges),
                                               points(queries), &stats);
  }
  nb::object values_out = nb::cast(blpy::column<double>(std::move(out)));
  if (!with_stats) return values_out;
  nb::dict counts;
  counts["sibson"] = stats.sibson;
  counts["linear_fallback"] = stats.linear_fallback;
  counts["outside"] = stats.outside;
  return nb::make_tuple(values_out, counts);
}

blpy::Table<float> rasterize(const TinIndex& tin, ValuesIn z, double x0, double y_top, double dx,
                             double dy, int width, int height, int row_begin, int row_end,
                             int threads) {
  const blcore::RasterGrid grid{x0, y_top, dx, dy, width, height};
  std::vector<float> out;
  {
    nb::gil_scoped_release unlocked;
    out = blcore::rasterize(tin, values(z), grid, row_begin, row_end, threads);
  }
  return blpy::grid<float>(std::move(out), static_cast<size_t>(row_end - row_begin),
                           static_cast<size_t>(width));
}

// One level's lines: (polylines, closed flags).
using LevelLines =
    nb::typed<nb::tuple, nb::typed<nb::list, blpy::Table<double>>, nb::typed<nb::list, bool>>;

nb::typed<nb::list, LevelLines> contours(const TinIndex& tin, ValuesIn z, ValuesIn levels) {
  std::vector<std::vector<blcore::Polyline>> lines;
  {
    nb::gil_scoped_release unlocked;
    lines = blcore::contours(tin, values(z), values(levels));
  }
  nb::typed<nb::list, LevelLines> out{nb::list()};
  for (std::vector<blcore::Polyline>& level : lines) {
    nb::list coords, closed;
    for (blcore::Polyline& line : level) {
      closed.append(line.closed);
      coords.append(blpy::table<double>(std::move(line.points), 2));
    }
    out.append(nb::make_tuple(coords, closed));
  }
  return out;
}

nb::object contour_bands(const TinIndex& tin, ValuesIn z, ValuesIn levels, bool with_stats) {
  std::vector<std::vector<blcore::BandPolygon>> bands;
  blcore::BandStats stats;
  {
    nb::gil_scoped_release unlocked;
    bands = blcore::contour_bands(tin, values(z), values(levels), &stats);
  }
  nb::list out;
  for (std::vector<blcore::BandPolygon>& band : bands) {
    nb::list polygons;
    for (blcore::BandPolygon& polygon : band) {
      nb::list rings;
      for (std::vector<Vec2>& ring : polygon.rings)
        rings.append(blpy::table<double>(std::move(ring), 2));
      polygons.append(rings);
    }
    out.append(polygons);
  }
  if (!with_stats) return out;
  nb::dict counts;
  counts["pieces"] = stats.pieces;
  counts["boundary_edges"] = stats.boundary_edges;
  counts["cancelled_edges"] = stats.cancelled_edges;
  counts["orphan_holes"] = stats.orphan_holes;
  counts["extra_shells"] = stats.extra_shells;
  return nb::make_tuple(out, counts);
}

blpy::Column<Index> label_regions(const TinIndex& tin, EdgesIn constrained_edges) {
  std::vector<Index> out;
  {
    nb::gil_scoped_release unlocked;
    out = blcore::label_regions(tin, pairs(constrained_edges));
  }
  return blpy::column<Index>(std::move(out));
}

}  // namespace

void bind_terrain(nb::module_& m) {
  nb::class_<TinIndex>(
      m, "TinIndex",
      "A TIN prepared for queries (copies or borrows the mesh). A point belongs to the "
      "lowest-id triangle that owns it: strictly inside, or on an inclusive "
      "edge (boundary edges; interior edges by the top-left rule). Exact.")
      // No implicit conversion: a borrowed array must be the caller's own,
      // not a temporary; the index keeps the arrays alive.
      .def("__init__", &init, nb::arg("vertices").noconvert(), nb::arg("triangles").noconvert(),
           nb::arg("neighbors").noconvert(), nb::arg("borrow_vertices") = false,
           nb::arg("borrow_topology") = false, nb::keep_alive<1, 2>(), nb::keep_alive<1, 3>(),
           nb::keep_alive<1, 4>(),
           "vertices: (N, 2) float64; triangles, neighbors: (T, 3) int32, C-contiguous, CCW, "
           "neighbor i opposite vertex i, -1 on the boundary (holes allowed). "
           "borrow_vertices / borrow_topology: read vertices / triangles and neighbors in "
           "place instead of copying them, only for arrays that will not change (the index "
           "keeps them alive). Raises ValueError for bad ids, non-CCW triangles or an "
           "asymmetric neighbor table.")
      .def_prop_ro("borrows_vertices", &TinIndex::borrows_vertices,
                   "True when the index reads the vertices in place (not a copy).")
      .def_prop_ro("borrows_topology", &TinIndex::borrows_topology,
                   "True when the index reads triangles and neighbors in place (not a copy).")
      .def("locate", &locate, nb::arg("queries"),
           "(Q, 2) float64 -> (Q,) int32 triangle ids, -1 outside the TIN or for NaN.")
      .def("interpolate_linear", &interpolate_linear, nb::arg("z"), nb::arg("queries"),
           "z: (N,) float64; queries: (Q, 2) float64 -> (Q,) float64 facet-linear heights, "
           "NaN outside; exactly z[v] at vertex v.")
      .def("interpolate_natural_neighbor", &interpolate_natural_neighbor, nb::arg("z"),
           nb::arg("queries"), nb::arg("constrained_edges"), nb::arg("with_stats") = false,
           "Sibson natural neighbour heights (Q,) float64 from the constrained cavity: "
           "never across a constrained edge; linear where Sibson is undefined (on a "
           "constraint, next to the TIN boundary); NaN outside. with_stats=True also "
           "returns a dict of how many queries took each path.")
      .def("rasterize", &rasterize, nb::arg("z"), nb::arg("x0"), nb::arg("y_top"), nb::arg("dx"),
           nb::arg("dy"), nb::arg("width"), nb::arg("height"), nb::arg("row_begin"),
           nb::arg("row_end"), nb::arg("threads") = 0,
           "Rows [row_begin, row_end) of a north-up float32 raster: pixel (r, c) is the "
           "linear surface at (x0 + (c + 0.5) dx, y_top - (r + 0.5) dy), NaN where no "
           "triangle covers it. threads=0: all cores. Returns (row_end - row_begin, width).")
      .def("contours", &contours, nb::arg("z"), nb::arg("levels"),
           "z: (N,) float64; levels: (L,) float64 -> list of L tuples (coords, closed): "
           "coords a list of (k, 2) float64 polylines (rings repeat their first point), "
           "closed a list of bools. Higher ground is on the left of each line.")
      .def("contour_bands", &contour_bands, nb::arg("z"), nb::arg("levels"),
           nb::arg("with_stats") = false,
           "z: (N,) float64; levels: (L,) float64, strictly increasing -> list of L + 1 "
           "bands, band b = {h[b-1] <= z < h[b]}: each a list of polygons, each a list of "
           "closed (k, 2) float64 rings, the shell (CCW) first, then its holes (CW). Exact "
           "on the TIN: boundaries are the contour lines and the TIN boundary. "
           "with_stats=True also returns a dict of counts (pieces, boundary_edges, "
           "cancelled_edges, orphan_holes, extra_shells).")
      .def("label_regions", &label_regions, nb::arg("constrained_edges"),
           "(E, 2) int32 vertex pairs -> (T,) int32 region label per triangle: triangles "
           "connected across unconstrained edges share a label (0, 1, ... by lowest id).");
}
