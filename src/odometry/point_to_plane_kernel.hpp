// The AVX2 kernel's plain-data interface (point_to_plane_avx2.cpp).
//
// Why plain data: that translation unit is built with -mavx2 -mfma, so it
// must instantiate no inline function or template that other translation
// units use too. The linker keeps one copy of each and may keep the AVX one
// for everybody: an illegal instruction on a CPU without AVX2, and Eigen,
// which assumes 32-byte alignment under AVX, reading the 16-byte-aligned
// matrices of the rest of the build (UBSan caught exactly that). So the kernel
// sees pointers, floats and arrays, and includes nothing but <immintrin.h>,
// <cstddef> and this (as normals/normals_kernel.hpp does for the normals).
#pragma once

#include <cstddef>

namespace travd::odometry_detail {

// A keyframe-model record: point x y z, a pad, normal x y z, a pad; 32 bytes,
// 32-byte aligned, so a record is one aligned load from one cache line and
// the kernel reads 8 of them with 128-bit loads and a transpose instead of 6
// gathers (KeyframeModel lays its pixels out so and static_asserts it).
inline constexpr int kRecordFloats = 8;
inline constexpr int kRecordNormalOffset = 4;

struct KernelInput {
  // The current frame's samples (point, normal), padded to a multiple of 8.
  const float* px;
  const float* py;
  const float* pz;
  const float* nx;
  const float* ny;
  const float* nz;
  std::size_t count;
  float rotation[3][3];  // keyframe_from_current, row-major
  float translation[3];
  // The keyframe model: a record per pixel (above), its pinhole grid.
  const float* records;
  float fx, fy, cx, cy;
  int width, height;
  float max_distance_sq_m2, min_normal_cos, robust_scale_m;
  bool huber;  // else Tukey
};

// Upper triangle of sum w J J^T (row by row), sum w J r, and the scalars.
struct KernelSums {
  double h[21];
  double g[6];
  double weight_sum, residual_sq_sum, range_sq_sum, inliers;
};

void accumulate_avx2(const KernelInput& in, KernelSums& out);

}  // namespace travd::odometry_detail
