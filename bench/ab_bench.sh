#!/usr/bin/env bash
# ab_bench.sh OLD_TRAVD NEW_TRAVD [ROUNDS] [SEQ_DIR]: before / after of an
# optimisation in one run. `travd bench` of both binaries, alternated, on 8
# frames spread over the sequence, ROUNDS times (default 3), pinned to core 1;
# prints the median over all runs of every field of the bench line (AB_CPU:
# another core).
# SEQ_DIR: TUM fr1_xyz (the default: real Kinect frames) or a sequence written
# by travd-sim, e.g. the catacomb drive of bench/daemon_latency.sh:
#   travd-sim --scene catacomb --width 640 --height 480 --frames 150 --out DIR
# (its calibration.txt gives the intrinsics, its accelerometer.txt gravity).
set -euo pipefail
old=$1 new=$2 rounds=${3:-3}
fr1=${4:-$(cd "$(dirname "$0")/.." && pwd)/../shared/data/tum_fr1_xyz}
[[ -f $fr1/depth.txt ]] || { echo "ab_bench: no sequence at $fr1: skipped"; exit 0; }
n_frames=$(awk '!/^#/' "$fr1/depth.txt" | wc -l)
mapfile -t frames < <(awk '!/^#/ {print $2}' "$fr1/depth.txt" | awk -v s=$(( (n_frames + 7) / 8 )) 'NR % s == 1')
if [[ -f $fr1/calibration.txt ]]; then
  # travd-sim: specific force in the optical frame (+g up at rest), gravity = -a.
  gravity=$(awk '!/^#/ {printf "%s,%s,%s", -$2, -$3, -$4; exit}' "$fr1/accelerometer.txt")
  intrinsics=$(awk '!/^#/ {printf "%s,%s,%s,%s", $1, $2, $3, $4; exit}' "$fr1/calibration.txt")
else
  # The Kinect's accelerometer axes are (-x, -y, z) of the optical frame: gravity = (ax, ay, -az).
  gravity=$(awk '!/^#/ {printf "%s,%s,%s", $2, $3, -$4; exit}' "$fr1/accelerometer_kinect.txt")
  intrinsics=591.1,590.1,331.0,234.0
fi
out=$(mktemp -d)
for ((r = 0; r < rounds; r++)); do
  for f in "${frames[@]}"; do
    for which in old new; do
      bin=$old; [[ $which == new ]] && bin=$new
      taskset -c "${AB_CPU:-1}" "$bin" bench "$fr1/$f" --gravity "$gravity" --intrinsics "$intrinsics" --repeat 9 \
        | grep '^bench: ' >>"$out/$which"
    done
  done
done
for which in old new; do
  printf '%-4s' "$which"
  for field in normals_ms grid_ms rules_ms label_ms fuse_ms odometry_ms frame_ms; do
    grep -oE "$field=[0-9.]+" "$out/$which" | cut -d= -f2 | sort -g \
      | awk -v f="$field" '{v[NR] = $1} END {printf " %s=%.3f", f, v[int(NR / 2) + 1]}'
  done
  echo
done
rm -rf "$out"
