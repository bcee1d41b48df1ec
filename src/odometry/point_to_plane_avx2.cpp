// AVX2 + FMA kernel of accumulate_point_to_plane (see point_to_plane.hpp):
// the scalar reference's tests and sums, eight samples per step. The eight
// model records are loaded whole (a lane that failed a test reads record 0)
// and transposed into coordinates; every quantity of a failed lane is masked
// to zero before it is summed, so whatever it read cannot leak into the sums.
//
// Built alone with -mavx2 -mfma (src/odometry/CMakeLists.txt); called only
// when cpu_has_avx2_fma() (core/cpu_features.hpp) says the CPU has both.
#include <immintrin.h>

#include <cstddef>

#include "odometry/point_to_plane_kernel.hpp"

namespace travd::odometry_detail {
namespace {

// Lanes to double before adding: once per block, so the cost does not matter.
double horizontal_sum(__m256 v) {
  const __m256d s = _mm256_add_pd(_mm256_cvtps_pd(_mm256_castps256_ps128(v)), _mm256_cvtps_pd(_mm256_extractf128_ps(v, 1)));
  const __m128d s2 = _mm_add_pd(_mm256_castpd256_pd128(s), _mm256_extractf128_pd(s, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)));
}

// Three consecutive floats at `offset` (0: the point, kRecordNormalOffset:
// the normal) of eight model records, lane l from record at[l], as x, y, z.
// Why not gathers: six of them (48 element loads, each through the gather
// unit) cost more than 16 half-record loads and 14 in-lane shuffles; lanes l
// and l + 4 share a 128-bit half, so a 4 x 4 transpose per half does it.
struct Coordinates {
  __m256 x, y, z;
};

Coordinates load_transposed(const float* records, const int* at, int offset) {
  __m256 r[4];
  for (int lane = 0; lane < 4; ++lane) {
    const float* lo = records + static_cast<std::ptrdiff_t>(at[lane]) * kRecordFloats + offset;
    const float* hi = records + static_cast<std::ptrdiff_t>(at[lane + 4]) * kRecordFloats + offset;
    r[lane] = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_load_ps(lo)), _mm_load_ps(hi), 1);
  }
  const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
  const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
  return {_mm256_shuffle_ps(t0, t2, 0x44), _mm256_shuffle_ps(t0, t2, 0xEE), _mm256_shuffle_ps(t1, t3, 0x44)};
}

// Samples ahead whose model records are prefetched. Without it the kernel
// waits on its first load of each record (perf, 2026-12-24, when the records
// were gathered: ~45 % of its time on the first gather): the model (~2.5 MB at 640x480, stride 2) is mostly
// not in L2 when a pass reaches it. 32..128 measured alike (travd odometry on
// a simulated sequence: 1.1 ms a frame against 1.7 without).
constexpr std::size_t kPrefetchAhead = 64;

// The transform and projection of the samples, constant for a pass.
struct Projection {
  __m256 r[3][3];
  __m256 t[3];
  __m256 fx, fy, cx, cy;
};

Projection projection_of(const KernelInput& in) {
  Projection c;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) c.r[a][b] = _mm256_set1_ps(in.rotation[a][b]);
    c.t[a] = _mm256_set1_ps(in.translation[a]);
  }
  c.fx = _mm256_set1_ps(in.fx);
  c.fy = _mm256_set1_ps(in.fy);
  c.cx = _mm256_set1_ps(in.cx);
  c.cy = _mm256_set1_ps(in.cy);
  return c;
}

// Samples [s, s + 8) moved into the model's frame (q) and projected into its
// image (u, v: the pixel is (int(u), int(v))), in the scalar reference's
// order of operations.
struct Projected {
  __m256 qx, qy, qz, u, v;
};

Projected project(const Projection& c, const KernelInput& in, std::size_t s) {
  const __m256 px = _mm256_loadu_ps(in.px + s), py = _mm256_loadu_ps(in.py + s), pz = _mm256_loadu_ps(in.pz + s);
  const auto& r = c.r;
  Projected p;
  p.qx = _mm256_fmadd_ps(r[0][0], px, _mm256_fmadd_ps(r[0][1], py, _mm256_fmadd_ps(r[0][2], pz, c.t[0])));
  p.qy = _mm256_fmadd_ps(r[1][0], px, _mm256_fmadd_ps(r[1][1], py, _mm256_fmadd_ps(r[1][2], pz, c.t[1])));
  p.qz = _mm256_fmadd_ps(r[2][0], px, _mm256_fmadd_ps(r[2][1], py, _mm256_fmadd_ps(r[2][2], pz, c.t[2])));
  const __m256 inv_z = _mm256_div_ps(_mm256_set1_ps(1.0f), p.qz);
  const __m256 half = _mm256_set1_ps(0.5f);
  p.u = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(c.fx, p.qx), inv_z), c.cx), half);
  p.v = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(c.fy, p.qy), inv_z), c.cy), half);
  return p;
}

