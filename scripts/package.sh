#!/usr/bin/env bash
# Builds the Debian package: out/travd_<version>_<arch>.deb (README "Debian
# package"). A Release tree of its own (build/package, install prefix /usr,
# no tests or benchmarks), the installed targets only, then CPack's DEB
# generator over the same install() rules scripts/install.sh uses.
# Usage: scripts/package.sh [BUILD_DIR]   (default build/package)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/package}
scripts/install-deps.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/usr \
  -DTRAVD_BUILD_TESTS=OFF -DTRAVD_BUILD_BENCH=OFF >/dev/null
cmake --build "$build" -j"$(nproc)"
(cd "$build" && cpack -G DEB) >"$build/cpack.log" || { cat "$build/cpack.log"; exit 1; }
mkdir -p out
deb=$(ls -t "$build"/travd_*.deb | head -n 1)
cp "$deb" out/
echo "package: out/$(basename "$deb")"
dpkg-deb -I "out/$(basename "$deb")" | sed -n '/Package:/,$p'
