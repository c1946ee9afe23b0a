// The steps of one merge (merge.hpp) but those of the regions beside the
// sentinels (open_regions.cpp): the rung list, the merged sides, the plan
// of the regions, step 1 and step 2 (Chew 1989, sections 3 and 5).
#include "chew/merge.hpp"

#include <initializer_list>
#include <iterator>
#include <stdexcept>

#include "chew/threads.hpp"
#include "chew/zip.hpp"

namespace blcore::detail::chew {

namespace {

// Below this many rungs the top merge strips both sides on one thread
// (~60 ns an infinite vertex, up to 4 a rung; a thread costs ~0.1 ms).
constexpr size_t kParallelStripRungs = 1024;

// A rung that only one strip tracks, with an end in it, crossing the other
// one entirely.
enum class Alone { kNo, kLeft, kRight };

Alone alone(const Rung& r) {
  if (r.li >= 0 && r.ri < 0 && r.left_real && !r.right_real) return Alone::kLeft;
  if (r.ri >= 0 && r.li < 0 && r.right_real && !r.left_real) return Alone::kRight;
  return Alone::kNo;
}

const int* own_records(const Rung& r, Alone a) { return a == Alone::kLeft ? r.rec_l : r.rec_r; }

// Not in the paper: a rung is carried over whole when it and both its
// neighbours are one strip's alone and the two regions beside it hold
// infinite vertices of that strip only. Both regions would be moved
// (plan_regions: the other strip has no vertex between such rungs, or it
// would track them), and moving them only copies the rung's crossing, with
// its two infinite vertices, to the merged strip's far side. The copy is
// all that is done; the region from the rung below the run to the one
// above is moved as one. Where each strip's nested segment ends cross the
// strip next to it, this takes the share of rung records those ends cost
// from O(n log n) to O(n).
Alone carried_over(const Rung& before, const Rung& r, const Rung& after) {
  const Alone a = alone(r);
  if (a == Alone::kNo || alone(before) != a || alone(after) != a) return Alone::kNo;
  if (own_records(before, a)[kAbove] < 0 || own_records(r, a)[kBelow] < 0 ||
      own_records(r, a)[kAbove] < 0 || own_records(after, a)[kBelow] < 0) {
    return Alone::kNo;
  }
  return a;
}

// Step 1, first half, for one infinite vertex of the shared boundary: it
// keeps only its G-edge piece, so finding the piece is one step. Stripping
// one never touches another's piece: only edges that are not G-edges go.
inline void strip(Edges& edges, std::vector<int>& removed, Rung& r, int s, int (Rung::*rec)[2],
                  int (Rung::*piece)[2]) {
  const int v = (r.*rec)[s];
  if (v < 0) return;
  edges.remove_all_but_g(v, removed);
  (r.*piece)[s] = edges.g_edge_at(v);
}

}  // namespace

StripMerge::StripMerge(StripBuilder& builder, Strip& L, Strip& R)
    : b_(builder),
      graph_(builder.graph_),
      edges_(builder.edges_),
      sites_(builder.sites_),
      s_(*builder.merge_scratch_),
      L_(L),
      R_(R),
      mid_(R.lo) {}

// The next rung bottom to top, from L.right[i] and R.left[j] (advanced
// past it); false when both are used up.
bool StripMerge::next_rung(Rung& r, size_t& i, size_t& j) const {
  if (i == L_.right.size() && j == R_.left.size()) return false;
  r = Rung{};
  if (j == R_.left.size() || (i < L_.right.size() && L_.right[i].edge != R_.left[j].edge &&
                              graph_.below(L_.right[i].edge, R_.left[j].edge))) {
    r.edge = L_.right[i].edge;
    r.li = static_cast<int>(i++);
  } else if (i == L_.right.size() || L_.right[i].edge != R_.left[j].edge) {
    r.edge = R_.left[j].edge;
    r.ri = static_cast<int>(j++);
  } else {
    r.edge = L_.right[i].edge;
    r.li = static_cast<int>(i++);
    r.ri = static_cast<int>(j++);
  }
  const GEdge& e = graph_.edge(r.edge);
  r.left_real = e.lo >= L_.lo;
  r.right_real = e.hi < R_.hi;
  for (int s : {kAbove, kBelow}) {
    if (r.li >= 0) r.rec_l[s] = record(L_.right[static_cast<size_t>(r.li)], s);
    if (r.ri >= 0) r.rec_r[s] = record(R_.left[static_cast<size_t>(r.ri)], s);
  }
  return true;
}

void StripMerge::list_rungs() {
  std::vector<Rung>& rungs = s_.rungs;
  rungs.clear();
  // At most one a crossing of the two sides; reserved once, so that the
  // top merge's many rungs are not copied through every doubling of the
  // scratch (with the page faults of each).
  rungs.reserve(L_.right.size() + R_.left.size());
  size_t i = 0, j = 0;
  carried_ = 0;
  Rung seen[3];  // the rung before, this one and the next one, in turn
  int at = 1;    // this one's slot (the slots rotate: a Rung is 92 bytes)
  bool have_before = false, have = next_rung(seen[1], i, j),
       have_after = have && next_rung(seen[2], i, j);
  while (have) {
    const Rung& before = seen[(at + 2) % 3];
    const Rung& r = seen[at];
    const Rung& after = seen[(at + 1) % 3];
    const Alone a = have_before && have_after ? carried_over(before, r, after) : Alone::kNo;
    if (a != Alone::kNo) {
      Rung& holder = rungs.back();  // the run's first rung: `before` or the one before the run
      if (holder.run_count++ == 0) holder.run_first = a == Alone::kLeft ? r.li : r.ri;
      ++carried_;
    } else {
      rungs.push_back(r);
    }
    at = (at + 1) % 3;  // the one before is this one; the slot it held is the next one's
    have_before = true;
    have = have_after;
    if (have) have_after = next_rung(seen[(at + 1) % 3], i, j);
  }
}

// One side of the merged strip: the old outer side plus the rungs that
// cross it and that the old strip did not track (they crossed an empty
// region), merged by height (all of them cross the old outer side); each
// rung that crosses learns its index there (r.*index).
std::vector<Crossing> StripMerge::merged_side(std::vector<Crossing>& old, bool left,
                                              int Rung::* index) {
  std::vector<Rung>& rungs = s_.rungs;
  const auto crosses = [&](const Rung& r) { return !(left ? r.left_real : r.right_real); };
  // The runs carried to this side: R.left's (to M.left) or L.right's.
  const std::vector<Crossing>& source = left ? R_.left : L_.right;
  const auto carries = [&](const Rung& r) { return r.run_count > 0 && (r.ri >= 0) == left; };
  // Most often every crossing rung is tracked already: then the old side
  // is the merged one, and `out` is only started at the first rung new to
  // it (with the old entries below, so the indices given so far hold).
  std::vector<Crossing> out;
  bool adds = false;
  size_t i = 0;
  const auto start_adding = [&] {  // out becomes old's entries below i
    if (adds) return;
    adds = true;
    out.reserve(old.size() + rungs.size() + carried_);
    out.assign(old.begin(), old.begin() + static_cast<std::ptrdiff_t>(i));
  };
  for (Rung& r : rungs) {
    if (!crosses(r)) continue;
    for (; i < old.size() && graph_.below(old[i].edge, r.edge); ++i) {
      if (adds) out.push_back(old[i]);
    }
    const bool tracked = i < old.size() && old[i].edge == r.edge;
    if (!tracked) start_adding();
    if (adds) out.push_back(tracked ? old[i] : Crossing{r.edge});
    r.*index = static_cast<int>(adds ? out.size() - 1 : i);
    if (tracked) ++i;
    if (carries(r)) {
      start_adding();
      const auto first = source.begin() + r.run_first;
      out.insert(out.end(), first, first + r.run_count);
      // The old side has nothing between the run's rungs (see carried_over).
      if (i < old.size() && graph_.below(old[i].edge, out.back().edge)) {
        throw std::logic_error("chew: a carried run is not consecutive on the merged side");
      }
    }
  }
  if (!adds) return std::move(old);
  out.insert(out.end(), old.begin() + static_cast<std::ptrdiff_t>(i), old.end());
  return out;
}

void StripMerge::merge_sides() {
  M_.lo = L_.lo;
  M_.hi = R_.hi;
  M_.left = merged_side(L_.left, true, &Rung::mi_left);
  M_.right = merged_side(R_.right, false, &Rung::mi_right);
}

// A region only one strip has vertices in is already triangulated there:
// its infinite vertices on the shared boundary sit at the same corners as
// those the merged strip needs on its outer side (an infinite vertex is
// nothing but its corner, section 4), and the other strip adds no vertex
// and no G-edge between the two rungs, so the merge loop would rebuild the
// same triangles. Those two infinite vertices move to the merged strip's
// outer side with their edges, and the region is left as it is.
void StripMerge::move_region(Rung& a, Rung& b, int (Rung::*rec)[2], std::vector<Crossing>& outer,
                             int Rung::* outer_index) {
  int& up = outer[static_cast<size_t>(a.*outer_index)].above;
  int& down = outer[static_cast<size_t>(b.*outer_index)].below;
  if (up != -1 || down != -1) throw std::logic_error("chew: moved region's outer side is taken");
  up = (a.*rec)[kAbove];
  down = (b.*rec)[kBelow];
  // Off the shared boundary: step 1, which goes by the rungs' records,
  // must neither strip nor release them.
  (a.*rec)[kAbove] = -1;
  (b.*rec)[kBelow] = -1;
  a.kept[kAbove] = true;
  b.kept[kBelow] = true;
}

// Section 3: a region between rungs k and k+1 needs the merge loop if
// either strip has a vertex there; a strip has one iff one of the rungs has
// an end in it or the strip's triangulation reaches the rung from that
// region. One pass: a region's need reads records that the moves of the
// regions before it do not touch (a move clears the above side of its lower
// rung and the below side of its upper one).
void StripMerge::plan_regions() {
  std::vector<Rung>& rungs = s_.rungs;
  const size_t K = rungs.size();
  std::vector<char>& need_l = s_.need_l;
  std::vector<char>& need_r = s_.need_r;
  need_l.assign(K, 0);
  need_r.assign(K, 0);
  s_.to_zip.clear();
  s_.to_zip.reserve(K);
  for (size_t k = 0; k + 1 < K; ++k) {
    Rung& a = rungs[k];
    Rung& b = rungs[k + 1];
    // (An open region's kOpen record moves like an infinite vertex.)
    need_l[k] = a.left_real || b.left_real || a.rec_l[kAbove] != -1 || b.rec_l[kBelow] != -1;
    need_r[k] = a.right_real || b.right_real || a.rec_r[kAbove] != -1 || b.rec_r[kBelow] != -1;
    if (need_l[k] && !need_r[k] && a.rec_l[kAbove] != -1 && b.rec_l[kBelow] != -1) {
      move_region(a, b, &Rung::rec_l, M_.right, &Rung::mi_right);
    } else if (need_r[k] && !need_l[k] && a.rec_r[kAbove] != -1 && b.rec_r[kBelow] != -1) {
      move_region(a, b, &Rung::rec_r, M_.left, &Rung::mi_left);
    } else if (need_l[k] || need_r[k]) {
      s_.to_zip.push_back(k);
    }
  }
}

// One strip's side of step 1, rung by rung. The infinite vertices are
// scattered in memory: each one's out entry is fetched kFar rungs ahead
// and its first half-edge kNear ahead.
void StripMerge::strip_side(StripBuilder& b, int (Rung::*rec)[2], int (Rung::*piece)[2]) {
  constexpr size_t kFar = 16, kNear = 8;
  std::vector<Rung>& rungs = s_.rungs;
  for (size_t k = 0; k < rungs.size(); ++k) {
    for (int s : {kAbove, kBelow}) {
      if (k + kFar < rungs.size() && (rungs[k + kFar].*rec)[s] >= 0) {
        b.edges_.prefetch_out((rungs[k + kFar].*rec)[s]);
      }
      if (k + kNear < rungs.size() && (rungs[k + kNear].*rec)[s] >= 0) {
        b.edges_.prefetch_ring((rungs[k + kNear].*rec)[s]);
      }
    }
    for (int s : {kAbove, kBelow})
      strip(b.edges_, b.merge_scratch_->removed, rungs[k], s, rec, piece);
  }
}

// Step 1, first half: "eliminate the infinite vertices along the boundary
// between the two strips" (those not moved: every one is a record of
// exactly one rung) and "any edges that use these vertices as endpoints",
// but their G-edge pieces, which the second half joins.
void StripMerge::strip_shared_side(StripBuilder* aside) {
  if (aside == nullptr) {
    // Rung by rung, both sides. One side after the other, as the top merge
    // does below, is slower in the other merges, likely by the order of the
    // freed ids, which the merge loop reuses last-freed first.
    std::vector<int>& removed = s_.removed;
    for (Rung& r : s_.rungs) {
      for (int s : {kAbove, kBelow}) {
        strip(edges_, removed, r, s, &Rung::rec_l, &Rung::piece_l);
        strip(edges_, removed, r, s, &Rung::rec_r, &Rung::piece_r);
      }
    }
    return;
  }
  // Until the pieces are joined, L's and R's triangulations share no edge
  // and no vertex: L's side is stripped here and R's by `aside` (its own
  // free ids, so the two share nothing mutable), on another core when there
  // is one and enough to strip.
  run_both([&] { strip_side(*aside, &Rung::rec_r, &Rung::piece_r); },
           [&] { strip_side(b_, &Rung::rec_l, &Rung::piece_l); },
           s_.rungs.size() >= kParallelStripRungs);
}

// The infinite vertex of a merged side's crossing `index` seen from side s,
// made if the crossing has none yet (step 1: "add a new infinite vertex for
// each G-edge that starts in one strip and goes through the other strip").
int StripMerge::end_at(std::vector<Crossing>& side, int index, int sx, int s) {
  int& v = record(side[static_cast<size_t>(index)], s);
  if (v == kOpen) throw std::logic_error("chew: an open region's side reached the joins");
  if (v < 0) v = b_.new_infinite(sx, s == kAbove ? -1 : +1);
  return v;
}

// Step 1, second half, for one rung: on each side a region beside it needs
// (needed_above, needed_below), the rung's two pieces become one edge from
// its left end (a vertex of L, or an infinite vertex on M's left side) to
// its right end; a piece no region needs goes.
void StripMerge::join_rung(Rung& r, bool needed_above, bool needed_below) {
  const bool needed[2] = {needed_above, needed_below};
  const bool single = r.left_real && r.right_real;  // one edge, both sides
  for (int s : {kAbove, kBelow}) {
    if (r.kept[s]) continue;  // its region was moved whole
    if (!needed[s] || (single && s == kBelow && needed[kAbove])) {
      if (r.piece_l[s] >= 0) edges_.remove(r.piece_l[s]);
      if (r.piece_r[s] >= 0) edges_.remove(r.piece_r[s]);
      continue;
    }
    const int a = r.end_l[s] = r.left_real ? graph_.edge(r.edge).lo
                                           : end_at(M_.left, r.mi_left, -1, s);
    const int b = r.end_r[s] = r.right_real ? graph_.edge(r.edge).hi
                                            : end_at(M_.right, r.mi_right, +1, s);
    const int hl = r.piece_l[s], hr = r.piece_r[s];
    if (hl >= 0) {  // hl runs from L's infinite vertex to a: re-anchor it at b
      edges_.detach(hl);
      edges_.set_org(hl, b);
      if (hr >= 0) {
        edges_.insert_after(Edges::sym(hr), hl);
        edges_.remove(hr);
      }
      r.side[s] = Edges::sym(hl);
    } else if (hr >= 0) {
      edges_.detach(hr);
      edges_.set_org(hr, a);
      r.side[s] = hr;
    } else {
      r.side[s] = edges_.make(a, b, EdgeKind::kG);
    }
  }
  if (single) {
    const int s = r.side[kAbove] >= 0 ? kAbove : kBelow;
    r.side[1 - s] = r.side[s];
    r.end_l[1 - s] = r.end_l[s];
    r.end_r[1 - s] = r.end_r[s];
  }
}

// Step 1, second half: the pieces of each rung joined (join_rung), and the
// shared side's infinite vertices released once every rung is joined, so
// that no new infinite vertex of this merge reuses one.
void StripMerge::join_pieces() {
  std::vector<Rung>& rungs = s_.rungs;
  const std::vector<char>& need_l = s_.need_l;
  const std::vector<char>& need_r = s_.need_r;
  const size_t K = rungs.size();
  std::vector<int>& released = s_.released;
  released.clear();
  released.reserve(4 * K);  // up to four infinite vertices a rung
  for (size_t k = 0; k < K; ++k) {
    if (open_top_region_ && k + 1 == K) break;  // an open sentinel: nothing to join
    if (open_bottom_region_ && k == 0) continue;
    Rung& r = rungs[k];
    const bool needed_above = k + 1 < K && (need_l[k] || need_r[k]);
    const bool needed_below = k > 0 && (need_l[k - 1] || need_r[k - 1]);
    const bool has_pieces = r.rec_l[kAbove] >= 0 || r.rec_l[kBelow] >= 0 || r.rec_r[kAbove] >= 0 ||
                            r.rec_r[kBelow] >= 0;
    // Nothing to join, remove or release (most rungs of moved regions).
    if (!has_pieces && !(needed_above && !r.kept[kAbove]) && !(needed_below && !r.kept[kBelow]))
      continue;
    join_rung(r, needed_above, needed_below);
    for (int v : {r.rec_l[kAbove], r.rec_l[kBelow], r.rec_r[kAbove], r.rec_r[kBelow]}) {
      if (v >= 0) released.push_back(v);
    }
  }
  for (int v : released) {
    if (edges_.out_of(v) >= 0) throw std::logic_error("chew: boundary vertex kept an edge");
    b_.sites_.release(v);
  }
}

// Step 2, region by region, bottom to top: the merge loop from the rung
// below (the open bottom region: from the lower tangent) up to the rung
// above. Where one strip has no vertex in the region, its side of the
// region is the strip side between the two rungs' infinite vertices.
void StripMerge::zip_regions() {
  std::vector<Rung>& rungs = s_.rungs;
  for (const size_t k : s_.to_zip) {
    Rung& a = rungs[k];
    Rung& b = rungs[k + 1];
    if (s_.need_l[k] == 0) {
      const int c = edges_.make(a.end_l[kAbove], b.end_l[kBelow], EdgeKind::kBoundary);
      edges_.insert_after(a.side[kAbove], c);
      edges_.insert_after(b.side[kBelow], Edges::sym(c));
    }
    if (s_.need_r[k] == 0) {
      const int c = edges_.make(a.end_r[kAbove], b.end_r[kBelow], EdgeKind::kBoundary);
      edges_.insert_after(Edges::sym(a.side[kAbove]), c);
      edges_.insert_after(Edges::sym(b.side[kBelow]), Edges::sym(c));
    }
    const int base = open_bottom_region_ && k == 0
                         ? edges_.connect(Edges::sym(tangent_.second), tangent_.first,
                                          EdgeKind::kDelaunay)
                         : Edges::sym(a.side[kAbove]);
    zip(edges_, sites_, base, b.end_l[kBelow], b.end_r[kBelow], mid_);
  }
}

}  // namespace blcore::detail::chew
