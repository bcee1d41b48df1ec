#!/usr/bin/env bash
# commands.sh SIM TRAVD WORKDIR CONFIG_DIR
# Each case runs travd, checks its exit status and that stderr names the culprit.
set -uo pipefail
sim=$1 travd=$2 work=$3 config_dir=$4
rm -rf "$work" && mkdir -p "$work"
failures=0 passed=0

source "$(dirname "$0")/expect.sh"

"$sim" --scene lab --width 160 --height 120 --frames 12 --out "$work/seq" >/dev/null || exit 1

expect "replay of a good sequence" 0 "replay: 12 frames \(0 bad\)" -- "$travd" replay "$work/seq" --out "$work/out" --quiet
for f in map.yaml map.pgm map.png; do
  [[ -s $work/out/$f ]] || { echo "FAIL replay wrote no $f"; failures=$((failures + 1)); }
done
expect "frame labels" 0 "replay: 3 frames" -- "$travd" replay "$work/seq" --out "$work/lab" --max-frames 3 --frame-labels --quiet
[[ -s $work/lab/labels/000002.png ]] || { echo "FAIL no frame label image"; failures=$((failures + 1)); }

expect "missing sequence" 2 "nope: not a directory" -- "$travd" replay "$work/nope" --out "$work/x"

cp -r "$work/seq" "$work/corrupt"
bad_png=$(awk '!/^#/ {print $2; exit}' "$work/corrupt/depth.txt" | head -1)
second_png=$(awk '!/^#/ {n++; if (n == 3) print $2}' "$work/corrupt/depth.txt")
echo "not a png" >"$work/corrupt/$second_png"
expect "corrupt frame is skipped, named, map kept" 3 "$second_png.*not a PNG" -- "$travd" replay "$work/corrupt" --out "$work/corrupt_out" --quiet
[[ -s $work/corrupt_out/map.pgm ]] || { echo "FAIL no map after a bad frame"; failures=$((failures + 1)); }

cp -r "$work/seq" "$work/eightbit"
python3 - "$work/eightbit/$bad_png" <<'PY' || exit 1
import struct, sys, zlib
w, h = 160, 120
raw = b"".join(b"\x00" + bytes(w) for _ in range(h))
def chunk(t, d): return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xffffffff)
open(sys.argv[1], "wb").write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
                             + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
PY
expect "8-bit PNG refused by name" 2 "$bad_png.*16-bit" -- "$travd" replay "$work/eightbit" --out "$work/e_out" --quiet

cp -r "$work/seq" "$work/badpose"
line=$(grep -n -v '^#' "$work/badpose/groundtruth.txt" | sed -n 2p | cut -d: -f1)
sed -i "${line}s/ [^ ]* / nan /" "$work/badpose/groundtruth.txt"
expect "NaN in a pose names file:line" 2 "groundtruth.txt:$line" -- "$travd" replay "$work/badpose" --out "$work/p_out"

cp -r "$work/seq" "$work/badline"
echo "1700000099.0 only-two" >>"$work/badline/groundtruth.txt"
lines=$(wc -l <"$work/badline/groundtruth.txt")
expect "malformed line names file:line" 2 "groundtruth.txt:$lines" -- "$travd" replay "$work/badline" --out "$work/l_out"

