#!/usr/bin/env bash
# bench.sh SIM TRAVD WORKDIR FR1_XYZ_DIR
# `travd bench` on a simulated frame and on a real Kinect frame (TUM fr1_xyz;
# that part is skipped with a message when the data is absent): exit 0, the
# one-line summary parses and every field is a positive number of ms. Bad
# input: a clear message naming the culprit and exit 2.
set -uo pipefail
sim=$1 travd=$2 work=$3 fr1=$4
rm -rf "$work" && mkdir -p "$work"
failures=0
fields="normals_ms grid_ms rules_ms label_ms fuse_ms odometry_ms frame_ms"

# check_bench NAME -- command...: the bench line has every field, each > 0.
check_bench() {
  local name=$1
  shift 2
  local out got line
  out=$("$@" 2>&1)
  got=$?
  line=$(grep '^bench: ' <<<"$out")
  local bad=""
  [[ $got -eq 0 ]] || bad="exit $got"
  [[ $(grep -c '^bench: ' <<<"$out") -eq 1 ]] || bad="$bad; not exactly one bench line"
  for f in $fields; do
    local v
    v=$(grep -oE "(^| )$f=[0-9.]+( |$)" <<<"$line" | sed -E "s/.*=([0-9.]+).*/\1/")
    if [[ -z $v ]] || ! awk -v v="$v" 'BEGIN { exit !(v > 0) }'; then bad="$bad; $f='$v'"; fi
  done
  # Nothing but the known fields on the line.
  [[ $(wc -w <<<"$line") -eq 8 ]] || bad="$bad; unexpected words on the bench line"
  if [[ -n $bad ]]; then
    echo "FAIL $name: $bad; output:"
    sed 's/^/    /' <<<"$out"
    failures=$((failures + 1))
  else
    echo "ok   $name: $line"
  fi
}

source "$(dirname "$0")/expect.sh"

"$sim" --scene catacomb --width 320 --height 240 --frames 1 --out "$work/seq" >/dev/null || exit 1
sim_png="$work/seq/$(awk '!/^#/ {print $2; exit}' "$work/seq/depth.txt")"
check_bench "simulated catacomb frame" -- "$travd" bench "$sim_png" --gravity 0,9.81,0 --repeat 5

if [[ -f $fr1/depth.txt && -f $fr1/accelerometer_kinect.txt ]]; then
  real_png="$fr1/$(awk '!/^#/ {print $2; exit}' "$fr1/depth.txt")"
  # The Kinect reports specific force in axes (-x, -y, z) of the optical frame
  # (README, Kinect calibration): gravity (pointing down) is (ax, ay, -az).
  gravity=$(awk '!/^#/ {printf "%s,%s,%s", $2, $3, -$4; exit}' "$fr1/accelerometer_kinect.txt")
  check_bench "real fr1_xyz frame" -- "$travd" bench "$real_png" --gravity "$gravity" \
    --intrinsics 591.1,590.1,331.0,234.0 --repeat 5
else
  echo "skipped: real fr1_xyz frame: no TUM fr1_xyz at $fr1"
fi

expect "missing depth file" 2 "nope.png: cannot open" -- "$travd" bench "$work/nope.png" --gravity 0,9.81,0
expect "gravity with two numbers" 2 "--gravity: expected 3 comma-separated numbers" -- \
  "$travd" bench "$sim_png" --gravity 0,9.81
expect "gravity not a number" 2 "--gravity: 'a,b,c' is not a list of 3 numbers" -- \
  "$travd" bench "$sim_png" --gravity a,b,c
expect "gravity along the optical axis" 2 "--gravity: .*along the optical axis" -- \
  "$travd" bench "$sim_png" --gravity 0,0,9.81
expect "zero repeats" 2 "--repeat: must be at least 1" -- "$travd" bench "$sim_png" --gravity 0,9.81,0 --repeat 0
expect "no gravity" 2 "--gravity is required" -- "$travd" bench "$sim_png"

[[ $failures -eq 0 ]] && echo "all passed" || echo "$failures failed"
exit $((failures > 0))
