#!/usr/bin/env bash
# Installs travd on the robot: the binaries under /usr/local (bin/travd is
# what systemd/travd.service runs), the public C headers, the unit, and
# /etc/travd/robot.toml (kept if it exists: it is the robot's own file),
# creates the travd system account, and enables the service.
# Usage (as root, or through sudo): scripts/install.sh [BUILD_DIR]   (default build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
[[ -x $build/src/app/travd ]] || { echo "install: build first (scripts/demo.sh builds $build)"; exit 2; }
cmake --install "$build" --prefix /usr/local
install -d -m 0755 /etc/travd
if [[ ! -f /etc/travd/robot.toml ]]; then
  install -m 0644 config/robot.toml /etc/travd/robot.toml
fi
/usr/local/bin/travd check-config --config /etc/travd/robot.toml
getent passwd travd >/dev/null || useradd --system --no-create-home --shell /usr/sbin/nologin --user-group travd
install -m 0644 systemd/travd.service /etc/systemd/system/travd.service
if [[ -d /run/systemd/system ]]; then
  systemctl daemon-reload
  systemctl enable travd.service
  echo "install: done; start with: systemctl start travd; watch with: travctl watch"
else
  echo "install: done (no running systemd here: enable travd.service on the robot)"
fi
