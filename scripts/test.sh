#!/usr/bin/env bash
# The whole test suite: a warnings-as-errors build with every test (unit,
# end-to-end accuracy on simulated scenes, benchmark smoke runs), then the
# unit and replay tests again under AddressSanitizer + UndefinedBehaviorSanitizer,
# the tests of threaded code under ThreadSanitizer, and a bounded run of every
# libFuzzer target (clang 14, tests/fuzz).
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

scripts/install-deps.sh

echo "== build (RelWithDebInfo, -Werror)"
cmake -S . -B build/ci -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRAVD_WERROR=ON >/dev/null
cmake --build build/ci -j"$jobs"
echo "== tests"
ctest --test-dir build/ci --output-on-failure -j"$jobs"

echo "== build (ASan + UBSan)"
cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=Debug -DTRAVD_SANITIZE=address,undefined -DTRAVD_WERROR=ON \
  -DTRAVD_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j"$jobs"
echo "== tests under ASan + UBSan"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --test-dir build/asan --output-on-failure -j"$jobs" -L "unit|replay"

echo "== build (ThreadSanitizer: the tests of code that runs threads)"
cmake -S . -B build/tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRAVD_SANITIZE=thread -DTRAVD_WERROR=ON \
  -DTRAVD_BUILD_BENCH=OFF >/dev/null
cmake --build build/tsan -j"$jobs" --target test_kinect_source test_acquire test_shm test_udp test_status test_pipeline \
  test_core test_rt test_pose test_daemon_pipeline
echo "== tests under ThreadSanitizer"
TSAN_OPTIONS=halt_on_error=1 ctest --test-dir build/tsan --output-on-failure -j"$jobs" -L "unit|kinect"

echo "== build (libFuzzer targets: clang 14, ASan + UBSan)"
# Only the fuzz targets, each from the few travd sources it needs
# (tests/fuzz/CMakeLists.txt); about 2.5 of the stage's 3.5 minutes on 2 cores.
CC=clang-14 CXX=clang++-14 cmake -S . -B build/fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRAVD_FUZZ=ON \
  -DTRAVD_SANITIZE=address,undefined -DTRAVD_WERROR=ON -DTRAVD_BUILD_TESTS=OFF -DTRAVD_BUILD_BENCH=OFF \
  -DTRAVD_FUZZ_SECONDS="${TRAVD_FUZZ_SECONDS:-10}" >/dev/null
cmake --build build/fuzz -j"$jobs" --target travd_fuzz_targets
echo "== fuzz (every checked-in input replayed, then ${TRAVD_FUZZ_SECONDS:-10} s per target)"
ctest --test-dir build/fuzz --output-on-failure -j"$jobs" -L fuzz
