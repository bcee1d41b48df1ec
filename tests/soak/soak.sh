#!/usr/bin/env bash
# Soak: travd run on a looping, fast-paced replay for a long time with every
# consumer attached (a shm reader, a UDP receiver, status clients), judged on:
#   - RSS flat: after the warm-up, the daemon's resident set stays within
#     --rss-spread-kib (default 1024 KiB) of its value at the end of the warm-up;
#   - no log growth: the daemon writes no line after the warm-up (a looping
#     replay of a clean sequence gives it nothing to say);
#   - no drops beyond the policy: fast pacing hands a frame on only when the
#     pipeline has a free slot, so frames dropped stays 0;
#   - maps keep coming: the shm map sequence and the UDP receiver both advance
#     in every sample interval; the status socket answers every request;
#   - a clean stop: SIGTERM gives exit 0, and the attached reader sees the map
#     marked WRITER_STOPPED (the stop unlinks the name).
# Prints one "soak: ..." summary line; exit status 0 when every criterion holds.
#
# usage: tests/soak/soak.sh BUILD_DIR [--seconds N] [--warmup-s N] [--sample-s N] [--rss-spread-kib N]
set -euo pipefail

build=${1:?usage: soak.sh BUILD_DIR [--seconds N] [--warmup-s N] [--sample-s N] [--rss-spread-kib N]}
shift
seconds=3600 warmup_s=120 sample_s=10 rss_spread_kib=1024
while (($#)); do
  case $1 in
    --seconds) seconds=$2; shift 2 ;;
    --warmup-s) warmup_s=$2; shift 2 ;;
    --sample-s) sample_s=$2; shift 2 ;;
    --rss-spread-kib) rss_spread_kib=$2; shift 2 ;;
    *) echo "soak: unknown argument $1" >&2; exit 2 ;;
  esac
done
travd=$build/src/app/travd
sim=$build/tools/sim/travd-sim
travctl=$build/tools/travctl/travctl
shm_read=$build/tools/travd-shm-read/travd-shm-read
udp_recv=$build/tools/travd-udp-recv/travd-udp-recv
for b in "$travd" "$sim" "$travctl" "$shm_read" "$udp_recv"; do
  [[ -x $b ]] || { echo "soak: $b not built" >&2; exit 2; }
done

work=$(mktemp -d /tmp/travd-soak-XXXXXX)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# A short clean drive (320x240, 60 frames: 2 s at 30 Hz), looped: each pass
# replays the same frames, so a growing resident set is a leak, not new input.
"$sim" --scene catacomb --out "$work/seq" --width 320 --height 240 --frames 60 --no-ground-truth >/dev/null
port=$((40000 + RANDOM % 20000))
shm=/travd_soak_$$
cat >"$work/soak.toml" <<EOF
[daemon]
source = "replay"
gravity = "replay"
[replay]
sequence_dir = "$work/seq"
pacing = "fast"
loop = true
[pose]
source = "replay"
[shm]
name = "$shm"
width_cells = 200
height_cells = 200
[udp]
enabled = true
host = "127.0.0.1"
port = $port
[status]
socket_path = "$work/status.sock"
EOF

"$udp_recv" --port "$port" --bind 127.0.0.1 >"$work/udp.txt" 2>&1 &
pids+=($!)
"$travd" run --config "$work/soak.toml" 2>"$work/travd.log" &
travd_pid=$!
pids+=($travd_pid)
for _ in $(seq 300); do [[ -S $work/status.sock ]] && break; sleep 0.1; done
[[ -S $work/status.sock ]] || { echo "soak: the daemon did not open its status socket" >&2; cat "$work/travd.log" >&2; exit 1; }
"$shm_read" "$shm" --watch --interval-ms 200 >"$work/shm_watch.txt" 2>"$work/shm_read.err" &
pids+=($!)