printf '[label]\nmax_step_m = 0.1\nmax_stepp_m = 0.2\n' >"$work/typo.toml"
expect "unknown config key names file:line" 2 "typo.toml:3.*max_stepp_m" -- "$travd" replay "$work/seq" --out "$work/c_out" --config "$work/typo.toml"
printf '[label]\nmax_slope_deg = 95\n' >"$work/range.toml"
expect "out-of-range config value" 2 "range.toml:2.*max_slope_deg" -- "$travd" replay "$work/seq" --out "$work/c_out" --config "$work/range.toml"
for cfg in "$config_dir"/*.toml; do
  expect "shipped config $(basename "$cfg")" 0 "replay: 12 frames" -- "$travd" replay "$work/seq" --out "$work/cfg_out" --config "$cfg" --quiet
done

for cfg in "$config_dir"/*.toml; do
  if [[ $(basename "$cfg") == default.toml ]]; then
    # Every key at its default: the replay source without a sequence, which `run` cannot start.
    expect "check-config default.toml: run would need a sequence" 2 \
      "default.toml:[0-9]+: key 'replay.sequence_dir': .*daemon.source = \"replay\"" -- "$travd" check-config --config "$cfg"
  else
    expect "check-config $(basename "$cfg")" 0 "$(basename "$cfg"): ok" -- "$travd" check-config --config "$cfg"
  fi
done
expect "check-config names file:line" 2 "typo.toml:3.*max_stepp_m" -- "$travd" check-config --config "$work/typo.toml"
expect "check-config --print reads back" 0 "max_step_m = 0.1" -- "$travd" check-config --config "$config_dir/robot.toml" --print

# check-config refuses what run refuses, with run's message (one validation, config.hpp).
# same_refusal NAME PATTERN FILE: both exit 2, both print the same line, which matches PATTERN.
same_refusal() {
  local name=$1 pattern=$2 file=$3
  local checked ran
  checked=$("$travd" check-config --config "$file" 2>&1)
  local checked_status=$?
  ran=$(timeout 20 "$travd" run --config "$file" 2>&1)
  local ran_status=$?
  # run's first line names the version (tests/app/version.sh); the refusal follows it.
  local version_line=${ran%%$'\n'*}
  ran=${ran#*$'\n'}
  [[ $version_line =~ ^travd\ [0-9]+\.[0-9]+\.[0-9]+.*:\ run\ --config ]] || ran="(no version line) $ran"
  if [[ $checked_status -ne 2 || $ran_status -ne 2 || "$checked" != "$ran" ]] || ! grep -qE -- "$pattern" <<<"$checked"; then
    echo "FAIL $name: check-config exit $checked_status, run exit $ran_status (want 2 and the same message):"
    sed 's/^/    check-config: /' <<<"$checked"
    sed 's/^/    run:          /' <<<"$ran"
    failures=$((failures + 1))
  else
    echo "ok   $name"
    passed=$((passed + 1))
  fi
}
long_dir=$work/$(printf 'd%.0s' {1..120})
printf '[replay]\nsequence_dir = "%s"\n[shm]\nenabled = false\n[status]\nsocket_path = "%s/s.sock"\n' "$work/seq" "$long_dir" >"$work/longsock.toml"
same_refusal "check-config = run: socket path over 107 bytes" "longsock.toml:6: key 'status.socket_path': must be 1..107 bytes" "$work/longsock.toml"
printf '[replay]\nsequence_dir = "%s"\n[status]\nenabled = false\n[shm]\nname = "/travd\\u0000map"\n' "$work/seq" >"$work/nulshm.toml"
same_refusal "check-config = run: NUL in the shm name" "nulshm.toml:6: key 'shm.name': must not contain a NUL" "$work/nulshm.toml"
printf '[replay]\nsequence_dir = "%s"\n[status]\nenabled = false\n[shm]\nenabled = false\n[udp]\nenabled = true\nhost = "motor.local"\n' "$work/seq" >"$work/udphost.toml"
same_refusal "check-config = run: UDP host not numeric" "udphost.toml:9: key 'udp.host': not a numeric IPv4/IPv6 address" "$work/udphost.toml"
printf '[daemon]\nsource = "replay"\n[status]\nenabled = false\n[shm]\nenabled = false\n' >"$work/noseqdir.toml"
same_refusal "check-config = run: replay without sequence_dir" "noseqdir.toml:2: key 'daemon.source': replay.sequence_dir must name" "$work/noseqdir.toml"
printf '[replay]\nsequence_dir = "%s"\n[daemon]\ngravity = "imu"\n[pose]\nsource = "none"\n[can]\ninterface = "can0123456789012"\n[status]\nenabled = false\n[shm]\nenabled = false\n' "$work/seq" >"$work/canname.toml"
same_refusal "check-config = run: CAN interface name over 15 bytes" "canname.toml:8: key 'can.interface'" "$work/canname.toml"
printf '[daemon]\nsource = "kinect"\ngravity = "kinect"\n[pose]\nsource = "none"\n[kinect]\nfx_px = 100\nfy_px = 100\n[normals]\nmax_depth_m = 10\n' >"$work/wideview.toml"
same_refusal "check-config = run: normals unusable with the Kinect's intrinsics" "wideview.toml:2: key 'daemon.source'.*\[kinect\] intrinsics" "$work/wideview.toml"

# `travd run` start-up errors: loud, named, exit 2, before anything is served.
printf '[daemon]\n\nsource = "usb"\n' >"$work/badsource.toml"
expect "run: bad choice names file:line" 2 "badsource.toml:3.*daemon.source.*\"replay\", \"kinect\"" -- \
  "$travd" run --config "$work/badsource.toml"
printf '[replay]\nsequence_dir = "%s"\n[status]\nenabled = false\n[shm]\nenabled = false\n' "$work/nope" >"$work/noseq.toml"
expect "run: missing sequence named" 2 "nope" -- "$travd" run --config "$work/noseq.toml"
printf '[replay]\nsequence_dir = "%s"\n[daemon]\ngravity = "imu"\n[pose]\nsource = "none"\n[can]\ninterface = "vcan7"\n[status]\nenabled = false\n[shm]\nenabled = false\n' "$work/seq" >"$work/can.toml"
expect "run: CAN socket failure names the interface" 2 "vcan7" -- "$travd" run --config "$work/can.toml"
printf '[replay]\nsequence_dir = "%s"\n[status]\nsocket_path = "%s/no/such/dir/s.sock"\n[shm]\nenabled = false\n' "$work/seq" "$work" >"$work/sock.toml"
expect "run: status socket failure names the path" 2 "no/such/dir/s.sock" -- "$travd" run --config "$work/sock.toml"

png=$work/seq/$(awk '!/^#/ {print $2; exit}' "$work/seq/depth.txt")
expect "label one image" 0 "label: .* columns" -- "$travd" label "$png" --gravity 0,9.22,3.36 --out "$work/one.png"
[[ -s $work/one.png ]] || { echo "FAIL label wrote nothing"; failures=$((failures + 1)); }
expect "label with bad gravity" 2 "--gravity" -- "$travd" label "$png" --gravity 0,abc,1 --out "$work/x.png"
expect "label with zero gravity" 2 "--gravity" -- "$travd" label "$png" --gravity 0,0,0 --out "$work/x.png"
expect "label of a missing image" 2 "missing.png" -- "$travd" label "$work/missing.png" --gravity 0,9.81,0 --out "$work/x.png"

expect "score passes its own map" 0 "wrong 0.00%" -- "$travd" score "$work/out/map.yaml" "$work/out/map.yaml" --max-wrong-pct 0
expect "score threshold fails" 1 "exceeds" -- "$travd" score "$work/out/map.yaml" "$work/seq/groundtruth_map.yaml" --max-wrong-pct -1

echo "$passed passed, $failures failed"
[[ $failures -eq 0 ]]
