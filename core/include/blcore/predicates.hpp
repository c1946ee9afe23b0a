// Breakline core -- robust geometric predicates.
//
// orient2d / incircle: a static floating-point filter, inline here (the hot
// path), backed by an out-of-line exact evaluation in expansion arithmetic
// (predicates.cpp).  Method after J. R. Shewchuk 1997, "Adaptive Precision
// Floating-Point Arithmetic and Fast Robust Geometric Predicates"; the error
// bounds below are derived afresh (with an explicit underflow term, which the
// paper does not cover) and are slightly more conservative than the paper's.
//
// Floating-point model used in the derivations (IEEE-754 binary64, round to
// nearest, u = 2^-53):
//   fl(a +- b) = (a +- b)(1 + d)            |d| <= u   (exact if subnormal)
//   fl(a * b)  = (a * b)(1 + d) + h         |d| <= u, |h| <= 2^-1075, d*h = 0
// as long as nothing overflows.  Rounding is monotone and fl(z) == 0 iff
// z == 0 for sums of doubles, so the final subtraction/addition of each
// determinant never changes its sign and is left out of the error budget.
//
// FP contraction: the derivations below are stated for separately rounded
// operations.  A compiler-fused multiply-add only removes a rounding from one
// of the counted chains (e.g. fma(acx, bcy, -right)), which can only shrink
// the error, so the filters stay valid if the including translation unit is
// compiled with contraction; -ffp-contract=off is nevertheless recommended
// for all of Breakline.  (predicates.cpp itself REQUIRES -ffp-contract=off.)
#pragma once

