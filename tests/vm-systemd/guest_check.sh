#!/bin/bash
# Runs inside the systemd VM (run_systemd_vm.sh) as the oneshot
# travd-vm-check.service, with systemd as PID 1: installs the package and
# checks the unit under real systemd. Every result is a line on the serial
# console ("CHECK name PASS|FAIL detail", "NOTE ...", "TRAVD_VM_RESULT
# PASS|FAIL"); the host script decides from them. Powers off without
# waiting for stop jobs at the end, whatever happened.
set -u
export PATH=/usr/sbin:/usr/bin:/sbin:/bin
deb=/root/travd.deb
shm=/travd_map
sock=/run/travd/status.sock
failed=0

up() { cut -d' ' -f1 /proc/uptime; }
start_s=$(up)
echo
echo "TRAVD_VM_BOOTED uptime_s=$start_s"
pass() { echo "CHECK $1 PASS ${*:2}"; }
fail() { echo "CHECK $1 FAIL ${*:2}"; failed=1; }
check() {  # check NAME DETAIL COMMAND...: PASS when the command succeeds
  local name=$1 detail=$2
  shift 2
  if "$@"; then pass "$name" "$detail"; else fail "$name" "$detail"; return 1; fi
}
say_output() { sed 's/^/NOTE   /' <<<"$1"; }
prop() { systemctl show -p "$1" --value travd.service; }
# Waits up to $1 s of uptime for the command to succeed (by time, not by
# tries: each systemctl call is slow under emulation).
wait_for() {
  local deadline
  deadline=$(awk -v u="$(up)" -v l="$1" 'BEGIN { printf "%d", u + l }')
  shift
  while :; do
    "$@" && return 0
    [[ $(up | cut -d. -f1) -lt $deadline ]] || return 1
    sleep 0.2
  done
}
is_active() { [[ $(prop ActiveState) == active ]]; }
finish() {
  echo "NOTE journal of travd.service (last 15 lines):"
  journalctl -u travd.service -o short-monotonic --no-pager 2>&1 | tail -n 15 | sed 's/^/NOTE   /'
  echo "TRAVD_VM_TEST_TIME $(awk -v a="$start_s" -v b="$(up)" 'BEGIN { printf "%.1f", b - a }') s"
  if ((failed == 0)); then echo "TRAVD_VM_RESULT PASS"; else echo "TRAVD_VM_RESULT FAIL"; fi
  sync
  systemctl poweroff -ff
}
trap finish EXIT
# However a step hangs, the host gets the journal and the VM powers off.
( sleep 330; echo "TRAVD_VM_GUEST_TIMEOUT"; failed=1; finish ) &

# --- install: the account, nothing enabled or started --------------------------
out=$(dpkg -i "$deb" 2>&1)
rc=$?
check install "dpkg -i exit $rc" [ $rc -eq 0 ] || say_output "$out"
uid=$(id -u travd 2>/dev/null || echo none)
system_uid() { [[ $uid =~ ^[0-9]+$ ]] && ((uid < 1000)); }
check account "travd uid $uid, groups $(id -nG travd 2>/dev/null)" system_uid
check installed_disabled "is-enabled: $(systemctl is-enabled travd.service 2>&1)" \
  [ "$(systemctl is-enabled travd.service 2>&1)" = disabled ]
check installed_not_started "ActiveState: $(prop ActiveState)" [ "$(prop ActiveState)" = inactive ]

# The operator configures the robot (the conffile), then starts the service.
cp /root/vm-robot.toml /etc/travd/robot.toml

# --- active only after READY=1 ----------------------------------------------------
t0=$(up)
systemctl start --no-block travd.service
activating=0
for ((i = 0; i < 600; i++)); do
  state=$(prop ActiveState)
  [[ $state == activating ]] && activating=$((activating + 1))
  [[ $state == active || $state == failed ]] && break
  sleep 0.05
done
# Read at once: the map must already be there when systemd says active.
map_at_active=$(travd-shm-read "$shm" --once 2>&1)
map_rc=$?
t1=$(up)
check active "state $state after $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s, $activating polls saw activating" \
  [ "$state" = active ]
check ready_before_active "live map in shm when systemd first said active (travd-shm-read rc $map_rc)" [ $map_rc -eq 0 ]
say_output "$(head -n 3 <<<"$map_at_active")"
journal=$(journalctl -u travd.service -o cat --no-pager)
check notify_ready "journal: the daemon's ready line" grep -q '^travd: ready: first map published' <<<"$journal"

# --- steady running: no spurious watchdog kill ------------------------------------
sleep 3
steady() { [[ $(prop NRestarts) == 0 ]] && is_active; }
check steady "NRestarts $(prop NRestarts) after 3 s, $(prop ActiveState)" steady ||
  say_output "$(journalctl -u travd.service -o short-monotonic --no-pager | tail -n 12)"

# --- readers in group travd, and not in it ---------------------------------------
useradd --no-create-home --shell /usr/sbin/nologin --groups travd reader
useradd --no-create-home --shell /usr/sbin/nologin outsider
out=$(runuser -u reader -- travd-shm-read "$shm" --once 2>&1)
rc=$?
check reader_shm "user reader (group travd) reads the map: rc $rc, $(grep -m 1 map_sequence <<<"$out")" [ $rc -eq 0 ]
out=$(runuser -u reader -- travctl --socket "$sock" status 2>&1)
rc=$?
# travctl status: 0 healthy, 1 degraded (under emulation the daemon overruns),
# 2 cannot connect; the reader got the document either way but 2.
status_ok() { ((rc == 0 || rc == 1)) && grep -q '"state": *"running"' <<<"$out"; }
check reader_status "user reader: travctl status rc $rc, $(grep -o '"state": *"[a-z_]*"' <<<"$out" | head -n 1)" status_ok ||
  say_output "$(head -c 400 <<<"$out")"
