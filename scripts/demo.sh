#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and runs the main job on the bundled demo:
# installs packages, builds, simulates the catacomb demo sequence (a Kinect
# driven down a corridor with a step, a ramp and a niche), fuses it into a
# traversability map and scores that map against the scene's ground truth.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

scripts/install-deps.sh
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$jobs" --target travd travd-sim

demo=demo/catacomb
if [[ ! -f $demo/depth.txt ]]; then
  build/release/tools/sim/travd-sim --scene catacomb --out "$demo"
fi
build/release/src/app/travd replay "$demo" --out out/demo --config config/demo.toml
build/release/src/app/travd score out/demo/map.yaml "$demo/groundtruth_map.yaml"
echo "demo: map in out/demo/map.png (green traversable, red not, yellow unknown)"
