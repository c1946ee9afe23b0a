// Strips and their merge: the divide-and-conquer of Chew 1989, sections 2-5.
//
// A strip holds the vertices of a range of x ranks and the CDT of its
// vertex-containing regions, in the Edges store of its builder (one for the
// whole recursion, but for the sub-builders of build_split, which share its
// arrays). G-edges
// that leave a strip end at infinite vertices on its sides (section 4); each
// side keeps, bottom to top, the G-edges crossing it that the strip tracks:
// those with an endpoint inside (half-edges) and the cross edges bounding a
// vertex-containing region (section 3). Invariant: every edge of the CDT of
// the whole graph between two vertices of a strip is an edge of the strip's
// triangulation (Lemma 1), and each region's triangulation is a CDT of its
// vertices and infinite vertices.
//
// Where the paper is silent. Lemma 1 covers finite edges only: an edge from
// an infinite vertex of the merged strip to a vertex of one half need not be
// in that half's CDT (there the vertex may have hung on an infinite vertex of
// the shared boundary, which step 1 removes). The merge loop therefore also
// closes such ears of the open face (an edge from the base's end along the
// open face when a vertex there beats the candidate, and clip_pocket when no
// candidate is left). Each ear closed is one triangle of the result; the
// walk clip_pocket makes to find the infinite vertex that closes a pocket is
// not bounded that way (it is rare). The
// section 5 deletion test is only made when triangle ADC exists ("if it
// exists"), since step 1 leaves open faces.
//
// Not in the paper: a region (between two consecutive G-edges crossing the
// shared boundary) that only one strip has vertices in is not taken apart
// and zipped again. Its two infinite vertices on the shared boundary move
// to the merged strip's outer side, with their edges: an infinite vertex is
// only its corner, so the region's CDT is the same one. Without this, every
// G-edge leaving a strip of k of its endpoints (nested breaklines, the ends
// of long breaklines) cost a zip at every level.
//
// Also not in the paper: two consecutive vertices without G-edges of their
// own in one region are not built as two leaves and merged; the state step
// 1 of that merge would leave is made directly, and zipped (pair()). And
// regions beside the top and bottom sentinels are left open toward them
// where they can be (kOpen, below).
#pragma once

#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "chew/edges.hpp"
#include "chew/graph.hpp"

namespace blcore::detail::chew {

struct MergeScratch;

/// A G-edge crossing a strip side and its infinite vertices there: `above`
/// is the vertex seen from the region above the edge (y = -inf), `below` the
/// one seen from below (y = +inf); -1 until a region on that side needs it,
/// or kOpen (the top sentinel's `below`, the bottom one's `above`) for an
/// open region beside it.
struct Crossing {
  int edge;
  int above = -1;
  int below = -1;
};

/// Not in the paper: a region under the top sentinel that holds no G-edge
/// end (nor any G-edge but the one it lies on) is left open upward, without
/// the two infinite vertices of the top sentinel: its triangulation ends at
/// the upper convex hull of its vertices. Likewise over the bottom sentinel
/// where the region has a G-edge above it (so that a region is open on one
/// side at most): the merge loop then starts from the lower tangent of the
/// two parts (Guibas and Stolfi's). The sentinels' infinite vertices' fans
/// are what the merge loop would rebuild at every level (the fan of one
/// strip's hull, each time), and they are no part of the result. The merge
/// keeps a region open while both strips' parts are open; when one is
/// closed, the open part is closed first (close_part).
constexpr int kOpen = -2;

struct Strip {
  int lo, hi;  // ranks lo..hi-1
  std::vector<Crossing> left, right;  // bottom to top
};

class StripBuilder {
 public:
  /// below_of / above_of: Graph::sweep's output (borrowed: they must outlive
  /// the builder). Each builder of the recursion gets `slack` times the
  /// edge and infinite vertex ids it is estimated to need, in ranges of
  /// shared arrays (chew/arena.hpp); if that is too few, build_all throws
  /// IdsExhausted, and a builder with more slack must start over.
  StripBuilder(const Graph& graph, std::span<const int> below_of, std::span<const int> above_of,
               double slack);
  ~StripBuilder();

  /// The CDT of the graph: the strip of all vertices. The top levels of the
  /// recursion are split between sub-builders that run on other cores when
  /// there are spare ones; the split does not depend on the core count, so
  /// neither does the result.
  Strip build_all();

  /// The edges; their ids are those of edges().id_ranges().
  const Edges& edges() const { return edges_; }
  Edges& edges() { return edges_; }  // for the export, which may overwrite onext
  const Sites& sites() const { return sites_; }

  /// The strip of ranks lo..hi-1, built leaf by leaf on this thread
  /// (section 2), and the strip of one vertex (section 3). Public for the
  /// merge's tests (core/tests/test_chew_merge.cpp); build_all() is the
  /// engine's entry.
  Strip build(int lo, int hi);
  Strip leaf(int v);

 private:
  friend class StripMerge;  // the steps of merge() (merge.hpp)
  struct Arena;  // the shared arrays and every builder's id ranges (chew/strips.cpp)
  StripBuilder(const StripBuilder& parent, int lo);  // the sub-builder of ranks lo..
  StripBuilder(const Graph& graph, std::span<const int> below_of, std::span<const int> above_of,
               std::shared_ptr<Arena> arena, int lo);
  Strip build_split(int lo, int hi, int depth);
  // Takes over the edges and infinite vertices of `other` (ids unchanged).
  void absorb(StripBuilder&& other);
  bool pairs_up(int v) const;
  Strip pair(int v);
  // `aside`: a sub-builder that may take a share of the merge's work on
  // another core (the top merge's; see build_split).
  Strip merge(Strip&& L, Strip&& R, StripBuilder* aside = nullptr);

  int new_infinite(int sx, int sy) {
    const int v = sites_.add_infinite({static_cast<std::int8_t>(sx), static_cast<std::int8_t>(sy)});
    edges_.note_new_vertex(v);
    return v;
  }

  const Graph& graph_;
  std::shared_ptr<Arena> arena_;
  Sites sites_;  // the finite points of graph_, and this builder's infinite vertices
  Edges edges_;
  std::span<const int> below_of_, above_of_;
  struct Scratch;  // buffers reused by leaf() (chew/strips.cpp)
  std::unique_ptr<Scratch> scratch_;
  std::unique_ptr<MergeScratch> merge_scratch_;  // and by merge() (merge.hpp)
};

}  // namespace blcore::detail::chew
