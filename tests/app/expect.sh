# Sourced by the tests/app scripts: one way to check a command's exit status
# and output. Counts into $failures and $passed.
failures=${failures:-0} passed=${passed:-0}

# expect NAME STATUS PATTERN -- command...: PATTERN must appear in stdout+stderr.
expect() {
  local name=$1 status=$2 pattern=$3
  shift 4
  local out
  out=$("$@" 2>&1)
  local got=$?
  if [[ $got -ne $status ]] || ! grep -qE -- "$pattern" <<<"$out"; then
    echo "FAIL $name: exit $got (want $status), output:"
    sed 's/^/    /' <<<"$out"
    failures=$((failures + 1))
  else
    echo "ok   $name"
    passed=$((passed + 1))
  fi
}
