#!/bin/sh
# Runs `systemd-analyze verify` on systemd/travd.service and fails on any
# output. The installed binary (/usr/local/bin/travd) does not exist on a
# build machine, and verify rejects a missing ExecStart binary, so the unit is
# checked as a copy whose ExecStart points at an executable that does exist
# (/bin/true); every other line is verified as shipped.
# Exit 77 (ctest SKIP_RETURN_CODE) when systemd-analyze is not installed.
set -u
unit=${1:?usage: verify_unit.sh path/to/travd.service}
command -v systemd-analyze >/dev/null 2>&1 || { echo "systemd-analyze not found: skipped"; exit 77; }
[ -r "$unit" ] || { echo "cannot read $unit"; exit 1; }
stand_in=$(command -v true)
work=$(mktemp -d) || exit 1
trap 'rm -rf "$work"' EXIT
grep -q '^ExecStart=/usr/local/bin/travd ' "$unit" || { echo "$unit: ExecStart is not /usr/local/bin/travd"; exit 1; }
sed "s#^ExecStart=/usr/local/bin/travd #ExecStart=$stand_in #" "$unit" > "$work/travd.service"
output=$(systemd-analyze verify "$work/travd.service" 2>&1)
status=$?
if [ -n "$output" ] || [ "$status" -ne 0 ]; then
  printf 'systemd-analyze verify (exit %s) said:\n%s\n' "$status" "$output"
  exit 1
fi
echo "systemd-analyze verify: clean"
