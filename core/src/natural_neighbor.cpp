// Natural neighbour interpolation; see blcore/natural_neighbor.hpp.
#include "blcore/natural_neighbor.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <unordered_set>

namespace blcore {

namespace {

constexpr int ccw(int i) { return i == 2 ? 0 : i + 1; }
constexpr int cw(int i) { return i == 0 ? 2 : i - 1; }

std::uint64_t edge_key(Index a, Index b) {
  const auto lo = static_cast<std::uint32_t>(a < b ? a : b);
  const auto hi = static_cast<std::uint32_t>(a < b ? b : a);
  return (std::uint64_t{hi} << 32) | lo;
}

// Circumcentre of (a, b, c) relative to q (subtracting q first keeps UTM
// magnitudes out of the products). Not exact: areas are a weighting, not a
// combinatorial decision; every decision above uses exact predicates.
Vec2 circumcentre(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& q) {
  const double ax = a.x - q.x, ay = a.y - q.y;
  const double bx = b.x - q.x, by = b.y - q.y;
  const double cx = c.x - q.x, cy = c.y - q.y;
  const double a2 = ax * ax + ay * ay, b2 = bx * bx + by * by, c2 = cx * cx + cy * cy;
  const double d = 2.0 * (ax * (by - cy) + bx * (cy - ay) + cx * (ay - by));
  return {(a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / d,
          (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / d};
}

// One query's constrained Bowyer-Watson cavity and the arithmetic on it.
// Scratch arrays are sized to the TIN once and reused across queries.
class CavityInterpolator {
 public:
  CavityInterpolator(const TinIndex& tin, std::span<const double> z,
                     std::span<const std::array<Index, 2>> constrained_edges)
      : tin_(tin), z_(z), stamp_(tin.triangles().size(), 0), slot_(tin.triangles().size(), 0) {
    std::unordered_set<std::uint64_t> constrained;
    constrained.reserve(constrained_edges.size() * 2);
    for (const auto& e : constrained_edges) constrained.insert(edge_key(e[0], e[1]));
    const auto tris = tin.triangles();
    flags_.assign(tris.size(), 0);
    for (size_t t = 0; t < tris.size(); ++t) {
      for (int i = 0; i < 3; ++i) {
        if (constrained.count(edge_key(tris[t][static_cast<size_t>(ccw(i))],
                                       tris[t][static_cast<size_t>(cw(i))]))) {
          flags_[t] = static_cast<std::uint8_t>(flags_[t] | (1u << i));
        }
      }
    }
  }

  enum class Outcome { kSibson, kLinear, kOutside };

  Outcome interpolate(const Vec2& q, double& out) {
    const Index t0 = tin_.locate(q);
    if (t0 == kNoNeighbor) {
      out = std::numeric_limits<double>::quiet_NaN();
      return Outcome::kOutside;
    }
    const auto tris = tin_.triangles();
    const auto nbrs = tin_.neighbors();
    const auto V = tin_.vertices();
    const auto P = [&](Index v) -> const Vec2& { return V[static_cast<size_t>(v)]; };
    const auto& T0 = tris[static_cast<size_t>(t0)];
    for (Index v : T0) {
      if (P(v).x == q.x && P(v).y == q.y) {
        out = z_[static_cast<size_t>(v)];
        return Outcome::kSibson;  // a vertex: every method agrees
      }
    }
    const auto linear = [&](Index t) {
      out = tin_.plane_value(t, z_, q);
      return Outcome::kLinear;
    };

    // 1. The cavity: triangles whose circumcircle strictly contains q,
    //    grown from t0 across unconstrained edges only.
    ++current_;
    cavity_.clear();
    boundary_.clear();
    const auto add = [&](Index t) {
      stamp_[static_cast<size_t>(t)] = current_;
      slot_[static_cast<size_t>(t)] = static_cast<std::uint32_t>(cavity_.size());
      cavity_.push_back(t);
    };
    add(t0);
    for (size_t k = 0; k < cavity_.size(); ++k) {
      const Index t = cavity_[k];
      const auto& T = tris[static_cast<size_t>(t)];
      for (int i = 0; i < 3; ++i) {
        const Index n = nbrs[static_cast<size_t>(t)][static_cast<size_t>(i)];
        const bool blocked = n == kNoNeighbor || ((flags_[static_cast<size_t>(t)] >> i) & 1u);
        if (n == kNoNeighbor) return linear(t0);  // unbounded Voronoi cells
        if (!blocked && stamp_[static_cast<size_t>(n)] != current_) {
          const auto& N = tris[static_cast<size_t>(n)];
          if (incircle(P(N[0]), P(N[1]), P(N[2]), q) > 0) {
            add(n);
            continue;
          }
        }
        // An unblocked neighbour that failed the test can never join later
        // (the test does not depend on the path), so this edge is final.
        if (!blocked && stamp_[static_cast<size_t>(n)] == current_) continue;  // inner edge
        boundary_.push_back({T[static_cast<size_t>(ccw(i))], T[static_cast<size_t>(cw(i))], t});
      }
    }
    // 2. q on a boundary edge (a breakline through q): linear along it.
    for (const Edge& e : boundary_) {
      if (orient2d(P(e.a), P(e.b), q) == 0) return linear(e.owner);
    }

    // 3. Chain the boundary into one counter-clockwise cycle. A constraint
    //    ending inside the cavity leaves a slit (a vertex with two outgoing
    //    edges); the stolen-area construction needs a star polygon.
    for (size_t k = 0; k < boundary_.size(); ++k) {
      for (size_t j = 0; j < k; ++j) {
        if (boundary_[j].a == boundary_[k].a) return linear(t0);
      }
    }
    cycle_.clear();
    cycle_.push_back(0);
    while (cycle_.size() < boundary_.size()) {
      const Index b = boundary_[cycle_.back()].b;
      size_t k = 0;
      while (k < boundary_.size() && boundary_[k].a != b) ++k;
      if (k == boundary_.size() || k == cycle_.front()) return linear(t0);
      cycle_.push_back(k);
    }
    if (boundary_[cycle_.back()].b != boundary_[cycle_.front()].a) return linear(t0);

    // 4. Stolen areas. For boundary vertex v between edges e_prev = (u, v)
    //    and e_next = (v, w): the polygon C(q,u,v), C(q,v,w), then the
    //    circumcentres of the cavity triangles around v from e_next's owner
    //    counter-clockwise to e_prev's owner.
    centres_.resize(cavity_.size());
    for (size_t k = 0; k < cavity_.size(); ++k) {
      const auto& T = tris[static_cast<size_t>(cavity_[k])];
      centres_[k] = circumcentre(P(T[0]), P(T[1]), P(T[2]), q);
    }
    const size_t m = cycle_.size();
    double total = 0.0, weighted = 0.0;
    for (size_t k = 0; k < m; ++k) {
      const Edge& prev = boundary_[cycle_[(k + m - 1) % m]];
      const Edge& next = boundary_[cycle_[k]];
      const Index v = next.a;
      polygon_.clear();
      polygon_.push_back(circumcentre(q, P(prev.a), P(v), q));
      polygon_.push_back(circumcentre(q, P(v), P(next.b), q));
      Index t = next.owner;
      for (size_t guard = 0;; ++guard) {
        if (guard > cavity_.size() || stamp_[static_cast<size_t>(t)] != current_) {
          return linear(t0);
        }
        polygon_.push_back(centres_[slot_[static_cast<size_t>(t)]]);
        if (t == prev.owner) break;
        const auto& T = tris[static_cast<size_t>(t)];
        int i = 0;
        while (T[static_cast<size_t>(i)] != v) ++i;
        t = nbrs[static_cast<size_t>(t)][static_cast<size_t>(ccw(i))];
      }
      double area2 = 0.0;
      for (size_t j = 0; j < polygon_.size(); ++j) {
        const Vec2& p = polygon_[j];
        const Vec2& r = polygon_[(j + 1) % polygon_.size()];
        area2 += p.x * r.y - p.y * r.x;
      }
      if (!(area2 > 0)) return linear(t0);
      total += area2;
      weighted += area2 * z_[static_cast<size_t>(v)];
    }
    out = weighted / total;
    return Outcome::kSibson;
  }

 private:
  struct Edge {
    Index a, b;   // counter-clockwise around the cavity
    Index owner;  // the cavity triangle on its left
  };
  const TinIndex& tin_;
  std::span<const double> z_;
  std::vector<std::uint8_t> flags_;  // bit i: edge opposite vertex i constrained
  std::vector<std::uint32_t> stamp_, slot_;
  std::uint32_t current_ = 0;
  std::vector<Index> cavity_;
  std::vector<Edge> boundary_;
  std::vector<size_t> cycle_;
  std::vector<Vec2> centres_, polygon_;
};

}  // namespace

std::vector<double> interpolate_natural_neighbor(
    const TinIndex& tin, std::span<const double> z,
    std::span<const std::array<Index, 2>> constrained_edges, std::span<const Vec2> queries,
    NaturalNeighborStats* stats) {
  if (z.size() != tin.vertices().size()) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(tin.vertices().size()) + " vertices");
  }
  for (size_t e = 0; e < constrained_edges.size(); ++e) {
    for (Index v : constrained_edges[e]) {
      if (v < 0 || static_cast<size_t>(v) >= tin.vertices().size()) {
        throw std::invalid_argument("constrained edge " + std::to_string(e) + " refers to vertex " +
                                    std::to_string(v) + ", out of range");
      }
    }
  }
  CavityInterpolator cavity(tin, z, constrained_edges);
  std::vector<double> out(queries.size());
  NaturalNeighborStats local;
  for (size_t i = 0; i < queries.size(); ++i) {
    switch (cavity.interpolate(queries[i], out[i])) {
      case CavityInterpolator::Outcome::kSibson: ++local.sibson; break;
      case CavityInterpolator::Outcome::kLinear: ++local.linear_fallback; break;
      case CavityInterpolator::Outcome::kOutside: ++local.outside; break;
    }
  }
  if (stats) *stats = local;
  return out;
}

}  // namespace blcore
