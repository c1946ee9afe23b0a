// Inserting constraint segments into a (constrained) Delaunay triangulation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mesh.hpp"

namespace blcore::detail {

/// Thrown by ConstraintInserter::insert when the edges crossed by the pieces
/// inserted so far exceed its crossing limit (Engine::kAuto then starts over
/// with the divide-and-conquer engine).
struct CrossingLimitExceeded {};

/// Inserts input segments one at a time, keeping the triangulation a CDT.
///
/// For each segment a->b: walk from a along the segment collecting the
/// edges it crosses; stop early at a vertex lying exactly on the segment
/// (the segment is split there) or at a constrained edge it crosses (both
/// are split at their intersection vertex). The crossed edges are removed
/// by flips (Sloan 1993, "A fast algorithm for generating constrained
/// Delaunay triangulations"), the new piece is marked constrained, and
/// Lawson flips restore local Delaunayhood of every unconstrained edge —
/// which by the flip lemma makes the result Chew's CDT (section 1).
class ConstraintInserter {
 public:
  /// crossing_limit: the total number of Delaunay edges the segments may
  /// cross (each crossed edge costs a flip) before insert() throws
  /// CrossingLimitExceeded. count_only: walk the segments and count the
  /// edges they cross, but change nothing (no flips, no marks); for a
  /// triangulation with no constrained edges yet (Engine::kAuto's census).
  ConstraintInserter(Mesh& mesh, std::vector<double>& z,
                     std::span<const std::array<Index, 2>> segments,
                     std::span<const Index> vertex_map, size_t crossing_limit = SIZE_MAX,
                     bool count_only = false);

  /// Inserts input segment `s` (its endpoints through vertex_map).
  void insert(Index s);

  /// The input segment an output constrained edge (a, b) lies on.
  Index segment_of(Index a, Index b) const;

  const std::vector<ConstraintCrossing>& crossings() const { return crossings_; }

 private:
  struct Piece {
    Index a, b, segment;
  };

  static std::uint64_t key(Index a, Index b) {
    const auto lo = static_cast<std::uint32_t>(a < b ? a : b);
    const auto hi = static_cast<std::uint32_t>(a < b ? b : a);
    return (std::uint64_t{hi} << 32) | lo;
  }
  void insert_piece(const Piece& piece);
  bool on_input_segment(const Piece& piece, Index x) const;
  // -1, 0 or +1: where p lies between vertices u and w along input segment
  // `segment` (0: strictly between; -1: at or behind u; +1: at or beyond w).
  int place_between(Index segment, const Vec2& p, Index u, Index w) const;
  void mark(Index t, int i, Index segment);
  void unmark(Index a, Index b);
  Index remove_crossed_edges(Index a, Index target, std::vector<std::array<Index, 2>>& crossed);
  void split_at_crossing(const Piece& piece, Index u, Index w, Index hint);
  double z_along(Index segment, double t) const;
  Index endpoint(Index segment, int k) const;

  Mesh& mesh_;
  std::vector<double>& z_;
  std::span<const std::array<Index, 2>> segments_;
  std::span<const Index> vertex_map_;
  std::unordered_map<std::uint64_t, Index> segment_of_edge_;
  std::unordered_set<std::uint64_t> inserted_;  // key(a, b) of every segment inserted
  std::vector<Piece> work_;
  std::vector<ConstraintCrossing> crossings_;
  size_t budget_;
  size_t crossing_limit_;
  size_t crossed_total_ = 0;
  bool count_only_;
};

}  // namespace blcore::detail
