# Sourced by run_vm_test.sh and tests/vm-systemd/run_systemd_vm.sh: Debian's
# 6.1 kernel (vmlinuz + the four CAN modules), downloaded with apt-get once and
# cached per package under $cache_dir, and vm_boot, which boots it. Needs
# $cache_dir and a not_run function (exit 77) from the caller; sets $kernel_dir.
modules=(net/can/can net/can/can-raw drivers/net/can/dev/can-dev drivers/net/can/vcan)

newest_cached_kernel() {
  local d
  d="$(ls -d "$cache_dir"/kernel-linux-image-6.1.0-*-amd64 2>/dev/null | sort -V | tail -n 1 || true)"
  [[ -n "$d" && -f "$d/.complete" ]] && echo "$d"
  return 0
}

fetch_kernel() {  # $1 package name, $2 target dir; returns non-zero on failure
  local pkg="$1" dir="$2" tmp deb m found
  tmp="$(mktemp -d "$cache_dir/download.XXXXXX")"
  if ! (cd "$tmp" && apt-get download "$pkg" >"$tmp/apt.log" 2>&1); then
    echo "apt-get download $pkg failed: $(tail -n 2 "$tmp/apt.log" | tr '\n' ' ')" >&2
    rm -rf "$tmp"
    return 1
  fi
  deb="$(ls "$tmp"/*.deb | head -n 1)"
  mkdir -p "$tmp/x"
  # Only what the VM needs: keeps the cache small and extraction fast.
  dpkg-deb --fsys-tarfile "$deb" | tar -x -C "$tmp/x" --wildcards './boot/vmlinuz-*' \
    './lib/modules/*/kernel/net/can/*' './lib/modules/*/kernel/drivers/net/can/vcan.ko*' \
    './lib/modules/*/kernel/drivers/net/can/dev/*' 2>/dev/null || true
  rm -rf "$dir"
  mkdir -p "$dir/modules"
  cp "$tmp"/x/boot/vmlinuz-* "$dir/vmlinuz" || { rm -rf "$tmp"; return 1; }
  for m in "${modules[@]}"; do
    found="$(ls "$tmp"/x/lib/modules/*/kernel/"$m".ko* 2>/dev/null | head -n 1 || true)"
    if [[ -z "$found" ]]; then
      echo "module $m missing from $pkg" >&2
      rm -rf "$tmp"
      return 1
    fi
    case "$found" in
      *.ko) cp "$found" "$dir/modules/$(basename "$m").ko" ;;
      *.ko.xz) xz -dc "$found" >"$dir/modules/$(basename "$m").ko" ;;
      *.ko.zst) zstd -qdc "$found" >"$dir/modules/$(basename "$m").ko" ;;
      *.ko.gz) gzip -dc "$found" >"$dir/modules/$(basename "$m").ko" ;;
      *) echo "unknown module format $found" >&2; rm -rf "$tmp"; return 1 ;;
    esac
  done
  echo "$pkg" >"$dir/package"
  touch "$dir/.complete"
  rm -rf "$tmp"
}

kernel_pkg="${TRAVD_VM_KERNEL_PKG:-}"
if [[ -z "$kernel_pkg" ]]; then
  kernel_pkg="$(apt-cache depends linux-image-amd64 2>/dev/null |
    awk '$1 == "Depends:" && $2 ~ /^linux-image-6\.1\.0-[0-9]+-amd64$/ { print $2; exit }' || true)"
fi
kernel_dir=""
if [[ -n "$kernel_pkg" ]]; then
  kernel_dir="$cache_dir/kernel-$kernel_pkg"
  if [[ ! -f "$kernel_dir/.complete" ]]; then
    echo "fetching $kernel_pkg into $cache_dir"
    fetch_kernel "$kernel_pkg" "$kernel_dir" || kernel_dir=""
  fi
fi
[[ -n "$kernel_dir" ]] || kernel_dir="$(newest_cached_kernel)"
[[ -n "$kernel_dir" ]] ||
  not_run "no linux-image-6.1.0-*-amd64 kernel obtainable (apt-cache depends linux-image-amd64 / apt-get download failed; run apt-get update)"
echo "kernel: $(cat "$kernel_dir/package") ($kernel_dir)"

# kvm_boots: whether this kernel starts under KVM here. /dev/kvm can be there
# and still hang a guest right after the kernel is decompressed (seen on a
# nested-virtualisation host whose KVM hides SSE3: "host doesn't support
# requested feature: CPUID.01H:ECX.pni", then silence until the timeout), so
# the kernel is booted once without an initramfs: with a working KVM it prints
# its banner and panics (no root) within a second or two.
kvm_boots() {
  [[ -r /dev/kvm && -w /dev/kvm ]] || return 1
  local probe
  probe="$(timeout -k 5 20 "$qemu" -nographic -m 256M -smp 1 -no-reboot -accel kvm -nic none \
    -kernel "$kernel_dir/vmlinuz" -append 'console=ttyS0 panic=-1' </dev/null 2>&1 || true)"
  grep -q 'Linux version' <<<"$probe"
}

# vm_boot MEMORY INITRAMFS CMDLINE LOG: boots $kernel_dir/vmlinuz under qemu
# ($qemu, $smp CPUs, KVM when it boots the kernel, else TCG; TRAVD_VM_ACCEL
# forces one) for at most $timeout_s, the serial console to LOG and, cleaned,
# to LOG.txt; sets qemu_rc.
vm_boot() {
  local memory=$1 initramfs=$2 cmdline=$3 log=$4 accel=${TRAVD_VM_ACCEL:-}
  if [[ -z "$accel" ]]; then
    accel=tcg
    if kvm_boots; then
      accel=kvm
    elif [[ -e /dev/kvm ]]; then
      echo "KVM does not boot the kernel on this host (no banner within 20 s): TCG"
    fi
  fi
  echo "booting qemu ($accel, $smp CPUs, timeout ${timeout_s}s), serial log $log"
  set +e
  timeout -k 10 "$timeout_s" "$qemu" -nographic -m "$memory" -smp "$smp" -no-reboot -accel "$accel" -nic none \
    -kernel "$kernel_dir/vmlinuz" -initrd "$initramfs" -append "$cmdline" </dev/null >"$log" 2>&1
  qemu_rc=$?
  set -e
  # The console also carries terminal resets and colour escapes: strip them. A
  # carriage return inside a line starts a new one (as it does on a terminal).
  sed -E 's/\x1b\[[0-9;?]*[A-Za-z]//g; s/\x1bc//g; s/\x1b[()][0-9A-Za-z]//g; s/\r+$//; s/\r/\n/g' "$log" >"$log.txt"
}
