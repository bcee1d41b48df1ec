#!/usr/bin/env bash
# odometry_map.sh SIM TRAVD SCENE WORKDIR
# Issue 8's map-level target: a turning drive fused with travd's own poses
# (`travd replay --pose icp`) refining a wheel-odometry prior of 3 deg/m
# heading drift and 3 % scale error must score within 0.5 points (wrong, and
# false traversable) of the same drive fused with the ground-truth poses.
set -uo pipefail
sim=$1 travd=$2 scene=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
failures=0
fail() { echo "FAIL $*"; failures=$((failures + 1)); }

"$sim" --scene "$scene" --width 640 --height 480 --turn-deg-s 6 --seed 5 --odometry-drift-deg-per-m 3 \
  --odometry-scale-error 0.03 --out "$work/seq" >/dev/null || exit 1

"$travd" replay "$work/seq" --out "$work/truth_poses" --quiet >/dev/null || fail "replay with ground truth"
out=$("$travd" replay "$work/seq" --out "$work/icp" --pose icp --odometry "$work/seq/odometry.txt" --quiet) ||
  fail "replay --pose icp exit $?"
echo "$out"
[[ -s $work/icp/trajectory.txt ]] || fail "no trajectory.txt"

score() { "$travd" score "$1/map.yaml" "$work/seq/groundtruth_map.yaml" | tail -1; }
truth_line=$(score "$work/truth_poses")
icp_line=$(score "$work/icp")
echo "ground-truth poses: $truth_line"
echo "icp + wheel prior:  $icp_line"
field() { sed -n "s/.* $1 \([0-9.]*\)%.*/\1/p" <<<"$2"; }
for what in wrong "false traversable"; do
  t=$(field "$what" "$truth_line") i=$(field "$what" "$icp_line")
  awk -v t="$t" -v i="$i" 'BEGIN { exit !(t != "" && i != "" && i - t <= 0.5) }' ||
    fail "$scene: $what ${i}% with icp against ${t}% with ground-truth poses (more than 0.5 points)"
done
"$travd" odometry "$work/seq" --score "$work/icp/trajectory.txt" | tail -1

[[ $failures -eq 0 ]] && echo "odometry map ($scene): all checks passed"
exit $((failures > 0))
