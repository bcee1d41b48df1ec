// The AVX2 cell-key kernel (cell_keys_avx2.cpp) built a second time for
// AVX-512 F/VL/DQ/BW. Why: the AVX2 kernel keeps ~17 constant vectors live
// (the rotation, translation, limits, skip factors) besides its working set
// and spills with AVX2's 16 registers; built for AVX-512 it has 32, and its
// main loop takes sixteen points per step in 512-bit vectors
// (cell_keys_zmm.hpp, compiled in only here), which cut the kernel's time
// by about a third on the bench machine (grid 0.81 -> 0.72 ms on a fr1_xyz
// frame, the sparse_grid build alone). The float operations and their order
// are the reference's lane by lane, so the keys are bit for bit those of the
// scalar kernel (tests/grid checks it). Nothing of the kernel is written here.

// GCC 12 warns, falsely, of its own 512-bit intrinsics: their "undefined"
// pass-through operand (`__m512 __Y = __Y`) "may be used uninitialized". The
// state must be set before <immintrin.h> is first read.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define TRAVD_CELL_KEYS_ENTRY cell_keys_avx512vl
#include "grid/cell_keys_avx2.cpp"  // NOLINT(bugprone-suspicious-include)
