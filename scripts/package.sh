#!/usr/bin/env bash
# Builds the Debian package: out/travd_<version>_<arch>.deb (README "Debian
# package"). A Release tree of its own (build/package, install prefix /usr,
# Debian's hardening flags, no tests or benchmarks), then CPack's DEB
# generator over the same install() rules scripts/install.sh uses.
# Usage: scripts/package.sh [BUILD_DIR]   (default build/package)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/package}
scripts/install-deps.sh
# Debian's hardening flags, as a package built by debhelper gets them
# (fortified libc calls, stack protector, read-only relocations bound at
# start-up); Release's -O3 comes after them and wins over their -O2.
export DEB_BUILD_MAINT_OPTIONS=hardening=+all
cppflags=$(dpkg-buildflags --get CPPFLAGS)
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
  -DCMAKE_C_FLAGS="$(dpkg-buildflags --get CFLAGS) $cppflags" \
  -DCMAKE_CXX_FLAGS="$(dpkg-buildflags --get CXXFLAGS) $cppflags" \
  -DCMAKE_EXE_LINKER_FLAGS="$(dpkg-buildflags --get LDFLAGS)" \
  -DTRAVD_BUILD_TESTS=OFF -DTRAVD_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"
(cd "$build" && cpack -G DEB) >"$build/cpack.log" || { cat "$build/cpack.log"; exit 1; }
mkdir -p out
deb=$(ls -t "$build"/travd_*.deb | head -n 1)
cp "$deb" out/
echo "package: out/$(basename "$deb")"
dpkg-deb -f "out/$(basename "$deb")" Package Version Architecture Installed-Size Depends Recommends
