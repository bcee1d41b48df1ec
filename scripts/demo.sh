#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine and runs the main job on the bundled demo:
# installs packages, builds, simulates the catacomb demo drive (a Kinect
# driven down a corridor with a step, a ramp and a niche), runs the daemon
# `travd run` on it at the recorded 30 Hz serving all three outputs (shared
# memory, UDP, status socket) while a controller-side reader, a UDP receiver
# and travctl look at it, stops it with SIGTERM, and finally scores a map of
# the same drive against the scene's ground truth.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)

scripts/install-deps.sh
cmake -S . -B build/release -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build/release -j"$jobs" --target travd travd-sim travctl travd-shm-read travd-udp-recv
bin=build/release

demo=demo/catacomb
if [[ ! -f $demo/depth.txt ]]; then
  $bin/tools/sim/travd-sim --scene catacomb --out "$demo"
fi
mkdir -p out/demo
rm -f out/demo/status.sock

echo "== the daemon on the demo drive (config/demo.toml)"
# The motor controller's side: complete maps received over UDP.
timeout 30 $bin/tools/travd-udp-recv/travd-udp-recv --port 47201 --bind 127.0.0.1 --count 5 >out/demo/udp.txt 2>&1 &
udp_pid=$!
$bin/src/app/travd run --config config/demo.toml 2>out/demo/travd.log &
travd_pid=$!
trap 'kill $travd_pid $udp_pid 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  [[ -S out/demo/status.sock ]] && break
  sleep 0.1
done
sleep 4  # half the drive
echo "-- travctl status (excerpt)"
# travctl status exits 1 while the map is degraded (e.g. a dropped frame: overrun).
{ $bin/tools/travctl/travctl --socket out/demo/status.sock status || [[ $? -eq 1 ]]; } |
  python3 -c 'import json,sys
d = json.load(sys.stdin)
print("state:", d["state"], "| frames/s: %.1f" % d["frames"]["rate_hz"], "| published:", d["frames"]["published"],
      "| dropped:", d["frames"]["dropped"], "| degraded:", d["degraded"]["reasons"] or "no")
lat = d["latency"]["arrival_to_publish"]
print("frame arrival -> map published: p50 %.1f ms, p99 %.1f ms" % (lat["p50_ms"] or 0, lat["p99_ms"] or 0))
print("map window:", d["map"]["traversable"], "traversable,", d["map"]["non_traversable"], "non-traversable,",
      d["map"]["unknown"], "unknown cells")'
echo "-- travctl gravity (the check of the camera mounting)"
$bin/tools/travctl/travctl --socket out/demo/status.sock gravity
$bin/tools/travctl/travctl --socket out/demo/status.sock snapshot out/demo/snapshot.png
echo "-- the motion controller's view (travd-shm-read, C header only)"
$bin/tools/travd-shm-read/travd-shm-read /travd_demo --once | head -12
wait $udp_pid || true
echo "-- the motor controller's view (travd-udp-recv)"
tail -3 out/demo/udp.txt
sleep 2
kill -TERM $travd_pid
wait $travd_pid
echo "-- daemon log (the UDP receiver above left after 5 maps; the daemon counts the refused sends since)"
cat out/demo/travd.log
trap - EXIT

echo "== accuracy: the same drive fused offline and scored against ground truth"
$bin/src/app/travd replay "$demo" --out out/demo --config config/demo.toml --quiet
$bin/src/app/travd score out/demo/map.yaml "$demo/groundtruth_map.yaml"
echo "demo: map in out/demo/map.png, live snapshot in out/demo/snapshot.png (green traversable, red not, yellow unknown)"
