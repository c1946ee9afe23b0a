// The triangulation data structure: flat arrays of triangles with neighbour
// links and per-edge constraint flags, closed by ghost triangles.
//
// Layout (CGAL's vocabulary, artem-ogre/CDT's flat storage):
//
//                v[2]
//                 /\   .
//       edge 1   /  \   edge 0        edge i is opposite v[i];
//    (v[2],v[0])/    \ (v[1],v[2])    nbr[i] is the triangle across it;
//              /______\ .             bit i of cons is set if it is
//           v[0] edge 2 v[1]          a constrained edge.
//
// Every hull edge has a ghost triangle on its outer side whose third vertex
// is kInfinite, so every triangle has three neighbours and point location,
// splitting and flipping need no special cases on the hull. A ghost
// triangle (a, b, kInfinite) is counter-clockwise in the sense that the
// outside of the hull lies to the left of a->b; its "circumcircle" is the
// open half-plane left of a->b (the limit of circles through a and b).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "blcore/cdt.hpp"

namespace blcore::detail {

inline constexpr Index kInfinite = -1;  // the vertex at infinity
inline constexpr Index kNone = -1;      // no triangle

inline constexpr int ccw(int i) { return i == 2 ? 0 : i + 1; }
inline constexpr int cw(int i) { return i == 0 ? 2 : i - 1; }

struct Triangle {
  std::array<Index, 3> v;
  std::array<Index, 3> nbr;
  std::uint8_t cons = 0;  // bit i: edge opposite v[i] is constrained

  bool is_ghost() const { return v[0] == kInfinite || v[1] == kInfinite || v[2] == kInfinite; }
  int index_of(Index vertex) const {
    return v[0] == vertex ? 0 : v[1] == vertex ? 1 : v[2] == vertex ? 2 : -1;
  }
  /// REQUIRES: t is a neighbour of this triangle.
  int index_of_neighbor(Index t) const { return nbr[0] == t ? 0 : nbr[1] == t ? 1 : 2; }
  bool constrained(int i) const { return (cons >> i) & 1u; }
  void set_constrained(int i, bool on) {
    cons = static_cast<std::uint8_t>(on ? (cons | (1u << i)) : (cons & ~(1u << i)));
  }
};

/// Where a query point lies relative to the triangulation.
enum class LocateKind { kFace, kEdge, kVertex, kOutside };
struct Location {
  LocateKind kind;
  Index tri;   // the containing triangle (a ghost when kOutside)
  int index;   // kEdge: the edge opposite v[index]; kVertex: v[index]
};

class Mesh {
 public:
  explicit Mesh(std::vector<Vec2>& points) : pts_(points) {}

  std::vector<Triangle> tris;
  std::vector<Index> vertex_tri;  // one incident triangle per vertex, or kNone

  const Vec2& point(Index v) const { return pts_[static_cast<size_t>(v)]; }
  std::vector<Vec2>& points() { return pts_; }

  /// Starts the triangulation with one real triangle and its three ghosts.
  /// REQUIRES: orient2d(a, b, c) > 0.
  void init(Index a, Index b, Index c);

  /// Locates p by a remembering stochastic visibility walk from `hint`
  /// (Devillers, Pion, Teillaud 2002): it terminates on any triangulation,
  /// constrained or not, with probability 1.
  Location locate(const Vec2& p, Index hint) const;

  /// Inserts vertex v (already in points()) at location `loc` and restores
  /// the (constrained) Delaunay property by Lawson flips; never flips a
  /// constrained edge. Returns a triangle incident to v.
  Index insert_vertex(Index v, const Location& loc);

  /// Flips the edge opposite v[i] of triangle t. The new triangles keep
  /// t.v[i] at index 0. REQUIRES: the edge is not constrained and the
  /// quadrilateral is strictly convex.
  void flip(Index t, int i);

  /// Lawson's flip loop over a stack of (triangle, edge) candidates until
  /// every unconstrained edge reached is locally Delaunay. With
  /// around_new_vertex, every candidate has the new vertex at index 0 and
  /// only edges opposite it are re-examined after a flip; otherwise all four
  /// edges of the flipped quadrilateral are.
  void legalize(std::vector<std::pair<Index, int>>& stack, bool around_new_vertex);

  /// True if the edge opposite v[i] of t is unconstrained and not locally
  /// Delaunay, i.e. the opposite vertex of the neighbour is inside the
  /// (generalised, for ghosts) circumcircle of t, or vice versa.
  bool should_flip(Index t, int i) const;

  /// Finds the triangle having the directed edge a->b (a, b finite or not)
  /// and returns (triangle, index of the edge); (kNone, -1) if no such edge.
  std::pair<Index, int> find_edge(Index a, Index b) const;

  void set_constrained_edge(Index t, int i, bool on);

 private:
  Index new_triangle(Index a, Index b, Index c);
  void link(Index t, int i, Index n);  // sets both sides of a neighbour link
  void touch(Index t);                 // records t as incident to its vertices
  bool in_generalized_circle(const Triangle& t, const Vec2& p) const;

  std::vector<Vec2>& pts_;
  std::vector<std::pair<Index, int>> flip_stack_;
  mutable std::uint32_t rng_ = 0x9e3779b9u;
};

}  // namespace blcore::detail
