// The triangulate() pipeline: validate, order, insert points, insert
// constraints, export. See blcore/cdt.hpp for the contract.
#include "blcore/cdt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "chew/cdt.hpp"
#include "constraint_inserter.hpp"
#include "hilbert_order.hpp"
#include "mesh.hpp"

namespace blcore {

namespace {

using detail::kInfinite;

std::string coords(const Vec2& p) {
  return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
}

void validate(std::span<const Vec2> points, std::span<const double> z,
              std::span<const std::array<Index, 2>> segments) {
  if (!z.empty() && z.size() != points.size()) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(points.size()) + " points");
  }
  for (size_t i = 0; i < points.size(); ++i) {
    if (!std::isfinite(points[i].x) || !std::isfinite(points[i].y)) {
      throw std::invalid_argument("point " + std::to_string(i) + " has a non-finite coordinate " +
                                  coords(points[i]));
    }
  }
  const auto n = static_cast<long long>(points.size());
  for (size_t s = 0; s < segments.size(); ++s) {
    const auto [a, b] = segments[s];
    if (a < 0 || a >= n || b < 0 || b >= n) {
      throw std::invalid_argument("segment " + std::to_string(s) + " refers to point " +
                                  std::to_string(a < 0 || a >= n ? a : b) + ", outside 0.." +
                                  std::to_string(n - 1));
    }
    if (a == b) {
      throw std::invalid_argument("segment " + std::to_string(s) + " joins point " +
                                  std::to_string(a) + " to itself");
    }
  }
}

bool same(const Vec2& a, const Vec2& b) { return a.x == b.x && a.y == b.y; }

// Fewer than three distinct points, or all collinear: no triangles. Merge
// duplicates and report the constrained pieces along the line (lexicographic
// order of collinear points is their order along the line).
void degenerate_result(CdtResult& out, std::span<const std::array<Index, 2>> segments) {
  const auto n = out.vertices.size();
  const auto& v = out.vertices;
  const std::vector<Index> order = detail::lexicographic_order(v);
  std::vector<Index> rank_of(n), canonical;  // rank among distinct points
  for (size_t k = 0; k < n; ++k) {
    const Index i = order[k];
    if (k > 0 && same(v[static_cast<size_t>(i)], v[static_cast<size_t>(order[k - 1])])) {
      out.vertex_map[static_cast<size_t>(i)] = out.vertex_map[static_cast<size_t>(order[k - 1])];
    } else {
      out.vertex_map[static_cast<size_t>(i)] = i;
      canonical.push_back(i);
    }
    rank_of[static_cast<size_t>(i)] = static_cast<Index>(canonical.size() - 1);
  }
  // covered[r]: the segment covering the piece between ranks r and r+1.
  std::vector<Index> covered(canonical.size(), -1);
  for (size_t s = 0; s < segments.size(); ++s) {
    Index r0 = rank_of[static_cast<size_t>(segments[s][0])];
    Index r1 = rank_of[static_cast<size_t>(segments[s][1])];
    if (r0 > r1) std::swap(r0, r1);
    for (Index r = r0; r < r1; ++r) {
      if (covered[static_cast<size_t>(r)] < 0)
        covered[static_cast<size_t>(r)] = static_cast<Index>(s);
    }
  }
  for (size_t r = 0; r + 1 < canonical.size(); ++r) {
    if (covered[r] < 0) continue;
    const Index a = canonical[r], b = canonical[r + 1];
    out.constrained_edges.push_back({std::min(a, b), std::max(a, b)});
    out.constrained_edge_segment.push_back(covered[r]);
  }
}

