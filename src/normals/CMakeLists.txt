travd_stage(normals SOURCES normals.cpp normals_scalar.cpp normals_avx2.cpp normals_avx512vl.cpp DEPS travd_core)
# Only the kernel TU is built for AVX2; the rest runs on any x86-64 and the
# kernel is chosen at run time, so the daemon still starts on an older CPU.
set_source_files_properties(normals_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
# The same kernel again for AVX-512 CPUs: 32 vector registers, no spills.
set_source_files_properties(normals_avx512vl.cpp PROPERTIES COMPILE_OPTIONS
                            "-mavx2;-mfma;-mavx512f;-mavx512vl;-mavx512dq;-mavx512bw")
# The scalar and AVX2 kernels must give bit-identical validity masks, so the
# compiler may not fuse a multiply and an add in one kernel and not the other
# (explicit _mm256_fmadd_* intrinsics are unaffected).
target_compile_options(travd_normals PRIVATE -ffp-contract=off)
