#!/usr/bin/env bash
# Sets up a Debian 12 machine and runs vgrip's main job. Until the conveyor demo lands (issue 7) the
# main job is the math benchmark: vgrip's routines timed next to OpenCV's in the same run.
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release --target vgrip
./build/release/vgrip bench math "$@"
