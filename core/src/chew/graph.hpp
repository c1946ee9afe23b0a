// The planar straight-line graph as the divide-and-conquer engine sees it:
// vertices in x order (ties by y, which is the paper's "rotate the graph"
// done symbolically: strip boundaries fall between consecutive vertices of
// this order), G-edges as pairs of those ranks.
#pragma once

#include <climits>
#include <span>
#include <utility>
#include <vector>

#include "chew/sites.hpp"

namespace blcore::detail::chew {

/// A G-edge between vertices of rank lo < hi. The two sentinels (ids
/// bottom() and top()) stand for the lower and upper edge of Chew's
/// enclosing rectangle, at y = -inf and +inf.
struct GEdge {
  int lo, hi;
};

class Graph {
 public:
  Graph(std::span<const Vec2> sorted_points, std::vector<GEdge> edges);

  const Sites& sites() const { return sites_; }
  Sites& sites() { return sites_; }
  int vertex_count() const { return sites_.real_count(); }
  const GEdge& edge(int g) const { return edges_[static_cast<size_t>(g)]; }
  int bottom() const { return static_cast<int>(edges_.size()) - 2; }
  int top() const { return static_cast<int>(edges_.size()) - 1; }
  int edge_count() const { return static_cast<int>(edges_.size()); }  // with sentinels
  /// G-edge ends at the vertices of ranks lo..hi-1.
  int ends_in(int lo, int hi) const {
    return first_[static_cast<size_t>(hi)] - first_[static_cast<size_t>(lo)];
  }
  std::span<const int> incident(int v) const {
    return {incident_.data() + first_[static_cast<size_t>(v)],
            incident_.data() + first_[static_cast<size_t>(v) + 1]};
  }

  /// True iff G-edge g lies below h along every vertical line crossing
  /// both. REQUIRES: both cross a common strip boundary, and sweep() has
  /// returned true (it ranks the edges; this compares the ranks).
  bool below(int g, int h) const {
    return height_[static_cast<size_t>(g)] < height_[static_cast<size_t>(h)];
  }

  /// The vertical sweep of section 3: for each vertex, the G-edge
  /// immediately below and above it among those passing it (bottom() /
  /// top() if none). Returns false, leaving the outputs unspecified, if the
  /// graph is not clean: two edges cross or overlap, or a vertex lies in the
  /// interior of an edge (Shamos and Hoey's test rides along the sweep).
  /// Also ranks the edges bottom to top for below().
  bool sweep(std::vector<int>& below_of, std::vector<int>& above_of);

 private:
  // One half of sweep(): the vertices of ranks first..last-1, from the left
  // or from the right; appends the status neighbours it sees.
  bool sweep_range(int first, int last, bool leftward, std::vector<int>& below_of,
                   std::vector<int>& above_of, std::vector<std::pair<int, int>>& lower_upper) const;
  bool below_where_both_pass(int g, int h) const;  // the geometric test behind below()
  bool conflict(int g, int h) const;  // do g and h meet other than at a shared end?
  // Ranks consistent with every below relation the sweep saw between
  // neighbours in its status (a topological order of them).
  void rank_heights(const std::vector<std::pair<int, int>>& lower_upper);

  Sites sites_;
  std::vector<GEdge> edges_;
  std::vector<int> first_, incident_;
  std::vector<int> height_;  // per G-edge, sentinels included; set by sweep()
};

}  // namespace blcore::detail::chew
