// Scan conversion of a TIN's facets onto a north-up raster (see rasterize.hpp).
#include "blcore/rasterize.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <thread>

namespace blcore {

namespace {

struct RowRange {
  int first, last;  // inclusive; empty if first > last
};

// Rows whose centre line may cross [ymin, ymax], widened by one row on each
// side against rounding (the caller tests each row's centre exactly), then
// clipped to [lo, hi].
RowRange candidate_rows(const RasterGrid& g, double ymin, double ymax, int lo, int hi) {
  const double first = std::ceil((g.y_top - ymax) / g.dy - 0.5) - 1.0;
  const double last = std::floor((g.y_top - ymin) / g.dy - 0.5) + 1.0;
  const double f = std::max(first, static_cast<double>(lo));
  const double l = std::min(last, static_cast<double>(hi));
  if (!(f <= l)) return {1, 0};
  return {static_cast<int>(f), static_cast<int>(l)};
}

// Bound on |x - X| for the crossing x computed by crossing_x() of an edge
// (a, b) with a row y strictly between a.y and b.y, X the exact crossing:
// the quotient has relative error <= 5u + O(u^2) and |quotient| <= |b.x - a.x|,
// the final sum adds u |x|, so |x - X| <= ~8u (|a.x| + |b.x|). kCrossTol is
// 32u (4x that, and it absorbs the rounding of x +- margin); kCrossGuard
// covers underflow in the product, which crossing_fast_ok() limits to
// 2^-1075 / 2^-500.
constexpr double kCrossTol = 32.0 * 0x1p-53;
constexpr double kCrossGuard = 0x1p-500;

double crossing_x(const Vec2& a, const Vec2& b, double y) {
  return a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
}

bool crossing_fast_ok(const Vec2& a, const Vec2& b) {
  return std::abs(b.y - a.y) > 0x1p-500 && std::abs(a.x) + std::abs(b.x) < 0x1p500;
}

class TriangleScanner {
 public:
  TriangleScanner(const TinIndex& tin, std::span<const double> z, const RasterGrid& g,
                  int row_begin, float* out)
      : tin_(tin), z_(z), g_(g), row_begin_(row_begin), out_(out) {}

  // Writes every owned centre of triangle t in rows [r0, r1].
  void scan(Index t, int r0, int r1) const {
    const auto& T = tin_.triangles()[t];
    const auto V = tin_.vertices();
    const Vec2 p[3] = {V[T[0]], V[T[1]], V[T[2]]};
    const double ymin = std::min({p[0].y, p[1].y, p[2].y});
    const double ymax = std::max({p[0].y, p[1].y, p[2].y});
    const RowRange rows = candidate_rows(g_, ymin, ymax, r0, r1);
    if (rows.first > rows.last) return;
    const Facet facet(p[0], p[1], p[2], z_[T[0]], z_[T[1]], z_[T[2]]);
    for (int r = rows.first; r <= rows.last; ++r) {
      const double y = g_.y_top - (r + 0.5) * g_.dy;
      if (y < ymin || y > ymax) continue;
      double xl = std::numeric_limits<double>::infinity(), xr = -xl;
      // Span: exact ownership is needed only within `margin` of its float
      // ends, and only when the row meets no vertex (then exactly two edges
      // cross it strictly, and a centre strictly between the two exact
      // crossings is strictly inside t).
      double margin = 0;
      int crossings = 0;
      bool fast = true;
      for (int i = 0; i < 3; ++i) {
        const Vec2& a = p[i];
        const Vec2& b = p[(i + 1) % 3];
        if (a.y == y) {
          xl = std::min(xl, a.x);
          xr = std::max(xr, a.x);
          fast = false;
        }
        if ((a.y < y && y < b.y) || (b.y < y && y < a.y)) {
          const double x = crossing_x(a, b, y);
          xl = std::min(xl, x);
          xr = std::max(xr, x);
          ++crossings;
          fast = fast && crossing_fast_ok(a, b);
          margin = std::max(margin, kCrossTol * (std::abs(a.x) + std::abs(b.x)) + kCrossGuard);
        }
      }
      if (xl > xr) continue;
      fast = fast && crossings == 2 && std::isfinite(xl) && std::isfinite(xr);
      scan_row(t, facet, r, y, xl, xr, fast, margin);
    }
  }

 private:
  Vec2 centre(int c, double y) const { return {g_.x0 + (c + 0.5) * g_.dx, y}; }

