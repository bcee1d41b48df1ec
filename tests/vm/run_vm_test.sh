#!/usr/bin/env bash
# Runs a CAN test binary inside a real Linux kernel under qemu, because the
# build hosts' kernels have no AF_CAN.
#
# Builds an initramfs from Debian packages only (busybox-static, the can,
# can-raw, can-dev and vcan modules of linux-image-6.1.0-*-amd64, optionally
# cansend from can-utils) plus the test binary and, optionally, the daemon with
# its shared libraries and a data directory; boots it with qemu-system-x86_64,
# creates vcan0, runs the test binary and parses PASS/FAIL from the serial
# console.
#
# Exit codes: 0 pass, 1 fail, 77 not run (qemu, kernel or busybox cannot be
# had; ctest SKIP_RETURN_CODE). A test that cannot run always says so loudly.
#
# Usage: run_vm_test.sh --test-binary PATH [--cache-dir DIR] [--work-dir DIR]
#                       [--timeout-s SECONDS] [--canimu-send PATH]
#                       [--daemon PATH] [--data-dir DIR] [--smp CPUS]
#   --daemon    a (dynamically linked) travd: copied to /bin/travd with every
#               library ldd lists and the dynamic loader, at their host paths;
#               the test binary gets "--daemon /bin/travd".
#   --data-dir  copied to /data; the test binary gets "--data-dir /data".
#   --smp       virtual CPUs (default 1); a multi-threaded daemon needs 2.
# The guest mounts proc, sysfs, devtmpfs and tmpfs on /dev/shm and /tmp. Lines
# the test prints as "DAEMON ..." (the daemon's own output) are shown too.
# Environment: TRAVD_VM_CACHE (cache dir, overrides --cache-dir),
#              TRAVD_VM_KERNEL_PKG (e.g. linux-image-6.1.0-58-amd64),
#              TRAVD_VM_TIMEOUT_S, TRAVD_VM_QEMU (qemu binary to use).
set -euo pipefail

not_run() {
  echo "VM test NOT RUN: $*"
  exit 77
}
fail() {
  echo "VM test FAIL: $*"
  exit 1
}

test_binary=""
cache_dir=""
work_dir=""
timeout_s="${TRAVD_VM_TIMEOUT_S:-300}"
canimu_send=""
daemon=""
data_dir=""
smp=1
while [[ $# -gt 0 ]]; do
  case "$1" in
    --test-binary) test_binary="$2"; shift 2 ;;
    --cache-dir) cache_dir="$2"; shift 2 ;;
    --work-dir) work_dir="$2"; shift 2 ;;
    --timeout-s) timeout_s="$2"; shift 2 ;;
    --canimu-send) canimu_send="$2"; shift 2 ;;
    --daemon) daemon="$2"; shift 2 ;;
    --data-dir) data_dir="$2"; shift 2 ;;
    --smp) smp="$2"; shift 2 ;;
    *) fail "unknown argument '$1'" ;;
  esac
done
[[ -n "$test_binary" && -x "$test_binary" ]] || fail "test binary '$test_binary' missing (build it first)"
[[ -z "$daemon" || -x "$daemon" ]] || fail "daemon '$daemon' missing (build it first)"
[[ -z "$data_dir" || -d "$data_dir" ]] || fail "data dir '$data_dir' missing"
[[ "$smp" =~ ^[1-9][0-9]*$ ]] || fail "--smp needs a CPU count, got '$smp'"
cache_dir="${TRAVD_VM_CACHE:-${cache_dir:-$(dirname "$test_binary")/vm-cache}}"
work_dir="${work_dir:-$(dirname "$test_binary")/vm-work}"
mkdir -p "$cache_dir" "$work_dir"
cache_dir="$(cd "$cache_dir" && pwd)"
work_dir="$(cd "$work_dir" && pwd)"

qemu="${TRAVD_VM_QEMU:-$(command -v qemu-system-x86_64 || true)}"
[[ -n "$qemu" && -x "$qemu" ]] || not_run "qemu-system-x86_64 not installed (Debian package qemu-system-x86)"

is_static() { ! ldd "$1" >/dev/null 2>&1; }

# --- kernel: vmlinuz + the four CAN modules, cached per package --------------
source "$(dirname "${BASH_SOURCE[0]}")/vm_kernel.sh"

# --- busybox (static) ----------------------------------------------------------
busybox=""
if [[ -x /bin/busybox ]] && is_static /bin/busybox; then
  busybox=/bin/busybox
elif [[ -x "$cache_dir/busybox/busybox" ]]; then
  busybox="$cache_dir/busybox/busybox"
