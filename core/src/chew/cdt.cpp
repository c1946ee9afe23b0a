// The divide-and-conquer pipeline: order, sweep, build strips, export.
#include "chew/cdt.hpp"

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <utility>

#include "chew/graph.hpp"
#include "chew/strips.hpp"
#include "chew/threads.hpp"
#include "hilbert_order.hpp"

namespace blcore::detail::chew {

namespace {
// Below this many half-edges a thread costs more than half the export.
constexpr int kParallelExportEdges = 1 << 15;
}  // namespace

bool triangulate_clean(std::span<const Vec2> points, std::span<const std::array<Index, 2>> segments,
                       CdtResult& out, double initial_slack) {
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
  keyed.erase(
      std::unique(keyed.begin(), keyed.end(),
                  [](const Keyed& x, const Keyed& y) { return x.lo == y.lo && x.hi == y.hi; }),
      keyed.end());
  std::vector<GEdge> gedges;
  gedges.reserve(keyed.size());
  for (const Keyed& k : keyed) gedges.push_back({k.lo, k.hi});

  Graph graph(sorted, std::move(gedges));
  std::vector<int> below_of, above_of;
  if (!graph.sweep(below_of, above_of)) return false;
  // Each builder's ids are reserved up front (chew/arena.hpp), with room to
  // spare for the estimate. If a builder runs out, the build starts over
  // with four times the room.
  std::unique_ptr<StripBuilder> built;
  for (double slack = initial_slack;; slack *= 4) {
    try {
      built = std::make_unique<StripBuilder>(graph, below_of, above_of, slack);
      built->build_all();
      break;
    } catch (const IdsExhausted&) {
      if (slack > 1000) throw std::logic_error("chew: ids exhausted with 1000 times the estimate");
    }
  }
  StripBuilder& builder = *built;

  // Export the faces with three finite vertices, each found at its lowest
  // half-edge, so the half-edges can be scanned in two parts at once and
  // their faces concatenated in the order one scan would give. The scan
  // stops at the first half-edge of a face below the current one (fewer
  // ring loads a face than visiting all three, and the loads are the scan's
  // cost). Each scan labels its faces' half-edges in their onext fields,
  // which the scan does not read (it steps by lnext, which is oprev) and the
  // build does not need any more: a separate label array would be megabytes
  // to fault in and fill, serially. An alive half-edge's onext
  // is an edge id (>= 0), so a label is stored negative: -2 - id for the
  // lower scan's faces, -2 - kUpper - id for the upper scan's, whose ids
  // are known once the lower scan's count is.
  Edges& E = builder.edges();
  const Sites& S = builder.sites();
  const auto ext = [&](int v) { return external[static_cast<size_t>(v)]; };
  constexpr Index kUpper = Index{1} << 30;  // > any face count: < 2^31 half-edges, 3 a face
  constexpr size_t kAhead = 16;               // prefetch distance of the fill, in faces
  // The half-edge ids handed out, as [from, to) ranges, split into two
  // lists of as many half-edges each for the two scans.
  std::vector<std::pair<int, int>> lower_ids, upper_ids;
  size_t total = 0;
  for (const IdPool::Range& r : E.id_ranges()) total += 2 * static_cast<size_t>(r.next - r.first);
  for (size_t seen = 0; const IdPool::Range& r : E.id_ranges()) {
    const int from = 2 * r.first, to = 2 * r.next;
    const auto cut = static_cast<int>(
        std::min<size_t>(total / 2 - std::min(total / 2, seen), to - from));
    if (cut > 0) lower_ids.push_back({from, from + cut});
    if (from + cut < to) upper_ids.push_back({from + cut, to});
    seen += static_cast<size_t>(to - from);
  }
  const auto faces_in = [&](const std::vector<std::pair<int, int>>& ids, bool upper_half,
                            std::vector<std::array<int, 3>>& found) {
    // Faces whose lowest half-edge is among `ids`: at most a third of all
    // half-edges; capacity not written to is never faulted in.
    found.reserve(total / 3 + 1);
    for (const auto& [from, to] : ids) {
      for (int e = from; e < to; ++e) {
        if (!E.alive(e) || S.is_infinite(E.org(e))) continue;
        const int e1 = E.lnext(e);
        if (e1 < e) continue;
        const int e2 = E.lnext(e1);
        if (e2 < e || E.lnext(e2) != e) continue;
        const int a = E.org(e), b = E.org(e1), c = E.org(e2);
        if (S.is_infinite(b) || S.is_infinite(c)) continue;
        const double turn = orient2d(sorted[static_cast<size_t>(a)], sorted[static_cast<size_t>(b)],
                                     sorted[static_cast<size_t>(c)]);
        if (turn < 0) continue;  // the outside of a hull of three (a region left open, kOpen)
        if (turn == 0) throw std::logic_error("chew: a finite face is flat");
        const auto id = static_cast<Index>(found.size());
        const Index label = -2 - (upper_half ? kUpper + id : id);
        for (int h : {e, e1, e2}) E.overwrite_onext(h, label);
        found.push_back({e, e1, e2});
      }
    }
  };
  std::vector<std::array<int, 3>> face_edges, upper;
  const bool big = total >= kParallelExportEdges;
  run_both([&] { faces_in(upper_ids, true, upper); },
           [&] { faces_in(lower_ids, false, face_edges); }, big);
  const auto lower_count = static_cast<Index>(face_edges.size());
  // Face ids run through the lower scan's faces, then the upper's, without
  // concatenating the two (a serial copy of the upper half, with its page
  // faults).
  const auto face_at = [&](size_t id) -> const std::array<int, 3>& {
    return id < face_edges.size() ? face_edges[id] : upper[id - face_edges.size()];
  };
  // One thread writes the triangles, the other the neighbours, each over
  // all faces: each output array is then allocated, and its fresh pages
  // faulted in, by the thread that fills it. (Split by face range instead,
  // the two resizes would run first on one thread, their page faults
  // serial.)
  const size_t faces = face_edges.size() + upper.size();
  // The face's loads are random: those of the face kAhead on are started early.
  const auto over_faces = [&](auto&& prefetch, auto&& write) {
    for (size_t id = 0; id < faces; ++id) {
      if (id + kAhead < faces) {
        for (int h : face_at(id + kAhead)) prefetch(h);
      }
      write(id, face_at(id));
    }
  };
  const auto fill_triangles = [&] {
    // The copy of the points rides along (with its page faults), rather
    // than serially after the fill.
    out.vertices.assign(points.begin(), points.end());
    out.triangles.resize(faces);
    over_faces([&](int h) { E.prefetch(h); },
               [&](size_t id, const std::array<int, 3>& f) {
                 out.triangles[id] = {ext(E.org(f[0])), ext(E.org(f[1])), ext(E.org(f[2]))};
               });
  };
  const auto fill_neighbors = [&] {
    out.neighbors.resize(faces);
    const auto across = [&](int h) {
      const Index label = -2 - E.onext(Edges::sym(h));  // < 0: an edge id, no face
      return label < 0 ? kNoNeighbor : label < kUpper ? label : lower_count + (label - kUpper);
    };
    over_faces([&](int h) { E.prefetch(Edges::sym(h)); },
               [&](size_t id, const std::array<int, 3>& f) {
                 out.neighbors[id] = {across(f[1]), across(f[2]), across(f[0])};
               });
  };
  run_both(fill_neighbors, fill_triangles, big);
  out.constrained_edges.clear();
  out.constrained_edge_segment.clear();
  for (const Keyed& k : keyed) {
    const Index a = ext(k.lo), b = ext(k.hi);
    out.constrained_edges.push_back({std::min(a, b), std::max(a, b)});
    out.constrained_edge_segment.push_back(k.segment);
  }
  out.vertex_map = std::move(vertex_map);
  destroy_in_background(std::move(built), std::make_unique<Graph>(std::move(graph)),
                        std::move(sorted), std::move(order), std::move(rank_of),
                        std::move(below_of), std::move(above_of), std::move(face_edges),
                        std::move(upper));
  return true;
}

}  // namespace blcore::detail::chew
