// The id spaces of one divide-and-conquer build: edge ids and infinite
// vertex ids, each a fixed range of one array shared by all builders.
//
// Why: the top levels of the recursion are built by sub-builders on other
// cores. With a store each, every half-edge of a sub-builder would be
// copied into its parent's store when the halves are merged, and faulted in
// twice, on the critical path. Here each builder hands out ids from its own
// ranges of the shared arrays, so the stores never move and a parent takes
// over a child's edges by taking over its ranges.
//
// The arrays are reserved, not filled: the pages of an anonymous mapping
// are faulted in (as zeros) when first written, so the slack of every range
// costs address space only (a cost on every call, since a mapping is
// fresh each time, where the heap would hand back warm pages; in a fresh
// process it is the smaller one). A builder that
// runs out of ids throws IdsExhausted, and the build is started again with
// larger ranges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace blcore::detail::chew {

/// `bytes` of zeros, faulted in page by page when first touched (an
/// anonymous mapping on POSIX, calloc elsewhere); nullptr for 0 bytes.
/// THROWS std::bad_alloc.
void* lazy_zeroed_bytes(size_t bytes);
void free_lazy_zeroed_bytes(void* p, size_t bytes) noexcept;

/// A builder ran out of the ids of its ranges (see IdPool::take).
struct IdsExhausted : std::runtime_error {
  IdsExhausted() : std::runtime_error("chew: a builder ran out of ids") {}
};

/// `count` zero-filled values of a trivial type T (see lazy_zeroed_bytes).
template <class T>
class LazyArray {
 public:
  explicit LazyArray(size_t count);
  ~LazyArray();
  LazyArray(const LazyArray&) = delete;
  LazyArray& operator=(const LazyArray&) = delete;
  T* data() const { return data_; }

 private:
  T* data_ = nullptr;
  size_t count_ = 0;
};

/// Ids one builder hands out: freed ones first (last freed, first out),
/// then fresh ones from its ranges in order. Single-threaded: each builder
/// owns its pool, and ranges are disjoint between pools.
class IdPool {
 public:
  struct Range {
    int first, next, last;  // [first, next) handed out, [next, last) fresh
  };

  void add_range(int first, int last) { ranges_.push_back({first, first, last}); }

  /// A free id. THROWS IdsExhausted when the free list and all ranges are used up.
  int take() {
    if (!free_.empty()) {
      const int id = free_.back();
      free_.pop_back();
      return id;
    }
    if (ranges_.empty()) throw IdsExhausted();
    while (ranges_[current_].next == ranges_[current_].last) {
      if (++current_ == ranges_.size()) {
        current_ = ranges_.size() - 1;
        throw IdsExhausted();
      }
    }
    return ranges_[current_].next++;
  }

  void release(int id) { free_.push_back(id); }

  /// Takes over `other`'s free ids (after this pool's own) and its ranges
  /// (after this pool's own, to be drawn from when they are used up).
  void absorb(IdPool&& other) {
    free_.insert(free_.end(), other.free_.begin(), other.free_.end());
    ranges_.insert(ranges_.end(), other.ranges_.begin(), other.ranges_.end());
    other.free_.clear();
    other.ranges_.clear();
  }

  /// Every range, with the part handed out so far.
  const std::vector<Range>& ranges() const { return ranges_; }

 private:
  std::vector<Range> ranges_;
  size_t current_ = 0;
  std::vector<int> free_;
};

template <class T>
LazyArray<T>::LazyArray(size_t count) : count_(count) {
  data_ = static_cast<T*>(lazy_zeroed_bytes(count * sizeof(T)));
}

template <class T>
LazyArray<T>::~LazyArray() {
  free_lazy_zeroed_bytes(data_, count_ * sizeof(T));
}

}  // namespace blcore::detail::chew
