// Fixed-width signed integers of N 64-bit limbs, for exact predicates on
// coordinates that are integer multiples of one power of two (every set of
// doubles is, over a span of bits; see incircle_fixed_point in
// predicates.cpp). Two's complement, least significant limb first; every
// operation is exact as long as its result fits in N limbs, which the
// caller guarantees by bounding its inputs. No allocation; a 4 x 4-limb
// product() is 16 64-bit multiplications.
#pragma once

#include <cstdint>

namespace blcore::detail {

__extension__ typedef __int128 Int128;
__extension__ typedef unsigned __int128 UInt128;

template <int N>
struct WideInt {
  std::uint64_t limb[N];

  static WideInt from(Int128 v) {
    WideInt r;
    r.limb[0] = static_cast<std::uint64_t>(v);
    if constexpr (N > 1) r.limb[1] = static_cast<std::uint64_t>(static_cast<UInt128>(v) >> 64);
    const std::uint64_t fill = v < 0 ? ~std::uint64_t{0} : 0;
    for (int i = 2; i < N; ++i) r.limb[i] = fill;
    return r;
  }

  bool negative() const { return (limb[N - 1] >> 63) != 0; }

  /// -1, 0 or +1.
  int sign() const {
    if (negative()) return -1;
    for (int i = 0; i < N; ++i) {
      if (limb[i] != 0) return 1;
    }
    return 0;
  }

  WideInt operator-() const {
    WideInt r;
    std::uint64_t carry = 1;
    for (int i = 0; i < N; ++i) {
      const std::uint64_t v = ~limb[i] + carry;
      carry = carry && v == 0;
      r.limb[i] = v;
    }
    return r;
  }

  friend WideInt operator+(const WideInt& a, const WideInt& b) {
    WideInt r;
    std::uint64_t carry = 0;
    for (int i = 0; i < N; ++i) {
      const UInt128 s = static_cast<UInt128>(a.limb[i]) + b.limb[i] + carry;
      r.limb[i] = static_cast<std::uint64_t>(s);
      carry = static_cast<std::uint64_t>(s >> 64);
    }
    return r;
  }

  friend WideInt operator-(const WideInt& a, const WideInt& b) { return a + (-b); }
};

/// The exact product, in NA + NB limbs.
template <int NA, int NB>
WideInt<NA + NB> product(const WideInt<NA>& a, const WideInt<NB>& b) {
  // Magnitudes times magnitudes (schoolbook), then the sign.
  const bool neg_a = a.negative(), neg_b = b.negative();
  const WideInt<NA> ma = neg_a ? -a : a;
  const WideInt<NB> mb = neg_b ? -b : b;
  WideInt<NA + NB> r{};
  for (int i = 0; i < NA; ++i) {
    std::uint64_t carry = 0;
    for (int j = 0; j < NB; ++j) {
      const UInt128 t = static_cast<UInt128>(ma.limb[i]) * mb.limb[j] + r.limb[i + j] + carry;
      r.limb[i + j] = static_cast<std::uint64_t>(t);
      carry = static_cast<std::uint64_t>(t >> 64);
    }
    r.limb[i + NB] = carry;
  }
  return neg_a != neg_b ? -r : r;
}

}  // namespace blcore::detail
