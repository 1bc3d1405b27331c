#!/usr/bin/env bash
# Installs every Debian 12 package vgrip needs to build, test and run, the toolchain included.
# Idempotent: packages already present are left alone. Run as root (or with sudo available).
set -euo pipefail

PACKAGES=(
  # toolchain (a fresh Debian 12 has none of these)
  build-essential cmake ninja-build git pkg-config ccache ca-certificates iproute2
  # math and vision
  libeigen3-dev libopencv-dev libvisp-dev libapriltag-dev libceres-dev
  # ChArUco boards for `vgrip calibrate camera --pattern charuco` (OpenCV's aruco module)
  libopencv-contrib-dev
  # transport, simulation
  liblcm-dev liblcm-bin liblcm-java default-jdk-headless libbullet-dev
  # configuration, command line, logging, reports
  libyaml-cpp-dev libcli11-dev libspdlog-dev nlohmann-json3-dev
  # tests and benchmarks; ViSP's own recordings (a real cube sequence, AprilTag photos: 75 MB download)
  catch2 libbenchmark-dev visp-images-data
  # live camera sources through OpenCV's GStreamer backend (videotestsrc, appsink, videoconvert: vgrip camera's tests)
  gstreamer1.0-plugins-base
  # the viewer (vgrip view): WebSocket server, three.js; Debian's chromium for its tests in a real browser
  libwebsocketpp-dev libasio-dev libjs-three chromium
  # command authentication (HMAC-SHA256); fuzzing (clang with libFuzzer)
  libssl-dev clang libclang-rt-14-dev libomp-dev  # (libomp-dev: ViSP puts -fopenmp on every target; clang needs its omp.h)
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-deps: run as root (or install sudo): apt-get needs it" >&2; exit 1
  fi
fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
echo "install-deps: done"
