#!/usr/bin/env bash
# Installs every Debian 12 package jointdq needs to build, test and run. Idempotent.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git clang-format
  clang libclang-rt-14-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev libeigen3-dev
  libopencv-dev libopencv-contrib-dev libtinyobjloader-dev libapriltag-dev libexiv2-dev
  libtorch-dev libceres-dev libgoogle-glog-dev colmap
  libgtest-dev libgmock-dev libbenchmark-dev
  ffmpeg
  libsqlite3-dev libpq-dev libtinygltf-dev chromium
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${packages[@]}" >/dev/null
# Node.js and npm fetch the report's web libraries (three.js, the chart library) from the npm
# registry. A machine that already has Node.js with its own npm keeps it.
if ! command -v npm >/dev/null; then
  $SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null
fi
echo "jointdq: Debian packages installed"
