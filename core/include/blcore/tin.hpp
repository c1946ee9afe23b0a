// A triangulated irregular network (TIN) prepared for many queries: point
// location and linear interpolation.
//
// The TIN is any set of counter-clockwise triangles with the neighbour table
// of cdt.hpp (neighbor i opposite vertex i, kNoNeighbor across a boundary
// edge). It may have holes: triangles removed from a CDT leave kNoNeighbor
// entries inside the domain, so nothing here assumes a convex or simply
// connected domain.
//
// Ownership rule (which triangle a point belongs to)
//   A point q belongs to triangle t iff, for each edge e of t, q is strictly
//   on the inner side of e, or exactly on e's line and e is *inclusive*:
//     * a boundary edge (no neighbour) is always inclusive;
//     * an interior edge is inclusive for exactly one of its two triangles,
//       by the top-left rule of rasterizers (Pineda 1988; the D3D/OpenGL
//       convention): for a CCW edge a->b (y up) it is inclusive iff it goes
//       downward (b.y < a.y) or is horizontal going left (b.y == a.y, b.x < a.x).
//   All tests are exact (orient2d), so every point of the TIN's closed domain
//   belongs to at least one triangle, a point on an interior edge or interior
//   vertex to exactly one, and only a point exactly on a boundary vertex can
//   belong to several (all of which give it that vertex's z). locate() and
//   rasterize() both use this rule, so they always agree.
#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <span>
#include <vector>

#include "blcore/cdt.hpp"
#include "blcore/predicates.hpp"

namespace blcore {

/// The plane through one facet, prepared for many evaluations: the one
/// formula behind TinIndex::plane_value and rasterize() (so a DEM pixel is
/// bit for bit interpolate_linear at its centre).
struct Facet {
  Vec2 a, b, c;        // the triangle's vertices, in its order
  double za, zb, zc;   // their z
  double dzb, dzc;     // zb - za, zc - za

  Facet(const Vec2& a_, const Vec2& b_, const Vec2& c_, double za_, double zb_, double zc_)
      : a(a_), b(b_), c(c_), za(za_), zb(zb_), zc(zc_), dzb(zb_ - za_), dzc(zc_ - za_) {}

  double value(Vec2 q) const {
    // A query on a vertex gets that vertex's z bit for bit (the formula below
    // would round it); this also makes every triangle of a fan agree there.
    if (a.x == q.x && a.y == q.y) return za;
    if (b.x == q.x && b.y == q.y) return zb;
    if (c.x == q.x && c.y == q.y) return zc;
    // Barycentric weights as sub-triangle areas taken relative to q, so large
    // (e.g. UTM) coordinates cancel before any product is formed.
    const double ax = a.x - q.x, ay = a.y - q.y;
    const double bx = b.x - q.x, by = b.y - q.y;
    const double cx = c.x - q.x, cy = c.y - q.y;
    const double wa = bx * cy - by * cx;  // area (q, b, c)
    const double wb = cx * ay - cy * ax;  // area (q, c, a)
    const double wc = ax * by - ay * bx;  // area (q, a, b)
    // Relative to za so that a flat triangle (a lake) gives its level
    // exactly: both differences are then zero, whatever the weights.
    return za + (wb * dzb + wc * dzc) / (wa + wb + wc);
  }
};

class TinIndex {
 public:
  /// What the index does with the mesh it is given.
  enum class Storage {
    kCopy,    ///< keeps its own copy
    kBorrow,  ///< reads the caller's arrays, which must outlive the index
              ///< and never change (e.g. a read-only memory map of a
              ///< surface file, shared by every process that maps it)
  };

  /// Takes the vertices and the topology (triangles and neighbours) as
  /// told (see Storage) and checks them; the location grid (O(N + T) time
  /// and memory) is built by the first call that locates points, so the
  /// kernels that do not (rasterize, contours, bands, regions) never wait
  /// for it. REQUIRES: triangles form a valid planar
  /// triangulation of their union (no overlaps). Checked: indices in range,
  /// every triangle strictly CCW, neighbour table symmetric (t's neighbour
  /// across edge (a, b) has t as its neighbour across (b, a)).
  /// @throws std::invalid_argument naming the first offending triangle.
  TinIndex(std::span<const Vec2> vertices, std::span<const std::array<Index, 3>> triangles,
           std::span<const std::array<Index, 3>> neighbors, Storage vertex_storage = Storage::kCopy,
           Storage topology_storage = Storage::kCopy);
  // A copy would read the original's arrays; moving keeps them.
  TinIndex(const TinIndex&) = delete;
  TinIndex& operator=(const TinIndex&) = delete;
  TinIndex(TinIndex&&) = default;
  TinIndex& operator=(TinIndex&&) = default;

