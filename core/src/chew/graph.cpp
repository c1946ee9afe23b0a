// Vertical order of G-edges and the sweep that finds the edge above and
// below every vertex (Chew 1989, section 3; Shamos and Hoey 1976 for the
// intersection test that shares the sweep).
#include "chew/graph.hpp"

#include <algorithm>
#include <iterator>
#include <memory_resource>
#include <set>
#include <stdexcept>
#include <utility>

#include "chew/threads.hpp"

namespace blcore::detail::chew {

namespace {
// Below this many vertices the second half of the sweep is not worth a
// thread (~0.1 ms to start one).
constexpr int kParallelSweepVertices = 1 << 14;
}  // namespace

Graph::Graph(std::span<const Vec2> sorted_points, std::vector<GEdge> edges)
    : sites_(sorted_points), edges_(std::move(edges)) {
  const int n = sites_.real_count();
  first_.assign(static_cast<size_t>(n) + 1, 0);
  for (const GEdge& e : edges_) {
    ++first_[static_cast<size_t>(e.lo) + 1];
    ++first_[static_cast<size_t>(e.hi) + 1];
  }
  for (size_t v = 0; v < static_cast<size_t>(n); ++v) first_[v + 1] += first_[v];
  incident_.resize(2 * edges_.size());
  std::vector<int> fill(first_.begin(), first_.end() - 1);
  for (size_t g = 0; g < edges_.size(); ++g) {
    incident_[static_cast<size_t>(fill[static_cast<size_t>(edges_[g].lo)]++)] = static_cast<int>(g);
    incident_[static_cast<size_t>(fill[static_cast<size_t>(edges_[g].hi)]++)] = static_cast<int>(g);
  }
  edges_.push_back({-1, INT_MAX});  // bottom()
  edges_.push_back({-1, INT_MAX});  // top()
}

// Both edges cross the vertical line just left of rank max(lo_g, lo_h)'s
// successor. Compare at the later left endpoint, which lies strictly inside
// the other edge's x-range (or is shared, then compare the right ends).
bool Graph::below_where_both_pass(int g, int h) const {
  if (g == h) return false;
  if (g == bottom() || h == top()) return true;
  if (h == bottom() || g == top()) return false;
  const GEdge& a = edge(g);
  const GEdge& b = edge(h);
  if (a.lo == b.lo) return sites_.orient(b.lo, b.hi, a.hi) < 0;
  if (a.lo > b.lo) return sites_.orient(b.lo, b.hi, a.lo) < 0;
  return sites_.orient(a.lo, a.hi, b.lo) > 0;
}

bool Graph::conflict(int g, int h) const {
  const GEdge& a = edge(g);
  const GEdge& b = edge(h);
  const auto O = [&](int p, int q, int r) { return sites_.orient(p, q, r); };
  const auto inside = [](int v, const GEdge& e) { return e.lo < v && v < e.hi; };
  // Shared endpoint: a conflict only if they overlap, i.e. are collinear and
  // leave the shared vertex on the same side (ranks are x order).
  if (a.lo == b.lo) return O(a.lo, a.hi, b.hi) == 0;
  if (a.hi == b.hi) return O(a.lo, a.hi, b.lo) == 0;
  if (a.lo == b.hi || a.hi == b.lo) return false;  // collinear would not overlap
  const int o1 = O(a.lo, a.hi, b.lo), o2 = O(a.lo, a.hi, b.hi);
  const int o3 = O(b.lo, b.hi, a.lo), o4 = O(b.lo, b.hi, a.hi);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;  // proper crossing
  // A vertex on the other edge's line lies on the edge iff it lies between
  // its ends in x order.
  return (o1 == 0 && inside(b.lo, a)) || (o2 == 0 && inside(b.hi, a)) ||
         (o3 == 0 && inside(a.lo, b)) || (o4 == 0 && inside(a.hi, b));
}

// Section 3's sweep, in two halves at once: left to right over ranks
// 0..mid-1 and right to left over mid..n-1. Each vertex's neighbours come
// from the status at its own vertical line, which both directions build
// alike (the edges passing it, ordered by below_where_both_pass). Shamos and
// Hoey's test stays complete: a sweep from -inf finds the leftmost conflict
// (crossing, overlap, vertex inside an edge) when it is in its range, since
// the two edges are neighbours at the last event before it; a sweep from
// +inf finds the rightmost one likewise; if the leftmost conflict lies past
// the left half's last event, so does the rightmost. The pairs both halves
// record are ranked together.
bool Graph::sweep(std::vector<int>& below_of, std::vector<int>& above_of) {
  const int n = vertex_count();
  below_of.assign(static_cast<size_t>(n), bottom());
  above_of.assign(static_cast<size_t>(n), top());
  const int mid = n / 2;
  std::vector<std::pair<int, int>> lower_upper,
      right_pairs;  // status neighbours, for rank_heights()
  bool left_clean = true, right_clean = true;
  run_both([&] { right_clean = sweep_range(mid, n, true, below_of, above_of, right_pairs); },
           [&] { left_clean = sweep_range(0, mid, false, below_of, above_of, lower_upper); },
           n >= kParallelSweepVertices);
  if (!left_clean || !right_clean) return false;
  lower_upper.insert(lower_upper.end(), right_pairs.begin(), right_pairs.end());
  rank_heights(lower_upper);
  return true;
}

bool Graph::sweep_range(int first, int last, bool leftward, std::vector<int>& below_of,
                        std::vector<int>& above_of,
                        std::vector<std::pair<int, int>>& lower_upper) const {
  struct Probe {
    int v;
  };
  struct Order {
    using is_transparent = void;
    const Graph* graph;
    bool operator()(int g, int h) const { return graph->below_where_both_pass(g, h); }
    bool operator()(int g, Probe p) const {  // g passes below vertex p
      const GEdge& e = graph->edge(g);
      return graph->sites_.orient(e.lo, e.hi, p.v) > 0;
    }
    bool operator()(Probe p, int g) const {
      const GEdge& e = graph->edge(g);
      return graph->sites_.orient(e.lo, e.hi, p.v) < 0;
    }
  };
  // The status's nodes come from one growing buffer and are freed all at
  // once at the end (at most a node per edge), instead of a malloc and a
  // free per node, which would be a large share of the sweep's work.
  std::pmr::monotonic_buffer_resource nodes;
  using Status = std::pmr::set<int, Order>;
  Status status(Order{this}, &nodes);
  lower_upper.reserve(3 * static_cast<size_t>(bottom()) * static_cast<size_t>(last - first) /
                      static_cast<size_t>(std::max(1, vertex_count())));
  std::vector<Status::iterator> where(edges_.size());
  const auto check_pair = [&](Status::iterator lower) {
    if (lower == status.end()) return true;
    const auto upper = std::next(lower);
    return upper == status.end() || !conflict(*lower, *upper);
  };
  // An edge leaves the status at its end in the sweep's direction and
  // enters it at its start.
  const auto leaves_at = [&](int g, int v) { return (leftward ? edge(g).lo : edge(g).hi) == v; };
  // Consecutive vertices often fall in the same gap of the status (points
  // along a breakline, rows of a survey) or just below the edges the last
  // one started (the ends of stacked breaklines): the last two gaps found,
  // or made, are tried before a search. A gap is named by the edge above it
  // (end() for none); checking both of its edges is the search's own test,
  // so a hit is the search's answer.
  Status::iterator recent[2] = {status.end(), status.end()};
  const auto in_gap = [&](Status::iterator above, int v) {
    const Order order{this};
    return (above == status.end() || !order(*above, Probe{v})) &&
           (above == status.begin() || order(*std::prev(above), Probe{v}));
  };
  const int step = leftward ? -1 : 1;
  for (int v = leftward ? last - 1 : first; leftward ? v >= first : v < last; v += step) {
    for (int g : incident(v)) {  // edges ending here leave the status
      if (!leaves_at(g, v)) continue;
      const auto it = where[static_cast<size_t>(g)];
      for (auto& r : recent) {
        if (r == it) r = std::next(it);  // the gap below the edge joins the one above
      }
      const auto after = status.erase(it);
      if (after != status.begin() && after != status.end()) {
        if (!check_pair(std::prev(after))) return false;
        lower_upper.emplace_back(*std::prev(after), *after);
      }
    }
    Status::iterator above;
    if (in_gap(recent[0], v)) {
      above = recent[0];
    } else if (in_gap(recent[1], v)) {
      above = recent[1];
      std::swap(recent[0], recent[1]);
    } else {
      above = status.lower_bound(Probe{v});
      recent[1] = recent[0];
      recent[0] = above;
    }
    if (above != status.end()) {
      const GEdge& e = edge(*above);
      if (sites_.orient(e.lo, e.hi, v) == 0) return false;  // v inside an edge
      above_of[static_cast<size_t>(v)] = *above;
    }
    if (above != status.begin()) below_of[static_cast<size_t>(v)] = *std::prev(above);
    Status::iterator lowest = status.end();  // of the edges entering here
    for (int g : incident(v)) {  // edges starting here enter it
      if (leaves_at(g, v)) continue;
      // An edge from v enters v's gap: just before `above`, unless another
      // edge from v went in there first (then the hint is ignored).
      const size_t before = status.size();
      const auto it = status.insert(above, g);
      if (status.size() == before) return false;  // overlaps an edge from the same vertex
      where[static_cast<size_t>(g)] = it;
      if (lowest == status.end() || status.key_comp()(g, *lowest)) lowest = it;
      if (it != status.begin()) {
        if (!check_pair(std::prev(it))) return false;
        lower_upper.emplace_back(*std::prev(it), g);
      }
      if (!check_pair(it)) return false;
      if (std::next(it) != status.end()) lower_upper.emplace_back(g, *std::next(it));
    }
    if (lowest != status.end() && lowest != recent[0]) {  // the gap below them
      recent[1] = recent[0];
      recent[0] = lowest;
    }
  }
  return true;
}

// Any two edges that share a vertical line are, on it, joined by a chain of
// status neighbours, and the sweep saw each pair of neighbours when they
// became neighbours: a topological order of those pairs agrees with
// below_where_both_pass() on every pair the strips compare (Kahn's
// algorithm; the pairs form a DAG because the edges do not cross). It
// turns each later comparison into two loads instead of an orientation
// test.
void Graph::rank_heights(const std::vector<std::pair<int, int>>& lower_upper) {
  const auto m = static_cast<size_t>(edge_count());
  std::vector<int> first(m + 1, 0), uppers(lower_upper.size()), waiting(m, 0);
  for (const auto& [lo, up] : lower_upper) {
    ++first[static_cast<size_t>(lo) + 1];
    ++waiting[static_cast<size_t>(up)];
  }
  for (size_t g = 0; g < m; ++g) first[g + 1] += first[g];
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (const auto& [lo, up] : lower_upper)
    uppers[static_cast<size_t>(fill[static_cast<size_t>(lo)]++)] = up;
  height_.assign(m, 0);
  std::vector<int> ready;
  for (int g = 0; g < bottom(); ++g) {
    if (waiting[static_cast<size_t>(g)] == 0) ready.push_back(g);
  }
  int next_height = 1;  // 0: bottom(); real edges 1..; top() last
  while (!ready.empty()) {
    const int g = ready.back();
    ready.pop_back();
    height_[static_cast<size_t>(g)] = next_height++;
    for (int k = first[static_cast<size_t>(g)]; k < first[static_cast<size_t>(g) + 1]; ++k) {
      const int up = uppers[static_cast<size_t>(k)];
      if (--waiting[static_cast<size_t>(up)] == 0) ready.push_back(up);
    }
  }
  if (next_height != bottom() + 1) throw std::logic_error("chew: status neighbours form a cycle");
  height_[static_cast<size_t>(bottom())] = 0;
  height_[static_cast<size_t>(top())] = next_height;
}

}  // namespace blcore::detail::chew
