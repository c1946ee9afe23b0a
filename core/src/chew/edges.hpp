// The edge store of the divide-and-conquer engine: Guibas and Stolfi's
// quad-edge structure (1985) reduced to its primal half, which is all the
// merge of Lee and Schachter / Chew section 5 needs. Half-edges come in
// pairs e, e^1; onext(e) is the next half-edge counter-clockwise around
// org(e), oprev(e) the previous one.
#pragma once

#include <cassert>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

#include "chew/arena.hpp"

namespace blcore::detail::chew {
using std::size_t;

/// What an edge is, which decides whether the merge may delete it.
enum class EdgeKind : std::uint8_t {
  kDelaunay,  ///< an ordinary edge: deleted when shown illegal (section 5)
  kG,         ///< (one side of) a G-edge: never deleted, always a candidate
  kBoundary,  ///< joins consecutive infinite vertices along a strip side
};

class Edges {
 public:
  // One record per half-edge, so that a splice or a ring step touches one
  // cache line instead of three.
  struct Half {
    int org, onext, oprev;
  };
  /// The arrays every builder's Edges share (chew/arena.hpp): two Half
  /// records per edge id, its kind, and per vertex id the edge out of it
  /// plus one (0: none, so that fresh zero pages mean no edge).
  struct Store {
    Store(size_t edge_ids, size_t vertex_ids)
        : half(2 * edge_ids), kind(edge_ids), out(vertex_ids) {}
    LazyArray<Half> half;
    LazyArray<EdgeKind> kind;
    LazyArray<int> out;
  };

  /// Edges of the ids in `ids`, over `store`. Builders that share a store
  /// must hold edges of disjoint sets of vertices, and disjoint id ranges.
  Edges(Store& store, IdPool ids)
      : half_(store.half.data()),
        kind_(store.kind.data()),
        out_(store.out.data()),
        ids_(std::move(ids)) {}

  static int sym(int e) { return e ^ 1; }
  int org(int e) const { return half_[static_cast<size_t>(e)].org; }
  int dest(int e) const { return half_[static_cast<size_t>(e ^ 1)].org; }
  int onext(int e) const { return half_[static_cast<size_t>(e)].onext; }
  int oprev(int e) const { return half_[static_cast<size_t>(e)].oprev; }
  /// Next edge counter-clockwise around the face left of e.
  int lnext(int e) const { return oprev(e ^ 1); }
  EdgeKind kind(int e) const { return kind_[static_cast<size_t>(e >> 1)]; }
  bool alive(int e) const { return half_[static_cast<size_t>(e)].org >= 0; }

  /// A hint that half-edge e will be read soon (a scan that would otherwise
  /// wait for each random load in turn).
  void prefetch(int e) const { hint(&half_[static_cast<size_t>(e)]); }

  /// Hints that v's entry in the out array, or (once that is loaded) the
  /// half-edge it names, will be read soon.
  void prefetch_out(int v) const { hint(&out_[static_cast<size_t>(v)]); }
  void prefetch_ring(int v) const {
    const int e = out_[static_cast<size_t>(v)] - 1;
    if (e >= 0) prefetch(e);
  }

  /// The edge ids this store has handed out, as ranges (half-edges 2 id and
  /// 2 id + 1); removed edges among them are not alive().
  const std::vector<IdPool::Range>& id_ranges() const { return ids_.ranges(); }

  /// Some half-edge leaving v, or -1.
  int out_of(int v) const {
    const int e = out_[static_cast<size_t>(v)] - 1;
    assert(e < 0 || org(e) == v);
    return e;
  }

  /// The G-edge out of v (the first around its ring): for an infinite
  /// vertex, the side of the one G-edge it is on. THROWS std::logic_error
  /// if v has no edge or no G-edge.
  int g_edge_at(int v) const {
    const int first = out_of(v);
    if (first < 0) throw std::logic_error("chew: infinite vertex without edges");
    int e = first;
    do {
      if (kind(e) == EdgeKind::kG) return e;
      e = onext(e);
    } while (e != first);
    throw std::logic_error("chew: infinite vertex without its G-edge");
  }

  /// Records that v, a vertex just made (finite in its leaf, or infinite),
  /// has no edge. Why a store where the entry is zero already: out_ is a
  /// lazy mapping, and were the first access to one of its pages note_out's
  /// load, it would map the kernel's shared zero page; the store after it
  /// would then fault again to copy that page and flush the other core's TLB
  /// (an IPI, a VM exit on a virtual machine). This store faults each page
  /// in once.
  void note_new_vertex(int v) { out_[static_cast<size_t>(v)] = 0; }

