travd_stage(grid SOURCES sparse_grid.cpp sparse_grid_accumulate.cpp cell_keys.cpp cell_keys_avx2.cpp cell_keys_avx512vl.cpp DEPS travd_core)
# As for the normals: only the kernel TU is built for AVX2 and chosen at run
# time, so the library still runs on an x86-64 without it.
set_source_files_properties(cell_keys_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
# The same kernel again for AVX-512 CPUs: sixteen points per step in 512-bit
# vectors (cell_keys_zmm.hpp), 32 registers.
set_source_files_properties(cell_keys_avx512vl.cpp PROPERTIES COMPILE_OPTIONS
                            "-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw")
# Both kernels must give bit-identical keys, so the compiler may not fuse a
# multiply and an add in one and not the other.
target_compile_options(travd_grid PRIVATE -ffp-contract=off)
