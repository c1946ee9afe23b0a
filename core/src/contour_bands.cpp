// Filled contour bands on a TIN (see contour_bands.hpp for the rules).
#include "blcore/contour_bands.hpp"

#include "contour_inputs.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>

#include "blcore/predicates.hpp"

namespace blcore {

namespace {

// Band numbering over strictly increasing levels h_0 < ... < h_{L-1}.
class Bands {
 public:
  explicit Bands(std::span<const double> h) : h_(h) {}
  /// The band of a point at height z: the number of levels <= z.
  int at(double z) const {
    return static_cast<int>(std::upper_bound(h_.begin(), h_.end(), z) - h_.begin());
  }
  /// The band just below height z: the number of levels < z (== at(z) unless
  /// z is a level).
  int below(double z) const {
    return static_cast<int>(std::lower_bound(h_.begin(), h_.end(), z) - h_.begin());
  }
  double level(int k) const { return h_[static_cast<size_t>(k)]; }

 private:
  std::span<const double> h_;
};

// Union-find with path halving and union by size (Tarjan 1975).
class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n), size_(n, 1) {
    for (size_t i = 0; i < n; ++i) parent_[i] = i;
  }
  size_t find(size_t a) {
    while (parent_[a] != a) {
      parent_[a] = parent_[parent_[a]];
      a = parent_[a];
    }
    return a;
  }
  void unite(size_t a, size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }

 private:
  std::vector<size_t> parent_;
  std::vector<size_t> size_;
};

// A directed boundary edge of one band, the band's area on its left; piece
// is the (triangle, band) piece it bounds.
struct BoundaryEdge {
  Vec2 p, q;
  size_t piece;
};

