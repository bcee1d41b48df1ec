// The AVX2 normals kernel (normals_avx2.cpp) built a second time for AVX-512
// F/VL/DQ/BW. Why: the kernel keeps ~20 vectors live (a pixel quad's 8
// window sums, accumulators, constants) and spills with AVX2's 16 registers;
// with VL the compiler has 32 and may use EVEX forms, but the IEEE operations
// and their order are the same, so the output is bit for bit that of the AVX2
// build (tests/normals checks it). Only data movement and exact int64 ->
// double conversions take AVX-512 forms (normals_avx2_simd.hpp: store_xyz8,
// load_xyz8, int64_to_double), which give the same bits in fewer
// instructions. One source of truth: nothing of the kernel is written here.

#define TRAVD_NORMALS_KERNEL_ENTRY compute_normals_avx512vl
#include "normals/normals_avx2.cpp"  // NOLINT(bugprone-suspicious-include)