else
  tmp="$(mktemp -d "$cache_dir/download.XXXXXX")"
  if (cd "$tmp" && apt-get download busybox-static >/dev/null 2>&1); then
    mkdir -p "$tmp/x" "$cache_dir/busybox"
    dpkg-deb -x "$tmp"/*.deb "$tmp/x"
    if [[ -x "$tmp/x/bin/busybox" ]]; then
      cp "$tmp/x/bin/busybox" "$cache_dir/busybox/busybox"
      busybox="$cache_dir/busybox/busybox"
    fi
  fi
  rm -rf "$tmp"
fi
[[ -n "$busybox" ]] || not_run "no static busybox (Debian package busybox-static)"

# --- initramfs ----------------------------------------------------------------------
root="$work_dir/root"
rm -rf "$root"
mkdir -p "$root"/{bin,proc,sys,dev,tmp,test,lib/modules}
cp "$busybox" "$root/bin/busybox"
for applet in sh mount mkdir insmod ip poweroff cat cut sleep echo ls; do ln -s busybox "$root/bin/$applet"; done
cp "$kernel_dir"/modules/*.ko "$root/lib/modules/"

copy_with_libs() {  # $1 host binary, $2 path inside the image
  # Debug info only slows loading the initramfs under emulation.
  strip --strip-debug -o "$root$2" "$1" 2>/dev/null || cp "$1" "$root$2"
  is_static "$1" && return 0
  local lib
  for lib in $(ldd "$1" | awk '/=>/ { print $3 } /^\t\// { print $1 }'); do
    [[ -f "$lib" ]] || continue
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
}
copy_with_libs "$test_binary" /test/can_test
cansend_arg=""
if command -v cansend >/dev/null 2>&1; then
  copy_with_libs "$(command -v cansend)" /bin/cansend
  cansend_arg="--cansend /bin/cansend"
else
  echo "note: cansend (can-utils) not installed; the cross-process check is skipped"
fi

sender_arg=""
if [[ -n "$canimu_send" && -x "$canimu_send" ]]; then
  copy_with_libs "$canimu_send" /bin/canimu_send
  sender_arg="--canimu-send /bin/canimu_send"
fi

daemon_arg=""
if [[ -n "$daemon" ]]; then
  # A library missing on the host would only show as a cryptic loader error in the guest.
  if ldd "$daemon" 2>/dev/null | grep -q 'not found'; then
    fail "$daemon needs libraries the host lacks: $(ldd "$daemon" | grep 'not found' | tr '\n' ' ')"
  fi
  copy_with_libs "$daemon" /bin/travd
  [[ -x "$root/bin/travd" ]] || fail "could not copy $daemon into the image"
  daemon_arg="--daemon /bin/travd"
fi
data_arg=""
if [[ -n "$data_dir" ]]; then
  mkdir -p "$root/data"
  cp -a "$data_dir"/. "$root/data/"
  data_arg="--data-dir /data"
fi

cat >"$root/init" <<EOF
#!/bin/sh
export PATH=/bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev 2>/dev/null
# POSIX shared memory (shm_open) lives in /dev/shm; daemons want a writable /tmp.
mkdir -p /dev/shm
mount -t tmpfs -o mode=1777 tmpfs /dev/shm
mount -t tmpfs -o mode=1777 tmpfs /tmp
# The blank line ends whatever the firmware left on the console's last line
# (SeaBIOS' "Booting from ROM..." ends in a bare carriage return).
echo
echo "TRAVD_VM_BOOTED uptime_s=\$(cut -d' ' -f1 /proc/uptime)"
ok=1
for m in can can-raw can-dev vcan; do
  insmod /lib/modules/\$m.ko || { echo "TRAVD_VM_SETUP_FAIL insmod \$m"; ok=0; }
done
if [ \$ok = 1 ]; then
  ip link add dev vcan0 type vcan && ip link set up vcan0 || { echo "TRAVD_VM_SETUP_FAIL vcan0"; ok=0; }
fi
if [ \$ok = 1 ]; then
  /test/can_test --interface vcan0 --ip /bin/ip $cansend_arg $sender_arg $daemon_arg $data_arg
  echo "TRAVD_VM_EXIT rc=\$?"
fi
echo "TRAVD_VM_DONE uptime_s=\$(cut -d' ' -f1 /proc/uptime)"
poweroff -f
EOF
chmod +x "$root/init"
initramfs="$work_dir/initramfs.cpio.gz"
if command -v cpio >/dev/null 2>&1; then
  (cd "$root" && find . | cpio -o -H newc --quiet) | gzip -1 >"$initramfs"
else
  (cd "$root" && find . | "$busybox" cpio -o -H newc 2>/dev/null) | gzip -1 >"$initramfs"
fi

# --- boot ---------------------------------------------------------------------------
log="$work_dir/serial.log"
start_s=$(date +%s.%N)
vm_boot 512M "$initramfs" 'console=ttyS0 panic=-1 quiet' "$log"
end_s=$(date +%s.%N)
wall_s=$(awk -v a="$start_s" -v b="$end_s" 'BEGIN { printf "%.1f", b - a }')

grep -E '^(CHECK|NOTE|DAEMON|TRAVD_VM_)' "$log.txt" || true
boot_s="$(sed -n 's/.*TRAVD_VM_BOOTED uptime_s=\([0-9.]*\).*/\1/p' "$log.txt" | head -n 1)"
test_time_s="$(sed -n 's/.*TRAVD_VM_TEST_TIME \([0-9.]*\) s.*/\1/p' "$log.txt" | head -n 1)"
echo "VM timing: wall ${wall_s}s for qemu start to power-off; guest uptime at /init ${boot_s:-?}s; test ${test_time_s:-?}s (qemu rc $qemu_rc)"
if [[ $qemu_rc -eq 124 || $qemu_rc -eq 137 ]]; then
  tail -n 30 "$log.txt"
  fail "timed out after ${timeout_s}s"
fi
grep -q '^TRAVD_VM_BOOTED' "$log.txt" || { tail -n 30 "$log.txt"; fail "guest never reached /init (qemu rc $qemu_rc)"; }
grep -q '^TRAVD_VM_SETUP_FAIL' "$log.txt" && fail "CAN setup inside the guest failed"
if grep -q '^TRAVD_VM_RESULT PASS' "$log.txt" && grep -q '^TRAVD_VM_EXIT rc=0$' "$log.txt"; then
  echo "VM test PASS"
  exit 0
fi
tail -n 30 "$log.txt"
fail "test binary did not report PASS"