bool same(const Vec2& a, const Vec2& b) { return a.x == b.x && a.y == b.y; }
bool less_xy(const Vec2& a, const Vec2& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// The level-h crossing on edge (u, v): detail::level_crossing, as contour.cpp
// computes it (from the lower-id endpoint; exactly a vertex at h), so band
// boundaries are the contour lines bit for bit and both triangles of an edge agree.
Vec2 crossing(std::span<const Vec2> P, std::span<const double> z, Index u, Index v, double h) {
  const Index a = std::min(u, v), b = std::max(u, v);
  const auto ia = static_cast<size_t>(a), ib = static_cast<size_t>(b);
  return detail::level_crossing(P[ia], P[ib], z[ia], z[ib], h);
}

// Position of direction v->d in clockwise order starting just after the
// direction v->r (which itself comes last): 0 strictly clockwise within a
// half turn, 1 exactly opposite r, 2 beyond the half turn, 3 along r.
int cw_class(const Vec2& v, const Vec2& r, const Vec2& d) {
  const double o = orient2d(v, r, d);
  if (o < 0) return 0;
  if (o > 0) return 2;
  // collinear with v and r: same ray iff each coordinate moves the same way
  auto sgn = [](double a, double b) { return (a > b) - (a < b); };
  const bool along = sgn(d.x, v.x) == sgn(r.x, v.x) && sgn(d.y, v.y) == sgn(r.y, v.y);
  return along ? 3 : 1;
}

// True iff direction v->a comes strictly before v->b clockwise from v->r.
bool cw_before(const Vec2& v, const Vec2& r, const Vec2& a, const Vec2& b) {
  const int ca = cw_class(v, r, a), cb = cw_class(v, r, b);
  if (ca != cb) return ca < cb;
  if (ca == 1 || ca == 3) return false;
  return orient2d(v, a, b) < 0;  // b is clockwise from a
}

double signed_area(const std::vector<Vec2>& ring) {
  // Shoelace relative to the first point, so large (UTM) coordinates cancel.
  double twice = 0;
  const Vec2 o = ring.front();
  for (size_t i = 1; i + 1 < ring.size(); ++i) {
    twice += (ring[i].x - o.x) * (ring[i + 1].y - o.y) - (ring[i].y - o.y) * (ring[i + 1].x - o.x);
  }
  return 0.5 * twice;
}

// Dissolves one band's boundary edges into polygons (see the header).
std::vector<BandPolygon> dissolve(std::vector<BoundaryEdge>& edges, DisjointSets& pieces,
                                  BandStats& stats) {
  const size_t E = edges.size();
  // Nodes: distinct points (bitwise), so rounding coincidences merge nodes
  // and every node keeps as many edges in as out.
  std::vector<std::pair<Vec2, size_t>> ends;
  ends.reserve(2 * E);
  for (size_t e = 0; e < E; ++e) {
    ends.emplace_back(edges[e].p, 2 * e);
    ends.emplace_back(edges[e].q, 2 * e + 1);
  }
  std::sort(ends.begin(), ends.end(),
            [](const auto& a, const auto& b) { return less_xy(a.first, b.first); });
  std::vector<Vec2> node_xy;
  std::vector<size_t> tail(E), head(E);
  for (size_t i = 0; i < ends.size(); ++i) {
    if (i == 0 || !same(ends[i].first, ends[i - 1].first)) node_xy.push_back(ends[i].first);
    const size_t id = node_xy.size() - 1;
    (ends[i].second % 2 == 0 ? tail : head)[ends[i].second / 2] = id;
  }
  ends.clear();
  ends.shrink_to_fit();

  // Live edges: positive length, and opposite pairs cancelled (a slit where
  // rounding made both sides of a segment boundaries; the pieces meet there).
  std::vector<char> live(E, 1);
  {
    std::vector<size_t> order;
    order.reserve(E);
    for (size_t e = 0; e < E; ++e) {
      if (tail[e] == head[e]) {
        live[e] = 0;
      } else {
        order.push_back(e);
      }
    }
    auto key = [&](size_t e) { return std::minmax(tail[e], head[e]); };
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(a) < key(b); });
    for (size_t i = 0; i < order.size();) {
      size_t j = i;
      while (j < order.size() && key(order[j]) == key(order[i])) ++j;
      std::vector<size_t> fwd, bwd;
      for (size_t k = i; k < j; ++k)
        (tail[order[k]] < head[order[k]] ? fwd : bwd).push_back(order[k]);
      for (size_t k = 0; k < std::min(fwd.size(), bwd.size()); ++k) {
        live[fwd[k]] = live[bwd[k]] = 0;
        pieces.unite(edges[fwd[k]].piece, edges[bwd[k]].piece);
        ++stats.cancelled_edges;
      }
      i = j;
    }
  }

  // Out-edges and in-edges per node (CSR).
  const size_t N = node_xy.size();
  std::vector<size_t> out_first(N + 1, 0), in_first(N + 1, 0);
  for (size_t e = 0; e < E; ++e) {
    if (!live[e]) continue;
    ++out_first[tail[e] + 1];
    ++in_first[head[e] + 1];
  }
  for (size_t v = 0; v < N; ++v) {
    out_first[v + 1] += out_first[v];
    in_first[v + 1] += in_first[v];
  }
  std::vector<size_t> outs(out_first[N]), ins(in_first[N]);
  {
    std::vector<size_t> fo(out_first.begin(), out_first.end() - 1);
    std::vector<size_t> fi(in_first.begin(), in_first.end() - 1);
    for (size_t e = 0; e < E; ++e) {
      if (!live[e]) continue;
      outs[fo[tail[e]]++] = e;
      ins[fi[head[e]]++] = e;
    }
  }

  // Successor of each edge: at its head, the first out-edge clockwise from
  // the reversed edge (the sector of the band's area next to it).
  constexpr size_t kNone = static_cast<size_t>(-1);
  std::vector<size_t> next(E, kNone);
  std::vector<char> taken(E, 0);
  for (size_t v = 0; v < N; ++v) {
    const size_t o0 = out_first[v], o1 = out_first[v + 1];
    const size_t i0 = in_first[v], i1 = in_first[v + 1];
    if (o1 - o0 == 1 && i1 - i0 == 1) {
      next[ins[i0]] = outs[o0];
      continue;
    }
    const Vec2& pv = node_xy[v];
    for (size_t i = i0; i < i1; ++i) {
      const Vec2& back = node_xy[tail[ins[i]]];
      size_t best = kNone;
      for (size_t o = o0; o < o1; ++o) {
        const size_t f = outs[o];
        if (taken[f]) continue;
        if (best == kNone || cw_before(pv, back, node_xy[head[f]], node_xy[head[best]])) best = f;
      }
      if (best != kNone) {
        next[ins[i]] = best;
        taken[best] = 1;
      }
    }
  }

  // Rings (cycles of next), grouped by the component of their pieces.
  struct Ring {
    std::vector<Vec2> pts;
    double area;
    size_t component;
  };
  std::vector<Ring> rings;
  std::vector<char> seen(E, 0);
  for (size_t e0 = 0; e0 < E; ++e0) {
    if (!live[e0] || seen[e0]) continue;
    Ring ring{{}, 0.0, pieces.find(edges[e0].piece)};
    size_t e = e0;
    bool closed = false;
    while (e != kNone && !seen[e]) {
      seen[e] = 1;
      ++stats.boundary_edges;
      ring.pts.push_back(node_xy[tail[e]]);
      e = next[e];
      closed = e == e0;
    }
    if (!closed || ring.pts.size() < 3) continue;  // unbalanced rounding debris
    ring.pts.push_back(ring.pts.front());
    ring.area = signed_area(ring.pts);
    if (ring.area == 0) continue;
    rings.push_back(std::move(ring));
  }

  std::vector<size_t> order(rings.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return rings[a].component < rings[b].component; });
  // Polygons in order of their first ring (i.e. of the triangles).
  std::vector<std::pair<size_t, BandPolygon>> polys;
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j < order.size() && rings[order[j]].component == rings[order[i]].component) ++j;
    std::vector<size_t> shells, holes;
    for (size_t k = i; k < j; ++k) (rings[order[k]].area > 0 ? shells : holes).push_back(order[k]);
    if (shells.empty()) {
      stats.orphan_holes += holes.size();
    } else {
      if (shells.size() > 1) ++stats.extra_shells;
      // the largest shell takes the holes (exactly one shell on a valid TIN)
      const size_t main = *std::max_element(shells.begin(), shells.end(), [&](size_t a, size_t b) {
        return rings[a].area < rings[b].area;
      });
      for (size_t s : shells) {
        BandPolygon poly;
        poly.rings.push_back(std::move(rings[s].pts));
        if (s == main) {
          std::sort(holes.begin(), holes.end());
          for (size_t h : holes) poly.rings.push_back(std::move(rings[h].pts));
        }
        polys.emplace_back(s, std::move(poly));
      }
    }
    i = j;
  }
  std::sort(polys.begin(), polys.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<BandPolygon> out;
  out.reserve(polys.size());
  for (auto& p : polys) out.push_back(std::move(p.second));
  return out;
}

}  // namespace