rss_kib() { awk '/^VmRSS:/ {print $2}' "/proc/$travd_pid/status"; }
map_sequence() { "$shm_read" "$shm" --once | awk '/map_sequence/ {print $2; exit}'; }
udp_maps() { wc -l <"$work/udp.txt"; }

status_requests=0 status_failures=0 stalls=0
rss_base="" log_base="" rss_min="" rss_max=""
start=$SECONDS
last_seq=$(map_sequence) last_udp=$(udp_maps)
next_sample=$((start + sample_s))
while ((SECONDS - start < seconds)); do
  # A status client once a second, as a field engineer's script would.
  if "$travctl" --socket "$work/status.sock" status >"$work/status.json" 2>/dev/null; then
    status_requests=$((status_requests + 1))
  else
    status_failures=$((status_failures + 1))
  fi
  kill -0 "$travd_pid" 2>/dev/null || { echo "soak: the daemon died" >&2; cat "$work/travd.log" >&2; exit 1; }
  if ((SECONDS >= next_sample)); then
    next_sample=$((next_sample + sample_s))
    seq_now=$(map_sequence) udp_now=$(udp_maps) rss=$(rss_kib)
    if ((seq_now <= last_seq || udp_now <= last_udp)); then stalls=$((stalls + 1)); fi
    last_seq=$seq_now last_udp=$udp_now
    if ((SECONDS - start >= warmup_s)); then
      if [[ -z $rss_base ]]; then
        rss_base=$rss rss_min=$rss rss_max=$rss log_base=$(wc -l <"$work/travd.log")
      fi
      ((rss < rss_min)) && rss_min=$rss
      ((rss > rss_max)) && rss_max=$rss
    fi
  fi
  sleep 1
done

frames=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); f=d["frames"]; print(f["acquired"], f.get("dropped", 0))' "$work/status.json")
read -r acquired dropped <<<"$frames"
log_end=$(wc -l <"$work/travd.log")
kill -TERM "$travd_pid"
set +e
wait "$travd_pid"
exit_code=$?
set -e
# A clean stop unlinks the name: the reader attached all along sees the stop
# on its next line (every 200 ms; waited for up to 10 s).
stopped=0
for _ in $(seq 100); do
  stopped=$(grep -c 'STOPPED' "$work/shm_watch.txt" || true)
  ((stopped > 0)) && break
  sleep 0.1
done
rm -f "/dev/shm${shm}"

[[ -n $rss_base ]] || { echo "soak: --seconds must exceed --warmup-s + --sample-s" >&2; exit 2; }
spread_up=$((rss_max - rss_base)) spread_down=$((rss_base - rss_min))
spread=$((spread_up > spread_down ? spread_up : spread_down))
log_growth=$((log_end - log_base))
echo "soak: seconds=$seconds frames=$acquired dropped=$dropped maps_shm=$last_seq maps_udp=$last_udp" \
  "rss_kib=$rss_base rss_spread_kib=$spread log_lines_after_warmup=$log_growth status_requests=$status_requests" \
  "status_failures=$status_failures stalls=$stalls exit=$exit_code writer_stopped=$stopped"

fail=0
((spread <= rss_spread_kib)) || { echo "soak: RSS moved by $spread KiB after the warm-up (limit $rss_spread_kib)"; fail=1; }
((log_growth == 0)) || { echo "soak: $log_growth log lines after the warm-up:"; tail -n "$log_growth" "$work/travd.log"; fail=1; }
((dropped == 0)) || { echo "soak: $dropped frames dropped under fast pacing"; fail=1; }
((stalls == 0)) || { echo "soak: maps stalled in $stalls sample intervals"; fail=1; }
((status_failures == 0)) || { echo "soak: $status_failures status requests failed"; fail=1; }
((exit_code == 0)) || { echo "soak: the daemon exited $exit_code on SIGTERM"; fail=1; }
((stopped >= 1)) || { echo "soak: the map was not marked WRITER_STOPPED"; fail=1; }
exit $fail
