#include "hilbert_order.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>

#include "chew_threads.hpp"

namespace blcore::detail {

namespace {

constexpr int kMaxBits = 31;

// Distance along the Hilbert curve of the cell (x, y) of a 2^bits grid: the
// classic conversion (Hilbert 1891; Butz 1971), one quadrant per level, with
// the rotation of the sub-square tracked as a state of two bits instead of
// transforming the coordinates: `swapped` (x and y exchanged) and
// `inverted` (both reflected). Reflection and exchange commute, so these
// two bits are the whole state, and the loop has no branches.
std::uint64_t hilbert_key(std::uint64_t x, std::uint64_t y, int bits) {
  std::uint64_t d = 0, swapped = 0, inverted = 0;
  for (int level = bits - 1; level >= 0; --level) {
    const std::uint64_t bx = (x >> level) & 1, by = (y >> level) & 1;
    const std::uint64_t exchange = (bx ^ by) & swapped;
    const std::uint64_t rx = bx ^ exchange ^ inverted, ry = by ^ exchange ^ inverted;
    d = (d << 2) | ((3 * rx) ^ ry);
    const std::uint64_t rotate = ry ^ 1;  // lower quadrants rotate
    inverted ^= rotate & rx;
    swapped ^= rotate;
  }
  return d;
}

}  // namespace

std::vector<Index> hilbert_order(std::span<const Vec2> points) {
  std::vector<Index> order(points.size());
  if (points.empty()) return order;
  double xmin = points[0].x, xmax = xmin, ymin = points[0].y, ymax = ymin;
  for (const Vec2& p : points) {
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  // One scale for both axes keeps the curve's cells square; halving before
  // subtracting avoids overflow for extents near DBL_MAX.
  const double extent = std::max(xmax * 0.5 - xmin * 0.5, ymax * 0.5 - ymin * 0.5);
  // A grid a few levels finer than one point per cell is all the locality
  // the walk needs; each level costs one loop iteration per point.
  int bits = 8;
  while (bits < kMaxBits && (std::uint64_t{1} << (2 * (bits - 6))) < points.size()) ++bits;
  const double cells = static_cast<double>((std::uint64_t{1} << bits) - 1);
  const double scale = extent > 0 ? cells / extent : 0.0;
  std::vector<std::pair<std::uint64_t, Index>> keyed(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const double qx = std::clamp((points[i].x * 0.5 - xmin * 0.5) * scale, 0.0, cells);
    const double qy = std::clamp((points[i].y * 0.5 - ymin * 0.5) * scale, 0.0, cells);
    keyed[i] = {hilbert_key(static_cast<std::uint64_t>(qx), static_cast<std::uint64_t>(qy), bits),
                static_cast<Index>(i)};
  }
  // LSD radix sort, 11 bits a pass, as many passes as the key has bits. It
  // is stable, so equal keys stay in index order (duplicates: lowest first).
  std::vector<std::pair<std::uint64_t, Index>> buffer(keyed.size());
  constexpr int kDigit = 11;
  for (int shift = 0; shift < 2 * bits; shift += kDigit) {
    std::vector<size_t> count((size_t{1} << kDigit) + 1, 0);
    for (const auto& kv : keyed) ++count[((kv.first >> shift) & ((1u << kDigit) - 1)) + 1];
    for (size_t d = 1; d < count.size(); ++d) count[d] += count[d - 1];
    for (const auto& kv : keyed) buffer[count[(kv.first >> shift) & ((1u << kDigit) - 1)]++] = kv;
    keyed.swap(buffer);
  }
  for (size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

std::vector<Index> lexicographic_order(std::span<const Vec2> points) {
  // Sorted as (x, y, index) records rather than as indices compared through
  // the points: the comparisons then read contiguous memory instead of two
  // random points each (the indirect sort was 5% of the divide-and-conquer
  // engine on terrain_1e6).
  struct Keyed {
    double x, y;
    Index i;
  };
  std::vector<Keyed> keyed(points.size());
  for (size_t k = 0; k < points.size(); ++k) {
    keyed[k] = {points[k].x, points[k].y, static_cast<Index>(k)};
  }
  const auto before = [](const Keyed& p, const Keyed& q) {
    return p.x != q.x ? p.x < q.x : p.y != q.y ? p.y < q.y : p.i < q.i;
  };
  // The halves sort at once when a core is spare, then merge. This sort is
  // the serial start of the divide-and-conquer engine, when the other core
  // has nothing to do yet (on the adversarial benchmark, m = 16,000, its
  // critical path lost 10 M of 808 M instructions). The order is total, so
  // the result is the same either way.
  constexpr size_t kParallelSortPoints = size_t{1} << 14;
  const auto mid = keyed.begin() + static_cast<std::ptrdiff_t>(keyed.size() / 2);
  chew::run_both([&] { std::sort(mid, keyed.end(), before); },
                 [&] { std::sort(keyed.begin(), mid, before); },
                 keyed.size() >= kParallelSortPoints);
  std::inplace_merge(keyed.begin(), mid, keyed.end(), before);
  std::vector<Index> order(points.size());
  for (size_t k = 0; k < keyed.size(); ++k) order[k] = keyed[k].i;
  return order;
}

}  // namespace blcore::detail
