#include "hilbert_order.hpp"

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <utility>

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

// An unsigned key with the order of the (finite) double v: -0 and +0 are
// one coordinate, as == says; a negative number's bits are flipped, a
// positive one's sign bit is set (the IEEE 754 layout is sign-magnitude).
std::uint64_t ordered_bits(double v) {
  const auto u = std::bit_cast<std::uint64_t>(v == 0 ? 0.0 : v);
  return (u >> 63) != 0 ? ~u : u | (std::uint64_t{1} << 63);
}

using KeyedIndex = std::pair<std::uint64_t, Index>;

// LSD radix sort by the low `bits` bits of the keys, 11 bits a pass. It is
// stable, so equal keys stay in index order (duplicates: lowest first).
// The counts of every pass come from one read of the keys, and a pass in
// which every key has the same digit moves nothing, so it is skipped
// (coordinates in a survey share their sign, exponent and leading bits).
void radix_sort(std::vector<KeyedIndex>& keyed, int bits) {
  constexpr int kDigit = 11;
  constexpr size_t kBuckets = size_t{1} << kDigit;
  const int passes = (bits + kDigit - 1) / kDigit;
  std::vector<size_t> count(static_cast<size_t>(passes) * kBuckets, 0);
  for (const KeyedIndex& kv : keyed) {
    for (int p = 0; p < passes; ++p) ++count[static_cast<size_t>(p) * kBuckets + ((kv.first >> (p * kDigit)) & (kBuckets - 1))];
  }
  std::vector<KeyedIndex> buffer;
  for (int p = 0; p < passes; ++p) {
    size_t* c = count.data() + static_cast<size_t>(p) * kBuckets;
    if (std::find(c, c + kBuckets, keyed.size()) != c + kBuckets) continue;  // one digit for all
    size_t start = 0;
    for (size_t d = 0; d < kBuckets; ++d) start += std::exchange(c[d], start);
    buffer.resize(keyed.size());
    for (const KeyedIndex& kv : keyed) buffer[c[(kv.first >> (p * kDigit)) & (kBuckets - 1)]++] = kv;
    keyed.swap(buffer);
  }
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
  std::vector<KeyedIndex> keyed(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const double qx = std::clamp((points[i].x * 0.5 - xmin * 0.5) * scale, 0.0, cells);
    const double qy = std::clamp((points[i].y * 0.5 - ymin * 0.5) * scale, 0.0, cells);
    keyed[i] = {hilbert_key(static_cast<std::uint64_t>(qx), static_cast<std::uint64_t>(qy), bits),
                static_cast<Index>(i)};
  }
  radix_sort(keyed, 2 * bits);
  for (size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

std::vector<Index> lexicographic_order(std::span<const Vec2> points) {
  // A radix sort by x, then each run of equal x by (y, index). Best of 7,
  // against the comparison sort of (x, y, index) records on two cores it
  // replaces: 1.25 against 2.73 ms on the adversarial benchmark (m =
  // 16,000), where it is the engine's serial start; 31 against 60 ms on
  // uniform_1e6, 39 against 58 on lattice_1000 (a run per column). Sorting
  // the 10^6 keys by their top 16 varying bits and then each bucket by
  // comparison was slower (46, 82 ms).
  std::vector<KeyedIndex> keyed(points.size());
  for (size_t k = 0; k < points.size(); ++k) keyed[k] = {ordered_bits(points[k].x), static_cast<Index>(k)};
  radix_sort(keyed, 64);
  std::vector<KeyedIndex> run;
  for (size_t lo = 0, hi; lo < keyed.size(); lo = hi) {
    for (hi = lo + 1; hi < keyed.size() && keyed[hi].first == keyed[lo].first; ++hi) {
    }
    if (hi - lo < 2) continue;
    run.clear();
    for (size_t k = lo; k < hi; ++k) {
      run.push_back({ordered_bits(points[static_cast<size_t>(keyed[k].second)].y), keyed[k].second});
    }
    std::sort(run.begin(), run.end());  // by y's bits, then index
    for (size_t k = lo; k < hi; ++k) keyed[k].second = run[k - lo].second;
  }
  std::vector<Index> order(points.size());
  for (size_t k = 0; k < keyed.size(); ++k) order[k] = keyed[k].second;
  return order;
}

}  // namespace blcore::detail
