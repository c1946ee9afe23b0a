// The CDT invariants the C++ tests check (test_triangulation.cpp, fuzz_triangulate.cpp).
#pragma once

#include <algorithm>
#include <array>
#include <map>
#include <utility>

#include "blcore/cdt.hpp"
#include "blcore/predicates.hpp"

namespace bltest {

// Structural invariants plus local Delaunayhood of unconstrained edges
// (exact predicates). Returns the number of violations (0 = valid).
// REQUIRES: r.constrained_edges sorted.
inline int cdt_violations(const blcore::CdtResult& r) {
  using blcore::Index;
  int bad = 0;
  const auto& V = r.vertices;
  std::map<std::pair<Index, Index>, int> edge_count;
  for (size_t t = 0; t < r.triangles.size(); ++t) {
    const auto& T = r.triangles[t];
    if (blcore::orient2d(V[T[0]], V[T[1]], V[T[2]]) <= 0) ++bad;
    for (int i = 0; i < 3; ++i) {
      const Index a = T[(i + 1) % 3], b = T[(i + 2) % 3];
      ++edge_count[{std::min(a, b), std::max(a, b)}];
      const Index n = r.neighbors[t][i];
      if (n < 0) continue;
      const auto& N = r.triangles[n];
      // The neighbour must share edge (a, b) and point back at t.
      int back = -1;
      for (int j = 0; j < 3; ++j) {
        if (r.neighbors[n][j] == static_cast<Index>(t)) back = j;
      }
      if (back < 0 || N[(back + 1) % 3] != b || N[(back + 2) % 3] != a) {
        ++bad;
        continue;
      }
      const bool constrained = std::binary_search(
          r.constrained_edges.begin(), r.constrained_edges.end(),
          std::array<Index, 2>{std::min(a, b), std::max(a, b)});
      if (!constrained && blcore::incircle(V[T[0]], V[T[1]], V[T[2]], V[N[back]]) > 0) ++bad;
    }
  }
  for (const auto& [e, count] : edge_count) {
    if (count > 2) ++bad;
  }
  return bad;
}

}  // namespace bltest
