#!/usr/bin/env bash
# Live-pacing benchmark of the whole daemon: `travd run` replays a simulated
# Kinect drive at its recorded 30 Hz (looping) for DURATION seconds, then the
# status socket gives the latency from frame arrival (the moment a live camera
# would have delivered the frame) to the map being published on shared memory
# and UDP, per-stage times, drops, and the CPU time of every pipeline thread.
# The baseline, measured in the same run: the same frames through the
# single-threaded engine (`travd replay`, as fast as it goes), i.e. what one
# frame costs without the pipeline.
#
# Usage: bench/daemon_latency.sh BUILD_DIR [DURATION_S] [WIDTH HEIGHT] [POSE_SOURCE] [SOURCE]
# POSE_SOURCE: replay (default, the drive's ground truth) or icp (travd's
# depth odometry on the label thread). SOURCE: replay (default: the
# sequence's PNGs, decoded by the acquisition thread) or kinect (the live
# path: the same drive as a fakenect dump played through Debian's fakenect
# libfreenect, raw disparities converted by the daemon's table; 640x480 and a
# pose source other than replay, since a Kinect brings no ground truth).
# Prints a Markdown table (docs/performance.md, "Daemon latency") and the resident memory.
set -euo pipefail
build=${1:?usage: bench/daemon_latency.sh BUILD_DIR [DURATION_S] [WIDTH HEIGHT]}
duration=${2:-20}
width=${3:-640}
height=${4:-480}
pose=${5:-replay}
source=${6:-replay}
if [[ $source == kinect && ( $width != 640 || $height != 480 || $pose == replay ) ]]; then
  echo "daemon_latency.sh: the kinect source plays 640x480 only and brings no ground-truth pose (use icp)" >&2
  exit 2
fi
work=$(mktemp -d /tmp/travd-bench.XXXXXX)
trap 'kill $travd_pid $listener_pid 2>/dev/null || true; rm -rf "$work"' EXIT
travd_pid="" listener_pid=""

"$build/tools/sim/travd-sim" --scene catacomb --width "$width" --height "$height" --frames 150 \
  --no-ground-truth --out "$work/seq" >/dev/null
env=()
if [[ $source == kinect ]]; then
  # fakenect does not loop: enough records for the run and its start-up.
  mkdir "$work/dump"
  "$build/bench/make_fakenect_dump" "$work/seq" "$work/dump" $(( (duration + 10) * 30 )) >/dev/null
  env=("LD_LIBRARY_PATH=$(pkg-config --variable=libdir libfreenect)/fakenect" "FAKENECT_PATH=$work/dump")
fi
cat >"$work/bench.toml" <<TOML
[daemon]
source = "$source"
gravity = "$([[ $source == kinect ]] && echo kinect || echo replay)"
[replay]
sequence_dir = "$work/seq"
pacing = "realtime"
loop = true
[shm]
name = "/travd_bench_$$"
[udp]
enabled = true
port = 47299
[status]
socket_path = "$work/status.sock"
[pose]
source = "$pose"
camera_z_m = 0.55
TOML
# A listener on the UDP port, as a motor controller would be: without one,
# every datagram comes back from loopback as an ICMP "port unreachable" that
# the fusion thread's sends pay for (about half its kernel time), which a
# controller on the robot's network would not cost. At nice 19, so it does not
# delay the pipeline's threads on a small machine. UDP_LISTENER=0 leaves it out.
if [[ ${UDP_LISTENER:-1} != 0 ]]; then
  nice -n 19 "$build/tools/travd-udp-recv/travd-udp-recv" --port 47299 --bind 127.0.0.1 >/dev/null 2>&1 &
  listener_pid=$!
fi
env "${env[@]}" "$build/src/app/travd" run --config "$work/bench.toml" 2>"$work/travd.log" &
travd_pid=$!
sleep "$duration"
"$build/tools/travctl/travctl" --socket "$work/status.sock" status >"$work/status.json"
# Resident memory now and at its peak (the kernel's VmRSS / VmHWM, KiB).
awk '/^VmRSS:|^VmHWM:/ {print $2}' "/proc/$travd_pid/status" | paste -sd' ' >"$work/rss_kib"
kill -TERM "$travd_pid"
wait "$travd_pid"
travd_pid=""

baseline_s=$( { /usr/bin/time -f "%e" "$build/src/app/travd" replay "$work/seq" --out "$work/replay" --quiet \
  >/dev/null; } 2>&1 | tail -1)

python3 - "$work/status.json" "$baseline_s" "$width" "$height" "$work/rss_kib" "$source" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
hwm_kib, rss_kib = (int(x) for x in open(sys.argv[5]).read().split())
baseline_ms = float(sys.argv[2]) * 1000.0 / 150.0
up = d["uptime_s"]
f = d["frames"]
lat = d["latency"]["arrival_to_publish"]
print(f"{sys.argv[3]}x{sys.argv[4]}, source {sys.argv[6]}, pose {d['pose']['source']}, {up:.0f} s at 30 Hz: {f['acquired']} frames acquired, {f['processed']} fused, "
      f"{f['dropped']} dropped, {f['rate_hz']:.1f} maps/s")
print()
print("| | p50 ms | p99 ms | max ms | CPU % of one core |")
print("|---|---|---|---|---|")
print(f"| frame arrival -> map published | {lat['p50_ms']:.2f} | {lat['p99_ms']:.2f} | {lat['max_ms']:.2f} | |")
total_cpu = 0.0
for name in ("acquire", "normals", "label", "fuse"):
    s = d["stages"][name]
    cpu = 100.0 * s["cpu_s"] / up
    total_cpu += cpu
    print(f"| stage {name} ({s['dropped']} dropped) | {s['p50_ms']:.2f} | {s['p99_ms']:.2f} | {s['max_ms']:.2f} | {cpu:.1f} |")
print(f"| all pipeline threads | | | | {total_cpu:.1f} |")
print()
print(f"Resident memory: {rss_kib / 1024:.1f} MiB at the end, peak {hwm_kib / 1024:.1f} MiB")
stage_sum = sum(d["stages"][n]["p50_ms"] for n in ("acquire", "normals", "label", "fuse"))
print()
print(f"Baseline (same run): single-threaded `travd replay` {baseline_ms:.2f} ms per frame; "
      f"sum of stage medians {stage_sum:.2f} ms; latency p50 / baseline = {lat['p50_ms'] / baseline_ms:.2f}")
PY
