#!/usr/bin/env bash
# The Debian package (packaging/Packaging.cmake), built and inspected the way
# a fleet's installer would meet it. One step per ctest test:
#   build     cpack -G DEB over this build tree into DIR/travd_<version>_<arch>.deb
#   contents  dpkg-deb -I / -c / --ctrl-tarfile: name, version, depends, the
#             files, the conffile, the maintainer scripts (sh -n, shellcheck)
#   lintian   lintian's tags, shown; any error or warning fails (exit 77 when lintian is
#             not installed)
#   verify    extracted into a temporary root beside this machine's own
#             units: systemd-analyze verify on the unit as installed (--root:
#             ExecStart's /usr/bin/travd is the packaged binary), and the
#             packaged travd loads the packaged robot.toml (check-config)
# Usage: package_test.sh STEP --dir DIR --version V [--cpack-config FILE] [--source-dir DIR]
set -euo pipefail

fail() { echo "package FAIL: $*"; exit 1; }
step=${1:?usage: package_test.sh build|contents|lintian|verify --dir DIR --version V ...}
shift
dir="" version="" cpack_config="" source_dir=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --dir) dir="$2"; shift 2 ;;
    --version) version="$2"; shift 2 ;;
    --cpack-config) cpack_config="$2"; shift 2 ;;
    --source-dir) source_dir="$2"; shift 2 ;;
    *) fail "unknown argument '$1'" ;;
  esac
done
[[ -n "$dir" && -n "$version" ]] || fail "--dir and --version are required"
arch=$(dpkg --print-architecture)
deb="$dir/travd_${version}_${arch}.deb"

build() {
  [[ -f "$cpack_config" ]] || fail "no CPack config '$cpack_config'"
  rm -rf "$dir"
  mkdir -p "$dir"
  local start=$SECONDS
  cpack --config "$cpack_config" -B "$dir/cpack" >"$dir/cpack.log" 2>&1 || { tail -n 30 "$dir/cpack.log"; fail "cpack failed"; }
  mv "$dir/cpack/travd_${version}_${arch}.deb" "$deb" 2>/dev/null || { ls "$dir/cpack"; fail "cpack wrote no travd_${version}_${arch}.deb"; }
  echo "built $deb ($(stat -c %s "$deb") bytes) in $((SECONDS - start)) s"
}

need_deb() { [[ -f "$deb" ]] || fail "$deb missing (the package_deb test builds it)"; }

field() { dpkg-deb -f "$deb" "$1"; }

