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
    for (int r = rows.first; r <= rows.last; ++r) {
      const double y = g_.y_top - (r + 0.5) * g_.dy;
      if (y < ymin || y > ymax) continue;
      double xl = std::numeric_limits<double>::infinity(), xr = -xl;
      for (int i = 0; i < 3; ++i) {
        const Vec2& a = p[i];
        const Vec2& b = p[(i + 1) % 3];
        if (a.y == y) {
          xl = std::min(xl, a.x);
          xr = std::max(xr, a.x);
        }
        if ((a.y < y && y < b.y) || (b.y < y && y < a.y)) {
          const double x = a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y);
          xl = std::min(xl, x);
          xr = std::max(xr, x);
        }
      }
      if (xl > xr) continue;
      scan_row(t, r, y, xl, xr);
    }
  }

 private:
  Vec2 centre(int c, double y) const { return {g_.x0 + (c + 0.5) * g_.dx, y}; }

  void scan_row(Index t, int r, double y, double xl, double xr) const {
    const int last_col = g_.width - 1;
    const double cl = std::ceil((xl - g_.x0) / g_.dx - 0.5) - 1.0;
    const double cr = std::floor((xr - g_.x0) / g_.dx - 0.5) + 1.0;
    if (cr < 0 || cl > last_col || g_.width == 0) return;
    int lo = static_cast<int>(std::max(cl, 0.0));
    const int hi_est = static_cast<int>(std::min(cr, static_cast<double>(last_col)));
    while (lo <= hi_est && !tin_.owns(t, centre(lo, y))) ++lo;
    if (lo > hi_est) return;  // no owned centre in this row
    while (lo > 0 && tin_.owns(t, centre(lo - 1, y))) --lo;
    int hi = hi_est;
    while (hi > lo && !tin_.owns(t, centre(hi, y))) --hi;
    while (hi < last_col && tin_.owns(t, centre(hi + 1, y))) ++hi;
    float* row = out_ + static_cast<size_t>(r - row_begin_) * static_cast<size_t>(g_.width);
    for (int c = lo; c <= hi; ++c) {
      row[c] = static_cast<float>(tin_.plane_value(t, z_, centre(c, y)));
    }
  }

  const TinIndex& tin_;
  std::span<const double> z_;
  const RasterGrid& g_;
  int row_begin_;
  float* out_;
};

}  // namespace

std::vector<float> rasterize(const TinIndex& tin, std::span<const double> z,
                             const RasterGrid& grid, int row_begin, int row_end, int threads) {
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
  // Several bands per thread so uneven terrain still balances.
  const int n_bands = std::min(rows, threads * 8);
  const int band_rows = (rows + n_bands - 1) / n_bands;

  // Bucket the triangles by band (CSR), keeping each one's candidate rows.
  const auto V = tin.vertices();
  const auto Ts = tin.triangles();
  std::vector<RowRange> tri_rows(Ts.size());
  std::vector<size_t> first(static_cast<size_t>(n_bands) + 1, 0);
  for (size_t t = 0; t < Ts.size(); ++t) {
    const auto& T = Ts[t];
    const double ymin = std::min({V[T[0]].y, V[T[1]].y, V[T[2]].y});
    const double ymax = std::max({V[T[0]].y, V[T[1]].y, V[T[2]].y});
    tri_rows[t] = candidate_rows(grid, ymin, ymax, row_begin, row_end - 1);
    if (tri_rows[t].first > tri_rows[t].last) continue;
    for (int b = (tri_rows[t].first - row_begin) / band_rows;
         b <= (tri_rows[t].last - row_begin) / band_rows; ++b) {
      ++first[static_cast<size_t>(b) + 1];
    }
  }
  for (int b = 0; b < n_bands; ++b) first[b + 1] += first[b];
  std::vector<Index> bucket(first[n_bands]);
  {
    std::vector<size_t> fill(first.begin(), first.end() - 1);
    for (size_t t = 0; t < Ts.size(); ++t) {
      if (tri_rows[t].first > tri_rows[t].last) continue;
      for (int b = (tri_rows[t].first - row_begin) / band_rows;
           b <= (tri_rows[t].last - row_begin) / band_rows; ++b) {
        bucket[fill[b]++] = static_cast<Index>(t);
      }
    }
  }

  const TriangleScanner scanner(tin, z, grid, row_begin, out.data());
  std::atomic<int> next_band{0};
  auto work = [&] {
    for (int b = next_band++; b < n_bands; b = next_band++) {
      const int r0 = row_begin + b * band_rows;
      const int r1 = std::min(row_end, r0 + band_rows) - 1;
      for (size_t k = first[b]; k < first[b + 1]; ++k) scanner.scan(bucket[k], r0, r1);
    }
  };
  const int n_threads = std::min(threads, n_bands);
  std::vector<std::thread> pool;
  for (int i = 1; i < n_threads; ++i) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
  return out;
}

}  // namespace blcore
