#!/usr/bin/env bash
# Installs what vigil needs from Debian 12's packages, or, when not root,
# says exactly which apt-get line to run. Sourced by scripts/demo and
# scripts/test; safe to run again (does nothing when all is there).
set -euo pipefail

VIGIL_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libprotobuf-dev protobuf-compiler
  libeigen3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev libyaml-cpp-dev libfmt-dev libspdlog-dev nlohmann-json3-dev
  libcivetweb-dev
  libopencv-core-dev libopencv-imgproc-dev libopencv-imgcodecs-dev libopencv-videoio-dev libopencv-calib3d-dev
  # live cameras (--cam NAME=gst:PIPELINE): appsink, videoconvert, rawvideoparse,
  # videotestsrc (base) and v4l2src, pngdec, multifilesrc (good)
  gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  python3 python3-numpy python3-matplotlib
  # examples/clients/tracked_client.py
  python3-protobuf
  # scripts/time_commands: peak memory of a whole process
  time
)

missing=()
for p in "${VIGIL_PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then
    echo "vigil: installing ${missing[*]} (waiting, up to 10 minutes, for any other package install to finish)"
    export DEBIAN_FRONTEND=noninteractive
    # Another apt or dpkg holding its lock is waited for, not an error.
    apt-get -o DPkg::Lock::Timeout=600 update -qq
    apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  else
    echo "vigil: missing Debian packages. Run, as root:" >&2
    echo "  apt-get update && apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
fi