std::vector<std::vector<BandPolygon>> contour_bands(const TinIndex& tin, std::span<const double> z,
                                                    std::span<const double> levels,
                                                    BandStats* stats_out) {
  const auto P = tin.vertices();
  const auto Ts = tin.triangles();
  const auto Ns = tin.neighbors();
  detail::check_contour_inputs(P.size(), z, levels);
  for (size_t k = 1; k < levels.size(); ++k) {
    if (!(levels[k - 1] < levels[k])) {
      throw std::invalid_argument("levels must be strictly increasing (level " + std::to_string(k) +
                                  " is not above level " + std::to_string(k - 1) + ")");
    }
  }
  const Bands bands(levels);
  const size_t n_bands = levels.size() + 1;
  const size_t T = Ts.size();
  auto Z = [&](Index v) { return z[static_cast<size_t>(v)]; };
  auto XY = [&](Index v) { return P[static_cast<size_t>(v)]; };

  // Each vertex's band and band just below (both monotone in z, so a
  // triangle's or edge's bands are the min / max over its vertices).
  std::vector<int> at_v(P.size()), below_v(P.size());
  for (size_t v = 0; v < P.size(); ++v) {
    at_v[v] = bands.at(z[v]);
    below_v[v] = bands.below(z[v]);
  }
  auto AT = [&](Index v) { return at_v[static_cast<size_t>(v)]; };
  auto BELOW = [&](Index v) { return below_v[static_cast<size_t>(v)]; };

  // Pieces: triangle t has one for each band in [lo_band[t], lo_band[t] + count).
  std::vector<int> lo_band(T);
  std::vector<size_t> first(T + 1, 0);
  for (size_t t = 0; t < T; ++t) {
    const auto& V = Ts[t];
    const bool flat = Z(V[0]) == Z(V[1]) && Z(V[1]) == Z(V[2]);
    lo_band[t] = std::min({AT(V[0]), AT(V[1]), AT(V[2])});
    const int hi_band = flat ? lo_band[t] : std::max({BELOW(V[0]), BELOW(V[1]), BELOW(V[2])});
    first[t + 1] = first[t] + static_cast<size_t>(hi_band - lo_band[t] + 1);
  }
  auto piece = [&](Index t, int b) {
    assert(b >= lo_band[static_cast<size_t>(t)]);
    return first[static_cast<size_t>(t)] + static_cast<size_t>(b - lo_band[static_cast<size_t>(t)]);
  };
  DisjointSets pieces(first[T]);
  std::vector<std::vector<BoundaryEdge>> edges(n_bands);
  auto emit = [&](Vec2 p, Vec2 q, Index t, int b) {
    edges[static_cast<size_t>(b)].push_back({p, q, piece(t, b)});
  };
  // The band that triangle t has next to its edge i when that edge is at
  // constant height c.
  auto side_band = [&](Index t, int i, Index a) {
    return Z(Ts[static_cast<size_t>(t)][static_cast<size_t>(i)]) >= Z(a) ? AT(a) : BELOW(a);
  };

  for (size_t ts = 0; ts < T; ++ts) {
    const Index t = static_cast<Index>(ts);
    const auto& V = Ts[ts];
    // Edges i: V[i+1] -> V[i+2] (counter-clockwise: t on the left).
    for (int i = 0; i < 3; ++i) {
      const Index a = V[static_cast<size_t>((i + 1) % 3)], b = V[static_cast<size_t>((i + 2) % 3)];
      const Index u = Ns[ts][static_cast<size_t>(i)];
      if (u != kNoNeighbor && u < t) continue;  // each shared edge once
      const double za = Z(a), zb = Z(b);
      if (za == zb) {
        const int sb = side_band(t, i, a);
        if (u == kNoNeighbor) {
          emit(XY(a), XY(b), t, sb);
          continue;
        }
        int j = 0;
        while (j < 3 && Ns[static_cast<size_t>(u)][static_cast<size_t>(j)] != t) ++j;
        assert(j < 3);
        const int su = side_band(u, j, a);
        if (sb == su) {
          pieces.unite(piece(t, sb), piece(u, su));
        } else {
          emit(XY(a), XY(b), t, sb);
          emit(XY(b), XY(a), u, su);
        }
      } else if (u != kNoNeighbor) {
        for (int k = std::min(AT(a), AT(b)), k1 = std::max(BELOW(a), BELOW(b)); k <= k1; ++k) {
          pieces.unite(piece(t, k), piece(u, k));
        }
      } else {
        // TIN boundary: the edge's pieces between its crossings, a -> b.
        Vec2 prev = XY(a);
        if (za < zb) {
          const int k1 = BELOW(b);
          for (int k = AT(a); k < k1; ++k) {
            const Vec2 c = crossing(P, z, a, b, bands.level(k));
            emit(prev, c, t, k);
            prev = c;
          }
          emit(prev, XY(b), t, k1);
        } else {
          const int k0 = AT(b);
          for (int k = BELOW(a); k > k0; --k) {
            const Vec2 c = crossing(P, z, a, b, bands.level(k - 1));
            emit(prev, c, t, k);
            prev = c;
          }
          emit(prev, XY(b), t, k0);
        }
      }
    }
    // Level lines through the triangle: levels h with min z < h <= max z,
    // traced as contours() does (higher ground on the left).
    for (int k = lo_band[ts], k1 = std::max({AT(V[0]), AT(V[1]), AT(V[2])}); k < k1; ++k) {
      const double h = bands.level(k);
      const int at_level = (Z(V[0]) == h) + (Z(V[1]) == h) + (Z(V[2]) == h);
      if (at_level == 2) continue;  // the line runs along an edge at constant h: handled above
      int enter = -1, leave = -1;
      for (int i = 0; i < 3; ++i) {
        const bool pa = Z(V[static_cast<size_t>((i + 1) % 3)]) >= h;
        const bool pb = Z(V[static_cast<size_t>((i + 2) % 3)]) >= h;
        if (pa && !pb) enter = i;
        if (!pa && pb) leave = i;
      }
      assert(enter >= 0 && leave >= 0);
      auto edge_crossing = [&](int i) {
        return crossing(P, z, V[static_cast<size_t>((i + 1) % 3)],
                        V[static_cast<size_t>((i + 2) % 3)], h);
      };
      const Vec2 p = edge_crossing(enter), q = edge_crossing(leave);
      if (same(p, q)) continue;  // a lone vertex at h: no area on one side
      // Here lo < h < hi, so both bands have a piece in t.
      emit(p, q, t, k + 1);  // band above on the left
      emit(q, p, t, k);      // band below on the left of the reverse
    }
  }

  BandStats stats;
  stats.pieces = first[T];
  std::vector<std::vector<BandPolygon>> out(n_bands);
  for (size_t b = 0; b < n_bands; ++b) {
    if (edges[b].empty()) continue;
    out[b] = dissolve(edges[b], pieces, stats);
    std::vector<BoundaryEdge>().swap(edges[b]);
  }
  if (stats_out != nullptr) *stats_out = stats;
  return out;
}

}  // namespace blcore
