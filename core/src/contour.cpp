// Contour tracing on a TIN (see contour.hpp for the rules).
#include "blcore/contour.hpp"

#include "contour_inputs.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace blcore {

namespace {

// One level's view of the mesh: sides of vertices and crossing points.
class LevelTracer {
 public:
  LevelTracer(const TinIndex& tin, std::span<const double> z, double h) : tin_(tin), z_(z), h_(h) {}

  bool above(Index v) const { return z_[v] >= h_; }

  // For a crossed triangle (vertices on both sides), walking its boundary
  // counter-clockwise crosses the level twice: once going from above to
  // below (where the contour enters, with higher ground on its left) and
  // once from below to above (where it leaves). Edge i runs v[i+1] -> v[i+2].
  struct Passage {
    int enter, leave;  // edge indices
  };
  Passage passage(Index t) const {
    const auto& T = tin_.triangles()[t];
    Passage p{-1, -1};
    for (int i = 0; i < 3; ++i) {
      const bool a = above(T[(i + 1) % 3]), b = above(T[(i + 2) % 3]);
      if (a && !b) p.enter = i;
      if (!a && b) p.leave = i;
    }
    return p;
  }

  // Crossing on edge i of t, computed from the edge's endpoints in id order
  // so both triangles sharing the edge get identical bits.
  Vec2 crossing(Index t, int i) const {
    const auto& T = tin_.triangles()[t];
    const Index a = std::min(T[(i + 1) % 3], T[(i + 2) % 3]);
    const Index b = std::max(T[(i + 1) % 3], T[(i + 2) % 3]);
    return detail::level_crossing(tin_.vertices()[a], tin_.vertices()[b], z_[a], z_[b], h_);
  }

  Index across(Index t, int i) const { return tin_.neighbors()[t][i]; }

 private:
  const TinIndex& tin_;
  std::span<const double> z_;
  double h_;
};

bool same(const Vec2& a, const Vec2& b) { return a.x == b.x && a.y == b.y; }

// Appends p unless it repeats the last point (the line passed through a
// vertex exactly at the level).
void append_distinct(std::vector<Vec2>& pts, Vec2 p) {
  if (pts.empty() || !same(pts.back(), p)) pts.push_back(p);
}

// Traces every polyline of one level through the crossed triangles `crossed`
// (ascending ids). visited[t] == stamp marks triangles already traced.
std::vector<Polyline> trace_level(const LevelTracer& level, std::span<const Index> crossed,
                                  std::vector<int>& visited, int stamp) {
  std::vector<Polyline> lines;
  for (Index t : crossed) {
    if (visited[t] == stamp) continue;
    // Back up to where the line starts: a boundary edge, or t itself (ring).
    // Entering and leaving edges pair up across shared edges, so this walk
    // follows a simple path or cycle.
    Index start = t;
    for (;;) {
      const Index prev = level.across(start, level.passage(start).enter);
      if (prev == kNoNeighbor || prev == t) break;
      start = prev;
    }
    Polyline line;
    append_distinct(line.points, level.crossing(start, level.passage(start).enter));
    for (Index u = start;;) {
      visited[u] = stamp;
      const int leave = level.passage(u).leave;
      append_distinct(line.points, level.crossing(u, leave));
      u = level.across(u, leave);
      if (u == kNoNeighbor || u == start) break;
    }
    // A line that leaves and re-enters through the same boundary vertex at
    // the level is geometrically a ring too.
    line.closed = line.points.size() >= 2 && same(line.points.front(), line.points.back());
    if (line.points.size() < 2) continue;  // shrank to a point: a peak at the level
    lines.push_back(std::move(line));
  }
  return lines;
}

}  // namespace

std::vector<std::vector<Polyline>> contours(const TinIndex& tin, std::span<const double> z,
                                            std::span<const double> levels) {
  detail::check_contour_inputs(tin.vertices().size(), z, levels);
  std::vector<double> sorted(levels.begin(), levels.end());
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());

  // Bucket triangles by the levels they cross, h in (min z, max z], as CSR
  // (counting pass, then fill pass; ids come out ascending per level).
  const auto Ts = tin.triangles();
  const size_t n_levels = sorted.size();
  auto crossed_levels = [&](const std::array<Index, 3>& T) {
    const double lo = std::min({z[T[0]], z[T[1]], z[T[2]]});
    const double hi = std::max({z[T[0]], z[T[1]], z[T[2]]});
    const auto first = std::upper_bound(sorted.begin(), sorted.end(), lo) - sorted.begin();
    const auto last = std::upper_bound(sorted.begin(), sorted.end(), hi) - sorted.begin();
    return std::pair<size_t, size_t>(static_cast<size_t>(first), static_cast<size_t>(last));
  };
  std::vector<size_t> first(n_levels + 1, 0);
  for (const auto& T : Ts) {
    const auto [a, b] = crossed_levels(T);
    for (size_t k = a; k < b; ++k) ++first[k + 1];
  }
  for (size_t k = 0; k < n_levels; ++k) first[k + 1] += first[k];
  std::vector<Index> crossed(first[n_levels]);
  {
    std::vector<size_t> fill(first.begin(), first.end() - 1);
    for (size_t t = 0; t < Ts.size(); ++t) {
      const auto [a, b] = crossed_levels(Ts[t]);
      for (size_t k = a; k < b; ++k) crossed[fill[k]++] = static_cast<Index>(t);
    }
  }

  std::vector<std::vector<Polyline>> by_sorted(n_levels);
  std::vector<int> visited(Ts.size(), -1);
  for (size_t k = 0; k < n_levels; ++k) {
    const LevelTracer level(tin, z, sorted[k]);
    by_sorted[k] = trace_level(
        level, std::span<const Index>(crossed.data() + first[k], first[k + 1] - first[k]), visited,
        static_cast<int>(k));
  }
  std::vector<std::vector<Polyline>> out(levels.size());
  for (size_t k = 0; k < levels.size(); ++k) {
    const auto it = std::lower_bound(sorted.begin(), sorted.end(), levels[k]);
    out[k] = by_sorted[static_cast<size_t>(it - sorted.begin())];
  }
  return out;
}

}  // namespace blcore
