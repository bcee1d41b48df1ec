// Internal to the normals stage's AVX2 kernel (normals_avx2.cpp, also built
// as normals_avx512vl.cpp): the branch-free eigen step, 8 covariances at a
// time in float. The smallest eigenvector of C is the dominant one of adj(C)
// (eigenvalues l2 l3 > l1 l3 >= l1 l2), so squaring adj(C) twice and applying
// the result to its largest column is power iteration of order 8; the error
// shrinks as (l1 / l2)^8.
//
// Contract: as normals_avx2_simd.hpp (include only from that kernel's
// translation unit; internal linkage, nothing from Eigen or std).
#pragma once

#include <immintrin.h>

#include "core/inline_hints.hpp"

namespace travd::normals_detail {
namespace {

struct Sym3 {
  __m256 xx, xy, xz, yy, yz, zz;
};

TRAVD_INLINE Sym3 square(const Sym3& a) {
  Sym3 b;
  b.xx = _mm256_fmadd_ps(a.xx, a.xx, _mm256_fmadd_ps(a.xy, a.xy, _mm256_mul_ps(a.xz, a.xz)));
  b.xy = _mm256_fmadd_ps(a.xx, a.xy, _mm256_fmadd_ps(a.xy, a.yy, _mm256_mul_ps(a.xz, a.yz)));
  b.xz = _mm256_fmadd_ps(a.xx, a.xz, _mm256_fmadd_ps(a.xy, a.yz, _mm256_mul_ps(a.xz, a.zz)));
  b.yy = _mm256_fmadd_ps(a.xy, a.xy, _mm256_fmadd_ps(a.yy, a.yy, _mm256_mul_ps(a.yz, a.yz)));
  b.yz = _mm256_fmadd_ps(a.xy, a.xz, _mm256_fmadd_ps(a.yy, a.yz, _mm256_mul_ps(a.yz, a.zz)));
  b.zz = _mm256_fmadd_ps(a.xz, a.xz, _mm256_fmadd_ps(a.yz, a.yz, _mm256_mul_ps(a.zz, a.zz)));
  return b;
}

// Unit eigenvector of the smallest eigenvalue of 8 covariances. C needs no
// scaling: its entries are below 2^53 ~ 9e15, so adj(C) stays below 1e32, and
// for a window that passed the spread test adj(C) is not small (its trace is
// m2 >= 1e-3 tr^2 with tr >= 1 quantum^2).
TRAVD_INLINE void smallest_eigenvector(const Sym3& c, __m256& nx, __m256& ny, __m256& nz) {
  Sym3 a;
  a.xx = _mm256_fmsub_ps(c.yy, c.zz, _mm256_mul_ps(c.yz, c.yz));
  a.xy = _mm256_fmsub_ps(c.xz, c.yz, _mm256_mul_ps(c.xy, c.zz));
  a.xz = _mm256_fmsub_ps(c.xy, c.yz, _mm256_mul_ps(c.xz, c.yy));
  a.yy = _mm256_fmsub_ps(c.xx, c.zz, _mm256_mul_ps(c.xz, c.xz));
  a.yz = _mm256_fmsub_ps(c.xy, c.xz, _mm256_mul_ps(c.xx, c.yz));
  a.zz = _mm256_fmsub_ps(c.xx, c.yy, _mm256_mul_ps(c.xy, c.xy));
  // Scale adj(C) to trace ~1 (any scale will do, so the 12-bit reciprocal is
  // enough) so that adj^8 neither overflows nor underflows.
  const __m256 inv_trace = _mm256_rcp_ps(_mm256_add_ps(_mm256_add_ps(a.xx, a.yy), a.zz));
  a.xx = _mm256_mul_ps(a.xx, inv_trace);
  a.xy = _mm256_mul_ps(a.xy, inv_trace);
  a.xz = _mm256_mul_ps(a.xz, inv_trace);
  a.yy = _mm256_mul_ps(a.yy, inv_trace);
  a.yz = _mm256_mul_ps(a.yz, inv_trace);
  a.zz = _mm256_mul_ps(a.zz, inv_trace);
  const Sym3 b = square(square(a));  // adj^4 / tr^4

  // The column with the largest diagonal has the largest share of the
  // dominant eigenvector; one more product gives adj^8 applied to a basis vector.
  const __m256 pick_y = _mm256_cmp_ps(b.yy, b.xx, _CMP_GT_OQ);
  const __m256 diag_xy = _mm256_max_ps(b.xx, b.yy);
  const __m256 pick_z = _mm256_cmp_ps(b.zz, diag_xy, _CMP_GT_OQ);
  __m256 vx = _mm256_blendv_ps(b.xx, b.xy, pick_y);
  __m256 vy = _mm256_blendv_ps(b.xy, b.yy, pick_y);
  __m256 vz = _mm256_blendv_ps(b.xz, b.yz, pick_y);
  vx = _mm256_blendv_ps(vx, b.xz, pick_z);
  vy = _mm256_blendv_ps(vy, b.yz, pick_z);
  vz = _mm256_blendv_ps(vz, b.zz, pick_z);
  const __m256 wx = _mm256_fmadd_ps(b.xx, vx, _mm256_fmadd_ps(b.xy, vy, _mm256_mul_ps(b.xz, vz)));
  const __m256 wy = _mm256_fmadd_ps(b.xy, vx, _mm256_fmadd_ps(b.yy, vy, _mm256_mul_ps(b.yz, vz)));
  const __m256 wz = _mm256_fmadd_ps(b.xz, vx, _mm256_fmadd_ps(b.yz, vy, _mm256_mul_ps(b.zz, vz)));
  const __m256 len2 = _mm256_fmadd_ps(wx, wx, _mm256_fmadd_ps(wy, wy, _mm256_mul_ps(wz, wz)));
  // rsqrt plus one Newton step: |n| = 1 to ~1e-7, far cheaper than sqrt + div.
  const __m256 r = _mm256_rsqrt_ps(len2);
  const __m256 inv_len = _mm256_mul_ps(_mm256_mul_ps(_mm256_set1_ps(0.5f), r),
                                       _mm256_fnmadd_ps(_mm256_mul_ps(len2, r), r, _mm256_set1_ps(3.0f)));
  nx = _mm256_mul_ps(wx, inv_len);
  ny = _mm256_mul_ps(wy, inv_len);
  nz = _mm256_mul_ps(wz, inv_len);
}

}  // namespace
}  // namespace travd::normals_detail
