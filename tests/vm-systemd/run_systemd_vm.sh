#!/usr/bin/env bash
# The Debian package and its unit under a real systemd: a Debian 12 minbase
# root with systemd (debootstrap, cached), booted from an initramfs under qemu
# with systemd as PID 1; inside, guest_check.sh installs the package and
# checks the unit (README "systemd"). The host decides from the serial
# console's CHECK / TRAVD_VM_RESULT lines.
#
# The root is built once per set of package dependencies and cached as an
# uncompressed cpio (about 100 MB: unpacking it is quicker under emulation
# than decompressing it) in --cache-dir (beside the VM test's kernel); every run
# appends a small second archive (the .deb, the check, the config, the
# sequence), which the kernel unpacks over the first.
#
# Exit codes: 0 pass, 1 fail, 77 not run (no qemu, no kernel, no debootstrap,
# not root, or no Debian mirror in apt's sources while the cache is empty).
# Usage: run_systemd_vm.sh --deb PATH --data-dir DIR [--cache-dir DIR]
#                          [--work-dir DIR] [--timeout-s S] [--smp N]
#   --data-dir  a TUM sequence directory: /var/lib/travd-vm/seq in the guest
set -euo pipefail

not_run() { echo "systemd VM test NOT RUN: $*"; exit 77; }
fail() { echo "systemd VM test FAIL: $*"; exit 1; }
here=$(cd "$(dirname "$0")" && pwd)

deb="" data_dir="" cache_dir="" work_dir="" timeout_s=600 smp=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --deb) deb="$2"; shift 2 ;;
    --data-dir) data_dir="$2"; shift 2 ;;
    --cache-dir) cache_dir="$2"; shift 2 ;;
    --work-dir) work_dir="$2"; shift 2 ;;
    --timeout-s) timeout_s="$2"; shift 2 ;;
    --smp) smp="$2"; shift 2 ;;
    *) fail "unknown argument '$1'" ;;
  esac
done
[[ -f "$deb" ]] || fail "package '$deb' missing (the package_deb test builds it)"
[[ -f "$data_dir/depth.txt" ]] || fail "sequence '$data_dir' missing"
cache_dir=${TRAVD_VM_CACHE:-${cache_dir:-$(dirname "$deb")/vm-cache}}
work_dir=${work_dir:-$(dirname "$deb")/vm-systemd-work}
mkdir -p "$cache_dir" "$work_dir"
cache_dir=$(cd "$cache_dir" && pwd)
work_dir=$(cd "$work_dir" && pwd)
t_start=$SECONDS

qemu=${TRAVD_VM_QEMU:-$(command -v qemu-system-x86_64 || true)}
[[ -n "$qemu" && -x "$qemu" ]] || not_run "qemu-system-x86_64 not installed (Debian package qemu-system-x86)"
source "$here/../vm/vm_kernel.sh"

