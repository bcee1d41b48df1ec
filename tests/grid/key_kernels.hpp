// The SIMD builds of the grid's cell-key kernel (grid/cell_keys.hpp) that
// this CPU can run, for the tests that hold each against the scalar reference.
//
// Contract: a kernel the CPU lacks is left out with a Catch2 WARN saying so;
// call from inside a test case.
#pragma once

#include <catch2/catch.hpp>

#include <vector>

#include "core/cpu_features.hpp"
#include "grid/cell_keys.hpp"

namespace travd::test {

struct KeyKernel {
  const char* name;
  decltype(&grid_detail::cell_keys_scalar) run;
};

inline std::vector<KeyKernel> simd_key_kernels() {
  std::vector<KeyKernel> kernels;
  if (!cpu_has_avx2_fma()) {
    WARN("CPU without AVX2/FMA: no SIMD key kernel is run");
    return kernels;
  }
  kernels.push_back({"AVX2", grid_detail::cell_keys_avx2});
  if (cpu_has_avx512vl()) {
    kernels.push_back({"AVX-512VL", grid_detail::cell_keys_avx512vl});
  } else {
    WARN("CPU without AVX-512 F/VL/DQ/BW: the AVX-512VL key kernel is not run");
  }
  return kernels;
}

}  // namespace travd::test
