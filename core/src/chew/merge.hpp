// One merge of two adjacent strips (Chew 1989, sections 3-5), as the steps
// StripBuilder::merge runs in turn:
//
//   list_rungs           section 3 (Fig. 4): the G-edges crossing the shared
//                        boundary ("rungs"), bottom to top
//   merge_sides          section 3: the merged strip's outer sides
//   plan_regions         which regions between rungs need step 2; a region
//                        only one strip has vertices in moves whole (not in
//                        the paper, strips.hpp)
//   settle_open_regions  the regions beside the top and bottom sentinels:
//                        left open, or their open parts closed (kOpen)
//   strip_shared_side    step 1, first half: the infinite vertices on the
//                        shared boundary lose every edge but their G-edge
//   join_pieces          step 1, second half: the pieces of each rung
//                        joined across; those vertices released
//   zip_regions          step 2: the merge loop (zip.hpp) in each region
//                        that needs it
//
// Internal to the engine; the steps are public for core/tests/test_chew_merge.cpp.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include "chew/strips.hpp"

namespace blcore::detail::chew {

constexpr int kAbove = 0;  // the side of a G-edge seen from above it (y = -inf)
constexpr int kBelow = 1;

/// The infinite vertex of crossing c seen from `side` (kAbove, kBelow).
inline int& record(Crossing& c, int side) { return side == kAbove ? c.above : c.below; }

/// A G-edge crossing the shared boundary of a merge (a "rung"), with what
/// the merge learns of it on either side.
struct Rung {
  int edge;
  int li = -1, ri = -1;           // index in L.right / R.left, or -1
  bool left_real = false, right_real = false;  // has an end in L / in R
  int piece_l[2] = {-1, -1};      // from L's infinite vertex to the left end
  int piece_r[2] = {-1, -1};      // from R's infinite vertex to the right end
  int end_l[2] = {-1, -1}, end_r[2] = {-1, -1};
  int side[2] = {-1, -1};         // the joined edge, left end -> right end
  int rec_l[2] = {-1, -1};        // L's infinite vertex on each side, or -1
  int rec_r[2] = {-1, -1};        // R's infinite vertex on each side, or -1
  bool kept[2] = {false, false};  // this side's infinite vertex moved to M
  int mi_left = -1, mi_right = -1;  // index in M.left / M.right, if it crosses there
  // A run of rungs carried over whole (see list_rungs): L.right or R.left
  // entries run_first.. (run_count of them), just above this rung.
  int run_first = -1, run_count = 0;
};

/// Buffers the merges of one builder reuse (a merge does not nest in itself).
struct MergeScratch {
  std::vector<Rung> rungs;
  std::vector<char> need_l, need_r;  // per region k (between rungs k and k + 1)
  std::vector<size_t> to_zip;        // regions for step 2, bottom to top
  std::vector<int> released;         // step 1's infinite vertices, to release
  std::vector<int> removed;          // Edges::remove_all_but_g
  std::vector<int> hull;             // close_part
};

/// The merge of strips L and R (R right of L, both built by `builder`):
/// each step reads what the ones before it left. The result is merged().
class StripMerge {
 public:
  StripMerge(StripBuilder& builder, Strip& L, Strip& R);

  /// Section 3: L.right and R.left merged by height into the rungs, one
  /// rung for a G-edge both track. Not in the paper: a run of rungs that
  /// one strip tracks alone is carried over whole (see the .cpp).
  void list_rungs();
  /// Section 3: M's sides are L's left and R's right side, plus the rungs
  /// that cross them and that the old strip did not track.
  void merge_sides();
  /// Which regions step 2 zips, and the moves of those one strip holds alone.
  void plan_regions();
  /// kOpen: the region under the top sentinel and the one over the bottom.
  void settle_open_regions();
  /// Step 1, first half. `aside`: a builder that strips R's side on another
  /// core (its ids, its scratch); the caller absorbs it afterwards.
  void strip_shared_side(StripBuilder* aside);
  /// Step 1, second half.
  void join_pieces();
  /// Step 2.
  void zip_regions();

  Strip& merged() { return M_; }
  const std::vector<Rung>& rungs() const { return s_.rungs; }
  size_t carried() const { return carried_; }
  bool needs_left(size_t region) const { return s_.need_l[region] != 0; }
  bool needs_right(size_t region) const { return s_.need_r[region] != 0; }
  const std::vector<size_t>& regions_to_zip() const { return s_.to_zip; }
  bool open_top_region() const { return open_top_region_; }
  bool open_bottom_region() const { return open_bottom_region_; }

 private:
  bool next_rung(Rung& r, size_t& i, size_t& j) const;
  std::vector<Crossing> merged_side(std::vector<Crossing>& old, bool left, int Rung::* index);
  void move_region(Rung& a, Rung& b, int (Rung::*rec)[2], std::vector<Crossing>& outer,
                   int Rung::* outer_index);
  void close_open_parts(bool bottom, Rung& sentinel, Rung& inner);
  void close_part(bool left_part, bool bottom, int near_outer, int near_shared, int& outer,
                  int& shared);
  std::pair<int, int> lower_tangent(int l_corner, int r_corner) const;
  void strip_side(StripBuilder& b, int (Rung::*rec)[2], int (Rung::*piece)[2]);
  int end_at(std::vector<Crossing>& side, int index, int sx, int s);
  void join_rung(Rung& r, bool needed_above, bool needed_below);

  StripBuilder& b_;
  const Graph& graph_;
  Edges& edges_;
  const Sites& sites_;
  MergeScratch& s_;
  Strip& L_;
  Strip& R_;
  Strip M_{};
  int mid_;              // R's first rank: vertices below it are L's
  size_t carried_ = 0;   // rungs carried over in runs (not in rungs())
  bool open_top_region_ = false, open_bottom_region_ = false;
  std::pair<int, int> tangent_{-1, -1};  // the open bottom region's lower tangent
};

}  // namespace blcore::detail::chew
