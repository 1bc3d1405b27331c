#!/usr/bin/env bash
# Sets up a Debian 12 machine and runs vgrip's main job, the conveyor demo: simulator, tracker and
# planner grip parts off a moving belt. Report, pictures and video go to $VGRIP_DEMO_OUT (default
# demo-output/); arguments are passed to `vgrip demo conveyor` (e.g. --speed 0.5 --parts 10 --method 15b).
set -euo pipefail
cd "$(dirname "$0")/.."

bash scripts/install-deps.sh
cmake --preset release
cmake --build --preset release --target vgrip
./build/release/vgrip demo conveyor --out "${VGRIP_DEMO_OUT:-demo-output}" "$@"
