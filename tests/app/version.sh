#!/usr/bin/env bash
# version.sh VERSION WORKDIR TRAVD [TOOL...]
# Every installed program names the one version (project(VERSION) in
# CMakeLists.txt, plus the git revision when built from a checkout), and so
# does the daemon's first log line. Each also answers --help with exit 0 and
# a first line "NAME: what it does" (its manual page is made of those two:
# packaging/man_page.sh).
set -uo pipefail
version=$1 work=$2 travd=$3
shift 3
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

for tool in "$travd" "$@"; do
  name=$(basename "$tool")
  out=$("$tool" --version 2>&1)
  code=$?
  [[ $code -eq 0 ]] || { echo "FAIL $name --version: exit $code"; failures=$((failures + 1)); }
  expect_line "$name --version" "$name $pattern" "$out"
  out=$("$tool" --help 2>&1)
  code=$?
  [[ $code -eq 0 ]] || { echo "FAIL $name --help: exit $code"; failures=$((failures + 1)); }
  expect_line "$name --help: first line" "$name: [a-z].*" "$(head -1 <<<"$out")"
done

# The first line the daemon logs, even when it cannot start.
"$travd" run --config "$work/missing.toml" 2>"$work/run.err"
expect_line "travd run: first log line" "travd $pattern: run --config $work/missing.toml" "$(head -1 "$work/run.err")"

[[ $failures -eq 0 ]] || { echo "$failures failures"; exit 1; }
