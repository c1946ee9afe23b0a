// The divide-and-conquer pipeline: order, sweep, build strips, export.
#include "chew_cdt.hpp"

#include <algorithm>
#include <stdexcept>

#include "chew_graph.hpp"
#include "hilbert_order.hpp"
#include "chew_strips.hpp"

namespace blcore::detail::chew {

bool triangulate_clean(std::span<const Vec2> points,
                       std::span<const std::array<Index, 2>> segments, CdtResult& out) {
  const size_t n = points.size();
  const std::vector<Index> order = lexicographic_order(points);
  const auto P = [&](Index i) -> const Vec2& { return points[static_cast<size_t>(i)]; };
  std::vector<Vec2> sorted;  // distinct points by rank
  std::vector<Index> external, rank_of(n), vertex_map(n);
  sorted.reserve(n);
  external.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    const Index i = order[k];
    if (sorted.empty() || P(i).x != sorted.back().x || P(i).y != sorted.back().y) {
      sorted.push_back(P(i));
      external.push_back(i);  // the lowest index among duplicates
    }
    rank_of[static_cast<size_t>(i)] = static_cast<Index>(sorted.size() - 1);
    vertex_map[static_cast<size_t>(i)] = external.back();
  }
  const size_t m = sorted.size();
  if (m < 3) return false;
  bool spans = false;
  for (size_t k = 2; k < m && !spans; ++k) spans = orient2d(sorted[0], sorted[1], sorted[k]) != 0;
  if (!spans) return false;

  struct Keyed {
    int lo, hi;
    Index segment;
  };
  std::vector<Keyed> keyed;
  keyed.reserve(segments.size());
  for (size_t s = 0; s < segments.size(); ++s) {
    int a = rank_of[static_cast<size_t>(segments[s][0])];
    int b = rank_of[static_cast<size_t>(segments[s][1])];
    if (a == b) continue;
    if (a > b) std::swap(a, b);
    keyed.push_back({a, b, static_cast<Index>(s)});
  }
  std::sort(keyed.begin(), keyed.end(), [](const Keyed& x, const Keyed& y) {
    return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.segment < y.segment;
  });
  keyed.erase(std::unique(keyed.begin(), keyed.end(),
                          [](const Keyed& x, const Keyed& y) { return x.lo == y.lo && x.hi == y.hi; }),
              keyed.end());
  std::vector<GEdge> gedges;
  gedges.reserve(keyed.size());
  for (const Keyed& k : keyed) gedges.push_back({k.lo, k.hi});

  Graph graph(sorted, std::move(gedges));
  std::vector<int> below_of, above_of;
  if (!graph.sweep(below_of, above_of)) return false;
  StripBuilder builder(graph, below_of, above_of, 0, graph.vertex_count());
  builder.build_all();

  // Export the faces with three finite vertices.
  const Edges& E = builder.edges();
  const Sites& S = builder.sites();
  const auto ext = [&](int v) { return external[static_cast<size_t>(v)]; };
  std::vector<Index> face(static_cast<size_t>(E.size()), kNoNeighbor);
  std::vector<std::array<int, 3>> face_edges;
  for (int e = 0; e < E.size(); ++e) {
    if (!E.alive(e) || face[static_cast<size_t>(e)] != kNoNeighbor) continue;
    const int e1 = E.lnext(e), e2 = E.lnext(e1);
    if (E.lnext(e2) != e) continue;
    const int a = E.org(e), b = E.org(e1), c = E.org(e2);
    if (S.is_infinite(a) || S.is_infinite(b) || S.is_infinite(c)) continue;
    if (orient2d(sorted[static_cast<size_t>(a)], sorted[static_cast<size_t>(b)],
                 sorted[static_cast<size_t>(c)]) <= 0) {
      throw std::logic_error("chew: a finite face is not counter-clockwise");
    }
    const auto id = static_cast<Index>(face_edges.size());
    face[static_cast<size_t>(e)] = face[static_cast<size_t>(e1)] = face[static_cast<size_t>(e2)] = id;
    face_edges.push_back({e, e1, e2});
  }
  out.triangles.clear();
  out.neighbors.clear();
  out.triangles.reserve(face_edges.size());
  out.neighbors.reserve(face_edges.size());
  for (const auto& [e, e1, e2] : face_edges) {
    out.triangles.push_back({ext(E.org(e)), ext(E.org(e1)), ext(E.org(e2))});
    const auto across = [&](int h) { return face[static_cast<size_t>(Edges::sym(h))]; };
    out.neighbors.push_back({across(e1), across(e2), across(e)});
  }
  out.constrained_edges.clear();
  out.constrained_edge_segment.clear();
  for (const Keyed& k : keyed) {
    const Index a = ext(k.lo), b = ext(k.hi);
    out.constrained_edges.push_back({std::min(a, b), std::max(a, b)});
    out.constrained_edge_segment.push_back(k.segment);
  }
  out.vertex_map = std::move(vertex_map);
  return true;
}

}  // namespace blcore::detail::chew
