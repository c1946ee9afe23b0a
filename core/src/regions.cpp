// Flood fill of TIN triangles across unconstrained edges (see regions.hpp).
#include "blcore/regions.hpp"

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace blcore {

namespace {

std::uint64_t edge_key(Index a, Index b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

}  // namespace

std::vector<Index> label_regions(const TinIndex& tin,
                                 std::span<const std::array<Index, 2>> constrained_edges) {
  const auto n_vertices = static_cast<Index>(tin.vertices().size());
  std::vector<std::uint64_t> walls;
  walls.reserve(constrained_edges.size());
  for (size_t e = 0; e < constrained_edges.size(); ++e) {
    for (Index v : constrained_edges[e]) {
      if (v < 0 || v >= n_vertices) {
        throw std::invalid_argument("constrained edge " + std::to_string(e) + " refers to vertex " +
                                    std::to_string(v) + ", outside 0.." +
                                    std::to_string(n_vertices - 1));
      }
    }
    walls.push_back(edge_key(constrained_edges[e][0], constrained_edges[e][1]));
  }
  std::sort(walls.begin(), walls.end());
  auto is_wall = [&](Index a, Index b) {
    return std::binary_search(walls.begin(), walls.end(), edge_key(a, b));
  };

  const auto Ts = tin.triangles();
  const auto Ns = tin.neighbors();
  std::vector<Index> label(Ts.size(), -1);
  std::vector<Index> stack;
  Index next_label = 0;
  for (size_t seed = 0; seed < Ts.size(); ++seed) {
    if (label[seed] != -1) continue;
    label[seed] = next_label;
    stack.push_back(static_cast<Index>(seed));
    while (!stack.empty()) {
      const Index t = stack.back();
      stack.pop_back();
      for (int i = 0; i < 3; ++i) {
        const Index n = Ns[t][i];
        if (n == kNoNeighbor || label[n] != -1) continue;
        if (is_wall(Ts[t][(i + 1) % 3], Ts[t][(i + 2) % 3])) continue;
        label[n] = next_label;
        stack.push_back(n);
      }
    }
    ++next_label;
  }
  return label;
}

}  // namespace blcore
