// What the CPU can run, for the stages that pick a SIMD kernel at run time
// (normals, odometry): their AVX2 translation units are built with
// -mavx2 -mfma and only called when this says the CPU has both.
//
// Contract: header-only; the answer is computed once per process.
#pragma once

namespace travd {

inline bool cpu_has_avx2_fma() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
#else
  return false;
#endif
}

// AVX-512 Foundation, VL (256-bit EVEX forms, registers ymm16-31), DQ and BW;
// the OS must save the zmm state, which GCC's __builtin_cpu_supports checks.
inline bool cpu_has_avx512vl() {
#if defined(__x86_64__) || defined(__i386__)
  static const bool has = cpu_has_avx2_fma() && __builtin_cpu_supports("avx512f") &&
                          __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
                          __builtin_cpu_supports("avx512bw");
  return has;
#else
  return false;
#endif
}

}  // namespace travd
