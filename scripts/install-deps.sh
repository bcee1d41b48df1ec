#!/usr/bin/env bash
# Installs every Debian 12 package travd needs to build, test and run.
# clang-14 + libfuzzer-14-dev build the libFuzzer targets (tests/fuzz; the
# rest of the project builds with GCC). dpkg-dev, file, lintian, shellcheck:
# the Debian package (CPack's DEB generator and its checks); help2man: the
# manual pages, from each program's --help; debootstrap: the
# Debian 12 root its systemd VM test boots (README "Debian package").
# Idempotent: does nothing (and needs no network) when all are present.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libboost-dev catch2 libbenchmark-dev
  libpng-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libfreenect-dev libsocketcan-dev libsystemd-dev
  qemu-system-x86 busybox-static can-utils cpio
  python3
  dpkg-dev file lintian shellcheck debootstrap help2man
  clang-14 libfuzzer-14-dev
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
# Root installs directly (a fresh Debian machine logged in as root has no
# sudo); anyone else through sudo.
SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  if ! command -v sudo >/dev/null; then
    echo "install-deps: missing packages (${missing[*]}) and no sudo: run this as root, or install sudo" >&2
    exit 1
  fi
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
