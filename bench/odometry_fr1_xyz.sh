#!/usr/bin/env bash
# Depth odometry on real Kinect v1 data (TUM fr1_xyz, README "Depth odometry"):
# `travd odometry` over the whole sequence, then, in the same run and on the
# same core, the issue's anchor — Open3D frame-to-frame point-to-plane ICP
# (bench/odometry_open3d.py: 2 cm voxels, 5 cm max correspondence, constant
# velocity) — when Debian's python3-open3d is installed. Both trajectories
# are scored by travd's scorer (`travd odometry SEQ --score TRAJ`): ATE and
# RPE over 1 s. Both run pinned to one core (taskset -c CORE), Open3D with
# OMP_NUM_THREADS=1.
#
# Usage: bench/odometry_fr1_xyz.sh BUILD_DIR [SEQ_DIR] [CORE]
#   SEQ_DIR defaults to ../shared/data/tum_fr1_xyz beside the clone.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
build=${1:?usage: bench/odometry_fr1_xyz.sh BUILD_DIR [SEQ_DIR] [CORE]}
seq=${2:-$here/../../shared/data/tum_fr1_xyz}
core=${3:-1}
travd="$build/src/app/travd"
if [[ ! -f "$seq/depth.txt" ]]; then
  echo "odometry_fr1_xyz: skipped: no TUM sequence at $seq (give SEQ_DIR)" >&2
  exit 0
fi
work=$(mktemp -d /tmp/travd-odometry.XXXXXX)
trap 'rm -rf "$work"' EXIT
pin=()
command -v taskset >/dev/null && pin=(taskset -c "$core")

echo "== travd odometry ($seq)"
"${pin[@]}" "$travd" odometry "$seq" --out "$work/travd.txt" | tee "$work/travd.log"
travd_ms=$(sed -n 's/.*median \([0-9.]*\) ms per frame.*/\1/p' "$work/travd.log")

if ! /usr/bin/python3 -c 'import open3d' 2>/dev/null; then
  echo "== Open3D anchor: skipped: python3-open3d is not installed (apt-get install -y python3-open3d)"
  exit 0
fi
echo "== Open3D anchor (frame-to-frame point-to-plane ICP)"
OMP_NUM_THREADS=1 "${pin[@]}" /usr/bin/python3 "$here/odometry_open3d.py" "$seq" "$work/open3d.txt" \
  | tee "$work/open3d.log"
"$travd" odometry "$seq" --score "$work/open3d.txt"
open3d_ms=$(sed -n 's/.*median \([0-9.]*\) ms per frame.*/\1/p' "$work/open3d.log")
awk -v a="$open3d_ms" -v t="$travd_ms" \
  'BEGIN { printf "ratio: travd odometry is %.0fx faster than the Open3D anchor (%.2f ms vs %.1f ms per frame)\n", a / t, t, a }'