// Projects samples [s, s + 8) as the loop will and prefetches the records
// they land on: no effect on any result, only on when the lines arrive.
void prefetch_model(const Projection& c, const KernelInput& in, std::size_t s) {
  const Projected p = project(c, in, s);
  // Clamped into the image (NaN -> 0): a prefetch never faults, but an index
  // far outside would only waste the line.
  const __m256 zero = _mm256_setzero_ps();
  const __m256 uc = _mm256_min_ps(_mm256_max_ps(p.u, zero), _mm256_set1_ps(static_cast<float>(in.width - 1)));
  const __m256 vc = _mm256_min_ps(_mm256_max_ps(p.v, zero), _mm256_set1_ps(static_cast<float>(in.height - 1)));
  const __m256i index = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(vc), _mm256_set1_epi32(in.width)),
                                         _mm256_cvttps_epi32(uc));
  alignas(32) int at[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(at), index);
  for (const int i : at) {
    _mm_prefetch(reinterpret_cast<const char*>(in.records + kRecordFloats * static_cast<std::ptrdiff_t>(i)), _MM_HINT_T0);
  }
}

}  // namespace

void accumulate_avx2(const KernelInput& in, KernelSums& out) {
  const float* records = in.records;
  const Projection projection = projection_of(in);
  const auto& r = projection.r;
  const __m256 width = _mm256_set1_ps(static_cast<float>(in.width));
  const __m256 height = _mm256_set1_ps(static_cast<float>(in.height));
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 max_d2 = _mm256_set1_ps(in.max_distance_sq_m2), min_cos = _mm256_set1_ps(in.min_normal_cos);
  const __m256 scale = _mm256_set1_ps(in.robust_scale_m), inv_scale = _mm256_set1_ps(1.0f / in.robust_scale_m);
  const __m256 abs_mask = _mm256_castsi256_ps(_mm256_set1_epi32(0x7fffffff));
  const bool huber = in.huber;
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);

  double* h = out.h;
  double* g = out.g;
  for (int k = 0; k < 21; ++k) h[k] = 0.0;
  for (int k = 0; k < 6; ++k) g[k] = 0.0;
  double weight_sum = 0.0, residual_sq_sum = 0.0, range_sq_sum = 0.0, inliers = 0.0;
  constexpr std::size_t kBlock = 256;  // float partial sums, as in the scalar path
  const std::size_t count = in.count;
  for (std::size_t begin = 0; begin < count; begin += kBlock) {
    __m256 ah[21], ag[6];
    for (__m256& v : ah) v = zero;
    for (__m256& v : ag) v = zero;
    __m256 aw = zero, ar2 = zero, aq = zero, an = zero;
    const std::size_t end = count < begin + kBlock ? count : begin + kBlock;
    for (std::size_t s = begin; s < end; s += 8) {  // reserve() pads the arrays to 8
      if (s + kPrefetchAhead + 8 <= count) prefetch_model(projection, in, s + kPrefetchAhead);
      __m256 ok = _mm256_castsi256_ps(_mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(end - s)), lanes));
      const auto [qx, qy, qz, u, v] = project(projection, in, s);
      ok = _mm256_and_ps(ok, _mm256_cmp_ps(qz, zero, _CMP_GT_OQ));
      ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(u, zero, _CMP_GE_OQ), _mm256_cmp_ps(v, zero, _CMP_GE_OQ)));
      ok = _mm256_and_ps(ok, _mm256_and_ps(_mm256_cmp_ps(u, width, _CMP_LT_OQ), _mm256_cmp_ps(v, height, _CMP_LT_OQ)));
      if (_mm256_movemask_ps(ok) == 0) continue;
      const __m256i index = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_cvttps_epi32(v), _mm256_set1_epi32(in.width)),
                                             _mm256_cvttps_epi32(u));
      alignas(32) int at[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(at), _mm256_and_si256(index, _mm256_castps_si256(ok)));
      const auto [mx, my, mz] = load_transposed(records, at, 0);
      const auto [nx, ny, nz] = load_transposed(records, at, kRecordNormalOffset);
      ok = _mm256_and_ps(ok, _mm256_cmp_ps(mz, zero, _CMP_GT_OQ));
      const __m256 dx = _mm256_sub_ps(qx, mx);
      const __m256 dy = _mm256_sub_ps(qy, my);
      const __m256 dz = _mm256_sub_ps(qz, mz);
      const __m256 d2 = _mm256_fmadd_ps(dx, dx, _mm256_fmadd_ps(dy, dy, _mm256_mul_ps(dz, dz)));
      ok = _mm256_and_ps(ok, _mm256_cmp_ps(d2, max_d2, _CMP_LE_OQ));
      const __m256 cnx = _mm256_loadu_ps(in.nx + s), cny = _mm256_loadu_ps(in.ny + s),
                   cnz = _mm256_loadu_ps(in.nz + s);
      const __m256 rnx = _mm256_fmadd_ps(r[0][0], cnx, _mm256_fmadd_ps(r[0][1], cny, _mm256_mul_ps(r[0][2], cnz)));
      const __m256 rny = _mm256_fmadd_ps(r[1][0], cnx, _mm256_fmadd_ps(r[1][1], cny, _mm256_mul_ps(r[1][2], cnz)));
      const __m256 rnz = _mm256_fmadd_ps(r[2][0], cnx, _mm256_fmadd_ps(r[2][1], cny, _mm256_mul_ps(r[2][2], cnz)));
      const __m256 cosine = _mm256_fmadd_ps(rnx, nx, _mm256_fmadd_ps(rny, ny, _mm256_mul_ps(rnz, nz)));
      ok = _mm256_and_ps(ok, _mm256_cmp_ps(cosine, min_cos, _CMP_GE_OQ));

      const __m256 res = _mm256_fmadd_ps(nx, dx, _mm256_fmadd_ps(ny, dy, _mm256_mul_ps(nz, dz)));
      const __m256 a = _mm256_and_ps(res, abs_mask);
      __m256 w;
      if (huber) {
        w = _mm256_blendv_ps(_mm256_div_ps(scale, a), one, _mm256_cmp_ps(a, scale, _CMP_LE_OQ));
      } else {
        const __m256 x = _mm256_mul_ps(res, inv_scale);
        const __m256 t = _mm256_fnmadd_ps(x, x, one);
        w = _mm256_and_ps(_mm256_mul_ps(t, t), _mm256_cmp_ps(a, scale, _CMP_LT_OQ));
      }
      ok = _mm256_and_ps(ok, _mm256_cmp_ps(w, zero, _CMP_GT_OQ));
      w = _mm256_and_ps(w, ok);
      const __m256 rm = _mm256_and_ps(res, ok);
      __m256 j[6] = {_mm256_fmsub_ps(qy, nz, _mm256_mul_ps(qz, ny)), _mm256_fmsub_ps(qz, nx, _mm256_mul_ps(qx, nz)),
                     _mm256_fmsub_ps(qx, ny, _mm256_mul_ps(qy, nx)), nx, ny, nz};
      for (__m256& e : j) e = _mm256_and_ps(e, ok);
      int k = 0;
      for (int p = 0; p < 6; ++p) {
        const __m256 wj = _mm256_mul_ps(w, j[p]);
        ag[p] = _mm256_fmadd_ps(wj, rm, ag[p]);
        for (int q = p; q < 6; ++q, ++k) ah[k] = _mm256_fmadd_ps(wj, j[q], ah[k]);
      }
      aw = _mm256_add_ps(aw, w);
      ar2 = _mm256_fmadd_ps(rm, rm, ar2);
      const __m256 q2 = _mm256_fmadd_ps(qx, qx, _mm256_fmadd_ps(qy, qy, _mm256_mul_ps(qz, qz)));
      aq = _mm256_add_ps(aq, _mm256_and_ps(q2, ok));
      an = _mm256_add_ps(an, _mm256_and_ps(one, ok));
    }
    for (int k = 0; k < 21; ++k) h[k] += horizontal_sum(ah[k]);
    for (int k = 0; k < 6; ++k) g[k] += horizontal_sum(ag[k]);
    weight_sum += horizontal_sum(aw);
    residual_sq_sum += horizontal_sum(ar2);
    range_sq_sum += horizontal_sum(aq);
    inliers += horizontal_sum(an);
  }
  out.weight_sum = weight_sum;
  out.residual_sq_sum = residual_sq_sum;
  out.range_sq_sum = range_sq_sum;
  out.inliers = inliers;
}

}  // namespace travd::odometry_detail
