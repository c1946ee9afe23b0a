// breakline._core: the nanobind binding of the blcore CDT.
//
// Arrays cross the boundary without copies where the layout allows: inputs
// are read in place (C-contiguous float64 / int32, checked by nanobind), and
// outputs hand the result's std::vector buffers to numpy, owned by a capsule.
// The triangulation itself runs with the GIL released.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>

#include <array>
#include <optional>
#include <string>
#include <span>
#include <utility>
#include <vector>

#include "blcore/cdt.hpp"
#include "blcore/spatial_order.hpp"
#include "ndarray_out.hpp"

namespace nb = nanobind;

void bind_terrain(nb::module_& m);  // terrain_bindings.cpp

namespace {

using blcore::Index;

using blpy::column;
using blpy::table;

using blpy::EdgesIn;
using blpy::PointsIn;
using blpy::ValuesIn;

nb::dict triangulate(PointsIn points, std::optional<ValuesIn> z, EdgesIn segments,
                     const std::string& engine) {
  blcore::Engine which;
  if (engine == "auto") {
    which = blcore::Engine::kAuto;
  } else if (engine == "incremental") {
    which = blcore::Engine::kIncremental;
  } else if (engine == "chew") {
    which = blcore::Engine::kChew;
  } else {
    throw nb::value_error(
        ("unknown engine '" + engine + "' (use 'auto', 'incremental' or 'chew')").c_str());
  }
  const std::span<const blcore::Vec2> pts = blpy::points(points);
  const std::span<const double> zs = z ? blpy::values(*z) : std::span<const double>{};
  const std::span<const std::array<Index, 2>> segs = blpy::pairs(segments);

  blcore::CdtResult r;
  blcore::Engine used = which;
  {
    nb::gil_scoped_release unlocked;
    r = blcore::triangulate(pts, zs, segs, which, &used);
  }
  std::vector<Index> crossing_vertex;
  std::vector<std::array<Index, 2>> crossing_segments;
  std::vector<std::array<double, 2>> crossing_z;
  for (const blcore::ConstraintCrossing& c : r.crossings) {
    crossing_vertex.push_back(c.vertex);
    crossing_segments.push_back(c.segments);
    crossing_z.push_back(c.z);
  }
  const bool has_z = static_cast<bool>(z);
  nb::dict out;
  out["vertices"] = table<double>(std::move(r.vertices), 2);
  out["z"] = has_z ? column<double>(std::move(r.z)) : nb::none();
  out["triangles"] = table<Index>(std::move(r.triangles), 3);
  out["neighbors"] = table<Index>(std::move(r.neighbors), 3);
  out["constrained_edges"] = table<Index>(std::move(r.constrained_edges), 2);
  out["constrained_edge_segment"] = column<Index>(std::move(r.constrained_edge_segment));
  out["vertex_map"] = column<Index>(std::move(r.vertex_map));
  out["crossing_vertex"] = column<Index>(std::move(crossing_vertex));
  out["crossing_segments"] = table<Index>(std::move(crossing_segments), 2);
  out["crossing_z"] = table<double>(std::move(crossing_z), 2);
  out["engine"] = used == blcore::Engine::kChew ? "chew" : "incremental";
  return out;
}

nb::object spatial_order(PointsIn points) {
  const std::span<const blcore::Vec2> pts = blpy::points(points);
  std::vector<Index> order;
  {
    nb::gil_scoped_release unlocked;
    order = blcore::spatial_order(pts);
  }
  return column<Index>(std::move(order));
}

}  // namespace

NB_MODULE(_core, m) {
  m.doc() = "Breakline's C++ constrained Delaunay triangulation core (blcore).";
  m.def("triangulate", &triangulate, nb::arg("points"), nb::arg("z").none(),
        nb::arg("segments"), nb::arg("engine") = "auto",
        "Constrained Delaunay triangulation. points: (n, 2) float64 C-contiguous; "
        "z: (n,) float64 or None; segments: (m, 2) int32. Returns a dict of arrays; "
        "see breakline.triangulate for their meaning. Raises ValueError on bad input.");
  m.def("spatial_order", &spatial_order, nb::arg("points"),
        "Indices of (n, 2) float64 points in Hilbert-curve order (ties by index), int32.");
  bind_terrain(m);
}
