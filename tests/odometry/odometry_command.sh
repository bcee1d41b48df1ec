#!/usr/bin/env bash
# odometry_command.sh SIM TRAVD WORKDIR
# `travd odometry` end to end on a short simulated drive: the trajectory file
# (one TUM line per frame, starting at the first ground-truth pose), the
# summary and its scores, the wheel-odometry prior (--odometry), --score, and
# bad input (exit 2, the culprit named).
set -uo pipefail
sim=$1 travd=$2 work=$3
rm -rf "$work" && mkdir -p "$work"
failures=0
fail() { echo "FAIL $*"; failures=$((failures + 1)); }

"$sim" --scene lab --width 320 --height 240 --frames 40 --no-ground-truth --out "$work/seq" >/dev/null || exit 1
[[ -s $work/seq/odometry.txt ]] || fail "travd-sim wrote no odometry.txt"

out=$("$travd" odometry "$work/seq" --out "$work/traj.txt" 2>&1) || fail "odometry exit $?: $out"
echo "$out"
lines=$(grep -vc '^#' "$work/traj.txt")
[[ $lines -eq 40 ]] || fail "trajectory has $lines lines, want 40"
first_truth=$(grep -v '^#' "$work/seq/groundtruth.txt" | head -1 | cut -d' ' -f1-4)
first_traj=$(grep -v '^#' "$work/traj.txt" | head -1 | cut -d' ' -f1-4)
[[ $first_truth == "$first_traj" ]] || fail "trajectory starts at '$first_traj', not the truth's '$first_truth'"
# A 1.2 m straight drive past boxes: ICP alone within 2 cm ATE.
ate=$(sed -n 's/^odometry: ATE \([0-9.]*\) m.*/\1/p' <<<"$out")
awk -v a="$ate" 'BEGIN { exit !(a != "" && a < 0.02) }' || fail "ATE '$ate' not below 0.02 m"
grep -q "^odometry: 40 frames (0 bad)" <<<"$out" || fail "summary line missing"

out=$("$travd" odometry "$work/seq" --out "$work/prior.txt" --odometry "$work/seq/odometry.txt" 2>&1) ||
  fail "odometry with a prior: exit $?: $out"
echo "$out"
first_prior=$(grep -v '^#' "$work/seq/odometry.txt" | head -1 | cut -d' ' -f1-4)
first_traj=$(grep -v '^#' "$work/prior.txt" | head -1 | cut -d' ' -f1-4)
[[ $first_prior == "$first_traj" ]] || fail "with a prior the trajectory starts at '$first_traj', not '$first_prior'"

out=$("$travd" odometry "$work/seq" --score "$work/traj.txt" 2>&1) || fail "--score exit $?"
grep -q "^score: ATE" <<<"$out" || fail "--score printed: $out"

# `travd replay --pose icp`: fuses with the odometry's poses, writes the same
# trajectory `travd odometry` does (same start, same priors).
out=$("$travd" replay "$work/seq" --out "$work/replay" --pose icp --quiet 2>&1) || fail "replay --pose icp exit $?: $out"
echo "$out"
grep -q "^odometry: .* 0 frames lost" <<<"$out" || fail "replay --pose icp summary: $out"
cmp -s <(grep -v '^#' "$work/replay/trajectory.txt") <(grep -v '^#' "$work/traj.txt") ||
  fail "replay --pose icp trajectory differs from travd odometry's"
[[ -s $work/replay/map.png ]] || fail "replay --pose icp wrote no map"
out=$("$travd" replay "$work/seq" --out "$work/replay2" --odometry "$work/seq/odometry.txt" 2>&1)
[[ $? -eq 2 ]] && grep -q -- "--odometry: needs --pose icp" <<<"$out" || fail "--odometry without --pose icp: $out"

printf '1.0 0 0\n' >"$work/bad.txt"
out=$("$travd" odometry "$work/seq" --score "$work/bad.txt" 2>&1)
[[ $? -eq 2 ]] && grep -q "bad.txt:1: expected 8 fields" <<<"$out" || fail "bad trajectory: $out"
out=$("$travd" odometry "$work/seq" 2>&1)
[[ $? -eq 2 ]] && grep -q -- "--out" <<<"$out" || fail "missing --out: $out"

[[ $failures -eq 0 ]] && echo "odometry command: all checks passed"
exit $((failures > 0))
