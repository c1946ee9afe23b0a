// The vertices of Chew's strip triangulations and the two predicates the
// merge needs, exact for finite and infinite vertices alike.
//
// Chew 1989, section 4: a false vertex is created where a G-edge crosses a
// strip boundary, but "in all other respects it is treated as if it is
// located at infinity", at one of (-inf,-inf), (+inf,-inf), (-inf,+inf),
// (+inf,+inf): x is -inf on the strip's left side, +inf on its right; y is
// -inf when the vertex is seen from above its G-edge and +inf from below.
// We keep the paper's alternative form ("each single false vertex ... can be
// considered two vertices, one with +inf as the y-coordinate and one with
// -inf"), so every infinite vertex has one fixed corner.
//
// Orientations and circles involving infinite vertices are the limits, as
// W -> inf, of the same tests on the points (sx W, sy W^2) (seen from above)
// and (sx W, sy W^3) (seen from below): Chew's corners, approached steeply,
// so that an orientation test with one infinite vertex never ties (the
// approach is vertical, the tilt breaks vertical ties), and at different
// rates below and above, so that opposite corners ((+inf,-inf) and
// (-inf,+inf)) are never collinear with a finite vertex. Being limits of
// one fixed configuration, the answers are consistent with each other, which
// is what the merge loop's correctness rests on. A circle through finite
// vertices only never holds an infinite vertex (section 4: "infinite
// vertices ... cannot be within any finite circle"); circles through
// infinite vertices are half-planes or hold every finite point, and may hold
// other infinite vertices. Common cases have closed forms that reduce to
// orient2d and coordinate comparisons; the rest, and all ties, are decided by
// expanding the in-circle determinant as a polynomial in W with exact
// coefficients (in_circle_limit), so every answer is exact.
#pragma once

#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "blcore/predicates.hpp"
#include "chew/arena.hpp"

namespace blcore::detail::chew {

struct Corner {
  std::int8_t sx;  ///< -1: left side of the strip, +1: right side
  std::int8_t sy;  ///< -1: seen from above its G-edge, +1: from below
};

/// Vertex ids 0..real_count()-1 are finite points (in x-sorted order);
/// larger ids are infinite vertices, each at a fixed Corner.
class Sites {
 public:
  /// Room for kOwnInfinite infinite vertices of each corner of its own (the
  /// orientation tests of the sweep use none; the predicate tests a few).
  explicit Sites(std::span<const Vec2> finite);
  /// Infinite vertices 4 s + c for the slots s of `slots`, a pool for each
  /// corner c (see corner()); ids must be disjoint from other Sites' and
  /// above the finite ones: slots at least first_slot(finite.size()).
  Sites(std::span<const Vec2> finite, const IdPool& slots)
      : finite_(finite), slots_{slots, slots, slots, slots} {}
  static constexpr int kOwnInfinite = 1024;
  /// The first slot whose ids are all above n finite ones.
  static int first_slot(int n) { return (n + 3) / 4; }

  int real_count() const { return static_cast<int>(finite_.size()); }
  bool is_infinite(int v) const { return v >= real_count(); }
  const Vec2& point(int v) const { return finite_[static_cast<size_t>(v)]; }
  /// An infinite vertex's corner is in the low bits of its id (bit 0: right
  /// side, bit 1: seen from below), so that no test loads it (a corner
  /// array's lookups are cache misses on the merge loop's path).
  static Corner corner(int v) {
    return {static_cast<std::int8_t>((v & 1) != 0 ? 1 : -1),
            static_cast<std::int8_t>((v & 2) != 0 ? 1 : -1)};
  }

  /// A new infinite vertex (ids of released ones are reused). THROWS
  /// IdsExhausted.
  int add_infinite(Corner c) {
    const int kind = (c.sx > 0 ? 1 : 0) | (c.sy > 0 ? 2 : 0);
    return 4 * slots_[kind].take() + kind;
  }
  void release(int v) { slots_[v & 3].release(v >> 2); }
  std::span<const Vec2> finite() const { return finite_; }

  /// Takes over the infinite vertices of `other`: their ids stay what they are.
  void absorb(Sites&& other) {
    for (int k = 0; k < 4; ++k) slots_[k].absorb(std::move(other.slots_[k]));
  }

  /// Sign (-1, 0, +1) of the orientation of p, q, r in the limit.
  int orient(int p, int q, int r) const {
    if (!is_infinite(p) && !is_infinite(q) && !is_infinite(r)) {
      const double o = orient2d(point(p), point(q), point(r));
      return (o > 0) - (o < 0);
    }
    return orient_corners(p, q, r);
  }

  /// True iff d lies strictly inside the (limit) circle through a, b, c.
  /// REQUIRES: orient(a, b, c) > 0.
  bool in_circle(int a, int b, int c, int d) const;

  /// The same limit by brute force: the in-circle determinant expanded as a
  /// polynomial in W with exact coefficients. Slow; the reference for tests.
  bool in_circle_limit(int a, int b, int c, int d) const;

 private:
  static int rate(Corner c) { return c.sy < 0 ? 2 : 3; }  // y = sy W^rate
  int orient_corners(int p, int q, int r) const;        // some infinite
  int orient_one_infinite(int p, int q, int r) const;   // r infinite
  int orient_two_infinite(int p, int q, int r) const;   // q, r infinite
  bool circle_one_infinite(int a, int b, int d) const;  // c infinite
  bool circle_with_one_infinite(int p, int q, int r, int d) const;  // r infinite
  bool circle_with_two_infinite(int p, int q, int r, int d) const;  // q, r infinite

  std::span<const Vec2> finite_;
  IdPool slots_[4];  // by corner: (v & 3) of the ids 4 s + (v & 3) they give
};

}  // namespace blcore::detail::chew