  void scan_row(Index t, const Facet& facet, int r, double y, double xl, double xr, bool fast,
                double margin) const {
    const int last_col = g_.width - 1;
    const double cl = std::ceil((xl - g_.x0) / g_.dx - 0.5) - 1.0;
    const double cr = std::floor((xr - g_.x0) / g_.dx - 0.5) + 1.0;
    if (cr < 0 || cl > last_col || g_.width == 0) return;
    // Certainly in / out away from the span ends; exact test near them.
    const double in_lo = xl + margin, in_hi = xr - margin;
    const double out_lo = xl - margin, out_hi = xr + margin;
    auto owned = [&](int c) {
      const Vec2 q = centre(c, y);
      if (fast) {
        if (q.x < out_lo || q.x > out_hi) return false;
        if (q.x > in_lo && q.x < in_hi) return true;
      }
      return tin_.owns(t, q);
    };
    int lo = static_cast<int>(std::max(cl, 0.0));
    const int hi_est = static_cast<int>(std::min(cr, static_cast<double>(last_col)));
    while (lo <= hi_est && !owned(lo)) ++lo;
    if (lo > hi_est) return;  // no owned centre in this row
    while (lo > 0 && owned(lo - 1)) --lo;
    int hi = hi_est;
    while (hi > lo && !owned(hi)) --hi;
    while (hi < last_col && owned(hi + 1)) ++hi;
    float* row = out_ + static_cast<size_t>(r - row_begin_) * static_cast<size_t>(g_.width);
    for (int c = lo; c <= hi; ++c) {
      std::atomic_ref<float>(row[c]).store(static_cast<float>(facet.value(centre(c, y))),
                                           std::memory_order_relaxed);
    }
  }

  const TinIndex& tin_;
  std::span<const double> z_;
  const RasterGrid& g_;
  int row_begin_;
  float* out_;
};

}  // namespace

std::vector<float> rasterize(const TinIndex& tin, std::span<const double> z, const RasterGrid& grid,
                             int row_begin, int row_end, int threads) {
  if (!(std::isfinite(grid.dx) && grid.dx > 0 && std::isfinite(grid.dy) && grid.dy > 0 &&
        std::isfinite(grid.x0) && std::isfinite(grid.y_top))) {
    throw std::invalid_argument("raster origin must be finite and dx, dy finite and > 0");
  }
  if (grid.width < 0 || grid.height < 0) {
    throw std::invalid_argument("raster width and height must be >= 0");
  }
  if (row_begin < 0 || row_begin > row_end || row_end > grid.height) {
    throw std::invalid_argument("row window [" + std::to_string(row_begin) + ", " +
                                std::to_string(row_end) + ") is not inside [0, " +
                                std::to_string(grid.height) + "]");
  }
  if (z.size() != tin.vertices().size()) {
    throw std::invalid_argument("z has " + std::to_string(z.size()) + " values for " +
                                std::to_string(tin.vertices().size()) + " vertices");
  }
  const int rows = row_end - row_begin;
  std::vector<float> out(static_cast<size_t>(rows) * static_cast<size_t>(grid.width),
                         std::numeric_limits<float>::quiet_NaN());
  if (rows == 0 || grid.width == 0) return out;

  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Triangles are scanned in id order, in chunks handed out to the threads:
  // a CDT's ids are spatially coherent, so consecutive triangles touch nearby
  // vertices and pixels, and no per-call O(T) bucketing pass is needed. Each
  // pixel is owned by one triangle, except a centre exactly on a boundary
  // vertex (all its owners write that vertex's z); stores are relaxed
  // atomics so even that case is race-free.
  const size_t n_tri = tin.triangles().size();
  constexpr size_t kChunk = 4096;
  const size_t n_chunks = (n_tri + kChunk - 1) / kChunk;
  const TriangleScanner scanner(tin, z, grid, row_begin, out.data());
  std::atomic<size_t> next_chunk{0};
  auto work = [&] {
    for (size_t k = next_chunk++; k < n_chunks; k = next_chunk++) {
      const size_t end = std::min(n_tri, (k + 1) * kChunk);
      for (size_t t = k * kChunk; t < end; ++t) {
        scanner.scan(static_cast<Index>(t), row_begin, row_end - 1);
      }
    }
  };
  const int n_threads = static_cast<int>(std::min<size_t>(static_cast<size_t>(threads), n_chunks));
  std::vector<std::thread> pool;
  for (int i = 1; i < n_threads; ++i) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  return out;
}

}  // namespace blcore