# --- the Debian 12 root: minbase + systemd + the package's dependencies --------
# Depends without versions or alternatives beyond the first: what dpkg -i needs.
depends=$(dpkg-deb -f "$deb" Depends | tr ',' '\n' | sed -E 's/\|.*//; s/\(.*\)//; s/ //g' | sed '/^$/d' | sort -u)
include=$(printf '%s\n' systemd systemd-sysv $depends | sort -u | paste -sd, -)
key=$(printf 'bookworm minbase %s' "$include" | sha256sum | cut -c1-12)
base="$cache_dir/debian12-systemd-$key"
if [[ ! -f "$base/.complete" ]]; then
  [[ $(id -u) -eq 0 ]] || not_run "building the Debian root needs root (debootstrap, chroot); the cache $base is empty"
  command -v debootstrap >/dev/null || not_run "debootstrap not installed (Debian package debootstrap)"
  # The mirror apt already uses (deb822 .sources or one-line sources.list).
  mirror=$(cat /etc/apt/sources.list.d/*.sources 2>/dev/null |
    awk '/^URIs:/ { u = $2 } /^Suites:/ && / bookworm( |$)/ && u != "" { print u; exit }')
  [[ -n "$mirror" ]] || mirror=$(cat /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null |
    awk '$1 == "deb" && $3 == "bookworm" { print $2; exit }')
  [[ -n "$mirror" ]] || not_run "no bookworm mirror in apt's sources"
  rm -rf "$base"
  mkdir -p "$base"
  root="$base/root"
  echo "debootstrap bookworm (minbase + $include) from $mirror into $root"
  t0=$SECONDS
  debootstrap --variant=minbase --include="$include" bookworm "$root" "$mirror" >"$base/debootstrap.log" 2>&1 ||
    { tail -n 20 "$base/debootstrap.log"; rm -rf "$root"; not_run "debootstrap failed (log above)"; }
  echo "debootstrap: $((SECONDS - t0)) s"
  # Smaller and quicker to boot: no docs or package caches; no logins, timers
  # or clock sync on the console the check writes to.
  rm -rf "$root"/usr/share/{doc,man,info,locale} "$root"/var/cache/apt/archives/*.deb "$root"/var/lib/apt/lists/*
  for u in serial-getty@ttyS0.service getty@tty1.service getty.target apt-daily.timer apt-daily-upgrade.timer \
           dpkg-db-backup.timer e2scrub_all.timer e2scrub_reap.service fstrim.timer systemd-timesyncd.service; do
    ln -sf /dev/null "$root/etc/systemd/system/$u"
  done
  echo travd-vm >"$root/etc/hostname"
  ln -sf /lib/systemd/systemd "$root/init"  # the kernel runs /init of an initramfs
  t0=$SECONDS
  (cd "$root" && find . | cpio -o -H newc --quiet) >"$base/base.cpio"
  rm -rf "$root"
  echo "root packed: $(du -m "$base/base.cpio" | cut -f1) MB in $((SECONDS - t0)) s"
  touch "$base/.complete"
fi
echo "root: $base ($(du -m "$base/base.cpio" | cut -f1) MB)"

# --- this run's archive: the package, the check, its config and sequence --------
over="$work_dir/overlay"
rm -rf "$over"
install -d -m 0755 "$over"/{etc,etc/systemd,etc/systemd/system,etc/systemd/system/multi-user.target.wants}
install -d -m 0755 "$over"/{usr,usr/local,usr/local/sbin,var,var/lib,var/lib/travd-vm}
install -d -m 0700 "$over/root"
install -m 0644 "$deb" "$over/root/travd.deb"
install -m 0644 "$here/vm-robot.toml" "$over/root/vm-robot.toml"
install -m 0755 "$here/guest_check.sh" "$over/usr/local/sbin/travd-vm-check"
install -m 0644 "$here/travd-vm-check.service" "$over/etc/systemd/system/travd-vm-check.service"
install -d -m 0755 "$over/etc/systemd/system/travd.service.d"
install -m 0644 "$here/watchdog-vm.conf" "$over/etc/systemd/system/travd.service.d/watchdog-vm.conf"
ln -s ../travd-vm-check.service "$over/etc/systemd/system/multi-user.target.wants/travd-vm-check.service"
cp -r "$data_dir" "$over/var/lib/travd-vm/seq"
chmod -R a+rX,go-w "$over/var/lib/travd-vm"
(cd "$over" && find . | cpio -o -H newc --owner 0:0 --quiet) >"$work_dir/overlay.cpio"
cat "$base/base.cpio" "$work_dir/overlay.cpio" >"$work_dir/initramfs.cpio"
rm -f "$work_dir/overlay.cpio"

# --- boot ---------------------------------------------------------------------------
log="$work_dir/serial.log"
t_boot=$SECONDS
vm_boot 1536M "$work_dir/initramfs.cpio" 'console=ttyS0 panic=-1 quiet systemd.show_status=0' "$log"
grep -E '^(CHECK|NOTE|TRAVD_VM_)' "$log.txt" || true
echo "systemd VM timing: qemu $((SECONDS - t_boot)) s (systemd reached the check at uptime" \
  "$(sed -n 's/^TRAVD_VM_BOOTED uptime_s=//p' "$log.txt" | head -n 1) s; check $(sed -n 's/^TRAVD_VM_TEST_TIME //p' "$log.txt" | head -n 1));" \
  "whole test $((SECONDS - t_start)) s (qemu rc $qemu_rc)"

[[ $qemu_rc -ne 124 && $qemu_rc -ne 137 ]] || { tail -n 30 "$log.txt"; fail "timed out after ${timeout_s}s"; }
grep -q '^TRAVD_VM_BOOTED' "$log.txt" || { tail -n 40 "$log.txt"; fail "the check never ran (qemu rc $qemu_rc)"; }

# The online figure inside must also be what the shipped file rates here, offline.
unit_root="$work_dir/unit-root"
rm -rf "$unit_root"
mkdir -p "$unit_root"
dpkg-deb -x "$deb" "$unit_root"
host_offline=$(systemd-analyze security --offline=yes --root="$unit_root" /lib/systemd/system/travd.service --no-pager 2>&1 |
  sed -n 's/.*Overall exposure level for travd.service: \([0-9.]*\).*/\1/p')
guest_online=$(sed -n 's/^TRAVD_VM_SECURITY online=\([0-9.?]*\).*/\1/p' "$log.txt")
echo "exposure: online in the guest ${guest_online:-?}, offline on the host ${host_offline:-?}"
[[ -n "$host_offline" && "$guest_online" == "$host_offline" ]] || fail "online exposure ${guest_online:-?} != host offline ${host_offline:-?}"

checks=$(grep -c '^CHECK ' "$log.txt" || true)
failed=$(grep -c '^CHECK .* FAIL' "$log.txt" || true)
if grep -q '^TRAVD_VM_RESULT PASS' "$log.txt" && ((failed == 0 && checks > 0)); then
  echo "systemd VM test PASS ($checks checks)"
  exit 0
fi
fail "$failed of $checks checks failed"
