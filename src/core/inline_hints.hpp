// Inlining hints for the hot loops, spelled once (GCC and clang; both are the
// compilers this project builds with).
//
// Why they exist: GCC 12 at -O2 does not always inline what a hot loop is
// built from. Measured here: a 3x3 sum returned through the stack cost the
// normals kernel 10 % of the frame; in the drop-edge pass, once its rare
// jump-pair lambda grew, GCC moved the per-pixel check out of the loop
// (+1 ms a frame). So a helper meant to dissolve into its loop says so, and a
// rare path that must not bloat the loop says that.
//
// Contract: macros only, no includes, usable from translation units built for
// any instruction set (normals_kernel.hpp says why that matters).
#pragma once

// A function meant to be inlined into every caller.
#define TRAVD_INLINE [[gnu::always_inline]] inline
// A lambda meant to be inlined: [&](...) TRAVD_LAMBDA_INLINE { ... }
#define TRAVD_LAMBDA_INLINE __attribute__((always_inline))
// A lambda kept out of line, for a rare path inside a hot loop.
#define TRAVD_LAMBDA_NOINLINE __attribute__((noinline))