  /// A new isolated edge a->b.
  int make(int a, int b, EdgeKind k) {
    const int e = 2 * ids_.take();
    half_[static_cast<size_t>(e)] = {a, e, e};
    half_[static_cast<size_t>(e ^ 1)] = {b, e ^ 1, e ^ 1};
    kind_[static_cast<size_t>(e >> 1)] = k;
    note_out(a, e);
    note_out(b, e ^ 1);
    return e;
  }

  /// Guibas-Stolfi Splice on the primal rings: exchanges onext(a) and
  /// onext(b), which joins two rings or splits one.
  void splice(int a, int b) {
    const int na = onext(a), nb = onext(b);
    half_[static_cast<size_t>(a)].onext = nb;
    half_[static_cast<size_t>(b)].onext = na;
    half_[static_cast<size_t>(nb)].oprev = a;
    half_[static_cast<size_t>(na)].oprev = b;
  }

  /// Puts the lone half-edge h into the ring of `after`, just after it.
  void insert_after(int after, int h) { splice(after, h); }

  /// Takes half-edge h out of its origin's ring (h stays alive, alone).
  void detach(int h) {
    const int v = org(h);
    if (out_of(v) == h) out_[static_cast<size_t>(v)] = onext(h) == h ? 0 : onext(h) + 1;
    if (onext(h) != h) splice(h, oprev(h));
  }

  /// Moves the origin of h (already detached) to v.
  void set_org(int h, int v) {
    half_[static_cast<size_t>(h)].org = v;
    note_out(v, h);
  }

  void remove(int e) {
    detach(e);
    detach(e ^ 1);
    half_[static_cast<size_t>(e)].org = -1;
    half_[static_cast<size_t>(e ^ 1)].org = -1;
    ids_.release(e >> 1);
  }

  /// Removes every edge at v but those of kind kG, and leaves those in v's
  /// ring in their order (`kept`: scratch). For a vertex about to go (step 1
  /// of the merge): the other ends' rings are spliced as remove() does, but
  /// v's own ring is rebuilt once instead of spliced per edge. The ids are
  /// freed in the same order as remove() edge by edge around v would.
  void remove_all_but_g(int v, std::vector<int>& kept) {
    kept.clear();
    const int first = out_of(v);
    if (first < 0) return;
    int e = first;
    do {
      const int next = onext(e);  // v's ring is only read here
      if (kind(e) == EdgeKind::kG) {
        kept.push_back(e);
      } else {
        detach(e ^ 1);
        half_[static_cast<size_t>(e)].org = -1;
        half_[static_cast<size_t>(e ^ 1)].org = -1;
        ids_.release(e >> 1);
      }
      e = next;
    } while (e != first);
    for (size_t i = 0; i < kept.size(); ++i) {
      const int a = kept[i], b = kept[(i + 1) % kept.size()];
      half_[static_cast<size_t>(a)].onext = b;
      half_[static_cast<size_t>(b)].oprev = a;
    }
    out_[static_cast<size_t>(v)] = kept.empty() ? 0 : kept.front() + 1;
  }

  /// Takes over the edges of `other` (over the same store): its ids stay
  /// what they are, and its free ids and unused ranges become this one's.
  void absorb(Edges&& other) { ids_.absorb(std::move(other.ids_)); }

  /// Overwrites onext(h), for an export that needs an int per half-edge
  /// once the build is over. The rings are broken afterwards: nothing may
  /// step by onext or splice; org, oprev and lnext still hold.
  void overwrite_onext(int h, int value) { half_[static_cast<size_t>(h)].onext = value; }

  /// Guibas-Stolfi Connect: a new edge from dest(a) to org(b) such that
  /// the left faces of a, the new edge and b are the same face.
  int connect(int a, int b, EdgeKind k) {
    const int e = make(dest(a), org(b), k);
    splice(e, lnext(a));
    splice(e ^ 1, b);
    return e;
  }

 private:
  static void hint(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(p);
#else
    (void)p;
#endif
  }

  // out_[v] is exact: detach, remove and remove_all_but_g update it, so a
  // vertex that has an edge keeps the one it has (no load of that edge).
  void note_out(int v, int h) {
    if (out_of(v) < 0) out_[static_cast<size_t>(v)] = h + 1;
  }

  Half* half_;
  EdgeKind* kind_;
  int* out_;
  IdPool ids_;  // edge ids: half-edges 2 id and 2 id + 1
};

}  // namespace blcore::detail::chew
