// TinIndex: mesh validation, the location grid, and exact point location.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "blcore/tin.hpp"
#include "chew/threads.hpp"

namespace blcore {

namespace {

std::invalid_argument bad_triangle(size_t t, const std::string& what) {
  return std::invalid_argument("triangle " + std::to_string(t) + ": " + what);
}

// Top-left rule for the CCW edge a->b (y up): see tin.hpp.
bool is_top_left(const Vec2& a, const Vec2& b) { return b.y < a.y || (b.y == a.y && b.x < a.x); }

}  // namespace

TinIndex::TinIndex(std::span<const Vec2> vertices, std::span<const std::array<Index, 3>> triangles,
                   std::span<const std::array<Index, 3>> neighbors, Storage vertex_storage,
                   Storage topology_storage)
    : vertices_(vertices), triangles_(triangles), neighbors_(neighbors) {
  if (vertex_storage == Storage::kCopy) {
    own_vertices_.assign(vertices.begin(), vertices.end());
    vertices_ = own_vertices_;
  }
  if (topology_storage == Storage::kCopy) {
    detail::chew::run_both([&] { own_triangles_.assign(triangles.begin(), triangles.end()); },
                           [&] { own_neighbors_.assign(neighbors.begin(), neighbors.end()); },
                           triangles.size() >= kParallelTriangles);
    triangles_ = own_triangles_;
    neighbors_ = own_neighbors_;
  }
  if (neighbors_.size() != triangles_.size()) {
    throw std::invalid_argument("neighbors has " + std::to_string(neighbors_.size()) +
                                " rows, triangles has " + std::to_string(triangles_.size()));
  }
  // Each check runs on two halves of the triangles at once when a core is
  // spare; the first half's error is the lower triangle's, and run_both
  // rethrows it first, so the error named is the one a single pass meets.
  const auto halves = [&](auto&& check) {
    const size_t mid = triangles_.size() / 2;
    detail::chew::run_both([&] { check(size_t{0}, mid); }, [&] { check(mid, triangles_.size()); },
                           triangles_.size() >= kParallelTriangles);
  };
  const auto n_vertices = static_cast<Index>(vertices_.size());
  const auto n_triangles = static_cast<Index>(triangles_.size());
  halves([&](size_t begin, size_t end) {
    for (size_t t = begin; t < end; ++t) {
      for (Index v : triangles_[t]) {
        if (v < 0 || v >= n_vertices) {
          throw bad_triangle(t, "vertex id " + std::to_string(v) + " outside 0.." +
                                    std::to_string(n_vertices - 1));
        }
      }
    }
  });
  halves([&](size_t begin, size_t end) {
    for (size_t t = begin; t < end; ++t) check_triangle(t, n_triangles);
  });
}

void TinIndex::check_triangle(size_t t, Index n_triangles) const {
  const auto& T = triangles_[t];
  // Coordinate by coordinate: a sum of finite coordinates near 1e308 overflows.
  if (!std::all_of(T.begin(), T.end(), [&](Index v) {
        return std::isfinite(vertices_[v].x) && std::isfinite(vertices_[v].y);
      })) {
    throw bad_triangle(t, "a vertex has a NaN or infinite coordinate");
  }
  if (orient2d(vertices_[T[0]], vertices_[T[1]], vertices_[T[2]]) <= 0) {
    throw bad_triangle(t, "not strictly counter-clockwise");
  }
  for (int i = 0; i < 3; ++i) {
    const Index n = neighbors_[t][i];
    if (n == kNoNeighbor) continue;
    if (n < 0 || n >= n_triangles) {
      throw bad_triangle(t, "neighbor " + std::to_string(n) + " out of range");
    }
    const Index a = T[(i + 1) % 3], b = T[(i + 2) % 3];
    bool points_back = false;
    for (int j = 0; j < 3; ++j) {
      const auto& N = triangles_[n];
      if (neighbors_[n][j] == static_cast<Index>(t) && N[(j + 1) % 3] == b && N[(j + 2) % 3] == a) {
        points_back = true;
      }
    }
    if (!points_back) {
      throw bad_triangle(t, "neighbor " + std::to_string(n) + " across edge (" + std::to_string(a) +
                                ", " + std::to_string(b) + ") does not share that edge back");
    }
  }
}

namespace {

// The cell of offset d from the grid's origin along one axis, clamped to
// 0..n-1. A NaN offset (an infinite query on a one-cell axis, whose inverse
// width is 0) maps to cell 0: casting NaN to int would be undefined.
int clamped_cell(double d, double inv, int n) {
  const double c = std::floor(d * inv);
  if (!(c > 0)) return 0;
  return static_cast<int>(std::min(c, static_cast<double>(n - 1)));
}

// Cells along an axis of extent w (hi - lo, >= 0): `n` cells of width w / n
// when that width and its inverse are normal numbers far from both ends of
// the double range; otherwise one cell. Extents of subnormal or near-overflow
// size (coordinates of 1e-320 or spanning -1e308..1e308) then give a
// correct, if slow, one-cell axis instead of an infinite scale: the 1%-of-a-
// cell padding below must stay a normal number to cover rounding.
void axis_cells(double w, int& n, double& cell, double& inv) {
  constexpr double kSmallest = 0x1p-960, kLargest = 0x1p960;
  cell = w / n;
  if (!(cell >= kSmallest && cell <= kLargest)) {
    n = 1;
    cell = std::isfinite(w) && w >= kSmallest ? w : std::numeric_limits<double>::infinity();
  }
  inv = std::isfinite(cell) ? n / w : 0.0;
}

}  // namespace

int TinIndex::cell_x(double x) const { return clamped_cell(x - grid_.x0, grid_.inv_w, grid_.nx); }

int TinIndex::cell_y(double y) const { return clamped_cell(y - grid_.y0, grid_.inv_h, grid_.ny); }

void TinIndex::build_grid() const {
  if (triangles_.empty()) return;
  // The two halves of the triangles on two cores when one is spare: the
  // box is the min and max of the halves' (exact), and each cell list is
  // the first half's ids, then the second's, both ascending, as one pass
  // writes it.
  const size_t mid = triangles_.size() / 2;
  const bool parallel = triangles_.size() >= kParallelTriangles;
  const auto box_of = [&](size_t begin, size_t end, Vec2& lo, Vec2& hi) {
    lo = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    hi = {-lo.x, -lo.y};
    for (size_t t = begin; t < end; ++t) {
      for (Index v : triangles_[t]) {
        lo.x = std::min(lo.x, vertices_[v].x);
        lo.y = std::min(lo.y, vertices_[v].y);
        hi.x = std::max(hi.x, vertices_[v].x);
        hi.y = std::max(hi.y, vertices_[v].y);
      }
    }
  };
  Vec2 lo2, hi2;
  detail::chew::run_both([&] { box_of(0, mid, lo_, hi_); },
                         [&] { box_of(mid, triangles_.size(), lo2, hi2); }, parallel);
  lo_ = {std::min(lo_.x, lo2.x), std::min(lo_.y, lo2.y)};
  hi_ = {std::max(hi_.x, hi2.x), std::max(hi_.y, hi2.y)};
  // About one cell per triangle: short lists, memory O(T).
  const double w = hi_.x - lo_.x, h = hi_.y - lo_.y;  // > 0: triangles are non-degenerate
  const double cells = static_cast<double>(triangles_.size());
  // The aspect ratio may be 0, infinite or NaN at the ends of the double
  // range; the clamps (NaN -> 1 by the negated test) keep nx, ny in 1..8192.
  const double aspect = w / h;
  auto side = [](double c) { return !(c >= 1.0) ? 1 : static_cast<int>(std::min(c, 8192.0)); };
  grid_.nx = side(std::ceil(std::sqrt(cells * aspect)));
  grid_.ny = side(std::ceil(std::sqrt(cells / aspect)));
  grid_.x0 = lo_.x;
  grid_.y0 = lo_.y;
  axis_cells(w, grid_.nx, grid_.cell_w, grid_.inv_w);
  axis_cells(h, grid_.ny, grid_.cell_h, grid_.inv_h);

  // Cells of triangle t, row by row: the x-extent of t clipped to the row's
  // y band. Bands and extents are padded by 1% of a cell so that rounding in
  // this floating-point clip (and in cell_x/cell_y, which are monotone) can
  // never leave out a cell a point of t maps to.
  auto for_each_cell = [&](const std::array<Index, 3>& T, auto&& visit) {
    const Vec2 p[3] = {vertices_[T[0]], vertices_[T[1]], vertices_[T[2]]};
    const double ymin = std::min({p[0].y, p[1].y, p[2].y});
    const double ymax = std::max({p[0].y, p[1].y, p[2].y});
    const int cy0 = cell_y(ymin), cy1 = cell_y(ymax);
    const double pad_y = 0.01 * grid_.cell_h, pad_x = 0.01 * grid_.cell_w;
    for (int cy = cy0; cy <= cy1; ++cy) {
      // The first and last rows reach to the box's edges (and a one-row
      // grid, whose cell height may be infinite, is the whole box).
      const double band_lo = cy == 0 ? ymin : std::max(ymin, grid_.y0 + cy * grid_.cell_h - pad_y);
      const double band_hi = cy == grid_.ny - 1
                                 ? ymax
                                 : std::min(ymax, grid_.y0 + (cy + 1) * grid_.cell_h + pad_y);
      double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
      auto take = [&](double x) {
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
      };
      for (int i = 0; i < 3; ++i) {
        const Vec2& a = p[i];
        const Vec2& b = p[(i + 1) % 3];
        if (a.y >= band_lo && a.y <= band_hi) take(a.x);
        if (a.y == b.y) continue;
        for (double yl : {band_lo, band_hi}) {
          if ((a.y < yl && yl < b.y) || (b.y < yl && yl < a.y)) {
            take(a.x + (yl - a.y) * (b.x - a.x) / (b.y - a.y));
          }
        }
      }
      if (xmin > xmax) continue;
      const int cx0 = grid_.nx == 1 ? 0 : cell_x(xmin - pad_x);
      const int cx1 = grid_.nx == 1 ? 0 : cell_x(xmax + pad_x);
      for (int cx = cx0; cx <= cx1; ++cx) visit(cy * grid_.nx + cx);
    }
  };

  const size_t n_cells = static_cast<size_t>(grid_.nx) * static_cast<size_t>(grid_.ny);
  std::vector<Index> count_a(n_cells, 0), count_b(n_cells, 0);
  const auto count = [&](size_t begin, size_t end, std::vector<Index>& n) {
    for (size_t t = begin; t < end; ++t) for_each_cell(triangles_[t], [&](int c) { ++n[c]; });
  };
  detail::chew::run_both([&] { count(0, mid, count_a); },
                         [&] { count(mid, triangles_.size(), count_b); }, parallel);
  grid_.first.assign(n_cells + 1, 0);
  for (size_t c = 0; c < n_cells; ++c) {
    grid_.first[c + 1] = grid_.first[c] + count_a[c] + count_b[c];
    count_b[c] = grid_.first[c] + count_a[c];  // where the second half's ids of cell c start
    count_a[c] = grid_.first[c];
  }
  grid_.items.resize(static_cast<size_t>(grid_.first[n_cells]));
  const auto fill = [&](size_t begin, size_t end, std::vector<Index>& next) {
    for (size_t t = begin; t < end; ++t) {
      for_each_cell(triangles_[t], [&](int c) { grid_.items[next[c]++] = static_cast<Index>(t); });
    }
  };
  detail::chew::run_both([&] { fill(0, mid, count_a); },
                         [&] { fill(mid, triangles_.size(), count_b); }, parallel);
}

bool TinIndex::owns(Index t, Vec2 q) const {
  const auto& T = triangles_[t];
  for (int i = 0; i < 3; ++i) {
    const Vec2& a = vertices_[T[(i + 1) % 3]];
    const Vec2& b = vertices_[T[(i + 2) % 3]];
    const double o = orient2d(a, b, q);
    if (o > 0) continue;
    if (!(o == 0)) return false;  // outside, or NaN
    if (neighbors_[t][i] != kNoNeighbor && !is_top_left(a, b)) return false;
  }
  return true;
}

Index TinIndex::locate(Vec2 q) const {
  ensure_grid();
  // The negated comparisons also reject NaN.
  if (triangles_.empty() || !(q.x >= lo_.x && q.x <= hi_.x && q.y >= lo_.y && q.y <= hi_.y)) {
    return kNoNeighbor;
  }
  const int c = cell_y(q.y) * grid_.nx + cell_x(q.x);
  for (Index k = grid_.first[c]; k < grid_.first[c + 1]; ++k) {
    if (owns(grid_.items[k], q)) return grid_.items[k];
  }
  return kNoNeighbor;
}

std::vector<size_t> TinIndex::cache_friendly_order(std::span<const Vec2> queries) const {
  // Counting sort by grid cell: consecutive queries then touch the same
  // cell lists and triangles, instead of a cache miss per query.
  ensure_grid();
  std::vector<size_t> order(queries.size());
  if (triangles_.empty()) {
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    return order;
  }
  const size_t n_cells = grid_.first.size() - 1;
  if (queries.size() * 16 < n_cells) {
    // Few queries on a big TIN (an HTTP request of 1000 points on a 1e6
    // vertex surface): a counting sort's pass over every cell would cost
    // more than the queries themselves, and the queries hardly share cells,
    // so keep their order; locate_many() overlaps their cache misses.
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    return order;
  }
  std::vector<std::uint32_t> cell(queries.size());
  for (size_t i = 0; i < queries.size(); ++i) {
    const Vec2 q = queries[i];
    const bool finite = std::isfinite(q.x) && std::isfinite(q.y);
    cell[i] = finite ? static_cast<std::uint32_t>(cell_y(q.y) * grid_.nx + cell_x(q.x)) : 0;
  }
  std::vector<size_t> first(n_cells + 1, 0);
  for (size_t i = 0; i < queries.size(); ++i) ++first[cell[i] + 1];
  for (size_t c = 0; c < n_cells; ++c) first[c + 1] += first[c];
  for (size_t i = 0; i < queries.size(); ++i) order[first[cell[i]]++] = i;
  return order;
}

void TinIndex::locate_many(std::span<const Vec2> queries, std::span<const size_t> order,
                           std::span<double> z_out, std::span<const double> z,
                           std::span<Index> t_out) const {
  // A lone query waits for ~6 dependent cache misses in a row (cell offset,
  // cell list, triangle, its vertices, their z), ~1 us on a 1e6-vertex TIN
  // when the queries are scattered (an HTTP request of random points). So
  // queries go through in groups, stage by stage: each stage prefetches what
  // the next one reads for every query of the group, and the misses of a
  // group overlap instead of queueing (memory-level parallelism). The exact
  // test is locate() itself; the stages only warm the cache, so the result
  // cannot differ from a plain loop.
  ensure_grid();
  constexpr size_t kGroup = 16;
  const bool want_z = !z_out.empty();
  for (size_t g0 = 0; g0 < order.size(); g0 += kGroup) {
    const size_t g = std::min(kGroup, order.size() - g0);
    int cell[kGroup];
    for (size_t j = 0; j < g; ++j) {
      const Vec2 q = queries[order[g0 + j]];
      const bool inside = q.x >= lo_.x && q.x <= hi_.x && q.y >= lo_.y && q.y <= hi_.y;
      cell[j] = inside ? cell_y(q.y) * grid_.nx + cell_x(q.x) : -1;
      if (cell[j] >= 0) __builtin_prefetch(&grid_.first[cell[j]]);
    }
    for (size_t j = 0; j < g; ++j) {
      if (cell[j] >= 0) __builtin_prefetch(&grid_.items[grid_.first[cell[j]]]);
    }
    for (size_t j = 0; j < g; ++j) {
      if (cell[j] < 0) continue;
      const Index k0 = grid_.first[cell[j]], k1 = grid_.first[cell[j] + 1];
      for (Index k = k0; k < k1 && k < k0 + 4; ++k) {
        __builtin_prefetch(&triangles_[grid_.items[k]]);
        __builtin_prefetch(&neighbors_[grid_.items[k]]);
      }
    }
    for (size_t j = 0; j < g; ++j) {
      if (cell[j] < 0 || grid_.first[cell[j]] == grid_.first[cell[j] + 1]) continue;
      for (Index v : triangles_[grid_.items[grid_.first[cell[j]]]]) {
        __builtin_prefetch(&vertices_[v]);
        if (want_z) __builtin_prefetch(&z[v]);
      }
    }
    for (size_t j = 0; j < g; ++j) {
      const size_t i = order[g0 + j];
      const Index t = locate(queries[i]);
      if (!t_out.empty()) t_out[i] = t;
      if (want_z && t != kNoNeighbor) z_out[i] = plane_value(t, z, queries[i]);
    }
  }
}

std::vector<Index> TinIndex::locate(std::span<const Vec2> queries) const {
  std::vector<Index> out(queries.size());
  locate_many(queries, cache_friendly_order(queries), {}, {}, out);
  return out;
}

}  // namespace blcore
