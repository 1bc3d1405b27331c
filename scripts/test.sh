#!/usr/bin/env bash
# Sets up a Debian 12 machine and runs vgrip's tests: installs the packages, then configures, builds
# (ccache, 2 jobs) and runs ctest for each preset named (default: release, asan, fuzz: the libFuzzer
# targets built with clang and run VGRIP_FUZZ_SECONDS each, and tsan: the threaded tracker node's tests
# under ThreadSanitizer). `unit` builds the release preset and runs the ctest label `unit` alone (quick:
# one process each, no run of the simulated cell); ctest -L scenario|multiprocess|package picks the others.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh

presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(release asan fuzz tsan)

export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}"
export CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-2G}"
# Relative paths in the cache keys, so a fresh clone elsewhere (as CI makes) hits the same cache.
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1

for p in "${presets[@]}"; do
  echo "=== vgrip tests: preset $p ==="
  build=$p
  [ "$p" = unit ] && build=release
  start=$(date +%s)
  extra=()
  # VGRIP_FUZZ_SECONDS in the environment: each fuzz target runs that long (the preset's default: 60 s).
  [ "$p" = fuzz ] && [ -n "${VGRIP_FUZZ_SECONDS:-}" ] && extra=(-DVGRIP_FUZZ_SECONDS="$VGRIP_FUZZ_SECONDS")
  cmake --preset "$build" "${extra[@]}"
  cmake --build --preset "$build"
  ctest --preset "$p" --output-on-failure
  echo "=== vgrip tests: preset $p took $(( $(date +%s) - start )) s (configure, build, test) ==="
done
ccache --show-stats 2>/dev/null | grep -iE "hits|misses" || true