// Internal vertex ids follow the Hilbert order (so that consecutive mesh
// operations touch nearby memory); `external[k]` is the caller's id of
// internal vertex k.
void export_triangles(const detail::Mesh& mesh, const detail::ConstraintInserter& constraints,
                      std::span<const Index> external, CdtResult& out) {
  const auto ext = [&](Index k) { return external[static_cast<size_t>(k)]; };
  std::vector<Index> new_id(mesh.tris.size(), kNoNeighbor);
  Index count = 0;
  for (size_t t = 0; t < mesh.tris.size(); ++t) {
    if (!mesh.tris[t].is_ghost()) new_id[t] = count++;
  }
  out.triangles.reserve(static_cast<size_t>(count));
  out.neighbors.reserve(static_cast<size_t>(count));
  for (size_t t = 0; t < mesh.tris.size(); ++t) {
    const detail::Triangle& T = mesh.tris[t];
    if (T.is_ghost()) continue;
    out.triangles.push_back({ext(T.v[0]), ext(T.v[1]), ext(T.v[2])});
    std::array<Index, 3> nb;
    for (int i = 0; i < 3; ++i) {
      const Index n = T.nbr[static_cast<size_t>(i)];
      nb[static_cast<size_t>(i)] = new_id[static_cast<size_t>(n)];
      // Each constrained edge once: from its lower-numbered real triangle.
      if (T.constrained(i) &&
          (nb[static_cast<size_t>(i)] == kNoNeighbor || new_id[t] < nb[static_cast<size_t>(i)])) {
        const Index a = T.v[static_cast<size_t>(detail::ccw(i))];
        const Index b = T.v[static_cast<size_t>(detail::cw(i))];
        out.constrained_edges.push_back({std::min(ext(a), ext(b)), std::max(ext(a), ext(b))});
        out.constrained_edge_segment.push_back(constraints.segment_of(a, b));
      }
    }
    out.neighbors.push_back(nb);
  }
}

// kAuto's census, before any flip: walks a sample of kCensusSegments
// evenly spaced segments through the Delaunay triangulation, counting the
// edges they cross, and throws detail::CrossingLimitExceeded if the count,
// scaled to all segments, is over the limit. On nested constraints the
// first sampled segment already crosses O(m) edges, so the switch to kChew
// costs one walk instead of the flips of the first few segments (the
// insertion keeps its own limit, which is what bounds the wasted work when
// the sample misses the crowded part). On terrain-like input (many short
// breaklines) the sample is a small share of the segments, and its walks
// make no flips.
constexpr size_t kCensusSegments = 1024;

void census(detail::Mesh& mesh, std::vector<double>& z,
            std::span<const std::array<Index, 2>> segments, std::span<const Index> vertex_map,
            size_t crossing_limit) {
  const size_t m = segments.size();
  if (m == 0) return;
  const size_t stride = (m + kCensusSegments - 1) / kCensusSegments;
  const size_t sampled = (m + stride - 1) / stride;
  // crossing_limit * sampled / m, without overflow
  const size_t scaled = crossing_limit / m * sampled + crossing_limit % m * sampled / m;
  detail::ConstraintInserter walker(mesh, z, segments, vertex_map, scaled, /*count_only=*/true);
  for (size_t s = 0; s < m; s += stride) walker.insert(static_cast<Index>(s));
}

