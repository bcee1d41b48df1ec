#!/usr/bin/env bash
# version.sh TRAVD TRAVCTL SHM_READ VERSION WORKDIR
# Every tool names the one version (project(VERSION) in CMakeLists.txt, plus
# the git revision when built from a checkout), and so does the daemon's
# first log line.
set -uo pipefail
travd=$1 travctl=$2 shm_read=$3 version=$4 work=$5
rm -rf "$work" && mkdir -p "$work"
failures=0
pattern="${version//./\\.}( \(git [^)]+\))?"

expect_line() {  # NAME REGEX LINE
  if grep -qE -- "^$2\$" <<<"$3"; then
    echo "ok   $1: $3"
  else
    echo "FAIL $1: got '$3', want /^$2\$/"
    failures=$((failures + 1))
  fi
}

for tool in "$travd" "$travctl" "$shm_read"; do
  name=$(basename "$tool")
  out=$("$tool" --version 2>&1)
  code=$?
  [[ $code -eq 0 ]] || { echo "FAIL $name --version: exit $code"; failures=$((failures + 1)); }
  expect_line "$name --version" "$name $pattern" "$out"
done

# The first line the daemon logs, even when it cannot start.
"$travd" run --config "$work/missing.toml" 2>"$work/run.err"
expect_line "travd run: first log line" "travd $pattern: run --config $work/missing.toml" "$(head -1 "$work/run.err")"

[[ $failures -eq 0 ]] || { echo "$failures failures"; exit 1; }