  bool borrows_vertices() const { return own_vertices_.empty() && !vertices_.empty(); }
  bool borrows_topology() const { return own_triangles_.empty() && !triangles_.empty(); }

  std::span<const Vec2> vertices() const { return vertices_; }
  std::span<const std::array<Index, 3>> triangles() const { return triangles_; }
  std::span<const std::array<Index, 3>> neighbors() const { return neighbors_; }

  /// The lowest-id triangle that q belongs to (see the ownership rule above),
  /// or kNoNeighbor if q is outside every triangle (or NaN).
  Index locate(Vec2 q) const;
  std::vector<Index> locate(std::span<const Vec2> queries) const;

  /// True iff q belongs to triangle t under the ownership rule.
  bool owns(Index t, Vec2 q) const;

  /// z of the plane through triangle t's three vertices, evaluated at q
  /// (barycentric; q is normally inside t). Returns z[v] exactly when q is
  /// exactly vertex v of t. REQUIRES: z.size() == vertices().size().
  double plane_value(Index t, std::span<const double> z, Vec2 q) const;

  /// Linear (facet) interpolation at each query: plane_value on the triangle
  /// locate() returns, NaN outside the TIN.
  /// @throws std::invalid_argument if z.size() != vertices().size().
  std::vector<double> interpolate_linear(std::span<const double> z,
                                         std::span<const Vec2> queries) const;

 private:
  // Uniform grid over the vertices' bounding box; cell (cx, cy) lists (CSR,
  // ascending ids) every triangle that may overlap it. The lists are
  // conservative (each triangle is registered in every cell its clip to the
  // cell row touches, padded), so testing them exactly gives a complete and
  // exact point location without walking: a walk from a grid seed would
  // still need this fallback wherever holes stop it at a kNoNeighbor edge.
  struct Grid {
    double x0 = 0, y0 = 0;          // lower-left corner of the grid
    double inv_w = 0, inv_h = 0;    // 1 / cell width, 1 / cell height
    double cell_w = 0, cell_h = 0;
    int nx = 0, ny = 0;
    std::vector<Index> first;       // nx * ny + 1 offsets into items
    std::vector<Index> items;
  };

  // A permutation of query indices grouped by grid cell (O(Q + cells)).
  std::vector<size_t> cache_friendly_order(std::span<const Vec2> queries) const;
  // locate() for queries[order[0]], queries[order[1]], ...: writes the
  // triangle to t_out[i] (if t_out is not empty) and, if z_out is not empty,
  // plane_value() to z_out[i] for every query inside the TIN.
  void locate_many(std::span<const Vec2> queries, std::span<const size_t> order,
                   std::span<double> z_out, std::span<const double> z,
                   std::span<Index> t_out) const;
  int cell_x(double x) const;
  int cell_y(double y) const;
  // The checks of triangle t after its vertex ids (finite, CCW, neighbours).
  void check_triangle(size_t t, Index n_triangles) const;
  // Builds the grid (and the box) once, whichever thread asks first; every
  // reader of grid_, lo_ or hi_ calls it before reading them.
  void ensure_grid() const {
    std::call_once(*grid_once_, [this] { build_grid(); });
  }
  void build_grid() const;

  // Meshes from this size on are checked and indexed in two halves at once
  // when a core is spare (a thread costs ~0.1 ms; 1e6 triangles ~0.2 s).
  static constexpr size_t kParallelTriangles = 50'000;

  // The mesh: the caller's arrays (Storage::kBorrow) or own_*.
  std::vector<Vec2> own_vertices_;
  std::vector<std::array<Index, 3>> own_triangles_, own_neighbors_;
  std::span<const Vec2> vertices_;
  std::span<const std::array<Index, 3>> triangles_;
  std::span<const std::array<Index, 3>> neighbors_;
  // Built on first use (ensure_grid); the flag is behind a pointer so that
  // the index stays movable.
  std::unique_ptr<std::once_flag> grid_once_ = std::make_unique<std::once_flag>();
  mutable Vec2 lo_{0, 0}, hi_{0, 0};  // bounding box of the triangles' vertices
  mutable Grid grid_;
};

}  // namespace blcore