contents() {
  need_deb
  dpkg-deb -I "$deb"
  [[ $(field Package) == travd ]] || fail "Package is '$(field Package)'"
  [[ $(field Version) == "$version" ]] || fail "Version '$(field Version)' is not the CMake project version $version"
  [[ $(field Architecture) == "$arch" ]] || fail "Architecture '$(field Architecture)'"
  local depends
  depends=$(field Depends)
  for d in adduser libc6 libpng16-16 libfreenect0.5 libsocketcan2 libsystemd0; do
    grep -Eq "(^|, )$d( |,|$)" <<<"$depends" || fail "Depends lacks $d: $depends"
  done

  local listing files
  listing=$(dpkg-deb -c "$deb")
  files=$(awk '{ print $6 }' <<<"$listing" | sed 's#^\./#/#')
  local want=(/usr/bin/travd /usr/bin/travctl /usr/bin/travd-shm-read /usr/bin/travd-udp-recv
              /usr/bin/travd-odom-send /lib/systemd/system/travd.service /etc/travd/robot.toml
              /usr/share/doc/travd/copyright /usr/share/doc/travd/changelog.gz)
  local h
  for h in "$source_dir"/include/travd/*.h; do want+=("/usr/include/travd/$(basename "$h")"); done
  local f
  for f in "${want[@]}"; do
    grep -qx "$f" <<<"$files" || fail "$f not in the package"
  done
  grep -q '/travd-sim$' <<<"$files" && fail "the simulator is packaged (it is a development tool)"
  # A manual page for every program (made from its --help: packaging/man_page.sh).
  local program
  for program in $(grep -E '^/usr/bin/.' <<<"$files"); do
    grep -qx "/usr/share/man/man1/$(basename "$program").1.gz" <<<"$files" ||
      fail "$program has no manual page"
  done
  # Nothing outside the FHS places the package means to use.
  local stray
  stray=$(grep -v -E '^/($|usr/$|usr/(bin|include|share|lib)/|etc/$|etc/travd/|lib/$|lib/systemd/)' <<<"$files" || true)
  [[ -z "$stray" ]] || fail "unexpected paths: $stray"
  # Binaries root-owned and executable, not setuid.
  local bad
  bad=$(awk '$6 ~ /^\.\/usr\/bin\/./ && ($1 != "-rwxr-xr-x" || $2 != "root/root")' <<<"$listing")
  [[ -z "$bad" ]] || fail "binaries with odd mode or owner: $bad"

  local ctrl="$dir/control"
  rm -rf "$ctrl"
  mkdir -p "$ctrl"
  dpkg-deb --ctrl-tarfile "$deb" | tar -x -C "$ctrl"
  [[ $(cat "$ctrl/conffiles") == /etc/travd/robot.toml ]] || fail "conffiles is '$(cat "$ctrl/conffiles")', not /etc/travd/robot.toml"
  local s
  for s in postinst prerm postrm; do
    [[ -x "$ctrl/$s" ]] || fail "maintainer script $s missing or not executable"
    sh -n "$ctrl/$s" || fail "$s: sh -n"
    if command -v shellcheck >/dev/null; then
      shellcheck -s sh "$ctrl/$s" || fail "$s: shellcheck"
    fi
    grep -q '^set -e$' "$ctrl/$s" || fail "$s: no 'set -e'"
  done
  # Installed disabled, never started by the package (README "Debian package").
  if cat "$ctrl"/post* "$ctrl/prerm" | grep -v '^ *#' |
      grep -E 'systemctl.*(enable|start)|deb-systemd-helper +enable|deb-systemd-invoke +(start|restart)'; then
    fail "a maintainer script enables or starts travd"
  fi
  grep -q 'adduser --system' "$ctrl/postinst" || fail "postinst creates no system account"
  command -v shellcheck >/dev/null || echo "note: shellcheck not installed; maintainer scripts checked with sh -n only"
  echo "package contents: ok ($(wc -l <<<"$files") paths)"
}

run_lintian() {
  need_deb
  command -v lintian >/dev/null || { echo "lintian not installed (Debian package lintian): skipped"; exit 77; }
  local out rc=0
  # --allow-root: the suite runs as root on CI; lintian only reads the .deb.
  out=$(lintian --allow-root --no-tag-display-limit --display-info "$deb" 2>&1) || rc=$?
  printf '%s\n' "${out:-lintian: no tags}"
  echo "lintian tags: $(grep -c '^E:' <<<"$out" || true) errors, $(grep -c '^W:' <<<"$out" || true) warnings, $(grep -c '^I:' <<<"$out" || true) info"
  grep -q '^[EW]:' <<<"$out" && fail "lintian reports errors or warnings"
  [[ $rc -eq 0 ]] || fail "lintian exit $rc"
  echo "lintian: no errors, no warnings"
}

verify() {
  need_deb
  command -v systemd-analyze >/dev/null || { echo "systemd-analyze not found: skipped"; exit 77; }
  local root="$dir/root"
  rm -rf "$root"
  mkdir -p "$root/lib/systemd"
  # The units the package's unit refers to (sysinit.target, ...), as this
  # machine's systemd has them; the package on top.
  cp -a /lib/systemd/system "$root/lib/systemd/"
  dpkg-deb -x "$deb" "$root"
  local unit="$root/lib/systemd/system/travd.service"
  grep -qx 'ExecStart=/usr/bin/travd run --config /etc/travd/robot.toml' "$unit" ||
    fail "installed unit's ExecStart: $(grep ExecStart "$unit")"
  # The unit as installed, against the tree it was installed with: --root
  # resolves ExecStart's /usr/bin/travd inside it.
  local out rc=0
  out=$(systemd-analyze verify --root="$root" /lib/systemd/system/travd.service 2>&1) || rc=$?
  if [[ -n "$out" || $rc -ne 0 ]]; then
    printf 'systemd-analyze verify --root (exit %s) said:\n%s\n' "$rc" "$out"
    fail "systemd-analyze verify"
  fi
  echo "systemd-analyze verify --root: clean"
  "$root/usr/bin/travd" check-config --config "$root/etc/travd/robot.toml" || fail "installed travd refuses the installed robot.toml"
  echo "installed travd accepts the installed /etc/travd/robot.toml"
}

case "$step" in
  build) build ;;
  contents) contents ;;
  lintian) run_lintian ;;
  verify) verify ;;
  *) fail "unknown step '$step'" ;;
esac
