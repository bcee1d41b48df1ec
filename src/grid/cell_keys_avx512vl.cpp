// The AVX2 cell-key kernel (cell_keys_avx2.cpp) built a second time for
// AVX-512 F/VL/DQ/BW. Why: the kernel keeps ~17 constant vectors live (the
// rotation, translation, limits, skip factors) besides its working set, and
// spills them with AVX2's 16 registers; with VL the compiler has 32 and may
// use EVEX forms, but the IEEE operations and their order are the same, so
// the keys are bit for bit those of the AVX2 build and of the scalar
// reference (tests/grid checks it). One source of truth: nothing of the
// kernel is written here.

// GCC 12 warns, falsely, of its own 512-bit intrinsics: their "undefined"
// pass-through operand (`__m512 __Y = __Y`) "may be used uninitialized". The
// state must be set before <immintrin.h> is first read.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define TRAVD_CELL_KEYS_ENTRY cell_keys_avx512vl
#include "grid/cell_keys_avx2.cpp"  // NOLINT(bugprone-suspicious-include)
