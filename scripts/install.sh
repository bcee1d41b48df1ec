#!/usr/bin/env bash
# Installs travd on the robot without a package: the CMake install rules the
# Debian package is built from (packaging/Packaging.cmake) with prefix
# /usr/local — the binaries, the public C headers, the unit in
# /usr/local/lib/systemd/system running /usr/local/bin/travd — and
# /etc/travd/robot.toml (kept if it exists: it is the robot's own file);
# creates the travd system account and enables the service.
# scripts/package.sh builds the .deb instead (README "Debian package").
# Usage (as root, or through sudo): scripts/install.sh [BUILD_DIR]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
[[ -f $build/CMakeCache.txt ]] || { echo "install: configure first (scripts/demo.sh configures $build)"; exit 2; }
cmake --build "$build" -j"$(nproc)" --target travd_installed
cmake --install "$build" --prefix /usr/local --component travd
if [[ ! -f /etc/travd/robot.toml ]]; then
  cmake --install "$build" --component config
fi
/usr/local/bin/travd check-config --config /etc/travd/robot.toml
getent passwd travd >/dev/null || useradd --system --no-create-home --shell /usr/sbin/nologin --user-group travd
if [[ -f /etc/systemd/system/travd.service ]]; then
  # Earlier versions of this script copied the unit there; it would shadow the new one.
  echo "install: note: /etc/systemd/system/travd.service overrides /usr/local/lib/systemd/system/travd.service; remove it unless it is yours"
fi
if [[ -d /run/systemd/system ]]; then
  systemctl daemon-reload
  systemctl enable travd.service
  echo "install: done; start with: systemctl start travd; watch with: travctl watch"
else
  echo "install: done (no running systemd here: enable travd.service on the robot)"
fi
