#!/usr/bin/env bash
# Runs one libFuzzer target of tests/fuzz (README "Fuzzing").
#   tests/fuzz/run.sh TARGET SECONDS   fuzz TARGET for SECONDS, starting from
#                                      its checked-in corpus
#   tests/fuzz/run.sh --replay TARGET  run every checked-in input once
# TARGET is the name without "fuzz_" (png, config, ...). The binaries are
# taken from $TRAVD_FUZZ_BUILD_DIR (default build/fuzz), built on demand
# when run by hand. New inputs go to BUILD/fuzz-work/TARGET/corpus, never into
# the checked-in corpus; a crash is written as BUILD/fuzz-work/TARGET/crash-*
# (copy it into tests/fuzz/corpus/TARGET/ with the fix, as a regression).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${TRAVD_FUZZ_BUILD_DIR:-$root/build/fuzz}"

replay=0
if [[ "${1:-}" == "--replay" ]]; then
  replay=1
  shift
fi
if [[ $# -ne $((2 - replay)) ]]; then
  echo "usage: $0 TARGET SECONDS | $0 --replay TARGET" >&2
  exit 2
fi
target="$1"
seeds="$here/corpus/$target"
binary="$build/tests/fuzz/fuzz_$target"
if [[ ! -d "$seeds" ]]; then
  echo "run.sh: no corpus $seeds (targets: $(ls "$here/corpus" | tr '\n' ' '))" >&2
  exit 2
fi
if [[ -z "${TRAVD_FUZZ_BUILD_DIR:-}" ]]; then
  # By hand: configure and build the one target (the suite has built them).
  if [[ ! -f "$build/CMakeCache.txt" ]]; then
    CC=clang-14 CXX=clang++-14 cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTRAVD_FUZZ=ON \
      -DTRAVD_SANITIZE=address,undefined -DTRAVD_BUILD_TESTS=OFF -DTRAVD_BUILD_BENCH=OFF >/dev/null
  fi
  cmake --build "$build" -j"$(nproc)" --target "fuzz_$target" >/dev/null
fi

export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# Inputs up to 64 KiB, 2 s and 2 GiB each: a slow or huge input is a finding too.
limits=(-max_len=65536 -timeout=2 -rss_limit_mb=2048 -malloc_limit_mb=1024)
dict=()
[[ -f "$here/$target.dict" ]] && dict=(-dict="$here/$target.dict")

if ((replay)); then
  mapfile -t inputs < <(find "$seeds" -type f | sort)
  exec "$binary" "${limits[@]}" "${inputs[@]}"
fi

seconds="$2"
work="$build/fuzz-work/$target"
mkdir -p "$work/corpus"
cd "$work"
exec "$binary" "${limits[@]}" "${dict[@]}" -max_total_time="$seconds" -print_final_stats=1 \
  -artifact_prefix="$work/" "$work/corpus" "$seeds"