out=$(runuser -u outsider -- travd-shm-read "$shm" --once 2>&1)
rc=$?
check outsider_shm_refused "user outsider (not in travd): rc $rc, $(head -n 1 <<<"$out")" [ $rc -ne 0 ]
out=$(runuser -u outsider -- travctl --socket "$sock" status 2>&1)
rc=$?
check outsider_status_refused "user outsider: rc $rc, $(head -n 1 <<<"$out")" [ $rc -ne 0 ]

# --- the UDP map leaves the unit ------------------------------------------------------
out=$(timeout 20 travd-udp-recv --port 47200 --bind 127.0.0.1 --count 3 2>&1)
rc=$?
check udp "travd-udp-recv rc $rc: $(tail -n 1 <<<"$out")" [ $rc -eq 0 ]

# --- systemd-analyze security: online (the running unit) = offline (the file) -------
online=$(systemd-analyze security travd.service --no-pager 2>&1 | sed -n 's/.*Overall exposure level for travd.service: \([0-9.]*\).*/\1/p')
offline=$(systemd-analyze security --offline=yes /lib/systemd/system/travd.service --no-pager 2>&1 | sed -n 's/.*Overall exposure level for travd.service: \([0-9.]*\).*/\1/p')
echo "TRAVD_VM_SECURITY online=${online:-?} offline=${offline:-?}"
same_exposure() { [[ -n $online && $online == "$offline" ]]; }
check security "exposure online ${online:-?}, offline ${offline:-?}" same_exposure

# --- a hung process: the watchdog kills it, Restart= brings it back ----------------
wait_for 30 is_active
pid=$(prop MainPID)
t0=$(up)
[[ $pid -gt 0 ]] && kill -STOP "$pid"
restarted() { [[ $(prop NRestarts) == 1 ]] && is_active && [[ $(prop MainPID) != "$pid" ]]; }
wait_for 60 restarted
rc=$?
t1=$(up)
check watchdog_restart "SIGSTOP of pid $pid: back as pid $(prop MainPID) after $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s, NRestarts $(prop NRestarts)" [ $rc -eq 0 ]
journal=$(journalctl -u travd.service -o cat --no-pager)
check watchdog_journal "journal: $(grep -m 1 -i 'watchdog timeout' <<<"$journal")" grep -qi 'watchdog timeout' <<<"$journal"

# --- a clean stop leaves WRITER_STOPPED ------------------------------------------------
# A reader holding the map, as a controller does: a clean stop unlinks the
# name, and the mapped segment says WRITER_STOPPED.
travd-shm-read "$shm" --watch --interval-ms 200 >/tmp/shm-watch.txt 2>&1 &
watcher=$!
wait_for 20 grep -q live /tmp/shm-watch.txt
systemctl stop travd.service
wait_for 10 grep -q STOPPED /tmp/shm-watch.txt
kill "$watcher" 2>/dev/null
check stop_writer_stopped "reader holding the map: $(grep -m 1 -o 'STOPPED[^,;]*' /tmp/shm-watch.txt)" grep -q STOPPED /tmp/shm-watch.txt ||
  say_output "$(tail -n 3 /tmp/shm-watch.txt)"
stopped_clean() { [[ $(prop Result) == success && $(prop ExecMainStatus) == 0 ]]; }
check stop_clean "Result $(prop Result), exit status $(prop ExecMainStatus)" stopped_clean

# --- the journal holds the daemon's own lines ---------------------------------------
journal=$(journalctl -u travd.service -o cat --no-pager)
check journal "$(grep -c '^travd: ' <<<"$journal") daemon lines, e.g. '$(grep -m 1 '^travd: started' <<<"$journal")'" \
  grep -q '^travd: started (source replay' <<<"$journal"

# --- upgrade: a running daemon moves to the new binary, the edited conffile stays ---
systemctl start travd.service
pid=$(prop MainPID)
out=$(dpkg -i "$deb" 2>&1)
rc=$?
check upgrade "dpkg -i over the installed package, exit $rc" [ $rc -eq 0 ] || say_output "$out"
wait_for 20 is_active
moved_on() { [[ $(prop MainPID) != "$pid" ]] && is_active; }
check upgrade_restarts "pid $pid -> $(prop MainPID), $(prop ActiveState)" moved_on
check upgrade_keeps_conffile "/etc/travd/robot.toml still the operator's" cmp -s /root/vm-robot.toml /etc/travd/robot.toml
check upgrade_still_disabled "is-enabled: $(systemctl is-enabled travd.service 2>&1)" \
  [ "$(systemctl is-enabled travd.service 2>&1)" = disabled ]

# --- purge: stopped, conffile and unit gone, the account kept ----------------------
out=$(dpkg --purge travd 2>&1)
rc=$?
check purge "dpkg --purge exit $rc" [ $rc -eq 0 ] || say_output "$out"
no_travd() { ! grep -qx travd /proc/[0-9]*/comm 2>/dev/null; }
check purge_stopped "no travd process left" no_travd
check purge_conffile_gone "/etc/travd/robot.toml" [ ! -e /etc/travd/robot.toml ]
check purge_unit_gone "/lib/systemd/system/travd.service" [ ! -e /lib/systemd/system/travd.service ]
check purge_keeps_account "getent passwd travd: $(getent passwd travd | cut -d: -f1,3)" getent passwd travd