// The incremental engine; throws detail::CrossingLimitExceeded once the
// segments have crossed more than crossing_limit Delaunay edges.
CdtResult triangulate_incremental(std::span<const Vec2> points, std::span<const double> z,
                                  std::span<const std::array<Index, 2>> segments,
                                  size_t crossing_limit) {
  validate(points, z, segments);
  CdtResult out;
  out.vertices.assign(points.begin(), points.end());
  out.z.assign(z.begin(), z.end());
  out.vertex_map.assign(points.size(), -1);

  const std::vector<Index> order = detail::hilbert_order(points);
  const size_t n = points.size();
  std::vector<Vec2> sorted(n);  // internal vertex k is input point order[k]
  std::vector<double> sorted_z(z.empty() ? 0 : n);
  for (size_t k = 0; k < n; ++k) {
    sorted[k] = points[static_cast<size_t>(order[k])];
    if (!z.empty()) sorted_z[k] = z[static_cast<size_t>(order[k])];
  }

  // The first three points of the Hilbert order that span a triangle start
  // the triangulation; if there are none, the input is degenerate.
  const auto P = [&](Index k) -> const Vec2& { return sorted[static_cast<size_t>(k)]; };
  const Index s0 = n == 0 ? -1 : 0;
  Index s1 = -1, s2 = -1;
  for (Index k = 1; k < static_cast<Index>(n); ++k) {
    if (s1 < 0) {
      if (!same(P(k), P(s0))) s1 = k;
    } else if (orient2d(P(s0), P(s1), P(k)) != 0) {
      s2 = k;
      break;
    }
  }
  if (s2 < 0) {
    degenerate_result(out, segments);
    return out;
  }

  detail::Mesh mesh(sorted);
  mesh.tris.reserve(2 * n + 16);
  mesh.vertex_tri.assign(n, detail::kNone);
  if (orient2d(P(s0), P(s1), P(s2)) > 0) {
    mesh.init(s0, s1, s2);
  } else {
    mesh.init(s0, s2, s1);
  }
  std::vector<Index> canonical(n, -1);  // internal ids
  for (Index s : {s0, s1, s2}) canonical[static_cast<size_t>(s)] = s;

  Index hint = mesh.vertex_tri[static_cast<size_t>(s0)];
  for (Index k = 0; k < static_cast<Index>(n); ++k) {
    if (canonical[static_cast<size_t>(k)] >= 0) continue;
    const detail::Location loc = mesh.locate(P(k), hint);
    if (loc.kind == detail::LocateKind::kVertex) {
      // Exact duplicate: the Hilbert order puts the lowest index first.
      canonical[static_cast<size_t>(k)] =
          mesh.tris[static_cast<size_t>(loc.tri)].v[static_cast<size_t>(loc.index)];
      hint = loc.tri;
      continue;
    }
    canonical[static_cast<size_t>(k)] = k;
    hint = mesh.insert_vertex(k, loc);
  }
  std::vector<Index> internal(n);
  for (size_t k = 0; k < n; ++k) internal[static_cast<size_t>(order[k])] = static_cast<Index>(k);
  for (size_t k = 0; k < n; ++k) {
    out.vertex_map[static_cast<size_t>(order[k])] = order[static_cast<size_t>(canonical[k])];
  }

  std::vector<std::array<Index, 2>> internal_segments(segments.size());
  for (size_t s = 0; s < segments.size(); ++s) {
    internal_segments[s] = {internal[static_cast<size_t>(segments[s][0])],
                            internal[static_cast<size_t>(segments[s][1])]};
  }
  if (crossing_limit != SIZE_MAX) {
    census(mesh, sorted_z, internal_segments, canonical, crossing_limit);
  }
  detail::ConstraintInserter constraints(mesh, sorted_z, internal_segments, canonical,
                                         crossing_limit);
  for (size_t s = 0; s < segments.size(); ++s) constraints.insert(static_cast<Index>(s));

  // Back to the caller's numbering; vertices created at crossings keep
  // their ids (>= n) in both numberings.
  std::vector<Index> external(order);
  for (size_t k = n; k < sorted.size(); ++k) {
    external.push_back(static_cast<Index>(k));
    out.vertices.push_back(sorted[k]);
    if (!z.empty()) out.z.push_back(sorted_z[k]);
  }
  for (ConstraintCrossing c : constraints.crossings()) {
    c.vertex = external[static_cast<size_t>(c.vertex)];
    out.crossings.push_back(c);
  }
  export_triangles(mesh, constraints, external, out);
  return out;
}

}  // namespace

CdtResult triangulate(std::span<const Vec2> points, std::span<const double> z,
                      std::span<const std::array<Index, 2>> segments) {
  return triangulate_incremental(points, z, segments, SIZE_MAX);
}

CdtResult triangulate(std::span<const Vec2> points, std::span<const double> z,
                      std::span<const std::array<Index, 2>> segments, Engine engine, Engine* used) {
  if (used != nullptr) *used = engine;
  if (engine == Engine::kIncremental) return triangulate(points, z, segments);
  if (engine == Engine::kAuto) {
    // Introspective, like introsort: the incremental engine is the fastest
    // on typical terrain, where a segment crosses a few Delaunay edges, but
    // its flips cost the number of edges crossed, Theta(n^2) on nested
    // constraints. Past kAutoCrossingsPerElement * (n + m) crossed edges it
    // stops, and the divide-and-conquer engine, O(n log n) whatever the
    // constraints, builds the CDT from scratch: at most that linear amount
    // of work is wasted.
    const size_t limit = kAutoCrossingsPerElement * (points.size() + segments.size());
    try {
      if (used != nullptr) *used = Engine::kIncremental;
      return triangulate_incremental(points, z, segments, limit);
    } catch (const detail::CrossingLimitExceeded&) {
      if (used != nullptr) *used = Engine::kChew;
    }
  } else {
    validate(points, z, segments);  // kAuto's incremental attempt validated already
  }
  CdtResult out;
  if (detail::chew::triangulate_clean(points, segments, out)) {
    out.z.assign(z.begin(), z.end());
    return out;
  }
  // Not clean (or no triangle at all): resolve crossings, points on
  // segments and duplicates as the incremental engine does, then build the
  // CDT of the resolved graph, which is clean, by divide and conquer.
  out = triangulate(points, z, segments);
  if (out.triangles.empty()) return out;
  CdtResult resolved;
  if (!detail::chew::triangulate_clean(out.vertices, out.constrained_edges, resolved)) {
    throw std::logic_error("chew: the resolved graph is not clean");
  }
  out.triangles = std::move(resolved.triangles);
  out.neighbors = std::move(resolved.neighbors);
  return out;
}

}  // namespace blcore
