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

// LSD radix sort by the low `bits` bits of key(item), 11 bits a pass. It is
// stable, so equal keys stay in index order (duplicates: lowest first).
// The counts of every pass come from one read of the keys, and a pass in
// which every key has the same digit moves nothing, so it is skipped
// (coordinates in a survey share their sign, exponent and leading bits).
template <class T, class Key>
void radix_sort(std::vector<T>& items, int bits, Key key) {
  constexpr int kDigit = 11;
  constexpr size_t kBuckets = size_t{1} << kDigit;
  const int passes = (bits + kDigit - 1) / kDigit;
  const auto digit = [&](const T& item, int p) {
    return (key(item) >> (p * kDigit)) & (kBuckets - 1);
  };
  std::vector<size_t> count(static_cast<size_t>(passes) * kBuckets, 0);
  for (const T& item : items) {
    for (int p = 0; p < passes; ++p) ++count[static_cast<size_t>(p) * kBuckets + digit(item, p)];
  }
  std::vector<T> buffer;
  for (int p = 0; p < passes; ++p) {
    size_t* c = count.data() + static_cast<size_t>(p) * kBuckets;
    if (std::find(c, c + kBuckets, items.size()) != c + kBuckets) continue;  // one digit for all
    size_t start = 0;
    for (size_t d = 0; d < kBuckets; ++d) start += std::exchange(c[d], start);
    buffer.resize(items.size());
    for (const T& item : items) buffer[c[digit(item, p)]++] = item;
    items.swap(buffer);
  }
}

// Keys with their index beside them, or in the word below them (bits
// 0..31: the index, so equal keys stay in index order either way).
const auto pair_key = [](const KeyedIndex& kv) { return kv.first; };
const auto high_word = [](std::uint64_t w) { return w >> 32; };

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
  const auto key = [&](const Vec2& p) {
    const double qx = std::clamp((p.x * 0.5 - xmin * 0.5) * scale, 0.0, cells);
    const double qy = std::clamp((p.y * 0.5 - ymin * 0.5) * scale, 0.0, cells);
    return hilbert_key(static_cast<std::uint64_t>(qx), static_cast<std::uint64_t>(qy), bits);
  };
  // Key and index in one word when both fit (up to 2^21 points, and 2^25
  // at 2 * 19 key bits: every size the location walk and the renumbering
  // of a 1e7-point surface's ~2e7 triangles meet): half the bytes to move
  // of (key, index) pairs. The index below the key keeps equal keys in
  // index order.
  const int index_bits = std::max(1, static_cast<int>(std::bit_width(points.size() - 1)));
  if (2 * bits + index_bits <= 64) {
    const std::uint64_t index_mask = (std::uint64_t{1} << index_bits) - 1;
    std::vector<std::uint64_t> words(points.size());
    for (size_t i = 0; i < points.size(); ++i) words[i] = (key(points[i]) << index_bits) | i;
    radix_sort(words, 2 * bits, [index_bits](std::uint64_t w) { return w >> index_bits; });
    for (size_t i = 0; i < words.size(); ++i) order[i] = static_cast<Index>(words[i] & index_mask);
    return order;
  }
  std::vector<KeyedIndex> keyed(points.size());
  for (size_t i = 0; i < points.size(); ++i) keyed[i] = {key(points[i]), static_cast<Index>(i)};
  radix_sort(keyed, 2 * bits, pair_key);
  for (size_t i = 0; i < keyed.size(); ++i) order[i] = keyed[i].second;
  return order;
}

std::vector<Index> lexicographic_order(std::span<const Vec2> points) {
  // Sorted by a 32-bit key that is x scaled to the range of the x values and
  // rounded down (monotone: rounding is, so x < x' gives key <= key'), packed
  // above the index so that one 64-bit word sorts by key, then index; then
  // each run of equal keys by (x, y, index). Equal keys are rare but for
  // equal x (a lattice's columns) and x closer than the range / 2^32.
  // Against a radix sort of (64-bit x key, index) pairs this is half the
  // passes over half the bytes, which matters where the order is the
  // engine's serial start; it is a little slower only where most points
  // sit in runs of equal x (a lattice's columns).
  const size_t n = points.size();
  if (n == 0) return {};
  std::vector<std::uint64_t> keyed(n);
  double xmin = points[0].x, xmax = xmin;
  for (const Vec2& p : points) {
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
  }
  // Halved before subtracting, as in hilbert_order, so that no extent overflows.
  const double extent = xmax * 0.5 - xmin * 0.5;
  constexpr double kTop = 4294967295.0;  // 2^32 - 1
  const double scale = extent > 0 ? kTop / extent : 0.0;
  for (size_t k = 0; k < n; ++k) {
    const double q = std::clamp((points[k].x * 0.5 - xmin * 0.5) * scale, 0.0, kTop);
    keyed[k] = (static_cast<std::uint64_t>(q) << 32) | static_cast<std::uint32_t>(k);
  }
  radix_sort(keyed, 32, high_word);
  std::vector<Index> order(n);
  for (size_t k = 0; k < n; ++k) order[k] = static_cast<Index>(keyed[k] & 0xffffffffu);
  // A run is sorted by its (x, y, index) keys, copied out: loads in a
  // comparison would be random.
  struct Sortable {
    std::uint64_t x, y;
    Index index;
    bool operator<(const Sortable& o) const {
      return x != o.x ? x < o.x : y != o.y ? y < o.y : index < o.index;
    }
  };
  std::vector<Sortable> run;
  for (size_t lo = 0, hi; lo < n; lo = hi) {
    for (hi = lo + 1; hi < n && (keyed[hi] >> 32) == (keyed[lo] >> 32); ++hi) {}
    if (hi - lo < 2) continue;
    run.clear();
    for (size_t k = lo; k < hi; ++k) {
      const Vec2& p = points[static_cast<size_t>(order[k])];
      run.push_back({ordered_bits(p.x), ordered_bits(p.y), order[k]});
    }
    std::sort(run.begin(), run.end());
    for (size_t k = lo; k < hi; ++k) order[k] = run[k - lo].index;
  }
  return order;
}

}  // namespace blcore::detail