namespace blcore {

struct Vec2 {
  double x;
  double y;
};

struct SegmentIntersection {
  Vec2 point;     // each coordinate correctly rounded (nearest double)
  double t_on_p;  // p0 + t (p1 - p0), in [0, 1], approximate
  double t_on_q;  // q0 + t (q1 - q0), in [0, 1], approximate
};

namespace detail {

// Exact fallbacks (predicates.cpp).  Only the sign of the result is meaningful.
double orient2d_exact(const Vec2& a, const Vec2& b, const Vec2& c);
double incircle_exact(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);
// Sign (-1, 0, +1) of the dot product (q - p) . (b - a), exactly: whether q
// lies ahead of p in the direction a -> b.
int dot_sign(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b);
// The exact incircle sign (-1, 0, +1 in `sign`) by fixed-point integers, when
// the eight coordinates span at most 124 bits (from the lowest set bit of
// any to the highest of any); returns false, and leaves `sign`, otherwise.
bool incircle_fixed_point(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d, double& sign);

inline constexpr double kU = 0x1p-53;  // unit roundoff

// ---- orient2d filter bound -------------------------------------------------
// Computed:  acx = fl(ax-cx), bcy, acy, bcx likewise;  l = fl(acx*bcy),
//            r = fl(acy*bcx);  det = fl(l - r);  perm = fl(|l| + |r|).
// Exact:     L = (ax-cx)(by-cy),  R = (ay-cy)(bx-cx),  D = L - R.
//  1. l = L(1+t) + h_l with |t| <= g3 := (1+u)^3 - 1 (two differences, one
//     product), |h_l| <= 2^-1075; same for r.
//  2. |(l - r) - D| <= g3(|L| + |R|) + 2^-1074.
//  3. |L| <= (|l| + 2^-1075)/(1 - g3), and |l| + |r| <= perm/(1 - u).
//  4. sign(det) = sign(l - r) and |l - r| >= |det|/(1 + u).  So if
//       |det| > (1+u) g3 / ((1-g3)(1-u)) * perm + 2^-1073.9
//     then sign(det) == sign(D).  Expanding, (1+u) g3/((1-g3)(1-u))
//     = 3u + 18u^2 + O(u^3).
//  5. errbound = fl(fl(kA * perm) + kG) loses at most two factors (1-u) and
//     one 2^-1075 absolute; kA = 3u + 32u^2 >= (3u + 18u^2 + O(u^3))/(1-u)^2
//     and kG = 2^-1060 >> 2^-1073 cover that.
//  6. Overflow: every intermediate of det is bounded by (1+u)-factors times
//     an intermediate of perm, so any overflow makes perm (hence errbound)
//     +inf or NaN, and the test |det| > errbound is then false -> exact path.
//     A NaN det fails the test as well.
// Result: the filter never returns a wrong sign for any finite input.
inline constexpr double kOrientErrA = 3.0 * kU + 32.0 * kU * kU;
inline constexpr double kUnderflowGuard = 0x1p-1060;

// ---- incircle filter bound -------------------------------------------------
// Computed (x = fl(bdx*cdy), y = fl(cdx*bdy), A = fl(fl(adx^2)+fl(ady^2)),
//  P = fl(x - y), term = fl(A * P), likewise for the other two rows;
//  det = fl(fl(t1 + t2) + t3)).
//  1. Expanding det exactly gives 24 monomials m_k = (+-) dx^2 * dx' * dy''.
//     Each computed monomial carries a factor (1+t_k), |t_k| <= g10 :=
//     (1+u)^10 - 1: 4 roundings in the lift (2 differences squared count as
//     2, the square, the sum), 4 in P (2 differences, product, subtraction),
//     1 in the product A*P, 1 in t1+t2 (the final +t3 is sign-neutral).
//     Hence |fl(t1+t2)+t3 - D| <= g10 * S + U, S = sum_i A_i(|X_i| + |Y_i|)
//     over exact values, U = underflow part (point 3).
//  2. perm below is computed from the same intermediates with 13 further
//     roundings at most, so S <= perm / (1-u)^13.  With the sign-neutral final
//     rounding, |det| > (1+u) g10/(1-u)^13 * perm + U suffices; the
//     coefficient is 10u + 185u^2 + O(u^3); two more roundings to form the
//     bound give kB = 10u + 256u^2 (>= 10u + 205u^2 + O(u^3)).
//  3. Underflow: h-terms arise in the 5 products per row.  An h in x or y is
//     multiplied by A, an h in a square by P, an h in A*P by 1, so
//     U <= 2^-1073 * sum_i (A_i + |x_i| + |y_i| + 1) (generously).  perm adds
//     tau = 2^-1018 to both factors of each row:
//       (|x|+|y|+tau)(A+tau) >= |x||A|+|y||A| + tau(A + |x| + |y|)
//     and kB * tau ~ 2^-1067.7 > 2^-1073; the "+1" and the absolute rounding
//     of tiny perm terms are covered by kG = 2^-1060.  (tau also keeps the
//     factors nonzero, so inf * 0 = NaN cannot make perm finite by accident.)
//  4. Overflow: as for orient2d, any overflow reaches perm -> exact path.
inline constexpr double kIncircleErrA = 10.0 * kU + 256.0 * kU * kU;
inline constexpr double kIncircleTau = 0x1p-1018;

}  // namespace detail

// Sign of det[[b-a],[c-a]]: > 0 iff a, b, c are counter-clockwise, < 0 iff
// clockwise, 0 iff collinear.  The sign is exact for all finite inputs within
// the domain documented in predicates.cpp (in practice: any coordinates that
// are 0 or at least 2^-484 times the largest magnitude).
// Only the sign is specified; the magnitude approximates the determinant when
// the filter succeeds and is arbitrary otherwise.
inline double orient2d(const Vec2& a, const Vec2& b, const Vec2& c) {
  const double acx = a.x - c.x;
  const double bcx = b.x - c.x;
  const double acy = a.y - c.y;
  const double bcy = b.y - c.y;
  const double left = acx * bcy;
  const double right = acy * bcx;
  const double det = left - right;
  const double perm = __builtin_fabs(left) + __builtin_fabs(right);
  const double errbound = detail::kOrientErrA * perm + detail::kUnderflowGuard;
  if (__builtin_fabs(det) > errbound) return det;  // false for NaN -> exact path
  return detail::orient2d_exact(a, b, c);
}

// > 0 iff d lies strictly inside the circle through a, b, c when a, b, c are
// counter-clockwise (sign flips when they are clockwise), 0 iff cocircular.
// Exact within the domain documented in predicates.cpp (every nonzero
// coordinate at least 2^-215 times the largest magnitude).  Only the sign is specified.
inline double incircle(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double adx = a.x - d.x;
  const double bdx = b.x - d.x;
  const double cdx = c.x - d.x;
  const double ady = a.y - d.y;
  const double bdy = b.y - d.y;
  const double cdy = c.y - d.y;

  const double bdxcdy = bdx * cdy;
  const double cdxbdy = cdx * bdy;
  const double alift = adx * adx + ady * ady;

  const double cdxady = cdx * ady;
  const double adxcdy = adx * cdy;
  const double blift = bdx * bdx + bdy * bdy;

  const double adxbdy = adx * bdy;
  const double bdxady = bdx * ady;
  const double clift = cdx * cdx + cdy * cdy;

  const double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) +
                     clift * (adxbdy - bdxady);

  constexpr double tau = detail::kIncircleTau;
  const double perm = (__builtin_fabs(bdxcdy) + __builtin_fabs(cdxbdy) + tau) * (alift + tau) +
                      (__builtin_fabs(cdxady) + __builtin_fabs(adxcdy) + tau) * (blift + tau) +
                      (__builtin_fabs(adxbdy) + __builtin_fabs(bdxady) + tau) * (clift + tau);
  const double errbound = detail::kIncircleErrA * perm + detail::kUnderflowGuard;
  if (__builtin_fabs(det) > errbound) return det;  // false for NaN -> exact path
  return detail::incircle_exact(a, b, c, d);
}

// The crossing point of segments p0p1 and q0q1.
// REQUIRES: the segments cross properly: orient2d(q0,q1,p0) and
//   orient2d(q0,q1,p1) are nonzero with opposite signs, and likewise
//   orient2d(p0,p1,q0), orient2d(p0,p1,q1).  (Checked with assert in debug.)
// Each coordinate of .point is the double nearest to the exact intersection
// coordinate (ties to even, as IEEE 754), within the domain documented in
// predicates.cpp.  t_on_p / t_on_q are approximate (a few ulps), clamped to
// [0, 1].
SegmentIntersection segment_intersection(const Vec2& p0, const Vec2& p1, const Vec2& q0,
                                         const Vec2& q1);

}  // namespace blcore
