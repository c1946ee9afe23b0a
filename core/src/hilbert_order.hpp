// Orders of a point set: along a Hilbert curve (insertion order for the
// incremental engine) and lexicographic (x, then y: strips for Chew's).
#pragma once

#include <span>
#include <vector>

#include "blcore/cdt.hpp"

namespace blcore::detail {

/// Indices of `points` sorted along a Hilbert curve over their bounding box
/// (a grid of up to 2^31 cells per axis), ties broken by index so that among exact duplicates
/// the lowest index comes first. Consecutive points are then close, so the
/// walk that locates each new point from the previous one is short
/// (Amenta, Choi, Rote 2003 use the same idea with BRIO rounds).
std::vector<Index> hilbert_order(std::span<const Vec2> points);

/// Indices of `points` by x, then y, then index: exact duplicates are
/// adjacent with the lowest index first.
std::vector<Index> lexicographic_order(std::span<const Vec2> points);

}  // namespace blcore::detail
