// The divide-and-conquer pipeline: order, sweep, build strips, export.
#include "chew_cdt.hpp"

#include <algorithm>
#include <stdexcept>

#include "chew_graph.hpp"
#include "hilbert_order.hpp"
#include "chew_strips.hpp"
#include "chew_threads.hpp"

namespace blcore::detail::chew {

namespace {
// Below this many half-edges a thread costs more than half the export.
constexpr int kParallelExportEdges = 1 << 15;
}  // namespace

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

  // Export the faces with three finite vertices, each found at its lowest
  // half-edge, so the two halves of the edge range can be scanned at once
  // and their faces concatenated in the order one scan would give. The
  // scan stops at the first half-edge of a face below the current one
  // (5.5 ring loads a face on average instead of 9, which made the scan
  // the export's cost: 577k half-edges, 8.7 ms); each scan also labels its
  // faces' half-edges (the upper scan's labels are encoded below -1 until
  // the lower scan's face count is known).
  const Edges& E = builder.edges();
  const Sites& S = builder.sites();
  const auto ext = [&](int v) { return external[static_cast<size_t>(v)]; };
  std::vector<Index> face(static_cast<size_t>(E.size()), kNoNeighbor);
  const auto faces_in = [&](int from, int to, bool upper_half, std::vector<std::array<int, 3>>& found) {
    for (int e = from; e < to; ++e) {
      if (!E.alive(e) || S.is_infinite(E.org(e))) continue;
      const int e1 = E.lnext(e);
      if (e1 < e) continue;
      const int e2 = E.lnext(e1);
      if (e2 < e || E.lnext(e2) != e) continue;
      const int a = E.org(e), b = E.org(e1), c = E.org(e2);
      if (S.is_infinite(b) || S.is_infinite(c)) continue;
      if (orient2d(sorted[static_cast<size_t>(a)], sorted[static_cast<size_t>(b)],
                   sorted[static_cast<size_t>(c)]) <= 0) {
        throw std::logic_error("chew: a finite face is not counter-clockwise");
      }
      const auto id = static_cast<Index>(found.size());
      const Index label = upper_half ? -2 - id : id;
      for (int h : {e, e1, e2}) face[static_cast<size_t>(h)] = label;
      found.push_back({e, e1, e2});
    }
  };
  std::vector<std::array<int, 3>> face_edges, upper;
  const int half = E.size() / 2;
  const bool big = E.size() >= kParallelExportEdges;
  run_both([&] { faces_in(half, E.size(), true, upper); }, [&] { faces_in(0, half, false, face_edges); },
           big);
  const auto lower_count = static_cast<Index>(face_edges.size());
  face_edges.insert(face_edges.end(), upper.begin(), upper.end());
  out.triangles.resize(face_edges.size());
  out.neighbors.resize(face_edges.size());
  const auto fill = [&](size_t from, size_t to) {
    const auto across = [&](int h) {
      const Index label = face[static_cast<size_t>(Edges::sym(h))];
      return label >= kNoNeighbor ? label : lower_count + (-2 - label);
    };
    for (size_t id = from; id < to; ++id) {
      const auto& [e, e1, e2] = face_edges[id];
      out.triangles[id] = {ext(E.org(e)), ext(E.org(e1)), ext(E.org(e2))};
      out.neighbors[id] = {across(e1), across(e2), across(e)};
    }
  };
  const size_t mid_face = face_edges.size() / 2;
  run_both([&] { fill(mid_face, face_edges.size()); }, [&] { fill(0, mid_face); }, big);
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
